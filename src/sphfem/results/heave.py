"""Linear potential-flow reference for a floating box heaving in a 2-D tank: the heave of issue 13's
``floating_box_2d`` with the added mass of the water and the tank's sloshing, which the hydrostatic period
2 pi sqrt(M / (rho g B)) leaves out.

The water is inviscid and incompressible and the motion small (linear water-wave theory; e.g. Newman 1977,
*Marine Hydrodynamics*, ch. 6): a velocity potential phi with Laplace's equation in the still-water domain (the
tank below the level z = 0, less the box's submerged rectangle), no flux through the tank's walls and the box's
sides, the box's heave velocity V through its bottom, and on the free surface the kinematic and dynamic conditions
eta_t = phi_z, phi_t = -g eta. The box (mass M per unit length) feels the hydrostatic restoring force -rho g B X
and the dynamic pressure -rho phi_t on its bottom. Bilinear finite elements on a grid that has the box's corners
as nodes; the free-surface values are the unknowns and Laplace's equation is condensed onto them (the
Dirichlet-to-Neumann map S), which leaves the linear system

    d phi_s / dt = -g eta_s,            M_fs d eta_s / dt = S phi_s + c V,
    dX / dt = V,                        (M + rho a) dV / dt = -rho g B X - rho g c^T eta_s,

with rho a the box's added mass when the surface holds phi = 0 (the high-frequency limit) and c the flux the
box's motion sends to the surface. It is integrated exactly (a matrix exponential per output interval). Checks
(tests/unit/test_heave_reference.py): the tank's sloshing frequencies against g k tanh(k D), and the added mass
of a flat plate on the surface against Lamb's rho pi B^2 / 8.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

G = 9.81
_GAUSS = np.array([-1.0, 1.0]) / np.sqrt(3.0)


@dataclass(frozen=True, slots=True)
class Tank:
    """A 2-D tank of length ``length`` and still-water depth ``depth`` (m) with a box ``x0 <= x <= x1`` floating at
    ``draft`` (m; 0: a flat plate on the surface; ``x1 = x0``: no box) of mass ``mass`` per unit length (kg/m)."""

    length: float
    depth: float
    x0: float
    x1: float
    draft: float
    mass: float
    rho: float = 1000.0


def _quad_stiffness(hx: float, hz: float) -> np.ndarray:
    """The Laplacian's 4 x 4 stiffness of one bilinear hx x hz element (nodes counter-clockwise from (0, 0))."""
    k = np.zeros((4, 4))
    xi_n = np.array([-1.0, 1.0, 1.0, -1.0])
    eta_n = np.array([-1.0, -1.0, 1.0, 1.0])
    for xi in _GAUSS:
        for eta in _GAUSS:
            dx = xi_n * (1.0 + eta * eta_n) / 4.0 * (2.0 / hx)
            dz = eta_n * (1.0 + xi * xi_n) / 4.0 * (2.0 / hz)
            k += (np.outer(dx, dx) + np.outer(dz, dz)) * (hx * hz / 4.0)
    return k


def _index(value: float, h: float, name: str) -> int:
    n = round(value / h)
    if abs(n * h - value) > 1e-9 * max(1.0, abs(value)):
        raise ValueError(f"{name} = {value} is not a multiple of the grid spacing {h}")
    return n


@dataclass(slots=True)
class Operators:
    """The condensed system on the ``n`` free-surface nodes at ``xs`` (m): the Dirichlet-to-Neumann map ``S``
    (n, n), the surface's consistent mass ``m_fs`` (n, n), the box's flux to the surface ``c`` (n,) and its
    high-frequency added-mass integral ``a`` (m^2; added mass rho a per unit length)."""

    xs: np.ndarray
    S: np.ndarray
    m_fs: np.ndarray
    c: np.ndarray
    a: float


@dataclass(slots=True)
class _Grid:
    K: sp.csr_matrix  # the Laplacian's stiffness over all grid nodes
    b: np.ndarray  # each node's shape function integrated over the box's bottom (m)
    surface_i: np.ndarray  # the free-surface nodes' column indices
    s_nodes: np.ndarray  # and their node numbers
    interior: np.ndarray  # the other nodes of the water


def _assemble(tank: Tank, h: float) -> _Grid:
    nx, nz = _index(tank.length, h, "length"), _index(tank.depth, h, "depth")
    i0, i1 = _index(tank.x0, h, "x0"), _index(tank.x1, h, "x1")
    jd = nz - _index(tank.draft, h, "draft")  # the box's bottom row
    node = np.arange((nx + 1) * (nz + 1)).reshape(nz + 1, nx + 1)  # node[j, i] at (i h, j h - depth)
    ii, jj = np.meshgrid(np.arange(nx), np.arange(nz))
    wet = ~((ii >= i0) & (ii < i1) & (jj >= jd))  # elements outside the box
    ie, je = ii[wet], jj[wet]
    corners = np.stack([node[je, ie], node[je, ie + 1], node[je + 1, ie + 1], node[je + 1, ie]], axis=1)
    ke = _quad_stiffness(h, h)
    rows = np.repeat(corners, 4, axis=1).ravel()
    cols = np.tile(corners, (1, 4)).ravel()
    K = sp.csr_matrix((np.tile(ke.ravel(), corners.shape[0]), (rows, cols)), shape=(node.size,) * 2)
    # the free surface: the top row outside the box's span (its corners at the waterline included)
    top = np.arange(nx + 1)
    surface_i = top[(top <= i0) | (top >= i1)] if i1 > i0 else top
    s_nodes = node[nz, surface_i]
    b = np.zeros(node.size)
    for i in range(i0, i1):
        b[node[jd, i]] += 0.5 * h
        b[node[jd, i + 1]] += 0.5 * h
    return _Grid(K, b, surface_i, s_nodes, np.setdiff1d(np.unique(corners), s_nodes))


def added_mass(tank: Tank, h: float) -> float:
    """The box's high-frequency heave added mass per unit length (kg/m): phi = 0 on the free surface."""
    g = _assemble(tank, h)
    k_ii = g.K[g.interior][:, g.interior].tocsc()
    return tank.rho * float(g.b[g.interior] @ spla.spsolve(k_ii, g.b[g.interior]))


def operators(tank: Tank, h: float) -> Operators:
    """Assemble and condense the potential problem of ``tank`` on a square grid of spacing ``h`` (m)."""
    g = _assemble(tank, h)
    K, b, s_nodes, interior = g.K, g.b, g.s_nodes, g.interior
    k_ii = K[interior][:, interior].tocsc()
    k_is = K[interior][:, s_nodes].toarray()
    k_ss = K[s_nodes][:, s_nodes].toarray()
    z = spla.splu(k_ii).solve(np.column_stack([k_is, b[interior]]))
    m_fs = np.zeros((s_nodes.size, s_nodes.size))
    for k in range(s_nodes.size - 1):
        if g.surface_i[k + 1] - g.surface_i[k] == 1:  # an edge of the surface (not across the box)
            m_fs[k : k + 2, k : k + 2] += h / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])
    return Operators(xs=g.surface_i * h, S=k_ss - k_is.T @ z[:, :-1], m_fs=m_fs, c=k_is.T @ z[:, -1],
                     a=float(b[interior] @ z[:, -1]))


def sloshing_frequencies(tank: Tank, h: float, n: int = 3) -> np.ndarray:
    """The lowest ``n`` nonzero angular frequencies (rad/s) of the free surface with the box held still."""
    op = operators(tank, h)
    w2 = scipy.linalg.eigvals(G * op.S, op.m_fs).real
    return np.sqrt(np.sort(w2[w2 > 1e-8])[:n])


def heave(tank: Tank, h: float, x_start: float, times: np.ndarray) -> np.ndarray:
    """The box's heave X(t) (m, up from the still-water draft) at ``times`` (s, uniformly spaced from 0) after its
    release from rest at ``x_start`` above the draft, the water at rest and level."""
    op = operators(tank, h)
    n = op.xs.size
    minv = np.linalg.inv(op.m_fs)
    mass = tank.mass + tank.rho * op.a
    stiffness = tank.rho * G * (tank.x1 - tank.x0)
    A = np.zeros((2 * n + 2, 2 * n + 2))
    A[:n, n : 2 * n] = -G * np.eye(n)
    A[n : 2 * n, :n] = minv @ op.S
    A[n : 2 * n, -1] = minv @ op.c
    A[-2, -1] = 1.0
    A[-1, -2] = -stiffness / mass
    A[-1, n : 2 * n] = -tank.rho * G * op.c / mass
    y = np.zeros(2 * n + 2)
    y[-2] = x_start
    dt = float(times[1] - times[0])
    step = scipy.linalg.expm(A * dt)
    out = np.empty(times.size)
    for k in range(times.size):
        out[k] = y[-2]
        y = step @ y
    return out


def up_crossing_periods(t: np.ndarray, z: np.ndarray, after: float = 0.2) -> np.ndarray:
    """Periods (s) between the up-crossings of ``z`` through its mean after ``after`` (s): the floating-box
    script's measure, applied alike to the run and to the reference."""
    late = t > after
    y = z - z[late].mean()
    up = np.nonzero((y[:-1] < 0) & (y[1:] >= 0) & (t[:-1] > 0.05))[0]
    crossings = t[up] - y[up] * (t[up + 1] - t[up]) / (y[up + 1] - y[up])
    return np.diff(crossings)
