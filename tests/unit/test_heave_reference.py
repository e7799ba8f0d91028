"""The linear potential-flow reference of the floating box's heave (sphfem.results.heave) against what is known
exactly: the tank's sloshing frequencies and the added mass of a flat plate on the surface."""

import numpy as np
import pytest

from sphfem.results.heave import G, Tank, added_mass, heave, sloshing_frequencies, up_crossing_periods


def test_sloshing_frequencies_of_a_tank_without_a_box():
    """omega_n^2 = g k_n tanh(k_n D), k_n = n pi / L (Lamb 1932, art. 257), the first four modes, and the error
    falls as h^2."""
    tank = Tank(length=1.6, depth=0.46, x0=0.8, x1=0.8, draft=0.0, mass=0.0)
    k = np.arange(1, 5) * np.pi / tank.length
    exact = np.sqrt(G * k * np.tanh(k * tank.depth))
    coarse = sloshing_frequencies(tank, 0.02, 4) / exact - 1.0
    fine = sloshing_frequencies(tank, 0.01, 4) / exact - 1.0
    assert np.all(np.abs(fine) < 3e-4)
    np.testing.assert_allclose(coarse / fine, 4.0, rtol=0.05)


def test_added_mass_of_a_plate_on_the_surface_is_lambs():
    """A plate of width B heaving on the surface at high frequency carries half the added mass of a plate in an
    unbounded fluid, rho pi B^2 / 8 (Lamb 1932, art. 71). The plate's edges make the error first order in h:
    extrapolated from two grids, in a tank 20 B long and 10 B deep (the walls' own effect is of order (B/D)^2)."""
    tank = Tank(length=4.0, depth=2.0, x0=1.9, x1=2.1, draft=0.0, mass=0.0)
    lamb = 1000.0 * np.pi * 0.2**2 / 8.0
    coarse, fine = added_mass(tank, 0.01) / lamb, added_mass(tank, 0.005) / lamb
    assert 0.95 < coarse < fine < 1.0
    assert 2.0 * fine - coarse == pytest.approx(1.0, abs=0.004)


def test_the_heave_conserves_volume_and_rings_at_its_period():
    """The box released 0.02 m above its draft: the water's level and the box meet again at rest where the
    volume says (the mean over the run), and the period is the same on two grids within 0.5 %."""
    tank = Tank(length=1.6, depth=0.46, x0=0.7, x1=0.9, draft=0.3, mass=60.0)
    t = np.arange(0.0, 4.0, 0.002)
    coarse, fine = heave(tank, 0.02, 0.02, t), heave(tank, 0.01, 0.02, t)
    assert fine[0] == 0.02
    # at rest, the box's extra 0.02 x B of water under it lifts the level and the box by 0.02 B / L
    assert fine[t > 0.2].mean() == pytest.approx(0.02 * 0.2 / 1.6, abs=1e-3)
    assert up_crossing_periods(t, coarse).mean() == pytest.approx(up_crossing_periods(t, fine).mean(), rel=0.005)
