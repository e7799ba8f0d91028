"""Packing relaxation of the initial fluid (sph/packing.py, ``particles.relax``)."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from sphfem.case import load_case
from sphfem.geometry.terrain import load_terrain
from sphfem.sph.neighbours import CellList, Grid
from sphfem.sph.packing import kernel_sum_gradient, packing_step, relax
from sphfem.sph.system import FluidSystem, build_particles
from tests.conftest import CASES

R, CENTRE = 0.1, np.array([0.5, 0.2])


def test_kernel_sum_gradient_against_brute_force():
    """The cell walk's sum_j V grad W_ij equals a direct sum over a KD-tree's neighbours (3-D, scattered points),
    and is zero for the particles that do not move."""
    rng = np.random.default_rng(3)
    dx, h = 0.1, 0.17
    pts = rng.uniform(0.0, 1.0, (400, 3))
    mobile = (rng.uniform(size=400) < 0.5).astype(np.uint8)
    grid = Grid.covering(np.zeros(3), np.ones(3), 2 * h, 3)
    cl = CellList(grid)
    order = cl.sort(pts)
    out = np.zeros_like(pts)
    kernel_sum_gradient(pts[order], mobile[order], cl.offsets, grid.args, h, 3, dx**3, out)
    got = np.empty_like(out)
    got[order] = out
    a = 21.0 / (16.0 * np.pi * h**3)  # Wendland C2 in 3-D: F = -5 a (1 - q/2)^3 / h^2
    want = np.zeros_like(pts)
    for i, j in cKDTree(pts).query_pairs(2 * h):
        d = pts[i] - pts[j]
        f = -5.0 * a * (1.0 - 0.5 * np.linalg.norm(d) / h) ** 3 / h**2 * dx**3
        want[i] += f * d
        want[j] -= f * d
    want[mobile == 0] = 0.0
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())


def test_a_lattice_is_left_where_it_is():
    """On the flat tank's lattice (walls on it) the residual is round-off and packing moves nothing."""
    plain, _ = build_particles(load_case(CASES / "hydrostatic_3d.toml"))
    packed, d = build_particles(load_case(CASES / "hydrostatic_3d.toml", ["particles.relax=30"]))
    assert d.packing[0] < 1e-12 and d.packing[1] < 1e-12
    np.testing.assert_allclose(packed.pos, plain.pos, rtol=0, atol=1e-12)


def test_one_displaced_particle_goes_back():
    """A particle moved 0.2 dx off its place in a lattice returns (the step's stiffness estimate is stable)."""
    dx, h = 1.0, 2.0
    axis = np.arange(-6.0, 7.0)
    lat = np.stack(np.meshgrid(axis, axis, indexing="ij"), axis=-1).reshape(-1, 2)
    lat = np.column_stack([lat, np.zeros(len(lat))])
    centre = np.all(lat == 0.0, axis=1)
    grid = Grid.covering(np.full(2, -8.0), np.full(2, 8.0), 2 * h, 2)
    moved, history = relax(lat[centre] + [0.2, 0.1, 0.0], lat[~centre], dx, h, 2, grid, 60)
    assert np.linalg.norm(moved[0]) < 1e-3 * dx
    assert history.min() < 1e-2 * history[0]
    assert packing_step(dx, h, 2) > 0


def test_fluid_packed_around_a_circle():
    """The submerged pipe at R/dx = 5: packing cuts the residual 10-fold (measured 34-fold), the fluid holds the
    mass of the water around the pipe within 0.5 % (cut dx/2 off the circle: -1.0 %), stays outside the circle
    and inside the tank."""
    area = 1.0 * 0.4 - np.pi * R**2
    for relax_it, tol in ((0, None), (100, 0.005)):
        state, d = build_particles(load_case(CASES / "submerged_cylinder_2d.toml",
                                             ["particles.dx=0.02", f"particles.relax={relax_it}"]))
        fl = state.fluid == 1
        mass = state.mass[fl].sum() / 1000.0
        if tol is None:
            unpacked = mass
            continue
        assert d.packing[1] < 0.1 * d.packing[0]
        assert mass == pytest.approx(area, rel=tol) and abs(unpacked / area - 1) > abs(mass / area - 1)
        p = state.pos[fl, :2]
        assert np.linalg.norm(p - CENTRE, axis=1).min() > R
        assert p.min() >= 0.0 and p[:, 0].max() <= 1.0


def test_packed_lake_on_bumps_starts_near_balance():
    """The shipped lake on terrain_bumps.asc (packed, relax = 100): the fluid's net acceleration (pressure,
    walls, gravity) at t = 0 below z = 0.08 m is a tenth of the unpacked lattice's (10.0 m/s^2 RMS; packed 0.36);
    it holds the lake's water, rho times the volume between the ground and z = 0.12 m, within 1 % (measured
    -0.6 %; the lattice cut dx/2 off the ground: -10.4 %); no particle starts below the ground or outside the tank."""
    terrain = None
    rms, mass = {}, {}
    for relax_it in (0, 100):
        case = load_case(CASES / "terrain_lake_at_rest_3d.toml", [f"particles.relax={relax_it}"])
        fs = FluidSystem(case)
        fs._rates()
        s = fs.view()
        fl = s.fluid == 1
        deep = fl & (s.pos[:, 2] < 0.08)
        rms[relax_it] = float(np.sqrt(np.mean(np.sum(s.acc[deep] ** 2, axis=1))))
        mass[relax_it] = float(s.mass[fl].sum())
        terrain = load_terrain(case.terrain)
        assert (s.pos[fl, 2] - terrain.height(s.pos[fl, :2])).min() > 0.0
        assert s.pos[fl, :2].min() > 0.0 and np.all(s.pos[fl, :2].max(axis=0) < case.tank.size[:2])
    assert rms[100] < 0.1 * rms[0]
    x, y = np.meshgrid((np.arange(400) + 0.5) * 0.002, (np.arange(300) + 0.5) * 0.002)
    ground = terrain.height(np.column_stack([x.ravel(), y.ravel()]))
    water = 1000.0 * np.maximum(0.0, 0.12 - ground).sum() * 0.002**2
    assert mass[100] == pytest.approx(water, rel=0.01)
    assert mass[0] < 0.95 * water


def test_fluid_packed_around_a_turned_stl_block(tmp_path):
    """A block from an STL file, turned 30 degrees about the vertical so its faces cross the lattice, standing in a
    pool: packing lowers the residual 5-fold (measured 27-fold), no fluid particle ends inside the block (trimesh's
    signed distance) and none outside the tank."""
    import trimesh

    from tests.physics.test_shapes import write_box_stl

    stl = write_box_stl(tmp_path / "block.stl", [0.1, 0.1, 0.25], [0.0, 0.0, 0.125])
    text = f"""
dim = 3
[particles]
dx = 0.02
relax = 60
[tank]
size = [0.4, 0.4, 0.3]
[[fluid]]
min = [0.0, 0.0, 0.0]
max = [0.4, 0.4, 0.16]
[[obstacle]]
name = "block"
shape = "stl"
path = "{stl}"
rotate = [0, 0, 30]
translate = [0.2, 0.2, 0.0]
[time]
end = 0.1
"""
    state, d = build_particles(load_case(text))
    assert d.packing[1] < 0.2 * d.packing[0]
    fl = state.fluid == 1
    mesh = trimesh.load(stl)
    mesh.apply_transform(trimesh.transformations.rotation_matrix(np.radians(30.0), [0, 0, 1]))
    mesh.apply_translation([0.2, 0.2, 0.0])
    assert trimesh.proximity.signed_distance(mesh, state.pos[fl]).max() <= 1e-9
    assert state.pos[fl, :2].min() >= 0.0 and state.pos[fl, :2].max() <= 0.4


def test_packing_skips_depths_that_cannot_have_changed(monkeypatch):
    """Packing evaluates a solid's depth again only at points that may have come within DEPTH_MARGIN of it (a
    depth moves no faster than the point): the settling tube's STL packed with the skip gives the particles it
    gives evaluating every point every iteration, bit for bit."""
    import sphfem.sph.system as system

    case = load_case(CASES / "settling_sphere_3d.toml", ["particles.dx=0.01", "particles.relax=4"])
    packed = []
    for margin in (float("inf"), system.DEPTH_MARGIN):
        monkeypatch.setattr(system, "DEPTH_MARGIN", margin)
        state, _ = build_particles(case)
        packed.append(state.pos[state.fluid == 1])
    assert len(packed[0]) > 100 and np.array_equal(packed[0], packed[1])
