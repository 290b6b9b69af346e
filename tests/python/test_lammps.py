"""fix osao in Debian's python3-lammps: the stock melt deck through Python draws what osao-lammps
draws, fix osao outlives `clear`, and 2 MPI ranks (mpi4py) draw what 1 does."""

import os
import sys

import pytest

from conftest import PYTHON, run, same_picture, stream, tool

EXAMPLES = "/usr/share/lammps/examples"
pytest.importorskip("lammps")
if not os.path.exists(f"{EXAMPLES}/melt/in.melt"):
    pytest.skip("lammps-examples is not installed", allow_module_level=True)

FRAMES = ["melt.000000000.png", "melt.000000025.png", "melt.000000050.png"]


def melt_deck(directory, out):
    """in.melt with one fix line, run 50 steps."""
    text = open(f"{EXAMPLES}/melt/in.melt").read()
    assert "\nrun\t\t250" in text or "\nrun 250" in text or "run" in text
    lines = [l for l in text.splitlines() if not l.startswith("run")]
    lines += [f"fix viz all osao 25 {out}/melt.*.png size 320 240", "run 50"]
    path = os.path.join(directory, f"in.{os.path.basename(out)}")
    open(path, "w").write("\n".join(lines) + "\n")
    return path


SCRIPT = """
import sys
{prelude}
import osao.lammps
from lammps import lammps
L = lammps({comm}cmdargs=["-log", "none", "-screen", "none"])
for deck in sys.argv[1:]:
    if deck == "clear":
        L.command("clear")
    else:
        L.file(deck)
L.close()
"""


def python_lammps(tmp_path, decks, ranks=1):
    script = tmp_path / "run.py"
    mpi = ranks > 1
    script.write_text(SCRIPT.format(prelude="from mpi4py import MPI" if mpi else "",
                                    comm="comm=MPI.COMM_WORLD, " if mpi else ""))
    args = [PYTHON, str(script)] + decks
    if mpi:
        args = [tool("OSAO_MPIEXEC"), "--allow-run-as-root", "--oversubscribe", "-n",
                str(ranks)] + args
    return run(args, cwd=tmp_path)


def test_melt_through_python_is_osao_lammps_picture_for_picture(tmp_path):
    run([tool("OSAO_LAMMPS"), "-in", melt_deck(tmp_path, tmp_path / "lmp"), "-log", "none",
         "-screen", "none"], cwd=tmp_path)
    python_lammps(tmp_path, [melt_deck(tmp_path, tmp_path / "py")])
    assert [l["step"] for l in stream(tmp_path / "py", "melt.jsonl")] == [0, 25, 50]
    for f in FRAMES:
        same_picture(tmp_path / "lmp" / f, tmp_path / "py" / f)  # the same fix, so tolerance 0
    assert (tmp_path / "py" / "viewer.html").exists()


def test_fix_osao_outlives_clear(tmp_path):
    # A clear between two decks, and the stock hugoniostat deck, whose stages are split by clear.
    hug = open(f"{EXAMPLES}/hugoniostat/in.hugoniostat").read().split("\nclear\n")
    stage = hug[1].replace("run             10000", "run 20")  # the first stage after a clear
    fix = f"fix viz all osao 10 {tmp_path}/hug/h.*.png size 96 64"
    stage = stage.replace("read_restart restart.equil", "read_restart restart.equil\n" + fix)
    (tmp_path / "in.hug").write_text(f"{hug[0]}\nclear\n{stage}\n")
    first, second = melt_deck(tmp_path, tmp_path / "a"), melt_deck(tmp_path, tmp_path / "b")
    run([PYTHON, "-c", SCRIPT.format(prelude="", comm=""), first, "clear", second, "clear",
         str(tmp_path / "in.hug")], cwd=tmp_path)
    for name in ("a", "b"):
        assert [l["step"] for l in stream(tmp_path / name, "melt.jsonl")] == [0, 25, 50]
    assert [l["step"] for l in stream(tmp_path / "hug", "h.jsonl")] == [0, 10, 20]


def test_two_ranks_with_mpi4py_draw_what_one_does(tmp_path):
    pytest.importorskip("mpi4py")
    python_lammps(tmp_path, [melt_deck(tmp_path, tmp_path / "one")])
    python_lammps(tmp_path, [melt_deck(tmp_path, tmp_path / "two")], ranks=2)
    for f in FRAMES:
        same_picture(tmp_path / "one" / f, tmp_path / "two" / f)


LATE = """
import sys, warnings
from lammps import lammps
L = lammps(cmdargs=["-log", "none", "-screen", "none"])
import osao.lammps
assert not osao.lammps.survives_clear()
with warnings.catch_warnings(record=True) as w:
    warnings.simplefilter("always")
    osao.lammps.enable(L)
    osao.lammps.enable(L)  # once known, said once
assert len(w) == 1 and "until its next `clear`" in str(w[0].message), [str(x.message) for x in w]
L.file(sys.argv[1])
try:
    osao.lammps.enable(object())
except osao.lammps.LammpsError as e:
    assert "expected an open lammps.lammps object" in str(e)
else:
    raise SystemExit("no LammpsError")
"""


def test_imported_after_lammps_enable_adds_the_style_with_a_warning(tmp_path):
    run([PYTHON, "-c", LATE, melt_deck(tmp_path, tmp_path / "late")], cwd=tmp_path)
    assert len(stream(tmp_path / "late", "melt.jsonl")) == 3
