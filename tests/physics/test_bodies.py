"""Rigid bodies: motion (pinned pendulum, torque-free spin, prescribed tables), contact (restitution of a sphere,
Coulomb friction on an incline), momentum exchange with the fluid (conserved to round-off) and flotation
(Archimedes' draft)."""

import math

import numpy as np
import pytest

from sphfem.case import load_case
from sphfem.case.load import CaseError
from sphfem.simulation import Simulation
from tests.conftest import CASES, read_probes


def dry_case(body: dict, contact: list[dict] | None = None, dim: int = 2, end: float = 0.2, extra: dict | None = None,
             probes: list[dict] | None = None) -> dict:
    size = [1.0, 1.0] if dim == 2 else [1.0, 1.0, 1.0]
    case = {"dim": dim, "particles": {"dx": 0.01}, "tank": {"size": size}, "time": {"end": end},
            "output": {"vtk": False, "probe_interval": 0.0005},
            "body": [{"name": "b", **body}],
            "contact": contact if contact is not None else [{"materials": ["rock", "wall"], "duration": 0.002,
                                                             "restitution": 0.8}],
            "probe": probes or [{"name": "x", "kind": "body_position", "body": "b"},
                                {"name": "v", "kind": "body_velocity", "body": "b"}]}
    case.update(extra or {})
    return case


def run(data: dict, tmp_path, overrides=()):
    sim = Simulation(load_case(data, list(overrides)), tmp_path / "run")
    summary = sim.run()
    return summary, read_probes(tmp_path / "run" / "probes.csv"), sim


@pytest.mark.parametrize("dim, e", [(2, 0.8), (2, 0.5), (3, 0.8)])
def test_sphere_rebounds_with_the_restitution_coefficient(tmp_path, dim, e):
    """A sphere dropped 0.1 m on the floor leaves it with e times its impact speed (within 2 %)."""
    lo = [0.45] * (dim - 1) + [0.1]
    hi = [0.55] * (dim - 1) + [0.2]
    data = dry_case({"shape": "sphere", "min": lo, "max": hi, "density": 2650.0},
                    [{"materials": ["rock", "wall"], "duration": 0.002, "restitution": e}], dim=dim, end=0.2)
    _, p, _ = run(data, tmp_path)
    vz = p[f"v_{'xyz'[dim - 1]}"]
    z = p[f"x_{'xyz'[dim - 1]}"]
    radius = 0.05
    before = np.nonzero(z < radius)[0][0] - 1  # the last row before the contact
    after = before + np.nonzero(z[before + 1:] > radius)[0][0] + 1  # the first row after it
    g = 9.81
    t = p["t"]
    # speeds at the instants of touching and leaving, from the free flight either side (exact under gravity)
    v_in = math.sqrt(vz[before] ** 2 + 2 * g * (z[before] - radius))
    v_out = math.sqrt(vz[after] ** 2 + 2 * g * (z[after] - radius))
    assert v_in == pytest.approx(math.sqrt(2 * g * 0.1), rel=2e-3)
    assert v_out / v_in == pytest.approx(e, rel=0.02)
    assert t[after] - t[before] < 0.004  # the contact lasted about its duration (2 ms)


@pytest.mark.parametrize("slope", [20.0, 35.0])
def test_block_on_an_incline_sticks_or_slides_as_coulomb_says(tmp_path, slope, run_case):
    """Friction 0.5 (angle 26.6 deg): at 20 deg the block stays; at 35 deg it slides with g (sin - mu cos)."""
    _, p, _ = run_case("block_on_incline_2d.toml", f"tank.slope={slope}", "time.end=0.2")
    t = p["t"]
    x = p["block_x"] - p["block_x"][0]
    a = 9.81 * (math.sin(math.radians(slope)) - 0.5 * math.cos(math.radians(slope)))
    if a < 0:
        assert abs(x[-1]) < 1e-4  # m: stuck (the spring's elastic stretch only)
        assert abs(p["v_block_x"][-1]) < 1e-3
    else:
        assert x[-1] == pytest.approx(0.5 * a * t[-1] ** 2, rel=0.02)


def test_pinned_box_swings_at_the_pendulum_period(tmp_path):
    """A box pinned 0.3 m above its centre: small swings of period 2 pi sqrt(I_pivot / (M g l)) (within 1 %)."""
    body = {"shape": "box", "min": [0.45, 0.3], "max": [0.55, 0.4], "density": 1000.0, "motion": "pinned",
            "pivot": [0.5, 0.65], "angular_velocity": [0.1]}
    data = dry_case(body, end=2.5, probes=[{"name": "turn", "kind": "body_rotation", "body": "b"}])
    _, p, _ = run(data, tmp_path)
    m, side, arm = 1000.0 * 0.01, 0.1, 0.3
    inertia = m * (side**2 + side**2) / 12.0 + m * arm**2
    period = 2 * math.pi * math.sqrt(inertia / (m * 9.81 * arm))
    th, t = p["turn"], p["t"]
    up = np.nonzero((th[:-1] < 0) & (th[1:] >= 0))[0]
    crossings = t[up] - th[up] * (t[up + 1] - t[up]) / (th[up + 1] - th[up])
    assert len(crossings) >= 2
    assert np.mean(np.diff(crossings)) == pytest.approx(period, rel=0.01)
    amplitude = 0.1 * math.sqrt(inertia / (m * 9.81 * arm))  # omega0 / natural frequency
    assert np.max(np.abs(th)) == pytest.approx(amplitude, rel=0.02)


def test_torque_free_spin_keeps_its_angular_momentum_and_energy(tmp_path):
    """A brick spinning about an axis off its principal ones, in zero gravity: the world angular momentum is
    constant to round-off (no torque), the kinetic energy within 0.5 % over several turns."""
    body = {"shape": "box", "min": [0.4, 0.45, 0.48], "max": [0.6, 0.55, 0.52], "density": 1000.0,
            "angular_velocity": [3.0, 1.0, 0.5]}
    data = dry_case(body, dim=3, end=0.01, extra={"physics": {"gravity": [0.0, 0.0, 0.0]}})
    sim = Simulation(load_case(data))
    (b,) = sim.bodies.bodies
    l0 = b.L.copy()
    e0 = 0.5 * b.omega @ b.L
    dt = 1e-4
    for k in range(20000):  # 2 s, about 1.5 turns about the fast axis
        b.step(dt, k * dt, np.zeros(3), np.zeros(3))
    assert np.allclose(b.L, l0, rtol=0, atol=1e-14)
    omega = np.linalg.solve(b.rotation @ b.inertia_local @ b.rotation.T, b.L)  # in the final orientation
    assert 0.5 * omega @ b.L == pytest.approx(e0, rel=5e-3)
    assert float(np.linalg.norm(b.turned())) > 1.0  # it did turn


def test_prescribed_gate_follows_its_table(tmp_path):
    """A gate lifted at 0.5 m/s after 0.05 s (ramped over 0.01 s) is where the table's integral puts it."""
    body = {"shape": "box", "min": [0.3, 0.0], "max": [0.32, 0.3], "motion": "prescribed",
            "velocity_table": [[0.05, 0.0, 0.0], [0.06, 0.0, 0.5]]}
    data = dry_case(body, contact=[], end=0.2)
    _, p, _ = run(data, tmp_path)
    expected = 0.15 + 0.5 * (0.2 - 0.06) + 0.5 * 0.5 * 0.01
    assert p["x_y"][-1] == pytest.approx(expected, rel=1e-6)
    assert p["x_x"][-1] == pytest.approx(0.31, abs=1e-12)


def test_fluid_and_body_exchange_momentum_exactly(tmp_path):
    """No gravity, a box thrown into a pool floating clear of the walls: the momentum and the angular momentum of
    fluid + body stay what they were, to round-off (central pair forces, no shifting)."""
    data = {"dim": 2, "particles": {"dx": 0.02}, "tank": {"size": [1.0, 1.0]},
            "fluid": [{"min": [0.2, 0.3], "max": [0.8, 0.6]}],
            "physics": {"gravity": [0.0, 0.0], "c0": 10.0, "shifting": False, "density_diffusion": False},
            "time": {"end": 0.3, "max_steps": 300}, "output": {"vtk": False},
            "body": [{"name": "b", "shape": "box", "min": [0.4, 0.66], "max": [0.52, 0.78], "density": 600.0,
                      "velocity": [0.3, -1.0], "angular_velocity": [2.0]}]}
    sim = Simulation(load_case(data))
    (b,) = sim.bodies.bodies

    (coupling,) = [c for c in sim.couplings if c.body is b]

    def totals():
        s = sim.state
        f = s.fluid == 1
        p_f = (s.mass[f, None] * s.vel[f]).sum(axis=0)
        l_f = np.cross(s.pos[f], s.mass[f, None] * s.vel[f]).sum(axis=0)
        p_b, l_b = b.momentum()
        # the fluid has taken the first half of the last force evaluation's impulse; the body takes it next step
        r = coupling.rows
        force = s.mass[r, None] * s.acc[r]
        half = 0.5 * sim.dt_prev
        return p_f + p_b + half * force.sum(axis=0), l_f + l_b + half * np.cross(s.pos[r], force).sum(axis=0)

    p0, l0 = totals()
    for _ in range(300):
        sim.step()
    p1, l1 = totals()
    assert float(np.linalg.norm(b.v[:2] - [0.3, -1.0])) > 0.5  # the body did strike the fluid
    scale = float(np.linalg.norm(p0))
    assert np.allclose(p1, p0, rtol=0, atol=1e-10 * scale)
    s = sim.state
    assert np.all(s.acc[(s.fluid == 0) & (s.body < 0)] == 0.0)  # no fluid reached the walls
    assert np.allclose(l1, l0, rtol=0, atol=1e-9 * float(np.linalg.norm(l0)))


def test_floating_box_sits_at_the_archimedes_draft(run_case):
    """Released at its draft (0.3 m), the box's draft below the level, averaged over 0.5 s, is within 2 %."""
    _, p, _ = run_case("floating_box_2d.toml", "body.0.min=[0.7, 0.16]", "body.0.max=[0.9, 0.56]", "time.end=0.5")
    draft = p["level"] - (p["box_y"] - 0.2)
    assert np.mean(draft[p["t"] > 0.1]) == pytest.approx(0.75 * 0.4, rel=0.02)
    assert np.mean(p["F_box_y"][p["t"] > 0.1]) == pytest.approx(750.0 * 0.08 * 9.81, rel=0.03)


@pytest.mark.parametrize("dim, c, exact", [(3, 0.027, 2.008), (3, 0.064, 2.810), (2, 0.05, 15.56), (2, 0.1, 24.83)])
def test_array_drag_series_meets_the_exact_tables(dim, c, exact):
    """The dilute series of :func:`array_drag` against the exact multipole values of Zick & Homsy (1982, simple
    cubic array of spheres, K) and Sangani & Acrivos (1982, square array of cylinders, F / (mu U))."""
    from sphfem.results.benchmarks import array_drag

    assert array_drag(c, dim) == pytest.approx(exact, rel=1.5e-3)


def test_cylinder_in_a_periodic_array_takes_the_stokes_drag(tmp_path):
    """A cylinder held in a box periodic on both axes (cylinder_array_2d: a = 5 dx, Re = 0.04): its drag over the
    oil's superficial velocity, averaged over 0.15-0.3 s, is Sangani & Acrivos' (1982) within 5 % (-0.9 %
    measured; -2.1 % with the no-slip extrapolation's floor at h/4, before 2026-12-21). The drag grows with the
    pressure about the body, here 50 Pa (at 800 Pa the same array read +10.7 %), part of the settling disc's 14 %
    (docs/validation.md)."""
    from sphfem.results.benchmarks import array_metrics, superficial_velocity

    case = load_case(CASES / "cylinder_array_2d.toml", ["output.vtk=false"])
    sim = Simulation(case, tmp_path / "run")
    rows = []
    sim.hooks.append(lambda s: rows.append((s.t, superficial_velocity(s.fluid.state, case.tank.size))))
    assert sim.run()["status"] == "completed"
    t, u = np.array(rows).T
    p = read_probes(tmp_path / "run" / "probes.csv")
    m = array_metrics(case, t, np.interp(t, p["t"], p["drag_x"]), u)
    assert m["superficial_velocity"] == pytest.approx(0.01, rel=0.05)
    assert m["drag_rel_err"] == pytest.approx(0.0, abs=0.05)


def test_held_disc_takes_archimedes_buoyancy(tmp_path):
    """The settling disc held in the oil (a = 5 dx, 0.08 m below the surface): the fluid's force on it, averaged
    over 0.3-0.45 s (the start's pressure waves ring +-5 % of it until 0.3 s, then +-3 % with a period of about
    0.15 s), is rho g V within 1.5 % (+0.3 % measured; +0.5 % over 0.3-0.6 s). With the fluid cut dx/2 outside
    its surface, as before, it took +7.6 %, which slowed the free disc by 17 % instead of 9 % (docs/validation.md)."""
    text = (CASES / "settling_disc_2d.toml").read_text().replace('fixed = ["x", "rz"]', 'fixed = ["x", "y", "rz"]')
    text += '\n[[probe]]\nname = "F"\nkind = "force"\nbody = "disc"\n'
    case = load_case(text, ["time.end=0.45", "output.vtk=false"])
    sim = Simulation(case, tmp_path / "held")
    sim.run()
    p = read_probes(sim.out_dir / "probes.csv")
    late = p["t"] >= 0.3
    assert np.mean(p["F_y"][late]) == pytest.approx(1000.0 * 9.81 * math.pi * 0.01**2, rel=0.015)


def turning_body_case(dim: int, omega: float = 2.0) -> str:
    """A sphere (a disc in 2-D) of radius 0.02 m turning at ``omega`` about z in the middle of a closed box of oil."""
    lo, hi = [0.03] * dim, [0.07] * dim
    spin = f"[[0.0, {omega}]]" if dim == 2 else f"[[0.0, 0.0, 0.0, {omega}]]"
    return f"""dim = {dim}
[particles]
dx = 0.005
[tank]
size = {[0.1] * dim}
lid = true
[[fluid]]
min = {[0.0] * dim}
max = {[0.1] * dim}
[physics]
gravity = {[0.0] * dim}
viscosity = "laminar"
nu = 5e-3
rho0 = 1000.0
c0 = 2.0
[[body]]
name = "ball"
shape = "sphere"
min = {lo}
max = {hi}
motion = "prescribed"
mass = 1.0
velocity_table = [[0.0{", 0.0" * dim}]]
angular_velocity_table = {spin}
[time]
end = 0.01
[output]
vtk = false
"""


@pytest.mark.parametrize("dim", [2, 3])
def test_turning_body_takes_the_full_viscous_stress(dim):
    """Besides the Laplacian form's traction mu du/dn, a turning body wetted all round takes mu n x Omega over its
    surface (sphfem.coupling.rigid): no force and the moment -2 mu V Omega, whatever the flow. Its skin reads the
    viscosity of the fluid about it from the pair pass (rho nu, to round-off). The skin's equal shares, scaled to
    the divergence theorem's d V, give the moment exactly in 2-D (s . Omega = 0) and, by the sphere's symmetry on
    the lattice, in 3-D."""
    sim = Simulation(load_case(turning_body_case(dim), []))
    sim.step()
    coupling = sim.couplings[-1]
    s = sim.fluid.coupling_state()
    mu = s.mu[coupling.rows[coupling.skin]]
    np.testing.assert_allclose(mu, 5.0, rtol=1e-12)  # rho nu = 1000 * 5e-3
    force, moment = coupling.turning_stress(mu)
    volume = math.pi * 0.02**2 if dim == 2 else 4.0 / 3.0 * math.pi * 0.02**3
    expected = -2.0 * 5.0 * volume * 2.0
    assert np.linalg.norm(force) < 1e-3 * abs(expected) / 0.02
    assert moment[2] == pytest.approx(expected, rel=1e-9)
    assert np.abs(moment[:2]).max() < 1e-3 * abs(expected)
    # the body's fluid moment is the pair terms' plus that one
    coupling.forces_to_nodes(s)
    body, r = coupling.body, coupling.rows
    pairs = np.cross(s.pos[r] - body.c, s.mass[r, None] * s.acc[r]).sum(axis=0)
    assert body.t_fluid[2] == pytest.approx(pairs[2] + expected, rel=1e-9)


@pytest.mark.parametrize("change, message", [
    ({"shape": "sphere", "max": [0.55, 0.25]}, "a sphere's box needs equal extents"),
    ({"density": None}, "needs density or mass"),
    ({"material": "basalt"}, "'rock' is no body's material"),
    ({"fixed": ["z"]}, "'z' is not a degree of freedom in 2-D"),
    ({"motion": "pinned"}, "body[0].pivot: missing key"),
    ({"max": [1.2, 0.2]}, "lies outside the tank"),
])
def test_bad_bodies_give_one_line(change, message):
    body = {"shape": "box", "min": [0.45, 0.1], "max": [0.55, 0.2], "density": 2000.0}
    body.update(change)
    body = {k: v for k, v in body.items() if v is not None}
    with pytest.raises(CaseError) as err:
        load_case(dry_case(body))
    assert message in str(err.value) and "\n" not in str(err.value)


def test_a_case_without_fluid_needs_its_contact_tables():
    data = dry_case({"shape": "box", "min": [0.45, 0.1], "max": [0.55, 0.2], "density": 2000.0}, [])
    with pytest.raises(CaseError, match=r"no \[\[contact\]\] table for the materials \['rock', 'wall'\]"):
        load_case(data)


def test_unknown_contact_material_is_named():
    data = dry_case({"shape": "box", "min": [0.45, 0.1], "max": [0.55, 0.2], "density": 2000.0},
                    [{"materials": ["rock", "steel"], "duration": 0.002}])
    with pytest.raises(CaseError, match="'steel' is no body's material"):
        load_case(data)


def test_body_probes_and_outline_in_the_run_folder(tmp_path):
    """probes.csv has the body's columns; the VTK snapshot has the body's outline with its orientation."""
    body = {"shape": "box", "min": [0.45, 0.1], "max": [0.55, 0.2], "density": 2000.0, "rotate": [30.0]}
    data = dry_case(body, end=0.02, probes=[{"name": "turn", "kind": "body_rotation", "body": "b"},
                                            {"name": "c", "kind": "contact_force", "body": "b"}])
    data["output"].update(vtk=True, interval=0.01)
    _, p, _ = run(data, tmp_path)
    assert set(p) == {"t", "turn", "c_x", "c_y"}
    import meshio

    mesh = meshio.read(tmp_path / "run" / "vtk" / "body_b_00001.vtu")
    q = mesh.point_data["orientation"][0]
    assert 2 * math.degrees(math.atan2(q[3], q[0])) == pytest.approx(30.0, abs=1e-6)
    assert len(mesh.points) == 4


def test_boulder_striking_an_obstacle_reports_its_contact_force(tmp_path):
    """A sphere thrown at a fixed obstacle (no fluid): the obstacle's contact_force is the reverse of the body's,
    the sphere leaves with e times its speed (within 2 %) and the obstacle takes the impulse it lost (3 %)."""
    body = {"shape": "sphere", "min": [0.2, 0.3], "max": [0.3, 0.4], "density": 2650.0, "velocity": [2.0, 0.0]}
    data = dry_case(body, [{"materials": ["rock", "wall"], "duration": 0.002, "restitution": 0.6, "friction": 0.0}],
                    end=0.12, extra={"physics": {"gravity": [0.0, 0.0]},
                                     "obstacle": [{"name": "wall", "min": [0.5, 0.2], "max": [0.6, 0.5]}]},
                    probes=[{"name": "on_wall", "kind": "contact_force", "obstacle": "wall"},
                            {"name": "on_b", "kind": "contact_force", "body": "b"},
                            {"name": "v", "kind": "body_velocity", "body": "b"}])
    data["output"]["probe_interval"] = 1e-4
    _, p, sim = run(data, tmp_path)
    assert np.allclose(p["on_wall_x"], -p["on_b_x"], rtol=0, atol=1e-9)
    mass = sim.bodies.bodies[0].mass
    assert p["v_x"][-1] == pytest.approx(-0.6 * 2.0, rel=0.02)
    impulse = np.trapezoid(p["on_wall_x"], p["t"])  # of step means sampled every 0.1 ms over a 2 ms contact
    assert impulse == pytest.approx(mass * (2.0 - p["v_x"][-1]), rel=0.03)


def test_shipped_boulder_case_reports_contact_apart_from_fluid_force(run_case):
    """The paper's obstacle struck by boulders: contact_force and force are separate columns (a few steps)."""
    _, p, sim = run_case("boulder_dam_break_3d.toml", "particles.dx=0.05", "time.max_steps=5")
    assert {"C_obstacle_x", "F_obstacle_x", "boulder2_x"} <= set(p)
    assert len(sim.bodies.bodies) == 3
    assert CASES.joinpath("debris_boulders_elastic_3d.toml").is_file()


def test_check_lists_the_bodies():
    from tests.cli.test_run import sphfem

    res = sphfem("check", str(CASES / "block_on_incline_2d.toml"))
    assert res.returncode == 0, res.stderr
    assert "body        block: box, free, mass 13.5 kg/m" in res.stdout
    assert "first dt" in res.stdout


def test_body_strikes_an_elastic_solid(tmp_path):
    """A disc thrown at a clamped FEM block (zero gravity; a drop of fluid far away makes it a fluid case): the
    contact reaches the solid's nodes (it deflects), and the impulse the solid takes is the momentum the disc
    lost (within 3 %)."""
    data = {"dim": 2, "particles": {"dx": 0.01}, "tank": {"size": [1.0, 0.6]},
            "fluid": [{"min": [0.0, 0.0], "max": [0.1, 0.05]}],
            "physics": {"gravity": [0.0, 0.0], "c0": 10.0}, "time": {"end": 0.2},
            "output": {"vtk": False, "probe_interval": 1e-4},
            "solid": [{"name": "plate", "element": "t3", "E": 1e9, "nu": 0.3, "density": 1000.0,
                       "mesh": {"kind": "rectangle", "min": [0.6, 0.0], "max": [0.65, 0.4], "divisions": [3, 20]},
                       "fix": [{"min": [0.6, 0.0], "max": [0.65, 0.0]}]}],
            "body": [{"name": "b", "shape": "sphere", "min": [0.3, 0.25], "max": [0.4, 0.35], "density": 2650.0,
                      "velocity": [2.0, 0.0]}],
            "contact": [{"materials": ["rock", "wall"], "restitution": 0.5, "friction": 0.0, "duration": 0.002}],
            "probe": [{"name": "on_plate", "kind": "contact_force", "solid": "plate"},
                      {"name": "v", "kind": "body_velocity", "body": "b"},
                      {"name": "top", "kind": "displacement", "solid": "plate", "position": [0.6, 0.4]}]}
    _, p, sim = run(data, tmp_path)
    mass = sim.bodies.bodies[0].mass
    assert p["v_x"][-1] < 0.0  # it bounced
    assert np.max(np.abs(p["top_x"])) > 1e-5  # the plate felt it
    impulse = np.trapezoid(p["on_plate_x"], p["t"])
    assert impulse == pytest.approx(mass * (2.0 - p["v_x"][-1]), rel=0.03)


def test_stl_and_polygon_bodies_have_the_mass_properties_of_their_box(tmp_path):
    """An STL box and a polygon rectangle give the box's mass, centre and inertia, and the same particles."""
    from tests.physics.test_shapes import write_box_stl

    stl = write_box_stl(tmp_path / "brick.stl", [200.0, 100.0, 50.0], [0.0, 0.0, 0.0])
    box3 = {"shape": "box", "min": [0.4, 0.45, 0.1], "max": [0.6, 0.55, 0.15], "density": 2000.0}
    stl3 = {"shape": "stl", "path": str(stl), "scale": 0.001, "translate": [0.5, 0.5, 0.125], "density": 2000.0}
    box2 = {"shape": "box", "min": [0.4, 0.1], "max": [0.6, 0.15], "density": 2000.0}
    poly2 = {"shape": "polygon", "vertices": [[0.4, 0.1], [0.6, 0.1], [0.6, 0.15], [0.4, 0.15]], "density": 2000.0}
    for dim, a, b in ((3, box3, stl3), (2, box2, poly2)):
        ba, bb = (Simulation(load_case(dry_case(x, dim=dim))).bodies.bodies[0] for x in (a, b))
        assert bb.mass == pytest.approx(ba.mass, rel=1e-9)
        np.testing.assert_allclose(bb.c, ba.c, atol=1e-12)
        np.testing.assert_allclose(bb.inertia_local, ba.inertia_local, rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(np.sort(bb.local, axis=0), np.sort(ba.local, axis=0), atol=1e-9)
