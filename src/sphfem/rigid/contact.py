"""Soft-sphere contact (DEM) between rigid bodies and what they meet: the tank, the terrain, obstacles, FEM solids
and each other.

**Where contact is measured.** A body's contact points are its outermost boundary particles, each a ball whose
radius is its depth below the body's surface (dx/2), tested against the *exact* shape of the other side (its signed
depth: a plane, a box, a cylinder, a polygon, an STL solid, the terrain, the other body's shape in its current
pose). A sphere is one point, its centre, with its radius: a sphere's contacts are exact. Between two bodies that
are not spheres each one's points are tested against the other's shape and each half of the force is kept (the
pair is symmetric); when one is a sphere, only the sphere's centre is tested. An FEM solid's boundary particles
(balls of radius dx/2) are tested against the body's shape and the reaction goes to the solid's nodes through
the shape functions, as the fluid's forces do. Why particles and exact shapes: the particles are already there
(the fluid sees them) and follow any shape, and testing them against the exact other side needs no second
discretisation of it; a particle pair test would make the wall bumpy at the scale dx.

**The law** (Cundall & Strack 1979; linear spring-dashpot, per contact point): the normal force
``F_n = k_n delta - c_n v_n`` while the points overlap (delta > 0), with ``c_n = 2 zeta sqrt(k_n m)`` and
``zeta = -ln e / sqrt(pi^2 + ln^2 e)``, which makes the restitution of a one-point impact exactly ``e`` (m the
reduced mass of the pair); a tangential spring ``k_t = 2/7 k_n`` (with its damper) integrates the sliding displacement, capped by Coulomb's
``|F_t| <= mu F_n``: a block on an incline sticks below the friction angle and slides above it.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

TANGENTIAL = 2.0 / 7.0  # k_t / k_n (Mindlin's ratio for nu ~ 0.3)


def damping_ratio(e: float) -> float:
    """zeta of the linear spring-dashpot whose one-point impact has restitution e."""
    le = math.log(e)
    return -le / math.sqrt(math.pi**2 + le * le)


def stiffness_for(duration: float, e: float, m: float) -> float:
    """k_n of an impact of mass m lasting ``duration`` with restitution e: k = m (pi^2 + ln^2 e) / duration^2."""
    return m * (math.pi**2 + math.log(e) ** 2) / duration**2


@nb.njit(cache=True)
def spring_dashpot(delta, normal, vrel, hist, kn, cn, kt, ct, mu, dt, force):
    """Contact forces (n, 3) on the points: ``delta`` (n,) overlap (m, > 0 in contact), ``normal`` (n, 3) unit
    normals of the other side towards the point, ``vrel`` (n, 3) the point's velocity relative to the other side,
    ``hist`` (n, 3) the tangential spring's stretch (updated; zeroed out of contact)."""
    for i in range(delta.shape[0]):
        if delta[i] <= 0.0:
            for d in range(3):
                hist[i, d] = 0.0
                force[i, d] = 0.0
            continue
        vn = vrel[i, 0] * normal[i, 0] + vrel[i, 1] * normal[i, 1] + vrel[i, 2] * normal[i, 2]
        fn = kn * delta[i] - cn * vn  # not clipped at 0: the dashpot may pull as the overlap closes, which keeps
        # the restitution of the law exact (clipping it would raise e, Schwager & Poeschel 2007)
        hn = hist[i, 0] * normal[i, 0] + hist[i, 1] * normal[i, 1] + hist[i, 2] * normal[i, 2]
        ft = np.empty(3)
        vt = np.empty(3)
        for d in range(3):
            vt[d] = vrel[i, d] - vn * normal[i, d]
            hist[i, d] = hist[i, d] - hn * normal[i, d] + vt[d] * dt  # the stretch stays in the tangent plane
            ft[d] = -kt * hist[i, d] - ct * vt[d]
        f2 = ft[0] * ft[0] + ft[1] * ft[1] + ft[2] * ft[2]
        cap = mu * max(fn, 0.0)
        if f2 > cap * cap:  # sliding: Coulomb's limit, the spring stretched to match it
            s = cap / math.sqrt(f2)
            for d in range(3):
                ft[d] *= s
                hist[i, d] = -(ft[d] + ct * vt[d]) / kt if kt > 0.0 else 0.0
        for d in range(3):
            force[i, d] = fn * normal[i, d] + ft[d]


def depth_and_normal(depth_fn, pts: np.ndarray, dim: int, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """Signed depth (n,) of points (n, 3) in a shape and its outward unit normals (n, 3), minus the depth's
    gradient by central differences of step ``eps`` (any shape that has a depth function)."""
    depth = depth_fn(pts)
    grad = np.zeros((pts.shape[0], 3))
    for a in range(dim):
        step = np.zeros(3)
        step[a] = eps
        grad[:, a] = (depth_fn(pts + step) - depth_fn(pts - step)) / (2.0 * eps)
    norm = np.linalg.norm(grad, axis=1, keepdims=True)
    normal = -grad / np.maximum(norm, 1e-300)
    return depth, normal


class ContactLaw:
    """The parameters of one pair (a body and one thing it can meet): spring, dashpot and friction."""

    __slots__ = ("kn", "cn", "kt", "ct", "mu", "omega")

    def __init__(self, kn: float, e: float, mu: float, m: float):
        zeta = damping_ratio(e)
        self.kn = kn
        self.cn = 2.0 * zeta * math.sqrt(kn * m)
        self.kt = TANGENTIAL * kn
        self.ct = 2.0 * zeta * math.sqrt(self.kt * m)
        self.mu = mu
        self.omega = math.sqrt(kn / m)  # the one-point contact's natural frequency (rad/s)

    def forces(self, delta, normal, vrel, hist, dt) -> np.ndarray:
        out = np.zeros((delta.shape[0], 3))
        spring_dashpot(delta, normal, vrel, hist, self.kn, self.cn, self.kt, self.ct, self.mu, dt, out)
        return out
