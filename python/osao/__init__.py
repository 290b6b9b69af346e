"""osao: in-situ ambient-occlusion images of molecular dynamics, from Python.

    import osao
    with osao.Context(every=10, output="frames/md.*.png", size=(640, 480)) as viz:
        for step in range(n):
            ...                                        # the simulation's step
            viz.execute(step, step * dt, positions, types=types, box=((0, 0, 0), (L, L, L)))

Arrays are read where they are (numpy, float32 or float64, N x 3 or three 1-D arrays, any
strides); `osao.Particles(...).copies` names any that had to be converted. Settings are the
deck's keywords (docs/deck.md), as keyword arguments or deck text. Bridges: osao.lammps
(fix osao in LAMMPS's Python module), osao.ase, osao.openmm, osao.mdanalysis.
"""

import atexit
import itertools
import numbers
import os
import sys
import threading
import warnings
import weakref

from ._osao import (
    ArgumentError,
    Bonds,
    Box as _Box,
    DeckError,
    Error,
    FrameWarning,
    GLError,
    InternalError,
    MPIError,
    OutputError,
    Particles,
    NO_MPI,
    _Context,
    _exit_begins,
    _exit_waits,
    element_symbols,
)

__all__ = [
    "Context", "Particles", "Bonds", "Box", "Error", "DeckError", "ArgumentError", "GLError",
    "OutputError", "MPIError", "InternalError", "FrameWarning", "deck_text",
    "element_symbols",
]


def Box(lo, hi, periodic=(True, True, True), tilt=(0.0, 0.0, 0.0)):
    """The simulation box: corners lo and hi; a triclinic cell as LAMMPS stores it (lo, hi are
    boxlo, boxhi; tilt is xy, xz, yz: edges (hi-lo)x, (xy, (hi-lo)y, 0), (xz, yz, (hi-lo)z))."""
    return _Box([float(v) for v in lo], [float(v) for v in hi],
                [bool(v) for v in periodic], [float(v) for v in tilt])


def _word(value):
    """One deck value: quoted where it holds a space or a '#' (which starts a comment)."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return repr(value)
    text = str(value)
    for bad, why in (('"', "a double quote (deck values cannot hold one)"),
                     ("\n", "a line break"), ("\0", "a NUL byte"),
                     ("\r", "a carriage return (the deck splits words at it)"),
                     ("${", "'${', which the deck would replace from the environment (build the "
                            "value in Python instead)")):
        if bad in text:
            raise DeckError(f"the setting value {text!r} holds {why}")
    control = next((c for c in text if (ord(c) < 32 and c != "\t") or c == "\x7f"), None)
    if control is not None:
        raise DeckError(f"the setting value {text!r} holds a control character (byte "
                        f"{ord(control)}), which a deck cannot hold")
    if text == "" or any(c in text for c in ' \t#&'):
        return f'"{text}"'
    return text


def _words(value):
    if hasattr(value, "tolist"):  # numpy arrays and scalars: their Python values
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return [w for v in value for w in _words(v)]
    return [_word(value)]


def deck_text(deck=None, **settings):
    """The deck osao reads: `deck` (text) first, then one line per keyword argument, each named
    in error messages by the argument it came from. A dict value gives one line per item
    (color={1: "red", 2: "#00ff00"} is `color 1 red` and `color 2 "#00ff00"`); a list or tuple
    is the words of one line; True and False are yes and no; None leaves the keyword out."""
    lines = [deck] if deck else []
    for keyword, value in settings.items():
        if not keyword.isidentifier():  # **{"size 8 8\nzoom": 2} was blamed on another argument
            raise DeckError(f"{keyword!r} is no deck keyword (a keyword argument's name is one "
                            f"word, as `zoom` or `color_by`)")
        if value is None:
            continue
        items = value.items() if isinstance(value, dict) else [((), value)]
        for key, v in items:
            words = [keyword] + _words(key) + _words(v)
            line = " ".join(words)
            lines.append(f'#line 0 "keyword argument {keyword}={_quote_free(v)}"\n{line}')
    return "\n".join(lines) + "\n"


def _quote_free(value):
    return repr(value).replace('"', "'")


def _values(values):
    """The labels' values as (name, number) pairs: a mapping of names (as in {v_NAME}, without
    v_) to real numbers (numpy scalars, 0-d arrays)."""
    if values is None:
        return []
    if not hasattr(values, "items"):
        raise ArgumentError(f"values must be a mapping of names to numbers ({{'temp': 300.0}}), "
                            f"not {type(values).__name__}")
    pairs = []
    for name, value in values.items():
        if not isinstance(name, str) or not name or "\0" in name or "}" in name or ":" in name:
            raise ArgumentError(f"values: the name {name!r} is no label value's name (NAME of a "
                                "label's {v_NAME}: a non-empty str without '}', ':' or NUL)")
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise ArgumentError(f"values[{name!r}] must be a real number, not {value!r}") from None
        pairs.append((name, number))
    return pairs


def _step(step):
    """The step as osao takes it (a file name and a manifest line): a whole number, 0 or more,
    within int64 (numpy integers and whole floats are that number)."""
    try:
        value = int(step)
    except (TypeError, ValueError, OverflowError):
        value = None
    if value is None or value != step:
        raise ArgumentError(f"step must be a whole number, not {step!r}")
    if value < 0:
        raise ArgumentError(f"step {value} is negative: frames are numbered by the simulation's "
                            "step, 0 or more")
    if value >= 2**63:
        raise ArgumentError(f"step {value} does not fit a 64-bit step number")
    return value


# The open contexts by the order they were made: closed in that order at exit, the same on every
# rank (a set's order follows addresses, which differ between processes, and two contexts on one
# communicator closed in different orders would match each other's collectives).
_open = weakref.WeakValueDictionary()
_made = itertools.count()


def _close_all():
    # Frames in flight are written and the manifest closed even when a script ends without
    # close() (or by an exception). Every one: an on_log that raises at one's summary (its file
    # closed by then) leaves the others to close, and is raised after them.
    failed = []
    for ctx in list(_open.values()):  # a dict's order: the order made
        try:
            ctx.close()
        except Error:  # made in another thread: its GL context cannot be closed from here
            pass
        except BaseException as e:  # noqa: B036 (KeyboardInterrupt too: the others still close)
            failed.append(e)
    _close_orphans()
    if failed:
        raise failed[0]


# At exit, how long the other threads' osao calls are waited for (a frame takes milliseconds,
# closing a movie seconds), and how long a thread between two calls has to come to its next.
_EXIT_LIMIT = 30.0
_EXIT_GRACE = 0.25


def _at_exit():
    # Threads still running (daemon threads) close their own contexts at their osao call in
    # progress or at their next one, which raises SystemExit there (module.cpp, "exit while
    # other threads are inside osao"): Python ended them where they took the GIL back, which
    # aborted the process.
    _exit_begins()
    try:
        _close_all()
    finally:
        _exit_waits(_EXIT_LIMIT, _EXIT_GRACE)


# Contexts freed by the garbage collector in another thread than the one that made them (Python
# collects cycles in whichever thread allocates): their GL context is current in their own
# thread, which closes them at its next osao call, or at exit. They were left open: the lock, the
# movie's temporary and the frames in flight left behind, the pattern refused for the process's
# life. No lock: __del__ may run inside a collection that this very code's allocations start
# (a lock held here deadlocked it); list.append and list.pop are atomic. Keyed by the Thread
# object, not its ident, which a later thread may be given again.
_orphans = []  # (threading.Thread, _Context)


def _close_orphans():
    if not _orphans:
        return
    me = threading.current_thread()
    mine, others = [], []
    while True:
        try:
            thread, c = _orphans.pop()
        except IndexError:
            break
        (mine if thread is me else others).append((thread, c))
    _orphans.extend(o for o in others if o[0].is_alive())  # a thread that ended: never closed
    for _, c in mine:
        try:
            c.close()
        except Exception as e:
            warnings.warn(f"osao: closing a Context the garbage collector freed in another "
                          f"thread: {e}", RuntimeWarning, stacklevel=2)


def _register_exit():
    # Registered as the first Context is made (before osao_initialize: a thread inside that
    # one at exit is waited for too), after mpi4py (if any) registered MPI_Finalize: exit
    # handlers run last-registered first, so the collective closes come before MPI ends.
    if not getattr(_register_exit, "registered", False):
        atexit.register(_at_exit)
        _register_exit.registered = True


def _track(ctx):
    ctx._made = next(_made)
    _open[ctx._made] = ctx


def _hint_open_stream(error, output):
    """A Context refused because a Context of this process still writes the stream (a notebook
    cell run again, its variable rebound but the old Context still open): the message says how
    to mend it."""
    if output is None:
        return
    for ctx in list(_open.values()):
        try:
            if ctx.closed or not _same_stream(ctx.output, output):
                continue
        except Error:  # another thread's
            continue
        hint = (" (from Python: close() the osao.Context still open, or make each in a "
                "`with osao.Context(...) as viz:` block, which closes it at the block's end)")
        error.args = (str(error) + hint,) + error.args[1:]
        return


def _interval(who, interval, name="interval"):
    """A bridge's interval in steps: a whole number, 1 or more (numpy integers too). Every
    bridge refuses the same values with the same words (2.5 was taken as 2 by one, 0 passed to
    ASE by another)."""
    if isinstance(interval, bool) or not isinstance(interval, numbers.Integral) or interval < 1:
        raise ArgumentError(f"{who}: {name} must be a whole number of steps, 1 or more, not "
                            f"{interval!r}")
    return int(interval)


def _same_stream(a, b):
    # Two output patterns that name one stream: the same directory and name before the '*'.
    def key(pattern):
        d, f = os.path.split(os.path.abspath(os.fspath(pattern)))
        return os.path.realpath(d), f.split("*")[0]
    try:
        return key(a) == key(b)
    except (TypeError, ValueError, OSError):
        return False


class Context:
    """One image stream (osao_initialize ... osao_finalize).

    deck: deck text, or the path of a deck file (str or os.PathLike). comm: an mpi4py
    communicator (collective, as in C); None without MPI. on_log: called with each progress
    line on rank 0. settings: deck keywords (every=10, size=(640, 480), ao="vertex_cones").

    Errors raise osao.Error's kinds (DeckError and ArgumentError are ValueErrors, OutputError an
    OSError). With the deck's `on_error warn` (the default) a frame that fails, or particles
    left out of one, give an osao.FrameWarning and the run goes on; `on_error abort` raises.
    """

    def __init__(self, deck=None, comm=None, *, on_log=None, **settings):
        deck_file = None
        if isinstance(deck, os.PathLike) or (
                isinstance(deck, str) and deck and "\n" not in deck and os.path.exists(deck)):
            deck_file, deck = os.fspath(deck), None
        elif deck is not None and not isinstance(deck, str):
            raise ArgumentError(f"deck must be deck text or a file path, not {type(deck).__name__}")
        elif isinstance(deck, str) and deck.strip() and not any(c.isspace() for c in deck.strip()):
            raise DeckError(f"the deck file '{deck}' does not exist (deck text needs a keyword "
                            "and a value: 'every 10')")
        if deck_file and settings:
            # osao reads the file (its checks: a regular file, at most 1 MiB), then the settings
            try:
                deck, deck_file = f"deck {_word(deck_file)}", None
            except DeckError:
                raise DeckError(f"the deck file path {deck_file!r} cannot be written on a deck's "
                                f"`deck` line (it holds a double quote, a line break or '${{'), "
                                f"which keyword arguments beside it need: rename the file, or "
                                f"pass its text as deck") from None
        if on_log is not None and not callable(on_log):
            # Checked before the stream is opened: called at each frame, it would fail them all
            # with a TypeError that does not say it is on_log's.
            raise ArgumentError(f"on_log must be a callable taking one line (str), not "
                                f"{type(on_log).__name__}")
        text = None if deck_file else deck_text(deck, **settings)
        if comm is not None and not hasattr(comm, "py2f"):
            raise ArgumentError(f"comm must be an mpi4py communicator (MPI.COMM_WORLD) or None, "
                                f"not {type(comm).__name__}")
        fortran_comm = NO_MPI if comm is None else comm.py2f()
        _close_orphans()
        _register_exit()
        self._thread = threading.current_thread()
        try:
            self._c = _Context(None if deck_file is None else os.fsencode(deck_file),
                               None if text is None else text.encode("utf-8", "surrogateescape"),
                               fortran_comm)
        except Error as e:
            _hint_open_stream(e, settings.get("output"))
            raise
        if on_log is not None:
            self._c.set_log(on_log)  # seen by the garbage collector (module.cpp)
        self._notes = []  # the bridges' own lines (the type-element map)
        self._draws_bonds = self._c.draws_bonds()
        self._no_bonds_said = False
        self._rank0 = comm is None or comm.Get_rank() == 0
        _track(self)

    def execute(self, step, time, positions, types=None, radii=None, scalar=None, box=None,
                mask=None, opacity=None, values=None, bonds=None, bond_types=None):
        """Renders `step` if the deck asks for it; True if a frame was done, False if skipped.
        positions: N x 3, or (x, y, z); or an osao.Particles. box: osao.Box, (lo, hi) or None
        (the particles' bounds frame the picture). opacity: per particle, 0 (not drawn) to 1
        (opaque), negative: the type's (the deck's `opacity TYPE A`). values: {NAME: number},
        what the labels' {v_NAME} show from this frame on (`label "T = {v_temp:%.0f} K"`:
        values={"temp": 300.0}). bonds: M x 2 particle indices (0-based), drawn as the deck's
        `bond` says; bond_types: a type per bond (1-based, `bcolor`), or an osao.Bonds."""
        if isinstance(positions, Particles):
            if any(a is not None for a in (types, radii, scalar, mask, opacity)):
                raise ArgumentError("pass types, radii, scalar, mask and opacity to osao.Particles")
            particles = positions
        else:
            particles = Particles(positions, types, radii, scalar, mask, opacity)
        if box is not None and not isinstance(box, _Box):
            try:
                lo, hi = box
            except (TypeError, ValueError):
                raise ArgumentError("box must be an osao.Box or (lo, hi), each 3 numbers") from None
            box = Box(lo, hi)
        try:
            time = float(time)
        except (TypeError, ValueError):
            raise ArgumentError(f"time must be a number (the simulation's time, as the labels' "
                                f"{{time}} shows it), not {time!r}: a unit-bearing time needs its "
                                f"value, e.g. t.value_in_unit(unit.picosecond)") from None
        if bonds is not None and not isinstance(bonds, Bonds):
            bonds = Bonds(bonds, bond_types)
        elif bond_types is not None:
            raise ArgumentError("bond_types without bonds: pass bonds=, an M x 2 array of "
                                "particle indices, as well" if bonds is None else
                                "bond_types beside an osao.Bonds: pass them to osao.Bonds")
        elif bonds is None and self._draws_bonds and not self._no_bonds_said:
            self._no_bonds_said = True
            warnings.warn("the deck's `bond` draws bonds, but execute(...) was given no bonds= "
                          "(an M x 2 array of particle indices): none are drawn (said once)",
                          FrameWarning, stacklevel=2)
        _close_orphans()
        return self._c.execute(_step(step), time, particles, box, _values(values), bonds)

    def flush(self):
        """Waits until every frame handed over is written. Collective."""
        _close_orphans()
        self._c.flush()

    def close(self):
        """Writes the frames in flight, closes the stream (and the movie). Collective; a second
        close does nothing."""
        _close_orphans()
        _open.pop(getattr(self, "_made", None), None)
        self._c.close()

    @property
    def closed(self):
        return self._c.closed

    # The settings as the whole deck left them (osao_query.h), typed.
    @property
    def output(self):
        """The file pattern with `format` applied; "none" for `output none`."""
        return self._c.output()

    @property
    def log(self):
        """`log`: "screen", "host", "none" or a file name."""
        return self._c.log()

    @property
    def color_by(self):
        """`color_by`'s quantity; "" if off."""
        return self._c.color_by()

    @property
    def every(self):
        """`every N`: the interval in steps."""
        return self._c.every()

    @property
    def view(self):
        """`view THETA PHI` in degrees, as a tuple."""
        return self._c.view()

    @property
    def ao_periodic(self):
        """True for `ao_periodic yes`."""
        return self._c.ao_periodic()

    @property
    def notes(self):
        """How `dump image` keywords were read, one string a line; then what the bridges noted
        (which type is which element)."""
        return self._c.notes().splitlines() + self._notes

    def _say(self, line):
        """A line of a bridge's own, said once: in `notes`, to on_log, and on the screen where
        the deck's `log` is the screen (rank 0 only, as osao's lines)."""
        self._notes.append(line)
        if not self._rank0:
            return
        if self.log == "screen":
            print(line, flush=True)  # where osao prints its own lines
        self._c.say(line)

    @property
    def draws_bonds(self):
        """True where the deck's `bond` draws bonds (execute's bonds= then has something to
        draw)."""
        return self._draws_bonds

    def type_radius(self, atom_type):
        """The radius the settings give atom type `atom_type`; 0 if none."""
        return self._c.type_radius(atom_type)

    @property
    def highest_type(self):
        """The highest atom type the settings name by number (0 if none) and where."""
        return self._c.highest_type()

    @property
    def last_frame(self):
        """The file the last frame written went to ("" if none; rank 0 only); after close(),
        the stream's last frame."""
        return self._c.last_frame()

    def last_report(self):
        """What the last rendered step did: step, status, dropped, particles, file, frames,
        failures, seconds."""
        return self._c.last_report()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __del__(self):
        c = getattr(self, "_c", None)
        if c is None or c.closed:
            return
        owner = getattr(self, "_thread", None)
        if owner is not None and owner is not threading.current_thread():
            if owner.is_alive():  # closed by its own thread (_close_orphans)
                _orphans.append((owner, c))
            return  # else its thread has ended: the C++ side says it cannot be closed
        try:
            c.close()
        except Exception:
            pass
