"""Periodic channels against their analytic series (src/sphfem/reference/README.md): transient Poiseuille flow
(Morris, Fox & Zhu 1997) and Couette start-up, through the shipped case files; and a Taylor-Green vortex in a
box periodic on both axes. Target of issue 4: the largest
error below 2 % of the steady peak speed at t = 0.0225, 0.045, 0.1125, 0.225 s and at steady state.
Measured at dx = d/40: Poiseuille 0.5, 0.6, 0.8, 1.1, 1.7 %; Couette 0.4, 0.4, 0.4, 0.2, 0.0 %.
"""

import numpy as np
import pytest

from sphfem.case import load_case
from sphfem.results.benchmarks import TAYLOR_GREEN, couette, poiseuille, start_taylor_green
from sphfem.simulation import Simulation
from tests.conftest import CASES, read_probes

D, NU = 1e-3, 1e-6
TIMES = [0.0225, 0.045, 0.1125, 0.225, 1.0]  # 1 s is steady: the slowest mode has decayed by exp(-pi^2)


def errors_at_times(sim, exact, offset=0.0):
    """At each of TIMES: the state, its fluid rows and the largest |u_x - exact(y - offset, t)| over the fluid."""
    for t in TIMES:
        while sim.t < t - 1e-12:
            sim.dt = min(sim.dt, t - sim.t)
            sim.step()
        s = sim.state
        fl = s.fluid == 1
        yield s, fl, np.abs(s.vel[fl, 0] - exact(s.pos[fl, 1] - offset, sim.t)).max()


@pytest.mark.parametrize("case, exact, peak", [("poiseuille_2d.toml", poiseuille, 1e-4 * D**2 / (8 * NU)),
                                               ("couette_2d.toml", couette, 1.25e-5)])
def test_channel_start_up(case, exact, peak):
    sim = Simulation(load_case(CASES / case, ["output.vtk=false"]))
    for s, fl, err in errors_at_times(sim, exact):
        assert err < 0.02 * peak, f"t = {sim.t}: error {err / peak:.2%} of the peak"
        assert np.abs(s.vel[fl, 1]).max() < 1e-4 * peak
    assert np.all((s.pos[fl, 0] >= 0) & (s.pos[fl, 0] < D))  # the periodic wrap keeps fluid in one period


PLATE = 1.5e-4  # m: the obstacle plates' thickness (3 wall layers at d/40 and more)


def test_poiseuille_between_obstacle_plates(tmp_path):
    """The Poiseuille channel of the shipped case with its walls two ``[[obstacle]]`` boxes instead of the tank's
    floor and lid: the same target, 2 % of the steady peak at d/40. The obstacles' particles stand behind planes
    from their ghost nodes (sph.system) and get the tank walls' no-slip extrapolation; with the plain wall velocity
    (beta = 1) the channel ran 16 % fast at the centre at d/20 (its no-slip about 0.7 dx behind the faces)."""
    text = (CASES / "poiseuille_2d.toml").read_text()
    text = text.replace("size = [1.0e-3, 1.0e-3]", f"size = [1.0e-3, {D + 2 * PLATE}]")
    text = text.replace("min = [0.0, 0.0]\nmax = [1.0e-3, 1.0e-3]", f"min = [0.0, {PLATE}]\nmax = [1.0e-3, {D + PLATE}]")
    for name, lo, hi in (("floor", 0.0, PLATE), ("roof", D + PLATE, D + 2 * PLATE)):
        text += f'\n[[obstacle]]\nname = "{name}"\nmin = [0.0, {lo}]\nmax = [1.0e-3, {hi}]\n'
    path = tmp_path / "plates.toml"
    path.write_text(text)
    sim = Simulation(load_case(path, ["output.vtk=false"]))
    assert len(sim.case.obstacle) == 2 and np.all(sim.state.pos[sim.state.fluid == 1, 1] > PLATE)
    peak = 1e-4 * D**2 / (8 * NU)
    for _, _, err in errors_at_times(sim, poiseuille, PLATE):
        assert err < 0.02 * peak, f"t = {sim.t}: error {err / peak:.2%} of the peak"


def test_obstacles_may_run_on_beyond_a_periodic_axis(tmp_path):
    """Along a periodic axis an obstacle may reach beyond the period (a pipe or a channel wall that runs on through
    it): its particles are those inside the tank, the same as the plates cut to the period; a fluid box beyond it,
    or an obstacle beyond a walled axis, is still refused with one line."""
    from sphfem.case.load import CaseError

    text = (CASES / "poiseuille_2d.toml").read_text()
    text = text.replace("size = [1.0e-3, 1.0e-3]", f"size = [1.0e-3, {D + 2 * PLATE}]")
    text = text.replace("min = [0.0, 0.0]\nmax = [1.0e-3, 1.0e-3]", f"min = [0.0, {PLATE}]\nmax = [1.0e-3, {D + PLATE}]")
    walls = {}
    for reach in (0.0, 2.5e-4):  # 0.25 mm = 10 dx of the channel's d/40 beyond each end
        case_text = text
        for name, lo, hi in (("floor", 0.0, PLATE), ("roof", D + PLATE, D + 2 * PLATE)):
            case_text += f'\n[[obstacle]]\nname = "{name}"\nmin = [{-reach}, {lo}]\nmax = [{1.0e-3 + reach}, {hi}]\n'
        path = tmp_path / f"plates_{reach}.toml"
        path.write_text(case_text)
        s = Simulation(load_case(path, ["output.vtk=false"])).state  # built, not run
        b = (s.fluid == 0) & (s.body >= 0)
        walls[reach] = np.unique(np.round(s.pos[b, :2] / 1e-9).astype(np.int64), axis=0)
    assert len(walls[0.0]) > 0 and np.array_equal(walls[0.0], walls[2.5e-4])
    for bad in (text.replace("min = [0.0, " + str(PLATE), "min = [-2.5e-4, " + str(PLATE)),
                text + f'\n[[obstacle]]\nname = "out"\nmin = [0.0, {D}]\nmax = [1.0e-3, {D + 3 * PLATE}]\n'):
        path = tmp_path / "bad.toml"
        path.write_text(bad)
        with pytest.raises(CaseError, match="lies outside the tank"):
            load_case(path)


def regularised_channel(y, G, mu, tau_y, m, n=2001):
    """Steady channel flow of the Bingham-Papanastasiou law itself: the shear stress G |y - H| is known, so the
    shear rate solves mu g + tau_y (1 - exp(-m g)) = tau at each height (brentq) and u is its integral."""
    from scipy.optimize import brentq

    H = D / 2
    s = np.linspace(0.0, H, n)  # distance from the wall
    tau = G * (H - s)
    rate = np.array([brentq(lambda g: mu * g + tau_y * (1 - np.exp(-m * g)) - t, 0.0, t / mu) if t > 0 else 0.0
                     for t in tau])
    u = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(s))])
    return np.interp(np.minimum(y, D - y), s, u)


def test_bingham_channel_plug():
    """Bingham plastic in the periodic channel (cases/bingham_channel_2d.toml, d/20, Papanastasiou m = 500 s).

    Plug half-width within 5 % of tau_y/G (issue 4; measured 0.953). Speed profile: issue 4 asks for 3 % of the
    analytic one, NOT met. Against the steady solution of the regularised law that is simulated the largest error
    is 3.4 % of its peak at d/20 (3.3 % at d/40), so the bound asserted here, 5 %, is a regression guard, not the
    target. The regularisation itself makes that flow 16 % faster than the ideal Bingham plug (m gamma_dot = 12.5
    at the wall); m = 1e4 with a cap of 100 mu_p brings the SPH profile to 7 % of the ideal one for 16 times the
    steps (README, Validation).
    """
    from scipy.optimize import minimize_scalar

    rho, F, tau_y, m = 1000.0, 1e-4, 2.5e-5, 500.0
    G, mu, H = rho * F, rho * NU, D / 2

    def bingham(y, y0):
        s = np.abs(y - H)
        u = G / (2 * mu) * ((H**2 - s**2) - 2 * y0 * (H - s))
        return np.where(s < y0, G / (2 * mu) * (H - y0) ** 2, u)

    sim = Simulation(load_case(CASES / "bingham_channel_2d.toml", ["output.vtk=false"]))
    while sim.t < 0.6 - 1e-12:  # steady by 0.5 s
        sim.dt = min(sim.dt, 0.6 - sim.t)
        sim.step()
    s = sim.state
    fl = s.fluid == 1
    y, u = s.pos[fl, 1], s.vel[fl, 0]
    y0 = minimize_scalar(lambda y0: np.sum((u - bingham(y, y0)) ** 2), bounds=(0, H), method="bounded").x
    assert y0 == pytest.approx(tau_y / G, rel=0.05)
    # the yield stress matters: a Newtonian fluid would flow 4 times faster in the middle (F d^2 / (8 nu))
    assert u.max() < 0.3 * F * D**2 / (8 * NU)
    exact = regularised_channel(y, G, mu, tau_y, m)
    assert np.abs(u - exact).max() < 0.05 * exact.max()


def taylor_green_decay(out) -> float:
    """The decay rate of the 2-D Taylor-Green vortex of :data:`TAYLOR_GREEN` (U = 0.01 m/s, L = 0.1 m, nu = 5e-4
    m^2/s, dx = L/50) over 0.2 s, from its kinetic energy probe, relative to the exact 2 nu k^2."""
    case = load_case(TAYLOR_GREEN)
    sim = Simulation(case, out)
    k = start_taylor_green(sim.state, case.tank.size[0])
    assert sim.run()["status"] == "completed"
    p = read_probes(out / "probes.csv")
    return -np.log(p["ke"][-1] / p["ke"][0]) / (2 * p["t"][-1]) / (2 * case.physics.nu * k * k) - 1.0


def test_taylor_green_vortex_decays_at_the_viscous_rate(tmp_path):
    """The laminar term with no wall at all: a Taylor-Green vortex in a box periodic on both axes decays at
    2 nu k^2 within 5 % (-2.2 % measured). Under a background pressure the particles' lattice resists shear like
    an elastic solid: at 1000 Pa the vortex turns back after 0.16 s (docs/validation.md: a held body's drag)."""
    assert taylor_green_decay(tmp_path / "run") == pytest.approx(0.0, abs=0.05)
