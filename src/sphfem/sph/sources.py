"""Sources of fluid: rain over an area and inlets through a face.

Both create particles on the fluid lattice (spacing dx) of their material; :class:`sphfem.sph.system.FluidSystem`
appends them to the state and counts the mass created.

rain
    Intensity I (mm/h) over an area A gives the volume rate q A, q = I / 3.6e6 m/s. Each step adds the volume
    q A dt to an account; every whole particle volume dx^dim in it becomes a particle at ``height``, in the next
    free position of a lattice over the area, the positions taken in a shuffled order (seeded) so that drops land
    spread out. A position is used again only after all the others, i.e. every dx / q seconds; the case check asks
    that a drop falls more than 2 dx in that time. The mass created is rho0 q A t to within one particle.
inlet
    A face (a rectangle normal to one axis) through which fluid enters at a prescribed velocity u. Behind the face
    lies a buffer as deep as the kernel support: layers of particles that move at u as boundary particles (they
    push the fluid ahead like a piston and take part in its continuity equation) and become fluid particles of
    the material when they cross the face. A new layer is created at the back whenever the last one has moved dx,
    so the inflow is rho0 |u_n| A_face exactly, in whole layers.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..case.schema import Source
from ..geometry.lattice import axis_points, grid_points


def _active(src: Source, t0: float, t1: float) -> float:
    """Length of [t0, t1] inside the source's [start, end]."""
    end = src.end if src.end is not None else math.inf
    return max(0.0, min(t1, end) - max(t0, src.start))


def inflow(src: Source, dim: int) -> tuple[float, float]:
    """(volume rate while active, m^3/s (m^2/s in 2-D); the area it enters through, m^2 (m in 2-D)): rain q A over
    its area, an inlet |u_n| A through its face."""
    if src.kind == "rain":
        area = float(np.prod(np.subtract(src.max, src.min)))
        return src.intensity / 3.6e6 * area, area
    axis = next((a for a in range(dim) if src.min[a] == src.max[a]), 0)
    face = float(np.prod([src.max[b] - src.min[b] for b in range(dim) if b != axis]))
    return abs(src.velocity[axis]) * face, face


def face_lattice(lo, hi, axis: int, dx: float) -> np.ndarray:
    """Points (i + 1/2) dx on the face [lo, hi] (lo[axis] == hi[axis]), with ``len(lo)`` columns."""
    axes = [np.array([lo[a]]) if a == axis else axis_points(lo[a], hi[a], dx, False) for a in range(len(lo))]
    return grid_points(*axes)


class Rain:
    """Drops of one material created at rest (or at ``velocity``) above an area."""

    def __init__(self, src: Source, dim: int, dx: float):
        self.src = src
        self.dim = dim
        self.volume = dx**dim
        self.q = src.intensity / 3.6e6  # m/s
        self.area = float(np.prod(np.subtract(src.max, src.min)))  # m^2 (m in 2-D: per unit width)
        slots = face_lattice(list(src.min) + [src.height], list(src.max) + [src.height], dim - 1, dx)
        self.slots = slots[np.random.default_rng(src.seed).permutation(slots.shape[0])]
        self.next_slot = 0
        self.account = 0.0  # m^3 due but not yet created
        self.velocity = np.zeros(3)
        if src.velocity is not None:
            self.velocity[:dim] = src.velocity

    def emit(self, t0: float, t1: float) -> np.ndarray:
        """Positions (n, dim) of the drops created in [t0, t1]."""
        self.account += self.q * self.area * _active(self.src, t0, t1)
        n = int(self.account / self.volume * (1.0 + 1e-9))  # the account is a long float sum: 119.9999... is 120
        if n == 0:
            return np.zeros((0, self.dim))
        self.account -= n * self.volume
        idx = (self.next_slot + np.arange(n)) % self.slots.shape[0]
        self.next_slot = int((self.next_slot + n) % self.slots.shape[0])
        return self.slots[idx]

    def checkpoint(self) -> dict:
        return {"next_slot": self.next_slot, "account": self.account}

    def restore(self, tree: dict) -> None:
        self.next_slot = int(tree["next_slot"])
        self.account = float(tree["account"])


class Inlet:
    """A face with a buffer of moving particles behind it (see the module docstring)."""

    def __init__(self, src: Source, dim: int, dx: float, depth_layers: int):
        self.src = src
        self.dim = dim
        self.dx = dx
        self.axis = next(a for a in range(dim) if src.min[a] == src.max[a])
        self.velocity = np.zeros(3)
        self.velocity[:dim] = src.velocity
        un = self.velocity[self.axis]
        self.sign = 1.0 if un > 0 else -1.0  # the fluid enters along sign * e_axis
        self.speed = abs(un)
        self.layers = depth_layers
        self.face = face_lattice(src.min, src.max, self.axis, dx)
        self.back = (depth_layers - 0.5) * dx  # distance behind the face of the last layer created

    def layer(self, behind: float) -> np.ndarray:
        pts = self.face.copy()
        pts[:, self.axis] -= self.sign * behind
        return pts

    def initial(self) -> np.ndarray:
        """The full buffer at t = 0 (it fills even before ``start``; it moves only while active)."""
        return np.concatenate([self.layer((j + 0.5) * self.dx) for j in range(self.layers)])

    def advance(self, t0: float, t1: float) -> tuple[float, np.ndarray]:
        """Distance the buffer moves in [t0, t1] and the layers to create at its back afterwards."""
        move = self.speed * _active(self.src, t0, t1)
        self.back -= move
        new = []
        while self.back <= (self.layers - 1.5) * self.dx:
            self.back += self.dx
            new.append(self.layer(self.back))
        return move, (np.concatenate(new) if new else np.zeros((0, self.dim)))

    def checkpoint(self) -> dict:
        return {"back": self.back}

    def restore(self, tree: dict) -> None:
        self.back = float(tree["back"])



@nb.njit(cache=True, inline="always")
def inlet_particle(i, pos, fluid, body, code, axis, sign, move, face, released) -> int:
    """Particle ``i`` of inlet buffer ``code`` moves ``move`` along sign * e_axis and, once it is not behind the
    face (at coordinate ``face`` along ``axis``), becomes a fluid particle of body ``released``; returns 1 if it
    did, else 0 (one plain function for both targets)."""
    if body[i] != code:
        return 0
    if move > 0.0:
        pos[i, axis] += sign * move
    if sign * (face - pos[i, axis]) > 0.0:
        return 0
    fluid[i] = 1
    body[i] = released
    return 1


@nb.njit(cache=True)
def advance_inlet(pos, fluid, body, code, axis, sign, move, face, released) -> int:
    """:func:`inlet_particle` of every particle (the CPU driver); returns how many crossed the face."""
    count = 0
    for i in range(pos.shape[0]):
        count += inlet_particle(i, pos, fluid, body, code, axis, sign, move, face, released)
    return count
