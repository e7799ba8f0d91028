"""Barrier design numbers (sphfem.io.design) on cases with known answers."""

import numpy as np
import pytest

from sphfem.case import load_case
from sphfem.io.design import impact_window, impulse
from sphfem.simulation import Simulation
from tests.conftest import CASES


def test_impulse_of_a_constant_force():
    """F = F0 on [0.2, 0.7] s, 0 before and after, sampled every ms: impulse F0 * 0.5 s, the window [0.2, 0.7]."""
    t = np.arange(0.0, 1.0 + 1e-9, 1e-3)
    f = np.where((t >= 0.2 - 1e-9) & (t <= 0.7 + 1e-9), 250.0, 0.0)
    i0, i1 = impact_window(t, f)
    assert t[i0] == pytest.approx(0.2) and t[i1] == pytest.approx(0.7)
    assert impulse(t, f, i0, i1) == pytest.approx(250.0 * 0.5, rel=1e-9)
    # a dip below 5 % of the peak inside the impact (after a first spike) does not end it
    g = f.copy()
    g[(t > 0.3) & (t < 0.31)] = 1.0
    g[np.argmin(abs(t - 0.25))] = 2000.0
    assert impact_window(t, g) == (i0, i1)


def run(name, tmp_path, *overrides):
    sim = Simulation(load_case(CASES / name, ["output.vtk=false", *overrides]), tmp_path / name.removesuffix(".toml"))
    summary = sim.run()
    assert summary["status"] == "completed"
    return summary["design"]


def test_still_water_force_and_run_up(tmp_path):
    """rho g H^2 / 2 per metre within 2 % (the quasi-static force), its moment rho g H^3 / 6 about the toe within
    2 % and the run-up H within 2 %."""
    H = 0.4
    d = run("still_water_wall_2d.toml", tmp_path)["wall"]
    expected = 1000.0 * 9.81 * H**2 / 2
    assert d["force_quasi_static"] == pytest.approx(expected, rel=0.02)
    assert d["runup_max"] == pytest.approx(H, rel=0.02)
    assert d["overflow_volume"] == 0.0
    # the face pressure on the upstream face is the same load over the face's 0.5 m
    assert d["faces"]["x0"]["pressure_impact_mean"] * 0.5 == pytest.approx(d["force_impact_mean"], rel=0.02)
    # the moment probe about the upstream toe: the hydrostatic load acts at H / 3, clockwise (measured -0.15 %)
    probes = np.genfromtxt(tmp_path / "still_water_wall_2d" / "probes.csv", delimiter=",", names=True)
    late = probes["t"] >= 0.15
    assert probes["M_toe"][late].mean() == pytest.approx(-1000.0 * 9.81 * H**3 / 6, rel=0.02)


def test_steady_jet_on_a_plate_impact_coefficient(tmp_path):
    """Momentum balance: the quasi-static force is rho v^2 b, alpha = 1 within 5 %; the approach probe reads the
    jet's speed and thickness (1 m/s, 0.03 m) within 2 %."""
    d = run("jet_on_plate_2d.toml", tmp_path)["plate"]
    a = d["approach"]
    assert a["velocity_quasi_static"] == pytest.approx(1.0, rel=0.02)
    assert a["depth_quasi_static"] == pytest.approx(0.03, rel=0.02)
    assert a["alpha_quasi_static"] == pytest.approx(1.0, rel=0.05)
    assert d["force_quasi_static"] == pytest.approx(1000.0 * 1.0**2 * 0.03, rel=0.05)
    assert d["impulse"] > 0 and d["impact_start"] == pytest.approx(0.45, abs=0.02)
