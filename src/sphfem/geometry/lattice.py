"""Particle lattices: fluid boxes, tank walls and obstacles in layers of dynamic boundary particles.

All functions return positions with ``dim`` columns (m). Fluid sits on the lattice (i + 1/2) dx from the
box's lower corner; wall layer k lies (k + 1/2) dx outside the wall face, so the first fluid and first wall
particles are dx apart and the wall face is half-way between them (as in DualSPHysics). With ``stagger``,
odd layers are shifted by half a spacing along the face (Crespo, Gómez-Gesteira & Dalrymple 2007).
"""

from __future__ import annotations

import numpy as np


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


def fluid_box(lo, hi, dx: float) -> np.ndarray:
    """Lattice of spacing dx filling [lo, hi] (count per axis rounded to the nearest integer)."""
    axes = []
    for a, b in zip(lo, hi):
        n = max(1, int(round((b - a) / dx)))
        axes.append(a + dx * (np.arange(n) + 0.5))
    return grid_points(*axes)


def tank_walls(size, dx: float, layers: int, stagger: bool) -> np.ndarray:
    """Floor and side walls of the open-top tank [0, size], ``layers`` deep outside the inner faces."""
    dim = len(size)
    t = layers * dx
    height = size[-1]
    parts = []
    for k in range(layers):
        sh = stagger and k % 2 == 1
        off = (k + 0.5) * dx
        # floor, under the side walls too
        tang = [axis_points(-t, size[a] + t, dx, sh) for a in range(dim - 1)]
        parts.append(grid_points(*tang, np.array([-off])))
        # walls normal to x (full extent in y), then walls normal to y (3-D, between the x walls)
        up = axis_points(0.0, height, dx, sh)
        for a in range(dim - 1):
            for x in (-off, size[a] + off):
                axes = []
                for b in range(dim - 1):
                    if b == a:
                        axes.append(np.array([x]))
                    elif b < a:
                        axes.append(axis_points(0.0, size[b], dx, sh))
                    else:
                        axes.append(axis_points(-t, size[b] + t, dx, sh))
                parts.append(grid_points(*axes, up))
    return np.concatenate(parts)


def box_shell(lo, hi, dx: float, layers: int) -> np.ndarray:
    """Boundary particles filling a box to ``layers`` spacings below its surface (solid if thinner)."""
    axes = [axis_points(a, b, dx, False) for a, b in zip(lo, hi)]
    pts = grid_points(*axes)
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    depth = np.min(np.minimum(pts - lo, hi - pts), axis=1)
    return pts[depth < layers * dx]


def remove_inside(points: np.ndarray, boxes, tol: float) -> np.ndarray:
    """Drop points inside any of the (lo, hi) boxes."""
    keep = np.ones(points.shape[0], dtype=bool)
    for lo, hi in boxes:
        inside = np.all((points > np.asarray(lo) + tol) & (points < np.asarray(hi) - tol), axis=1)
        keep &= ~inside
    return points[keep]


def surface_height(points: np.ndarray, blocks, margin: float) -> np.ndarray:
    """Top of the highest fluid block above each point's horizontal position (within ``margin``); -inf if none."""
    top = np.full(points.shape[0], -np.inf)
    for lo, hi in blocks:
        over = np.ones(points.shape[0], dtype=bool)
        for a in range(points.shape[1] - 1):
            over &= (points[:, a] >= lo[a] - margin) & (points[:, a] <= hi[a] + margin)
        top = np.where(over, np.maximum(top, hi[-1]), top)
    return top


__all__ = ["fluid_box", "tank_walls", "box_shell", "remove_inside", "surface_height"]
