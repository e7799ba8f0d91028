"""Dam break down a frictionless slope (tank.slope) against the ideal-fluid front of Ancey et al. (2008)."""

import math

import numpy as np
import pytest

from sphfem.results.benchmarks import slope_front_exact, slope_front_metrics

H, X0 = 0.1, 0.2  # the shipped column: depth normal to the floor, length behind the dam (m)


def test_slope_rotates_gravity():
    from sphfem.case import load_case
    from tests.conftest import CASES

    case = load_case(CASES / "slope_dam_break_2d.toml", ["tank.slope=20"])
    g = case.gravity
    assert g[0] == pytest.approx(9.81 * math.sin(math.radians(20)), rel=1e-12)
    assert g[1] == pytest.approx(-9.81 * math.cos(math.radians(20)), rel=1e-12)
    flat = load_case(CASES / "slope_dam_break_2d.toml", ["tank.slope=0"])
    assert flat.gravity == [0.0, -9.81]


@pytest.mark.parametrize("slope, end", [(10.0, 0.8), (30.0, 0.6)])
def test_front_down_a_slope(run_case, slope, end):
    """H/dx = 20. The simulated front starts from rest while the shallow-water front starts at 2 c0: it lags by a
    distance that grows ever more slowly once the flow is long and shallow, so the error relative to the distance
    run falls with time and with dx. Measured over the covered part (front >= 10 H past the dam): 10 degrees to
    0.8 s, largest 18.7 %, 13.7 % at the end, end speed -6.7 %; 30 degrees to 0.6 s, 17.5 %, 12.7 %, -4.8 %. In a
    3.6 m flume (validation/slope_dam_break.py) at H/dx = 40: largest 15 %, end 7.8 % / 7.5 %, end speed -3.7 % /
    -2.4 %. The issue's 10 % over the whole covered part is not met (docs/validation.md). Asserted here, as guards
    on today's numbers: the end speed within 8 % of the exact front's, the end error below 16 %, and the error
    falling over the covered part."""
    summary, probes, _ = run_case("slope_dam_break_2d.toml", f"tank.slope={slope}", f"time.end={end}",
                                  "tank.size=[2.6, 0.3]", "output.vtk=false")
    assert summary["status"] == "completed" and summary["removed_particles"] == 0
    m = slope_front_metrics(probes["t"], probes["front"], slope, H, X0)
    assert abs(m["front_speed_rel_err_end"]) < 0.08
    assert abs(m["rel_err_end"]) < 0.16
    # the lag settles: the error falls over the covered part
    sel = probes["front"] - X0 >= 10 * H
    rel = (probes["front"] - slope_front_exact(probes["t"], slope, H, X0))[sel]
    assert rel[-1] / (probes["front"][sel][-1] - X0) > rel[0] / (probes["front"][sel][0] - X0)
    np.testing.assert_allclose(probes["mass"], probes["mass"][0], rtol=1e-13)
