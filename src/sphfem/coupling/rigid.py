"""Coupling of one rigid body with the SPH fluid: its boundary particles ride on it, their fluid forces drive it.

The body's boundary particles are fixed in its frame. Each step (the order of :mod:`sphfem.coupling.stepping`):
the fluid forces on them at t_n are summed into the body's force and moment about its centre; the body advances
(:meth:`sphfem.rigid.system.BodySystem.step`); the particles move to their places in its new pose with the velocity
(x^{n+1} - x^n) / dt, which the fluid sees in its continuity and viscous terms. The force and moment are those the
particles' pair terms give, so fluid and body exchange momentum exactly (action = reaction).

With laminar viscosity a turning body also takes the part of the viscous stress that Morris' Laplacian form leaves
out. That form gives a wall the traction mu du/dn; the full stress mu (grad u + grad u^T) . n adds mu (grad u)^T . n,
which on a rigid no-slip surface is exactly mu n x Omega, whatever the flow (the surface's tangential derivatives
are the body's rotation, and incompressibility takes the normal one). Over a closed wetted surface it sums to no
force and the moment -2 mu V Omega (V the body's volume, in 2-D and 3-D): a third of the Stokes torque on a sphere,
half of that on a cylinder in unbounded fluid. In the fluid, whose interior that term leaves unchanged (div (mu
grad u^T) = grad (mu div u) = 0 for an incompressible flow of uniform mu), it is already accounted for by the
Laplacian form's own imbalance of moments; so the body takes it alone, summed over its skin (the particles within
one spacing of its surface, each standing for an equal share of it, scaled so that the shares' moment sum_k A_k
s_k . n_k is the divergence theorem's d V), each share weighted by the viscosity of the fluid that wets it (the
pair pass's Shepard mean, 0 where dry: a body half out of the water takes the stress on its wetted half).
"""

from __future__ import annotations

import numpy as np

from ..rigid.body import RigidBody
from ..sph.boundary import surface_planes


class RigidCoupling:
    """Boundary particles ``pids`` of the fluid state are ``body``'s particles (``body.local``, in that order)."""

    def __init__(self, body: RigidBody, pids: np.ndarray, dx: float, laminar: bool = False):
        self.body = body
        self.pids = pids
        self.rows = np.zeros(len(pids), dtype=np.int64)
        # ghost nodes (modified DBC) in the body's frame: each particle mirrored through the nearest point of the
        # surface, along the shape's normal (exact for planes, circles, spheres, cylinders)
        depth, normal = body.shape.depth_normal(body.local, 1e-4 * dx)
        self.ghost_local = body.local + 2.0 * depth[:, None] * normal[:, : body.dim]
        # the skin that takes the turning body's full viscous stress: surface points and outward normals (body frame)
        self.laminar = laminar
        self.skin = np.flatnonzero(depth <= dx)
        point = np.zeros((self.skin.size, 3))
        point[:, : body.dim] = body.local[self.skin] + depth[self.skin, None] * normal[self.skin, : body.dim]
        self.skin_point, self.skin_normal = point, normal[self.skin]
        moment = float(np.sum(point * self.skin_normal))
        self.skin_area = body.dim * body.shape.volume / moment if moment > 0.0 else 0.0

    def locate(self, row_of_pid: np.ndarray) -> None:
        self.rows = row_of_pid[self.pids]

    def forces_to_nodes(self, state) -> None:
        """The body's fluid force and moment about its centre: sums over its particles of m_i a_i."""
        r = self.rows
        f = state.mass[r, None] * state.acc[r]
        b = self.body
        b.f_fluid = f.sum(axis=0)
        b.t_fluid = np.cross(state.pos[r] - b.c, f).sum(axis=0)
        if self.laminar and np.any(b.omega):
            force, moment = self.turning_stress(state.mu[r[self.skin]])
            b.f_fluid += force
            b.t_fluid += moment

    def turning_stress(self, mu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Force and moment about the centre of the traction mu n x Omega over the skin (``mu`` (n_skin,) Pa s, the
        viscosity wetting each skin particle): what the Laplacian form leaves out of a turning body's viscous load
        (module docstring)."""
        b = self.body
        rot = b.rotation
        traction = (mu * self.skin_area)[:, None] * np.cross(self.skin_normal @ rot.T, b.omega)
        return traction.sum(axis=0), np.cross(self.skin_point @ rot.T, traction).sum(axis=0)

    def move_particles(self, state, dt: float) -> None:
        b = self.body
        x = b.world(b.local)
        r = self.rows
        if dt > 0:
            state.vel[r] = (x - state.pos[r]) / dt
        else:
            state.vel[r] = b.point_velocity(x)
        state.pos[r] = x
        if b.dim == 2:
            state.pos[r, 2] = 0.0
            state.vel[r, 2] = 0.0

    def ghosts(self, state) -> tuple[np.ndarray, np.ndarray]:
        r = self.rows
        return r, self.body.world(self.ghost_local)

    def planes(self) -> np.ndarray:
        """The planes (n, 4) the particles stand behind in the body's current pose (the no-slip term,
        :func:`sphfem.sph.boundary.surface_planes`)."""
        b = self.body
        return surface_planes(b.world(b.local)[:, : b.dim], b.world(self.ghost_local)[:, : b.dim])
