"""The shape of a rigid body in its own frame: signed depth, mass properties, boundary particles, surface.

A body's frame has its origin at the centre of mass and the case's axes at the start, before the body's initial
``rotate``: a point's world position is ``x = c + R(q) x_local``. Shapes are those of the obstacles
(:mod:`sphfem.geometry.shapes`) and the sphere (the disc in 2-D), all built at the start position.

Mass properties of the uniform shapes are the textbook ones (box, cylinder, sphere), the polygon's from the
shoelace sums (Bourke 1988) and an STL solid's from trimesh (Mirtich 1996, divergence theorem).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from ..geometry.lattice import axis_points, grid_points
from ..geometry.shapes import obstacle_depth, rotation, stl_mesh
from .contact import depth_and_normal


@dataclass(slots=True)
class BodyShape:
    """One body's geometry in its frame (m); ``inertia`` per unit density about the centre (3, 3), m^5 (2-D m^4)."""

    dim: int
    kind: str
    spec: object  # the obstacle-like description at the start position (shape, min, max, vertices, path, ...)
    centre: np.ndarray  # (dim,) centre of mass at the start, world
    volume: float  # m^3 (2-D: m^2)
    inertia: np.ndarray  # (3, 3)
    radius: float  # largest distance of the shape's points from the centre (bounding sphere)

    def depth(self, local: np.ndarray) -> np.ndarray:
        """Signed depth (positive inside) of points given in the body's frame (n, dim)."""
        pts = local[:, : self.dim] + self.centre
        if self.kind == "sphere":
            return self.radius - np.linalg.norm(local[:, : self.dim], axis=1)
        return obstacle_depth(self.spec, pts)

    def depth_normal(self, local: np.ndarray, eps: float) -> tuple[np.ndarray, np.ndarray]:
        """Signed depth and outward unit normals (n, 3) of points in the body's frame (n, dim)
        (:func:`sphfem.rigid.contact.depth_and_normal`, difference step ``eps``)."""
        loc = np.zeros((local.shape[0], 3))
        loc[:, : self.dim] = local[:, : self.dim]
        return depth_and_normal(lambda p: self.depth(p[:, : self.dim]), loc, self.dim, eps)


def as_obstacle(b) -> SimpleNamespace:
    """The body as an obstacle description (the shapes' depth functions read these keys)."""
    return SimpleNamespace(shape=b.shape, min=b.min, max=b.max, vertices=b.vertices, path=b.path, scale=b.scale,
                           rotate=None, translate=b.translate)


def _box_inertia(ext: np.ndarray, dim: int) -> tuple[float, np.ndarray]:
    e = np.ones(3)
    e[:dim] = ext
    vol = float(np.prod(ext))
    a, b, c = e**2
    inertia = vol / 12.0 * np.diag([b + c, a + c, a + b])
    if dim == 2:
        inertia = np.diag([0.0, 0.0, vol * (a + b) / 12.0])
    return vol, inertia


def _polygon(vertices) -> tuple[float, np.ndarray, float]:
    """Area, centroid and polar moment of area about the centroid of a simple polygon (either orientation)."""
    v = np.asarray(vertices, dtype=float)
    x, y = v[:, 0], v[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = 0.5 * cross.sum()
    cx = ((x + xn) * cross).sum() / (6.0 * area)
    cy = ((y + yn) * cross).sum() / (6.0 * area)
    jz = ((x * x + x * xn + xn * xn + y * y + y * yn + yn * yn) * cross).sum() / 12.0  # about the origin
    area_abs = abs(area)
    return area_abs, np.array([cx, cy]), abs(jz) - area_abs * (cx * cx + cy * cy)


def body_shape(b, dim: int) -> BodyShape:
    """The :class:`BodyShape` of a case's ``[[body]]`` (``min`` / ``max`` filled in for every shape)."""
    spec = as_obstacle(b)
    lo, hi = np.asarray(b.min, float), np.asarray(b.max, float)
    ext = hi - lo
    mid = 0.5 * (lo + hi)
    if b.shape == "box":
        vol, inertia = _box_inertia(ext, dim)
        centroid = mid
    elif b.shape in ("cylinder", "sphere") and (dim == 2 or b.shape == "sphere"):
        r = 0.5 * ext[0]
        vol = math.pi * r * r if dim == 2 else 4.0 / 3.0 * math.pi * r**3
        inertia = (np.diag([0.0, 0.0, 0.5 * vol * r * r]) if dim == 2 else 0.4 * vol * r * r * np.eye(3))
        centroid = mid
    elif b.shape == "cylinder":  # 3-D, vertical axis
        r, height = 0.5 * ext[0], ext[2]
        vol = math.pi * r * r * height
        side = vol * (3.0 * r * r + height * height) / 12.0
        inertia = np.diag([side, side, 0.5 * vol * r * r])
        centroid = mid
    elif b.shape == "polygon":
        vol, centroid, jz = _polygon(b.vertices)
        inertia = np.diag([0.0, 0.0, jz])
    else:
        mesh = stl_mesh(b.path, b.scale, None, b.translate)
        vol = float(mesh.volume)
        centroid = np.asarray(mesh.center_mass, dtype=float)
        inertia = np.asarray(mesh.moment_inertia, dtype=float)  # unit density, about the centre of mass
    centre = np.asarray(b.centre, float) if b.centre is not None else centroid
    d = np.zeros(3)
    d[:dim] = centre - centroid
    inertia = inertia + vol * (d @ d * np.eye(3) - np.outer(d, d))  # parallel axes: about the given centre
    if dim == 2:
        inertia = np.diag([0.0, 0.0, inertia[2, 2]])
    corners = grid_points(*[np.array([a, c]) for a, c in zip(lo, hi)])
    if b.shape == "sphere":
        radius = 0.5 * ext[0]
    else:
        radius = float(np.max(np.linalg.norm(corners - centre, axis=1)))
    return BodyShape(dim, "sphere" if b.shape == "sphere" else b.shape, spec, centre, vol, inertia, radius)


def shell_points(shape: BodyShape, lo, hi, dx: float, layers: int) -> tuple[np.ndarray, np.ndarray]:
    """Boundary particles in the body's frame: lattice points of its bounding box whose depth lies in
    [0, layers dx), and that depth (each particle's distance below the surface: its contact radius)."""
    pts = grid_points(*[axis_points(a, b, dx, False) for a, b in zip(lo, hi)]) - shape.centre
    depth = shape.depth(pts)
    keep = (depth >= 0.0) & (depth < layers * dx)
    return pts[keep], depth[keep]


def initial_rotation(b, dim: int) -> np.ndarray:
    """The body's orientation at the start (3, 3): ``rotate`` about x, y, z (2-D: its one angle about z)."""
    if b.rotate is None:
        return np.eye(3)
    return rotation([0.0, 0.0, b.rotate[0]] if dim == 2 else b.rotate)


def surface_mesh(shape: BodyShape, b) -> tuple[np.ndarray, np.ndarray, str]:
    """The body's outline for ParaView, in its frame: (points (n, dim), cells, meshio cell type): a closed line
    in 2-D, triangles in 3-D."""
    dim = shape.dim
    lo, hi = np.asarray(b.min, float), np.asarray(b.max, float)
    if dim == 2:
        if b.shape == "box":
            pts = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
        elif b.shape == "polygon":
            pts = np.asarray(b.vertices, dtype=float)
        else:
            a = np.linspace(0.0, 2.0 * math.pi, 48, endpoint=False)
            r = 0.5 * (hi[0] - lo[0])
            pts = 0.5 * (lo + hi) + r * np.column_stack([np.cos(a), np.sin(a)])
        n = len(pts)
        cells = np.column_stack([np.arange(n), (np.arange(n) + 1) % n]).astype(np.int64)
        return pts - shape.centre, cells, "line"
    import trimesh

    mid = 0.5 * (lo + hi)
    if b.shape == "box":
        mesh = trimesh.creation.box(extents=hi - lo)
        mesh.apply_translation(mid)
    elif b.shape == "sphere":
        mesh = trimesh.creation.icosphere(subdivisions=2, radius=0.5 * (hi[0] - lo[0]))
        mesh.apply_translation(mid)
    elif b.shape == "cylinder":
        mesh = trimesh.creation.cylinder(radius=0.5 * (hi[0] - lo[0]), height=hi[2] - lo[2], sections=32)
        mesh.apply_translation(mid)
    else:
        mesh = stl_mesh(b.path, b.scale, None, b.translate)
    return np.asarray(mesh.vertices) - shape.centre, np.asarray(mesh.faces, dtype=np.int64), "triangle"
