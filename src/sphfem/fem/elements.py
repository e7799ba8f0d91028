"""Finite elements: reference shape functions and quadrature for T3, T6 (triangles) and T4, T10 (tetrahedra).

Node order is meshio's / VTK's: corners first, then edge midpoints -- triangle6 edges (0-1, 1-2, 2-0);
tetra10 edges (0-1, 1-2, 2-0, 0-3, 1-3, 2-3). Reference coordinates xi in the unit simplex.

Quadrature (exact for the stiffness integrand of each element on straight-sided elements):
T3 and T4: 1 point; T6: 3 points (Strang & Fix, degree 2); T10: 4 points (Keast, degree 2).
Lumped mass: row sum for T3/T4, HRZ diagonal scaling (Hinton, Rock & Zienkiewicz 1976) for T6/T10, whose
row sums give zero or negative corner masses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Element:
    name: str  # case-file name
    meshio: str  # meshio cell type
    dim: int
    nodes: int
    order: int
    points: np.ndarray  # (nq, dim) quadrature points
    weights: np.ndarray  # (nq,) weights on the reference simplex (sum = its measure)
    corners: int  # corner nodes (the linear sub-element)

    def shape(self, xi: np.ndarray) -> np.ndarray:
        """N(xi): (nodes,)"""
        return _SHAPE[self.name](xi)[0]

    def dshape(self, xi: np.ndarray) -> np.ndarray:
        """dN/dxi: (nodes, dim)"""
        return _SHAPE[self.name](xi)[1]


def _t3(xi):
    r, s = xi
    n = np.array([1 - r - s, r, s])
    d = np.array([[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]])
    return n, d


def _t6(xi):
    r, s = xi
    t = 1 - r - s
    n = np.array([t * (2 * t - 1), r * (2 * r - 1), s * (2 * s - 1), 4 * t * r, 4 * r * s, 4 * s * t])
    d = np.array([
        [1 - 4 * t, 1 - 4 * t],
        [4 * r - 1, 0.0],
        [0.0, 4 * s - 1],
        [4 * (t - r), -4 * r],
        [4 * s, 4 * r],
        [-4 * s, 4 * (t - s)],
    ])
    return n, d


def _t4(xi):
    r, s, u = xi
    n = np.array([1 - r - s - u, r, s, u])
    d = np.array([[-1.0, -1.0, -1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    return n, d


def _t10(xi):
    lin, dlin = _t4(xi)
    n = np.empty(10)
    d = np.empty((10, 3))
    for a in range(4):
        n[a] = lin[a] * (2 * lin[a] - 1)
        d[a] = (4 * lin[a] - 1) * dlin[a]
    for k, (a, b) in enumerate(TET10_EDGES):
        n[4 + k] = 4 * lin[a] * lin[b]
        d[4 + k] = 4 * (lin[a] * dlin[b] + lin[b] * dlin[a])
    return n, d


TRI6_EDGES = ((0, 1), (1, 2), (2, 0))
TET10_EDGES = ((0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3))
_SHAPE = {"t3": _t3, "t6": _t6, "t4": _t4, "t10": _t10}

_a, _b = 0.5854101966249685, 0.1381966011250105  # Keast 4-point rule
ELEMENTS: dict[str, Element] = {
    "t3": Element("t3", "triangle", 2, 3, 1, np.array([[1 / 3, 1 / 3]]), np.array([0.5]), 3),
    "t6": Element("t6", "triangle6", 2, 6, 2, np.array([[1 / 6, 1 / 6], [2 / 3, 1 / 6], [1 / 6, 2 / 3]]),
                  np.full(3, 1 / 6), 3),
    "t4": Element("t4", "tetra", 3, 4, 1, np.array([[0.25, 0.25, 0.25]]), np.array([1 / 6]), 4),
    "t10": Element("t10", "tetra10", 3, 10, 2,
                   np.array([[_b, _b, _b], [_a, _b, _b], [_b, _a, _b], [_b, _b, _a]]), np.full(4, 1 / 24), 4),
}
"""Registry: case-file name -> element."""

BY_MESHIO = {e.meshio: e for e in ELEMENTS.values()}


def mass_rule(el: Element) -> tuple[np.ndarray, np.ndarray]:
    """A quadrature rule exact for N_a N_b (degree 2 order): used for the consistent mass before lumping."""
    if el.dim == 2:
        if el.order == 1:
            return ELEMENTS["t6"].points, ELEMENTS["t6"].weights
        # degree-4 rule (Dunavant, 6 points)
        a1, a2 = 0.445948490915965, 0.091576213509771
        w1, w2 = 0.223381589678011 / 2, 0.109951743655322 / 2
        pts = np.array([[a1, a1], [1 - 2 * a1, a1], [a1, 1 - 2 * a1], [a2, a2], [1 - 2 * a2, a2], [a2, 1 - 2 * a2]])
        return pts, np.array([w1, w1, w1, w2, w2, w2])
    if el.order == 1:
        return ELEMENTS["t10"].points, ELEMENTS["t10"].weights
    # degree-4 rule (Keast, 11 points)
    x, y = 0.0714285714285714, 0.785714285714286
    p = [[0.25, 0.25, 0.25], [x, x, x], [y, x, x], [x, y, x], [x, x, y]]
    w = [-0.0131555555555556] + [0.00762222222222222] * 4
    x, y = 0.399403576166799, 0.100596423833201
    p += [[x, x, y], [x, y, x], [y, x, x], [x, y, y], [y, x, y], [y, y, x]]
    w += [0.0248888888888889] * 6
    return np.array(p), np.array(w)
