"""Pressure sensors: the face on a wall or obstacle, its points, and the logger's time average."""

import numpy as np
import pytest

from sphfem.case.schema import Case
from sphfem.io.sensors import WindowMean, face_points, find_face


def case_2d():
    return Case.model_validate({
        "dim": 2, "particles": {"dx": 0.01}, "tank": {"size": [1.0, 0.5]},
        "fluid": [{"min": [0.0, 0.0], "max": [0.3, 0.2]}],
        "obstacle": [{"name": "b", "min": [0.6, 0.0], "max": [0.7, 0.1]}], "time": {"end": 0.1}})


def case_3d():
    return Case.model_validate({
        "dim": 3, "particles": {"dx": 0.02}, "tank": {"size": [1.0, 0.5, 0.5]},
        "fluid": [{"min": [0.0, 0.0, 0.0], "max": [0.3, 0.5, 0.2]}], "time": {"end": 0.1}})


def test_faces_found_with_normals_into_the_fluid():
    c = case_2d()
    assert find_face(c, [1.0, 0.05]) == (0, -1.0)  # far tank wall
    assert find_face(c, [0.6, 0.05]) == (0, -1.0)  # obstacle's upstream face
    assert find_face(c, [0.7, 0.05]) == (0, 1.0)  # its downstream face
    assert find_face(c, [0.65, 0.1]) == (1, 1.0)  # its top
    assert find_face(c, [0.3, 0.0]) == (1, 1.0)  # the floor
    assert find_face(c, [0.5, 0.2]) is None  # in the fluid
    assert find_face(c, [0.5, 0.5]) is None  # the open top is no face


def test_face_points_cover_the_face():
    c = case_2d()
    pts = face_points(c, [1.0, 0.05], 0.009, None)
    assert np.allclose(pts[:, 0], 1.0) and np.allclose(pts[:, 2], 0.0)
    assert pts[:, 1].min() >= 0.05 - 0.0045 and pts[:, 1].max() <= 0.05 + 0.0045
    assert pts[:, 1].mean() == pytest.approx(0.05, abs=1e-12)
    assert pts.shape[0] >= 3
    assert face_points(c, [1.0, 0.05], None, None).shape == (1, 3)  # a point probe stays a point
    disc = face_points(case_3d(), [1.0, 0.25, 0.1], 0.05, None)
    square = face_points(case_3d(), [1.0, 0.25, 0.1], None, 0.05)
    assert np.allclose(disc[:, 0], 1.0)
    r = np.hypot(disc[:, 1] - 0.25, disc[:, 2] - 0.1)
    assert r.max() <= 0.025 + 1e-12
    # the cell centres kept in the disc cover pi/4 of the square's
    assert disc.shape[0] / square.shape[0] == pytest.approx(np.pi / 4, rel=0.08)


def test_window_mean_is_the_time_average_over_the_period():
    lg = WindowMean(1e-3)
    assert lg.mean(7.0) == 7.0  # nothing logged yet: the fallback
    t = 0.0
    for k in range(100):  # steps of 1e-4 s; a signal that is 1 for the first half of each ms, 0 after
        t += 1e-4
        lg.add(t, 1e-4, 1.0 if (k % 10) < 5 else 0.0)
    assert lg.mean(0.0) == pytest.approx(0.5, rel=1e-9)
    for _ in range(20):  # then a constant 3 for 2 ms: the window forgets the old signal
        t += 1e-4
        lg.add(t, 1e-4, 3.0)
    assert lg.mean(0.0) == pytest.approx(3.0, rel=1e-9)
