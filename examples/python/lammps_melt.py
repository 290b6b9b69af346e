#!/usr/bin/python3
"""fix osao from LAMMPS's Python module: the stock melt deck, a frame every 25 steps, then a
`clear` and a second stage (fix osao is still known after it).
Usage: lammps_melt.py [OUTPUT_DIR]      mpirun -n 2 lammps_melt.py [OUTPUT_DIR] (with mpi4py)"""

import sys

import osao.lammps  # before the first lammps(): every LAMMPS made after it knows fix osao

from lammps import lammps

out = sys.argv[1] if len(sys.argv) > 1 else "frames"
try:
    from mpi4py import MPI

    L = lammps(comm=MPI.COMM_WORLD, cmdargs=["-log", "none"])
except ImportError:
    L = lammps(cmdargs=["-log", "none"])

melt = """
units lj
atom_style atomic
lattice fcc 0.8442
region box block 0 10 0 10 0 10
create_box 1 box
create_atoms 1 box
mass 1 1.0
velocity all create 3.0 87287 loop geom
pair_style lj/cut 2.5
pair_coeff 1 1 1.0 1.0 2.5
neighbor 0.3 bin
fix 1 all nve
"""
L.commands_string(melt)
L.command(f"fix viz all osao 25 {out}/melt.*.png size 640 480")
L.command("run 50")
L.command("clear")
L.commands_string(melt)
L.command(f"fix viz all osao 25 {out}/again.*.png size 640 480 view 90 0")
L.command("run 25")
L.close()
