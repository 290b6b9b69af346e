"""osao for OpenMM: a reporter that draws the system every `interval` steps.

    from osao.openmm import Reporter
    simulation.reporters.append(Reporter(100, output="frames/argon.*.png"))
    simulation.step(10000)
    simulation.reporters[-1].close()

Types follow the topology's elements (first seen, first type), drawn as `element` gives them
(CPK colours, covalent radii); positions are converted from nm to Angstrom, the unit of those
radii, in the array OpenMM's State hands over anyway (no second copy). Particles without an
element (virtual sites, dummies) are not drawn, nor are those whose element osao's table lacks
(a FrameWarning names them); deuterium is drawn as hydrogen. The periodic box is OpenMM's
reduced cell, which is LAMMPS's orientation, used where the system is periodic (its forces say
so); otherwise the picture is framed by the particles.
"""

from . import Context
from ._bridge import cell_box, left_out_warning, types_by_element, with_elements


class Reporter:
    """An OpenMM reporter (simulation.reporters.append(...)); the other arguments are
    osao.Context's. Step and time are OpenMM's (time in ps in the manifest)."""

    def __init__(self, interval, deck=None, comm=None, **settings):
        if int(interval) < 1:
            raise ValueError(f"osao.openmm.Reporter: interval must be >= 1, not {interval}")
        self.interval = int(interval)
        self._deck, self._comm, self._settings = deck, comm, settings
        self.context = None

    def describeNextReport(self, simulation):
        steps = self.interval - simulation.currentStep % self.interval
        return (steps, True, False, False, False)  # positions only

    def report(self, simulation, state):
        from openmm import unit

        if self.context is None:
            self._start(simulation.topology)
        positions = state.getPositions(asNumpy=True).value_in_unit(unit.angstrom)
        box = None
        if simulation.system.usesPeriodicBoundaryConditions():  # the system's forces decide
            vectors = state.getPeriodicBoxVectors(asNumpy=True).value_in_unit(unit.angstrom)
            box = cell_box(vectors)
        time = state.getTime().value_in_unit(unit.picosecond)
        self.context.execute(simulation.currentStep, time, positions, types=self._types,
                             mask=self._mask, box=box)

    def _start(self, topology):
        symbols = [a.element.symbol if a.element is not None else "" for a in topology.atoms()]
        self._types, names, self._mask, left_out = types_by_element(symbols)
        left_out_warning("osao.openmm", left_out)
        settings = with_elements(self._settings, names)
        settings.setdefault("schedule", "caller")  # describeNextReport is the schedule
        self.context = Context(self._deck, self._comm, **settings)

    def close(self):
        if self.context is not None:
            self.context.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass
