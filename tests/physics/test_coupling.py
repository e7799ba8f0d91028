"""SPH-FEM coupling: action = -reaction (force and moment), hydrostatic water on an elastic plate."""

import numpy as np
import pytest

from sphfem.case import load_case
from sphfem.coupling.surface import locate
from sphfem.fem.mesh import Mesh
from sphfem.simulation import Simulation
from tests.conftest import CASES, read_probes

W_ANALYTIC = -7.06e-5  # clamped strip, q = g (rho H + rho_s h), nu = 0.3 (src/sphfem/reference/README.md)


def fluid_inside_body(sim, body) -> int:
    deformed = Mesh(body.mesh.points + body.u, body.mesh.cells, body.mesh.element)
    s = sim.fluid.state
    fl = s.fluid == 1
    elem, _ = locate(deformed, s.pos[fl, : body.dim], tol=-1e-9)
    return int(np.sum(elem >= 0))


def test_force_and_moment_on_nodes_are_minus_what_the_fluid_receives():
    case = load_case(CASES / "hydrostatic_plate_2d.toml", ["output.vtk=false"])
    sim = Simulation(case)
    for _ in range(30):
        sim.step()
    fluid, body, coupling = sim.fluid, sim.solids[0], sim.couplings[0]
    fluid._rates()  # one rate evaluation on the current state, whose boundary forces go to the nodes
    coupling.forces_to_nodes(fluid.state)
    x_nodes = body.mesh.points + body.u
    f_nodes = body.f_coupling.sum(axis=0)
    m_nodes = np.sum(x_nodes[:, 0] * body.f_coupling[:, 1] - x_nodes[:, 1] * body.f_coupling[:, 0])
    # what the fluid receives from the plate's particles: the rates with and without them (zero mass)
    s = fluid.state
    acc_all = s.acc.copy()
    mass = s.mass.copy()
    s.mass[coupling.rows] = 0.0
    fluid._rates()
    acc_without = s.acc.copy()
    s.mass[:] = mass
    fl = s.fluid == 1
    f_fluid = (s.mass[fl, None] * (acc_all[fl] - acc_without[fl])).sum(axis=0)[:2]
    x = s.pos[fl]
    df = s.mass[fl, None] * (acc_all[fl] - acc_without[fl])
    m_fluid = np.sum(x[:, 0] * df[:, 1] - x[:, 1] * df[:, 0])
    scale = np.abs(f_nodes).max()
    assert scale > 1e4  # the plate carries the water column, about 19.6 kN/m
    np.testing.assert_allclose(f_nodes, -f_fluid, rtol=0, atol=1e-10 * scale)
    assert m_nodes == pytest.approx(-m_fluid, rel=1e-10, abs=1e-10 * scale)


def test_hydrostatic_plate_deflection(tmp_path):
    case = load_case(CASES / "hydrostatic_plate_2d.toml", ["time.end=1.0", "output.vtk=false"])
    sim = Simulation(case, tmp_path / "plate")
    inside = []

    def no_penetration(s):
        if s.steps % 500 == 0:
            inside.append(fluid_inside_body(s, s.solids[0]))

    sim.hooks.append(no_penetration)
    summary = sim.run()
    assert summary["status"] == "completed"
    probes = read_probes(tmp_path / "plate" / "probes.csv")
    settled = probes["t"] >= 0.5
    w = probes["w_mid_y"][settled].mean()
    # measured -7.09e-5 (+0.5 %) with T6 20 x 1 and dx = 0.025; the analytic strip ignores shear (~3 %)
    assert w == pytest.approx(W_ANALYTIC, rel=0.03)
    # the plate carries the water's weight (less what the side walls hold by friction)
    assert -probes["F_plate_y"][settled].mean() == pytest.approx(1000 * 9.81 * 2.0, rel=0.03)
    inside.append(fluid_inside_body(sim, sim.solids[0]))
    assert max(inside) == 0


def test_elastic_plate_starts_at_rest_under_its_weight(run_case):
    """solid.initial = 'static' (the default in a fluid case): the plate's tip displacement and largest von Mises
    stress stay within 1 % of their static values until the water arrives (~0.125 s); 'unloaded' rings."""
    common = ("time.end=0.1", "output.vtk=false", "output.probe_interval=0.002")
    _, settled, _ = run_case("dam_break_elastic_plate_2d.toml", *common)
    _, ringing, _ = run_case("dam_break_elastic_plate_2d.toml", *common, 'solid.0.initial="unloaded"')
    for probes, quiet in ((settled, True), (ringing, False)):
        tip, vm = probes["tip_y"], probes["vm_max"]
        static_tip, static_vm = tip[0], vm[0]
        if quiet:
            assert static_tip < 0 and static_vm > 0  # compressed by its weight from the start
            assert np.max(np.abs(tip - static_tip)) < 0.01 * abs(static_tip)
            assert np.max(np.abs(vm - static_vm)) < 0.01 * static_vm
        else:  # from u = 0 the weight sets it oscillating about the static shape
            assert static_tip == 0.0
            assert np.max(np.abs(tip - settled["tip_y"][0])) > 0.5 * abs(settled["tip_y"][0])
