"""The bridges, each driven by the real package: ASE dynamics (EMT copper), an OpenMM argon box
(Reference platform), an MDAnalysis Universe of a .gro and .xtc that MDAnalysis itself wrote.
Each writes frames, a manifest and a viewer page, and the frames show the atoms."""

import numpy as np
import pytest

from conftest import lit_fraction, stream


def test_ase_observer_draws_emt_copper(tmp_path):
    pytest.importorskip("ase")
    from ase import units
    from ase.build import bulk
    from ase.calculators.emt import EMT
    from ase.md.velocitydistribution import MaxwellBoltzmannDistribution
    from ase.md.verlet import VelocityVerlet

    import osao.ase

    atoms = bulk("Cu", "fcc", a=3.6, cubic=True).repeat((3, 3, 3))
    atoms.calc = EMT()
    MaxwellBoltzmannDistribution(atoms, temperature_K=600, rng=np.random.default_rng(3))
    dyn = VelocityVerlet(atoms, timestep=2 * units.fs)
    with osao.ase.attach(dyn, interval=50, output=str(tmp_path / "cu.*.png"),
                         size=(200, 160)) as viz:
        assert viz.context.type_radius(1) > 0  # copper's size, from `element`
        dyn.run(200)
    lines = stream(tmp_path, "cu.jsonl")
    assert [l["step"] for l in lines] == [0, 50, 100, 150, 200]
    # The caller's own sizes win over the element's; an optimizer (no time) works too.
    from ase.optimize import BFGS

    with osao.ase.attach(BFGS(atoms, logfile=None), interval=1, diameter={1: 5.0},
                         output=str(tmp_path / "opt.*.png"), size=(32, 32)) as viz:
        assert viz.context.type_radius(1) == 2.5
        viz()
    assert stream(tmp_path, "opt.jsonl")[0]["time"] == 0
    assert lines[1]["time"] == pytest.approx(100.0)  # fs
    assert all(l["particles"] == len(atoms) for l in lines)
    assert (tmp_path / "viewer.html").exists()
    assert lit_fraction(tmp_path / "cu.000000200.png") > 0.1


def test_openmm_reporter_draws_an_argon_box(tmp_path):
    openmm = pytest.importorskip("openmm")
    from openmm import app, unit

    import osao.openmm

    n, side = 125, 2.5  # nm: a dilute fluid
    system = openmm.System()
    system.setDefaultPeriodicBoxVectors(*(np.eye(3) * side))
    lj = openmm.NonbondedForce()
    lj.setNonbondedMethod(openmm.NonbondedForce.CutoffPeriodic)
    lj.setCutoffDistance(1.0)
    topology = app.Topology()
    chain = topology.addChain()
    argon = app.Element.getBySymbol("Ar")
    for _ in range(n):
        system.addParticle(39.9)
        lj.addParticle(0.0, 0.3405, 0.996)
        topology.addAtom("Ar", argon, topology.addResidue("AR", chain))
    system.addForce(lj)
    topology.setPeriodicBoxVectors(np.eye(3) * side * unit.nanometer)
    grid = (np.indices((5, 5, 5)).reshape(3, -1).T + 0.5) * side / 5
    simulation = app.Simulation(topology, system, openmm.VerletIntegrator(0.002),
                                openmm.Platform.getPlatformByName("Reference"))
    simulation.context.setPositions(grid * unit.nanometer)
    simulation.context.setVelocitiesToTemperature(120)
    reporter = osao.openmm.Reporter(20, output=str(tmp_path / "ar.*.png"), size=(160, 160),
                                    box=True)
    simulation.reporters.append(reporter)
    simulation.step(60)
    reporter.close()
    lines = stream(tmp_path, "ar.jsonl")
    assert [l["step"] for l in lines] == [20, 40, 60]
    assert lines[0]["time"] == pytest.approx(0.04)  # ps
    assert all(l["particles"] == n for l in lines)
    assert (tmp_path / "viewer.html").exists()
    assert lit_fraction(tmp_path / "ar.000000060.png") > 0.05


def test_mdanalysis_renders_a_gro_and_xtc(tmp_path):
    mda = pytest.importorskip("MDAnalysis")
    import osao.mdanalysis

    # A small water box of MDAnalysis's own making, then written and read back as files.
    n = 300
    u = mda.Universe.empty(3 * n, n_residues=n, atom_resindex=np.repeat(np.arange(n), 3),
                           trajectory=True)
    u.add_TopologyAttr("name", ["OW", "HW1", "HW2"] * n)
    u.add_TopologyAttr("resname", ["SOL"] * n)
    u.add_TopologyAttr("resid", np.arange(1, n + 1))
    rng = np.random.default_rng(5)
    centres = rng.random((n, 1, 3)) * 20
    offsets = np.array([[0, 0, 0], [0.96, 0, 0], [-0.24, 0.93, 0]])
    u.atoms.positions = (centres + offsets).reshape(-1, 3)
    u.dimensions = [20, 20, 20, 90, 90, 90]
    u.atoms.write(str(tmp_path / "water.gro"))
    with mda.Writer(str(tmp_path / "water.xtc"), n_atoms=3 * n) as w:
        for k in range(4):
            u.atoms.positions = (centres + 0.3 * k + offsets).reshape(-1, 3)
            w.write(u.atoms)
    universe = mda.Universe(str(tmp_path / "water.gro"), str(tmp_path / "water.xtc"))
    frames = osao.mdanalysis.render(universe, output=str(tmp_path / "w.*.png"), size=(200, 200))
    assert frames == 4
    lines = stream(tmp_path, "w.jsonl")
    assert len(lines) == 4 and all(l["particles"] == 3 * n for l in lines)
    assert (tmp_path / "viewer.html").exists()
    assert lit_fraction(tmp_path / lines[-1]["file"]) > 0.04
    # a selection: the oxygens only
    assert osao.mdanalysis.render(universe, select="name OW", stop=2,
                                  output=str(tmp_path / "o.*.png"), size=(64, 64)) == 2
    assert stream(tmp_path, "o.jsonl")[0]["particles"] == n


def test_mdanalysis_without_elements_or_names_draws_types(tmp_path):
    mda = pytest.importorskip("MDAnalysis")
    import osao.mdanalysis

    # A LAMMPS data file: atom types, no names or elements.
    atoms = "\n".join(f"{i + 1} {i % 2 + 1} {i % 5 * 2.0} {i // 5 % 5 * 2.0} {i // 25 * 2.0}"
                       for i in range(50))
    (tmp_path / "two.data").write_text(
        "LAMMPS data\n\n50 atoms\n2 atom types\n\n0 10 xlo xhi\n0 10 ylo yhi\n0 10 zlo zhi\n"
        "\nMasses\n\n1 1.0\n2 1.0\n\nAtoms # atomic\n\n" + atoms + "\n")
    u = mda.Universe(str(tmp_path / "two.data"), atom_style="id type x y z")
    assert osao.mdanalysis.render(u, output=str(tmp_path / "d.*.png"), size=(64, 64)) == 1
    assert stream(tmp_path, "d.jsonl")[0]["particles"] == 50


def test_mdanalysis_leaves_out_tip4p_virtual_sites(tmp_path):
    mda = pytest.importorskip("MDAnalysis")
    import osao
    import osao.mdanalysis

    # A GROMACS TIP4P box: OW, HW1, HW2 and the massless site MW, whose element MDAnalysis
    # guesses as DUMMY. osao has no such element: the sites are left out, with one warning
    # (`element Dummy` would refuse the whole deck).
    n = 27
    lines = ["TIP4P", f"{4 * n:5d}"]
    offsets = {"OW": (0, 0, 0), "HW1": (0.096, 0, 0), "HW2": (-0.024, 0.093, 0),
               "MW": (0.01, 0.01, 0)}
    for i in range(n):
        centre = np.array([i % 3, i // 3 % 3, i // 9]) * 0.4 + 0.2  # nm
        for name, d in offsets.items():
            x, y, z = centre + d
            serial = len(lines) - 1
            lines.append(f"{i + 1:5d}SOL  {name:>5}{serial:5d}{x:8.3f}{y:8.3f}{z:8.3f}")
    lines.append("   1.20000   1.20000   1.20000")
    (tmp_path / "tip4p.gro").write_text("\n".join(lines) + "\n")
    u = mda.Universe(str(tmp_path / "tip4p.gro"))
    with pytest.warns(osao.FrameWarning, match=r"27 particles 'Dummy'") as caught:
        frames = osao.mdanalysis.render(u, output=str(tmp_path / "t.*.png"), size=(64, 64))
    assert frames == 1
    assert len([w for w in caught if issubclass(w.category, osao.FrameWarning)]) == 1
    assert stream(tmp_path, "t.jsonl")[0]["particles"] == 3 * n  # the sites are not drawn


def test_unknown_and_isotope_symbols():
    from osao._bridge import types_by_element

    # D and T are drawn as H (one type with it); what the table lacks is masked and counted.
    types, names, mask, left_out = types_by_element(["O", "D", "H", "T", "X", "", "Dummy", "x"])
    assert names == ["O", "H"]
    assert list(types[:4]) == [1, 2, 2, 2]
    assert list(mask) == [True] * 4 + [False] * 4
    assert left_out == {"X": 2, "Dummy": 1}
    # Types already fixed keep their numbers; with `fixed` a symbol outside them is left out.
    types, names, mask, left_out = types_by_element(["Au", "Cu", "Ag"], ["Cu", "Au"], fixed=True)
    assert list(types[:2]) == [2, 1] and names == ["Cu", "Au"]
    assert list(mask) == [True, True, False] and left_out == {"Ag": 1}


def test_openmm_reporter_draws_deuterium_and_leaves_out_what_osao_lacks(tmp_path):
    openmm = pytest.importorskip("openmm")
    from openmm import app, unit

    import osao
    import osao.openmm

    # Heavy water's D (OpenMM's element.deuterium) is drawn as H; curium, which osao's table
    # has not, is left out with a warning. Both raised a DeckError inside simulation.step.
    system = openmm.System()
    topology = app.Topology()
    residue = topology.addResidue("D2O", topology.addChain())
    elements = [app.element.oxygen, app.element.deuterium, app.element.deuterium,
                app.element.curium]
    for e in elements:
        system.addParticle(e.mass)
        topology.addAtom(e.symbol, e, residue)
    simulation = app.Simulation(topology, system, openmm.VerletIntegrator(0.001),
                                openmm.Platform.getPlatformByName("Reference"))
    simulation.context.setPositions(
        np.array([[0, 0, 0], [0.096, 0, 0], [-0.024, 0.093, 0], [0.5, 0.5, 0.5]]) * unit.nanometer)
    reporter = osao.openmm.Reporter(2, output=str(tmp_path / "d.*.png"), size=(64, 64))
    h = osao.element_symbols().index("H") + 1
    assert reporter.context.type_radius(h) == pytest.approx(0.155)  # H's, from `element`
    simulation.reporters.append(reporter)
    with pytest.warns(osao.FrameWarning, match=r"1 particle 'Cm'"):
        simulation.step(4)
    reporter.close()
    lines = stream(tmp_path, "d.jsonl")
    assert [l["step"] for l in lines] == [2, 4]
    assert all(l["particles"] == 3 for l in lines)
    assert list(reporter._types[:3]) == [8, 1, 1]  # the atomic numbers


def test_ase_leaves_out_ghost_atoms(tmp_path):
    pytest.importorskip("ase")
    from ase import Atoms

    import osao
    import osao.ase

    # ASE's ghost atoms (symbol X, number 0) are no atoms to draw.
    atoms = Atoms("CuXCu", positions=[[0, 0, 0], [1.3, 0, 0], [2.6, 0, 0]])
    with pytest.warns(osao.FrameWarning, match=r"1 particle 'X'"):
        viz = osao.ase.Observer(atoms, output=str(tmp_path / "x.*.png"), size=(64, 64))
    with viz:
        viz()
    assert stream(tmp_path, "x.jsonl")[0]["particles"] == 2


def test_openmm_reporter_refuses_bad_settings_at_once(tmp_path):
    pytest.importorskip("openmm")
    import osao
    import osao.openmm

    # At Reporter(...), not inside simulation.step() at the first report.
    with pytest.raises(osao.DeckError, match="outptu"):
        osao.openmm.Reporter(10, outptu=str(tmp_path / "a.*.png"))
    (tmp_path / "file").write_text("")  # a file where the output's directory should be
    with pytest.raises(osao.OutputError):
        osao.openmm.Reporter(10, output=str(tmp_path / "file" / "a.*.png"))

def test_ase_observer_follows_swapped_elements(tmp_path):
    pytest.importorskip("ase")
    from ase import units
    from ase.build import bulk
    from ase.calculators.emt import EMT
    from ase.md.verlet import VelocityVerlet

    import osao
    import osao.ase

    # Swap Monte Carlo: the same composition, the elements moving between sites. It raised
    # ValueError inside dyn.run; now each element keeps its type, with one warning.
    atoms = bulk("Cu", "fcc", a=3.6, cubic=True).repeat((2, 2, 2))
    atoms.numbers[::2] = 79  # gold
    atoms.calc = EMT()
    dyn = VelocityVerlet(atoms, timestep=2 * units.fs)
    rng = np.random.default_rng(7)

    def swap():
        cu, au = np.flatnonzero(atoms.numbers == 29), np.flatnonzero(atoms.numbers == 79)
        i, j = rng.choice(cu), rng.choice(au)
        numbers = atoms.numbers.copy()
        numbers[[i, j]] = numbers[[j, i]]
        atoms.numbers = numbers

    dyn.attach(swap, interval=1)
    with pytest.warns(RuntimeWarning, match="elements changed") as caught:
        with osao.ase.attach(dyn, interval=2, output=str(tmp_path / "s.*.png"),
                             size=(64, 64)) as viz:
            dyn.run(6)
            first = viz._names
            assert list(viz._types) == [first.index(s) + 1 for s in atoms.get_chemical_symbols()]
            # Atoms removed, and an element the `element` line has not: the types follow the new
            # count, and the silver atom is left out (step 6 again: its frame is replaced).
            del atoms[[0, 1]]
            atoms.numbers[0] = 47
            with pytest.warns(osao.FrameWarning, match=r"1 particle 'Ag' \(not among"):
                viz()
    assert len([w for w in caught if issubclass(w.category, RuntimeWarning)]) == 1
    lines = stream(tmp_path, "s.jsonl")
    assert [l["step"] for l in lines] == [0, 2, 4, 6]
    assert [l["particles"] for l in lines] == [32, 32, 32, 29]


ASE_RANKS = """
import sys
from mpi4py import MPI  # first: ASE's world is then mpi4py's, as under GPAW
from ase import units
from ase.build import bulk
from ase.calculators.emt import EMT
from ase.md.verlet import VelocityVerlet
import osao.ase

atoms = bulk("Cu", "fcc", a=3.6, cubic=True).repeat((2, 2, 2))  # the same on every rank
atoms.calc = EMT()
dyn = VelocityVerlet(atoms, timestep=2 * units.fs)
comm = MPI.COMM_WORLD if sys.argv[2] == "comm" else None
with osao.ase.attach(dyn, interval=1, output=sys.argv[1] + "/cu.*.png", size=(64, 48),
                     comm=comm):
    dyn.run(2)
"""


def test_ase_under_mpi_draws_the_atoms_once(tmp_path):
    # Every rank holds all the atoms: without comm the first rank draws them alone (the others
    # were refused, the stream being claimed), with comm each atom is drawn once, not per rank.
    pytest.importorskip("ase")
    pytest.importorskip("mpi4py")
    import os
    from conftest import PYTHON, run
    mpiexec = os.environ.get("OSAO_MPIEXEC")
    if not mpiexec:
        pytest.skip("OSAO_MPIEXEC is not set (run through ctest)")
    for how in ("alone", "comm"):
        out = tmp_path / how
        out.mkdir()
        run([mpiexec, "--allow-run-as-root", "--oversubscribe", "-n", "2", PYTHON, "-c",
             ASE_RANKS, str(out), how], cwd=tmp_path)
        lines = stream(out, "cu.jsonl")
        assert [l["step"] for l in lines] == [0, 1, 2], how
        assert all(l["particles"] == 32 for l in lines), how


def test_every_in_a_bridge_is_refused_with_what_to_write(tmp_path):
    # The bridges set `schedule caller` (their interval picks the steps): every= was read and
    # ignored, and every step handed over was drawn (attach(dyn, every=10): every MD step).
    pytest.importorskip("ase")
    mda = pytest.importorskip("MDAnalysis")
    from ase import units
    from ase.build import bulk
    from ase.calculators.emt import EMT
    from ase.md.verlet import VelocityVerlet
    from MDAnalysis.coordinates.memory import MemoryReader

    import osao
    import osao.ase
    import osao.mdanalysis

    atoms = bulk("Cu", "fcc", a=3.6, cubic=True)
    atoms.calc = EMT()
    dyn = VelocityVerlet(atoms, timestep=2 * units.fs)
    with pytest.raises(osao.ArgumentError, match=r"osao.ase: every=10 would be ignored, as "
                       r"attach\(dyn, interval=N\) picks the steps drawn"):
        osao.ase.attach(dyn, every=10, output=str(tmp_path / "a.*.png"))
    # with schedule="every": the multiples of every among the steps handed over
    with osao.ase.attach(dyn, interval=1, every=2, schedule="every", size=(32, 32),
                         output=str(tmp_path / "b.*.png")):
        dyn.run(4)
    assert [l["step"] for l in stream(tmp_path, "b.jsonl")] == [0, 2, 4]

    u = mda.Universe.empty(8, trajectory=False)
    u.add_TopologyAttr("name", ["CA"] * 8)
    u.load_new(np.random.default_rng(1).random((4, 8, 3)).astype(np.float32) * 10,
               format=MemoryReader)
    with pytest.raises(osao.ArgumentError, match=r"osao.mdanalysis.render: every=2 would be "
                       r"ignored, as the trajectory's slice \(start=, stop=, step=N\)"):
        osao.mdanalysis.render(u, every=2, output=str(tmp_path / "c.*.png"))
    assert osao.mdanalysis.render(u, step=2, output=str(tmp_path / "d.*.png"), size=(32, 32)) == 2
    assert [l["step"] for l in stream(tmp_path, "d.jsonl")] == [0, 2]
    openmm = pytest.importorskip("openmm")
    import osao.openmm

    with pytest.raises(osao.ArgumentError, match=r"every=100 would be ignored, as "
                       r"Reporter\(interval, ...\) picks"):
        osao.openmm.Reporter(1, every=100, output=str(tmp_path / "e.*.png"))


def test_openmm_system_without_elements_is_drawn_by_atom_name(tmp_path):
    # A coarse-grained model: no particle has an element. Each was left out as a virtual site
    # would be, and every picture was empty, without a word.
    openmm = pytest.importorskip("openmm")
    from openmm import app, unit

    import osao
    import osao.openmm

    n = 27
    system = openmm.System()
    lj = openmm.NonbondedForce()
    topology = app.Topology()
    chain = topology.addChain()
    for i in range(n):
        system.addParticle(72.0)
        lj.addParticle(0.0, 0.47, 0.5)
        topology.addAtom("B" if i % 2 else "A", None, topology.addResidue("CG", chain))
    # a massless virtual site at the middle of beads 0 and 1: still left out
    system.addParticle(0.0)
    lj.addParticle(0.0, 0.1, 0.0)
    system.setVirtualSite(n, openmm.TwoParticleAverageSite(0, 1, 0.5, 0.5))
    topology.addAtom("V", None, topology.addResidue("CG", chain))
    system.addForce(lj)
    grid = (np.indices((3, 3, 3)).reshape(3, -1).T + 0.5) * 0.6
    sim = app.Simulation(topology, system, openmm.VerletIntegrator(0.002),
                         openmm.Platform.getPlatformByName("Reference"))
    sim.context.setPositions(np.vstack([grid, (grid[:1] + grid[1:2]) / 2]) * unit.nanometer)
    reporter = osao.openmm.Reporter(5, output=str(tmp_path / "cg.*.png"), size=(120, 120),
                                    diameter={96: 4.7, 97: 4.7})
    sim.reporters.append(reporter)
    sim.step(5)
    reporter.close()
    assert len(osao.element_symbols()) == 95  # the types after the table: 96 (A), 97 (B)
    assert list(reporter._types[:3]) == [96, 97, 96]
    lines = stream(tmp_path, "cg.jsonl")
    assert lines[0]["particles"] == n and lines[0]["unknown_type"] == 0
    assert lit_fraction(tmp_path / "cg.000000005.png") > 0.1


def test_mdanalysis_universe_without_names_elements_or_types_is_one_type(tmp_path):
    # Universe.empty(n) with coordinates only (or a format that carries none of them): it was
    # MDAnalysis's NoDataError ("does not contain type information") out of osao's render.
    mda = pytest.importorskip("MDAnalysis")
    from MDAnalysis.coordinates.memory import MemoryReader

    import osao.mdanalysis

    u = mda.Universe.empty(20, trajectory=False)
    u.load_new(np.random.default_rng(1).random((2, 20, 3)).astype(np.float32) * 10,
               format=MemoryReader)
    assert osao.mdanalysis.render(u, output=str(tmp_path / "u.*.png"), size=(64, 64)) == 2
    lines = stream(tmp_path, "u.jsonl")
    assert all(l["particles"] == 20 and l["unknown_type"] == 0 for l in lines)
    assert lit_fraction(tmp_path / lines[0]["file"]) > 0.01


def test_bridges_hand_their_values_to_the_labels(tmp_path):
    pytest.importorskip("ase")
    from PIL import Image
    from ase.build import bulk
    from ase.calculators.emt import EMT
    from ase.md.verlet import VelocityVerlet

    import osao
    import osao.ase

    atoms = bulk("Cu", "fcc", a=3.6, cubic=True).repeat((2, 2, 2))
    atoms.calc = EMT()
    seen = []

    def temperature(a):
        seen.append(a)
        return {"n": float(len(seen))}  # another value each frame

    dyn = VelocityVerlet(atoms, timestep=1.0)
    with osao.ase.attach(dyn, interval=1, values=temperature, label="frame {v_n:%.0f}",
                         ao="off", output=str(tmp_path / "cu.*.png"), size=(160, 120)):
        dyn.run(1)
    assert len(seen) == 2 and seen[0] is atoms
    first, second = (np.asarray(Image.open(tmp_path / f"cu.00000000{k}.png").convert("RGB"))
                     for k in range(2))
    assert (first[:20, :80] != second[:20, :80]).any()  # the label's number
    # A callable that raises warns, and the run goes on; one that is no callable is refused.
    dyn = VelocityVerlet(atoms, timestep=1.0)  # the first observer stays attached to the first
    with osao.ase.attach(dyn, interval=1, values=lambda a: 1 / 0, label="{v_n}",
                         output=str(tmp_path / "bad.*.png"), size=(32, 32)):
        with pytest.warns(osao.FrameWarning, match=r"values\(\.\.\.\): ZeroDivisionError"):
            dyn.run(1)
    assert len(stream(tmp_path, "bad.jsonl")) == 2
    # So does one that returns what osao refuses: a number that is none, a name written with
    # v_ (the label's {v_n} is set as "n"): each frame is drawn, the labels keep their values.
    for bad, message in (({"n": "hot"}, r"values\['n'\] must be a real number"),
                         ({"v_n": 1.0}, "give the name without v_, 'n'")):
        dyn = VelocityVerlet(atoms, timestep=1.0)
        with osao.ase.attach(dyn, interval=1, values=lambda a, bad=bad: bad, label="{v_n}",
                             output=str(tmp_path / "refused.*.png"), size=(32, 32)):
            with pytest.warns(osao.FrameWarning, match=message):
                dyn.run(1)
        assert stream(tmp_path, "refused.jsonl")[-1]["step"] == 1
    with pytest.raises(osao.ArgumentError, match="values must be a callable"):
        osao.ase.attach(dyn, values={"n": 1}, output=str(tmp_path / "x.*.png"))


def test_openmm_values_get_a_state_with_its_energies(tmp_path):
    openmm = pytest.importorskip("openmm")
    from openmm import app, unit

    import osao.openmm

    system = openmm.System()
    topology = app.Topology()
    chain = topology.addChain()
    lj = openmm.NonbondedForce()
    for _ in range(8):
        system.addParticle(39.9)
        lj.addParticle(0.0, 0.3405, 0.996)
        topology.addAtom("Ar", app.Element.getBySymbol("Ar"), topology.addResidue("AR", chain))
    system.addForce(lj)
    simulation = app.Simulation(topology, system, openmm.VerletIntegrator(0.002),
                                openmm.Platform.getPlatformByName("Reference"))
    simulation.context.setPositions(np.indices((2, 2, 2)).reshape(3, -1).T * 0.5 * unit.nanometer)
    energies = []

    def values(sim, state):
        assert sim is simulation
        pe = state.getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole)
        energies.append(pe)
        return {"pe": pe}

    reporter = osao.openmm.Reporter(5, values=values, label="PE {v_pe:%.2f} kJ/mol",
                                    output=str(tmp_path / "ar.*.png"), size=(64, 64))
    simulation.reporters.append(reporter)
    simulation.step(10)
    reporter.close()
    assert len(energies) == 2 and all(np.isfinite(energies))


def test_mdanalysis_values_get_each_frame(tmp_path):
    mda = pytest.importorskip("MDAnalysis")
    import osao.mdanalysis

    u = mda.Universe.empty(10, trajectory=True)
    u.atoms.positions = np.random.default_rng(1).random((10, 3)) * 10
    times = []
    assert osao.mdanalysis.render(u, values=lambda ts: times.append(ts.time) or {"t": ts.time},
                                  label="t = {v_t}", output=str(tmp_path / "m.*.png"),
                                  size=(32, 32)) == 1
    assert times == [0.0]


# ---- element= order, symbols as per-type keys, the type-element map, bonds -----------------

PROTEIN_PDB = """\
ATOM      1  N   GLY A   1       0.000   0.000   0.000  1.00  0.00           N
ATOM      2  H   GLY A   1       1.000   0.000   0.000  1.00  0.00           H
ATOM      3  CA  GLY A   1       0.000   1.500   0.000  1.00  0.00           C
ATOM      4  C   GLY A   1       1.500   1.500   0.000  1.00  0.00           C
ATOM      5  O   GLY A   1       1.500   3.000   0.000  1.00  0.00           O
ATOM      6  SG  CYS A   2       3.000   3.000   0.000  1.00  0.00           S
CONECT    1    2
CONECT    1    3
CONECT    3    4
CONECT    4    5
END
"""


def spy_on_execute(monkeypatch):
    """The Context and types of each execute a bridge makes."""
    import osao

    seen = []
    real = osao.Context.execute

    def execute(self, *args, **kw):
        seen.append((self, None if kw.get("types") is None else list(kw["types"]), kw))
        return real(self, *args, **kw)

    monkeypatch.setattr(osao.Context, "execute", execute)
    return seen


def test_ase_element_list_is_the_type_order(tmp_path):
    # element=["H", "C", "O"] on ethanol (C first): types were first seen, first type, and the
    # list was applied to them in its own order: the carbons drawn as small white H, silently.
    pytest.importorskip("ase")
    from ase.build import molecule

    import osao
    import osao.ase

    atoms = molecule("CH3CH2OH")
    lines = []
    with osao.ase.Observer(atoms, element=["H", "C", "O"], output=str(tmp_path / "e.*.png"),
                           size=(64, 64), on_log=lines.append) as viz:
        viz()
        symbols = atoms.get_chemical_symbols()
        assert list(viz._types) == [["H", "C", "O"].index(s) + 1 for s in symbols]
        radius = {s: viz.context.type_radius(k) for k, s in enumerate(["H", "C", "O"], 1)}
        assert radius["H"] < radius["O"] < radius["C"]  # H 0.31, O 0.66, C 0.76 (covalent)
        # which type is which, said once: on_log, and the notes
        said = "osao.ase: type 1 is H, type 2 is C, type 3 is O"
        assert lines.count(said) == 1 and viz.context.notes[-1] == said
    # An element the atoms hold but the list lacks: refused, named (it was drawn as another)
    with pytest.raises(osao.ArgumentError, match=r"element=\['C', 'H'\] does not list O \(1 atom"
                       r"\), which the atoms hold: type k is the k-th element listed"):
        osao.ase.Observer(atoms, element=["C", "H"], output=str(tmp_path / "m.*.png"))
    # With osao's own line: first seen, first type, also said
    with osao.ase.Observer(atoms, output=str(tmp_path / "a.*.png"), size=(32, 32),
                           on_log=lines.append) as viz:
        first = list(dict.fromkeys(symbols))
        assert "osao.ase: " + ", ".join(f"type {k} is {s}" for k, s in enumerate(first, 1)) \
            in lines


def test_bridges_take_element_symbols_as_per_type_keys(tmp_path, monkeypatch):
    # color={"C": "dimgray"} was refused ("atom type 'C' must be 1..1000"): the user cannot
    # know which type carbon is.
    pytest.importorskip("ase")
    mda = pytest.importorskip("MDAnalysis")
    from ase.build import molecule

    import osao
    import osao.ase
    import osao.mdanalysis

    atoms = molecule("CH3CH2OH")
    with osao.ase.Observer(atoms, diameter={"O": 4.0, "c": 3.0}, color={"C": "dimgray"},
                           opacity={"H": 0.5}, output=str(tmp_path / "a.*.png"),
                           size=(32, 32)) as viz:
        t = {s: viz._names.index(s) + 1 for s in ("C", "O", "H")}
        assert viz.context.type_radius(t["O"]) == 2.0 and viz.context.type_radius(t["C"]) == 1.5
        viz()
    with pytest.raises(osao.ArgumentError, match=r"color=\{'N': \.\.\.\}: no element 'N' among "
                       r"the types drawn \(C is type 1, O is type 2, H is type 3\)"):
        osao.ase.Observer(atoms, color={"N": "blue"}, output=str(tmp_path / "b.*.png"))
    (tmp_path / "p.pdb").write_text(PROTEIN_PDB)
    u = mda.Universe(str(tmp_path / "p.pdb"))
    radii = []

    def spy(self, *args, **kw):  # the render's own Context, asked at its frame
        radii.append(self.type_radius(4))
        return real(self, *args, **kw)

    real = osao.Context.execute
    monkeypatch.setattr(osao.Context, "execute", spy)
    osao.mdanalysis.render(u, diameter={"S": 5.0}, element=["C", "N", "O", "S", "H"],
                           output=str(tmp_path / "m.*.png"), size=(32, 32))
    assert radii == [2.5]  # S is the 4th listed


def test_mdanalysis_element_list_is_the_type_order(tmp_path, monkeypatch):
    # A protein's first atoms are N, H, C, O, S: element=["C", "N", "O", "S", "H"] drew H as N
    # and O as S.
    mda = pytest.importorskip("MDAnalysis")
    import osao
    import osao.mdanalysis

    (tmp_path / "p.pdb").write_text(PROTEIN_PDB)
    u = mda.Universe(str(tmp_path / "p.pdb"))
    seen = spy_on_execute(monkeypatch)
    order = ["C", "N", "O", "S", "H"]
    osao.mdanalysis.render(u, element=order, output=str(tmp_path / "m.*.png"), size=(32, 32))
    assert seen[0][1] == [order.index(e) + 1 for e in ["N", "H", "C", "C", "O", "S"]]
    with pytest.raises(osao.ArgumentError, match=r"does not list H \(1 atom\), S \(1 atom\)"):
        osao.mdanalysis.render(u, element=["C", "N", "O"], output=str(tmp_path / "x.*.png"))
    # without element=: first seen, first type, and said
    lines = []
    osao.mdanalysis.render(u, output=str(tmp_path / "a.*.png"), size=(32, 32),
                           on_log=lines.append)
    assert "osao.mdanalysis: type 1 is N, type 2 is H, type 3 is C, type 4 is O, type 5 is S" \
        in lines


def test_openmm_element_list_is_the_type_order(tmp_path):
    openmm = pytest.importorskip("openmm")
    from openmm import app, unit

    import osao
    import osao.openmm

    system = openmm.System()
    topology = app.Topology()
    residue = topology.addResidue("HOH", topology.addChain())
    for e in (app.element.oxygen, app.element.hydrogen, app.element.hydrogen):
        system.addParticle(e.mass)
        topology.addAtom(e.symbol, e, residue)

    def simulation():
        s = app.Simulation(topology, system, openmm.VerletIntegrator(0.001),
                           openmm.Platform.getPlatformByName("Reference"))
        s.context.setPositions(np.array([[0, 0, 0], [0.096, 0, 0], [-0.024, 0.093, 0]])
                               * unit.nanometer)
        return s

    lines = []
    sim = simulation()
    reporter = osao.openmm.Reporter(1, element=["H", "O"], diameter={"O": 3.0},
                                    output=str(tmp_path / "w.*.png"), size=(32, 32),
                                    on_log=lines.append)
    assert reporter.context.type_radius(2) == 1.5
    sim.reporters.append(reporter)
    sim.step(1)
    reporter.close()
    assert list(reporter._types) == [2, 1, 1]
    assert "osao.openmm: type 1 is H, type 2 is O" in lines
    # osao's table: the atomic numbers, said; symbols as keys are the same numbers
    reporter = osao.openmm.Reporter(1, color={"O": "red"}, diameter={"H": 1.0},
                                    output=str(tmp_path / "t.*.png"), size=(32, 32),
                                    on_log=lines.append)
    assert reporter.context.type_radius(1) == 0.5
    sim = simulation()
    sim.reporters.append(reporter)
    sim.step(1)
    reporter.close()
    assert "osao.openmm: type 1 is H, type 8 is O" in lines
    reporter = osao.openmm.Reporter(1, element=["O"], output=str(tmp_path / "x.*.png"))
    sim = simulation()
    sim.reporters.append(reporter)
    with pytest.raises(osao.ArgumentError, match=r"element=\['O'\] does not list H \(2 atoms\)"):
        sim.step(1)
    reporter.close()


def test_openmm_draws_the_topologys_bonds(tmp_path):
    # topology.bonds() drawn with `bond`: a water's two O-H sticks; a topology without: said.
    openmm = pytest.importorskip("openmm")
    from openmm import app, unit
    from PIL import Image

    import osao
    import osao.openmm

    def water(bonded):
        system, topology = openmm.System(), app.Topology()
        residue = topology.addResidue("HOH", topology.addChain())
        atoms = []
        for e in (app.element.oxygen, app.element.hydrogen, app.element.hydrogen):
            system.addParticle(e.mass)
            atoms.append(topology.addAtom(e.symbol, e, residue))
        if bonded:
            topology.addBond(atoms[0], atoms[1]), topology.addBond(atoms[0], atoms[2])
        s = app.Simulation(topology, system, openmm.VerletIntegrator(0.001),
                           openmm.Platform.getPlatformByName("Reference"))
        s.context.setPositions(np.array([[0, 0, 0], [0.3, 0, 0], [-0.1, 0.28, 0]])
                               * unit.nanometer)
        return s

    lit = {}
    for name, kw in (("plain", {}), ("bonds", dict(bond=("atom", 0.3)))):
        sim = water(True)
        reporter = osao.openmm.Reporter(1, output=str(tmp_path / f"{name}.*.png"), size=(120, 120),
                                        ao="off", view=(0, 0), zoom="fit", **kw)
        sim.reporters.append(reporter)
        sim.step(1)
        reporter.close()
        if name == "bonds":
            assert reporter._bonds.tolist() == [[0, 1], [0, 2]]
        image = np.asarray(Image.open(tmp_path / f"{name}.000000001.png").convert("RGB"))
        lit[name] = (image.sum(axis=2) > 0).sum()
    assert lit["bonds"] > lit["plain"] * 1.2  # the sticks between the spheres
    sim = water(False)
    reporter = osao.openmm.Reporter(1, output=str(tmp_path / "n.*.png"), size=(32, 32),
                                    bond=("atom", 0.3))
    sim.reporters.append(reporter)
    with pytest.warns(osao.FrameWarning, match="but the topology has none"):
        sim.step(1)
    reporter.close()


def test_mdanalysis_draws_the_topologys_bonds(tmp_path):
    # A PDB's CONECT records are Universe.bonds: drawn with `bond`, between the atoms drawn.
    mda = pytest.importorskip("MDAnalysis")
    from PIL import Image

    import osao
    import osao.mdanalysis

    (tmp_path / "p.pdb").write_text(PROTEIN_PDB)
    u = mda.Universe(str(tmp_path / "p.pdb"))
    look = dict(size=(120, 120), ao="off", view=(0, 0), diameter=0.4, zoom="fit")
    pictures = {}
    for name, kw in (("plain", {}), ("bonds", dict(bond=("atom", 0.3)))):
        osao.mdanalysis.render(u, output=str(tmp_path / f"{name}.*.png"), **look, **kw)
        pictures[name] = np.asarray(Image.open(tmp_path / f"{name}.000000000.png").convert("RGB"))
    lit = {k: (a.sum(axis=2) > 0).sum() for k, a in pictures.items()}
    assert lit["bonds"] > lit["plain"] * 1.2  # the four bonds' sticks between the spheres
    # a selection: the bonds between its atoms only, as its indices
    from osao.mdanalysis import _bonds

    assert _bonds(u, u.select_atoms("index 2:5"), False).tolist() == [[0, 1], [1, 2]]
    # a Universe without bonds: said once
    (tmp_path / "n.pdb").write_text("\n".join(l for l in PROTEIN_PDB.splitlines()
                                              if not l.startswith("CONECT")) + "\n")
    with pytest.warns(osao.FrameWarning, match="the Universe has none between the atoms drawn"):
        osao.mdanalysis.render(mda.Universe(str(tmp_path / "n.pdb")), bond=("atom", 0.3),
                               output=str(tmp_path / "n.*.png"), size=(32, 32))


def test_ase_bonds_are_drawn_from_an_array_or_a_function(tmp_path):
    pytest.importorskip("ase")
    from ase import Atoms

    import osao.ase

    atoms = Atoms("CCC", positions=[[0, 0, 0], [3, 0, 0], [6, 0, 0]])
    calls = []

    def bonds(a):
        calls.append(a)
        return [[0, 1]]

    with osao.ase.Observer(atoms, bonds=bonds, bond=("atom", 0.3),
                           output=str(tmp_path / "b.*.png"), size=(32, 32)) as viz:
        viz()
    assert calls == [atoms]


def test_intervals_are_refused_alike_in_every_bridge(tmp_path):
    # Reporter(2.5) drew every 2nd step, attach(interval=0) reached ASE, Reporter(0) was refused:
    # now one rule and one message. Reporter(file, interval), as OpenMM's reporters, is taken.
    pytest.importorskip("ase")
    mda = pytest.importorskip("MDAnalysis")
    from ase import Atoms
    from ase.md.verlet import VelocityVerlet

    import osao
    import osao.ase
    import osao.mdanalysis

    atoms = Atoms("Cu", positions=[[0, 0, 0]])
    from ase.calculators.emt import EMT

    atoms.calc = EMT()
    dyn = VelocityVerlet(atoms, timestep=1.0)
    for bad in (0, -3, 2.5, "10", True):
        with pytest.raises(osao.ArgumentError, match=r"osao.ase.attach: interval must be a whole "
                           r"number of steps, 1 or more, not "):
            osao.ase.attach(dyn, interval=bad, output=str(tmp_path / "a.*.png"))
    u = mda.Universe.empty(2, trajectory=True)
    with pytest.raises(osao.ArgumentError, match=r"render: step must be a whole number of steps"):
        osao.mdanalysis.render(u, step=0, output=str(tmp_path / "m.*.png"))
    openmm = pytest.importorskip("openmm")
    import osao.openmm

    for bad in (0, -5, 2.5):
        with pytest.raises(osao.ArgumentError, match=r"osao.openmm.Reporter: interval must be a "
                           r"whole number of steps, 1 or more, not "):
            osao.openmm.Reporter(bad, output=str(tmp_path / "o.*.png"))
    r = osao.openmm.Reporter(str(tmp_path / "f.*.png"), 10)
    assert r.interval == 10 and r.context.output == str(tmp_path / "f.*.png")
    r.close()
    r = osao.openmm.Reporter(reportInterval=5, output=str(tmp_path / "k.*.png"))
    assert r.interval == 5
    r.close()
    r = osao.openmm.Reporter(str(tmp_path / "g.*.png"), reportInterval=7)
    assert r.interval == 7 and r.context.output == str(tmp_path / "g.*.png")
    r.close()
    with pytest.raises(osao.ArgumentError, match=r"the first argument is the interval in steps"):
        osao.openmm.Reporter(str(tmp_path / "h.*.png"), output=str(tmp_path / "i.*.png"))
