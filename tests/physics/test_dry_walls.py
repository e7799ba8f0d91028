"""Dynamic walls with a cover debt (physics.dry_wall_debt, sph/boundary.py): a wall the flow wets later holds it
where a wall wet from the start does."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from sphfem.case import load_case
from sphfem.simulation import Simulation
from sphfem.sph.kernels import KERNELS, kernel_w
from sphfem.sph.system import build_particles

# the 2-D SPHERIC Test 2 geometry without the box: a column 1.228 m long and 0.55 m deep at the end of a 3.22 m tank
DRY_FLOOR = """
dim = 2
[particles]
dx = {dx}
[tank]
size = [3.22, 1.0]
[[fluid]]
min = [1.992, 0.0]
max = [3.22, 0.55]
[time]
end = {end}
[output]
vtk = false
"""


def test_debt_is_the_cover_the_open_lattice_would_give():
    """Each wall particle starts rho0 C_open below its hydrostatic density, C_open = sum V W over the lattice
    points within its reach that no fluid holds: none where the water stands all round it (the reservoir's floor),
    the whole lattice's cover on the dry floor (checked here against a direct sum over the tank's lattice)."""
    dx = 0.04
    case = load_case(DRY_FLOOR.format(dx=dx, end=0.1))
    plain, _ = build_particles(case)
    owing, _ = build_particles(load_case(DRY_FLOOR.format(dx=dx, end=0.1), ["physics.dry_wall_debt=true"]))
    wall = plain.fluid == 0
    x = plain.pos[wall, :2]
    debt = (plain.rho[wall] - owing.rho[wall]) / case.physics.rho0
    h = case.h_over_dx * dx
    under_water = (x[:, 0] > 1.992 + 2 * h) & (x[:, 0] < 3.22 - 2 * h) & (x[:, 1] < 0.0)
    np.testing.assert_array_equal(debt[under_water], 0.0)
    # the dry floor, away from the column and the end wall: the tank's lattice above it, dx/2 off the face
    dry = (x[:, 0] > 0.5) & (x[:, 0] < 1.5) & (x[:, 1] < 0.0)
    lattice = np.stack(np.meshgrid(np.arange(0.5, 3.22 / dx) * dx, np.arange(0.5, 1.0 / dx) * dx), -1).reshape(-1, 2)
    kid = KERNELS[case.physics.kernel]
    expect = np.array([sum(dx**2 * kernel_w(kid, np.linalg.norm(lattice[j] - p), h, 2) for j in near)
                       for p, near in zip(x[dry], cKDTree(lattice).query_ball_point(x[dry], 2 * h))])
    assert expect.min() > 0.0  # the first two layers are within reach
    np.testing.assert_allclose(debt[dry], expect, rtol=1e-12)


def lowest_over_the_floor(state, dx, lo, hi):
    """Median over columns dx wide (x in [lo, hi]) of the lowest fluid particle's height above the floor's face."""
    fl = state.fluid == 1
    x, z = state.pos[fl, 0], state.pos[fl, 1]
    sel = (x > lo) & (x < hi)
    col = ((x[sel] - lo) / dx).astype(int)
    low = np.full(col.max() + 1, np.inf)
    np.minimum.at(low, col, z[sel])
    return float(np.median(low[np.isfinite(low)])) / dx


def test_a_flow_over_a_dry_floor_stays_on_it(tmp_path):
    """The flow rides where the reservoir's water stands, dx/2 off the floor, instead of about h above it.
    Measured at dx = 0.04 m (the median lowest particle over x = 1.3-1.7 m, in dx, at 0.3 / 0.4 / 0.5 / 0.6 s):
    0.46 / 0.55 / 0.44 / 0.36 with the debt; without it 2.15 / 2.15 / 2.26 / 2.07, and the reservoir's water
    (x = 2.6-3.1 m) 0.46 / 0.45 / 0.44 / 0.42 with either."""
    dx = 0.04
    sim = Simulation(load_case(DRY_FLOOR.format(dx=dx, end=0.5), ["physics.dry_wall_debt=true"]), tmp_path / "run")
    summary = sim.run()
    assert summary["status"] == "completed" and summary["removed_particles"] == 0
    assert lowest_over_the_floor(sim.state, dx, 1.3, 1.7) < 0.75
    assert lowest_over_the_floor(sim.state, dx, 2.6, 3.1) == pytest.approx(0.45, abs=0.1)
