"""2-D dam break (Martin & Moyce 1952, n^2 = 2, a = 2.25 in) at test resolution dx = a/20."""

import numpy as np

from tests.conftest import REFERENCE

A = 0.05715
G = 9.81


def front_error(probes, reference: str, length: float) -> float:
    ref = np.loadtxt(REFERENCE / reference, delimiter=",", skiprows=1)
    ref = ref[(ref[:, 0] > 0) & (ref[:, 0] <= 3.0)]
    t_star = probes["t"] * np.sqrt(2 * G / length)
    z = np.interp(ref[:, 0], t_star, probes["front"] / length)
    return float(np.sqrt(np.mean(((z - ref[:, 1]) / ref[:, 1]) ** 2)))


def test_front_against_experiments(run_case):
    # T = t sqrt(2g/a) <= 3 is t <= 0.163 s
    summary, probes, _ = run_case("dam_break_2d.toml", "time.end=0.17", "output.vtk=false")
    assert summary["status"] == "completed" and summary["removed_particles"] == 0
    assert probes["front"][0] == np.float64(A) or abs(probes["front"][0] - A) < 1e-9
    # the front only advances
    assert np.all(np.diff(probes["front"]) > -0.5 * 0.0028575)
    err_mm = front_error(probes, "martin_moyce_1952_n2_a2.25in.csv", A)
    err_ko = front_error(probes, "koshizuka_oka_1996.csv", A)
    # measured 0.105 (Martin & Moyce) and 0.110 (Koshizuka & Oka): the SPH front leads both experiments by
    # ~10 % at T <= 3 (gate opening and floor friction in the experiments); see validation/dam_break_2d.py
    assert err_mm < 0.12
    assert err_ko < 0.12
    np.testing.assert_allclose(probes["mass"], probes["mass"][0], rtol=1e-13)
