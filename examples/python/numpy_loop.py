#!/usr/bin/python3
"""osao from a plain Python MD loop: Lennard-Jones-free Brownian particles in a periodic box,
drawn every 20 steps. Usage: numpy_loop.py [OUTPUT_DIR] (default frames/)."""

import os
import sys

import numpy as np

import osao

out = sys.argv[1] if len(sys.argv) > 1 else "frames"
n, side, dt = 4000, 16.0, 0.01
rng = np.random.default_rng(1)
positions = rng.random((n, 3)) * side  # float64 N x 3: osao reads it in place
types = np.where(positions[:, 2] < side / 2, 1, 2).astype(np.int32)
box = osao.Box((0, 0, 0), (side, side, side))

with osao.Context(every=20, output=os.path.join(out, "walk.*.png"), size=(640, 480),
                  color={1: "skyblue", 2: "orange"}, diameter=0.9) as viz:
    for step in range(101):
        positions += rng.normal(scale=0.05, size=positions.shape)
        np.mod(positions, side, out=positions)  # in place: the same array every frame
        viz.execute(step, step * dt, positions, types=types, box=box)
    viz.flush()
    print("last frame:", viz.last_frame)
