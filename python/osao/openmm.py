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
table lacks (a FrameWarning names them); deuterium is drawn as hydrogen. The periodic box is
OpenMM's reduced cell, which is LAMMPS's orientation, used where the system is periodic (its
forces say so); otherwise the picture is framed by the particles.
"""

from . import ArgumentError, Context, element_symbols
from ._bridge import cell_box, left_out_warning, types_by_element, with_elements


class Reporter:
    """An OpenMM reporter (simulation.reporters.append(...)); the other arguments are
    osao.Context's. Step and time are OpenMM's (time in ps in the manifest)."""

    def __init__(self, interval, deck=None, comm=None, **settings):
        if int(interval) < 1:
            raise ArgumentError(f"osao.openmm.Reporter: interval must be >= 1, not {interval}")
        self.interval = int(interval)
        # The Context is made here, so that a bad setting or an output that cannot be written
        # is an error at Reporter(...), not inside simulation.step() `interval` steps on. The
        # topology comes only with the first report, so our `element` line cannot follow its
        # elements: it holds osao's whole table, and an atom's type is its element's place
        # there. The caller's own `element` (or element=None) keeps first seen, first type.
        if "element" in settings:
            self._names, self._fixed = (), False
        else:
            self._names, self._fixed = element_symbols(), True
            settings = with_elements(settings, self._names)
        settings.setdefault("schedule", "caller")  # describeNextReport is the schedule
        self.context = Context(deck, comm, **settings)
        self._types = None

    def describeNextReport(self, simulation):
        steps = self.interval - simulation.currentStep % self.interval
        return (steps, True, False, False, False)  # positions only

    def report(self, simulation, state):
        from openmm import unit

        if self._types is None:
            self._type_atoms(simulation.topology)
        positions = state.getPositions(asNumpy=True).value_in_unit(unit.angstrom)
        box = None
        if simulation.system.usesPeriodicBoundaryConditions():  # the system's forces decide
            vectors = state.getPeriodicBoxVectors(asNumpy=True).value_in_unit(unit.angstrom)
            box = cell_box(vectors)
        time = state.getTime().value_in_unit(unit.picosecond)
        self.context.execute(simulation.currentStep, time, positions, types=self._types,
                             mask=self._mask, box=box)

    def _type_atoms(self, topology):
        symbols = [a.element.symbol if a.element is not None else "" for a in topology.atoms()]
        self._types, _, self._mask, left_out = types_by_element(symbols, self._names,
                                                                self._fixed)
        left_out_warning("osao.openmm", left_out)

    def close(self):
        self.context.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass
