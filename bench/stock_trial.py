#!/usr/bin/python3
"""A new user's trial: stock LAMMPS decks that the tests do not use, each with one fix osao line
and, at the same steps, size and default view, LAMMPS's own `dump image ... type type`; the
last frame of each side by side (dump image left, osao right) in one picture to look at.

Usage: BUILD=build bench/stock_trial.py [OUT_DIR] (default /tmp/osao-stock-trial); needs
Debian's lammps-examples and python3-pil.
"""

import glob
import os
import re
import shutil
import subprocess
import sys

from PIL import Image, ImageDraw

EXAMPLES = "/usr/share/lammps/examples"
LMP = os.path.join(os.environ.get("BUILD", "build"), "adaptor/lammps/osao-lammps")
DECKS = {  # deck: (a frame every N steps, each run shortened to)
    "shear/in.shear": (500, 1000),
    "friction/in.friction": (500, 1000),
    "eim/in.eim": (100, 200),
    "micelle/in.micelle": (500, 1000),
    "flow/in.flow.couette": (500, 1000),
}


def trial(out, deck, every, run):
    """Runs the deck with both lines before its first run (its own dumps left out)."""
    folder, name = deck.split("/")
    work = os.path.join(out, name[3:])
    shutil.rmtree(work, ignore_errors=True)
    shutil.copytree(os.path.join(EXAMPLES, folder), work)
    lines, inserted = [], False
    for line in open(os.path.join(work, name)).read().split("\n"):
        if re.match(r"^\s*(dump|dump_modify)\s", line):
            continue
        if re.match(r"^\s*run\s+\d+", line):
            if not inserted:
                lines += [f"fix viz all osao {every} osao.*.png size 480 480",
                          f"dump dimg all image {every} dimg.*.png type type size 480 480"]
                inserted = True
            line = f"run {run}"
        lines.append(line)
    open(os.path.join(work, "in.trial"), "w").write("\n".join(lines) + "\n")
    p = subprocess.run([os.path.abspath(LMP), "-in", "in.trial", "-log", "log.trial"], cwd=work,
                       capture_output=True, text=True, timeout=600)
    if p.returncode:
        sys.exit(f"{deck}: osao-lammps exited {p.returncode}:\n{p.stdout[-2000:]}{p.stderr}")
    return work


def main():
    out = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else "/tmp/osao-stock-trial")
    os.makedirs(out, exist_ok=True)
    grid = Image.new("RGB", (640 * 3, 320 * ((len(DECKS) + 2) // 3)))
    for k, (deck, (every, run)) in enumerate(DECKS.items()):
        work = trial(out, deck, every, run)
        ours = sorted(glob.glob(os.path.join(work, "osao.*.png")))[-1]
        step = int(ours.split(".")[-2])
        theirs = os.path.join(work, f"dimg.{step}.png")
        x, y = (k % 3) * 640, (k // 3) * 320
        grid.paste(Image.open(theirs).convert("RGB").resize((320, 320)), (x, y))
        grid.paste(Image.open(ours).convert("RGB").resize((320, 320)), (x + 320, y))
        label = f"{os.path.basename(work)} step {step}: dump image | osao"
        ImageDraw.Draw(grid).text((x + 4, y + 4), label, fill=(255, 255, 255))
        warnings = [l for l in open(os.path.join(work, "log.trial")) if "fix osao" in l and
                    "WARNING" in l]
        print(f"{deck}: frames to step {step}; osao warnings: {len(warnings)}")
    grid.save(os.path.join(out, "side_by_side.png"))
    print("look at", os.path.join(out, "side_by_side.png"))


if __name__ == "__main__":
    main()
