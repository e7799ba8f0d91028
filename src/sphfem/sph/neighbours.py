"""Cell-linked-list neighbour search (Monaghan & Lattanzio 1985; "linked list search" in Ren & Shu 2020).

The domain box is cut into cubic cells of edge 2h (the kernel support). Particles are sorted by cell
(a counting sort, O(N)), so that the particles of one cell are contiguous and the cells of one row along x
are contiguous too: a particle's neighbours are then 3 (2-D) or 9 (3-D) contiguous index ranges, which the
pair loops in :mod:`sphfem.sph.terms` walk (:func:`segment`) without storing a neighbour list (no capacity to overflow, and
no memory per pair).

Positions are always stored with 3 components; 2-D runs have z = 0 and one cell layer in z.
The grid covers the whole domain; particles outside it are removed before binning
(:mod:`sphfem.simulation`), and cell coordinates are clamped as a last guard.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numba as nb
import numpy as np

from ..threaded import threaded


class GridArgs(NamedTuple):
    """The grid as the compiled loops take it: scalars, one per axis (x, y, z = 0, 1, 2), no arrays (an array read
    from a tuple costs a compiled function an atomic reference count each time)."""

    lo0: float  # m, the lower corner
    lo1: float
    lo2: float
    inv0: float  # 1/m, the inverse cell edges
    inv1: float
    inv2: float
    n0: int  # cells per axis
    n1: int
    n2: int
    per0: int  # 1 along a periodic axis
    per1: int
    per2: int
    len0: float  # m, the domain's length (the period along a periodic axis)
    len1: float
    len2: float


@nb.njit(cache=True, inline="always")
def _on_axis(d, x, y, z):
    """x, y or z for axis d = 0, 1, 2 (folded away where d is a constant)."""
    if d == 0:
        return x
    if d == 1:
        return y
    return z


@dataclass(slots=True)
class Grid:
    """Cell grid tiling the domain box exactly.

    lo : (3,) float64, m -- lower corner of the domain
    cell : (3,) float64, m -- cell edges, each >= the kernel support 2h
    dims : (3,) int64 -- cells per axis (dims[2] == 1 in 2-D)
    periodic : (3,) uint8 -- 1 where the domain is periodic (its length is then the period)
    """

    lo: np.ndarray
    cell: np.ndarray
    dims: np.ndarray
    periodic: np.ndarray
    args: GridArgs = field(init=False, repr=False, compare=False)  # what the compiled loops take, built once

    def __post_init__(self) -> None:
        inv, length = 1.0 / self.cell, self.cell * self.dims
        self.args = GridArgs(*(float(v) for v in self.lo), *(float(v) for v in inv), *(int(v) for v in self.dims),
                             *(int(v) for v in self.periodic), *(float(v) for v in length))

    @classmethod
    def covering(cls, lo, hi, support: float, dim: int, periodic=None) -> "Grid":
        lo3 = np.zeros(3)
        hi3 = np.ones(3)
        lo3[:dim] = lo
        hi3[:dim] = hi
        dims = np.ones(3, dtype=np.int64)
        dims[:dim] = np.maximum(1, np.floor((hi3[:dim] - lo3[:dim]) / support)).astype(np.int64)
        per = np.zeros(3, dtype=np.uint8)
        if periodic is not None:
            per[:dim] = np.asarray(periodic, dtype=bool)
        if np.any(per.astype(bool) & (dims < 3)):
            raise ValueError("a periodic axis needs at least 3 cells of the kernel support 2h")
        return cls(lo3, (hi3 - lo3) / dims, dims, per)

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


@nb.njit(cache=True, inline="always")
def cell_of(x, y, z, g):
    """Cell coordinates of a point (clamped into the grid)."""
    return (cell_coord(x, g.lo0, g.inv0, g.n0), cell_coord(y, g.lo1, g.inv1, g.n1),
            cell_coord(z, g.lo2, g.inv2, g.n2))


@nb.njit(cache=True, inline="always")
def axis_cell(c, d, g):
    """Neighbour cell index c along axis d: (wrapped index, image shift in m, exists)."""
    n = _on_axis(d, g.n0, g.n1, g.n2)
    if c < 0:
        if _on_axis(d, g.per0, g.per1, g.per2) == 1:
            return c + n, -_on_axis(d, g.len0, g.len1, g.len2), True
        return 0, 0.0, False
    if c >= n:
        if _on_axis(d, g.per0, g.per1, g.per2) == 1:
            return c - n, _on_axis(d, g.len0, g.len1, g.len2), True
        return 0, 0.0, False
    return c, 0.0, True


@nb.njit(cache=True, inline="always")
def x_segments(g):
    """How many index ranges a row of neighbour cells is: 1 (contiguous), or 3 when x is periodic."""
    return 3 if g.per0 == 1 else 1


@nb.njit(cache=True, inline="always")
def x_segment(s, cx, row, offsets, g):
    """Index range [start, end) of segment s of the neighbour row and the x shift of its images."""
    if g.per0 == 0:
        x0 = max(cx - 1, 0)
        x1 = min(cx + 1, g.n0 - 1)
        return offsets[x0 + row], offsets[x1 + row + 1], 0.0
    xx, sx, _ = axis_cell(cx - 1 + s, 0, g)
    return offsets[xx + row], offsets[xx + row + 1], sx


@nb.njit(cache=True, inline="always")
def n_segments(g) -> int:
    """How many index ranges :func:`segment` cuts the neighbours of a cell into: 3 rows along z times 3 along y,
    each 1 range (3 when x is periodic); in 2-D the rows above and below are empty."""
    return 9 * x_segments(g)


@nb.njit(cache=True, inline="always")
def segment(k, cx, cy, cz, offsets, g):
    """The k-th index range [j0, j1) of the particles in the cells around cell (cx, cy, cz) (itself included) and
    the shift (sx, sy, sz) of their periodic images; empty where those cells lie outside a non-periodic grid.

    The one cell walk of every pair loop (the pair pass, neighbour lists, kernel sums at points), on both targets:
    ``for k in range(n_segments(g)): j0, j1, sx, sy, sz = segment(k, ...); for j in range(j0, j1): ...``.
    The ranges go along z, then y, then x, so every loop sums its neighbours in one order.
    """
    nxs = x_segments(g)
    r = k // nxs
    z, sz, okz = axis_cell(cz + r // 3 - 1, 2, g)
    y, sy, oky = axis_cell(cy + r % 3 - 1, 1, g)
    if not (okz and oky):
        return 0, 0, 0.0, 0.0, 0.0
    j0, j1, sx = x_segment(k % nxs, cx, g.n0 * (y + g.n1 * z), offsets, g)
    return j0, j1, sx, sy, sz


@nb.njit(cache=True, inline="always")
def cell_wet(c, fluid, offsets, wet):
    """wet[c] = 1 where cell c holds a fluid particle, else 0 (particles sorted by cell, ``offsets``)."""
    w = 0
    for k in range(offsets[c], offsets[c + 1]):
        if fluid[k] == 1:
            w = 1
            break
    wet[c] = w


@threaded(cache=True)
def wet_cells(fluid, offsets, wet):
    """:func:`cell_wet` of every cell (the CPU driver)."""
    for c in nb.prange(wet.shape[0]):
        cell_wet(c, fluid, offsets, wet)


@nb.njit(cache=True, inline="always")
def near_wet(cx, cy, cz, wet, g) -> bool:
    """Whether a wet cell is among the 3^dim cells around cell (cx, cy, cz), periodic images wrapped: where none
    is, no fluid particle is within a kernel support of a particle in that cell."""
    for oz in range(-1, 2):
        z, _, okz = axis_cell(cz + oz, 2, g)
        if not okz:
            continue
        for oy in range(-1, 2):
            y, _, oky = axis_cell(cy + oy, 1, g)
            if not oky:
                continue
            for ox in range(-1, 2):
                x, _, okx = axis_cell(cx + ox, 0, g)
                if okx and wet[x + g.n0 * (y + g.n1 * z)] == 1:
                    return True
    return False


@threaded(cache=True)
def cell_ids(pos, g, out):
    """Linear cell index of every particle, x fastest."""
    for i in nb.prange(pos.shape[0]):
        cx, cy, cz = cell_of(pos[i, 0], pos[i, 1], pos[i, 2], g)
        out[i] = cx + g.n0 * (cy + g.n1 * cz)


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
        cell_ids(pos, g.args, self._cells)
        counting_sort(self._cells, g.n_cells, self._order, self.offsets)
        return self._order

    @property
    def nbytes(self) -> int:
        return self.offsets.nbytes + self._cells.nbytes + self._order.nbytes


@threaded(cache=True)
def walk_pairs(pos, fluid, offsets, g, radius, start, out, counts):
    """Neighbours j != i within ``radius`` of each (cell-sorted) particle i, boundary-boundary pairs skipped
    (``fluid`` 0 for boundary particles), as the pair pass sees them.

    With ``start`` empty, only count them into ``counts``; else write them to ``out[start[i]:start[i+1]]``.
    """
    r2max = radius * radius
    fill = start.shape[0] > 0
    for i in nb.prange(pos.shape[0]):
        cx, cy, cz = cell_of(pos[i, 0], pos[i, 1], pos[i, 2], g)
        k = start[i] if fill else 0
        for k_seg in range(n_segments(g)):
            j0, j1, sx, sy, sz = segment(k_seg, cx, cy, cz, offsets, g)
            for j in range(j0, j1):
                if j == i or (fluid[i] == 0 and fluid[j] == 0):
                    continue
                d0 = pos[i, 0] - pos[j, 0] - sx
                d1 = pos[i, 1] - pos[j, 1] - sy
                d2 = pos[i, 2] - pos[j, 2] - sz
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
    if radius > grid.cell[grid.dims > 1].min(initial=np.inf) * (1 + 1e-12):
        raise ValueError(f"radius {radius} exceeds the cell size {grid.cell}")
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    cl = CellList(grid)
    order = cl.sort(pos)
    sp = pos[order]
    every = np.ones(pos.shape[0], dtype=np.uint8)  # all particles count as fluid: no pair is skipped
    args = (sp, every, cl.offsets, grid.args, radius)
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
