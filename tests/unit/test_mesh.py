"""Mesh generation, quadratic conversion, boundary facets and surface loads."""

import numpy as np
import pytest

from sphfem.fem import mesh as M
from sphfem.fem.assembly import body_force, facet_traction


def test_polygon_delaunay_covers_the_polygon_with_good_triangles():
    poly = [[0, 0], [1, 0], [1, 1], [0.5, 1.5], [0, 1]]
    for element in ("t3", "t6"):
        m = M.polygon(poly, 0.05, element)
        M.check_mesh(m)
        assert M.signed_measures(m).sum() == pytest.approx(1.25, rel=1e-12)
        assert M.quality(m).min() > 20.0  # degrees
        # boundary length = perimeter
        f = M.boundary_facets(m)
        length = np.linalg.norm(m.points[f[:, 1]] - m.points[f[:, 0]], axis=1).sum()
        assert length == pytest.approx(3 + 2 * np.hypot(0.5, 0.5), rel=1e-12)


@pytest.mark.parametrize("element", ["t4", "t10"])
def test_box_mesh_volume_surface_and_quadratic_nodes(element):
    m = M.box([0, 0, 0], [2.0, 1.0, 0.5], [4, 2, 2], element)
    M.check_mesh(m)
    assert M.signed_measures(m).sum() == pytest.approx(1.0, rel=1e-12)
    n_expected = 5 * 3 * 3 if element == "t4" else 9 * 5 * 5
    assert len(m.points) == n_expected  # T10 midpoints coincide with a twice-finer lattice
    f = M.boundary_facets(m)
    c = m.points[f[:, :3]]
    area = 0.5 * np.linalg.norm(np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0]), axis=1).sum()
    assert area == pytest.approx(2 * (2 + 1 + 0.5), rel=1e-12)


@pytest.mark.parametrize("element", ["t3", "t6", "t4", "t10"])
def test_uniform_pressure_and_gravity_loads_sum_to_their_resultants(element):
    if element in ("t3", "t6"):
        m = M.rectangle([0, 0], [2.0, 1.0], [4, 2], element)
    else:
        m = M.box([0, 0, 0], [2.0, 1.0, 1.0], [4, 2, 2], element)
    facets = M.boundary_facets(m)
    # pressure on the whole closed surface: no net force
    f = facet_traction(m, facets, pressure=1000.0)
    np.testing.assert_allclose(f.sum(axis=0), 0.0, atol=1e-9)
    # pressure on the top face only: p * area, pointing down (into the body)
    top = facets[np.all(np.isclose(m.points[facets][..., -1], 1.0), axis=1)]
    f = facet_traction(m, top, pressure=1000.0)
    expect = np.zeros(m.dim)
    expect[-1] = -1000.0 * 2.0
    np.testing.assert_allclose(f.sum(axis=0), expect, rtol=1e-12)
    g = np.zeros(m.dim)
    g[-1] = -9.81
    np.testing.assert_allclose(body_force(m, 500.0, g).sum(axis=0), 500.0 * 2.0 * g, rtol=1e-12)


def test_folded_file_mesh_is_not_silently_repaired(tmp_path):
    import meshio

    pts = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    meshio.write(tmp_path / "m.vtu", meshio.Mesh(pts, [("triangle", np.array([[0, 1, 2], [0, 3, 2]]))]))
    with pytest.raises(M.MeshError, match="inverted"):
        M.check_mesh(M.read(tmp_path / "m.vtu"))
    meshio.write(tmp_path / "cw.vtu", meshio.Mesh(pts, [("triangle", np.array([[0, 2, 1], [0, 3, 2]]))]))
    M.check_mesh(M.read(tmp_path / "cw.vtu"))  # clockwise throughout: flipped consistently, fine


def test_inside_mesh_tells_the_points_in_an_l_shaped_body():
    """inside_mesh (the dynamic walls' cover debt leaves an FEM body's inside out of the open lattice): an L of
    triangles holds the points in its two arms and not those in the notch or outside its bounding box."""
    from sphfem.coupling.surface import inside_mesh

    body = M.polygon([[0.0, 0.0], [0.2, 0.0], [0.2, 0.1], [0.1, 0.1], [0.1, 0.2], [0.0, 0.2]], 0.02)
    pts = np.array([[0.05, 0.05], [0.15, 0.05], [0.05, 0.15], [0.15, 0.15], [0.3, 0.05], [-0.01, 0.1]])
    np.testing.assert_array_equal(inside_mesh(body, pts), [True, True, True, False, False, False])
