#!/usr/bin/python3
"""osao from ASE: EMT copper heated to 1200 K, a frame every 20 steps in copper's colour, each
labelled with its time and temperature.
Usage: ase_copper.py [OUTPUT_DIR]"""

import sys

from ase import units
from ase.build import bulk
from ase.calculators.emt import EMT
from ase.md.velocitydistribution import MaxwellBoltzmannDistribution
from ase.md.verlet import VelocityVerlet

from osao.ase import attach

out = sys.argv[1] if len(sys.argv) > 1 else "frames"
atoms = bulk("Cu", "fcc", a=3.6, cubic=True).repeat((4, 4, 4))
atoms.calc = EMT()
MaxwellBoltzmannDistribution(atoms, temperature_K=1200)
dyn = VelocityVerlet(atoms, timestep=2 * units.fs)
with attach(dyn, interval=20, output=f"{out}/cu.*.png", size=(640, 480), box=True,
            label="t = {time:%.0f} fs   T = {v_temp:%.0f} K",
            values=lambda a: {"temp": a.get_temperature()}):
    dyn.run(100)
