"""Periodic channel (cases/poiseuille_2d.toml): Poiseuille flow between dynamic-boundary plates.

The issue-4 target (largest error below 2 % of the steady peak, Morris et al. 1997) is NOT met yet: dynamic
boundary particles at rest put the effective no-slip plane about 0.8 dx behind each wall face, so the steady peak
is 16 % high (d_eff = 1.079 d). What holds, and is checked here: the flow is a symmetric parabola, nothing
moves across the channel, and d_eff lies within the wall's first particle layer on each side.
"""

import numpy as np

from sphfem.case import load_case
from sphfem.simulation import Simulation
from tests.conftest import CASES

F, D, NU, DX = 1e-4, 1e-3, 1e-6, 5e-5


def test_poiseuille_profile_is_a_symmetric_parabola():
    sim = Simulation(load_case(CASES / "poiseuille_2d.toml", ["output.vtk=false"]))
    while sim.t < 1.0 - 1e-12:
        sim.dt = min(sim.dt, 1.0 - sim.t)
        sim.step()
    s = sim.state
    fl = s.fluid == 1
    y, u = s.pos[fl, 1], s.vel[fl, 0]
    assert np.all((s.pos[fl, 0] >= 0) & (s.pos[fl, 0] < D))  # periodic wrap keeps fluid in the period
    assert np.abs(s.vel[fl, 1]).max() < 1e-4 * u.max()  # measured 8e-6
    a, b, c = np.polyfit(y, u, 2)
    fit = np.polyval([a, b, c], y)
    assert np.sqrt(np.mean((u - fit) ** 2)) < 0.01 * u.max()
    vertex = -b / (2 * a)
    assert abs(vertex - D / 2) < 0.01 * D
    # steady peak F d_eff^2 / (8 nu): the effective gap between the no-slip planes
    d_eff = np.sqrt(8 * NU * u.max() / F)
    assert D < d_eff < D + 2 * DX
