"""Typed particle state: one structure of arrays for fluid and boundary particles together.

Particles are kept sorted by neighbour cell (the order changes every step); ``pid`` is the stable identity.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

FLUID = 1
BOUNDARY = 0
WALLS = -1  # body id of the tank's walls
LID = -2  # body id of the tank's lid
# free-surface classes of fluid particles (``surf``; sph.terms)
INTERIOR = 0
SURFACE = 1  # at the free surface (divergence of position below physics.free_surface_div)
NEAR_SURFACE = 2  # next to a SURFACE particle of the last pass (shifting only)
SPRAY = 3  # few neighbours


@dataclass(slots=True)
class Particles:
    """All SPH particles. N particles; vectors always have 3 components (z = 0 in 2-D).

    pos   (N, 3) float64, m
    vel   (N, 3) float64, m/s
    acc   (N, 3) float64, m/s^2 -- for boundary particles: fluid force / mass (no gravity)
    rho   (N,)   float64, kg/m^3
    drho  (N,)   float64, kg/m^3/s
    p     (N,)   float64, Pa
    mass  (N,)   float64, kg (per unit length in 2-D: kg/m)
    fluid (N,)   uint8, 1 fluid, 0 boundary
    body  (N,)   int32, fluid: block index; boundary: -1 tank walls, -2 lid, k >= 0 obstacle k (then the FEM bodies)
    pid   (N,)   int64, stable particle id
    face  (N,)   int32, boundary particles: the plane they stand behind for the no-slip term, a tank face
                 (geometry.lattice.tank_faces) or, with laminar viscosity, a plane of their own (obstacles, ground,
                 bodies; sph.system.FluidSystem); else -1
    mu    (N,)   float64, Pa s, dynamic viscosity (laminar; from the rheology for fluid particles)
    gdot  (N,)   float64, 1/s, shear rate of the last rate evaluation
    phase (N,)   int32, fluid: material index (sphfem.sph.materials; 0 the fluid of [physics]); boundary: n_materials
    shift (N, 3) float64, 1/m, fluid: the particle shifting gradient of the last rate evaluation (sph.terms)
    surf  (N,)   uint8, fluid: free-surface class of the last rate evaluation (INTERIOR, SURFACE, ...)
    """

    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    rho: np.ndarray
    drho: np.ndarray
    p: np.ndarray
    mass: np.ndarray
    fluid: np.ndarray
    body: np.ndarray
    pid: np.ndarray
    face: np.ndarray
    mu: np.ndarray
    gdot: np.ndarray
    phase: np.ndarray
    shift: np.ndarray
    surf: np.ndarray

    @property
    def n(self) -> int:
        return self.pos.shape[0]

    def take(self, index: np.ndarray) -> "Particles":
        """A new state holding particles ``index`` (a permutation or a subset), in that order."""
        return Particles(*(np.ascontiguousarray(getattr(self, f.name)[index]) for f in fields(self)))

    def append(self, other: "Particles") -> "Particles":
        """A new state: these particles, then ``other``'s."""
        return Particles(*(np.ascontiguousarray(np.concatenate([getattr(self, f.name), getattr(other, f.name)]))
                           for f in fields(self)))

    @property
    def nbytes(self) -> int:
        return sum(getattr(self, f.name).nbytes for f in fields(self))
