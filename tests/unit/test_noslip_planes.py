"""The planes that boundary particles stand behind for the laminar term's no-slip extrapolation (sph.terms): the
tank's faces, and for obstacles, the ground and bodies a plane of each particle's own through the nearest point of
its surface (sph.boundary.surface_planes), which moves with a moving body."""

import numpy as np

from sphfem.case import load_case
from sphfem.geometry.lattice import n_tank_faces
from sphfem.simulation import Simulation
from sphfem.sph.boundary import surface_planes
from tests.conftest import CASES


def own_planes(sim, which):
    """Positions (n, 3), normals (n, 3) and depths behind the plane (n,) of the boundary particles ``which``."""
    s = sim.fluid.state
    faces = sim.fluid._faces[s.face[which]]
    x = s.pos[which]
    return x, faces[:, :3], faces[:, 3] - np.sum(faces[:, :3] * x, axis=1)


def test_surface_planes_halfway_to_the_ghost():
    x = np.array([[0.0, -0.5], [1.0, 2.0], [3.0, 3.0]])
    ghost = np.array([[0.0, 0.5], [1.0, 2.0], [5.0, 3.0]])
    planes = surface_planes(x, ghost)
    np.testing.assert_allclose(planes, [[0, 1, 0, 0], [0, 0, 0, 0], [1, 0, 0, 4]], atol=1e-15)


def test_a_cylinders_particles_stand_behind_its_tangent_planes():
    """A fixed cylinder of radius R in laminar flow: each of its particles' planes touches the circle at the
    particle's nearest point (normal radial, outward), the particle up to two layers (2 dx) behind it."""
    case = load_case(CASES / "submerged_cylinder_2d.toml",
                     ["particles.dx=0.02", 'physics.viscosity="laminar"', "physics.nu=1e-3", "output.vtk=false",
                      "particles.boundary_layers=2"])
    sim = Simulation(case)
    s = sim.fluid.state
    pipe = (s.fluid == 0) & (s.body == 0)
    assert pipe.sum() > 20 and np.all(s.face[pipe] >= n_tank_faces(2))
    x, n, depth = own_planes(sim, pipe)
    centre, radius = np.array([0.5, 0.2, 0.0]), 0.1
    r = x - centre
    radial = r / np.linalg.norm(r, axis=1, keepdims=True)
    np.testing.assert_allclose(n, radial, atol=1e-12)
    np.testing.assert_allclose(depth, radius - np.linalg.norm(r, axis=1), atol=1e-12)
    assert depth.min() > 0.0 and depth.max() <= 2 * 0.02
    walls = (s.fluid == 0) & (s.body < 0)  # the tank's particles keep its faces
    assert np.all((s.face[walls] >= 0) & (s.face[walls] < n_tank_faces(2)))


def test_artificial_viscosity_makes_no_planes():
    sim = Simulation(load_case(CASES / "submerged_cylinder_2d.toml", ["particles.dx=0.02", "output.vtk=false"]))
    assert sim.fluid._faces.shape[0] == n_tank_faces(2)
    assert np.all(sim.fluid.state.face[sim.fluid.state.body >= 0] == -1)


def test_a_settling_discs_planes_move_with_it():
    """After the disc has sunk for some steps, its particles' planes are the tangents of the circle about its
    current centre (the coupling's planes, set before each pair pass)."""
    case = load_case(CASES / "settling_disc_2d.toml", ["particles.dx=0.004", "output.vtk=false"])
    sim = Simulation(case)
    for _ in range(40):
        sim.step()
    body = sim.bodies.bodies[0]
    assert body.c[1] < 0.14 - 1e-5  # it has moved
    s = sim.fluid.state
    disc = (s.fluid == 0) & (s.body >= 0)
    x, n, depth = own_planes(sim, disc)
    r = x - body.c
    off = np.linalg.norm(r, axis=1) > 1e-9  # (the particle at the centre has no nearest surface point)
    x, n, depth, r = x[off], n[off], depth[off], r[off]
    np.testing.assert_allclose(n, r / np.linalg.norm(r, axis=1, keepdims=True), atol=1e-9)
    np.testing.assert_allclose(depth, 0.01 - np.linalg.norm(r, axis=1), atol=1e-9)


def test_a_resumed_run_keeps_the_planes(tmp_path):
    """A laminar run with a moving body, checkpointed and resumed, reaches the state of the run that went on (the
    particles' plane rows come back by particle id, the body's planes from its pose)."""
    def build(steps, out):
        case = load_case(CASES / "settling_disc_2d.toml", ["particles.dx=0.005", f"time.max_steps={steps}",
                                                           "output.vtk=false"])
        return Simulation(case, out)

    whole = build(12, tmp_path / "whole")
    whole.run()
    build(6, tmp_path / "split").run()
    resumed = Simulation.resume(tmp_path / "split", overrides=["time.max_steps=12"])
    resumed.run()
    a, b = whole.state, resumed.state
    oa, ob = np.argsort(a.pid), np.argsort(b.pid)
    np.testing.assert_array_equal(a.face[oa], b.face[ob])
    for name in ("pos", "vel", "rho"):
        x, y = getattr(a, name)[oa], getattr(b, name)[ob]
        assert np.abs(x - y).max() <= 1e-12 * np.abs(x).max(), name
