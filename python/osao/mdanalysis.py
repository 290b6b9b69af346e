"""osao for MDAnalysis: a Universe's trajectory (any format MDAnalysis reads) as an osao stream.

    import MDAnalysis as mda, osao.mdanalysis
    u = mda.Universe("conf.gro", "traj.xtc")
    osao.mdanalysis.render(u, output="frames/traj.*.png", size=(800, 600))

Types follow the elements (the topology's, else guessed from the atom names as MDAnalysis
does), drawn as `element` gives them. The positions of the whole Universe are read in place
(float32, Angstrom); a selection's are MDAnalysis's copy. The step is the frame's index in the trajectory (files written by MDAnalysis, or converted, often
carry step 0 on every frame); the time is the frame's, in ps.
"""

from . import Context
from ._bridge import cell_box, types_by_element, with_elements


def elements_of(atoms):
    """The element symbol of each atom: the topology's, or guessed from the names."""
    try:
        return list(atoms.elements)
    except Exception:  # MDAnalysis raises NoDataError (an AttributeError) when there are none
        from MDAnalysis.topology.guessers import guess_types

        return list(guess_types(atoms.names))


def render(universe, select=None, start=None, stop=None, step=None, deck=None, comm=None,
           **settings):
    """Draws each frame of universe.trajectory[start:stop:step] (of the atoms `select` picks,
    an MDAnalysis selection string); returns the number of frames rendered."""
    atoms = universe.atoms if select is None else universe.select_atoms(select)
    if len(atoms) == 0:
        raise ValueError(f"osao.mdanalysis.render: the selection {select!r} has no atoms")
    whole = select is None
    types, names, mask = types_by_element(elements_of(atoms))
    settings = with_elements(settings, names)
    settings.setdefault("schedule", "caller")  # every frame of the slice
    frames = 0
    with Context(deck, comm, **settings) as ctx:
        for ts in universe.trajectory[start:stop:step]:
            positions = ts.positions if whole else atoms.positions
            box = None if ts.dimensions is None else cell_box(ts.triclinic_dimensions)
            if ctx.execute(ts.frame, float(ts.time), positions, types=types, mask=mask, box=box):
                frames += 1
    return frames
