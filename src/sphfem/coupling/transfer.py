"""Motion from FEM nodes to boundary particles, and fluid forces from boundary particles back to the nodes.

The force transfer is the transpose of the motion interpolation: f_a = sum_b N_a(xi_b) F_b. As sum_a N_a = 1
and sum_a N_a x_a = x_b, the total force and the moment about any point are conserved exactly.
"""

from __future__ import annotations

import numba as nb

from ..threaded import threaded


@threaded(cache=True)
def interpolate(nodes, weights, x, rows, out):
    """out[rows[b], :dim] = sum_a weights[b, a] x[nodes[b, a]] (x: node positions or velocities)."""
    nb_, nn = nodes.shape
    dim = x.shape[1]
    for b in nb.prange(nb_):
        r = rows[b]
        for d in range(dim):
            s = 0.0
            for a in range(nn):
                s += weights[b, a] * x[nodes[b, a], d]
            out[r, d] = s


@nb.njit(cache=True)
def spread(nodes, weights, force, rows, out):
    """out[n] = sum_b N_n(xi_b) force[rows[b]] (the transpose of :func:`interpolate`)."""
    out[:] = 0.0
    nb_, nn = nodes.shape
    dim = out.shape[1]
    for b in range(nb_):
        r = rows[b]
        for a in range(nn):
            w = weights[b, a]
            n = nodes[b, a]
            for d in range(dim):
                out[n, d] += w * force[r, d]
