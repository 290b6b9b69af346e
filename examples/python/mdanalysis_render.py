#!/usr/bin/python3
"""osao from MDAnalysis: any topology and trajectory MDAnalysis reads, as an osao stream.
Usage: mdanalysis_render.py TOPOLOGY TRAJECTORY [OUTPUT_DIR]
       mdanalysis_render.py --demo [OUTPUT_DIR]   (writes a small water .gro and .xtc first)"""

import sys

import numpy as np
import MDAnalysis as mda

import osao.mdanalysis


def demo_files(directory):
    """A box of 500 rigid waters drifting, written by MDAnalysis as .gro and .xtc."""
    n = 500
    u = mda.Universe.empty(3 * n, n_residues=n, atom_resindex=np.repeat(np.arange(n), 3),
                           trajectory=True)
    u.add_TopologyAttr("name", ["OW", "HW1", "HW2"] * n)
    u.add_TopologyAttr("resname", ["SOL"] * n)
    u.add_TopologyAttr("resid", np.arange(1, n + 1))
    rng = np.random.default_rng(2)
    centres = rng.random((n, 1, 3)) * 25
    water = np.array([[0, 0, 0], [0.96, 0, 0], [-0.24, 0.93, 0]])
    u.dimensions = [25, 25, 25, 90, 90, 90]
    u.atoms.positions = (centres + water).reshape(-1, 3)
    u.atoms.write(f"{directory}/water.gro")
    with mda.Writer(f"{directory}/water.xtc", n_atoms=3 * n) as w:
        for _ in range(5):
            centres += rng.normal(scale=0.3, size=centres.shape)
            u.atoms.positions = (centres + water).reshape(-1, 3)
            w.write(u.atoms)
    return f"{directory}/water.gro", f"{directory}/water.xtc"


if len(sys.argv) >= 2 and sys.argv[1] == "--demo":
    import os

    out = sys.argv[2] if len(sys.argv) > 2 else "frames"
    os.makedirs(out, exist_ok=True)
    topology, trajectory = demo_files(out)
elif len(sys.argv) >= 3:
    topology, trajectory = sys.argv[1], sys.argv[2]
    out = sys.argv[3] if len(sys.argv) > 3 else "frames"
else:
    sys.exit(__doc__)
u = mda.Universe(topology, trajectory)
frames = osao.mdanalysis.render(u, output=f"{out}/traj.*.png", size=(640, 480))
print(f"{frames} frames of {len(u.atoms)} atoms in {out}/")
