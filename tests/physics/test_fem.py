"""FEM solid: patch tests, cantilever statics and dynamics, large rotation, time-step bound, mass."""

import numpy as np
import pytest

from sphfem.case import load_case
from sphfem.fem import mesh as M
from sphfem.fem.assembly import InternalForce, geometry, lumped_mass, stiffness
from sphfem.fem.body import SolidBody
from sphfem.fem.dynamics import max_frequency, solve_static, stable_dt
from sphfem.fem.materials import LINEAR, MATERIALS, lame
from sphfem.simulation import Simulation
from tests.conftest import CASES

E, NU, RHO = 1.0e6, 0.3, 1000.0


def distorted(element: str, seed: int = 0) -> M.Mesh:
    rng = np.random.default_rng(seed)
    dim = 2 if element in ("t3", "t6") else 3
    m = M.rectangle([0, 0], [1, 1], [4, 4]) if dim == 2 else M.box([0, 0, 0], [1, 1, 1], [3, 3, 3])
    inner = np.all((m.points > 1e-9) & (m.points < 1 - 1e-9), axis=1)
    m.points[inner] += rng.uniform(-0.08, 0.08, size=(inner.sum(), dim))
    m = M.to_element(m, element)
    M.check_mesh(m)
    return m


@pytest.mark.parametrize("element", ["t3", "t6", "t4", "t10"])
def test_patch_test(element):
    """A linear displacement field on the boundary is reproduced inside to round-off; stress is uniform."""
    m = distorted(element)
    dim = m.dim
    geo = geometry(m)
    lam, mu = lame(E, NU)
    rng = np.random.default_rng(1)
    A = rng.uniform(-1e-3, 1e-3, size=(dim, dim))
    exact = m.points @ A.T + rng.uniform(size=dim) * 1e-3
    bnd = np.any((m.points < 1e-9) | (m.points > 1 - 1e-9), axis=1)
    fixed = np.repeat(bnd[:, None], dim, axis=1)
    u = solve_static(stiffness(m, geo, lam, mu), np.zeros_like(exact), fixed, np.where(fixed, exact, 0.0))
    np.testing.assert_allclose(u, exact, rtol=0, atol=1e-10 * np.abs(exact).max())
    # the same field through the (nonlinear-capable) internal force: no residual at inner nodes
    f = np.zeros_like(exact)
    InternalForce(m, geo, LINEAR, lam, mu)(exact, f)
    scale = E * np.abs(A).max() * (1.0 / 4) ** (dim - 1)
    assert np.abs(f[~bnd]).max() < 1e-10 * scale


def tip_deflection(case_name: str, *overrides: str) -> float:
    sim = Simulation(load_case(CASES / case_name, list(overrides)))
    return sim.sample()[2 if case_name.endswith("2d.toml") else 3]


def test_cantilever_2d_t6_within_2_percent_of_euler_bernoulli():
    w_eb = -0.1 * 1.0**3 / (3 * E * 0.05**3 / 12)
    assert tip_deflection("cantilever_2d.toml") == pytest.approx(w_eb, rel=0.02)


def test_cantilever_3d_t10_within_2_percent_of_euler_bernoulli():
    w_eb = -0.1 * 1.0**3 / (3 * E * 0.1**4 / 12)
    assert tip_deflection("cantilever_3d.toml") == pytest.approx(w_eb, rel=0.02)


@pytest.mark.parametrize("element, meshes, min_order", [
    ("t6", [(20, 1), (40, 2), (80, 4), (160, 8)], 1.7),
    ("t3", [(80, 4), (160, 8), (320, 16)], 1.5),
])
def test_cantilever_convergence_order(element, meshes, min_order):
    """Order of the tip-deflection error from successive differences of nested meshes (Richardson).

    Measured: T6 2.25 then 1.96 (limited by the clamped corner's singularity), T3 1.80 once out of shear locking.
    """
    w = np.array([tip_deflection("cantilever_2d.toml", f'solid.0.element="{element}"',
                                 f"solid.0.mesh.divisions=[{nx}, {ny}]") for nx, ny in meshes])
    d = np.abs(np.diff(w))
    orders = np.log2(d[:-1] / d[1:])
    assert np.all(np.diff(np.abs(w)) > 0)  # converges from below (stiff)
    assert orders[-1] > min_order


def dynamic_beam(element="t6", divisions=(40, 2)):
    """The 2-D cantilever, dynamic and undamped, released from its static deflection under the end load."""
    over = [f'solid.0.element="{element}"', f"solid.0.mesh.divisions={list(divisions)}"]
    static = SolidBody(load_case(CASES / "cantilever_2d.toml", over), 0)
    case = load_case(CASES / "cantilever_2d.toml", over + ['solid.0.analysis="dynamic"'])
    body = SolidBody(case, 0)
    body.u[:] = static.u
    body.f_ext[:] = 0.0
    body._accelerate()
    return body


def test_first_natural_frequency_and_energy_drift():
    body = dynamic_beam()
    L, h = 1.0, 0.05
    f1 = 1.875**2 * np.sqrt(E * h**3 / 12 / (RHO * h * L**4)) / (2 * np.pi)
    dt = body.dt_next
    periods = 10
    n = int(periods / f1 / dt)
    tip = np.argmin(np.linalg.norm(body.mesh.points - [1.0, 0.025], axis=1))
    y = np.empty(n)
    energy = np.empty(n)
    for k in range(n):
        body.step(dt, (k + 1) * dt)
        y[k] = body.u[tip, 1]
        if k % 50 == 0 or k == n - 1:
            energy[k] = body.kinetic_energy() + body.strain_energy()
    t = dt * np.arange(1, n + 1)
    # period from upward zero crossings (linear interpolation)
    up = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    tc = t[up] - y[up] * (t[up + 1] - t[up]) / (y[up + 1] - y[up])
    f = (len(tc) - 1) / (tc[-1] - tc[0])
    assert f == pytest.approx(f1, rel=0.03)
    e = energy[np.r_[0:n:50, n - 1]]
    assert np.abs(e - e[0]).max() / e[0] < 0.01


@pytest.mark.parametrize("material", ["svk", "neo_hookean"])
@pytest.mark.parametrize("element", ["t6", "t10"])
def test_rigid_rotation_is_stress_free(material, element):
    m = distorted(element)
    dim = m.dim
    lam, mu = lame(E, NU)
    geo = geometry(m)
    c, s = np.cos(np.pi / 2), np.sin(np.pi / 2)
    R = np.array([[c, -s], [s, c]]) if dim == 2 else np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    u = m.points @ R.T - m.points
    f = np.zeros_like(u)
    InternalForce(m, geo, MATERIALS[material], lam, mu)(u, f)
    assert np.abs(f).max() < 1e-9 * E
    # the small-strain law is not frame-invariant: the same rotation "strains" it by O(1)
    InternalForce(m, geo, LINEAR, lam, mu)(u, f)
    assert np.abs(f).max() > 1e-3 * E


@pytest.mark.parametrize("element", ["t3", "t6", "t4", "t10"])
def test_element_time_step_is_stable_and_mass_is_exact(element):
    m = distorted(element, seed=3)
    lam, mu = lame(E, NU)
    geo = geometry(m)
    mass = lumped_mass(m, RHO)
    assert mass.sum() == pytest.approx(RHO * 1.0, rel=1e-12)
    assert mass.min() > 0
    omega = max_frequency(InternalForce(m, geo, LINEAR, lam, mu), mass, np.ones((len(m.points), m.dim), bool))
    dt = stable_dt(m, lam, mu, RHO)
    assert dt < 2.0 / omega  # the element estimate is inside the exact stability limit
    assert dt > 0.2 * 2.0 / omega  # and not needlessly small


def test_turek_hron_csm3_coarse(run_case):
    """T6 35 x 2, 2 s: the first two swings of point A against the FEATFLOW reference curve: the depth of both
    troughs within 5 % (measured: 2-3 %), the period between them within 3 %."""
    from sphfem.results.benchmarks import turek_hron_metrics

    summary, probes, _ = run_case("turek_hron_csm3.toml", "time.end=2.0", "output.vtk=false")
    assert summary["status"] == "completed"
    m = turek_hron_metrics(probes["t"], probes["A_y"])
    assert m["trough_depth_rel_err"] < 0.05
    assert abs(m["period_rel_err"]) < 0.03
