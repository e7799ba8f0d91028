"""Cell-linked-list neighbour search (Monaghan & Lattanzio 1985; "linked list search" in Ren & Shu 2020).

The domain box is cut into cubic cells of edge 2h (the kernel support). Particles are sorted by cell
(a counting sort, O(N)), so that the particles of one cell are contiguous and the cells of one row along x
are contiguous too: a particle's neighbours are then 3 (2-D) or 9 (3-D) contiguous index ranges, which the
pair loops in :mod:`sphfem.sph.terms` walk without storing a neighbour list (no capacity to overflow, and
no memory per pair).

Positions are always stored with 3 components; 2-D runs have z = 0 and one cell layer in z.
The grid covers the whole domain; particles outside it are removed before binning
(:mod:`sphfem.simulation`), and cell coordinates are clamped as a last guard.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np


@dataclass(slots=True)
class Grid:
    """Uniform cell grid.

    lo : (3,) float64, m -- lower corner of the domain
    cell : float, m -- cell edge (>= kernel support 2h)
    dims : (3,) int64 -- cells per axis (dims[2] == 1 in 2-D)
    """

    lo: np.ndarray
    cell: float
    dims: np.ndarray

    @classmethod
    def covering(cls, lo, hi, support: float, dim: int) -> "Grid":
        lo3 = np.zeros(3)
        hi3 = np.zeros(3)
        lo3[:dim] = lo
        hi3[:dim] = hi
        dims = np.ones(3, dtype=np.int64)
        dims[:dim] = np.maximum(1, np.floor((hi3[:dim] - lo3[:dim]) / support)).astype(np.int64)
        return cls(lo3, float(support), dims)

    @property
    def n_cells(self) -> int:
        return int(np.prod(self.dims))


@nb.njit(cache=True, inline="always")
def cell_coord(x: float, lo: float, inv_cell: float, n: int) -> int:
    c = int((x - lo) * inv_cell)
    if c < 0:
        return 0
    if c >= n:
        return n - 1
    return c


@nb.njit(cache=True, parallel=True)
def cell_ids(pos, lo, inv_cell, dims, out):
    """Linear cell index of every particle, x fastest."""
    for i in nb.prange(pos.shape[0]):
        cx = cell_coord(pos[i, 0], lo[0], inv_cell, dims[0])
        cy = cell_coord(pos[i, 1], lo[1], inv_cell, dims[1])
        cz = cell_coord(pos[i, 2], lo[2], inv_cell, dims[2])
        out[i] = cx + dims[0] * (cy + dims[1] * cz)


@nb.njit(cache=True)
def counting_sort(cells, n_cells, order, offsets):
    """Stable counting sort: ``order`` lists particles cell by cell; cell c holds order[offsets[c]:offsets[c+1]]."""
    offsets[:] = 0
    for i in range(cells.shape[0]):
        offsets[cells[i] + 1] += 1
    for c in range(n_cells):
        offsets[c + 1] += offsets[c]
    fill = offsets[:-1].copy()
    for i in range(cells.shape[0]):
        c = cells[i]
        order[fill[c]] = i
        fill[c] += 1


class CellList:
    """Sorts particles by cell and keeps the CSR offsets of the sorted order (capacity: the fixed grid)."""

    def __init__(self, grid: Grid):
        self.grid = grid
        self.offsets = np.zeros(grid.n_cells + 1, dtype=np.int64)
        self._cells = np.zeros(0, dtype=np.int64)
        self._order = np.zeros(0, dtype=np.int64)

    def sort(self, pos: np.ndarray) -> np.ndarray:
        """Bin ``pos`` (N, 3); return the permutation that sorts particles by cell. Offsets refer to the sorted order."""
        n = pos.shape[0]
        if self._cells.shape[0] != n:
            self._cells = np.empty(n, dtype=np.int64)
            self._order = np.empty(n, dtype=np.int64)
        g = self.grid
        cell_ids(pos, g.lo, 1.0 / g.cell, g.dims, self._cells)
        counting_sort(self._cells, g.n_cells, self._order, self.offsets)
        return self._order

    @property
    def nbytes(self) -> int:
        return self.offsets.nbytes + self._cells.nbytes + self._order.nbytes


@nb.njit(cache=True, parallel=True)
def walk_pairs(pos, fluid, offsets, lo, inv_cell, dims, radius, start, out, counts):
    """Neighbours j != i within ``radius`` of each (cell-sorted) particle i, boundary-boundary pairs skipped
    (``fluid`` 0 for boundary particles), as the pair pass sees them.

    With ``start`` empty, only count them into ``counts``; else write them to ``out[start[i]:start[i+1]]``.
    """
    r2max = radius * radius
    fill = start.shape[0] > 0
    for i in nb.prange(pos.shape[0]):
        cx = cell_coord(pos[i, 0], lo[0], inv_cell, dims[0])
        cy = cell_coord(pos[i, 1], lo[1], inv_cell, dims[1])
        cz = cell_coord(pos[i, 2], lo[2], inv_cell, dims[2])
        x0, x1 = max(cx - 1, 0), min(cx + 1, dims[0] - 1)
        k = start[i] if fill else 0
        for z in range(max(cz - 1, 0), min(cz + 1, dims[2] - 1) + 1):
            for y in range(max(cy - 1, 0), min(cy + 1, dims[1] - 1) + 1):
                row = dims[0] * (y + dims[1] * z)
                for j in range(offsets[x0 + row], offsets[x1 + row + 1]):
                    if j == i or (fluid[i] == 0 and fluid[j] == 0):
                        continue
                    d0 = pos[i, 0] - pos[j, 0]
                    d1 = pos[i, 1] - pos[j, 1]
                    d2 = pos[i, 2] - pos[j, 2]
                    if d0 * d0 + d1 * d1 + d2 * d2 < r2max:
                        if fill:
                            out[k] = j
                        k += 1
        if not fill:
            counts[i] = k


def neighbour_lists(pos: np.ndarray, radius: float, grid: Grid) -> tuple[np.ndarray, np.ndarray]:
    """Explicit CSR neighbour lists (original particle order) of all j != i with |x_i - x_j| < radius.

    For tests, probes and diagnostics; the solver's pair loops do not store pairs.
    Returns ``(start, index)``: the neighbours of i are ``index[start[i]:start[i+1]]``, sorted.
    """
    if radius > grid.cell * (1 + 1e-12):
        raise ValueError(f"radius {radius} exceeds the cell size {grid.cell}")
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    cl = CellList(grid)
    order = cl.sort(pos)
    sp = pos[order]
    every = np.ones(pos.shape[0], dtype=np.uint8)  # all particles count as fluid: no pair is skipped
    args = (sp, every, cl.offsets, grid.lo, 1.0 / grid.cell, grid.dims, radius)
    counts = np.zeros(pos.shape[0], dtype=np.int64)
    walk_pairs(*args, np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), counts)
    start = np.zeros(pos.shape[0] + 1, dtype=np.int64)
    np.cumsum(counts, out=start[1:])
    out = np.empty(start[-1], dtype=np.int64)
    walk_pairs(*args, start, out, counts)
    # back to original indices
    inv_counts = np.empty_like(counts)
    inv_counts[order] = counts
    ostart = np.zeros_like(start)
    np.cumsum(inv_counts, out=ostart[1:])
    index = np.empty_like(out)
    for k_sorted, i in enumerate(order):
        seg = order[out[start[k_sorted]:start[k_sorted + 1]]]
        index[ostart[i]:ostart[i + 1]] = np.sort(seg)
    return ostart, index
