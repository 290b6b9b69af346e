"""osao for MDAnalysis: a Universe's trajectory (any format MDAnalysis reads) as an osao stream.

    import MDAnalysis as mda, osao.mdanalysis
    u = mda.Universe("conf.gro", "traj.xtc")
    osao.mdanalysis.render(u, output="frames/traj.*.png", size=(800, 600))

Types follow the elements (the topology's, else guessed from the atom names as MDAnalysis
does), drawn as `element` gives them; a topology with neither (a LAMMPS data file) gives a type
per atom type. The positions of the whole Universe are read in place
(float32, Angstrom); a selection's are MDAnalysis's copy. The step is the frame's index in the trajectory (files written by MDAnalysis, or converted, often
carry step 0 on every frame); the time is the frame's, in ps.
"""

import numpy as np

from . import ArgumentError, Context
from ._bridge import (caller_schedule, cell_box, check_values, execute, label_values,
                      left_out_warning, types_by_element, with_elements)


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
    check_values("osao.mdanalysis.render", values)
    atoms = universe.atoms if select is None else universe.select_atoms(select)
    if len(atoms) == 0:
        raise ArgumentError(f"osao.mdanalysis.render: the selection {select!r} has no atoms")
    whole = select is None
    symbols = elements_of(atoms)
    if symbols is None or not all(symbols):  # a type per atom type, in osao's colours
        try:
            labels = [str(t) for t in atoms.types]
        except AttributeError:  # MDAnalysis's NoDataError: no types either, one type for all
            labels = [""] * len(atoms)
        order = {t: k + 1 for k, t in enumerate(dict.fromkeys(labels))}
        types, mask = np.array([order[t] for t in labels], dtype=np.int32), None
    else:
        types, names, mask, left_out = types_by_element(symbols)
        left_out_warning("osao.mdanalysis", left_out)
        settings = with_elements(settings, names)
    # every frame of the slice
    settings = caller_schedule("osao.mdanalysis.render", settings,
                               "the trajectory's slice (start=, stop=, step=N)")
    frames = 0
    with Context(deck, comm, **settings) as ctx:
        for ts in universe.trajectory[start:stop:step]:
            positions = ts.positions if whole else atoms.positions
            box = None if ts.dimensions is None else cell_box(ts.triclinic_dimensions)
            if execute("osao.mdanalysis", ctx, ts.frame, float(ts.time), positions, types=types,
                       mask=mask, box=box, values=label_values("osao.mdanalysis", values, ts)):
                frames += 1
    return frames
