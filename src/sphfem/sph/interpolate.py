"""Kernel interpolation at arbitrary points over fluid particles (probes)."""

from __future__ import annotations

import math

import numba as nb

from .kernels import kernel_w
from .neighbours import cell_coord


@nb.njit(cache=True, parallel=True)
def kernel_sums(points, pos, rho, mass, field, fluid, offsets, lo, inv_cell, dims, kid, h, dim, wsum, fsum):
    """For each point x: wsum = sum_j V_j W(x - x_j), fsum = sum_j V_j f_j W(x - x_j) over fluid particles j.

    wsum is the fluid's volume fraction seen by the kernel (about 1 inside the fluid, 0.5 at a free surface);
    fsum / wsum is the Shepard-normalised value of f.
    """
    supp2 = 4.0 * h * h
    for k in nb.prange(points.shape[0]):
        x, y, z = points[k, 0], points[k, 1], points[k, 2]
        cx = cell_coord(x, lo[0], inv_cell, dims[0])
        cy = cell_coord(y, lo[1], inv_cell, dims[1])
        cz = cell_coord(z, lo[2], inv_cell, dims[2])
        x0 = max(cx - 1, 0)
        x1 = min(cx + 1, dims[0] - 1)
        ws = 0.0
        fs = 0.0
        for zz in range(max(cz - 1, 0), min(cz + 1, dims[2] - 1) + 1):
            for yy in range(max(cy - 1, 0), min(cy + 1, dims[1] - 1) + 1):
                row = dims[0] * (yy + dims[1] * zz)
                for j in range(offsets[x0 + row], offsets[x1 + row + 1]):
                    if fluid[j] == 0:
                        continue
                    d0 = x - pos[j, 0]
                    d1 = y - pos[j, 1]
                    d2 = z - pos[j, 2]
                    r2 = d0 * d0 + d1 * d1 + d2 * d2
                    if r2 < supp2:
                        w = kernel_w(kid, math.sqrt(r2), h, dim) * mass[j] / rho[j]
                        ws += w
                        fs += w * field[j]
        wsum[k] = ws
        fsum[k] = fs
