"""osao for MDAnalysis: a Universe's trajectory (any format MDAnalysis reads) as an osao stream.

    import MDAnalysis as mda, osao.mdanalysis
    u = mda.Universe("conf.gro", "traj.xtc")
    osao.mdanalysis.render(u, output="frames/traj.*.png", size=(800, 600))

Types follow the elements (the topology's, else guessed from the atom names as MDAnalysis
does), drawn as `element` gives them (first seen, first type; with element=[...] the k-th
listed is type k); a topology with neither (a LAMMPS data file) gives a type per atom type (its
number where the types are numbers). The per-type settings take symbols (color={"C": "dimgray"})
and which type is which is said once. The topology's bonds (Universe.bonds: a PSF's, a PDB's
CONECT, guess_bonds=True) are drawn where the deck's `bond` asks for bonds. The positions of
the whole Universe are read in place (float32, Angstrom); a selection's are MDAnalysis's copy.
The step is the frame's index in the trajectory (files written by MDAnalysis, or converted,
often carry step 0 on every frame); the time is the frame's, in ps.
"""

import numpy as np

from . import ArgumentError, Context, FrameWarning, _interval
from ._bridge import (by_symbol, caller_schedule, cell_box, check_values, execute, given_elements,
                      label_values, left_out_warning, type_map, types_by_element,
                      types_by_given_elements, with_elements)


def _element_guesser():
    """MDAnalysis's guess of an element from an atom name. It moved to MDAnalysis.guesser in
    2.8, which deprecates MDAnalysis.topology.guessers (gone in 3.0); older releases have only
    the latter."""
    try:
        from MDAnalysis.guesser.default_guesser import DefaultGuesser
    except ImportError:
        from MDAnalysis.topology.guessers import guess_atom_element

        return guess_atom_element
    return DefaultGuesser(None).guess_atom_element


def elements_of(atoms):
    """The element symbol of each atom: the topology's, guessed from the names where it has none
    (or a blank one), or None where there are neither (a LAMMPS data file: types only)."""
    guess_atom_element = _element_guesser()
    try:
        names = list(atoms.names)
    except AttributeError:  # MDAnalysis's NoDataError is one
        names = None
    try:
        symbols = [str(e) for e in atoms.elements]
    except AttributeError:
        symbols = [""] * len(atoms)
    if names is None and not all(symbols):
        return None
    return [s if s else guess_atom_element(n) for s, n in zip(symbols, names or symbols)]


def render(universe, select=None, start=None, stop=None, step=None, deck=None, comm=None, *,
           values=None, **settings):
    """Draws each frame of universe.trajectory[start:stop:step] (of the atoms `select` picks,
    an MDAnalysis selection string); returns the number of frames rendered. values(ts): the
    labels' {v_NAME} for the frame ts ({"t_ns": ts.time / 1000})."""
    who = "osao.mdanalysis.render"
    check_values(who, values)
    if step is not None:
        step = _interval(who, step, "step")
    atoms = universe.atoms if select is None else universe.select_atoms(select)
    if len(atoms) == 0:
        raise ArgumentError(f"osao.mdanalysis.render: the selection {select!r} has no atoms")
    whole = select is None
    symbols = elements_of(atoms)
    said = None  # which type is which, said once
    if symbols is None or not all(symbols):  # a type per atom type, in osao's colours
        try:
            labels = [str(t) for t in atoms.types]
        except AttributeError:  # MDAnalysis's NoDataError: no types either, one type for all
            labels = [""] * len(atoms)
        order = {t: k + 1 for k, t in enumerate(dict.fromkeys(labels))}
        if all(t.isdigit() and 1 <= int(t) <= 1000 for t in order):
            order = {t: int(t) for t in order}  # a LAMMPS data file's types keep their numbers
        elif order and labels[0]:
            said = [(n, t) for t, n in order.items()]
        types, mask = np.array([order[t] for t in labels], dtype=np.int32), None
        settings = by_symbol(who, settings, order, "atom type")
    else:
        given = given_elements(settings)
        if given is None:
            types, names, mask, left_out = types_by_element(symbols)
        else:  # type k is the k-th element listed
            types, names, mask, left_out = types_by_given_elements(who, symbols, given)
        left_out_warning("osao.mdanalysis", left_out)
        if "element" not in settings or given is not None:  # element=None: types by number
            settings = by_symbol(who, settings, {n: k + 1 for k, n in enumerate(names)})
            said = list(enumerate(names, 1))
        settings = with_elements(settings, names)
    # every frame of the slice
    settings = caller_schedule(who, settings, "the trajectory's slice (start=, stop=, step=N)")
    frames = 0
    with Context(deck, comm, **settings) as ctx:
        if said:
            ctx._say(type_map("osao.mdanalysis", said))
        bonds = _bonds(universe, atoms, whole) if ctx.draws_bonds else None
        for ts in universe.trajectory[start:stop:step]:
            positions = ts.positions if whole else atoms.positions
            box = None if ts.dimensions is None else cell_box(ts.triclinic_dimensions)
            if execute("osao.mdanalysis", ctx, ts.frame, float(ts.time), positions, types=types,
                       mask=mask, box=box, values=label_values("osao.mdanalysis", values, ts),
                       bonds=bonds):
                frames += 1
    return frames


def _bonds(universe, atoms, whole):
    """The topology's bonds between the atoms drawn, as indices into them (M x 2 int32), or an
    empty array where the topology has none (said once: `bond` then draws nothing)."""
    import warnings

    try:
        pairs = np.asarray(universe.bonds.indices, dtype=np.int64).reshape(-1, 2)
    except AttributeError:  # MDAnalysis's NoDataError: a topology without bonds
        pairs = np.empty((0, 2), dtype=np.int64)
    if len(pairs) and not whole:
        at = np.full(len(universe.atoms), -1, dtype=np.int64)
        at[atoms.indices] = np.arange(len(atoms))
        pairs = at[pairs]
        pairs = pairs[(pairs >= 0).all(axis=1)]  # both atoms among those drawn
    if not len(pairs):
        warnings.warn("osao.mdanalysis: the deck's `bond` draws bonds, but the Universe has "
                      "none between the atoms drawn (a topology without bonds, a PDB without "
                      "CONECT records: mda.Universe(..., guess_bonds=True) guesses them): none "
                      "are drawn (said once)", FrameWarning, stacklevel=3)
    return np.ascontiguousarray(pairs, dtype=np.int32)
