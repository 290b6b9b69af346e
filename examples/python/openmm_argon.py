#!/usr/bin/python3
"""osao from OpenMM: a periodic argon fluid (Reference platform), a frame every 50 steps.
Usage: openmm_argon.py [OUTPUT_DIR]"""

import sys

import numpy as np
import openmm
from openmm import app, unit

from osao.openmm import Reporter

out = sys.argv[1] if len(sys.argv) > 1 else "frames"
cells, side = 6, 3.6  # 216 atoms in a 3.6 nm box
system = openmm.System()
system.setDefaultPeriodicBoxVectors(*(np.eye(3) * side))
lj = openmm.NonbondedForce()
lj.setNonbondedMethod(openmm.NonbondedForce.CutoffPeriodic)
lj.setCutoffDistance(1.0)
topology = app.Topology()
chain = topology.addChain()
for _ in range(cells**3):
    system.addParticle(39.948)
    lj.addParticle(0.0, 0.3405, 0.996)  # sigma nm, epsilon kJ/mol
    topology.addAtom("Ar", app.Element.getBySymbol("Ar"), topology.addResidue("AR", chain))
system.addForce(lj)
topology.setPeriodicBoxVectors(np.eye(3) * side * unit.nanometer)
grid = (np.indices((cells,) * 3).reshape(3, -1).T + 0.5) * side / cells
integrator = openmm.LangevinIntegrator(120 * unit.kelvin, 1 / unit.picosecond, 0.004)
simulation = app.Simulation(topology, system, integrator,
                            openmm.Platform.getPlatformByName("Reference"))
simulation.context.setPositions(grid * unit.nanometer)
simulation.context.setVelocitiesToTemperature(120 * unit.kelvin)
viz = Reporter(50, output=f"{out}/argon.*.png", size=(640, 480), box=True,
              diameter=3.0)  # argon as its LJ sigma (3.4 A) shows it, not its covalent size
simulation.reporters.append(viz)
simulation.step(200)
viz.close()
