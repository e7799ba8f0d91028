"""Obstacle shapes as signed depth: the distance of a point below the surface (positive inside, negative outside).

A rigid obstacle's boundary particles are the points of the fluid lattice (spacing dx) in its bounding box whose
depth lies in [0, layers dx): a shell ``layers`` spacings thick, solid where the body is thinner. Fluid is cut where
the depth exceeds -dx/2 (off the lattice a surface would otherwise leave fluid on top of its particles), except for
boxes, whose faces lie on the lattice and cut exactly.

Shapes (case key ``obstacle.shape``):

box
    the box [min, max].
cylinder
    in 2-D the circle, in 3-D the vertical cylinder, inscribed in [min, max] (its footprint a square).
polygon
    2-D: the polygon through ``vertices`` (either orientation, not self-intersecting).
stl
    3-D: the closed triangle surface of an STL file (read by trimesh), scaled, rotated about x, y then z (degrees,
    about the file's origin) and translated.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

from .lattice import axis_points, grid_points


class ShapeError(ValueError):
    """A shape that cannot be built (a missing or open STL surface); the message is one line."""


def box_depth(pts: np.ndarray, lo, hi) -> np.ndarray:
    """Depth below the nearest face of the box [lo, hi] (negative outside)."""
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    return np.min(np.minimum(pts - lo, hi - pts), axis=1)


def cylinder_depth(pts: np.ndarray, lo, hi) -> np.ndarray:
    """Depth below the surface of the circle (2-D) or vertical cylinder (3-D) inscribed in [lo, hi]."""
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    centre = 0.5 * (lo[:2] + hi[:2])
    radius = 0.5 * (hi[0] - lo[0])
    depth = radius - np.linalg.norm(pts[:, :2] - centre, axis=1)
    if lo.size == 3:
        depth = np.minimum(depth, np.minimum(pts[:, 2] - lo[2], hi[2] - pts[:, 2]))
    return depth


def polygon_closest(pts: np.ndarray, vertices) -> np.ndarray:
    """The nearest point of the polygon's boundary to each 2-D point (n, 2)."""
    a = np.asarray(vertices, dtype=float)
    ab = np.roll(a, -1, axis=0) - a
    x = pts[:, None, :2]
    t = np.clip(np.sum((x - a) * ab, axis=2) / np.sum(ab * ab, axis=1), 0.0, 1.0)
    near = a + t[..., None] * ab
    k = np.argmin(np.linalg.norm(x - near, axis=2), axis=1)
    return near[np.arange(pts.shape[0]), k]


def polygon_area(vertices) -> float:
    """Area of the polygon through ``vertices`` (either orientation; the shoelace formula)."""
    v = np.asarray(vertices, dtype=float)
    return 0.5 * abs(float(np.dot(v[:, 0], np.roll(v[:, 1], -1)) - np.dot(v[:, 1], np.roll(v[:, 0], -1))))


def polygon_depth(pts: np.ndarray, vertices) -> np.ndarray:
    """Signed distance to the polygon's edges, positive inside (even-odd rule), for 2-D points (n, 2)."""
    a = np.asarray(vertices, dtype=float)
    b = np.roll(a, -1, axis=0)
    ab = b - a
    dist = np.linalg.norm(pts[:, :2] - polygon_closest(pts, a), axis=1)
    # even-odd: a ray towards +x crosses the edges an odd number of times from inside
    y = pts[:, None, 1]
    crosses = (a[:, 1] > y) != (b[:, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = a[:, 0] + (y - a[:, 1]) * ab[:, 0] / ab[:, 1]
    inside = np.sum(crosses & (pts[:, None, 0] < xc), axis=1) % 2 == 1
    return np.where(inside, dist, -dist)


def cylinder_closest(pts: np.ndarray, lo, hi) -> np.ndarray:
    """The nearest point of the cylinder's (circle's) surface: radially, or (3-D) on its top or bottom face."""
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    centre = 0.5 * (lo[:2] + hi[:2])
    radius = 0.5 * (hi[0] - lo[0])
    d = pts[:, :2] - centre
    r = np.maximum(np.linalg.norm(d, axis=1), 1e-300)
    out = pts.copy()
    out[:, :2] = centre + d * (radius / r)[:, None]
    if lo.size == 3:
        radial = radius - r
        for c in (lo[2], hi[2]):
            flat = np.abs(pts[:, 2] - c) < radial
            out[flat] = pts[flat]
            out[flat, 2] = c
            radial = np.where(flat, np.abs(pts[:, 2] - c), radial)
    return out


def obstacle_ghosts(o, pts: np.ndarray) -> np.ndarray:
    """Mirror images (n, dim) of an obstacle's particles through the nearest point of its surface (the ghost nodes
    of mDBC, English et al. 2022), for the shapes that are not boxes."""
    if o.shape == "cylinder":
        near = cylinder_closest(pts, o.min, o.max)
    elif o.shape == "polygon":
        near = polygon_closest(pts, o.vertices)
    elif o.shape == "stl":
        import trimesh

        mesh = obstacle_mesh(o)
        near = _in_chunks(lambda x: trimesh.proximity.closest_point(mesh, x)[0], pts, pts.shape)
    else:
        raise ValueError(f"obstacle shape {o.shape!r}: its ghosts come from the box's faces")
    return 2.0 * near - pts


def rotation(degrees) -> np.ndarray:
    """Rotation matrix of turns about x, then y, then z (degrees)."""
    out = np.eye(3)
    for axis, angle in enumerate(degrees):
        c, s = np.cos(np.radians(angle)), np.sin(np.radians(angle))
        i, j = [k for k in range(3) if k != axis]
        r = np.eye(3)
        r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
        out = r @ out
    return out


@lru_cache(maxsize=8)
def _stl(path: str, mtime: float, scale: float, rotate: tuple, translate: tuple):
    import trimesh

    try:
        mesh = trimesh.load_mesh(path, force="mesh")
    except Exception as exc:  # trimesh raises many kinds for a file it cannot read
        raise ShapeError(f"{path}: not a readable STL surface ({type(exc).__name__}: {exc})") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise ShapeError(f"{path}: holds no triangles")
    if not mesh.is_watertight:
        open_edges = int(np.sum(np.bincount(mesh.edges_unique_inverse, minlength=len(mesh.edges_unique)) == 1))
        raise ShapeError(f"{path}: the surface is not closed ({open_edges} edges belong to one triangle only); an "
                         "obstacle needs a closed surface to have an inside")
    if not mesh.is_winding_consistent:
        raise ShapeError(f"{path}: the triangles' windings disagree; the surface has no consistent inside")
    m = np.eye(4)
    m[:3, :3] = rotation(rotate) * scale
    m[:3, 3] = translate
    mesh = mesh.copy()
    mesh.apply_transform(m)
    if mesh.volume < 0:  # inward-facing normals: flip so that inside is positive depth
        mesh.invert()
    return mesh


def stl_mesh(path, scale: float = 1.0, rotate=None, translate=None):
    """The closed surface of an STL file, transformed (a trimesh.Trimesh); :class:`ShapeError` if unusable."""
    p = Path(path)
    if not p.is_file():
        raise ShapeError(f"{p}: no such STL file")
    return _stl(str(p.resolve()), p.stat().st_mtime, float(scale), tuple(rotate or (0.0, 0.0, 0.0)),
                tuple(translate or (0.0, 0.0, 0.0)))


def obstacle_mesh(o):
    """The surface of an ``shape = "stl"`` obstacle, with its scale, turns and displacement."""
    return stl_mesh(o.path, o.scale, o.rotate, o.translate)


def _in_chunks(query, pts: np.ndarray, shape, chunk: int = 4096) -> np.ndarray:
    """``query(points)`` of trimesh (a signed distance, a closest point) over ``pts`` in chunks of points, into an
    array of ``shape``: trimesh refuses a query whose candidate faces would take more than its memory limit
    (points far from every vertex of a large mesh, such as the axis of a tube, have thousands each), so a refused
    chunk is split."""
    out = np.empty(shape)
    start = 0
    while start < pts.shape[0]:
        stop = min(pts.shape[0], start + chunk)
        try:
            out[start:stop] = query(pts[start:stop])
        except MemoryError:
            if chunk == 1:
                raise
            chunk = max(1, chunk // 8)
            continue
        start = stop
    return out


def stl_depth(pts: np.ndarray, mesh) -> np.ndarray:
    """Signed depth of points (n, 3) below the closed surface ``mesh`` (negative outside), in chunks."""
    import trimesh

    return _in_chunks(lambda x: trimesh.proximity.signed_distance(mesh, x), pts, pts.shape[0])


def obstacle_bounds(o) -> tuple[list[float], list[float]]:
    """Bounding box of an obstacle (the schema's Obstacle): min / max, or those of its vertices or surface."""
    if o.shape == "polygon":
        v = np.asarray(o.vertices, dtype=float)
        return v.min(axis=0).tolist(), v.max(axis=0).tolist()
    if o.shape == "stl":
        b = obstacle_mesh(o).bounds
        return b[0].tolist(), b[1].tolist()
    return list(o.min), list(o.max)


def obstacle_depth(o, pts: np.ndarray) -> np.ndarray:
    """Signed depth of points (n, dim) in an obstacle."""
    if o.shape == "box":
        return box_depth(pts, o.min, o.max)
    if o.shape == "cylinder":
        return cylinder_depth(pts, o.min, o.max)
    if o.shape == "polygon":
        return polygon_depth(pts, o.vertices)
    return stl_depth(pts, obstacle_mesh(o))


def obstacle_shell(o, dx: float, layers: int) -> np.ndarray:
    """Boundary particles of an obstacle: lattice points of its bounding box within ``layers`` spacings below its
    surface."""
    lo, hi = obstacle_bounds(o)
    pts = grid_points(*[axis_points(a, b, dx, False) for a, b in zip(lo, hi)])
    depth = obstacle_depth(o, pts)
    return pts[(depth >= 0.0) & (depth < layers * dx)]


def outside_obstacles(points: np.ndarray, obstacles, dx: float, gap: float = 0.5) -> np.ndarray:
    """Which fluid points (n, dim) lie outside the obstacles: strictly outside a box (its faces lie on the
    lattice), at least ``gap`` dx outside any other shape."""
    keep = np.ones(points.shape[0], dtype=bool)
    tol = 1e-9 * dx
    for o in obstacles:
        lo, hi = np.asarray(o.min, float), np.asarray(o.max, float)
        near = np.all((points > lo - dx) & (points < hi + dx), axis=1)
        if not near.any():
            continue
        if o.shape == "box":
            inside = np.all((points[near] > lo + tol) & (points[near] < hi - tol), axis=1)
        else:
            inside = obstacle_depth(o, points[near]) > -gap * dx
        idx = np.nonzero(near)[0]
        keep[idx[inside]] = False
    return keep


__all__ = ["ShapeError", "obstacle_bounds", "obstacle_depth", "obstacle_shell", "obstacle_ghosts", "outside_obstacles",
           "stl_mesh"]
