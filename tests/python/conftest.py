"""Shared by the Python tests: the build's tools (from ctest's environment) and a helper that
reads a stream back."""

import json
import os
import subprocess
import sys

import pytest

PYTHON = sys.executable


def tool(name):
    path = os.environ.get(name)
    if not path:
        pytest.skip(f"{name} is not set (run through ctest)")
    return path


def stream(directory, manifest):
    """The manifest's lines, each parsed, after checking that every file it names is there."""
    lines = [json.loads(line) for line in open(os.path.join(directory, manifest))]
    for line in lines:
        assert os.path.getsize(os.path.join(directory, line["file"])) > 0, line
    return lines


def run(args, cwd, timeout=240, **kw):
    """Runs a program to its end; fails the test with its output if it does not succeed."""
    env = dict(os.environ, **kw.pop("env", {}))
    p = subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env,
                       **kw)
    assert p.returncode == 0, f"{args} exited {p.returncode}\n{p.stdout}\n{p.stderr}"
    return p


def same_picture(expected, actual, channel=0, pixels=0):
    """Fails unless at most `pixels` pixels of `actual` differ from `expected` by more than
    `channel` (0..255) in a colour channel. The comparison is the C++ tests' (image_check same):
    on failure it writes ACTUAL.diff.png and ACTUAL.report.txt beside `actual` and names them."""
    p = subprocess.run([tool("OSAO_IMAGE_CHECK"), "same", str(expected), str(actual),
                        str(channel), str(pixels)], capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr


def lit_fraction(png):
    """The share of pixels that are not background (black): a picture of the particles."""
    import numpy as np
    from PIL import Image

    a = np.asarray(Image.open(png).convert("RGB"))
    return float((a.sum(axis=2) > 0).mean())
