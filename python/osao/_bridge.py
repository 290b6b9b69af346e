"""What the bridges share: atom types from element symbols, a box from three cell vectors."""

import numpy as np

from . import Box


def types_by_element(symbols):
    """Atom types 1..K for the distinct element symbols (in order of first appearance), the
    symbol of each type (osao's `element` gives dump image's colours and sizes), and the mask of
    particles that have an element (virtual sites and dummies have none and are not drawn)."""
    names = []
    index = {}
    types = np.zeros(len(symbols), dtype=np.int32)
    mask = np.ones(len(symbols), dtype=bool)
    for i, s in enumerate(symbols):
        if not s:
            mask[i] = False
            types[i] = 1
            continue
        s = str(s).strip().capitalize()
        if s not in index:
            names.append(s)
            index[s] = len(names)
        types[i] = index[s]
    return types, names, (None if mask.all() else mask)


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
    if not names or "element" in settings:
        return settings
    return dict(element=names, **settings)
