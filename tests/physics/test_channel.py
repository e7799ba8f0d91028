"""Periodic channels against their analytic series (validation/reference/README.md): transient Poiseuille flow
(Morris, Fox & Zhu 1997) and Couette start-up, through the shipped case files. Target of issue 4: the largest
error below 2 % of the steady peak speed at t = 0.0225, 0.045, 0.1125, 0.225 s and at steady state.
Measured at dx = d/40: Poiseuille 0.5, 0.6, 0.8, 1.1, 1.7 %; Couette 0.4, 0.4, 0.4, 0.2, 0.0 %.
"""

import numpy as np
import pytest

from sphfem.case import load_case
from sphfem.simulation import Simulation
from tests.conftest import CASES

D, NU = 1e-3, 1e-6
TIMES = [0.0225, 0.045, 0.1125, 0.225, 1.0]  # 1 s is steady: the slowest mode has decayed by exp(-pi^2)


def poiseuille(y, t, F=1e-4, n=200):
    u = F / (2 * NU) * y * (D - y)
    for k in range(n):
        m = 2 * k + 1
        u -= 4 * F * D**2 / (NU * np.pi**3 * m**3) * np.sin(m * np.pi * y / D) * np.exp(-(m**2) * np.pi**2 * NU * t / D**2)
    return u


def couette(y, t, U=1.25e-5, n=400):
    u = U * y / D
    for k in range(1, n):
        u += 2 * U * (-1) ** k / (k * np.pi) * np.sin(k * np.pi * y / D) * np.exp(-(k**2) * np.pi**2 * NU * t / D**2)
    return u


@pytest.mark.parametrize("case, exact, peak", [("poiseuille_2d.toml", poiseuille, 1e-4 * D**2 / (8 * NU)),
                                               ("couette_2d.toml", couette, 1.25e-5)])
def test_channel_start_up(case, exact, peak):
    sim = Simulation(load_case(CASES / case, ["output.vtk=false"]))
    for t in TIMES:
        while sim.t < t - 1e-12:
            sim.dt = min(sim.dt, t - sim.t)
            sim.step()
        s = sim.state
        fl = s.fluid == 1
        err = np.abs(s.vel[fl, 0] - exact(s.pos[fl, 1], sim.t)).max()
        assert err < 0.02 * peak, f"t = {sim.t}: error {err / peak:.2%} of the peak"
        assert np.abs(s.vel[fl, 1]).max() < 1e-4 * peak
    assert np.all((s.pos[fl, 0] >= 0) & (s.pos[fl, 0] < D))  # the periodic wrap keeps fluid in one period
