"""2-D dam break (Martin & Moyce 1952, n^2 = 2, a = 2.25 in) at test resolution dx = a/20."""

import numpy as np
import pytest

from tests.conftest import REFERENCE

A = 0.05715
G = 9.81


def front_error(probes, reference: str, length: float) -> float:
    ref = np.loadtxt(REFERENCE / reference, delimiter=",", skiprows=1)
    ref = ref[(ref[:, 0] > 0) & (ref[:, 0] <= 3.0)]
    t_star = probes["t"] * np.sqrt(2 * G / length)
    z = np.interp(ref[:, 0], t_star, probes["front"] / length)
    return float(np.sqrt(np.mean(((z - ref[:, 1]) / ref[:, 1]) ** 2)))


BEFORE = ('physics.scheme="delta_sph"', "physics.shifting=false", "physics.surface_floor=false")


@pytest.mark.parametrize("physics, bound", [(BEFORE, 0.12), ((), 0.13)], ids=["delta_sph", "default"])
def test_front_against_experiments(run_case, physics, bound):
    """The SPH front leads both experiments at T <= 3 (gate opening and floor friction in the experiments; see
    validation/dam_break_2d.py). With the physics it was validated with (delta-SPH, no shifting, free surface in
    tension): measured 0.109 (Martin & Moyce) and 0.092 (Koshizuka & Oka), guard 0.12. The defaults since issue 9
    (Riemann scheme, shifting, no tension at the free surface, chosen for impact loads) lead further: measured
    0.124 / 0.110, guard 0.13 -- a regression of the front that docs/validation.md reports."""
    # T = t sqrt(2g/a) <= 3 is t <= 0.163 s
    summary, probes, _ = run_case("dam_break_2d.toml", "time.end=0.17", "output.vtk=false", *physics)
    assert summary["status"] == "completed" and summary["removed_particles"] == 0
    assert probes["front"][0] == np.float64(A) or abs(probes["front"][0] - A) < 1e-9
    # the front only advances
    assert np.all(np.diff(probes["front"]) > -0.5 * 0.0028575)
    err_mm = front_error(probes, "martin_moyce_1952_n2_a2.25in.csv", A)
    err_ko = front_error(probes, "koshizuka_oka_1996.csv", A)
    assert err_mm < bound
    assert err_ko < bound
    np.testing.assert_allclose(probes["mass"], probes["mass"][0], rtol=1e-13)
