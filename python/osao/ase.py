"""osao for ASE dynamics: an observer that draws the Atoms every `interval` steps.

    from osao.ase import attach
    viz = attach(dyn, interval=10, output="frames/cu.*.png", size=(640, 480))
    dyn.run(1000)
    viz.close()

Types follow the chemical symbols (first seen, first type; with element=[...] the k-th listed
is type k) and are drawn as `element` gives them: dump image's CPK colours, covalent radii in
Angstrom. The per-type settings take symbols (color={"C": "dimgray"}), and which type is which
element is said once (and kept in the Context's notes). The positions are read in place
(atoms.positions, float64 N x 3). The cell is the box where ASE's cell is in LAMMPS's
orientation (a along x, b in the xy plane; every cell ASE builds with bulk() and a cubic or
orthorhombic lattice is); otherwise the picture is framed by the atoms.
"""

import warnings

from . import Context, _interval
from ._bridge import (by_symbol, caller_schedule, cell_box, check_values, execute, given_elements,
                      label_values, left_out_warning, type_map, types_by_element,
                      types_by_given_elements, with_elements)


class Observer:
    """Draws `atoms` each time it is called (as dyn.attach calls it); step and time from `dyn`
    when given (dyn.nsteps, dyn.get_time() in fs), else counted calls. values(atoms): the labels'
    {v_NAME} at each frame drawn ({"temp": atoms.get_temperature()}). bonds: an M x 2 array of
    atom indices, or bonds(atoms) returning one each frame, drawn where the deck's `bond` asks
    for bonds. The other arguments are osao.Context's."""

    def __init__(self, atoms, dyn=None, deck=None, comm=None, *, values=None, bonds=None,
                 **settings):
        check_values("osao.ase", values)
        self.atoms = atoms
        self.values = values
        self.dyn = dyn
        self.calls = 0
        # bonds: an M x 2 array of atom indices, or a callable(atoms) giving one each frame
        self.bonds = bonds
        given = given_elements(settings)
        if given is None:
            types, names, self._mask, left_out = types_by_element(atoms.get_chemical_symbols())
        else:  # type k is the k-th element listed
            types, names, self._mask, left_out = types_by_given_elements(
                "osao.ase", atoms.get_chemical_symbols(), given)
        left_out_warning("osao.ase", left_out)
        by_element = "element" not in settings or given is not None  # None: types by number
        if by_element:
            settings = by_symbol("osao.ase", settings, {n: k + 1 for k, n in enumerate(names)})
        self._types, self._numbers = types, atoms.numbers.copy()
        # A later change of the elements keeps each symbol's type; the `element` line of ours
        # is fixed with the Context, so a symbol new then is left out (the caller's `element`
        # or element=None: it gets the next type).
        self._names, self._fixed = names, "element" not in settings and bool(names)
        self._left_out = set(left_out)  # symbols already named in a warning
        self._changed = False
        settings = with_elements(settings, names)
        # the dynamics' interval is the schedule
        settings = caller_schedule("osao.ase", settings, "attach(dyn, interval=N)")
        # Under MPI (GPAW, ASAP) every rank holds all the atoms: without `comm` the first rank
        # of ASE's world draws them alone (the others would be refused: the stream is its);
        # with `comm` every rank takes part and the first passes the atoms (each rank passing
        # them would draw each atom once per rank).
        self._rank = comm.Get_rank() if comm is not None else _world_rank()
        self.context = None
        if comm is not None or self._rank == 0:
            self.context = Context(deck, comm, **settings)
            if names and by_element:
                self.context._say(type_map("osao.ase", enumerate(names, 1)))

    def _retype(self):
        """The atoms' elements changed (swap Monte Carlo, atoms added or removed): types again,
        each symbol keeping the type and look it had. A visualization must not end the run, so
        this warns (once) instead of raising."""
        atoms = self.atoms
        self._types, self._names, self._mask, left_out = types_by_element(
            atoms.get_chemical_symbols(), self._names, self._fixed)
        self._numbers = atoms.numbers.copy()
        if not self._changed:
            self._changed = True
            warnings.warn("osao.ase: the atoms' elements changed during the run; each element "
                          "keeps its type", RuntimeWarning, stacklevel=3)
        left_out_warning("osao.ase", {s: n for s, n in left_out.items()
                                      if s not in self._left_out})
        self._left_out.update(left_out)

    def __call__(self):
        from ase import units

        if self.context is None:  # another rank draws
            return True
        atoms = self.atoms
        if len(atoms) != len(self._numbers) or (atoms.numbers != self._numbers).any():
            self._retype()
        if self.dyn is not None:  # an optimizer (BFGS, FIRE) has steps but no time
            get_time = getattr(self.dyn, "get_time", None)
            step, time = self.dyn.nsteps, get_time() / units.fs if get_time else 0.0
        else:
            step, time = self.calls, 0.0
        self.calls += 1
        box = cell_box(atoms.cell.array, [bool(p) for p in atoms.pbc])
        n = len(atoms) if self._rank == 0 else 0
        bonds = self.bonds(atoms) if callable(self.bonds) else self.bonds
        if bonds is not None and n == 0:
            bonds = ()
        return execute("osao.ase", self.context, step, time, atoms.positions[:n],
                       types=self._types[:n], mask=None if self._mask is None else self._mask[:n],
                       box=box, values=label_values("osao.ase", self.values, atoms), bonds=bonds)

    def close(self):
        if self.context is not None:
            self.context.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def _world_rank():
    # ASE's own world: mpi4py's, GPAW's or ASAP's where one of them is running, else one rank.
    from ase.parallel import world
    return world.rank


def attach(dyn, interval=1, deck=None, comm=None, *, values=None, **settings):
    """An Observer of dyn.atoms, attached to `dyn` every `interval` steps; returns it (close it,
    or use it in a with block, at the end of the run)."""
    interval = _interval("osao.ase.attach", interval)
    observer = Observer(dyn.atoms, dyn, deck, comm, values=values, **settings)
    dyn.attach(observer, interval=interval)
    return observer
