#!/usr/bin/python3
"""What the Python path adds to a frame: osao.Context.execute against osao_execute called
directly (ctypes, no wrapper) on the same numpy arrays, in one process, frames interleaved.
Both streams write their frames inside the call (queue 0), so a call is the whole frame.

Usage: PYTHONPATH=build/python bench/python_overhead.py [N] [--frames F] [--size W H]
       [--out DIR] [--scene fcc|random]
"""

import argparse
import ctypes
import statistics
import sys
import tempfile
import time

import numpy as np

import osao


class Particles(ctypes.Structure):  # osao_particles
    _fields_ = [("count", ctypes.c_size_t), ("real", ctypes.c_int)] + [
        (name, t) for pair in [
            (("x", ctypes.c_void_p), ("y", ctypes.c_void_p), ("z", ctypes.c_void_p),
             ("position_stride", ctypes.c_size_t)),
            (("type", ctypes.c_void_p), ("type_stride", ctypes.c_size_t)),
            (("radius", ctypes.c_void_p), ("radius_stride", ctypes.c_size_t)),
            (("scalar", ctypes.c_void_p), ("scalar_stride", ctypes.c_size_t)),
            (("mask", ctypes.c_void_p), ("mask_stride", ctypes.c_size_t)),
            (("shape", ctypes.c_void_p), ("shape_stride", ctypes.c_size_t)),
            (("orientation", ctypes.c_void_p), ("orientation_stride", ctypes.c_size_t)),
        ] for name, t in pair]


class Box(ctypes.Structure):  # osao_box
    _fields_ = [("lo", ctypes.c_double * 3), ("hi", ctypes.c_double * 3),
                ("periodic", ctypes.c_int * 3), ("tilt", ctypes.c_double * 3)]


def fcc(n):
    cells = int(np.ceil((n / 4) ** (1 / 3)))
    base = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    grid = np.indices((cells,) * 3).reshape(3, -1).T
    pos = (grid[:, None, :] + base[None]).reshape(-1, 3)[:n] * 1.5874
    return np.ascontiguousarray(pos, dtype=np.float64), cells * 1.5874


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("n", nargs="?", type=int, default=500000)
    ap.add_argument("--frames", type=int, default=9)
    ap.add_argument("--size", type=int, nargs=2, default=(1280, 720))
    ap.add_argument("--out", default=None)
    ap.add_argument("--scene", choices=("fcc", "random"), default="fcc",
                    help="an fcc block, or a uniform gas of the same density")
    a = ap.parse_args()
    out = a.out or tempfile.mkdtemp(prefix="osao-python-bench-")
    pos, side = fcc(a.n)
    if a.scene == "random":
        pos = np.random.default_rng(1).random((a.n, 3)) * side
    types = (np.arange(a.n) % 2 + 1).astype(np.int32)
    deck = f"every 1\nqueue 0\nlog none\nsize {a.size[0]} {a.size[1]}\n"

    viz = osao.Context(deck + f"output {out}/py.*.png\n")
    lib = ctypes.CDLL("libosao.so.0")  # the one _osao loaded
    lib.osao_initialize.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_int,
                                    ctypes.POINTER(ctypes.c_void_p)]
    lib.osao_execute.argtypes = [ctypes.c_void_p, ctypes.c_int64, ctypes.c_double,
                                 ctypes.POINTER(Particles), ctypes.POINTER(Box)]
    lib.osao_finalize.argtypes = [ctypes.c_void_p]
    lib.osao_last_error.restype = ctypes.c_char_p
    lib.osao_last_error.argtypes = [ctypes.c_void_p]
    c = ctypes.c_void_p()
    if lib.osao_initialize(None, (deck + f"output {out}/c.*.png\n").encode(), -1,
                           ctypes.byref(c)) != 0:
        sys.exit(f"osao_initialize: {lib.osao_last_error(None).decode()}")
    p = Particles(count=a.n, real=0, x=pos.ctypes.data, y=pos.ctypes.data + 8,
                  z=pos.ctypes.data + 16, position_stride=24, type=types.ctypes.data,
                  type_stride=4)
    box = Box(lo=(0, 0, 0), hi=(side, side, side), periodic=(1, 1, 1))
    py_box = osao.Box((0, 0, 0), (side, side, side))

    python_ms, c_ms = [], []
    def python_frame(step):
        t0 = time.perf_counter()
        viz.execute(step, 0.0, pos, types=types, box=py_box)
        return time.perf_counter() - t0

    def c_frame(step):
        t0 = time.perf_counter()
        status = lib.osao_execute(c, step, 0.0, ctypes.byref(p), ctypes.byref(box))
        t = time.perf_counter() - t0
        if status != 0:
            sys.exit(f"osao_execute: {lib.osao_last_error(c).decode()}")
        return t

    for step in range(a.frames + 1):  # the first frame of each warms up and is not counted
        # Each goes first on every other step, so that neither always follows the other.
        first, second = (python_frame, c_frame) if step % 2 else (c_frame, python_frame)
        t_first, t_second = first(step), second(step)
        t_python, t_c = (t_first, t_second) if step % 2 else (t_second, t_first)
        if step:
            python_ms.append(1e3 * t_python)
            c_ms.append(1e3 * t_c)
    viz.close()
    lib.osao_finalize(c)
    # A step the deck does not render: what a loop that calls execute every step pays.
    idle = osao.Context(f"every 1000000000\nlog none\noutput {out}/idle.*.png\n")
    calls = 2000
    t0 = time.perf_counter()
    for step in range(1, calls + 1):
        idle.execute(step, 0.0, pos, types=types, box=py_box)
    skipped_us = 1e6 * (time.perf_counter() - t0) / calls
    idle.close()
    same = open(f"{out}/py.{a.frames:09d}.png", "rb").read() == \
        open(f"{out}/c.{a.frames:09d}.png", "rb").read()
    mp, mc = statistics.median(python_ms), statistics.median(c_ms)
    print(f"{a.scene} {a.n} particles, {a.size[0]}x{a.size[1]}, {a.frames} frames each, interleaved: "
          f"median frame python {mp:.2f} ms, C API {mc:.2f} ms, python/C {mp / mc:.4f} "
          f"({100 * (mp / mc - 1):+.2f} %); pictures {'identical' if same else 'DIFFER'}; "
          f"a step not rendered {skipped_us:.1f} us")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
