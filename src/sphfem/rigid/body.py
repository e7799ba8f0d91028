"""One rigid body: its state (centre of mass, velocity, orientation quaternion, angular momentum) and its motion.

Frame: a point of the body is ``x = c + R(q) x_local`` (:mod:`sphfem.rigid.shape`). The update is symplectic Euler
(a kick with the forces at t_n, then a drift with the new velocities), the explicit step the fluid's leapfrog and
the FEM's central difference take in the common time loop:

    v += dt F / M;  c += dt v;  L += dt T;  omega = S (S^T I S)^-1 S^T L;  q = exp(omega dt / 2) q

with ``I = R I_local R^T`` the current inertia (about the centre; about the pivot for a pinned body) and ``S`` the
basis of the rotations the body is free to make (all three, the hinge axis, or z in 2-D): the torque of a held
rotation is taken by the support. The quaternion's update is the exact turn by omega dt (Rodrigues), so the
body stays rigid. In 2-D the same update turns about z only.
"""

from __future__ import annotations

import math

import numpy as np

from .shape import body_shape, initial_rotation, shell_points, surface_mesh

AXES = "xyz"


def quat_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of a unit quaternion [w, x, y, z]."""
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def quat_from_matrix(r: np.ndarray) -> np.ndarray:
    """Unit quaternion [w, x, y, z] of a rotation matrix (Shepperd's method)."""
    tr = np.trace(r)
    k = int(np.argmax([tr, r[0, 0], r[1, 1], r[2, 2]]))
    if k == 0:
        w = 0.5 * math.sqrt(1.0 + tr)
        q = [w, (r[2, 1] - r[1, 2]) / (4 * w), (r[0, 2] - r[2, 0]) / (4 * w), (r[1, 0] - r[0, 1]) / (4 * w)]
    else:
        i, j, m = k - 1, k % 3, (k + 1) % 3
        s = 0.5 * math.sqrt(1.0 + r[i, i] - r[j, j] - r[m, m])
        q = [0.0, 0.0, 0.0, 0.0]
        q[0] = (r[m, j] - r[j, m]) / (4 * s)
        q[1 + i] = s
        q[1 + j] = (r[j, i] + r[i, j]) / (4 * s)
        q[1 + m] = (r[m, i] + r[i, m]) / (4 * s)
    q = np.array(q)
    return q / np.linalg.norm(q)


def quat_turn(q: np.ndarray, omega: np.ndarray, dt: float) -> np.ndarray:
    """q turned by the rotation vector omega dt (world frame): exp(omega dt / 2) * q, normalised."""
    angle = float(np.linalg.norm(omega)) * dt
    if angle == 0.0:
        return q
    axis = omega / np.linalg.norm(omega)
    s = math.sin(0.5 * angle)
    a = np.array([math.cos(0.5 * angle), *(s * axis)])
    w0, x0, y0, z0 = a
    w1, x1, y1, z1 = q
    out = np.array([w0 * w1 - x0 * x1 - y0 * y1 - z0 * z1,
                    w0 * x1 + x0 * w1 + y0 * z1 - z0 * y1,
                    w0 * y1 - x0 * z1 + y0 * w1 + z0 * x1,
                    w0 * z1 + x0 * y1 - y0 * x1 + z0 * w1])
    return out / np.linalg.norm(out)


def rotation_vector(r: np.ndarray) -> np.ndarray:
    """Axis times angle (rad) of a rotation matrix."""
    q = quat_from_matrix(r)
    if q[0] < 0:
        q = -q
    s = float(np.linalg.norm(q[1:]))
    if s < 1e-15:
        return 2.0 * q[1:]
    return 2.0 * math.atan2(s, q[0]) * q[1:] / s


def free_rotation(basis: np.ndarray, inertia: np.ndarray, momentum: np.ndarray) -> np.ndarray:
    """omega = S (S^T I S)^-1 S^T L: the angular velocity of the free rotations ``basis`` (3, k)."""
    if basis.shape[1] == 0:
        return np.zeros(3)
    reduced = basis.T @ inertia @ basis
    return basis @ np.linalg.solve(reduced, basis.T @ momentum)


def table_at(table: np.ndarray | None, t: float, n: int) -> np.ndarray:
    """Linear interpolation of rows [t, components...] at t; zero before the first row, the last row after it."""
    out = np.zeros(3)
    if table is None or t < table[0, 0]:
        return out
    for d in range(n):
        out[d] = np.interp(t, table[:, 0], table[:, 1 + d])
    return out


class RigidBody:
    """A ``[[body]]`` of the case: shape, mass properties, boundary particles in its frame, state and motion."""

    def __init__(self, case, index: int):
        spec = case.body[index]
        dim = case.dim
        self.spec = spec
        self.name = spec.name
        self.index = index
        self.dim = dim
        self.motion = spec.motion
        dx = case.particles.dx
        self.shape = body_shape(spec, dim)
        sh = self.shape
        if spec.density is not None:
            self.mass = spec.density * sh.volume
        elif spec.mass is not None:
            self.mass = spec.mass
        else:
            self.mass = math.inf  # prescribed without a mass: a kinematic body
        density = self.mass / sh.volume
        if spec.inertia is not None:
            i = spec.inertia
            self.inertia_local = (np.diag([0.0, 0.0, i[0]]) if dim == 2 else
                                  np.array([[i[0], i[3], i[4]], [i[3], i[1], i[5]], [i[4], i[5], i[2]]]))
        else:
            self.inertia_local = density * sh.inertia if math.isfinite(density) else np.zeros((3, 3))
        self.local, depth = shell_points(sh, spec.min, spec.max, dx, case.particles.boundary_layers)
        if len(self.local) == 0:
            raise ValueError(f"body[{index}] ({spec.name}): no lattice point of spacing dx = {dx:g} inside it; "
                             "make it larger or dx smaller")
        if sh.kind == "sphere":  # contact on the exact sphere: its centre with its radius
            self.contact_local, self.contact_radius = np.zeros((1, dim)), np.array([sh.radius])
        else:  # the outermost particles, balls as deep as they lie under the surface
            outer = depth < dx
            self.contact_local, self.contact_radius = self.local[outer], depth[outer]
        self.outline = surface_mesh(sh, spec)
        self.q0 = quat_from_matrix(initial_rotation(spec, dim))
        g = np.zeros(3)
        g[:dim] = case.gravity
        self.gravity = g
        # free translations and the basis of free rotations
        held = set(spec.fixed)
        self.lin_free = np.array([AXES[a] not in held for a in range(3)], dtype=bool)
        self.lin_free[dim:] = False
        if spec.motion == "pinned":
            self.lin_free[:] = False
            if dim == 2:
                rot = [np.array([0.0, 0.0, 1.0])]
            elif spec.axis is not None:
                rot = [np.asarray(spec.axis, float) / np.linalg.norm(spec.axis)]
            else:
                rot = list(np.eye(3))
        else:
            axes = [2] if dim == 2 else [0, 1, 2]
            rot = [np.eye(3)[a] for a in axes if f"r{AXES[a]}" not in held]
        self.rot_basis = np.array(rot).T.reshape(3, len(rot))
        self.pivot = np.zeros(3)
        if spec.pivot is not None:
            self.pivot[:dim] = spec.pivot
        self.tables = [None if t is None else np.asarray(t, dtype=float)
                       for t in (spec.velocity_table, spec.angular_velocity_table)]
        # state
        self.c = np.zeros(3)
        self.c[:dim] = sh.centre
        self.v = np.zeros(3)
        if spec.velocity is not None:
            self.v[:dim] = spec.velocity
        if spec.motion == "free":
            self.v[~self.lin_free] = 0.0  # a held translation does not move
        omega = np.zeros(3)
        if spec.angular_velocity is not None:
            omega[3 - len(spec.angular_velocity):] = spec.angular_velocity
        self.q = self.q0.copy()
        self.pivot_local = quat_matrix(self.q).T @ (self.pivot - self.c)  # the pivot in the body's frame
        self.omega = self._project(omega)
        self.L = self._inertia_world() @ self.omega  # about the centre (free) or the pivot (pinned)
        if spec.motion == "pinned":
            self.v = np.cross(self.omega, self.c - self.pivot)
        self.angle = 0.0  # 2-D: the turn since the start, unwrapped (rad)
        self.f_fluid = np.zeros(3)  # fluid force and its moment about the centre, set by the coupling (N, N m)
        self.t_fluid = np.zeros(3)
        self.f_contact = np.zeros(3)  # contact force and moment (about the centre) on the body, mean of the last step
        self.t_contact = np.zeros(3)

    # -- kinematics --------------------------------------------------------------------------------
    @property
    def rotation(self) -> np.ndarray:
        return quat_matrix(self.q)

    def world(self, local: np.ndarray) -> np.ndarray:
        """World positions (n, 3) of points given in the body's frame (n, dim)."""
        loc = np.zeros((local.shape[0], 3))
        loc[:, : local.shape[1]] = local
        return self.c + loc @ self.rotation.T

    def to_local(self, pts: np.ndarray) -> np.ndarray:
        """Body-frame coordinates (n, dim) of world points (n, 3)."""
        return ((pts - self.c) @ self.rotation)[:, : self.dim]

    def depth(self, pts: np.ndarray) -> np.ndarray:
        """Signed depth in the body, in its current pose, of world points (n, dim or 3)."""
        p = np.zeros((pts.shape[0], 3))
        p[:, : pts.shape[1]] = pts
        return self.shape.depth(self.to_local(p))

    def depth_normal(self, pts: np.ndarray, eps: float) -> tuple[np.ndarray, np.ndarray]:
        """Signed depth of world points (n, 3) in the body in its current pose, and its outward normals (n, 3)."""
        depth, normal = self.shape.depth_normal(self.to_local(pts), eps)
        return depth, normal @ self.rotation.T

    def point_velocity(self, pts: np.ndarray) -> np.ndarray:
        return self.v + np.cross(self.omega, pts - self.c)

    def turned(self) -> np.ndarray:
        """The turn since the start: 2-D [angle] (rad, unwrapped), 3-D the rotation vector (rad)."""
        if self.dim == 2:
            return np.array([self.angle])
        return rotation_vector(self.rotation @ quat_matrix(self.q0).T)

    @property
    def kinematic(self) -> bool:
        """Moved by its tables only (forces do not act on it)."""
        return self.motion == "prescribed"

    def _inertia_world(self) -> np.ndarray:
        r = self.rotation
        i = self.inertia_local
        if self.motion == "pinned":
            a = -self.pivot_local
            i = i + self.mass * (a @ a * np.eye(3) - np.outer(a, a))
        return r @ i @ r.T

    def _project(self, omega: np.ndarray) -> np.ndarray:
        s = self.rot_basis
        return s @ (s.T @ omega)

    # -- motion ------------------------------------------------------------------------------------
    def step(self, dt: float, t: float, force: np.ndarray, torque: np.ndarray) -> None:
        """Advance by dt from time t under ``force`` (N) and ``torque`` about the centre (N m), both besides
        gravity (held: the fluid's and the contacts' of this sub-step)."""
        if self.motion == "prescribed":
            self.v = table_at(self.tables[0], t + 0.5 * dt, self.dim)
            self.omega = table_at(self.tables[1], t + 0.5 * dt, 1 if self.dim == 2 else 3)
            if self.dim == 2:
                self.omega = np.array([0.0, 0.0, self.omega[0]])
            self.c = self.c + dt * self.v
        elif self.motion == "pinned":
            arm = self.c - self.pivot
            self.L = self.L + dt * (torque + np.cross(arm, force + self.mass * self.gravity))
            self.omega = free_rotation(self.rot_basis, self._inertia_world(), self.L)
        else:
            acc = force / self.mass + self.gravity
            self.v = np.where(self.lin_free, self.v + dt * acc, self.v)
            self.c = self.c + dt * self.v
            self.L = self.L + dt * torque
            self.omega = free_rotation(self.rot_basis, self._inertia_world(), self.L)
        self.q = quat_turn(self.q, self.omega, dt)
        self.angle += self.omega[2] * dt
        if self.motion == "pinned":
            self.c = self.pivot + self.rotation @ (-self.pivot_local)
            self.v = np.cross(self.omega, self.c - self.pivot)

    def momentum(self) -> tuple[np.ndarray, np.ndarray]:
        """Linear momentum and angular momentum about the origin (kg m/s, kg m^2/s)."""
        p = self.mass * self.v
        spin = self.L if self.motion == "free" else self.rotation @ self.inertia_local @ self.rotation.T @ self.omega
        return p, spin + np.cross(self.c, p)

    # -- checkpoint and output ---------------------------------------------------------------------
    STATE = ("c", "v", "q", "L", "omega", "angle", "f_fluid", "t_fluid", "f_contact", "t_contact")

    def checkpoint(self) -> dict:
        return {k: np.array(getattr(self, k)) for k in self.STATE}

    def restore(self, tree: dict) -> None:
        for k in self.STATE:
            v = np.asarray(tree[k], dtype=float)
            setattr(self, k, float(v) if v.ndim == 0 else v.copy())

    def part(self) -> tuple[str, np.ndarray, dict, tuple]:
        """(name, points, point data, cells) of the body's outline in its current pose for the VTK snapshot."""
        pts_local, cells, kind = self.outline
        pts = self.world(pts_local)
        n = len(pts)
        data = {"velocity": self.point_velocity(pts)[:, : self.dim],
                "orientation": np.tile(self.q, (n, 1)), "angular_velocity": np.tile(self.omega, (n, 1))}
        return f"body_{self.name}", pts[:, : self.dim], data, (kind, cells)
