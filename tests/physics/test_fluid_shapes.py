"""Fluid blocks of any shape (``fluid.shape``): a polygon (2-D) or a closed STL surface (3-D) filled on the tank's
lattice, with the initial pressure of its own columns (sphfem.geometry.lattice.column_pressure)."""

import copy

import numpy as np
import pytest

from sphfem.case import load_case
from sphfem.case.load import CaseError
from sphfem.sph.system import build_particles

trimesh = pytest.importorskip("trimesh")

RHO, G = 1000.0, 9.81


def _case_2d(fluid: dict, dx: float = 0.01) -> dict:
    return {"dim": 2, "particles": {"dx": dx}, "tank": {"size": [0.6, 0.4]}, "fluid": [fluid], "time": {"end": 0.1}}


def _same_state(a: dict, b: dict) -> None:
    sa, _ = build_particles(load_case(a))
    sb, _ = build_particles(load_case(b))
    assert sa.n == sb.n and (sa.fluid == 1).sum() == (sb.fluid == 1).sum()
    np.testing.assert_allclose(sb.pos, sa.pos, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sb.p, sa.p, rtol=0, atol=1e-9)
    np.testing.assert_allclose(sb.rho, sa.rho, rtol=0, atol=1e-9)


def test_polygon_block_is_the_box():
    """A rectangle polygon gives the box block's particles, pressures and densities (walls included)."""
    box = _case_2d({"min": [0.0, 0.0], "max": [0.3, 0.2]})
    poly = _case_2d({"shape": "polygon", "vertices": [[0.0, 0.0], [0.3, 0.0], [0.3, 0.2], [0.0, 0.2]]})
    _same_state(box, poly)


@pytest.mark.parametrize("lattice", ["cubic", "bcc"])
def test_stl_block_is_the_box(tmp_path, lattice):
    """An STL box (coordinates exact in float32) gives the box block's state, on either lattice."""
    mesh = trimesh.creation.box(extents=[0.25, 0.125, 0.125])
    mesh.apply_translation([0.125, 0.0625, 0.0625])
    mesh.export(tmp_path / "block.stl")
    box = {"dim": 3, "particles": {"dx": 0.025, "lattice": lattice}, "tank": {"size": [0.5, 0.125, 0.25]},
           "fluid": [{"min": [0.0, 0.0, 0.0], "max": [0.25, 0.125, 0.125]}], "time": {"end": 0.1}}
    stl = copy.deepcopy(box)
    stl["fluid"] = [{"shape": "stl", "path": str(tmp_path / "block.stl")}]
    _same_state(box, stl)


def test_wedge_holds_its_area_and_its_columns_weight():
    """A right-angled wedge of water against the left wall, its surface falling from 0.2 m to 0 over 0.3 m: the
    particles hold the triangle's area within half a spacing along its sloping side, and each starts with the
    pressure of the water above it, rho g (s(x) - z), within half a spacing's head (each column's surface is
    taken half a spacing above its top particle, which stands up to dx below the line)."""
    dx = 0.005
    wedge = _case_2d({"shape": "polygon", "vertices": [[0.0, 0.0], [0.3, 0.0], [0.0, 0.2]]}, dx)
    st, _ = build_particles(load_case(wedge))
    fl = st.fluid == 1
    x, z = st.pos[fl, 0], st.pos[fl, 1]
    area = 0.5 * 0.3 * 0.2
    assert abs(fl.sum() * dx**2 - area) < 0.5 * dx * np.hypot(0.3, 0.2)
    assert np.all(z < 0.2 * (1.0 - x / 0.3))  # inside the triangle
    surface = 0.2 * (1.0 - x / 0.3)
    err = st.p[fl] - RHO * G * (surface - z)
    assert np.abs(err).max() < RHO * G * 0.5 * dx  # measured 0.33 dx of head
    assert abs(err.mean()) < RHO * G * 0.1 * dx  # measured 0.011 dx


def test_shape_keys_refused():
    """A shape's keys are checked as an obstacle's are, with the fluid block named."""
    with pytest.raises(CaseError, match=r"fluid\[0\]\.vertices: missing key"):
        load_case(_case_2d({"shape": "polygon"}))
    with pytest.raises(CaseError, match=r"fluid\[0\]\.shape = 'stl': only in a 3-D case"):
        load_case(_case_2d({"shape": "stl", "path": "x.stl"}))
    with pytest.raises(CaseError, match=r"fluid\[0\]\.vertices: only with shape = 'polygon'"):
        load_case(_case_2d({"min": [0.0, 0.0], "max": [0.3, 0.2], "vertices": [[0, 0], [1, 0], [0, 1]]}))
    with pytest.raises(CaseError, match=r"fluid\[0\]\.min = .*leave min and max out"):
        load_case(_case_2d({"shape": "polygon", "vertices": [[0.0, 0.0], [0.3, 0.0], [0.0, 0.2]],
                            "min": [0.1, 0.0]}))


def test_open_stl_block_refused(tmp_path):
    mesh = trimesh.creation.box(extents=[0.1, 0.1, 0.1])
    mesh.update_faces(np.arange(len(mesh.faces) - 2))  # two triangles gone: open
    mesh.export(tmp_path / "open.stl")
    case = {"dim": 3, "particles": {"dx": 0.02}, "tank": {"size": [0.4, 0.2, 0.3]},
            "fluid": [{"shape": "stl", "path": str(tmp_path / "open.stl")}], "time": {"end": 0.1}}
    with pytest.raises(CaseError, match=r"fluid\[0\]\.path: .*not closed"):
        load_case(case)


def test_wedge_collapses(tmp_path):
    """Released, the wedge runs as any block does: nothing removed, its mass kept, its centre of mass falling."""
    from sphfem.simulation import Simulation

    wedge = _case_2d({"shape": "polygon", "vertices": [[0.0, 0.0], [0.3, 0.0], [0.0, 0.2]]}, 0.01)
    wedge["time"]["end"] = 0.1
    wedge["output"] = {"vtk": False}
    sim = Simulation(load_case(wedge), tmp_path / "wedge")
    fl0 = sim.fluid.state.fluid == 1
    z0 = sim.fluid.state.pos[fl0, 1].mean()
    n0, m0 = fl0.sum(), sim.fluid.state.mass[fl0].sum()
    summary = sim.run()
    s = sim.fluid.state
    fl = s.fluid == 1
    assert summary["status"] == "completed" and summary["removed_particles"] == 0
    assert fl.sum() == n0 and s.mass[fl].sum() == pytest.approx(m0, rel=1e-12)
    assert s.pos[fl, 1].mean() < z0 - 1e-3


def test_empty_block_refused():
    """A sliver that holds no lattice point is an error naming the block, not a case without fluid."""
    sliver = _case_2d({"shape": "polygon", "vertices": [[0.0, 0.0], [0.3, 0.3], [0.3, 0.2995]]})
    with pytest.raises(CaseError, match=r"fluid\[0\] \(fluid\): holds no fluid particle at dx = 0.01"):
        build_particles(load_case(sliver))


def test_overlap_keeps_the_first_block():
    """A wedge over a box listed before it: the box keeps its particles, the wedge takes only its own points
    outside the box (no lattice point twice); packed and with the dry walls' cover debt it builds as well."""
    box = {"min": [0.0, 0.0], "max": [0.2, 0.1]}
    wedge = {"shape": "polygon", "vertices": [[0.0, 0.0], [0.3, 0.0], [0.0, 0.2]]}
    case = _case_2d(box)
    case["fluid"].append(wedge)
    st, _ = build_particles(load_case(case))
    fl = st.fluid == 1
    alone, _ = build_particles(load_case(_case_2d(wedge)))
    w = alone.pos[alone.fluid == 1]
    in_box = (w[:, 0] < 0.2) & (w[:, 1] < 0.1)
    assert np.bincount(st.body[fl]).tolist() == [200, int((~in_box).sum())]
    assert len(np.unique(np.round(st.pos[fl] / 1e-9), axis=0)) == fl.sum()
    packed = _case_2d(wedge)
    packed["particles"]["relax"] = 20
    packed["physics"] = {"dry_wall_debt": True}
    st, derived = build_particles(load_case(packed))
    assert (st.fluid == 1).sum() == (alone.fluid == 1).sum() and derived.packing[1] < derived.packing[0]


def test_shape_reaching_into_the_walls_is_cut_and_reloads(tmp_path):
    """An STL block reaching below the floor is cut by the tank, and its resolved case (what a resumed run
    reads) loads again with the shape's own bounding box."""
    from sphfem.case.load import resolved_toml

    mesh = trimesh.creation.box(extents=[0.2, 0.1, 0.2])
    mesh.apply_transform(trimesh.transformations.rotation_matrix(0.3, [0.0, 1.0, 0.0]))
    mesh.apply_translation([0.2, 0.05, 0.12])
    mesh.export(tmp_path / "tilted.stl")
    case = load_case({"dim": 3, "particles": {"dx": 0.02, "lattice": "cubic"}, "tank": {"size": [0.6, 0.1, 0.4]},
                      "fluid": [{"shape": "stl", "path": str(tmp_path / "tilted.stl")}], "time": {"end": 0.1}})
    assert case.fluid[0].min[2] < 0.0  # the shape's bounding box, not the tank's cut of it
    st, _ = build_particles(case)
    fl = st.fluid == 1
    assert st.pos[fl, 2].min() > 0.0 and st.pos[fl, 1].max() < 0.1
    assert (st.fluid == 1).sum() * 0.02**3 == pytest.approx(0.2 * 0.1 * 0.2, rel=0.05)  # 0.1 % of it lies below the floor
    again = load_case(resolved_toml(case))
    assert again.fluid[0].min == pytest.approx(case.fluid[0].min)


def test_budget_counts_a_shape_by_its_area():
    """`sphfem check`'s particle estimate counts a polygon by its area, not its bounding box's."""
    from sphfem.budget import particle_count

    dx = 0.005
    wedge = load_case(_case_2d({"shape": "polygon", "vertices": [[0.0, 0.0], [0.3, 0.0], [0.0, 0.2]]}, dx))
    box = load_case(_case_2d({"min": [0.0, 0.0], "max": [0.3, 0.2]}, dx))
    assert particle_count(box) - particle_count(wedge) == pytest.approx(0.5 * 0.3 * 0.2 / dx**2, rel=1e-9)
