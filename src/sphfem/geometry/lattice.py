"""Particle lattices: fluid boxes and tank walls in layers of dynamic boundary particles (obstacles:
:mod:`sphfem.geometry.shapes`).

All functions return positions with ``dim`` columns (m). Fluid sits on the lattice (i + 1/2) dx from the
box's lower corner; wall layer k lies (k + 1/2) dx outside the wall face, so the first fluid and first wall
particles are dx apart and the wall face is half-way between them (as in DualSPHysics). With ``stagger``,
odd layers are shifted by half a spacing along the face (Crespo, Gómez-Gesteira & Dalrymple 2007).

A 3-D tank may instead be filled on a body-centred cubic lattice (``lattice = "bcc"``, the 3-D default without a
terrain): cubes of edge about 2^(1/3) dx, a whole number per axis of the tank (:func:`tank_edges`), a particle at
each corner and one at the centre, so that each particle holds half a cube, about dx^3; the tank's walls are
the same lattice continued through its faces (:func:`bcc_walls`). Under pressure the simple cubic lattice is not
a stable state of the SPH pressure force, the body-centred one is (at the default h/dx = sqrt 3; docs/method.md).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def axis_points(a: float, b: float, dx: float, shifted: bool) -> np.ndarray:
    """Points along [a, b] at a spacing close to dx: cell centres, or (shifted) cell edges with both ends."""
    n = max(1, int(round((b - a) / dx)))
    s = (b - a) / n
    if shifted:
        return a + s * np.arange(n + 1)
    return a + s * (np.arange(n) + 0.5)


def grid_points(*axes: np.ndarray) -> np.ndarray:
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1)


def box_cells(lo, hi, dx: float) -> np.ndarray:
    """Cells of spacing dx per axis of the box [lo, hi] that :func:`fluid_box` fills: (hi - lo) / dx rounded to
    the nearest integer, at least 1; the lattice's box is [lo, lo + cells dx]."""
    return np.maximum(1, np.round((np.asarray(hi, float) - np.asarray(lo, float)) / dx)).astype(np.int64)


BCC_EDGE = 2.0 ** (1.0 / 3.0)  # the body-centred cube's edge / dx: two particles per cube hold dx^3 each


def tank_edges(size, dx: float, top: float | None = None) -> np.ndarray:
    """Edges (dim,) of the body-centred cubes of a tank [0, size]: a whole number of cubes per axis, each edge the
    nearest to BCC_EDGE dx; vertically, a whole number up to ``top`` where given (an open tank: the fluid's
    surface, so that the fluid ends a quarter of an edge below it). The tank's fluid and walls share this lattice."""
    span = np.asarray(size, float).copy()
    if top is not None:
        span[-1] = top
    return span / np.maximum(1, np.round(span / (BCC_EDGE * dx)))


def bcc_points(lo, hi, edge) -> np.ndarray:
    """Points of the body-centred lattice of cube edges ``edge`` (dim,) whose corners lie at edge (i + 1/4) and
    centres at edge (i + 3/4) from the origin, with lo <= x < hi per axis."""
    parts = []
    for f in (0.25, 0.75):
        axes = [e * (np.arange(np.ceil(a / e - f - 1e-9), np.ceil(b / e - f - 1e-9)) + f) for a, b, e in zip(lo, hi, edge)]
        parts.append(grid_points(*axes))
    return np.concatenate(parts)


def fluid_box(lo, hi, dx: float, edges=None) -> np.ndarray:
    """Lattice filling [lo, hi] (the box of :func:`box_cells`: the count of dx per axis rounded to the nearest
    integer): simple cubic of spacing dx from the box's corner, or, given the tank's cube ``edges``
    (:func:`tank_edges`), the tank's body-centred lattice inside the box (:func:`bcc_points`)."""
    if edges is None:
        return grid_points(*[a + dx * (np.arange(n) + 0.5) for a, n in zip(lo, box_cells(lo, hi, dx))])
    return bcc_points(lo, np.asarray(lo, float) + box_cells(lo, hi, dx) * dx, edges)


def block_box(b, dx: float, size) -> tuple[np.ndarray, np.ndarray]:
    """The box [lo, hi] whose lattice (:func:`fluid_box`) a fluid block is cut from: a box block's own; for a
    shaped block (``shape`` 'polygon' or 'stl', its min / max its bounding box) the tank's lattice cells that
    cover it, so that its fluid stands on the lattice of the tank's walls, within the tank [0, ``size``] (a
    shape may reach into the walls: the tank cuts it)."""
    lo, hi = np.asarray(b.min, float), np.asarray(b.max, float)
    if b.shape == "box":
        return lo, hi
    return (np.maximum(dx * np.floor(lo / dx + 1e-9), 0.0),
            np.minimum(dx * np.ceil(hi / dx - 1e-9), np.asarray(size, float)))


def block_columns(block: np.ndarray, spread: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The vertical columns of a block's lattice points ``block`` (m, dim): their horizontal positions (c, dim - 1)
    and the highest point of the columns within ``spread`` of each along every axis (on the body-centred lattice
    the other sublattice's columns, whose tops lie a layer apart)."""
    cols, inverse = np.unique(np.round(block[:, :-1] / 1e-9), axis=0, return_inverse=True)
    inverse = inverse.ravel()
    top = np.full(len(cols), -np.inf)
    np.maximum.at(top, inverse, block[:, -1])
    centre = np.zeros((len(cols), block.shape[1] - 1))
    np.add.at(centre, inverse, block[:, :-1])
    centre /= np.bincount(inverse)[:, None]
    if spread > 0.0:
        near = cKDTree(centre).query_ball_point(centre, spread * (1.0 + 1e-9), p=np.inf)
        top = np.array([top[k].max() for k in near])
    return centre, top


def nearest_column(points: np.ndarray, centre: np.ndarray, reach: float) -> np.ndarray:
    """Index of the column (``centre``, from :func:`block_columns`) nearest each point horizontally, within
    ``reach`` along every axis (as a box's footprint margin); -1 where none is."""
    dist, k = cKDTree(centre).query(points[:, :-1], p=np.inf, distance_upper_bound=reach * (1.0 + 1e-9))
    return np.where(np.isfinite(dist), k, -1)


def column_pressure(points: np.ndarray, centre: np.ndarray, top: np.ndarray, rho: float, g: float, half: float,
                    reach: float) -> np.ndarray:
    """Pressure (Pa) at rest under a block of fluid of any shape, given by its columns (``centre``, ``top``:
    :func:`block_columns`): rho g (top + half - z), top that of the column nearest each point
    (:func:`nearest_column`; 0 beyond ``reach`` and above the top). Below the block it grows on into the walls."""
    p = np.zeros(points.shape[0])
    k = nearest_column(points, centre, reach) if len(points) else np.zeros(0, np.int64)
    near = k >= 0
    p[near] = rho * g * np.maximum(0.0, top[k[near]] + half - points[near, -1])
    return p


def particle_volume(dx: float, dim: int, edges=None) -> float:
    """Volume (m^dim) each particle of :func:`fluid_box` and :func:`tank_walls` holds: dx^dim on the cubic
    lattice, half a body-centred cube of ``edges``."""
    return dx**dim if edges is None else float(np.prod(edges)) / 2.0


def layer_half(dx: float, edges=None) -> float:
    """Half the spacing of :func:`fluid_box`'s layers along the vertical (m): how far its outer particles lie
    inside the box's faces, dx/2 on the cubic lattice, a quarter of the vertical edge of the cubes ``edges``."""
    return 0.5 * dx if edges is None else 0.25 * float(edges[-1])


def periodic_points(length: float, dx: float, shifted: bool) -> np.ndarray:
    """n = round(length/dx) points tiling [0, length) periodically (cell centres, or cell edges when shifted)."""
    n = max(1, int(round(length / dx)))
    s = length / n
    return s * (np.arange(n) + (0.0 if shifted else 0.5))


def tank_walls(size, dx: float, layers: int, stagger: bool, periodic=None, lid: bool = False,
               floor: bool = True, edges=None) -> tuple[np.ndarray, np.ndarray]:
    """Floor and side walls of the tank [0, size], ``layers`` deep outside the inner faces (without ``floor``, the
    side walls only: a terrain is the floor); given the cube ``edges`` (:func:`tank_edges`), the tank's
    body-centred lattice continued through its faces to the same depth (:func:`bcc_walls`).

    No walls are made normal to a ``periodic`` axis, and the floor spans exactly one period along it. With
    ``lid`` the top is closed by a wall like the floor. Returns the points and the face each belongs to
    (see :func:`tank_faces`).
    """
    dim = len(size)
    per = list(periodic) if periodic is not None else [False] * dim
    t = layers * dx
    height = size[-1]
    if edges is not None:
        return bcc_walls(size, np.asarray(edges, float), t, per, lid, floor)
    parts, faces = [], []

    def tangential(a, sh, pad):
        if per[a]:
            return periodic_points(size[a], dx, sh)
        return axis_points(-pad, size[a] + pad, dx, sh)

    for k in range(layers):
        sh = stagger and k % 2 == 1
        off = (k + 0.5) * dx
        # floor (and lid), under the side walls too
        tang = [tangential(a, sh, t) for a in range(dim - 1)]
        for z, face in ((-off, FLOOR), (height + off, LID_FACE)):
            if (face == LID_FACE and not lid) or (face == FLOOR and not floor):
                continue
            pts = grid_points(*tang, np.array([z]))
            parts.append(pts)
            faces.append(np.full(len(pts), face, dtype=np.int32))
        # walls normal to x (full extent in y), then walls normal to y (3-D, between the x walls)
        up = axis_points(0.0, height, dx, sh)
        for a in range(dim - 1):
            if per[a]:
                continue
            for side, x in enumerate((-off, size[a] + off)):
                axes = []
                for b in range(dim - 1):
                    if b == a:
                        axes.append(np.array([x]))
                    elif b < a and not per[b]:
                        axes.append(axis_points(0.0, size[b], dx, sh))
                    else:
                        axes.append(tangential(b, sh, t))
                pts = grid_points(*axes, up)
                parts.append(pts)
                faces.append(np.full(len(pts), 2 + 2 * a + side, dtype=np.int32))
    if not parts:  # periodic on every axis: no walls
        return np.zeros((0, dim)), np.zeros(0, np.int32)
    return np.concatenate(parts), np.concatenate(faces)


def bcc_walls(size, edges: np.ndarray, t: float, per, lid: bool, floor: bool) -> tuple[np.ndarray, np.ndarray]:
    """Walls on the tank's body-centred lattice (cube edges ``edges``, :func:`tank_edges`): its points outside the tank and within
    ``t`` of it, so that the fluid's first layers meet the walls' as the bulk's meet each other. The floor (and
    lid) runs under the side walls, the walls normal to x span the full width, as in :func:`tank_walls`."""
    dim = len(size)
    size = np.asarray(size, float)
    walled = ~np.asarray(per, bool)
    lo = np.where(walled, -t, 0.0)
    hi = np.where(walled, size + t, size)
    if not lid:
        hi[-1] = size[-1]
    if not floor:
        lo[-1] = 0.0
    pts = bcc_points(lo, hi, edges)
    inside = np.all((pts[:, walled] > 0.0) & (pts[:, walled] < size[walled]), axis=1)
    pts = pts[~inside]
    face = np.full(len(pts), -1, np.int32)
    for a in range(dim - 2, -1, -1):  # the first axis wins where walls meet
        face = np.where(pts[:, a] < 0.0, 2 + 2 * a, np.where(pts[:, a] > size[a], 3 + 2 * a, face))
    face = np.where(pts[:, -1] < 0.0, FLOOR, np.where(pts[:, -1] > size[-1], LID_FACE, face)).astype(np.int32)
    return pts, face


FLOOR = 0
LID_FACE = 1


def n_tank_faces(dim: int) -> int:
    """How many rows of :func:`tank_faces` a tank has; a particle's ``face`` at or above it names a plane of its own
    (the no-slip planes of obstacles and bodies, :class:`sphfem.sph.system.FluidSystem`)."""
    return 2 * dim


def tank_faces(size) -> np.ndarray:
    """Planes of the tank's inner faces, (n_faces, 4): unit normal n (into the fluid, 3 components) and offset c,
    the fluid side being n . x > c. Face 0 floor, 1 lid, then 2 + 2a and 3 + 2a the walls at x_a = 0 and x_a = L_a.
    """
    dim = len(size)
    out = np.zeros((n_tank_faces(dim), 4))
    out[FLOOR, dim - 1] = 1.0
    out[LID_FACE, dim - 1], out[LID_FACE, 3] = -1.0, -size[-1]
    for a in range(dim - 1):
        out[2 + 2 * a, a] = 1.0
        out[3 + 2 * a, a], out[3 + 2 * a, 3] = -1.0, -size[a]
    return out


def hydrostatic_pressure(points: np.ndarray, blocks, g: float, margin: float, gravity=None) -> np.ndarray:
    """Pressure (Pa) at rest under stacked fluid blocks ``(lo, hi, rho)`` or ``(lo, hi, rho, level)``: g times the
    weight per area of the fluid above each point (blocks whose footprint covers its horizontal position within
    ``margin``); below the lowest such block the pressure grows on with that block's density (the floor's wall
    particles). 0 where none covers. A block with a ``level`` (its surface at rest, a height against ``gravity``,
    the full vector) weighs rho |g| (level - height of the point), the point held at the block's bottom below it:
    on a slope the surface is level in the world, not in the case's frame."""
    z = points[:, -1]
    p = np.zeros(points.shape[0])
    lowest = np.full(points.shape[0], np.inf)
    rho_low = np.zeros(points.shape[0])
    for block in blocks:
        lo, hi, rho = block[:3]
        level = block[3] if len(block) > 3 else None
        over = np.ones(points.shape[0], dtype=bool)
        for a in range(points.shape[1] - 1):
            over &= (points[:, a] >= lo[a] - margin) & (points[:, a] <= hi[a] + margin)
        if level is None:
            p += np.where(over, rho * g * np.maximum(0.0, hi[-1] - np.maximum(z, lo[-1])), 0.0)
        else:
            g_vec = np.asarray(gravity, dtype=float)[: points.shape[1]]
            q = points.copy()
            q[:, -1] = np.maximum(z, lo[-1])
            p += np.where(over, rho * np.maximum(0.0, np.linalg.norm(g_vec) * level + q @ g_vec), 0.0)
        low = over & (lo[-1] < lowest)
        lowest = np.where(low, lo[-1], lowest)
        rho_low = np.where(low, rho, rho_low)
    below = np.isfinite(lowest) & (z < lowest)
    p[below] += rho_low[below] * g * (lowest[below] - z[below])
    return p


__all__ = ["BCC_EDGE", "bcc_points", "bcc_walls", "tank_edges", "box_cells", "fluid_box", "layer_half",
           "particle_volume", "tank_walls", "tank_faces", "hydrostatic_pressure", "block_box", "block_columns",
           "nearest_column", "column_pressure"]
