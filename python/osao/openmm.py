"""osao for OpenMM: a reporter that draws the system every `interval` steps.

    from osao.openmm import Reporter
    simulation.reporters.append(Reporter(100, output="frames/argon.*.png"))
    simulation.step(10000)
    simulation.reporters[-1].close()

Atoms are drawn as `element` gives their elements (CPK colours, covalent radii); an atom's type
is its element's place in osao's table (osao.element_symbols(), H to Am in order: the atomic
number, H 1, C 6), as the Context is made before the topology is seen. Positions are converted from nm to Angstrom, the
unit of those radii, in the array OpenMM's State hands over anyway (no second copy). Particles
without an element (virtual sites, dummies) are not drawn, nor are those whose element osao's
table lacks (a FrameWarning names them); deuterium is drawn as hydrogen. A system where no
particle has an element (a coarse-grained model) is drawn by atom name instead: a type per name
after the `element` line's, in osao's colours, virtual sites left out. The periodic box is
OpenMM's reduced cell, which is LAMMPS's orientation, used where the system is periodic (its
forces say so); otherwise the picture is framed by the particles. The topology's bonds
(topology.bonds(): a PDB's CONECT records and its standard residues' bonds, a force field's) are
drawn where the deck's `bond` asks for bonds; a topology without any is said once.
"""

import os

from . import ArgumentError, Context, _interval, element_symbols
from ._bridge import (by_symbol, caller_schedule, cell_box, check_values, execute, given_elements,
                      label_values, left_out_warning, type_map, types_by_element,
                      types_by_given_elements, with_elements)


class Reporter:
    """An OpenMM reporter (simulation.reporters.append(...)); the other arguments are
    osao.Context's. Reporter(file, reportInterval), as OpenMM's own reporters, is taken too
    (file as output=). Step and time are OpenMM's (time in ps in the manifest).
    values(simulation, state): the labels' {v_NAME} at each frame drawn; the state then holds
    the energies ({"pe": state.getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole)})."""

    def __init__(self, interval=None, deck=None, comm=None, *, values=None, reportInterval=None,
                 **settings):
        who = "osao.openmm.Reporter"
        check_values(who, values)
        self.values = values
        if isinstance(interval, (str, os.PathLike)):
            # Reporter(file, reportInterval), as OpenMM's DCDReporter and StateDataReporter
            file = os.fspath(interval)
            if reportInterval is None:
                reportInterval, deck = deck, None
            if "output" in settings or isinstance(reportInterval, (str, os.PathLike)):
                raise ArgumentError(
                    f"{who}: the first argument is the interval in steps (Reporter(100, "
                    f"output={file!r}, ...)), not {file!r}")
            settings["output"], interval = file, reportInterval
        elif reportInterval is not None:  # OpenMM's own reporters' name for it
            if interval is not None:
                raise ArgumentError(f"{who}: give the interval once (interval or reportInterval)")
            interval = reportInterval
        if interval is None:
            raise ArgumentError(f"{who}: the interval in steps is missing (Reporter(100, ...))")
        self.interval = _interval(who, interval)
        # The Context is made here, so that a bad setting or an output that cannot be written
        # is an error at Reporter(...), not inside simulation.step() `interval` steps on. The
        # topology comes only with the first report, so our `element` line cannot follow its
        # elements: it holds osao's whole table, and an atom's type is its element's place
        # there. With the caller's own `element`, type k is the k-th element listed (an element
        # of the topology not listed is refused at the first report); element=None: first
        # seen, first type.
        self._given = given_elements(settings)
        if self._given is not None:
            self._names, self._fixed = self._given, False
            settings = with_elements(settings, self._names)
        elif "element" in settings:
            self._names, self._fixed = (), False
        else:
            self._names, self._fixed = element_symbols(), True
            settings = with_elements(settings, self._names)
        if self._names:
            settings = by_symbol(who, settings, {n: k + 1 for k, n in enumerate(self._names)})
        # describeNextReport is the schedule
        settings = caller_schedule("osao.openmm.Reporter", settings, "Reporter(interval, ...)")
        self.context = Context(deck, comm, **settings)
        self._types = None
        self._bonds = None

    def describeNextReport(self, simulation):
        steps = self.interval - simulation.currentStep % self.interval
        # positions, and the energies where the labels' values may need them
        return (steps, True, False, False, self.values is not None)

    def report(self, simulation, state):
        from openmm import unit

        if self._types is None:
            self._type_atoms(simulation.topology, simulation.system)
        positions = state.getPositions(asNumpy=True).value_in_unit(unit.angstrom)
        box = None
        if simulation.system.usesPeriodicBoundaryConditions():  # the system's forces decide
            vectors = state.getPeriodicBoxVectors(asNumpy=True).value_in_unit(unit.angstrom)
            box = cell_box(vectors)
        time = state.getTime().value_in_unit(unit.picosecond)
        execute("osao.openmm", self.context, simulation.currentStep, time, positions,
                types=self._types, mask=self._mask, box=box,
                values=label_values("osao.openmm", self.values, simulation, state),
                bonds=self._bonds)

    def _type_atoms(self, topology, system):
        if self.context.draws_bonds:
            self._bonds = _topology_bonds(topology)
        atoms = list(topology.atoms())
        symbols = [a.element.symbol if a.element is not None else "" for a in atoms]
        if atoms and not any(symbols):
            # No atom has an element: a coarse-grained model (beads, a Lennard-Jones fluid),
            # whose particles left out as virtual sites would leave every picture empty
            # without a word. A type per atom name (first seen, first type) after the
            # `element` line's types, in osao's colours; the virtual sites are left out.
            self._types, self._mask = _types_by_name(atoms, system, len(self._names))
            return
        if self._given is not None:  # type k is the k-th element listed
            self._types, names, self._mask, left_out = types_by_given_elements(
                "osao.openmm.Reporter", symbols, self._given)
        else:
            self._types, names, self._mask, left_out = types_by_element(symbols, self._names,
                                                                        self._fixed)
        left_out_warning("osao.openmm", left_out)
        if self._names:  # which type is which: those drawn, in type order
            drawn = self._types if self._mask is None else self._types[self._mask]
            self.context._say(type_map("osao.openmm", [(int(t), names[t - 1])
                                                       for t in sorted(set(drawn.tolist()))]))

    def close(self):
        self.context.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass


def _topology_bonds(topology):
    """The topology's bonds as particle indices (M x 2 int32); none: said once, and an empty
    array (so that execute says nothing more)."""
    import warnings

    import numpy as np

    from . import FrameWarning

    pairs = np.array([[b[0].index, b[1].index] for b in topology.bonds()],
                     dtype=np.int32).reshape(-1, 2)
    if not len(pairs):
        warnings.warn("osao.openmm: the deck's `bond` draws bonds, but the topology has none "
                      "(a PDB without CONECT records of non-standard residues: "
                      "topology.createStandardBonds() adds the standard ones): none are drawn "
                      "(said once)", FrameWarning, stacklevel=4)
    return pairs


def _types_by_name(atoms, system, after):
    """Types after+1, after+2, ... by atom name for particles without an element, and the mask
    leaving out the virtual sites and massless particles (None: all drawn)."""
    import numpy as np
    from openmm import unit

    order = {}
    types = np.empty(len(atoms), dtype=np.int32)
    mask = np.ones(len(atoms), dtype=bool)
    for i, a in enumerate(atoms):
        types[i] = after + order.setdefault(a.name, len(order) + 1)
        if i < system.getNumParticles() and (
                system.isVirtualSite(i) or system.getParticleMass(i).value_in_unit(unit.dalton) == 0):
            mask[i] = False
    return types, (None if mask.all() else mask)
