"""Pressure sensors like the real ones: a face on a wall or obstacle, and a logger that averages over its period.

A real transducer reads the mean pressure over its membrane (Buchner 2002: 9 mm across) and its logger records the
mean over each sample period (SPHERIC Test 2: 1 kHz). A point value of a weakly compressible SPH fluid carries the
acoustic ringing of every impact, so comparing it with such a record overstates the peaks. A ``pressure`` probe
with ``diameter`` (or ``size``) averages the kernel pressure over points covering its face; with ``sampling`` it
reports the time average over the last sample period 1/sampling (every step contributes, weighted by its dt).
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

SAMPLES_ACROSS_DX = 4  # face points per particle spacing (at least 3 across the face)


def box_faces(case) -> list[tuple[int, float, float, np.ndarray, np.ndarray]]:
    """Every wall and obstacle face: (axis, position, normal sign into the fluid, extent lo, extent hi)."""
    dim = case.dim
    size = np.asarray(case.tank.size, float)
    per = case.tank.periodic or [False] * dim
    faces = []
    for a in range(dim):
        if per[a]:
            continue
        faces.append((a, 0.0, 1.0, np.zeros(dim), size))
        if a < dim - 1 or case.tank.lid:
            faces.append((a, float(size[a]), -1.0, np.zeros(dim), size))
    for o in case.obstacle:
        if o.shape != "box":
            continue
        lo, hi = np.asarray(o.min, float), np.asarray(o.max, float)
        for a in range(dim):
            faces.append((a, float(lo[a]), -1.0, lo, hi))
            faces.append((a, float(hi[a]), 1.0, lo, hi))
    return faces


def find_face(case, position) -> tuple[int, float] | None:
    """(axis, normal sign) of the wall or obstacle face the point lies on (within dx/4), or None."""
    x = np.asarray(position, float)
    tol = 0.25 * case.particles.dx
    for a, c, sign, lo, hi in box_faces(case):
        others = [b for b in range(case.dim) if b != a]
        if abs(x[a] - c) <= tol and all(lo[b] - tol <= x[b] <= hi[b] + tol for b in others):
            return a, sign
    return None


def face_points(case, position, diameter: float | None, size: float | None) -> np.ndarray:
    """(n, 3) points covering the sensor face at ``position`` (a round face of ``diameter`` or a square of ``size``;
    in 2-D a segment of that width), at the cell centres of a lattice of about dx/4; the point itself without a face.
    """
    dim = case.dim
    x0 = np.zeros(3)
    x0[:dim] = position
    width = diameter if diameter is not None else size
    if width is None:
        return x0[None, :]
    face = find_face(case, position)
    if face is None:
        raise ValueError("not on a wall or obstacle face")
    axis, _ = face
    m = max(3, math.ceil(SAMPLES_ACROSS_DX * width / case.particles.dx))
    s = -0.5 * width + (np.arange(m) + 0.5) * width / m
    tangents = [b for b in range(dim) if b != axis]
    grids = np.meshgrid(*([s] * len(tangents)), indexing="ij")
    offs = np.stack([g.ravel() for g in grids], axis=1)
    if diameter is not None and dim == 3:
        offs = offs[np.sum(offs**2, axis=1) <= (0.5 * width) ** 2 + 1e-12 * width**2]
    pts = np.repeat(x0[None, :], offs.shape[0], axis=0)
    for k, b in enumerate(tangents):
        pts[:, b] += offs[:, k]
    return pts


class WindowMean:
    """Time average of a signal over the last ``period`` seconds, fed once per step with (t_end, dt, value)."""

    def __init__(self, period: float):
        self.period = period
        self._steps: deque = deque()
        self._sum = 0.0
        self._time = 0.0

    def add(self, t: float, dt: float, value: float) -> None:
        self._steps.append((t, dt, value))
        self._sum += dt * value
        self._time += dt
        # drop the steps that ended when the window opened or before (a step straddling its start is kept whole)
        while self._steps and self._steps[0][0] <= t - self.period * (1 - 1e-9):
            _, d, v = self._steps.popleft()
            self._sum -= d * v
            self._time -= d

    def mean(self, fallback: float) -> float:
        return self._sum / self._time if self._time > 0.0 and self._steps else fallback

    def checkpoint(self) -> dict:
        steps = np.array(self._steps, dtype=np.float64).reshape(-1, 3)
        return {"steps": steps, "sum": self._sum, "time": self._time}

    def restore(self, tree: dict) -> None:
        self._steps = deque(tuple(float(x) for x in row) for row in tree["steps"])
        self._sum = float(tree["sum"])
        self._time = float(tree["time"])
