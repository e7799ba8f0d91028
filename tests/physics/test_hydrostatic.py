"""Tanks at rest: pressure against rho g (H - z), no drift, no wall penetration, mass conserved."""

import numpy as np
import pytest

RHO, G = 1000.0, 9.81


def settled_mean(probes, name, after):
    sel = probes["t"] >= after
    return probes[name][sel].mean()


# The shipped 2-D tank (hydrostatic_2d.toml) narrowed from 1 m to 0.5 m, the water still 1 m deep, its probes
# moved with it (the floor's and the fluid's to the centre x = 0.25, the side wall's sensor to x = 0.5): half the
# particles of the shipped tank, for the suite's time; the walls stand closer, which takes nothing off the test.
WIDTH = 0.5
NARROW = ("time.end=2.0", "output.vtk=false", f"tank.size=[{WIDTH}, 1.2]", f"fluid.0.max=[{WIDTH}, 1.0]",
          f"probe.0.position=[{WIDTH / 2}, 0.01]", f"probe.1.position=[{WIDTH / 2}, 0.5]",
          f"probe.2.position=[{WIDTH}, 0.5]", f"probe.3.position=[{WIDTH / 2}, 0.0]")


def assert_tank_pressures(probes, after=1.5, dx=0.02, depth=1.0):
    """The 2-D tank at rest (``NARROW``), averaged from ``after`` on (several acoustic periods 4H/c0 = 0.13 s):
    the fluid's pressure at the first layer and half depth within 3 %, the wall's load on the side wall at half
    depth and on the floor within 1 %."""
    assert settled_mean(probes, "p_bottom", after) == pytest.approx(RHO * G * (depth - dx / 2), rel=0.03)
    assert settled_mean(probes, "p_mid", after) == pytest.approx(RHO * G * depth / 2, rel=0.03)
    assert settled_mean(probes, "p_wall_side", after) == pytest.approx(RHO * G * depth / 2, rel=0.01)
    assert settled_mean(probes, "p_wall_floor", after) == pytest.approx(RHO * G * depth, rel=0.01)


def test_hydrostatic_2d(run_case):
    summary, probes, sim = run_case("hydrostatic_2d.toml", *NARROW)
    assert summary["status"] == "completed"
    depth = 1.0
    # over the last 0.5 s, measured in the narrowed tank: the fluid's pressure +0.35 % at the first layer and +1.2 %
    # at half depth, the wall's load under a sensor face (reading = "wall") +0.01 % on the side wall and +0.05 % on
    # the floor; largest speed 0.45 % of sqrt(gH) (the shipped 1 m tank: the wall's load -0.1 % and -0.0 %)
    assert_tank_pressures(probes)
    s = sim.state
    fl = s.fluid == 1
    vmax = np.linalg.norm(s.vel[fl], axis=1).max()
    assert vmax < 0.01 * np.sqrt(G * depth)
    # no fluid particle inside or beyond a wall (wall faces at x = 0, x = 1, y = 0)
    assert s.pos[fl, 0].min() > 0 and s.pos[fl, 0].max() < WIDTH and s.pos[fl, 1].min() > 0
    assert summary["removed_particles"] == 0
    np.testing.assert_allclose(probes["mass"], probes["mass"][0], rtol=1e-13, atol=0)


def test_hydrostatic_3d(run_case, tmp_path):
    """The shipped 3-D tank narrowed to 0.2 x 0.2 m (0.4 m of water: walls and corners close all round; 6.7 k
    particles instead of 17 k, for the suite's time) at rest, within 5 % of hydrostatic, run to 0.6 s instead of
    the case's 0.8 s. Measured on the default body-centred lattice: at 0.6 s mean particle pressure +1.7 %, floor
    probe from 0.4 s -0.4 %, largest speed 0.75 % of sqrt(gH) (at 0.8 s: +1.9 %, -0.6 % from 0.6 s, 0.76 %; the
    cubic lattice at 0.8 s: +1.6 %, -0.6 %, 1.5 %)."""
    summary, probes, sim = run_case("hydrostatic_3d.toml", "output.vtk=false", "tank.size=[0.2, 0.2, 0.5]",
                                    "fluid.0.max=[0.2, 0.2, 0.4]", "probe.0.position=[0.1, 0.1, 0.01]",
                                    "time.end=0.6")
    assert summary["status"] == "completed"
    s = sim.state
    fl = s.fluid == 1
    # particle pressures against the hydrostatic law, away from the free surface
    depth = 0.4
    z = s.pos[fl, 2]
    deep = z < 0.6 * depth
    expect = RHO * G * (depth - z[deep])
    rel = np.abs(s.p[fl][deep].mean() - expect.mean()) / expect.mean()
    assert rel < 0.05
    assert settled_mean(probes, "p_bottom", 0.4) == pytest.approx(RHO * G * (depth - 0.01), rel=0.05)
    assert np.linalg.norm(s.vel[fl], axis=1).max() < 0.02 * np.sqrt(G * depth)
    assert summary["removed_particles"] == 0


def test_hydrostatic_3d_on_the_body_centred_lattice(run_case):
    """particles.lattice = 'bcc' through the real case path, fluid and walls on the tank's body-centred lattice:
    a small tank (0.12 m of water, 0.12 m square; 5 x 5 x 5 cubes of edge 0.024 m, 250 particles) holds rho0 V to
    round-off and stays hydrostatic and still over 0.3 s. Measured at 0.3 s: mean pressure below mid-depth +4.0 %
    (an instant of the acoustic ringing; cubic +3.0 %), largest speed 1.6 % of sqrt(gH) (cubic 1.4 %)."""
    depth = 0.12
    summary, _, sim = run_case("hydrostatic_3d.toml", "output.vtk=false", "particles.lattice=bcc", "time.end=0.3",
                               "tank.size=[0.12, 0.12, 0.2]", f"fluid.0.max=[0.12, 0.12, {depth}]",
                               "probe.0.position=[0.06, 0.06, 0.01]")
    assert summary["status"] == "completed"
    s = sim.state
    fl = s.fluid == 1
    assert fl.sum() == 250
    assert s.mass[fl].sum() == pytest.approx(RHO * 0.12 * 0.12 * depth, rel=1e-12)
    z = s.pos[fl, 2]
    deep = z < 0.5 * depth
    assert s.p[fl][deep].mean() == pytest.approx(RHO * G * (depth - z[deep]).mean(), rel=0.05)
    assert np.linalg.norm(s.vel[fl], axis=1).max() < 0.03 * np.sqrt(G * depth)


def test_hydrostatic_2d_mirror_walls(run_case):
    """The same tank with wall_pressure = 'mirror': hydrostatic within 3 %, at rest, the fluid dx/2 from the walls
    (measured in the narrowed tank: +0.08 % at the first layer, +1.2 % at half depth, largest speed 0.73 % of
    sqrt(gH), the fluid 0.47 dx from the side walls)."""
    summary, probes, sim = run_case("hydrostatic_2d.toml", *NARROW, 'physics.wall_pressure="mirror"')
    assert summary["status"] == "completed" and summary["removed_particles"] == 0
    dx, depth = 0.02, 1.0
    assert_tank_pressures(probes)  # the wall's load measured +0.06 %, +0.12 %
    s = sim.state
    fl = s.fluid == 1
    assert np.linalg.norm(s.vel[fl], axis=1).max() < 0.01 * np.sqrt(G * depth)
    # the dynamic walls keep the fluid about h off; mirror walls leave it where it started, dx/2 from the faces
    assert s.pos[fl, 1].min() > 0.3 * dx and s.pos[fl, 0].min() > 0.3 * dx and s.pos[fl, 0].max() < WIDTH - 0.3 * dx


def test_hydrostatic_2d_wall_diffusion(run_case):
    """The tank at rest with the wall particles' density diffusion on (physics.wall_diffusion = 0.1): it keeps the
    hydrostatic state (the diffusion carries the hydrostatic correction) -- pressure within 3 %, the wall's load
    within 1 %, at rest, nothing through the walls (measured in the narrowed tank +0.36 %, +1.2 %, +0.03 %, +0.06 %;
    largest speed 0.24 % of sqrt(gH))."""
    summary, probes, sim = run_case("hydrostatic_2d.toml", *NARROW, "physics.wall_diffusion=0.1")
    assert summary["status"] == "completed" and summary["removed_particles"] == 0
    depth = 1.0
    assert_tank_pressures(probes)
    s = sim.state
    fl = s.fluid == 1
    assert np.linalg.norm(s.vel[fl], axis=1).max() < 0.01 * np.sqrt(G * depth)
    assert s.pos[fl, 0].min() > 0 and s.pos[fl, 0].max() < WIDTH and s.pos[fl, 1].min() > 0


def test_tank_at_rest_without_density_diffusion(run_case):
    """The continuity equation takes the velocity at the step's end (sph/integrator.py). With the half-step
    velocity it did, every acoustic mode grew by (omega dt)^2 / 4 a step, and only the density diffusion held
    the tank at rest: without it (delta-SPH, no shifting) it blew up and stopped as unstable at 0.87 s (0.55 s at
    dx = 0.02 m). Measured now: largest speed 0.16 % of sqrt(gH) at 1 s (0.15 % at 0.02 m)."""
    summary, probes, sim = run_case("hydrostatic_2d.toml", "output.vtk=false", "particles.dx=0.04",
                                    'physics.scheme="delta_sph"', "physics.density_diffusion=false",
                                    "physics.shifting=false")
    assert summary["status"] == "completed"
    s = sim.state
    fl = s.fluid == 1
    assert np.linalg.norm(s.vel[fl], axis=1).max() < 0.01 * np.sqrt(G * 1.0)
    assert settled_mean(probes, "p_mid", 0.5) == pytest.approx(RHO * G * 0.5, rel=0.03)
