"""physics.wall_pressure = 'adami': Adami, Hu & Adams (2012)'s wall pressure at each fixed boundary particle, and
with the Riemann scheme the fluid-wall Riemann dissipation along the wall's normal (sph.boundary, sph.terms)."""

import numpy as np
import pytest

from sphfem.case import load_case
from sphfem.simulation import Simulation
from tests.conftest import CASES
from tests.physics.test_hydrostatic import NARROW, WIDTH, assert_tank_pressures

RHO, G = 1000.0, 9.81
ADAMI = 'physics.wall_pressure="adami"'


def test_a_wall_particle_takes_the_fluids_pressure_plus_the_hydrostatic_difference():
    """In the tank at its hydrostatic start, each floor particle under the water's middle (every depth behind the
    face, 0.5-2.5 dx) reads rho g (H - z) of its own height: the Shepard mean of p_f + rho_f g . (x_w - x_f) over
    a linear pressure is exact but for the fluid's density, above rho0 by p / c0^2 (1 % at the floor), in the
    lever (measured: up to 5.8 Pa, 6e-4 rho g H, at the deepest layer). A sign error in the lever would read
    2 rho g d off (0.02-0.1 rho g H)."""
    case = load_case(CASES / "hydrostatic_2d.toml", [*NARROW, ADAMI])
    sim = Simulation(case)
    s = sim.fluid.state
    floor = (s.fluid == 0) & (s.pos[:, 1] < 0.0) & (np.abs(s.pos[:, 0] - WIDTH / 2) < 0.1)
    assert floor.sum() >= 3 * 10
    depth = 1.0
    np.testing.assert_allclose(s.p[floor], RHO * G * (depth - s.pos[floor, 1]), rtol=0, atol=1e-3 * RHO * G * depth)


def test_the_tank_at_rest_with_adami_walls(run_case):
    """The narrowed 2-D tank at rest: hydrostatic (the fluid within 3 %, the wall's load within 1 %), still, the
    fluid dx/2 from the faces where it started (measured: +0.40 % at the first layer, +1.25 % at half depth, the
    wall's load +0.08 % and +0.09 %; largest speed 0.26 % of sqrt(gH); the fluid 0.48 dx from the side walls)."""
    summary, probes, sim = run_case("hydrostatic_2d.toml", *NARROW, ADAMI)
    assert summary["status"] == "completed" and summary["removed_particles"] == 0
    assert summary["wall_guarded"] == 0
    dx, depth = 0.02, 1.0
    assert_tank_pressures(probes)
    s = sim.state
    fl = s.fluid == 1
    assert np.linalg.norm(s.vel[fl], axis=1).max() < 0.01 * np.sqrt(G * depth)
    assert s.pos[fl, 1].min() > 0.3 * dx and s.pos[fl, 0].min() > 0.3 * dx and s.pos[fl, 0].max() < WIDTH - 0.3 * dx


def wall_force_and_particle(sim, i, v):
    """The fluid's force on all wall particles and the force on fluid particle ``i`` after a pair pass with ``i``
    moving at ``v``."""
    fl = sim.fluid
    s = fl.state
    s.vel[i, :2] = v
    fl._rates(0.0)
    wall = s.fluid == 0
    return (s.mass[wall, None] * s.acc[wall]).sum(axis=0), s.mass[i] * s.acc[i].copy()


@pytest.mark.parametrize("mode, riemann_wall", [("adami", True), ("dynamic", False)])
def test_the_wall_riemann_term_brakes_an_approach_and_not_a_slide(mode, riemann_wall):
    """One particle of the first layer over the floor set moving. Sliding along the floor at 0.5 m/s changes the
    force on the walls along the floor by nothing with adami walls, whose fluid-wall pairs take the Riemann
    dissipation along the wall's normal instead of the artificial viscosity along the pair (dynamic walls: the
    artificial viscosity drags the floor along, by 0.52 N/m). Moving into the floor at 0.5 m/s, the Riemann
    pressure beta rho (2 v_n), beta = 3 (2 v_n), pushes the walls down harder by 20.2 N/m, five times the
    particle's weight (dynamic walls' artificial viscosity: 2.2 N/m), and the walls' change is the particle's own,
    opposite (the pairs' forces are antisymmetric)."""
    case = load_case(CASES / "hydrostatic_2d.toml", [*NARROW, f'physics.wall_pressure="{mode}"'])
    sim = Simulation(case)
    s = sim.fluid.state
    fl = np.nonzero(s.fluid == 1)[0]
    i = fl[np.argmin(np.abs(s.pos[fl, 0] - WIDTH / 2) + s.pos[fl, 1])]  # the first layer, mid-floor
    weight = s.mass[i] * G
    rest, rest_i = wall_force_and_particle(sim, i, (0.0, 0.0))
    slide, _ = wall_force_and_particle(sim, i, (0.5, 0.0))
    into, into_i = wall_force_and_particle(sim, i, (0.0, -0.5))
    np.testing.assert_allclose(into - rest, -(into_i - rest_i), rtol=0, atol=1e-9 * abs(rest[1]))
    if riemann_wall:
        assert abs(slide[0] - rest[0]) < 1e-9 * abs(rest[1])
        assert into[1] - rest[1] < -2.0 * weight
    else:
        assert slide[0] - rest[0] > 0.05 * weight
        assert into[1] - rest[1] > -weight
