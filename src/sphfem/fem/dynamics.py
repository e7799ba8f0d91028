"""Explicit central-difference dynamics and the linear static solve for one FEM body.

Central difference in kick-drift-kick form, the same family as the fluid's leapfrog:

    v^{n+1/2} = v^n + dt/2 a^n,   u^{n+1} = u^n + dt v^{n+1/2},
    a^{n+1} = M^-1 (f_ext - f_int(u^{n+1}) - alpha M v^{n+1/2} - beta K v^{n+1/2}),   v^{n+1} = v^{n+1/2} + dt/2 a^{n+1}

with lumped mass M and Rayleigh damping (alpha, beta); K v is the small-strain internal force of v.
Stable step: dt_crit = 2 / omega_max. The element estimate is dt = l_min / c_d with c_d the dilatational wave
speed sqrt((lam + 2 mu)/rho) and l_min the smallest element height (halved for quadratic elements); a body
takes cfl * min(that, 2 / omega_max), omega_max from power iteration on M^-1 K, because for quadratic
elements and nu -> 0.5 the element estimate alone can exceed the limit (Turek-Hron beam, nu = 0.4: by 2 %).
"""

from __future__ import annotations

import numpy as np

from .assembly import InternalForce
from .mesh import Mesh, signed_measures


def element_size(mesh: Mesh) -> np.ndarray:
    """Smallest height of each element's corner simplex (m): 2A/longest edge, or 3V/largest face."""
    c = mesh.points[mesh.cells[:, : mesh.element.corners]]
    vol = np.abs(signed_measures(mesh))
    if mesh.dim == 2:
        edges = np.stack([np.linalg.norm(c[:, (k + 1) % 3] - c[:, k], axis=1) for k in range(3)], axis=1)
        return 2 * vol / edges.max(axis=1)
    faces = [(1, 2, 3), (0, 2, 3), (0, 1, 3), (0, 1, 2)]
    area = np.stack([0.5 * np.linalg.norm(np.cross(c[:, b] - c[:, a], c[:, d] - c[:, a]), axis=1)
                     for a, b, d in faces], axis=1)
    return 3 * vol / area.max(axis=1)


def stable_dt(mesh: Mesh, lam: float, mu: float, density: float) -> float:
    """l_min / c_d (s), l_min halved for quadratic elements (their nodes are half as far apart)."""
    cd = np.sqrt((lam + 2 * mu) / density)
    lmin = element_size(mesh).min() / (2.0 if mesh.element.order == 2 else 1.0)
    return float(lmin / cd)


def max_frequency(force: InternalForce, mass: np.ndarray, free: np.ndarray, iters: int = 60, seed: int = 0) -> float:
    """omega_max of M^-1 K (small strain) by power iteration (rad/s); ``free`` (n, dim) bool marks free dofs."""
    rng = np.random.default_rng(seed)
    v = rng.standard_normal(free.shape) * free
    out = np.zeros_like(v)
    lam = 0.0
    for _ in range(iters):
        v /= np.linalg.norm(v)
        force(v, out, linear=True)
        w = out / mass[:, None] * free
        lam = float(np.sum(w * v))
        v = w
    return float(np.sqrt(abs(lam)))


def solve_static(K, f: np.ndarray, fixed: np.ndarray, u_fixed: np.ndarray) -> np.ndarray:
    """Solve K u = f with u = u_fixed on the fixed dofs (sparse direct, scipy). Arrays are (n, dim)."""
    from scipy.sparse.linalg import spsolve

    fixed_d = fixed.ravel()
    free_d = ~fixed_d
    u = u_fixed.ravel().astype(float).copy()
    rhs = f.ravel() - K @ u
    Kff = K[free_d][:, free_d]
    u[free_d] = spsolve(Kff.tocsc(), rhs[free_d])
    return u.reshape(f.shape)
