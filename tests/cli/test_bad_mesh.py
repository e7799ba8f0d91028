"""Bad meshes for a solid: one line on stderr naming the problem, exit status 2."""

import meshio
import numpy as np
import pytest

from tests.cli.test_bad_input import run_cli

CASE = """
dim = 2
[[solid]]
name = "plate"
element = "t3"
E = 1e6
nu = 0.3
density = 1000.0
mesh = {{ kind = "file", path = "{path}" }}
[time]
end = 0.01
"""

SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


def write(tmp_path, name, points, triangles):
    pts = np.column_stack([points, np.zeros(len(points))])
    meshio.write(tmp_path / name, meshio.Mesh(pts, [("triangle", np.asarray(triangles))]))


def bad_meshes(tmp_path):
    write(tmp_path, "inverted.vtu", SQUARE, [[0, 1, 2], [0, 3, 2]])  # second one clockwise: folded
    write(tmp_path, "zero_area.vtu", np.array([[0, 0], [1, 0], [2, 0], [0, 1]]), [[0, 1, 2], [0, 1, 3]])
    write(tmp_path, "disconnected.vtu", np.vstack([SQUARE, SQUARE + 5]), [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]])
    write(tmp_path, "sliver.vtu", np.array([[0, 0], [1, 0], [0.5, 0.01], [0.5, -1]]), [[0, 1, 2], [0, 3, 1]])
    (tmp_path / "garbage.msh").write_text("this is not a mesh\n")
    return {
        "inverted.vtu": "is inverted",
        "zero_area.vtu": "is degenerate",
        "disconnected.vtu": "2 disconnected parts",
        "sliver.vtu": "minimum angle",
        "garbage.msh": "cannot read the mesh",
        "missing.vtu": "no such mesh file",
    }


@pytest.mark.parametrize("name", ["inverted.vtu", "zero_area.vtu", "disconnected.vtu", "sliver.vtu", "garbage.msh",
                                  "missing.vtu"])
def test_bad_mesh(tmp_path, name):
    expected = bad_meshes(tmp_path)[name]
    case = tmp_path / "case.toml"
    case.write_text(CASE.format(path=name))
    res = run_cli("check", str(case))
    assert res.returncode == 2, res.stdout + res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    assert lines[0].startswith("sphfem: error: solid[0].mesh: ") and expected in lines[0], lines[0]


def test_good_mesh_file(tmp_path):
    write(tmp_path, "good.vtu", SQUARE, [[0, 1, 2], [0, 2, 3]])
    case = tmp_path / "case.toml"
    case.write_text(CASE.format(path="good.vtu"))
    res = run_cli("check", str(case))
    assert res.returncode == 0, res.stderr
    assert "4 nodes, 2 t3 elements" in res.stdout
