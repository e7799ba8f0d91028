"""Coupling of one FEM body with the SPH fluid, and the order of a coupled step.

A coupled step of size dt (the fluid's step), explicit and staggered (Ren & Shu 2020):

1. the fluid forces on the body's boundary particles at t_n go to its nodes (:func:`transfer.spread`);
2. the body advances t_n -> t_n + dt in ceil(dt / dt_solid) central-difference sub-steps under those forces
   (sub-cycling; with ``coupling.subcycle = false`` every system takes the smallest step instead);
3. the boundary particles move to the body's new surface, with the time-averaged velocity
   (x^{n+1} - x^n) / dt over the sub-steps, which the fluid sees in its continuity and viscous terms;
4. the fluid takes its leapfrog step.
"""

from __future__ import annotations

import numpy as np

from ..fem.body import SolidBody
from ..sph.boundary import surface_planes
from .surface import Attachment
from .transfer import interpolate, spread


class Coupling:
    """Boundary particles ``pids`` of the fluid state ride on ``body``'s surface."""

    def __init__(self, body: SolidBody, attachment: Attachment, pids: np.ndarray):
        self.body = body
        self.attachment = attachment
        self.pids = pids
        self.rows = np.zeros(len(pids), dtype=np.int64)
        nb = len(pids)
        self._x = np.zeros((nb, 3))
        self._f = np.zeros((nb, 3))
        self._ident = np.arange(nb, dtype=np.int64)
        self.f_contact = np.zeros((nb, 3))  # rigid bodies' contact forces on the particles, mean of the last step

    def surface(self, field: str = "x") -> np.ndarray:
        """The particles' positions (``x``) or velocities (``v``) from the body's nodes (nb, 3)."""
        a = self.attachment
        b = self.body
        out = np.zeros((len(self.pids), 3))
        interpolate(a.nodes, a.weights, b.mesh.points + b.u if field == "x" else b.v, self._ident, out)
        return out

    def add_contact(self, forces: np.ndarray) -> None:
        self.f_contact = forces

    def locate(self, row_of_pid: np.ndarray) -> None:
        self.rows = row_of_pid[self.pids]

    def forces_to_nodes(self, state) -> None:
        """body.f_coupling = sum over its boundary particles of N_a * (fluid force on the particle, plus the rigid
        bodies' contact force on it)."""
        r = self.rows
        self._f[:] = state.mass[r, None] * state.acc[r] + self.f_contact
        a = self.attachment
        spread(a.nodes, a.weights, self._f, self._ident, self.body.f_coupling)

    def _anchors(self) -> np.ndarray:
        """Each particle's anchor (nb, 3), the nearest point of the body's current surface."""
        a = self.attachment
        b = self.body
        x = np.zeros((len(self.pids), 3))
        interpolate(a.anchor_nodes, a.anchor_weights, b.mesh.points + b.u, self._ident, x)
        return x

    def ghosts(self, state) -> tuple[np.ndarray, np.ndarray]:
        """Rows of the body's boundary particles and their ghost nodes (n, 3): each particle's mirror image through
        its anchor (modified DBC, :mod:`sphfem.sph.boundary`)."""
        dim = self.body.dim
        x = self._anchors()
        r = self.rows
        ghost = state.pos[r].copy()
        ghost[:, :dim] = 2.0 * x[:, :dim] - state.pos[r, :dim]
        return r, ghost

    def planes(self) -> np.ndarray:
        """The planes (nb, 4) the particles stand behind on the body's current surface, through their anchors (the
        no-slip term, :func:`sphfem.sph.boundary.surface_planes`)."""
        dim = self.body.dim
        x = self.surface("x")[:, :dim]
        return surface_planes(x, 2.0 * self._anchors()[:, :dim] - x)

    def move_particles(self, state, dt: float) -> None:
        """Boundary particles to the body's current surface; velocity (x_new - x_old) / dt."""
        a = self.attachment
        b = self.body
        dim = b.dim
        interpolate(a.nodes, a.weights, b.mesh.points + b.u, self._ident, self._x)
        r = self.rows
        if dt > 0:
            state.vel[r, :dim] = (self._x[:, :dim] - state.pos[r, :dim]) / dt
        state.pos[r, :dim] = self._x[:, :dim]
