"""Writes random frames with MDAnalysis as .xtc, .trr, .dcd, .gro and .pdb into DIR, and beside
each NAME.expected: what MDAnalysis reads back (per frame: atoms, box lengths and angles, then
x y z per atom in Angstrom). tests/test_md_files.cpp reads the files with osao and compares.
Exit status 3 where MDAnalysis is not installed."""
import sys
import warnings

warnings.filterwarnings("ignore")
try:
    import numpy as np
    import MDAnalysis as mda
except ImportError as e:
    print(f"MDAnalysis is missing ({e}); scripts/setup installs python3-mdanalysis")
    sys.exit(3)


def universe(n, rng):
    u = mda.Universe.empty(n, n_residues=n, atom_resindex=np.arange(n), trajectory=True)
    names = ["OW", "HW1", "HW2", "C", "NA", "CL"]
    u.add_TopologyAttr("names", [names[i % 6] for i in range(n)])
    u.add_TopologyAttr("resnames", ["SOL", "SOL", "SOL", "LIG", "NA", "CL"] * (n // 6) +
                       ["SOL"] * (n % 6))
    u.add_TopologyAttr("elements", [["O", "H", "H", "C", "Na", "Cl"][i % 6] for i in range(n)])
    u.add_TopologyAttr("resids", np.arange(1, n + 1))
    return u


def positions(n, rng, frame):
    # Water-like triples close together (xtc codes them as runs of small differences), a
    # few far jumps, and coordinates below 0: every path of the xtc coding.
    centres = rng.random((n // 3 + 1, 3)) * 40 - 5
    x = np.repeat(centres, 3, axis=0)[:n] + rng.normal(0, 0.6 + 0.3 * frame, (n, 3))
    x[::17] += rng.random((len(x[::17]), 3)) * 200
    return x.astype(np.float32)


def write(directory, name, n, frames, dims, rng):
    u = universe(n, rng)
    path = f"{directory}/{name}"
    if name.endswith((".gro", ".pdb")):
        u.dimensions = dims[0]
        u.atoms.positions = positions(n, rng, 0)
        u.atoms.write(path)
    else:
        with mda.Writer(path, n) as w:
            for f in range(frames):
                u.dimensions = dims[f % len(dims)]
                u.atoms.positions = positions(n, rng, f)
                w.write(u.atoms)
    back = mda.Universe(path) if name.endswith((".gro", ".pdb")) else mda.Universe(
        u._topology, path)
    with open(path + ".expected", "w") as out:
        for ts in back.trajectory:
            d = ts.dimensions if ts.dimensions is not None else np.zeros(6)
            out.write(f"{ts.n_atoms} " + " ".join(f"{v:.9g}" for v in d) + "\n")
            for p in ts.positions:
                out.write(" ".join(f"{v:.9g}" for v in p) + "\n")


def main():
    directory = sys.argv[1]
    rng = np.random.default_rng(int(sys.argv[2]) if len(sys.argv) > 2 else 29)
    cubic = [50, 50, 50, 90, 90, 90]
    triclinic = [40, 45, 50, 80, 95, 110]
    for ext in ["xtc", "trr", "dcd"]:
        write(directory, f"water.{ext}", 3000, 4, [cubic, triclinic], rng)
        write(directory, f"few.{ext}", 7, 2, [triclinic], rng)
    write(directory, "water.gro", 600, 1, [triclinic], rng)
    write(directory, "water.pdb", 600, 1, [triclinic], rng)


main()
