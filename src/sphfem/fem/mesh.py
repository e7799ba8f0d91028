"""Meshes for deformable obstacles: generation, import, quadratic elements, quality checks.

2-D: structured rectangles, and Delaunay triangulations of polygons (scipy.spatial.Delaunay on boundary points at
the target size plus an interior hexagonal lattice; scipy is already a dependency and needs no binary mesher).
3-D: mapped box meshes (each hexahedral cell split into 6 tetrahedra around one diagonal, Kuhn's subdivision,
conforming across cells) -- the "mapping method" of Ren & Shu (2020) -- and any triangle / tetrahedron mesh
meshio reads (gmsh .msh, .vtu, ...). Quadratic elements (T6, T10) get edge midpoints added to linear meshes.
Every mesh is checked (:func:`check_mesh`): inverted, degenerate and disconnected elements, unused nodes,
and the minimum angle (2-D) / radius ratio (3-D).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import permutations
from pathlib import Path

import numpy as np

from .elements import ELEMENTS, TET10_EDGES, TRI6_EDGES, Element


class MeshError(ValueError):
    """A bad mesh; the message is one line."""


@dataclass(slots=True)
class Mesh:
    """points (n, dim) float64 m, reference configuration; cells (ne, nodes) int64; element (see elements.py)."""

    points: np.ndarray
    cells: np.ndarray
    element: Element

    @property
    def dim(self) -> int:
        return self.element.dim


# -- generation ------------------------------------------------------------------------------------------------
def rectangle(lo, hi, divisions, element: str = "t3") -> Mesh:
    """Structured triangles on [lo, hi] with divisions = [nx, ny] cells, each split along alternating diagonals."""
    nx, ny = divisions
    xs = np.linspace(lo[0], hi[0], nx + 1)
    ys = np.linspace(lo[1], hi[1], ny + 1)
    pts = np.array([[x, y] for y in ys for x in xs])
    tris = []
    for j in range(ny):
        for i in range(nx):
            a = j * (nx + 1) + i
            b, c, d = a + 1, a + nx + 2, a + nx + 1
            if (i + j) % 2 == 0:
                tris += [(a, b, c), (a, c, d)]
            else:
                tris += [(a, b, d), (b, c, d)]
    mesh = Mesh(pts, np.array(tris, dtype=np.int64), ELEMENTS["t3"])
    return to_element(mesh, element)


def box(lo, hi, divisions, element: str = "t4") -> Mesh:
    """Mapped tetrahedral mesh of the box [lo, hi] with divisions = [nx, ny, nz] hexahedral cells (6 tets each)."""
    nx, ny, nz = divisions
    axes = [np.linspace(lo[a], hi[a], n + 1) for a, n in enumerate(divisions)]
    X, Y, Z = np.meshgrid(*axes, indexing="ij")
    pts = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)

    def node(i, j, k):
        return (i * (ny + 1) + j) * (nz + 1) + k

    # Kuhn: the 6 monotone paths from corner (0,0,0) to (1,1,1); each tet has positive orientation
    paths = list(permutations(range(3)))
    tets = []
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                for perm in paths:
                    c = [0, 0, 0]
                    ids = [node(i, j, k)]
                    for axis in perm:
                        c[axis] += 1
                        ids.append(node(i + c[0], j + c[1], k + c[2]))
                    tets.append(ids)
    cells = np.array(tets, dtype=np.int64)
    mesh = Mesh(pts, cells, ELEMENTS["t4"])
    _orient(mesh)
    return to_element(mesh, element)


def _point_in_polygon(pts: np.ndarray, poly: np.ndarray) -> np.ndarray:
    x, y = pts[:, 0], pts[:, 1]
    inside = np.zeros(len(pts), dtype=bool)
    n = len(poly)
    for k in range(n):
        (x0, y0), (x1, y1) = poly[k], poly[(k + 1) % n]
        cross = ((y0 > y) != (y1 > y)) & (x < (x1 - x0) * (y - y0) / np.where(y1 != y0, y1 - y0, 1.0) + x0)
        inside ^= cross
    return inside


def polygon(vertices, size: float, element: str = "t3") -> Mesh:
    """Delaunay triangulation of a simple polygon (vertices counter-clockwise or not) at element size ``size``."""
    from scipy.spatial import Delaunay

    poly = np.asarray(vertices, dtype=float)
    bnd = []
    for k in range(len(poly)):
        a, b = poly[k], poly[(k + 1) % len(poly)]
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / size)))
        bnd.append(a + np.outer(np.arange(n) / n, b - a))
    bnd = np.concatenate(bnd)
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    dy = size * np.sqrt(3) / 2
    rows = []
    for j, y in enumerate(np.arange(lo[1], hi[1] + dy, dy)):
        xs = np.arange(lo[0] + (0.5 * size if j % 2 else 0.0), hi[0] + size, size)
        rows.append(np.column_stack([xs, np.full_like(xs, y)]))
    inner = np.concatenate(rows)
    inner = inner[_point_in_polygon(inner, poly)]
    # keep interior points at least size/2 from the boundary points
    from scipy.spatial import cKDTree

    d, _ = cKDTree(bnd).query(inner)
    pts = np.concatenate([bnd, inner[d > 0.5 * size]])
    tri = Delaunay(pts).simplices
    centroids = pts[tri].mean(axis=1)
    tri = tri[_point_in_polygon(centroids, poly)]
    mesh = Mesh(pts, tri.astype(np.int64), ELEMENTS["t3"])
    _orient(mesh)
    return to_element(mesh, element)


def read(path: str | Path, element: str | None = None) -> Mesh:
    """Import a triangle / tetrahedron mesh with meshio (the highest-dimensional cell block is used)."""
    import contextlib
    import io

    import meshio

    from .elements import BY_MESHIO

    chatter = io.StringIO()
    try:
        with contextlib.redirect_stderr(chatter), contextlib.redirect_stdout(chatter):
            m = meshio.read(path)
    except (Exception, SystemExit) as exc:  # meshio raises many types, or exits, for unreadable files
        why = str(exc).strip().splitlines()[0] if str(exc).strip() and not isinstance(exc, SystemExit) else ""
        why = why or " ".join(chatter.getvalue().split())[:200] or type(exc).__name__
        raise MeshError(f"{path}: cannot read the mesh ({why})") from None
    blocks = [c for c in m.cells if c.type in BY_MESHIO]
    if not blocks:
        raise MeshError(f"{path}: no triangle or tetrahedron cells (found {[c.type for c in m.cells]})")
    dim = max(BY_MESHIO[c.type].dim for c in blocks)
    blocks = [c for c in blocks if BY_MESHIO[c.type].dim == dim]
    el = BY_MESHIO[blocks[0].type]
    cells = np.concatenate([c.data for c in blocks if c.type == el.meshio]).astype(np.int64)
    pts = np.asarray(m.points, dtype=float)[:, :dim]
    if dim == 2 and m.points.shape[1] == 3 and np.ptp(m.points[:, 2]) > 0:
        raise MeshError(f"{path}: a triangle mesh must lie in a plane z = const")
    mesh = Mesh(np.ascontiguousarray(pts), cells, el)
    vol = signed_measures(mesh)
    if np.all(vol < 0):  # a file written clockwise throughout: flip it; mixed signs mean a folded mesh
        _orient(mesh)
    return to_element(mesh, element or el.name)


# -- element conversion ----------------------------------------------------------------------------------------
def to_element(mesh: Mesh, name: str) -> Mesh:
    """Convert between the linear and quadratic element of the same shape (adding or dropping edge midpoints)."""
    target = ELEMENTS[name]
    if target.dim != mesh.dim:
        raise MeshError(f"element {name!r} is {target.dim}-D but the mesh is {mesh.dim}-D")
    if target.name == mesh.element.name:
        return mesh
    if target.order == 1:
        return _drop_unused(Mesh(mesh.points, mesh.cells[:, : target.nodes].copy(), target))
    edges = TRI6_EDGES if target.dim == 2 else TET10_EDGES
    corner = mesh.cells[:, : mesh.element.corners]
    pairs = np.sort(np.concatenate([corner[:, [a, b]] for a, b in edges]), axis=1)
    uniq, inverse = np.unique(pairs, axis=0, return_inverse=True)
    mid = 0.5 * (mesh.points[uniq[:, 0]] + mesh.points[uniq[:, 1]])
    n0 = len(mesh.points)
    ne = len(corner)
    midnodes = (n0 + inverse.reshape(len(edges), ne)).T
    return Mesh(np.concatenate([mesh.points, mid]), np.concatenate([corner, midnodes], axis=1), target)


def _drop_unused(mesh: Mesh) -> Mesh:
    used = np.unique(mesh.cells)
    remap = -np.ones(len(mesh.points), dtype=np.int64)
    remap[used] = np.arange(len(used))
    return Mesh(mesh.points[used], remap[mesh.cells], mesh.element)


# -- geometry and quality --------------------------------------------------------------------------------------
def signed_measures(mesh: Mesh) -> np.ndarray:
    """Signed area / volume of the corner simplex of each element."""
    c = mesh.points[mesh.cells[:, : mesh.element.corners]]
    e = c[:, 1:] - c[:, :1]
    if mesh.dim == 2:
        return 0.5 * (e[:, 0, 0] * e[:, 1, 1] - e[:, 0, 1] * e[:, 1, 0])
    return np.linalg.det(e) / 6.0


def _orient(mesh: Mesh) -> None:
    """Make every corner simplex positively oriented (generators and imports may list nodes either way)."""
    neg = signed_measures(mesh) < 0
    if neg.any():
        c = mesh.cells
        c[neg, 1], c[neg, 2] = c[neg, 2].copy(), c[neg, 1].copy()


def quality(mesh: Mesh) -> np.ndarray:
    """2-D: minimum angle of each triangle (degrees). 3-D: radius ratio 3 r_in / r_out (1 for a regular tet)."""
    c = mesh.points[mesh.cells[:, : mesh.element.corners]]
    if mesh.dim == 2:
        angles = []
        for k in range(3):
            u = c[:, (k + 1) % 3] - c[:, k]
            v = c[:, (k + 2) % 3] - c[:, k]
            cosang = np.einsum("ij,ij->i", u, v) / (np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1) + 1e-300)
            angles.append(np.degrees(np.arccos(np.clip(cosang, -1, 1))))
        return np.min(angles, axis=0)
    vol = np.abs(signed_measures(mesh))
    faces = [(1, 2, 3), (0, 2, 3), (0, 1, 3), (0, 1, 2)]
    area = sum(0.5 * np.linalg.norm(np.cross(c[:, b] - c[:, a], c[:, d] - c[:, a]), axis=1) for a, b, d in faces)
    r_in = 3 * vol / np.maximum(area, 1e-300)
    # circumradius from the 3x3 system 2 (p_k - p_0) . x = |p_k|^2 - |p_0|^2
    e = c[:, 1:] - c[:, :1]
    rhs = 0.5 * np.einsum("nij,nij->ni", e, e)
    centre = np.linalg.solve(e + 1e-300 * np.eye(3), rhs[..., None])[..., 0] if len(c) else np.zeros((0, 3))
    r_out = np.linalg.norm(centre, axis=1)
    return 3 * r_in / np.maximum(r_out, 1e-300)


def check_mesh(mesh: Mesh, name: str = "mesh", min_quality: float | None = None) -> None:
    """Raise :class:`MeshError` (one line) for an unusable mesh."""
    if len(mesh.cells) == 0:
        raise MeshError(f"{name}: no elements")
    if mesh.cells.min() < 0 or mesh.cells.max() >= len(mesh.points):
        raise MeshError(f"{name}: element node index out of range 0..{len(mesh.points) - 1}")
    if not np.all(np.isfinite(mesh.points)):
        raise MeshError(f"{name}: non-finite node coordinates")
    vol = signed_measures(mesh)
    scale = np.abs(vol).mean()
    measure = "area" if mesh.dim == 2 else "volume"
    bad = np.nonzero(np.abs(vol) <= 1e-10 * max(scale, 1e-300))[0]
    if bad.size:
        raise MeshError(f"{name}: element {bad[0]} is degenerate (zero {measure}); {bad.size} such elements")
    bad = np.nonzero(vol < 0)[0]
    if bad.size:
        raise MeshError(f"{name}: element {bad[0]} is inverted (negative {measure}); {bad.size} such elements")
    if mesh.element.order == 2:
        _check_quadratic_jacobians(mesh, name)
    unused = np.setdiff1d(np.arange(len(mesh.points)), mesh.cells)
    if unused.size:
        raise MeshError(f"{name}: {unused.size} nodes belong to no element (first: node {unused[0]})")
    parts = _components(mesh)
    if parts > 1:
        raise MeshError(f"{name}: the mesh has {parts} disconnected parts; an obstacle must be one body")
    q = quality(mesh)
    limit = min_quality if min_quality is not None else (5.0 if mesh.dim == 2 else 0.02)
    if q.min() < limit:
        what = "minimum angle" if mesh.dim == 2 else "radius ratio"
        raise MeshError(f"{name}: element {int(np.argmin(q))} has {what} {q.min():.3g} below {limit:g}; remesh it")


def _check_quadratic_jacobians(mesh: Mesh, name: str) -> None:
    el = mesh.element
    x = mesh.points[mesh.cells]
    for xi in list(el.points) + [np.full(el.dim, 1.0 / (el.dim + 1))]:
        dn = el.dshape(xi)
        jac = np.einsum("eai,aj->eij", x, dn)
        det = np.linalg.det(jac)
        if np.any(det <= 0):
            raise MeshError(f"{name}: element {int(np.argmin(det))} is inverted (curved edges fold the element)")


def _components(mesh: Mesh) -> int:
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    c = mesh.cells
    rows = np.repeat(c[:, 0], c.shape[1])
    cols = c.ravel()
    n = len(mesh.points)
    g = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    return int(connected_components(g, directed=False)[0])


def boundary_facets(mesh: Mesh) -> np.ndarray:
    """Boundary edges (2-D) or faces (3-D) of the mesh, as node lists (corners first, then midpoints)."""
    el = mesh.element
    if el.dim == 2:
        local = [(0, 1), (1, 2), (2, 0)]
        mids = [(3,), (4,), (5,)] if el.order == 2 else [(), (), ()]
    else:
        local = [(1, 2, 3), (0, 3, 2), (0, 1, 3), (0, 2, 1)]
        # mid-edge nodes of each face: edges (0-1)4, (1-2)5, (2-0)6, (0-3)7, (1-3)8, (2-3)9
        mids = [(5, 9, 8), (7, 9, 6), (4, 8, 7), (6, 5, 4)] if el.order == 2 else [(), (), (), ()]
    facets = np.concatenate([mesh.cells[:, list(f) + list(m)] for f, m in zip(local, mids)])
    key = np.sort(facets[:, : len(local[0])], axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return facets[counts[inverse.ravel()] == 1]
