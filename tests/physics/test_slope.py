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
    from sphfem.case.load import CaseError

    with pytest.raises(CaseError, match="a level at or below it keeps no fluid"):
        load_case(CASES / "slope_dam_break_2d.toml", ["fluid.0.level=-0.2"])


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


LAKE = """
dim = 2
[particles]
dx = 0.01
[tank]
size = [1.0, 0.3]
slope = 10.0
[[fluid]]
min = [0.0, 0.0]
max = [1.0, 0.3]
level = {level}
[time]
end = 0.6
[output]
vtk = false
probe_interval = 0.005
[[probe]]
name = "p"
kind = "pressure"
position = [0.8, 0.08]
[[probe]]
name = "d_up"
kind = "height"
position = [0.5]
[[probe]]
name = "d_down"
kind = "height"
position = [0.9]
"""


def test_lake_with_a_level_surface_in_a_tilted_flume(tmp_path):
    """fluid.level on a 10 degree slope: the water held by the downstream wall keeps a level surface in the world
    (the gauges at x = 0.5 and 0.9 m agree on its height within dx/4; measured 0.02 dx; it settles 0.46 dx below
    the initial level as the walls' gaps open) and the pressure below it is rho g (surface - world height) within
    2 % (measured +0.18 %); the RMS speed after 0.6 s below 1 % of sqrt(g H) (measured 0.6 %; the largest 2.4 %).
    The same box with its top as the level is the block without one (particle for particle)."""
    from sphfem.case import load_case
    from sphfem.simulation import Simulation
    from sphfem.sph.system import build_particles
    from tests.conftest import CASES, read_probes

    th = math.radians(10.0)
    level = -1.0 * math.sin(th) + 0.2 * math.cos(th)  # 0.2 m deep (normal) at the downstream wall, x = 1
    sim = Simulation(load_case(LAKE.format(level=level)), tmp_path / "lake")
    assert sim.run()["status"] == "completed"
    probes = read_probes(tmp_path / "lake" / "probes.csv")
    late = probes["t"] >= 0.3

    def world(x, z):
        return -x * math.sin(th) + z * math.cos(th)

    up, down = world(0.5, probes["d_up"][late].mean()), world(0.9, probes["d_down"][late].mean())
    assert abs(up - down) < 0.25 * 0.01
    surface = 0.5 * (up + down)
    assert probes["p"][late].mean() == pytest.approx(1000.0 * 9.81 * (surface - world(0.8, 0.08)), rel=0.02)
    s = sim.state
    fl = s.fluid == 1
    assert np.sqrt(np.mean(np.sum(s.vel[fl] ** 2, axis=1))) < 0.01 * math.sqrt(9.81 * 0.2)
    capped = build_particles(load_case(CASES / "slope_dam_break_2d.toml", ["tank.slope=0", "fluid.0.level=0.1"]), [])[0]
    plain = build_particles(load_case(CASES / "slope_dam_break_2d.toml", ["tank.slope=0"]), [])[0]
    np.testing.assert_array_equal(capped.pos, plain.pos)
    np.testing.assert_allclose(capped.rho, plain.rho, rtol=1e-14)
