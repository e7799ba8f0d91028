"""Packing relaxation of the initial fluid particles against curved and sloping walls.

A fluid lattice cut along a surface that does not lie on it (a terrain, a sphere, an STL body) leaves the first
fluid layer at uneven distances from the wall's particles, up to 2 dx where the ground lies between two lattice
levels. The discrete pressure force at uniform pressure p is then -2 p / rho sum_j V_j grad W_ij, which is not
zero: a lake at rest on a bumpy raster starts with a net acceleration of 10 m/s^2 RMS below its surface layers
(0.36 m/s^2 packed; docs/validation.md). Relaxing the particles to where
sum_j V_j grad W_ij = 0 removes that force before the run, as SPHinXsys packs particles for complex geometry
(Zhu, Zhang & Hu 2021, "A CAD-compatible body-fitted particle generator for arbitrarily complex geometry and its
application to wave-structure interaction", J. Hydrodynamics 33).

Each iteration moves every fluid particle down the gradient of its kernel sum,

    x_i <- x_i - beta h^2 sum_j V_j grad_i W_ij,   V_j = dx^dim,

against neighbours that do not move: the boundary particles (walls, obstacles, terrain, bodies) and the "air",
the lattice points beyond the fluid's own region (above its surface, beside a column) that are neither fluid nor
inside a solid, which hold the free surface where it was. beta is an eighth of the inverse of the lattice's
stiffness for one displaced particle, beta = 1 / (8 V |F(0)| h^2), F = (dW/dr)/r of the Wendland C2 kernel (the
packing's kernel whatever the run's: the spiky gradient of Müller's kernel is singular at r = 0); half that
inverse is unstable: a lattice at rest leaves it. The step is capped at 0.1 dx. The simple cubic lattice is not
the kernel sum's minimum (with smaller steps too, the residual falls 50-fold in some 50 iterations on the bumpy
raster and then wanders between 2 and 4 times its lowest value as the packing drifts off the lattice), so the
packing returns the arrangement with the lowest residual it passed.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..threaded import threaded
from .integrator import RUN
from .kernels import WENDLAND_C2, kernel_f
from .neighbours import CellList, Grid, cell_of, n_segments, segment

STEP_MAX = 0.1  # longest move in one iteration, in dx


@threaded(cache=True)
def kernel_sum_gradient(pos, mobile, offsets, g, h, dim, vol, out):
    """sum_j V_j grad_i W_ij (Wendland C2) for every cell-sorted particle i with ``mobile[i]``, over all j != i
    within 2h; 0 for the others. Writes ``out`` (n, 3), 1/m."""
    n = pos.shape[0]
    for c in nb.prange((n + RUN - 1) // RUN):
        _gradient_run(c * RUN, min(n, (c + 1) * RUN), pos, mobile, offsets, g, h, dim, vol, out)


@nb.njit(cache=True, error_model="numpy")
def _gradient_run(i0, i1, pos, mobile, offsets, g, h, dim, vol, out):
    """:func:`kernel_sum_gradient` of particles ``i0`` to ``i1 - 1`` (a function of its own: sphfem.sph.integrator.RUN)."""
    r2max = 4.0 * h * h
    for i in range(i0, i1):
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        if mobile[i]:
            cx, cy, cz = cell_of(pos[i, 0], pos[i, 1], pos[i, 2], g)
            for k_seg in range(n_segments(g)):
                j0, j1, sx, sy, sz = segment(k_seg, cx, cy, cz, offsets, g)
                for j in range(j0, j1):
                    if j == i:
                        continue
                    d0 = pos[i, 0] - pos[j, 0] - sx
                    d1 = pos[i, 1] - pos[j, 1] - sy
                    d2 = pos[i, 2] - pos[j, 2] - sz
                    r2 = d0 * d0 + d1 * d1 + d2 * d2
                    if r2 < r2max:
                        f = vol * kernel_f(WENDLAND_C2, np.sqrt(r2), h, dim)
                        s0 += f * d0
                        s1 += f * d1
                        s2 += f * d2
        out[i, 0] = s0
        out[i, 1] = s1
        out[i, 2] = s2


def packing_step(dx: float, h: float, dim: int) -> float:
    """beta h^2 (m^2): an eighth of the inverse stiffness of sum_j V_j grad W_ij for one particle displaced in a
    full lattice (-V F(0) per unit displacement)."""
    return 0.125 / (-(dx**dim) * kernel_f(WENDLAND_C2, 0.0, h, dim))


def relax(mobile: np.ndarray, fixed: np.ndarray, dx: float, h: float, dim: int, grid: Grid, iterations: int,
          keep=None) -> tuple[np.ndarray, np.ndarray]:
    """Pack ``mobile`` points (n, 3) against ``fixed`` ones (m, 3) for ``iterations`` steps.

    ``grid`` covers every point (periodic axes wrap); ``keep(points) -> points`` puts a moved point back into the
    fluid's region (e.g. off the ground) after each step. Returns the packed points (the arrangement with the
    lowest residual passed) and the RMS of h sum_j V_j grad W_ij over the mobile points before each iteration
    and after the last (``iterations + 1``).
    """
    n = mobile.shape[0]
    pts = np.ascontiguousarray(np.concatenate([mobile, fixed]), dtype=np.float64)
    moves = np.zeros(pts.shape[0], dtype=np.uint8)
    moves[:n] = 1
    grad = np.zeros_like(pts)
    beta = packing_step(dx, h, dim)
    vol = dx**dim
    cl = CellList(grid)
    history = []
    best = pts[:n].copy()
    per = grid.periodic.astype(bool)
    length = grid.cell * grid.dims
    for it in range(iterations + 1):
        order = cl.sort(pts)
        kernel_sum_gradient(pts[order], moves[order], cl.offsets, grid.args, h, dim, vol, grad)
        g = np.empty_like(grad[:n])
        g[order[order < n]] = grad[np.nonzero(order < n)[0]]
        history.append(float(h * np.sqrt(np.mean(np.sum(g**2, axis=1)))) if n else 0.0)
        if history[-1] <= min(history):
            best[:] = pts[:n]
        if it == iterations:
            break
        step = -beta * g
        longest = np.linalg.norm(step, axis=1)
        step *= np.minimum(1.0, STEP_MAX * dx / np.maximum(longest, 1e-300))[:, None]
        moved = pts[:n] + step
        if per.any():
            moved[:, per] = grid.lo[per] + np.mod(moved[:, per] - grid.lo[per], length[per])
        pts[:n] = keep(moved) if keep is not None else moved
    return best, np.asarray(history)


__all__ = ["relax", "kernel_sum_gradient", "packing_step"]
