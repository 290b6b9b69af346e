"""What the bridges share: atom types from element symbols, a box from three cell vectors."""

import warnings

import numpy as np

from . import ArgumentError, Box, FrameWarning, element_symbols

# Hydrogen's isotopes: OpenMM's element.deuterium and a PDB's element column say D, MDAnalysis
# guesses D from names such as DW; osao's table has neither D nor T, and they look like H.
_ISOTOPES = {"D": "H", "T": "H"}


def types_by_element(symbols, names=(), fixed=False):
    """Atom types 1..K for the distinct element symbols (in order of first appearance), the
    symbol of each type (osao's `element` gives dump image's colours and sizes), the mask of the
    particles drawn (None: all) and the symbols left out, each with its count (for
    left_out_warning). Virtual sites and dummies have no element (a blank symbol) and are not
    drawn; nor are symbols osao's element table lacks (TIP4P's MW, which MDAnalysis guesses as
    DUMMY; ASE's ghost atoms X), which `element` would refuse, and the whole picture with them.
    D and T are drawn as H. `names`: the symbols of types 1, 2, ... already given (a Context
    made before), new symbols coming after them; `fixed`: the Context's `element` line holds
    `names` and no more, so that a symbol outside them is left out too."""
    known = _known()
    names = list(names)
    index = {}
    for k, s in enumerate(names):
        index.setdefault(_symbol(s), k + 1)  # a symbol listed twice: its first type
    types = np.ones(len(symbols), dtype=np.int32)
    mask = np.ones(len(symbols), dtype=bool)
    left_out = {}
    for i, s in enumerate(symbols):
        if not s:
            mask[i] = False
            continue
        s = _symbol(s)
        if s not in index:
            if fixed or s not in known:
                mask[i] = False
                left_out[s] = left_out.get(s, 0) + 1
                continue
            names.append(s)
            index[s] = len(names)
        types[i] = index[s]
    return types, names, (None if mask.all() else mask), left_out


def _symbol(s):
    # An element symbol as osao's table writes it (Cl, not CL or cl); D and T are H.
    s = str(s).strip().capitalize()
    return _ISOTOPES.get(s, s)


def given_elements(settings):
    """The caller's own `element=` list (a list or tuple of symbols, or one string of them), or
    None where the bridge makes the line (not given, or element=None: no elements)."""
    e = settings.get("element")
    if e is None:
        return None
    if hasattr(e, "tolist"):
        e = e.tolist()
    if isinstance(e, str):
        e = e.split()
    elif not isinstance(e, (list, tuple)):
        e = [e]
    return [str(s) for s in e]


def types_by_given_elements(who, symbols, given):
    """types_by_element where the caller listed the elements (element=[...]): type k is the
    k-th element listed, as `element` draws it. An element the atoms hold but the list lacks
    would be drawn as another one (or in osao's colours by type), silently: refused, naming
    it."""
    types, names, mask, left_out = types_by_element(symbols, given)
    missing = names[len(given):]
    if missing:
        counts = {m: 0 for m in missing}
        for sym in symbols:
            if sym and _symbol(sym) in counts:
                counts[_symbol(sym)] += 1
        held = ", ".join(f"{m} ({n} atom{'s' if n > 1 else ''})" for m, n in counts.items())
        raise ArgumentError(
            f"{who}: element={given!r} does not list {held}, which the atoms hold: type k is "
            f"the k-th element listed, so add them (element={given + missing!r}), or pass "
            f"element=None to draw types in osao's colours")
    return types, names, mask, left_out


# The deck's keywords that take a value per atom type (TYPE first), where a bridge's caller may
# write an element symbol for the type: color={"C": "dimgray"}.
PER_TYPE = ("color", "acolor", "diameter", "adiam", "radius", "opacity")


def by_symbol(who, settings, index, what="element"):
    """The settings with each per-type dict's keys that are symbols (color={"C": "dimgray"})
    replaced by their types (`index`: symbol to type; type numbers and ranges such as "2*4" stay
    as they are). A symbol none of the bridge's types is: refused, saying which types there
    are."""
    out = dict(settings)
    if what == "element":
        by = {}
        for n, t in index.items():
            by.setdefault(_symbol(n), t)  # a symbol listed twice: its first type
        index = by
    for keyword in PER_TYPE:
        value = settings.get(keyword)
        if not isinstance(value, dict):
            continue
        mapped = {}
        for key, v in value.items():
            if isinstance(key, str) and key.strip() and not any(c in key for c in "*0123456789"):
                s = _symbol(key) if what == "element" else key.strip()
                if s not in index:
                    have = (", ".join(f"{n} is type {t}" for n, t in index.items())
                            if len(index) <= 12 else "osao's element table, the atomic number's "
                            "type") or "none"
                    raise ArgumentError(
                        f"{who}: {keyword}={{{key!r}: ...}}: no {what} {key!r} among the "
                        f"types drawn ({have}); key by one of them, or by type number")
                key = index[s]
            mapped[key] = v
        out[keyword] = mapped
    return out


def type_map(who, pairs):
    """The line that says which type is which element: `osao.ase: type 1 is C, type 2 is H`
    (as osao-render says `type 1 is N`)."""
    return f"{who}: " + ", ".join(f"type {t} is {n}" for t, n in pairs)


def _known():
    # osao's element table, asked of the library once.
    if _known.symbols is None:
        _known.symbols = frozenset(element_symbols())
    return _known.symbols


_known.symbols = None


def left_out_warning(who, left_out):
    """One FrameWarning naming the symbols of the particles types_by_element left out, if any:
    the run goes on without them (a dummy or a ghost atom is no atom to draw), but not
    silently."""
    if not left_out:
        return
    known = _known()
    parts = []
    for s, n in left_out.items():
        why = ("not among the elements the Context was made with" if s in known
               else "no element in osao's table")
        parts.append(f"{n} particle{'s' if n > 1 else ''} {s!r} ({why})")
    warnings.warn(f"{who}: not drawn: {'; '.join(parts)}", FrameWarning, stacklevel=3)


def cell_box(vectors, periodic=(True, True, True), origin=(0.0, 0.0, 0.0)):
    """osao.Box of a cell whose rows are its edge vectors a, b, c, or None where osao's box
    cannot hold it: no cell (zero vectors), or a cell that is not in LAMMPS's orientation (a along
    x, b in the xy plane), which would take rotating every frame's positions. None frames the
    picture by the particles' bounds."""
    v = np.asarray(vectors, dtype=float).reshape(3, 3)
    if not np.all(np.isfinite(v)) or np.any(np.diag(v) <= 0):
        return None
    if abs(v[0, 1]) > 1e-9 * v[0, 0] or abs(v[0, 2]) > 1e-9 * v[0, 0] or abs(v[1, 2]) > 1e-9 * v[1, 1]:
        return None
    o = [float(c) for c in origin]
    hi = [o[0] + v[0, 0], o[1] + v[1, 1], o[2] + v[2, 2]]
    return Box(o, hi, periodic, (v[1, 0], v[2, 0], v[2, 1]))


def with_elements(settings, names):
    """The settings with `element` for the types' symbols first, so that the caller's own
    `color`, `diameter` or `radius` (later lines) win; the caller's `element` replaces it, and
    element=None leaves it out (default colours by type)."""
    if "element" in settings:  # the caller's, first too (written after diameter=, it won)
        return dict(element=settings["element"],
                    **{k: v for k, v in settings.items() if k != "element"})
    if not names:
        return settings
    return dict(element=names, **settings)


def caller_schedule(who, settings, instead):
    """The settings with `schedule caller` (the bridge's own interval picks the steps drawn). A
    keyword argument `every` would then be read and ignored, drawing every step handed over
    (every MD step with an interval of 1): refused, saying what to write instead, unless the
    caller asks for `schedule` themself."""
    if "schedule" not in settings and settings.get("every") is not None:
        raise ArgumentError(
            f"{who}: every={settings['every']!r} would be ignored, as {instead} picks the steps "
            "drawn (the bridge sets `schedule caller`); drop every=, or pass schedule=\"every\" "
            "as well to draw only the multiples of every among them")
    return dict(settings, schedule=settings.get("schedule", "caller"))


def label_values(who, values, *args):
    """What `values(*args)` gives for the labels' {v_NAME}, checked ({NAME: float}), or None
    without it. A callable that raises, or returns what is no such mapping (an OpenMM Quantity
    without value_in_unit), must not end the run it watches: a FrameWarning names the error and
    the labels show what they showed (the values set last, or '?')."""
    if values is None:
        return None
    from . import _values  # the Context's own check of a mapping
    try:
        return dict(_values(values(*args)))
    except Exception as e:  # the host's code: said, and the run goes on
        warnings.warn(f"{who}: values(...): {type(e).__name__}: {e}; the labels keep the values "
                      "set before", FrameWarning, stacklevel=3)
        return None


def check_values(who, values):
    """Refuses a `values` that is no callable at once, not at the first frame drawn."""
    if values is not None and not callable(values):
        raise ArgumentError(f"{who}: values must be a callable returning {{NAME: number}} for "
                            f"the labels' {{v_NAME}}, not {type(values).__name__}")


def execute(who, context, *args, values=None, **kwargs):
    """context.execute(*args, values=values, **kwargs), where a value osao refuses (a name
    written with v_, for a label's {v_NAME}) gives a FrameWarning and the frame is drawn
    without the values: a bridge must not end the run it watches over a label."""
    try:
        return context.execute(*args, values=values, **kwargs)
    except ArgumentError as e:
        if not values or "osao_set_value" not in str(e):
            raise
        warnings.warn(f"{who}: values(...): {e}; the labels keep the values set before",
                      FrameWarning, stacklevel=3)
        return context.execute(*args, **kwargs)
