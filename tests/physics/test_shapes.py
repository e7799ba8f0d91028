"""Obstacle shapes (sphfem.geometry.shapes): polygons (2-D) and STL surfaces (3-D) against the box they describe."""

import numpy as np
import pytest

from sphfem.case import load_case
from sphfem.case.load import CaseError
from sphfem.geometry.shapes import box_depth, polygon_depth, stl_depth, stl_mesh
from sphfem.simulation import Simulation
from sphfem.sph.system import build_particles

trimesh = pytest.importorskip("trimesh")

BOX_2D = """
dim = 2
[particles]
dx = 0.01
[tank]
size = [1.0, 0.5]
[[fluid]]
min = [0.0, 0.0]
max = [0.3, 0.3]
[[obstacle]]
name = "block"
{shape}
[time]
end = 0.01
"""

DAM_3D = """
dim = 3
[particles]
dx = 0.02
[tank]
size = [0.7, 0.2, 0.3]
[[fluid]]
min = [0.0, 0.0, 0.0]
max = [0.2, 0.2, 0.2]
[[obstacle]]
name = "block"
{shape}
[time]
end = 0.3
[output]
vtk = false
probe_interval = 0.002
[[probe]]
name = "F"
kind = "force"
obstacle = "block"
[[probe]]
name = "M"
kind = "moment"
obstacle = "block"
position = [0.45, 0.05, 0.0]
axis = [0.0, 1.0, 0.0]
"""
LO, HI = [0.45, 0.05, 0.0], [0.55, 0.15, 0.12]


def boundary_points(case):
    state, _ = build_particles(case, [])
    sel = (state.fluid == 0) & (state.body == 0)
    return np.array(sorted(map(tuple, np.round(state.pos[sel], 12))))


def test_polygon_depth():
    rng = np.random.default_rng(3)
    pts = rng.uniform(-0.5, 1.5, (2000, 2))
    square = [[0, 0], [1, 0], [1, 1], [0, 1]]
    inside = np.all((pts > 0) & (pts < 1), axis=1)
    d = polygon_depth(pts, square)
    assert np.array_equal(d > 0, inside)
    np.testing.assert_allclose(d[inside], box_depth(pts[inside], [0, 0], [1, 1]), rtol=0, atol=1e-12)
    # either orientation, a concave L
    ell = [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]
    assert np.array_equal(polygon_depth(pts, ell) > 0, polygon_depth(pts, ell[::-1]) > 0)
    assert polygon_depth(np.array([[1.5, 1.5], [0.5, 1.5], [1.5, 0.5]]), ell).tolist() == pytest.approx([-0.5, 0.5, 0.5])


def test_rectangle_polygon_is_the_box():
    box = load_case(BOX_2D.format(shape="min = [0.6, 0.0]\nmax = [0.7, 0.1]"))
    poly = load_case(BOX_2D.format(shape='shape = "polygon"\nvertices = [[0.6, 0.0], [0.7, 0.0], [0.7, 0.1], [0.6, 0.1]]'))
    assert poly.obstacle[0].min == [0.6, 0.0] and poly.obstacle[0].max == pytest.approx([0.7, 0.1])
    np.testing.assert_array_equal(boundary_points(box), boundary_points(poly))


def write_box_stl(path, extents, centre, drop_face=False):
    m = trimesh.creation.box(extents=extents)
    m.apply_translation(centre)
    if drop_face:
        m = trimesh.Trimesh(m.vertices, m.faces[1:], process=False)
    m.export(path)
    return path


def test_stl_transforms(tmp_path):
    """An STL box 100 x 120 x 100 mm centred on the origin, scaled, turned 90 degrees about x and moved onto
    LO-HI is the box obstacle, particle for particle."""
    stl = write_box_stl(tmp_path / "block.stl", [100.0, 120.0, 100.0], [0.0, 0.0, 0.0])
    stl_case = load_case(DAM_3D.format(shape=f'shape = "stl"\npath = "{stl}"\nscale = 0.001\nrotate = [90, 0, 0]\n'
                                       "translate = [0.5, 0.1, 0.06]"))
    box_case = load_case(DAM_3D.format(shape=f"min = {LO}\nmax = {HI}"))
    o = stl_case.obstacle[0]
    np.testing.assert_allclose(o.min, LO, atol=1e-12)
    np.testing.assert_allclose(o.max, HI, atol=1e-12)
    np.testing.assert_allclose(boundary_points(stl_case), boundary_points(box_case), atol=1e-12)


def test_stl_depth_splits_a_query_trimesh_refuses(monkeypatch):
    """trimesh refuses a signed-distance query whose candidate faces would pass its memory limit (the axis of a
    tube: every point far from every vertex); stl_depth splits such a chunk and gets the same depths: here a
    query of more than 100 points is refused, and 1 000 points in chunks of 4 096 come out as one direct call."""
    import trimesh

    mesh = trimesh.creation.annulus(r_min=0.04, r_max=0.065, height=0.2, sections=48)
    pts = np.random.default_rng(1).uniform(-0.07, 0.07, (1000, 3))
    direct = trimesh.proximity.signed_distance(mesh, pts)
    real = trimesh.proximity.signed_distance

    def refusing(m, p):
        if len(p) > 100:
            raise MemoryError("too many candidate faces")
        return real(m, p)

    monkeypatch.setattr(trimesh.proximity, "signed_distance", refusing)
    np.testing.assert_allclose(stl_depth(pts, mesh), direct, atol=1e-12)
    inside_bore = np.hypot(pts[:, 0], pts[:, 1]) < 0.035
    assert np.all(direct[inside_bore] < -0.004)  # the bore is outside the tube's material


def test_stl_box_gives_the_box_force_history(tmp_path):
    """A dam break against the same box as an STL surface and as an [[obstacle]] box: force and overturning
    moment histories within 2 % of their peaks; no fluid particle inside the STL body at the end."""
    stl = write_box_stl(tmp_path / "block.stl", [0.1, 0.1, 0.12], [0.5, 0.1, 0.06])
    runs = {}
    for name, shape in (("box", f"min = {LO}\nmax = {HI}"), ("stl", f'shape = "stl"\npath = "{stl}"')):
        sim = Simulation(load_case(DAM_3D.format(shape=shape)), tmp_path / name)
        assert sim.run()["status"] == "completed"
        runs[name] = (np.genfromtxt(tmp_path / name / "probes.csv", delimiter=",", names=True), sim)
    a, b = runs["box"][0], runs["stl"][0]
    peak = np.abs(a["F_x"]).max()
    assert peak > 5.0  # the wave struck the block
    assert np.abs(a["F_x"] - b["F_x"]).max() <= 0.02 * peak
    assert np.abs(a["M"] - b["M"]).max() <= 0.02 * np.abs(a["M"]).max()
    s = runs["stl"][1].fluid.state
    depth = trimesh.proximity.signed_distance(stl_mesh(stl), s.pos[s.fluid == 1])
    assert depth.max() < 0.0


@pytest.mark.parametrize("shape, expected", [
    ('shape = "stl"\npath = "{open}"', "the surface is not closed"),
    ('shape = "stl"\npath = "nowhere.stl"', "no such STL file"),
    ('shape = "polygon"\nvertices = [[0.45, 0.1], [0.55, 0.1], [0.55, 0.2]]', "only in a 2-D case"),
    ('min = [0.45, 0.05, 0.0]\nmax = [0.55, 0.15, 0.1]\nvertices = [[0, 0], [1, 0], [1, 1]]', "only with shape = 'polygon'"),
    ('shape = "stl"\npath = "{closed}"\nmin = [0.0, 0.0, 0.0]', "leave min and max out"),
    ('shape = "stl"', "obstacle[0].path: missing key"),
])
def test_bad_shapes_one_line(tmp_path, shape, expected):
    opened = write_box_stl(tmp_path / "open.stl", [0.1, 0.1, 0.1], [0.5, 0.1, 0.05], drop_face=True)
    closed = write_box_stl(tmp_path / "closed.stl", [0.1, 0.1, 0.1], [0.5, 0.1, 0.05])
    with pytest.raises(CaseError) as err:
        load_case(DAM_3D.format(shape=shape.format(open=opened, closed=closed)))
    assert expected in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("vertices", ["[[0.6, 0.0], [0.6, 0.0], [0.7, 0.1]]", "[[0.6, 0.0], [0.65, 0.05], [0.7, 0.1]]"])
def test_degenerate_polygon_one_line(vertices):
    with pytest.raises(CaseError, match="a repeated corner or no area"):
        load_case(BOX_2D.format(shape=f'shape = "polygon"\nvertices = {vertices}'))
