"""Solid materials: first Piola-Kirchhoff stress P(F) and strain energy density W(F), as numba functions.

linear
    small strain: eps = sym(F - I), sigma = lam tr(eps) I + 2 mu eps, P = sigma (no geometric nonlinearity).
svk
    St. Venant-Kirchhoff: E = (F^T F - I)/2, S = lam tr(E) I + 2 mu E, P = F S (Holzapfel 2000, sec. 6.5).
neo_hookean
    compressible Neo-Hookean (Bonet & Wood 2008, eq. 6.28): P = mu (F - F^-T) + lam ln(J) F^-T,
    W = mu/2 (tr C - 3 - 2 ln J) + lam/2 (ln J)^2.

2-D is plane strain (F33 = 1), for which the in-plane 2x2 formulas above are exact; plane stress (S33 = 0) is
exact for linear and svk with lam replaced by 2 lam mu / (lam + 2 mu) (:func:`lame`), and not offered for
neo_hookean. Lamé constants from Young's modulus E and Poisson's ratio nu.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

LINEAR = 0
SVK = 1
NEO_HOOKEAN = 2
MATERIALS: dict[str, int] = {"linear": LINEAR, "svk": SVK, "neo_hookean": NEO_HOOKEAN}


def lame(E: float, nu: float, plane_stress: bool = False) -> tuple[float, float]:
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    mu = E / (2 * (1 + nu))
    if plane_stress:
        lam = 2 * lam * mu / (lam + 2 * mu)
    return lam, mu


@nb.njit(cache=True, inline="always")
def _det(F, dim):
    if dim == 2:
        return F[0, 0] * F[1, 1] - F[0, 1] * F[1, 0]
    return (F[0, 0] * (F[1, 1] * F[2, 2] - F[1, 2] * F[2, 1])
            - F[0, 1] * (F[1, 0] * F[2, 2] - F[1, 2] * F[2, 0])
            + F[0, 2] * (F[1, 0] * F[2, 1] - F[1, 1] * F[2, 0]))


@nb.njit(cache=True, inline="always")
def _inv_t(F, dim, J, out):
    """out = F^-T"""
    if dim == 2:
        out[0, 0] = F[1, 1] / J
        out[0, 1] = -F[1, 0] / J
        out[1, 0] = -F[0, 1] / J
        out[1, 1] = F[0, 0] / J
        return
    for i in range(3):
        for j in range(3):
            i1, i2 = (i + 1) % 3, (i + 2) % 3
            j1, j2 = (j + 1) % 3, (j + 2) % 3
            out[i, j] = (F[i1, j1] * F[i2, j2] - F[i1, j2] * F[i2, j1]) / J  # cofactor / J = F^-T


@nb.njit(cache=True, inline="always")
def _green(F, dim, E):
    """E = (F^T F - I) / 2; returns tr E."""
    tr = 0.0
    for i in range(dim):
        for j in range(dim):
            c = 0.0
            for k in range(dim):
                c += F[k, i] * F[k, j]
            E[i, j] = 0.5 * (c - (1.0 if i == j else 0.0))
        tr += E[i, i]
    return tr


@nb.njit(cache=True)
def stress(mat, F, lam, mu, dim, P, work):
    """First Piola-Kirchhoff stress P (dim x dim) of deformation gradient F; ``work`` is dim x dim scratch.

    Returns J = det F (<= 0 flags an inverted element).
    """
    J = _det(F, dim)
    if mat == LINEAR:
        tr = 0.0
        for i in range(dim):
            tr += F[i, i] - 1.0
        for i in range(dim):
            for j in range(dim):
                eps = 0.5 * (F[i, j] + F[j, i]) - (1.0 if i == j else 0.0)
                P[i, j] = 2.0 * mu * eps + (lam * tr if i == j else 0.0)
        return J
    if mat == SVK:
        tr = _green(F, dim, work)  # work = E
        for i in range(dim):
            for j in range(dim):
                work[i, j] = 2.0 * mu * work[i, j] + (lam * tr if i == j else 0.0)  # now S
        for i in range(dim):
            for j in range(dim):
                s = 0.0
                for k in range(dim):
                    s += F[i, k] * work[k, j]
                P[i, j] = s
        return J
    # NEO_HOOKEAN
    if J <= 0.0:
        for i in range(dim):
            for j in range(dim):
                P[i, j] = math.nan
        return J
    _inv_t(F, dim, J, work)
    lnj = math.log(J)
    for i in range(dim):
        for j in range(dim):
            P[i, j] = mu * (F[i, j] - work[i, j]) + lam * lnj * work[i, j]
    return J


@nb.njit(cache=True)
def energy_density(mat, F, lam, mu, dim):
    """Strain energy per reference volume W(F) (J/m^3)."""
    if mat == LINEAR:
        tr = 0.0
        ee = 0.0
        for i in range(dim):
            tr += F[i, i] - 1.0
            for j in range(dim):
                eps = 0.5 * (F[i, j] + F[j, i]) - (1.0 if i == j else 0.0)
                ee += eps * eps
        return 0.5 * lam * tr * tr + mu * ee
    if mat == SVK:
        E = np.empty((dim, dim))
        tr = _green(F, dim, E)
        return 0.5 * lam * tr * tr + mu * np.sum(E * E)
    J = _det(F, dim)
    trc = 0.0
    for i in range(dim):
        for j in range(dim):
            trc += F[i, j] * F[i, j]
    lnj = math.log(J)
    return 0.5 * mu * (trc - dim - 2.0 * lnj) + 0.5 * lam * lnj * lnj


def cauchy(P: np.ndarray, F: np.ndarray) -> np.ndarray:
    """sigma = P F^T / J for stacks (..., dim, dim)."""
    J = np.linalg.det(F)
    return np.einsum("...ik,...jk->...ij", P, F) / J[..., None, None]
