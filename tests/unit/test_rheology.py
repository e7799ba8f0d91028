"""Each rheology law's effective viscosity against its formula on prescribed shear rates."""

import numpy as np
import pytest

from sphfem.sph.rheology import RHEOLOGY, effective_viscosity

RATES = np.array([1e-9, 1e-4, 1e-2, 0.5, 3.0, 40.0, 1e3])


def ev(name, gd, mu0=0.0, K=0.0, n=1.0, tau_y=0.0, m=0.0, mu_max=1e30):
    return np.array([effective_viscosity(RHEOLOGY[name], g, mu0, K, n, tau_y, m, mu_max) for g in gd])


def test_newtonian():
    np.testing.assert_allclose(ev("newtonian", RATES, mu0=1e-3), 1e-3, rtol=1e-15)


def test_power_law():
    K, n = 2.0, 0.4
    np.testing.assert_allclose(ev("power_law", RATES, K=K, n=n), K * RATES ** (n - 1), rtol=1e-12)


def test_bingham_papanastasiou():
    mu_p, tau_y, m = 0.05, 20.0, 100.0
    expect = mu_p + tau_y * (1 - np.exp(-m * RATES)) / RATES
    np.testing.assert_allclose(ev("bingham", RATES, mu0=mu_p, tau_y=tau_y, m=m), expect, rtol=1e-6)
    # shear stress mu * gamma_dot tends to tau_y + mu_p gamma_dot once m gamma_dot >> 1
    tau = ev("bingham", np.array([10.0]), mu0=mu_p, tau_y=tau_y, m=m) * 10.0
    assert tau[0] == pytest.approx(tau_y + mu_p * 10.0, rel=1e-12)
    # at rest: the finite limit tau_y m + mu_p
    assert ev("bingham", np.array([0.0]), mu0=mu_p, tau_y=tau_y, m=m)[0] == pytest.approx(mu_p + tau_y * m)


def test_herschel_bulkley_papanastasiou_and_cap():
    K, n, tau_y, m = 1.5, 0.6, 30.0, 500.0
    expect = K * RATES ** (n - 1) + tau_y * (1 - np.exp(-m * RATES)) / RATES
    np.testing.assert_allclose(ev("herschel_bulkley", RATES, K=K, n=n, tau_y=tau_y, m=m)[1:], expect[1:], rtol=1e-6)
    capped = ev("herschel_bulkley", RATES, K=K, n=n, tau_y=tau_y, m=m, mu_max=100.0)
    assert capped.max() == 100.0 and np.all(capped <= 100.0)
