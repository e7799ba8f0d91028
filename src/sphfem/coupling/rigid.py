"""Coupling of one rigid body with the SPH fluid: its boundary particles ride on it, their fluid forces drive it.

The body's boundary particles are fixed in its frame. Each step (the order of :mod:`sphfem.coupling.stepping`):
the fluid forces on them at t_n are summed into the body's force and moment about its centre; the body advances
(:meth:`sphfem.rigid.system.BodySystem.step`); the particles move to their places in its new pose with the velocity
(x^{n+1} - x^n) / dt, which the fluid sees in its continuity and viscous terms. The force and moment are those the
particles' pair terms give, so fluid and body exchange momentum exactly (action = reaction).
"""

from __future__ import annotations

import numpy as np

from ..rigid.body import RigidBody
from ..sph.boundary import surface_planes


class RigidCoupling:
    """Boundary particles ``pids`` of the fluid state are ``body``'s particles (``body.local``, in that order)."""

    def __init__(self, body: RigidBody, pids: np.ndarray, dx: float):
        self.body = body
        self.pids = pids
        self.rows = np.zeros(len(pids), dtype=np.int64)
        # ghost nodes (modified DBC) in the body's frame: each particle mirrored through the nearest point of the
        # surface, along the shape's normal (exact for planes, circles, spheres, cylinders)
        depth, normal = body.shape.depth_normal(body.local, 1e-4 * dx)
        self.ghost_local = body.local + 2.0 * depth[:, None] * normal[:, : body.dim]

    def locate(self, row_of_pid: np.ndarray) -> None:
        self.rows = row_of_pid[self.pids]

    def forces_to_nodes(self, state) -> None:
        """The body's fluid force and moment about its centre: sums over its particles of m_i a_i."""
        r = self.rows
        f = state.mass[r, None] * state.acc[r]
        b = self.body
        b.f_fluid = f.sum(axis=0)
        b.t_fluid = np.cross(state.pos[r] - b.c, f).sum(axis=0)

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
