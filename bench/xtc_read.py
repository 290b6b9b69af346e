"""Writes an .xtc of N atoms (default 1,000,000) and F frames with MDAnalysis, unless it exists,
then times MDAnalysis reading every frame into numpy (XTCReader; positions copied out, as a
script that keeps them does). Usage: xtc_read.py FILE [N F]."""
import os
import sys
import time
import warnings

warnings.filterwarnings("ignore")
import numpy as np  # noqa: E402
from MDAnalysis.coordinates.XTC import XTCReader  # noqa: E402
import MDAnalysis as mda  # noqa: E402


def write(path, n, frames):
    # Water-like: triples of atoms 1 A apart in a 100 A box, moving a little each frame.
    rng = np.random.default_rng(29)
    u = mda.Universe.empty(n, trajectory=True)
    u.dimensions = [100, 100, 100, 90, 90, 90]
    centres = np.repeat(rng.random((n // 3 + 1, 3)) * 100, 3, axis=0)[:n]
    with mda.Writer(path, n) as w:
        for _ in range(frames):
            u.atoms.positions = (centres + rng.normal(0, 0.6, (n, 3))).astype(np.float32)
            w.write(u.atoms)


def main():
    path = sys.argv[1]
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 1000000
    frames = int(sys.argv[3]) if len(sys.argv) > 3 else 10
    if not os.path.exists(path):
        write(path, n, frames)
    start = time.perf_counter()
    reader = XTCReader(path)  # builds (or loads) the frame offsets
    count = 0
    for ts in reader:
        x = ts.positions.copy()
        count += 1
    s = time.perf_counter() - start
    print(f"MDAnalysis {count} frames {count * x.shape[0]} atoms {s:.3f} s "
          f"{1e3 * s / count:.1f} ms/frame")


main()
