"""Impact loads: the Buchner (2002) wall-pressure dam break at test resolution, modified DBC walls at rest."""

import numpy as np

from sphfem.results.benchmarks import buchner_metrics
from sphfem.sph.boundary import box_ghosts, tank_ghosts

from .test_hydrostatic import NARROW, WIDTH, assert_tank_pressures

H, G, RHO = 0.6, 9.81, 1000.0


def test_buchner_wall_pressure_coarse(run_case):
    """H/dx = 25 to t sqrt(g/H) = 5, P1 the wall's load on its 9 mm face at 1 kHz: nothing removed; the first
    peak within the issue's 20 % (measured -3 %); not met at this resolution and guarded against regression: the
    sensor wets within 8 % of the measured time (measured +4.6 %, target 2 %) and the quasi-static pressure within
    20 % (measured -14 %, target 10 %). The fluid's kernel pressure on the same face (P1_fluid) reads the
    compressed corner's water hammer, 2.7x the measured peak; docs/validation.md has the finer runs."""
    summary, probes, _ = run_case("buchner_dam_break_2d.toml", f"particles.dx={H / 25}",
                                  f"time.end={5.0 / np.sqrt(G / H)}", "output.vtk=false")
    assert summary["status"] == "completed" and summary["removed_particles"] == 0
    scale = RHO * G * H
    m = buchner_metrics(probes["t"] * np.sqrt(G / H), probes["P1"] / scale, probes["P1_point"] / scale)
    assert abs(m["P1_peak_rel_err"]) < 0.2
    assert abs(m["P1_arrival_rel_err"]) < 0.08
    assert abs(m["P1_quasi_static_rel_err"]) < 0.2
    fluid = buchner_metrics(probes["t"] * np.sqrt(G / H), probes["P1_fluid"] / scale, probes["P1_point"] / scale)
    assert fluid["P1_peak_sim"] > 2.0 * m["P1_peak_sim"]
    # the instantaneous point value is kept beside the sensor
    assert "P1_point" in probes and np.max(np.abs(probes["P1_point"])) > 0


def test_hydrostatic_2d_mdbc(run_case):
    """First-order modified DBC (tank walls): hydrostatic within 3 %, at rest, the fluid dx/2 from the walls
    (measured in the narrowed tank: +0.44 % at the first layer, +1.3 % at half depth, largest speed 0.42 % of
    sqrt(gH))."""
    summary, probes, sim = run_case("hydrostatic_2d.toml", *NARROW, 'physics.wall_pressure="mdbc"')
    assert summary["status"] == "completed" and summary["removed_particles"] == 0
    dx, depth = 0.02, 1.0
    assert_tank_pressures(probes)  # the wall's load measured +0.16 %, +0.13 %
    s = sim.state
    fl = s.fluid == 1
    assert np.linalg.norm(s.vel[fl], axis=1).max() < 0.01 * np.sqrt(G * depth)
    assert s.pos[fl, 1].min() > 0.3 * dx and s.pos[fl, 0].min() > 0.3 * dx and s.pos[fl, 0].max() < WIDTH - 0.3 * dx


def test_ghost_nodes():
    """Mirror images: behind a tank face through that face (through the corner behind two); inside a box through
    its nearest face, through the edge at a tie, never through a face that stands on a tank wall."""
    mirrored = np.array([[True, True], [True, False]])
    x = np.array([[-0.01, 0.5, 0], [0.3, -0.02, 0], [-0.01, -0.03, 0], [1.02, 0.4, 0]])
    g = tank_ghosts(x, [1.0, 0.6], mirrored, 2)
    np.testing.assert_allclose(g, [[0.01, 0.5, 0], [0.3, 0.02, 0], [0.01, 0.03, 0], [0.98, 0.4, 0]])
    # a box on the floor from x = 0.4 to 0.5, up to y = 0.1: its floor face is the tank's, so never a mirror
    box = box_ghosts(np.array([[0.405, 0.05, 0], [0.45, 0.095, 0], [0.405, 0.095, 0], [0.48, 0.004, 0]]),
                     [0.4, 0.0], [0.5, 0.1], [1.0, 0.6], 2, 1e-4)
    np.testing.assert_allclose(box, [[0.395, 0.05, 0], [0.45, 0.105, 0], [0.395, 0.105, 0], [0.52, 0.004, 0]],
                               atol=1e-12)


def test_fem_ghosts_mirror_through_the_surface():
    """An FEM body's boundary particles mirror through the nearest point of its surface (faces on the tank walls
    left out): every ghost lies outside the body, as far outside as the particle is inside."""
    from sphfem.case import load_case
    from sphfem.coupling.surface import locate, surface_distance
    from sphfem.simulation import Simulation
    from tests.conftest import CASES

    sim = Simulation(load_case(CASES / "hydrostatic_plate_2d.toml", ['physics.wall_pressure="mdbc"']))
    c = sim.couplings[0]
    rows, ghost = c.ghosts(sim.state)
    mesh, dx = c.body.mesh, 0.025
    x = sim.state.pos[rows, :2]
    elem, _ = locate(mesh, ghost[:, :2], tol=-1e-9)
    assert np.all(elem < 0)
    depth = surface_distance(mesh, x, dx)
    # the plate spans the tank (x in [0, 1]): its end faces stand on the walls, so every ghost is above or below it
    outside = np.minimum(np.abs(ghost[:, 1] - 0.35), np.abs(ghost[:, 1] - 0.3))
    np.testing.assert_allclose(outside, np.minimum(np.abs(x[:, 1] - 0.35), np.abs(x[:, 1] - 0.3)), atol=dx / 8)
    assert np.all(depth <= outside + dx / 8)


DROP_CASE = """
title = "a drop striking the floor"
dim = 2
[particles]
dx = 0.01
[tank]
size = [0.4, 0.4]
[[fluid]]
min = [0.195, 0.03]
max = [0.205, 0.04]
[physics]
gravity = [0.0, -1e-9]
c0 = 10.0
[time]
end = 0.05
[output]
interval = 0.0
vtk = false
"""


def test_a_lone_drop_bounces_off_a_dynamic_wall(tmp_path):
    """Spray is fluid: one particle thrown at the floor compresses to about rho0 (1 + v/c0), the acoustic
    compression of a drop stopped by a wall, and bounces back at its speed (measured: peak density 1.098, 1.215,
    1.352, 1.694 rho0 and rebound 1.04, 1.05, 1.06, 1.05 v at v/c0 = 0.1, 0.2, 0.3, 0.5). The density guard's
    default upper limit, 2.0 rho0, keeps it at 0.3 c0, where DualSPHysics' 1.3 removes it."""
    from sphfem.case import load_case
    from sphfem.simulation import Simulation

    (tmp_path / "drop.toml").write_text(DROP_CASE)
    for ratio, removed_at_1_3 in ((0.1, 0), (0.3, 1)):
        results = []
        for limits in ([], ["physics.density_limits=[0.7, 1.3]"]):
            sim = Simulation(load_case(tmp_path / "drop.toml", limits), tmp_path / f"run_{ratio}_{len(limits)}")
            sim.state.vel[sim.state.fluid == 1, 1] = -10.0 * ratio
            peak = [1.0, -np.inf]

            def hook(s):
                fl = s.state.fluid == 1
                if fl.any():
                    peak[0] = max(peak[0], float(s.state.rho[fl].max()) / RHO)
                    peak[1] = float(s.state.vel[fl, 1].max())

            sim.hooks.append(hook)
            results.append((sim.run()["removed_particles"], *peak))
        (removed, rho_peak, rebound), (removed_tight, _, _) = results
        assert removed == 0
        assert 1.0 + 0.9 * ratio < rho_peak < 1.0 + 1.5 * ratio
        assert rebound / (10.0 * ratio) > 0.9
        assert removed_tight == removed_at_1_3
