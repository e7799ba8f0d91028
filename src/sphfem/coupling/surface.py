"""Boundary particles of an FEM body: seeded inside the solid along its surface, attached to elements.

Particles sit on a lattice of spacing ~dx aligned with the body's bounding box (the same lattice a rigid box
obstacle gets, :func:`sphfem.geometry.shapes.obstacle_shell`), kept where they lie inside the reference mesh and
within ``layers`` spacings of its boundary. Each is attached to the element containing it by its reference
coordinates xi; its position is then sum_a N_a(xi) x_a and its velocity sum_a N_a(xi) v_a for the current
nodal positions x_a and velocities v_a (Ren & Shu 2020; Chrono::FSI does the same for its FEA meshes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ..fem.mesh import Mesh, boundary_facets
from ..geometry.lattice import axis_points, grid_points


@dataclass(slots=True)
class Attachment:
    """Boundary particles of one body.

    points (nb, dim) m -- reference positions
    nodes  (nb, nodes_per_element) int64 -- the element's nodes
    weights (nb, nodes_per_element) -- shape functions N_a(xi); each row sums to 1
    anchor_nodes, anchor_weights (nb, nodes_per_element) -- the same for each particle's nearest point on the
        body's surface (faces lying on a tank wall left out): its mirror image through that point is its ghost
        node for modified dynamic boundary conditions (:mod:`sphfem.sph.boundary`)
    """

    points: np.ndarray
    nodes: np.ndarray
    weights: np.ndarray
    anchor_nodes: np.ndarray
    anchor_weights: np.ndarray


def locate(mesh: Mesh, points: np.ndarray, tol: float = 1e-10) -> tuple[np.ndarray, np.ndarray]:
    """Element containing each point (-1 outside) and its reference coordinates (corner simplex barycentrics)."""
    el = mesh.element
    corners = mesh.points[mesh.cells[:, : el.corners]]
    centroids = corners.mean(axis=1)
    k = min(24, len(mesh.cells))
    _, cand = cKDTree(centroids).query(points, k=k)
    cand = np.atleast_2d(cand).reshape(len(points), -1)
    elem = -np.ones(len(points), dtype=np.int64)
    xi = np.zeros((len(points), mesh.dim))
    T = np.transpose(corners[:, 1:] - corners[:, :1], (0, 2, 1))
    Tinv = np.linalg.inv(T)
    for j in range(cand.shape[1]):
        todo = elem < 0
        if not todo.any():
            break
        e = cand[todo, j]
        x = np.einsum("nij,nj->ni", Tinv[e], points[todo] - corners[e, 0])
        inside = np.all(x >= -tol, axis=1) & (x.sum(axis=1) <= 1 + tol)
        idx = np.nonzero(todo)[0][inside]
        elem[idx] = e[inside]
        xi[idx] = x[inside]
    return elem, xi


def inside_mesh(mesh: Mesh, points: np.ndarray) -> np.ndarray:
    """Which points (n, dim) lie inside the mesh (in one of its elements); those outside its bounding box are
    not searched."""
    inside = np.all((points >= mesh.points.min(axis=0)) & (points <= mesh.points.max(axis=0)), axis=1)
    if inside.any():
        inside[inside] = locate(mesh, points[inside])[0] >= 0
    return inside


def surface_samples(mesh: Mesh, spacing: float) -> np.ndarray:
    """Dense points (n, dim) on the mesh boundary, at most ``spacing`` / 8 apart along each facet edge."""
    facets = boundary_facets(mesh)[:, : mesh.dim]
    c = mesh.points[facets]
    n = max(2, int(np.ceil(np.max(np.linalg.norm(c[:, 1] - c[:, 0], axis=1)) / (spacing / 8))) + 1)
    s = np.linspace(0, 1, n)
    if mesh.dim == 2:
        samples = c[:, None, 0] + s[None, :, None] * (c[:, None, 1] - c[:, None, 0])
    else:
        a, b = np.meshgrid(s, s, indexing="ij")
        keep = a + b <= 1
        a, b = a[keep], b[keep]
        samples = c[:, None, 0] + a[None, :, None] * (c[:, None, 1] - c[:, None, 0]) + b[None, :, None] * (c[:, None, 2] - c[:, None, 0])
    return samples.reshape(-1, mesh.dim)


def surface_distance(mesh: Mesh, points: np.ndarray, spacing: float) -> np.ndarray:
    """Distance from each point to the mesh boundary, to within ``spacing`` / 8 (dense boundary samples)."""
    d, _ = cKDTree(surface_samples(mesh, spacing)).query(points)
    return d


def surface_anchors(mesh: Mesh, points: np.ndarray, spacing: float, tank_size=None) -> tuple[np.ndarray, np.ndarray]:
    """The nearest point on the body's surface to each point (within ``spacing`` / 8), as (nodes, weights) of the
    element holding it; surface points on a face of the tank [0, tank_size] are left out (a body standing on the
    floor has no fluid beyond its base)."""
    samples = surface_samples(mesh, spacing)
    if tank_size is not None:
        tol = 1e-6 * spacing
        size = np.asarray(tank_size, float)
        on_tank = np.any((np.abs(samples) < tol) | (np.abs(samples - size) < tol), axis=1)
        if not on_tank.all():
            samples = samples[~on_tank]
    _, k = cKDTree(samples).query(points)
    near = samples[k]
    elem, xi = locate(mesh, near, tol=1e-8)
    if np.any(elem < 0):  # round-off on the surface: the nearest element
        elem[elem < 0], xi[elem < 0] = locate(mesh, near[elem < 0], tol=1e-5)
    weights = np.stack([mesh.element.shape(x) for x in xi]) if len(xi) else np.zeros((0, mesh.element.nodes))
    return mesh.cells[elem], weights


def seed(mesh: Mesh, dx: float, layers: int, tank_size=None) -> Attachment:
    lo = mesh.points.min(axis=0)
    hi = mesh.points.max(axis=0)
    pts = grid_points(*[axis_points(a, b, dx, False) for a, b in zip(lo, hi)])
    elem, xi = locate(mesh, pts)
    pts, elem, xi = pts[elem >= 0], elem[elem >= 0], xi[elem >= 0]
    depth = surface_distance(mesh, pts, dx)
    near = depth < layers * dx
    pts, elem, xi = pts[near], elem[near], xi[near]
    weights = np.stack([mesh.element.shape(x) for x in xi]) if len(xi) else np.zeros((0, mesh.element.nodes))
    anchor_nodes, anchor_weights = surface_anchors(mesh, pts, dx, tank_size)
    return Attachment(pts, mesh.cells[elem], weights, anchor_nodes, anchor_weights)
