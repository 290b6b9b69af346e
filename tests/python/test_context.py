"""osao.Context and osao.Particles: arrays read in place, the stream written, every bad input a
clear exception (or, for what the run survives, an osao.FrameWarning)."""

import os
import signal
import subprocess
import sys
import time
import warnings

import numpy as np
import pytest

import osao
from conftest import PYTHON, lit_fraction, run, same_picture, stream

N = 3000


def lattice(n=N, dtype=np.float64):
    rng = np.random.default_rng(7)
    return (rng.random((n, 3)) * 20).astype(dtype)


def small(tmp_path, **settings):
    settings = dict(dict(every=1, output=str(tmp_path / "f.*.png"), size=(160, 120)), **settings)
    return osao.Context(**settings)


# ---- in place -----------------------------------------------------------------------------


def test_float64_n_by_3_is_read_in_place():
    pos = lattice()
    p = osao.Particles(pos)
    assert p.copies == ()
    a = p.addresses
    assert a["x"] == pos.ctypes.data
    assert (a["y"] - a["x"], a["z"] - a["x"]) == (8, 16)
    assert p.dtype == "float64" and len(p) == N


def test_float32_columns_and_strided_views_are_read_in_place():
    pos = lattice(dtype=np.float32)
    x, y, z = pos[:, 0].copy(), pos[:, 1].copy(), pos[:, 2].copy()
    p = osao.Particles((x, y, z), radii=np.full(N, 0.4, np.float32))
    assert p.copies == () and p.dtype == "float32"
    assert (p.addresses["x"], p.addresses["z"]) == (x.ctypes.data, z.ctypes.data)
    # Positions inside a wider record (x y z vx vy vz per row), every other particle.
    table = np.zeros((2 * N, 6))
    view = table[::2, :3]
    p = osao.Particles(view, types=np.ones(2 * N, np.int32)[::2])
    assert p.copies == () and p.addresses["x"] == table.ctypes.data
    # LAMMPS-like: types int32, scalar float64, mask bool
    p = osao.Particles(lattice(), types=np.ones(N, np.int32), scalar=np.zeros(N),
                       mask=np.ones(N, bool))
    assert p.copies == ()


def test_arrays_osao_cannot_read_as_they_are_are_converted(tmp_path):
    pos = lattice(500)
    big_endian = pos.astype(">f8")
    cases = {
        "big-endian": (osao.Particles(big_endian, types=np.ones(500, ">i4")),
                       ("positions", "types")),
        "broadcast radii": (osao.Particles(pos, radii=np.broadcast_to(0.4, (500,))), ("radii",)),
        "one particle, row stride 0": (osao.Particles(pos[0][None, :]), ()),
        "unaligned": (osao.Particles(np.frombuffer(b"\0" + pos.tobytes(), np.float64, 1500,
                                                   1).reshape(500, 3)), ("positions",)),
    }
    for name, (p, copied) in cases.items():
        assert p.copies == copied, name
    with small(tmp_path) as c:
        with warnings.catch_warnings():
            warnings.simplefilter("error", osao.FrameWarning)  # nothing skipped or refused
            for step, (p, _) in enumerate(cases.values()):
                c.execute(step, 0.0, p)
                assert c.last_report()["particles"] == len(p)
    # The big-endian frame is the native one.
    with small(tmp_path, output=str(tmp_path / "n.*.png")) as c:
        c.execute(0, 0.0, pos, types=np.ones(500, np.int32))
    same_picture(tmp_path / "f.000000000.png", tmp_path / "n.000000000.png")


def test_what_cannot_be_read_in_place_is_converted_once_and_named():
    assert osao.Particles(lattice().astype(np.int64)).copies == ("positions",)
    assert osao.Particles(lattice(), radii=np.ones(N, np.float32)).copies == ("radii",)
    assert osao.Particles(lattice(), types=np.ones(N, np.int64)).copies == ("types",)
    assert osao.Particles(lattice()[::-1]).copies == ("positions",)
    assert osao.Particles([[0, 0, 0], [1, 1, 1]]).copies == ("positions",)
    x = np.zeros(N)
    assert "positions[1] (y)" in osao.Particles((x, np.zeros(N, np.float32), x)).copies


# ---- the stream ---------------------------------------------------------------------------


def test_frames_manifest_and_viewer_page(tmp_path):
    pos = lattice()
    types = (np.arange(N) % 3 + 1).astype(np.int32)
    lines = []
    with small(tmp_path, every=5, on_log=None) as viz:
        assert viz.every == 5
        done = [viz.execute(s, s * 0.5, pos, types=types, box=((0, 0, 0), (20, 20, 20)))
                for s in range(11)]
        assert done == [s % 5 == 0 for s in range(11)]
        viz.flush()  # with a queue, the newest frame may still be on its way
        assert viz.last_frame.endswith("f.000000010.png")
    assert viz.closed
    lines = stream(tmp_path, "f.jsonl")
    assert [l["step"] for l in lines] == [0, 5, 10] and lines[2]["time"] == 5.0
    assert all(l["particles"] == N for l in lines)
    assert (tmp_path / "viewer.html").exists()
    assert lit_fraction(tmp_path / "f.000000010.png") > 0.2


def test_the_same_arrays_give_the_same_picture_every_way(tmp_path):
    pos = lattice()
    ways = {
        "aos": dict(positions=pos),
        "columns": dict(positions=(pos[:, 0].copy(), pos[:, 1].copy(), pos[:, 2].copy())),
        "strided": dict(positions=np.hstack([pos, pos])[:, :3]),
        "particles": dict(positions=osao.Particles(pos)),
    }
    for name, args in ways.items():
        with osao.Context(every=1, output=str(tmp_path / f"{name}.*.png"), size=(160, 120)) as c:
            c.execute(0, 0.0, box=osao.Box((0, 0, 0), (20, 20, 20)), **args)
    for name in ways:  # tolerance 0: the same particles, read in place or copied
        same_picture(tmp_path / "aos.000000000.png", tmp_path / f"{name}.000000000.png")


def test_deck_text_file_and_keyword_arguments(tmp_path):
    deck = tmp_path / "run.deck"
    deck.write_text(f"every 2\noutput {tmp_path}/d.*.png\nsize 64 48\n")
    with osao.Context(str(deck)) as c:
        assert c.every == 2
    with osao.Context(deck, every=3) as c:  # a path, and a keyword argument after it
        assert c.every == 3
    with osao.Context("every 4\n", output=str(tmp_path / "e.*.png"), color={1: "#00ff00"},
                      box=True, size=[64, 48]) as c:
        assert c.every == 4
    assert osao.deck_text(size=(1, 2), box=False).splitlines()[-1] == "box no"
    # A word with a space, quoted: the legend's title (docs/deck.md).
    legend = ("yes", "title", "E (eV)")
    assert osao.deck_text(legend=legend).splitlines()[-1] == 'legend yes title "E (eV)"'
    with osao.Context(output=str(tmp_path / "l.*.png"), size=(64, 48),
                      color_by=("scalar", "viridis", 0, 1), legend=legend):
        pass


def test_triclinic_box_and_mask(tmp_path):
    pos = lattice(500)
    mask = np.zeros(500, bool)
    mask[:100] = True
    with small(tmp_path, box=True) as c:
        c.execute(0, 0.0, pos, mask=mask,
                  box=osao.Box((0, 0, 0), (20, 20, 20), (True, True, False), (4.0, 0.0, 2.0)))
        assert c.last_report()["particles"] == 100


def test_opacity_per_particle(tmp_path):
    pos = lattice(500)
    opacity = np.full(500, 0.5, np.float32)
    opacity[:100] = 0  # not drawn
    opacity[100:200] = -1  # the type's: opaque
    p = osao.Particles(pos, opacity=opacity)
    assert p.copies == () and p.addresses["opacity"] == opacity.ctypes.data
    with small(tmp_path) as c:
        c.execute(0, 0.0, p)
        assert c.last_report()["particles"] == 400
        # float64 is converted; without opacity every particle is drawn again.
        with pytest.warns(osao.FrameWarning, match="none of the 500 particles is drawn"):
            c.execute(1, 0.0, pos, opacity=np.zeros(500))
        assert c.last_report()["particles"] == 0
        c.execute(2, 0.0, pos)
        assert c.last_report()["particles"] == 500
    assert osao.Particles(pos, opacity=np.zeros(500)).copies == ("opacity",)


def test_a_tuple_of_three_lists_is_x_y_and_z(tmp_path):
    # docs/python.md: "only a tuple is three columns". A tuple of three lists was read as
    # rows: four particles of x, y and z lists were a (3, 4) array and an error whose hint said
    # to pass them as a tuple; three particles were drawn transposed, without a word.
    pos = lattice(4)
    x, y, z = (pos[:, k].tolist() for k in range(3))
    p = osao.Particles((x, y, z))
    assert len(p) == 4 and p.dtype == "float64"
    pos3 = lattice(3)
    with pytest.raises(osao.ArgumentError, match=r"could be three particles \(rows\) or x, y "
                       r"and z of three particles \(columns\)"):
        osao.Particles(tuple(pos3[:, k].tolist() for k in range(3)))
    box = osao.Box((0, 0, 0), (20, 20, 20))
    for name, positions in (("array", pos), ("lists", (x, y, z))):
        with osao.Context(every=1, output=str(tmp_path / f"{name}.*.png"), size=(160, 120)) as c:
            c.execute(0, 0.0, positions, box=box)
    same_picture(tmp_path / "array.000000000.png", tmp_path / "lists.000000000.png")


def test_an_on_log_that_cannot_be_called_is_refused_at_once(tmp_path):
    # It was taken, and each frame then raised TypeError: 'int' object is not callable.
    with pytest.raises(osao.ArgumentError, match="on_log must be a callable"):
        small(tmp_path, on_log=5)
    with small(tmp_path) as c:  # its stream was not left open by the refused one
        assert c.execute(0, 0.0, lattice())


# ---- bad input ----------------------------------------------------------------------------


@pytest.mark.parametrize("positions, message", [
    (np.zeros((10, 2)), r"N x 3 array.*\(10, 2\)"),
    (np.zeros((3, 10)), r"tuple\(positions\)"),
    (np.zeros(30), r"N x 3"),
    (np.zeros((10, 3), complex), r"real numbers.*complex"),
    (np.array([["a", "b", "c"]]), r"real numbers"),
    ((np.zeros(10), np.zeros(10), np.zeros(9)), r"10, 10 and 9 elements"),
    ((np.zeros((10, 1)), np.zeros(10), np.zeros(10)), r"each must be 1-D"),
    (object(), r"numpy array"),
    (np.ma.masked_greater(np.arange(30.0).reshape(10, 3), 25),
     r"positions is a numpy masked array with 4 elements masked"),
])
def test_bad_positions(positions, message):
    with pytest.raises(osao.ArgumentError, match=message) as e:
        osao.Particles(positions)
    assert isinstance(e.value, ValueError)


@pytest.mark.parametrize("kw, message", [
    (dict(types=np.ones(9, np.int32)), r"types must be a 1-D array of 10 elements.*\(9,\)"),
    (dict(types=np.ones(10)), r"types must hold integers"),
    (dict(types=np.full(10, 2**40)), r"do not fit a 32-bit atom type"),
    (dict(radii=np.ones((10, 1))), r"radii must be a 1-D array of 10"),
    (dict(scalar=np.ones(11)), r"scalar must be a 1-D array of 10"),
    (dict(mask=np.ones(10, np.float32)), r"mask must hold booleans"),
    (dict(opacity=np.ones(9)), r"opacity must be a 1-D array of 10"),
    (dict(scalar=np.ma.masked_less(np.arange(10.0), 3)),
     r"scalar is a numpy masked array with 3 elements masked.*mask="),
])
def test_bad_per_particle_arrays(kw, message):
    with pytest.raises(osao.ArgumentError, match=message):
        osao.Particles(np.zeros((10, 3)), **kw)


def test_a_masked_array_with_nothing_masked_is_its_data():
    pos = np.ma.masked_array(np.zeros((10, 3)))
    assert len(osao.Particles(pos)) == 10


def test_bad_settings_say_which_argument(tmp_path):
    with pytest.raises(osao.DeckError, match=r"unknown keyword 'zom' at keyword argument "
                       r"zom=2; did you mean 'zoom'") as e:
        small(tmp_path, zom=2)
    assert isinstance(e.value, ValueError) and e.value.status == 2
    with pytest.raises(osao.DeckError, match=r"keyword argument size=\(0, 10\)"):
        small(tmp_path, size=(0, 10))
    with pytest.raises(osao.DeckError, match=r"deck file 'nope.deck' does not exist"):
        osao.Context("nope.deck")
    with pytest.raises(osao.DeckError, match=r"unknown keyword 'evry' at .*run.deck:2:1"):
        (tmp_path / "run.deck").write_text("size 8 8\nevry 2\n")
        osao.Context(tmp_path / "run.deck")


def test_settings_that_would_be_cut_or_expanded_are_refused(tmp_path):
    with pytest.raises(osao.DeckError, match="holds a NUL byte"):
        small(tmp_path, output=str(tmp_path / "a.*.png") + "\0junk")
    with pytest.raises(osao.DeckError, match=r"the deck text holds a NUL byte \(at byte 7\)"):
        osao.Context("every 3\0\nsize 8 8\n")
    with pytest.raises(osao.DeckError, match=r"holds '\$\{', which the deck would replace"):
        small(tmp_path, output="${HOME}/f.*.png")
    # A deck file and keyword arguments: osao reads the file, with its own checks.
    os.mkfifo(tmp_path / "fifo.deck")
    with pytest.raises(osao.DeckError, match=r"is a FIFO \(named pipe\), not a regular file"):
        osao.Context(tmp_path / "fifo.deck", every=2)
    with pytest.raises(osao.DeckError, match="is a character device"):
        osao.Context("/dev/zero", every=2)
    # numpy values are their Python values
    text = osao.deck_text(size=np.array([64, 48]), box=np.True_, zoom=np.float64(1.5))
    assert "size 64 48" in text and "box yes" in text and "zoom 1.5" in text


def test_output_that_cannot_be_written_is_an_os_error(tmp_path):
    (tmp_path / "file").write_text("")
    with pytest.raises(OSError, match="cannot create the output directory") as e:
        osao.Context(output=str(tmp_path / "file" / "f.*.png"))
    assert isinstance(e.value, osao.OutputError)


def test_bad_box_step_and_closed_context(tmp_path):
    c = small(tmp_path)
    with pytest.raises(osao.ArgumentError, match="hi must be >= lo"):
        c.execute(0, 0.0, lattice(), box=((0, 0, 0), (-1, 1, 1)))
    with pytest.raises(osao.ArgumentError, match=r"box must be an osao.Box or \(lo, hi\)"):
        c.execute(0, 0.0, lattice(), box=5)
    with pytest.raises(osao.ArgumentError, match="Box: lo, hi, periodic and tilt each take 3"):
        osao.Box((0, 0), (1, 1))
    with pytest.raises(osao.ArgumentError, match="tilt factors xy xz yz must be finite"):
        osao.Box((0, 0, 0), (1, 1, 1), tilt=(np.nan, 0, 0))
    with pytest.warns(osao.FrameWarning, match="at or beyond 1e30"):  # once a crash
        c.execute(0, 0.0, lattice(), box=((-1e120, 0, 0), (1e120, 10, 10)))
    with pytest.warns(osao.FrameWarning, match="lo == hi on every axis"):
        c.execute(0, 0.0, lattice(), box=((0, 0, 0), (0, 0, 0)))
    c.close()
    c.close()  # a second close does nothing
    with pytest.raises(osao.ArgumentError, match="execute: this context is closed"):
        c.execute(0, 0.0, lattice())
    with pytest.raises(ValueError, match="closed"):
        c.flush()


def test_a_step_osao_cannot_take_is_an_argument_error(tmp_path):
    # docs/python.md: a negative step is an osao.ArgumentError (it was a FrameWarning, and
    # execute said True); a fractional step would have named the file by its floor; one past
    # int64 was pybind11's TypeError.
    with small(tmp_path) as c:
        for step, message in ((-1, "step -1 is negative"), (3.5, "step must be a whole number"),
                              (float("nan"), "step must be a whole number"),
                              (2**70, "step 1180591620717411303424 does not fit")):
            with warnings.catch_warnings():
                warnings.simplefilter("error", osao.FrameWarning)
                with pytest.raises(osao.ArgumentError, match=message):
                    c.execute(step, 0.0, lattice())
        assert c.execute(np.int64(2), 0.0, lattice())
        assert c.execute(3.0, 0.0, lattice())  # a whole float is that step
    assert [l["step"] for l in stream(tmp_path, "f.jsonl")] == [2, 3]


def test_execute_is_false_when_the_frame_is_dropped(tmp_path):
    # "returns True when the step was rendered": a frame dropped under `on_error warn` (here
    # `color_by scalar` without a scalar) was not, though the call goes on (it said True).
    with small(tmp_path, color_by=("scalar", "viridis", 0, 1)) as c:
        with pytest.warns(osao.FrameWarning, match=r"execute\(\.\.\.\) was given no scalar="):
            assert c.execute(0, 0.0, lattice()) is False
        assert c.last_report()["dropped"]
        assert c.execute(1, 0.0, lattice(), scalar=np.linspace(0, 1, N)) is True
    assert [l["step"] for l in stream(tmp_path, "f.jsonl")] == [1]


def test_nan_positions_warn_and_the_frame_is_still_drawn(tmp_path):
    pos = lattice()
    pos[5] = np.nan
    with small(tmp_path) as c:
        with pytest.warns(osao.FrameWarning, match=r"skipped 1 particles: 1 with a NaN"):
            assert c.execute(0, 0.0, pos)
        assert c.last_report()["particles"] == N - 1
        # A caller that wants to stop on it turns the warning into an exception.
        with warnings.catch_warnings():
            warnings.simplefilter("error", osao.FrameWarning)
            with pytest.raises(osao.FrameWarning, match="NaN"):
                c.execute(1, 0.0, pos)
    assert [l["step"] for l in stream(tmp_path, "f.jsonl")] == [0, 1]


def test_a_frame_that_fails_under_abort_raises(tmp_path):
    out = tmp_path / "out"
    with osao.Context(every=1, output=str(out / "f.*.png"), size=(32, 32), on_error="abort",
                      queue=0) as c:
        c.execute(0, 0.0, lattice())
        for f in out.iterdir():
            f.unlink()
        out.rmdir()
        (tmp_path / "out").write_text("now a file")  # the directory cannot come back
        with pytest.raises(osao.OutputError):
            c.execute(1, 0.0, lattice())


# ---- Ctrl-C -------------------------------------------------------------------------------

LOOP = """
import numpy as np, osao, sys
pos = np.random.default_rng(1).random((20000, 3)) * 30
with osao.Context(every=1, output=sys.argv[1] + "/f.*.png", size=(320, 240)) as c:
    for step in range(100000):
        pos += 0.01
        c.execute(step, 0.0, pos)
"""


def test_ctrl_c_leaves_a_valid_stream(tmp_path):
    p = subprocess.Popen([PYTHON, "-c", LOOP, str(tmp_path)], stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while not (tmp_path / "f.000000003.png").exists() and time.time() < deadline:
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode != 0 and "KeyboardInterrupt" in err, err
    lines = stream(tmp_path, "f.jsonl")  # every line whole, every file it names there
    assert len(lines) >= 4
    assert not [f for f in os.listdir(tmp_path) if "osao-tmp" in f]  # no temporary left


# ---- MPI ----------------------------------------------------------------------------------

RANKS = """
import numpy as np, osao, sys
from mpi4py import MPI
comm = MPI.COMM_WORLD
pos = np.random.default_rng(7).random((3000, 3)) * 20
mine = pos[comm.rank::comm.size]  # a strided view of every other particle: still in place
assert osao.Particles(mine).copies == ()
with osao.Context(comm=comm, every=1, output=sys.argv[1] + "/f.*.png", size=(160, 120)) as c:
    c.execute(0, 0.0, mine, box=((0, 0, 0), (20, 20, 20)))
"""


def test_ranks_of_an_mpi4py_communicator_draw_one_picture(tmp_path):
    pytest.importorskip("mpi4py")
    mpiexec = os.environ.get("OSAO_MPIEXEC")
    if not mpiexec:
        pytest.skip("OSAO_MPIEXEC is not set (run through ctest)")
    for ranks in (1, 2):
        run([mpiexec, "--allow-run-as-root", "--oversubscribe", "-n", str(ranks), PYTHON, "-c",
             RANKS, str(tmp_path / str(ranks))], cwd=tmp_path)
    one, two = (tmp_path / f"{r}" / "f.000000000.png" for r in (1, 2))
    same_picture(one, two)  # tolerance 0: the ranks' volumes add up to the same one
    assert stream(tmp_path / "2", "f.jsonl")[0]["particles"] == 3000


def test_a_context_is_used_from_the_thread_that_made_it(tmp_path):
    import threading

    pos = lattice()
    c = small(tmp_path)
    errors = []

    def elsewhere():
        for call in (lambda: c.execute(0, 0.0, pos), c.flush, c.close):
            try:
                call()
            except osao.ArgumentError as e:
                errors.append(str(e))

    t = threading.Thread(target=elsewhere)
    t.start()
    t.join(timeout=60)
    assert len(errors) == 3 and all("another thread than the one that made" in e for e in errors)
    c.execute(0, 0.0, pos)  # still whole in its own thread
    c.close()
    assert [l["step"] for l in stream(tmp_path, "f.jsonl")] == [0]


FREED = """
import gc, threading, warnings, numpy as np, osao, sys
warnings.simplefilter("always")
held = {}
def make():
    held["c"] = osao.Context(every=1, output=sys.argv[1] + "/f.*.png", size=(32, 32))
    held["c"].execute(0, 0.0, np.zeros((4, 3)))
t = threading.Thread(target=make)
t.start()
t.join()
del held["c"]  # freed in the main thread: once an abort in eglMakeCurrent
gc.collect()
print("still here")
"""


def test_a_context_freed_in_another_thread_warns_and_the_process_lives(tmp_path):
    p = run([PYTHON, "-c", FREED, str(tmp_path)], cwd=tmp_path)
    assert "still here" in p.stdout
    assert "freed in another thread than the one that made it" in p.stderr


EXIT = """
import numpy as np, osao, sys
c = osao.Context(every=1, output=sys.argv[1] + "/f.*.png", size=(64, 48), queue=2)
for step in range(3):
    c.execute(step, 0.0, np.zeros((10, 3)))
"""  # no close(): the exit handler writes the frames in flight


def test_frames_in_flight_are_written_at_exit(tmp_path):
    run([PYTHON, "-c", EXIT, str(tmp_path)], cwd=tmp_path)
    assert [l["step"] for l in stream(tmp_path, "f.jsonl")] == [0, 1, 2]


def test_contexts_left_open_are_closed_at_exit_in_the_order_they_were_made(monkeypatch):
    # Two contexts on one communicator, closed in different orders on two ranks, would match
    # each other's collectives: the order must be the ranks' common one, that of making.
    closed = []

    class Made:
        def __init__(self, n):
            self.n = n

        def close(self):
            closed.append(self.n)

    monkeypatch.setattr(osao, "_open", type(osao._open)())
    made = [Made(n) for n in range(64)]
    for m in made:
        osao._track(m)
    osao._close_all()
    assert closed == list(range(64))


def test_color_by_auto_takes_the_bulk_of_the_values_not_an_outlier(tmp_path):
    pos = lattice()
    speed = np.random.default_rng(3).random(N)  # 0 .. 1
    speed[7] = 1000.0  # one fast atom
    lines = []
    with small(tmp_path, color_by=("scalar", "viridis", "auto"), on_log=lines.append) as c:
        c.execute(0, 0.0, pos, scalar=np.zeros(N))  # all one value: the map's middle, no range
        c.execute(1, 0.0, pos, scalar=speed)
        c.execute(2, 0.0, pos, scalar=speed * 2)  # kept from step 1
    found = [l for l in lines if "auto: range" in l]
    assert len(found) == 1 and found[0].startswith("step 1: color_by scalar auto: range"), lines
    lo, hi = (float(v) for v in found[0].split("range ")[1].split(" (")[0].split(" .. "))
    assert 0 <= lo < 0.03 and 0.97 < hi < 1.01, found
    assert "all values" in found[0] and "1000" in found[0]



def test_values_set_what_the_labels_show(tmp_path):
    from PIL import Image

    pos = lattice()
    box = ((0, 0, 0), (20, 20, 20))
    with small(tmp_path, label="T = {v_temp:%.0f} K", ao="off") as viz:
        viz.execute(0, 0.0, pos, box=box, values={"temp": 300})
        viz.execute(1, 0.0, pos, box=box, values={"temp": np.float32(900)})
        viz.execute(2, 0.0, pos, box=box)  # the values set last: 900 again
        with pytest.raises(osao.ArgumentError, match="give the name without v_, 'temp'"):
            viz.execute(3, 0.0, pos, box=box, values={"v_temp": 1})
        for bad, message in (([("temp", 1)], "values must be a mapping"),
                             ({"temp": "hot"}, r"values\['temp'\] must be a real number"),
                             ({3: 1.0}, "the name 3 is no label value's name")):
            with pytest.raises(osao.ArgumentError, match=message):
                viz.execute(4, 0.0, pos, box=box, values=bad)
    frames = [np.asarray(Image.open(tmp_path / f"f.00000000{k}.png").convert("RGB")).astype(int)
              for k in range(3)]
    corner = (slice(0, 20), slice(0, 80))  # the label at the top left
    assert (frames[0][corner] != frames[1][corner]).any()
    assert (frames[1] == frames[2]).all()
    rest = np.ones(frames[0].shape[:2], dtype=bool)
    rest[corner] = False
    assert (frames[0][rest] == frames[1][rest]).all()  # the particles are the same


def test_a_label_value_never_given_warns_once(tmp_path):
    pos = lattice()
    with small(tmp_path, label="T = {v_temp}") as viz:
        with pytest.warns(osao.FrameWarning, match=r"\{v_temp\} has no value and is drawn '\?'"):
            viz.execute(0, 0.0, pos)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            viz.execute(1, 0.0, pos)  # said once


# ---- a host's ways of letting go (session 23's review) -------------------------------------

FORKED = """
import multiprocessing as mp, sys
import numpy as np, osao
out = sys.argv[1]
pos = np.random.default_rng(1).random((200, 3)) * 10
with osao.Context(every=1, output=out + "/parent.*.png", size=(80, 60)) as c:
    c.execute(0, 0.0, pos)  # the parent's OpenMP team: its pool does not survive fork()

def child(i):
    with osao.Context(every=1, output=f"{out}/child{i}.*.png", size=(80, 60)) as k:
        return k.execute(0, 0.0, pos)

with mp.get_context("fork").Pool(2) as pool:
    print(pool.map_async(child, [1, 2]).get(60))
"""


def test_a_forked_child_draws_its_own_frames(tmp_path):
    # Python's multiprocessing forks by default on Linux; a child's Context waited for ever in
    # GNU OpenMP (its thread pool is the parent's). It draws on one thread now.
    done = run([PYTHON, "-c", FORKED, str(tmp_path)], cwd=tmp_path, timeout=120)
    assert "[True, True]" in done.stdout
    for name in ("child1", "child2"):
        assert lit_fraction(tmp_path / f"{name}.000000000.png") > 0.05


AT_EXIT_LOG_RAISES = """
import sys
import numpy as np, osao
out = sys.argv[1]
with open(out + "/progress.txt", "w") as f:
    a = osao.Context(every=1, output=out + "/a.*.png", size=(64, 48), queue=2, log="none",
                     on_log=lambda line: f.write(line + "\\n"))
    b = osao.Context(every=1, output=out + "/b.*.png", size=(64, 48), queue=2, log="none")
    for step in range(2):
        a.execute(step, 0.0, np.zeros((10, 3)))
        b.execute(step, 0.0, np.zeros((10, 3)))
"""  # at exit a's on_log writes to a closed file


def test_an_on_log_that_raises_at_exit_leaves_the_other_contexts_closed(tmp_path):
    done = subprocess.run([PYTHON, "-c", AT_EXIT_LOG_RAISES, str(tmp_path)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert "I/O operation on closed file" in done.stderr
    assert [l["step"] for l in stream(tmp_path, "b.jsonl")] == [0, 1]
    assert not any(n.startswith(".") for n in os.listdir(tmp_path)), os.listdir(tmp_path)


def test_an_on_log_of_its_owner_does_not_keep_the_context_open(tmp_path):
    # on_log=self.method: a cycle through the C++ context, which the collector could not see:
    # the stream stayed open (its lock, a movie never finished) while the process lived.
    import gc

    seen = []

    class Owner:
        def __init__(self):
            self.viz = small(tmp_path, on_log=self.said, queue=2,
                             movie=(str(tmp_path / "f.mp4"), "fps", 10))

        def said(self, line):
            seen.append(line)

    o = Owner()
    for step in range(3):
        o.viz.execute(step, 0.0, lattice(200))
    del o
    gc.collect()
    assert (tmp_path / "f.mp4").exists()
    assert not (tmp_path / ".f.jsonl.lock").exists()
    # The lines said as it closes (the frames in flight, the summary) still reach the handler.
    assert any("3 frames written" in line for line in seen), seen


def test_a_context_the_collector_frees_in_another_thread_is_closed_by_its_own(tmp_path):
    # Python collects cycles in whichever thread allocates; there osao cannot close a context
    # whose GL context is current in its own thread. Its thread closes it at its next call.
    import gc
    import threading

    class Run:
        def __init__(self):
            self.viz = small(tmp_path, movie=(str(tmp_path / "f.mp4"), "fps", 10))
            self.viz.run = self

    gc.disable()
    try:
        r = Run()
        for step in range(3):
            r.viz.execute(step, 0.0, lattice(200))
        del r
        t = threading.Thread(target=gc.collect)
        t.start()
        t.join()
    finally:
        gc.enable()
    with small(tmp_path) as again:  # the same pattern: refused while the first held it
        again.execute(3, 0.0, lattice(200))
    assert (tmp_path / "f.mp4").exists()
    assert [l["step"] for l in stream(tmp_path, "f.jsonl")] == [0, 1, 2, 3]


MAKING = """
import gc, sys, threading, time, numpy as np, osao
made, stop = [0], threading.Event()
def make():
    while not stop.is_set():  # osao_initialize runs without the GIL: the main thread collects
        with osao.Context(every=1, output=sys.argv[1] + "/f.*.png", size=(32, 32), log="none") as c:
            c.execute(made[0], 0.0, np.zeros((4, 3)))
        made[0] += 1
t = threading.Thread(target=make)
t.start()
end = time.time() + 2
while time.time() < end:
    gc.collect()
stop.set()
t.join()
print("made", made[0])
"""


def test_a_collection_while_another_thread_makes_a_context_does_not_crash(tmp_path):
    # The collector visits the _Context whose constructor has not returned; looking its Context
    # up through py::cast gave an uninitialised one (pybind11 allocates a value it lacks), whose
    # garbage handler was visited: SIGSEGV, within the first few contexts.
    p = run([PYTHON, "-c", MAKING, str(tmp_path)], cwd=tmp_path, timeout=120)
    assert int(p.stdout.split()[-1]) >= 2, p.stdout


# A daemon thread drawing while the main thread ends: at an osao call's end Python ended it as it
# took the GIL back (pthread_exit's unwinding through gil_scoped_release's noexcept destructor:
# "terminate called without an active exception", SIGABRT), and the interpreter's last
# collection crashed on the Context it was making (SIGSEGV: the test above makes that one
# certain). Now the thread closes its stream at its call and leaves it with SystemExit.
DAEMON = """
import sys, threading, numpy as np, osao
out, where = sys.argv[1], sys.argv[2]
drawn = threading.Event()
def draw():
    pos = np.random.default_rng(1).random((3000, 3)) * 20
    step = 0
    if where == "execute":  # one stream, frame after frame, and its movie
        with osao.Context(every=1, output=out + "/f.*.png", size=(160, 120),
                          movie=(out + "/f.mp4", "fps", 10)) as c:
            while True:
                c.execute(step, 0.0, pos)
                step += 1
                drawn.set()
    while True:  # "initialize": a stream made, drawn once and closed, again and again
        with osao.Context(every=1, output=out + "/f.*.png", size=(160, 120)) as c:
            c.execute(step, 0.0, pos)
        step += 1
        drawn.set()
threading.Thread(target=draw, daemon=True).start()
drawn.wait(60)
sys.exit(3)
"""


def test_exit_with_a_daemon_thread_inside_osao_is_clean(tmp_path):
    from PIL import Image

    for k in range(3):  # without the fix each run failed more often than not
        for where in ("execute", "initialize"):
            d = tmp_path / f"{where}{k}"
            d.mkdir()
            p = subprocess.run([PYTHON, "-c", DAEMON, str(d), where], capture_output=True,
                               text=True, timeout=120)
            assert p.returncode == 3, f"{where}: exit {p.returncode}\n{p.stderr[-3000:]}"
            assert "terminate called" not in p.stderr and "Fatal Python" not in p.stderr
            assert stream(d, "f.jsonl")  # every line whole, every file it names there
            for png in d.glob("f.*.png"):
                Image.open(png).load()  # whole
            # The thread closed its stream: no lock, no temporary (the movie's neither)
            assert not [n for n in os.listdir(d) if n.startswith(".")], os.listdir(d)
            if where == "execute":
                assert (d / "f.mp4").stat().st_size > 0


FORK_CHILD = """
import os, sys, threading, time, numpy as np, osao
out = sys.argv[1]
drawn = threading.Event()
def draw():
    pos = np.random.default_rng(1).random((3000, 3)) * 20
    with osao.Context(every=1, output=out + "/f.*.png", size=(160, 120), log="none") as c:
        for step in range(1000000):
            c.execute(step, 0.0, pos)
            drawn.set()
threading.Thread(target=draw, daemon=True).start()
drawn.wait(60)
children = []
for k in range(4):  # forked while the thread is (most often) inside a frame
    sys.stdout.flush()
    pid = os.fork()
    if pid == 0:
        sys.exit(0)  # the exit handler runs in the child
    children.append(pid)
    time.sleep(0.01)
for pid in children:
    t = time.monotonic()
    _, status = os.waitpid(pid, 0)
    print(os.waitstatus_to_exitcode(status), round(time.monotonic() - t, 2))
sys.exit(3)
"""


# A child forked while another thread draws, which then exits: it waited 30 s for the parent's
# thread's call (the exit's count of calls in progress was the parent's), and said that thread
# was still inside osao.
def test_a_forked_child_of_a_drawing_process_exits_at_once(tmp_path):
    p = subprocess.run([PYTHON, "-c", FORK_CHILD, str(tmp_path)], capture_output=True, text=True,
                       timeout=200)
    assert p.returncode == 3, p.stderr[-3000:]
    assert "still inside an osao call" not in p.stderr, p.stderr[-3000:]
    for line in p.stdout.split("\n")[:4]:
        code, seconds = line.split()
        assert code == "0" and float(seconds) < 10, p.stdout


def test_a_carriage_return_or_other_control_character_in_a_value_is_refused(tmp_path):
    for value in ("Run42\rat\rbottom", "a\x1bb", "a\x7f"):
        with pytest.raises(osao.DeckError, match="carriage return|control character"):
            small(tmp_path, label=value)
    with pytest.raises(osao.ArgumentError, match="comm must be an mpi4py communicator"):
        small(tmp_path, comm=1)
    with small(tmp_path) as c, pytest.raises(osao.ArgumentError, match="time must be a number"):
        c.execute(0, "1 ps", lattice(10))


def test_a_keyword_name_or_deck_path_that_cannot_be_written_says_so(tmp_path):
    with pytest.raises(osao.DeckError, match="is no deck keyword"):
        small(tmp_path, **{"size 8 8\nzoom": 2})
    deck = tmp_path / 'a"b.deck'
    deck.write_text("size 32 32\n")
    with pytest.raises(osao.DeckError, match="the deck file path .* cannot be written"):
        osao.Context(str(deck), output=str(tmp_path / "f.*.png"))


# ---- bonds, and what a closed Context still tells ----------------------------------------


def bond_row(tmp_path, name, bonds=None, **settings):
    """Three atoms in a row, 3 apart (a gap of 2.4 between neighbours), across the picture
    (y is across at view 0 0) with `bond atom 0.3`; the picture as an array."""
    from PIL import Image

    pos = np.array([[0.0, 0, 0], [0, 3, 0], [0, 6, 0]])
    with osao.Context(output=str(tmp_path / f"{name}.*.png"), size=(240, 80), ao="off",
                      view=(0, 0), zoom="fit", diameter=0.6, bond=("atom", 0.3), schedule="caller",
                      log="none", **settings) as c:
        assert c.draws_bonds
        assert c.execute(0, 0.0, pos, bonds=bonds) is True
    return np.asarray(Image.open(tmp_path / f"{name}.000000000.png").convert("RGB")).astype(int)


def test_bonds_from_python_are_drawn(tmp_path):
    # `bond atom 0.3` with execute() drew no bonds and said nothing: execute had no way to hand
    # them over (osao_execute_bonded). Now bonds= draws them, between the atoms given only.
    with pytest.warns(osao.FrameWarning, match=r"given no bonds= .*none are drawn \(said once\)"):
        none = bond_row(tmp_path, "none")
    one = bond_row(tmp_path, "one", bonds=np.array([[0, 1]]))
    lit = lambda a: a.sum(axis=2) > 0  # noqa: E731
    gained = lit(one) & ~lit(none)
    columns = np.flatnonzero(gained.any(axis=0))
    assert len(columns) > 10  # the bond, between the first two atoms: the left half only
    assert columns.max() < 120 and not (lit(none)[:, columns].any(axis=0)).all()
    assert (one[:, 120:] == none[:, 120:]).all()
    # a list, int64, bond types, an osao.Bonds built once: the same picture
    same = bond_row(tmp_path, "same", bonds=osao.Bonds([[0, 1], [1, 2]], [1, 0]))
    assert (same == one).all()


def test_bonds_osao_cannot_take_are_refused(tmp_path):
    with small(tmp_path, bond=("atom", 0.3)) as c:
        with pytest.raises(osao.ArgumentError, match=r"bonds\[1\] = \(1, 3000\): 3000 is no "
                           r"particle index"):
            c.execute(0, 0.0, lattice(), bonds=[[0, 1], [1, N]])
        with pytest.raises(osao.ArgumentError, match="bonds must be an M x 2 array"):
            c.execute(0, 0.0, lattice(), bonds=np.zeros((4, 3), np.int32))
        with pytest.raises(osao.ArgumentError, match="bond_types must be a 1-D array of 2"):
            c.execute(0, 0.0, lattice(), bonds=[[0, 1], [1, 2]], bond_types=[1])
        with pytest.raises(osao.ArgumentError, match="bond_types without bonds"):
            c.execute(0, 0.0, lattice(), bond_types=[1])
        with pytest.raises(osao.ArgumentError, match="bonds must hold integers"):
            c.execute(0, 0.0, lattice(), bonds=np.zeros((2, 2)))
        with warnings.catch_warnings():
            warnings.simplefilter("error", osao.FrameWarning)  # bonds given: no note
            assert c.execute(1, 0.0, lattice(), bonds=np.empty((0, 2), np.int32))
            # numpy's empty arrays are float64: no bonds all the same (a bridge's function of
            # the atoms may return one on a frame without bonds)
            assert c.execute(2, 0.0, lattice(), bonds=np.empty((0, 2)))
    assert not small(tmp_path, output=str(tmp_path / "g.*.png")).draws_bonds


def test_last_frame_is_readable_after_close(tmp_path):
    # It raised "this context is closed"; with a queue the last frames are written at close.
    c = small(tmp_path, queue=2)
    for step in range(3):
        c.execute(step, 0.0, lattice())
    c.close()
    assert c.last_frame == str(tmp_path / "f.000000002.png")
    assert os.path.exists(c.last_frame)


def test_a_stream_still_open_in_this_process_says_to_close_it(tmp_path):
    # A notebook cell run again: `viz = osao.Context(output=same)` while the first is open.
    first = small(tmp_path)
    with pytest.raises(osao.OutputError, match=r"from Python: close\(\) the osao.Context still "
                       r"open, or make each in a `with osao.Context"):
        small(tmp_path)
    first.close()
    small(tmp_path).close()  # closed: the stream is free again
