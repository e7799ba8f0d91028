"""The rigid bodies of a case as one system: their motion under gravity, the fluid's forces and their contacts.

:class:`BodySystem` knows nothing of the fluid: the couplings (:mod:`sphfem.coupling.rigid`) set each body's
fluid force before :meth:`BodySystem.step` and move its particles after. Contacts (:mod:`sphfem.rigid.contact`)
are resolved in sub-steps: a step of the common loop is cut into as many equal sub-steps as the stiffest contact
that may act needs (a 200th of its natural period, shortened by the square root of the number of points
touching in the last sub-step: a flat face resting on a wall is that many springs in parallel), the fluid's force
held over them. What the bodies exert on FEM solids is their mean over the step, handed to the solids' nodes at
the next step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..geometry.shapes import obstacle_depth
from ..geometry.terrain import load_terrain
from .body import RigidBody
from .contact import ContactLaw, depth_and_normal, stiffness_for

PER_PERIOD = 200  # sub-steps per natural period of the stiffest contact (restitution within 1 % at e = 0.5)
DEFAULT_DURATION_STEPS = 40  # a contact lasts this many first fluid steps by default
WALL = "wall"


@dataclass
class Target:
    """Something a body's contact points meet: its signed depth and outward normal at points, its velocity there."""

    name: str  # 'walls', 'terrain', an obstacle's or a body's name
    depth_normal: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
    velocity: Callable[[np.ndarray], np.ndarray] | None  # None: at rest
    near: Callable[[np.ndarray, float], bool]  # could a ball (centre, radius) touch it?
    law: ContactLaw
    body: int = -1  # the other body's index, or -1
    weight: float = 1.0  # 1/2 when both bodies' points are tested against each other


def _face(axis: int, side: int, size) -> Callable:
    pos = 0.0 if side == 0 else float(size[axis])
    sign = 1.0 if side == 0 else -1.0

    def depth_normal(pts):
        n = np.zeros((len(pts), 3))
        n[:, axis] = sign
        return sign * (pos - pts[:, axis]), n
    return depth_normal


class BodySystem:
    """All ``[[body]]`` tables of a case, with their contact laws and targets."""

    def __init__(self, case, fluid_dt: float | None, fem_surfaces=()):
        """``fem_surfaces``: for each FEM solid that bodies may strike, (name, points(), velocities(),
        add_force(forces)) over its boundary particles (:class:`sphfem.coupling.stepping.Coupling`)."""
        self.case = case
        self.dim = case.dim
        self.dx = case.particles.dx
        self.bodies = [RigidBody(case, k) for k in range(len(case.body))]
        self.fluid_dt = fluid_dt
        self._pairs = {frozenset(c.materials): c for c in case.contact}
        self.targets = [self._targets(i) for i in range(len(self.bodies))]
        self.history = [np.zeros((len(b.contact_local), len(t), 3)) for b, t in zip(self.bodies, self.targets)]
        self.attach_solids(fem_surfaces)
        self.active = np.zeros(len(self.bodies), dtype=np.int64)  # points in contact in the last sub-step
        # contact forces of the last step (mean over its sub-steps): on each body, obstacle and FEM solid
        self.contact_on = {name: np.zeros(3) for name in [o.name for o in case.obstacle] +
                           [s.name for s in case.solid] + [b.name for b in self.bodies] + ["walls", "terrain"]}
        self.substeps = 0  # sub-steps taken (all steps)

    def attach_solids(self, fem_surfaces) -> None:
        """The FEM solids bodies may strike: (name, points(), velocities(), add_force(forces)) of each one's
        boundary particles (:class:`sphfem.coupling.stepping.Coupling`)."""
        self.fem = list(fem_surfaces)
        self.fem_laws = [[None if b.kinematic else self._law(b.spec.material, WALL, b.mass) for b in self.bodies]
                         for _ in self.fem]
        counts = [len(s[1]()) for s in self.fem]  # boundary particles of each solid
        self.fem_history = [np.zeros((n, len(self.bodies), 3)) for n in counts]
        self.fem_force = [np.zeros((n, 3)) for n in counts]  # handed to the solids for the next step

    # -- set-up ------------------------------------------------------------------------------------
    def _law(self, a: str, b: str, m: float) -> ContactLaw:
        spec = self._pairs.get(frozenset((a, b)))
        mu = spec.friction if spec is not None else 0.5
        e = spec.restitution if spec is not None else 0.5
        if spec is not None and spec.stiffness is not None:
            k = spec.stiffness
        else:
            duration = spec.duration if spec is not None and spec.duration is not None else None
            if duration is None:
                if self.fluid_dt is None:
                    raise ValueError(f"contact between {a!r} and {b!r}: a case without fluid needs a [[contact]] "
                                     "table for the pair with stiffness or duration")
                duration = DEFAULT_DURATION_STEPS * self.fluid_dt
            k = stiffness_for(duration, e, m)
        return ContactLaw(k, e, mu, m)

    def _targets(self, i: int) -> list[Target]:
        case = self.case
        body = self.bodies[i]
        dim = self.dim
        out = []
        if body.kinematic:  # a prescribed body pushes free bodies and meets nothing else
            static_law = None
        else:
            static_law = self._law(body.spec.material, WALL, body.mass)
        size = case.tank.size
        per = case.tank.periodic or [False] * dim
        if static_law is not None:
            for a in range(dim):
                if per[a]:
                    continue
                sides = [0, 1]
                if a == dim - 1:
                    sides = ([0] if case.terrain is None else []) + ([1] if case.tank.lid else [])
                for side in sides:
                    pos = 0.0 if side == 0 else size[a]
                    out.append(Target("walls", _face(a, side, size), None,
                                      lambda c, r, a=a, pos=pos: abs(c[a] - pos) < r, static_law))
            if case.terrain is not None:
                terrain = load_terrain(case.terrain)

                def ground(pts, terrain=terrain):
                    n = terrain.normal(pts[:, :2])
                    return -(pts[:, 2] - terrain.height(pts[:, :2])) * n[:, 2], n
                out.append(Target("terrain", ground, None, lambda c, r: True, static_law))
            for o in case.obstacle:
                lo, hi = np.asarray(o.min, float), np.asarray(o.max, float)

                def dn(pts, o=o):
                    return depth_and_normal(lambda p: obstacle_depth(o, p[:, :dim]), pts, dim, 1e-4 * self.dx)

                def near(c, r, lo=lo, hi=hi):
                    return bool(np.all(c[:dim] > lo - r) and np.all(c[:dim] < hi + r))
                out.append(Target(o.name, dn, None, near, static_law))
        for j, other in enumerate(self.bodies):
            if j == i:
                continue
            sphere_i, sphere_j = body.shape.kind == "sphere", other.shape.kind == "sphere"
            if sphere_j and not sphere_i:
                continue  # the sphere's centre against this body's shape (in j's targets)
            if sphere_i and sphere_j and j < i:
                continue  # two spheres: once
            weight = 1.0 if (sphere_i or sphere_j) else 0.5
            if math.isinf(body.mass) and math.isinf(other.mass):
                continue
            m = other.mass if math.isinf(body.mass) else body.mass if math.isinf(other.mass) else (
                body.mass * other.mass / (body.mass + other.mass))
            law = self._law(body.spec.material, other.spec.material, m)

            def dn(pts, other=other):
                return other.depth_normal(pts, 1e-4 * self.dx)

            def near(c, r, other=other):
                return float(np.linalg.norm(c - other.c)) < r + other.shape.radius
            out.append(Target(other.name, dn, other.point_velocity, near, law, j, weight))
        return out

    # -- time step ---------------------------------------------------------------------------------
    def dt_contact(self) -> float:
        """The sub-step the stiffest contact that may act needs (s): that of the things within 2 dx of a body
        (a step moves no body by more than dx / 2, :meth:`dt_free`)."""
        dt = math.inf
        for i, targets in enumerate(self.targets):
            b = self.bodies[i]
            scale = math.sqrt(max(1, self.active[i]))
            for t in targets:
                if t.near(b.c, b.shape.radius + 2.0 * self.dx):
                    dt = min(dt, 2.0 * math.pi / (t.law.omega * scale) / PER_PERIOD)
        for laws in self.fem_laws:
            for i, law in enumerate(laws):
                if law is None:
                    continue
                dt = min(dt, 2.0 * math.pi / (law.omega * math.sqrt(max(1, self.active[i]))) / PER_PERIOD)
        return dt

    def dt_free(self, cap: float) -> float:
        """Without fluid: the contacts' step, or one in which no body moves more than dx / 2 (at most ``cap``,
        and a quarter of the closest rows of a prescribed body's tables)."""
        dt = min(self.dt_contact(), self.dt_motion(self.dx, 0.5), cap)
        for b in self.bodies:
            for table in b.tables:
                if table is not None and len(table) > 1:
                    dt = min(dt, 0.25 * float(np.min(np.diff(table[:, 0]))))
        return dt

    def dt_motion(self, h: float, cfl: float) -> float:
        """A fluid step short enough that no body point moves more than cfl h in it (s)."""
        speed = max((float(np.linalg.norm(b.v)) + float(np.linalg.norm(b.omega)) * b.shape.radius
                     for b in self.bodies), default=0.0)
        return cfl * h / speed if speed > 0 else math.inf

    def step(self, dt: float, t: float, fluid_weight: float = 1.0) -> None:
        """Advance every body by dt from t (fluid forces ``f_fluid``, ``t_fluid`` already set, applied times
        ``fluid_weight``: the leapfrog's weight of that force in this step, see :class:`sphfem.simulation.Simulation`)."""
        n = max(1, math.ceil(dt / self.dt_contact() * (1 - 1e-12)))
        h = dt / n
        for name in self.contact_on:
            self.contact_on[name] = np.zeros(3)
        fem_points = [(s[1](), s[2]()) for s in self.fem]
        fem_impulse = [np.zeros((len(pts), 3)) for pts, _ in fem_points]
        for b in self.bodies:
            b.f_contact = np.zeros(3)
            b.t_contact = np.zeros(3)
        for k in range(n):
            forces, torques = self._contacts(h, fem_points, fem_impulse)
            for i, b in enumerate(self.bodies):
                b.f_contact += forces[i] / n
                b.t_contact += torques[i] / n
                b.step(h, t + k * h, fluid_weight * b.f_fluid + forces[i], fluid_weight * b.t_fluid + torques[i])
        for name in self.contact_on:
            self.contact_on[name] /= n
        for k, (s, imp) in enumerate(zip(self.fem, fem_impulse)):
            self.fem_force[k] = imp / dt
            s[3](self.fem_force[k])
        self.substeps += n

    def _contacts(self, h: float, fem_points, fem_impulse) -> tuple[np.ndarray, np.ndarray]:
        nb = len(self.bodies)
        forces = np.zeros((nb, 3))
        torques = np.zeros((nb, 3))
        self.active[:] = 0
        for i, b in enumerate(self.bodies):
            x = b.world(b.contact_local)
            r = b.contact_radius
            v = b.point_velocity(x)
            hist = self.history[i]
            for k, t in enumerate(self.targets[i]):
                if not t.near(b.c, b.shape.radius + self.dx):
                    hist[:, k] = 0.0
                    continue
                depth, normal = t.depth_normal(x)
                delta = depth + r
                touching = delta > 0.0
                if not touching.any():
                    hist[:, k] = 0.0
                    continue
                vrel = v - (t.velocity(x) if t.velocity is not None else 0.0)
                hk = np.ascontiguousarray(hist[:, k])
                f = t.law.forces(np.where(touching, delta, 0.0), normal, vrel, hk, h) * t.weight
                hist[:, k] = hk
                self.active[i] += int(touching.sum())
                at = x - (r - 0.5 * np.maximum(delta, 0.0))[:, None] * normal  # the middle of the overlap
                total = f.sum(axis=0)
                forces[i] += total
                torques[i] += np.cross(at - b.c, f).sum(axis=0)
                if t.body >= 0:
                    o = self.bodies[t.body]
                    forces[t.body] -= total
                    torques[t.body] -= np.cross(at - o.c, f).sum(axis=0)
                    self.contact_on[o.name] -= total
                else:
                    self.contact_on[t.name] -= total
                self.contact_on[b.name] += total
        for s_idx, (pts, vel) in enumerate(fem_points):
            name = self.fem[s_idx][0]
            for i, b in enumerate(self.bodies):
                if b.kinematic:
                    continue
                hist = self.fem_history[s_idx][:, i]
                near = np.linalg.norm(pts - b.c, axis=1) < b.shape.radius + self.dx
                if not near.any():
                    hist[:] = 0.0
                    continue
                depth, normal = b.depth_normal(pts[near], 1e-4 * self.dx)  # normal: towards the solid's particle
                delta = depth + 0.5 * self.dx
                hk = np.ascontiguousarray(hist[near])
                vrel = vel[near] - b.point_velocity(pts[near])
                f = self.fem_laws[s_idx][i].forces(np.maximum(delta, 0.0), normal, vrel, hk, h)
                hist[near] = hk
                hist[~near] = 0.0
                self.active[i] += int(np.sum(delta > 0.0))
                fem_impulse[s_idx][near] += f * h
                total = f.sum(axis=0)
                forces[i] -= total
                at = pts[near] - (0.5 * self.dx - 0.5 * np.maximum(delta, 0.0))[:, None] * normal
                torques[i] -= np.cross(at - b.c, f).sum(axis=0)
                self.contact_on[name] += total
                self.contact_on[b.name] -= total
        if self.dim == 2:
            forces[:, 2] = 0.0
            torques[:, :2] = 0.0
        return forces, torques

    # -- checkpoint --------------------------------------------------------------------------------
    def checkpoint(self) -> dict:
        tree = {str(k): b.checkpoint() for k, b in enumerate(self.bodies)}
        tree["history"] = {str(k): h for k, h in enumerate(self.history)}
        tree["fem_history"] = {str(k): h for k, h in enumerate(self.fem_history)}
        tree["fem_force"] = {str(k): f for k, f in enumerate(self.fem_force)}
        tree["active"] = self.active
        tree["contact_on"] = {k: v for k, v in self.contact_on.items()}
        tree["substeps"] = self.substeps
        return tree

    def restore(self, tree: dict) -> None:
        for k, b in enumerate(self.bodies):
            b.restore(tree[str(k)])
        self.history = [np.array(tree["history"][str(k)]) for k in range(len(self.bodies))]
        self.fem_history = [np.array(tree["fem_history"][str(k)]) for k in range(len(self.fem))]
        self.fem_force = [np.array(tree["fem_force"][str(k)]) for k in range(len(self.fem))]
        for s, f in zip(self.fem, self.fem_force):
            s[3](f)
        self.active = np.array(tree["active"], dtype=np.int64)
        self.contact_on = {k: np.array(tree["contact_on"][k]) for k in self.contact_on}
        self.substeps = int(tree["substeps"])
