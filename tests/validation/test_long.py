"""Long validation runs (``python -m pytest -m validation``): each runs a script of validation/ and checks its
metrics against the targets of the issues. Not in the default suite (minutes to tens of minutes each).
"""

import json
import subprocess
import sys

import pytest

from tests.conftest import ROOT

pytestmark = pytest.mark.validation


def run_script(*args: str) -> None:
    subprocess.run([sys.executable, *args], cwd=ROOT, check=True, timeout=7200, capture_output=True)


def metrics(name: str) -> dict:
    return json.loads((ROOT / "validation" / "results" / f"{name}.json").read_text())


def test_dam_break_2d_convergence():
    """Issue 9: the RMS of Z(T) for T <= 3 does not grow from a/20 to a/40, against both data sets; the late front
    speed within 3 % of Martin & Moyce's. Measured: it grows (see docs/validation.md) -- this test fails."""
    run_script("validation/convergence.py", "dam_break")
    rows = metrics("convergence_dam_break")["rows"]
    for key in ("rms_rel_martin_moyce_T_le_3", "rms_rel_koshizuka_oka_T_le_3"):
        assert rows[-1][key] <= rows[0][key]
    assert abs(rows[-1]["front_speed_rel_err"]) < 0.03


def test_buchner_2d():
    """Issue 9, at the shipped H/dx = 100: P1 peak within 20 %, arrival within 2 % of t sqrt(g/H), the
    quasi-static mean within 10 %."""
    run_script("validation/buchner_2d.py")
    m = metrics("buchner_2d")
    assert m["removed_particles"] == 0
    assert abs(m["P1_peak_rel_err"]) < 0.20
    assert abs(m["P1_arrival_rel_err"]) < 0.02
    assert abs(m["P1_quasi_static_rel_err"]) < 0.10


def test_removals():
    """Issue 9: at most 0.1 % of the fluid removed in the shipped 2-D cases run to their end (the dam break to
    t = 5 s), none for density."""
    run_script("validation/removals.py")
    for name, m in metrics("removals").items():
        assert m["status"] == "completed", name
        assert m["removed_fraction"] <= 0.001, name
        assert m["removed_bad_density"] == 0, name


def test_paper_elastic_obstacle_starts_at_rest():
    """Issue 9: the paper's elastic obstacle stands within 1 % of its static top displacement and von Mises stress
    until the water arrives."""
    run_script("validation/paper_elastic_3d.py", "--end", "0.45", "--name", "paper_elastic_3d_start")
    m = metrics("paper_elastic_3d_start")
    assert m["top_displacement_max_rel_change_before_contact"] < 0.01
    assert m["vm_max_max_rel_change_before_contact"] < 0.01


def test_spheric_test2():
    """Issue 9, at dx = 0.02: P1 (1 kHz) peak within 30 % of 11.2 kPa, its arrival within 10 ms of 0.394 s, the mean
    over 0.5-1.5 s within 15 %; NMAE of H1-H4 each <= 5 %; no sample below -5 kPa at P1-P4."""
    run_script("validation/spheric_test2.py")
    m = metrics("spheric_test2")
    assert abs(m["P1_peak_rel_err"]) < 0.30
    assert abs(m["P1_arrival_err_s"]) < 0.010
    assert abs(m["P1_mean_rel_err"]) < 0.15
    for k in (1, 2, 3, 4):
        assert m[f"nmae_H{k}"] <= 0.05
    assert m["P1_P4_min_Pa"] >= -5e3


def test_turek_hron_csm3():
    run_script("validation/turek_hron_csm3.py")
    m = metrics("turek_hron_csm3")
    assert m["rel_err_mean"] < 0.05 and m["rel_err_amplitude"] < 0.05 and m["rel_err_frequency"] < 0.03


def test_hydrostatic_plate():
    run_script("validation/coupled_2d.py", "hydrostatic_plate")
    assert metrics("hydrostatic_plate")["rel_err"] < 0.03


@pytest.mark.parametrize("name", ["dam_break_elastic_plate", "elastic_gate"])
def test_coupled_runs_complete(name):
    run_script("validation/coupled_2d.py", name)
    assert metrics(name)["status"] == "completed"


def test_huppert_spreading():
    run_script("validation/viscous_2d.py", "huppert")
    m = metrics("huppert_2d")
    assert m["exponent"] == pytest.approx(0.2, abs=0.02)  # measured 0.201
    assert m["prefactor_at_exponent_0.2"] == pytest.approx(1.411, rel=0.10)  # measured 1.462


def test_bingham_slump():
    run_script("validation/viscous_2d.py", "slump")
    m = metrics("bingham_slump_2d")
    assert m["status"] == "completed"
    assert m["creep_over_peak_speed"] < 0.02  # the front stops but for the creep the viscosity cap allows
    assert m["profile_max_rel_err"] < 0.15  # shallow part of the deposit against sqrt(2 tau_y d / (rho g))


def test_paper_3d_cases():
    run_script("validation/paper_3d.py")
    m = metrics("paper_3d")
    for fluid in ("water", "viscous", "debris"):
        assert m[fluid]["status"] == "completed"
    # first contact beside the paper's (0.34 s water, 0.43 s viscous): measured 0.400 s and 0.460 s at dx = 0.03
    assert m["water"]["first_contact_s"] == pytest.approx(0.34, abs=0.08)
    assert m["viscous"]["first_contact_s"] == pytest.approx(0.43, abs=0.08)
    assert m["viscous"]["first_contact_s"] > m["water"]["first_contact_s"]


def test_validate_quick(tmp_path):
    """`sphfem validate --quick` runs every benchmark of its set and writes the report; its exit status says
    whether every target is met (today it is 1: the impact-load targets of issue 9 are not met)."""
    from sphfem.results.validate import BENCHMARKS, ELSEWHERE

    res = subprocess.run([sys.executable, "-m", "sphfem.cli", "validate", "--quick", "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=3600)
    results = json.loads((tmp_path / "validation.json").read_text())
    assert [r["name"] for r in results] == [b.name for b in BENCHMARKS]
    report = (tmp_path / "validation.md").read_text()
    assert all(b.title in report for b in BENCHMARKS) and all(name in report for name in ELSEWHERE)
    assert res.returncode == (0 if all(r["met"] for r in results) else 1), res.stderr
    assert all((tmp_path / f"{b.name}.png").exists() for b in BENCHMARKS)  # a plot for each


def test_slope_dam_break():
    """Issue 12: the front down a frictionless slope within 10 % of the ideal-fluid front of Ancey et al. (2008)
    over the part of the run it covers, at 10 and 30 degrees (finest resolution). Measured: 15 % at the start of
    that part, 7.5-7.8 % at the end (13.2-13.8 % at H/dx = 80) -- this test fails (docs/validation.md)."""
    run_script("validation/slope_dam_break.py")
    finest = [r for r in metrics("slope_dam_break")["runs"] if r["resolution_H_over_dx"] == 40]
    for r in finest:
        assert r["max_abs_rel_err_covered"] < 0.10


def test_terrain_lake_at_rest():
    """Issue 12: a lake on a bumpy raster settles: largest speed below 1 % of sqrt(gH), probes within 2 % of
    hydrostatic, no particle below the ground. Measured: the speeds do not settle (largest 5.8 %), the bump's probe
    +9.4 % (at dx = 0.01: 3.2 % and +4.3 %, a flat tank's; test_surface_level) -- this test fails."""
    run_script("validation/terrain_lake.py")
    m = metrics("terrain_lake")
    assert m["lowest_above_ground_m"] > 0.0
    assert m["vmax_over_sqrt_gH_end"] < 0.01
    for name in ("p_deep", "p_mid", "p_bump"):
        assert abs(m[f"{name}_rel_err"]) < 0.02


def test_surface_level():
    """Issue 12, what the lake's probes read: in a 2-D tank of the lake's depth at rest, the pressure's zero level
    comes to the surface as dx falls (1.5, 0.31, 0.14 mm off at dx = 0.01, 0.005, 0.0025 m), and at the finest
    the lake's targets hold: the pressure within 2 % of rho g (H - z) at its probe heights, the largest speed
    below 1 % of sqrt(gH) (measured +1.5 / +1.4 / +1.2 %, 0.34 %; docs/validation.md)."""
    run_script("validation/surface_level.py", "--3d")  # writes the 3-D rows too, as committed
    runs = sorted((r for r in metrics("surface_level")["runs"] if r["dim"] == 2), key=lambda r: -r["dx"])
    off = [abs(r["level_offset_dx"] * r["dx"]) for r in runs]
    assert off[0] > off[1] > off[2]
    finest = runs[-1]
    assert finest["vmax_over_sqrt_gH"] < 0.01
    for z in ("0.03", "0.06", "0.09"):
        assert abs(finest[f"p_at_{z}_rel_err"]) < 0.02


def test_raster_in_raster_out():
    """Issue 12: a raster of a plane tilted at 20 degrees gives the run of tank.slope = 20: the fronts within one
    dx from 0.1 s on, the same mass, the same block of water in both (``--ends normal``: an STL block on the
    raster, its ends normal to the plane as the channel run's are). Measured 0.49 dx at dx = 0.01 (docs/
    validation.md; with the raster's block cut vertically at its ends, 0.91 dx here and 5.7 dx at 0.0075)."""
    run_script("validation/raster_slope.py", "--ends", "normal")
    m = metrics("raster_slope_normal_ends")
    assert m["mass_ratio_raster_to_slope"] == pytest.approx(1.0, abs=0.01)
    assert m["largest_front_difference_from_0.1_s_over_dx"] <= 1.0


def test_floating_box():
    """Issue 13: the draft within 2 % of Archimedes', the heave period within 5 % of linear potential flow's in
    the same tank (sphfem.results.heave), at dx = 0.005 m (22 minutes here), where the period has converged to
    within 2.2 %; the case's own dx = 0.02 m reads -7.9 % and 0.01 m -5.0 % (docs/validation.md: the period
    converges at about first order). The draft at the case's dx: -0.4 %."""
    run_script("validation/floating_box.py", "--dx", "0.005")
    m = metrics("floating_box_0.005")
    assert m["status"] == "completed"
    assert abs(m["draft_rel_err"]) < 0.02
    assert abs(m["period_rel_err"]) < 0.05


def test_settling_disc():
    """Issue 13 (the 2-D analogue of Stokes' sphere with the wall correction): a disc settling between two walls
    at Re < 1 reaches Faxen's terminal speed within 5 %. Measured -15.0 % at a = 5 dx (-9.8 % at 7.5 dx; -3.8 %
    before the bodies' no-slip, two errors cancelling) -- this test fails (docs/validation.md: rigid bodies)."""
    run_script("validation/settling_disc.py")
    m = metrics("settling_disc")
    assert m["reynolds"] < 1.0
    assert abs(m["speed_rel_err"]) < 0.05


def test_settling_sphere():
    """Issue 13: a sphere sinking on the axis of a tube at Re < 1 reaches Stokes' terminal speed with Haberman &
    Sayre's wall factor within 5 %, at a = 5 dx (a/R = 0.25; about an hour here). Measured +1.0 % with the oil
    packed against the tube; the case's own a = 4 dx reads +5.1 % (+8.2 % cut from the lattice; docs/validation.md:
    rigid bodies)."""
    run_script("validation/settling_sphere.py", "--set", "particles.dx=0.002", "--name", "settling_sphere_a5dx")
    m = metrics("settling_sphere_a5dx")
    assert m["status"] == "completed"
    assert m["reynolds"] < 1.0
    assert abs(m["speed_rel_err"]) < 0.05


def test_spinning_disc_torque():
    """Issue 13: the viscous torque on a disc turning in a closed square tank at Re = 0.04, within 5 % of circular
    Couette flow's between the tank's inscribed and circumscribed circles (+3.7 % measured; -3.5 % with the no-slip
    floor at h/4, -52 % before the turning body took the full viscous stress, sphfem.coupling.rigid)."""
    run_script("validation/spinning_disc.py")
    m = metrics("spinning_disc")
    assert m["reynolds"] < 1.0
    assert abs(m["rel_err_full_stress"]) < 0.05


def test_boulder_strikes_the_paper_obstacle(tmp_path):
    """Issue 13: the paper's obstacle struck by a boulder, the contact force reported apart from the fluid force
    (cases/boulder_dam_break_3d.toml at dx = 0.04 m, 0.8 s, 2.5 minutes). Measured: the boulder in front of the
    obstacle is thrown at it at 1.0 m/s and strikes at 0.6 s (contact force 437 N in the 5 ms probe row), then
    the flow holds it there (about 70 N); the water's force peaks at 349 N at 0.41 s."""
    import numpy as np

    from sphfem.case import load_case
    from sphfem.simulation import Simulation
    from tests.conftest import CASES, read_probes

    case = load_case(CASES / "boulder_dam_break_3d.toml", ["particles.dx=0.04", "time.end=0.8", "output.vtk=false"])
    sim = Simulation(case, tmp_path / "run")
    assert sim.run()["status"] == "completed"
    p = read_probes(tmp_path / "run" / "probes.csv")
    face, radius = case.obstacle[0].min[0], 0.075
    touching = p["boulder2_x"] + radius >= face - 0.5 * case.particles.dx
    assert touching[-1] and np.any(p["C_obstacle_x"][touching] > 100.0)
    assert np.all(p["C_obstacle_x"][~touching] == 0.0)  # no contact before it arrives: the columns are apart
    assert p["F_obstacle_x"].max() > 100.0
