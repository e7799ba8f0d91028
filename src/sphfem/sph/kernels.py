"""Smoothing kernels, all with compact support 2h.

Every kernel is a pair of numba functions selected by an integer id, so the pair loop stays free of
Python objects and can be ported to a GPU unchanged:

* ``kernel_w(kid, r, h, dim)``: W(r, h)
* ``kernel_f(kid, r, h, dim)``: F(r, h) = (dW/dr) / r, so that grad_i W_ij = F * (x_i - x_j)

Kernels
-------
wendland_c2
    Wendland (1995) C2, normalisation as in Dehnen & Aly (2012): 7/(4 pi h^2) in 2-D, 21/(16 pi h^3) in 3-D.
cubic_spline
    Monaghan & Lattanzio (1985) M4 B-spline: 10/(7 pi h^2), 1/(pi h^3).
muller
    Müller, Charypar & Gross (2003), the kernels used by Ren & Shu (2020): poly6 for W, the spiky kernel's
    gradient for F and the viscosity kernel's Laplacian (:func:`kernel_lap_visc`) for laminar viscosity.
    Müller writes them with support radius h; here the support radius is H = 2h so that every kernel sees
    the same neighbours for the same h. In 3-D: poly6 315/(64 pi H^9) (H^2 - r^2)^3, spiky gradient
    -45/(pi H^6) (H - r)^2, viscosity Laplacian 45/(pi H^6) (H - r) -- the paper's 45/(pi h^6).
    In 2-D: 4/(pi H^8), -30/(pi H^5), 40/(pi H^5).
"""

from __future__ import annotations

import math

import numba as nb

WENDLAND_C2 = 0
CUBIC_SPLINE = 1
MULLER = 2

KERNELS: dict[str, int] = {"wendland_c2": WENDLAND_C2, "cubic_spline": CUBIC_SPLINE, "muller": MULLER}
"""Registry: case-file name -> kernel id."""


@nb.njit(cache=True, inline="always")
def _norm(kid: int, h: float, dim: int) -> float:
    """Normalisation of the Wendland and cubic-spline kernels."""
    if kid == WENDLAND_C2:
        return 7.0 / (4.0 * math.pi * h * h) if dim == 2 else 21.0 / (16.0 * math.pi * h * h * h)
    return 10.0 / (7.0 * math.pi * h * h) if dim == 2 else 1.0 / (math.pi * h * h * h)


@nb.njit(cache=True, inline="always")
def kernel_w(kid: int, r: float, h: float, dim: int) -> float:
    q = r / h
    if q >= 2.0:
        return 0.0
    if kid == WENDLAND_C2:
        a = _norm(kid, h, dim)
        t = 1.0 - 0.5 * q
        return a * t * t * t * t * (2.0 * q + 1.0)
    if kid == CUBIC_SPLINE:
        a = _norm(kid, h, dim)
        if q < 1.0:
            return a * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
        t = 2.0 - q
        return a * 0.25 * t * t * t
    # MULLER poly6 with support H = 2h
    hh = 2.0 * h
    d = hh * hh - r * r
    if dim == 2:
        return 4.0 / (math.pi * hh**8) * d * d * d
    return 315.0 / (64.0 * math.pi * hh**9) * d * d * d


@nb.njit(cache=True, inline="always")
def kernel_f(kid: int, r: float, h: float, dim: int) -> float:
    """(dW/dr)/r; finite at r -> 0 for every kernel except the spiky gradient, which is cut at r = 1e-12 h."""
    q = r / h
    if q >= 2.0:
        return 0.0
    if kid == WENDLAND_C2:
        t = 1.0 - 0.5 * q
        return -5.0 * _norm(kid, h, dim) * t * t * t / (h * h)
    if kid == CUBIC_SPLINE:
        a = _norm(kid, h, dim)
        if q < 1.0:
            return a * (-3.0 + 2.25 * q) / (h * h)
        t = 2.0 - q
        return -0.75 * a * t * t / (h * r)
    hh = 2.0 * h
    d = hh - r
    rr = max(r, 1e-12 * h)
    if dim == 2:
        return -30.0 / (math.pi * hh**5) * d * d / rr
    return -45.0 / (math.pi * hh**6) * d * d / rr


@nb.njit(cache=True, inline="always")
def kernel_w_spiky(r: float, h: float, dim: int) -> float:
    """Müller's spiky kernel itself (support 2h), whose gradient ``kernel_f`` uses for ``muller``."""
    hh = 2.0 * h
    if r >= hh:
        return 0.0
    d = hh - r
    if dim == 2:
        return 10.0 / (math.pi * hh**5) * d * d * d
    return 15.0 / (math.pi * hh**6) * d * d * d


@nb.njit(cache=True, inline="always")
def kernel_lap_visc(r: float, h: float, dim: int) -> float:
    """Laplacian of Müller's viscosity kernel (support 2h): 45/(pi H^6)(H - r) in 3-D, 40/(pi H^5)(H - r) in 2-D."""
    hh = 2.0 * h
    if r >= hh:
        return 0.0
    if dim == 2:
        return 40.0 / (math.pi * hh**5) * (hh - r)
    return 45.0 / (math.pi * hh**6) * (hh - r)
