"""One deformable FEM body as a system of the simulation: mesh, material, supports, loads, dynamics, probes.

:class:`SolidBody` owns its state (u, v, a per node) and knows nothing of the time loop: ``step(dt)`` advances
it by explicit central difference; ``dt_next`` is its stable step. ``analysis = "static"`` solves K u = f once.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..budget import check_steps
from ..case.load import CaseError
from ..case.schema import Case, Solid
from ..errors import Unstable
from . import mesh as meshes
from .assembly import (
    InternalForce,
    accelerations,
    body_force,
    central_difference,
    facet_traction,
    geometry,
    lumped_mass,
    quadrature_stresses,
    stiffness,
    strain_energy,
)
from .dynamics import max_frequency, solve_static, stable_dt
from .materials import MATERIALS, NEO_HOOKEAN, cauchy, lame

SETTLE_ITERATIONS = 30
SETTLE_TOL = 1e-9  # residual / largest load of the initial equilibrium


def build_mesh(spec: Solid, base: Path | None, key: str) -> meshes.Mesh:
    m = spec.mesh
    try:
        if m.kind in ("rectangle", "box") and (min(m.divisions) < 1 or any(b <= a for a, b in zip(m.min, m.max))):
            raise meshes.MeshError(f"min {m.min}, max {m.max}, divisions {m.divisions}: needs max > min and divisions >= 1")
        if m.kind == "rectangle":
            mesh = meshes.rectangle(m.min, m.max, m.divisions, spec.element)
        elif m.kind == "box":
            mesh = meshes.box(m.min, m.max, m.divisions, spec.element)
        elif m.kind == "polygon":
            mesh = meshes.polygon(m.vertices, m.size, spec.element)
        else:
            path = Path(m.path)
            if not path.is_absolute() and base is not None:
                path = base / path
            if not path.exists():
                raise meshes.MeshError(f"{path}: no such mesh file")
            mesh = meshes.read(path, spec.element)
        meshes.check_mesh(mesh, key)
    except meshes.MeshError as exc:
        raise CaseError(f"{key}.mesh: {exc}") from None
    return mesh


class SolidBody:
    """A deformable obstacle: total-Lagrangian FEM with lumped mass."""

    def __init__(self, case: Case, index: int, base: Path | None = None, fluid_dt: float | None = None):
        """``fluid_dt``: the fluid's step in a fluid case (a body needing too many sub-steps is refused)."""
        spec = case.solid[index]
        self.spec = spec
        self.name = spec.name
        key = f"solid[{index}]"
        self.mesh = build_mesh(spec, base, key)
        mesh = self.mesh
        dim = mesh.dim
        self.dim = dim
        plane_stress = dim == 2 and spec.plane == "stress"
        if plane_stress and spec.material == "neo_hookean":
            raise CaseError(f"{key}.plane = 'stress': not available for neo_hookean (use 'strain', or linear / svk)")
        self.lam, self.mu = lame(spec.E, spec.nu, plane_stress)
        self._lam3, _ = lame(spec.E, spec.nu, False)
        self.plane_stress = plane_stress
        self.mat = MATERIALS[spec.material]
        t = spec.thickness if dim == 2 else 1.0
        self.geo = geometry(mesh, t)
        self.force = InternalForce(mesh, self.geo, self.mat, self.lam, self.mu)
        self.mass = lumped_mass(mesh, spec.density, t)
        n = len(mesh.points)
        self.u = np.zeros((n, dim))
        self.v = np.zeros((n, dim))
        self.a = np.zeros((n, dim))
        self.f_int = np.zeros((n, dim))
        self._kv = np.zeros((n, dim))
        self.fixed = np.zeros((n, dim), dtype=bool)
        self.u_fixed = np.zeros((n, dim))
        for j, fx in enumerate(spec.fix):
            sel = self._nodes_in(fx.min, fx.max)
            if not sel.any():
                raise CaseError(f"{key}.fix[{j}]: region min {fx.min}, max {fx.max} holds no node of the mesh")
            comps = fx.components if fx.components is not None else list(range(dim))
            for c in comps:
                if not 0 <= c < dim:
                    raise CaseError(f"{key}.fix[{j}].components: {c} is not an axis of a {dim}-D body")
            disp = fx.displacement if fx.displacement is not None else [0.0] * len(comps)
            if len(disp) != len(comps):
                raise CaseError(f"{key}.fix[{j}].displacement = {disp}: needs one value per component {comps}")
            for c, val in zip(comps, disp):
                self.fixed[sel, c] = True
                self.u_fixed[sel, c] = val
        self.f_ext = np.zeros((n, dim))
        self.f_coupling = np.zeros((n, dim))  # fluid forces on the nodes (set by the coupling)
        g = case.gravity
        for j, ld in enumerate(spec.load):
            if ld.kind == "gravity":
                self.f_ext += body_force(mesh, spec.density, ld.acceleration or g, t)
            elif ld.kind == "nodal":
                node = int(np.argmin(np.linalg.norm(mesh.points - np.asarray(ld.position), axis=1)))
                self.f_ext[node] += ld.force
            else:  # pressure or traction on the boundary faces inside the region
                facets = meshes.boundary_facets(mesh)
                inside = self._nodes_in(ld.min, ld.max)
                chosen = facets[np.all(inside[facets], axis=1)]
                if len(chosen) == 0:
                    raise CaseError(f"{key}.load[{j}]: region min {ld.min}, max {ld.max} holds no boundary face")
                self.f_ext += facet_traction(mesh, chosen, ld.traction, ld.pressure or 0.0, t)
        self.alpha, self.beta = spec.damping
        self.static = spec.analysis == "static"
        dt_element = stable_dt(mesh, self.lam, self.mu, spec.density)
        if not self.static:
            # the element estimate can exceed the exact limit 2/omega_max (quadratic elements, nu -> 0.5):
            # bound it by omega_max from power iteration (which converges from below: 5 % margin)
            omega = 1.05 * max_frequency(self.force, self.mass, ~self.fixed)
            dt = min(dt_element, 2.0 / omega)
            if self.beta > 0:  # stiffness damping lowers the stable step: dt <= 2/omega (sqrt(1+xi^2) - xi)
                xi = 0.5 * self.beta * omega
                dt = min(dt, 2.0 / omega * (np.sqrt(1 + xi * xi) - xi))
            self.dt_next = spec.cfl * dt
            check_steps(case, index, self.dt_next, fluid_dt)
        self._free = (~self.fixed).astype(np.float64)
        self.u[self.fixed] = self.u_fixed[self.fixed]
        if self.static:
            if self.mat != 0:
                raise CaseError(f"{key}.analysis = 'static': the static solve is linear; use material = 'linear'")
            K = stiffness(mesh, self.geo, self.lam, self.mu)
            self.u = solve_static(K, self.f_ext, self.fixed, self.u_fixed)
            self.dt_next = np.inf
        initial = spec.initial or ("static" if case.fluid else "unloaded")
        self.initial_residual = 0.0
        try:
            if not self.static and initial == "static" and np.any(self.f_ext):
                self._settle(key)
            self._accelerate()
        except Unstable as exc:  # before the first step: the input's fault (a held displacement, a load)
            raise CaseError(f"{key}: {str(exc).removeprefix(f'solid {self.name!r}: ')} at the start: check its fix "
                            "displacements and loads") from None

    def _settle(self, key: str) -> None:
        """Start in equilibrium under the constant loads: a linear static solve, then modified Newton iterations
        u += K0^-1 (f_ext - f_int(u)) with the small-strain stiffness K0, for the nonlinear materials."""
        K = stiffness(self.mesh, self.geo, self.lam, self.mu)
        self.u = solve_static(K, self.f_ext, self.fixed, self.u_fixed)
        scale = float(np.abs(self.f_ext * self._free).max())
        zero = np.zeros_like(self.u)
        for _ in range(SETTLE_ITERATIONS):
            self._accelerate()  # f_int of u (v = 0)
            r = (self.f_ext - self.f_int) * self._free
            self.initial_residual = float(np.abs(r).max()) / scale
            if self.mat == 0 or self.initial_residual < SETTLE_TOL:
                break
            self.u += solve_static(K, r, self.fixed, zero)
        else:
            raise CaseError(f"{key}.initial = 'static': no equilibrium under the loads after {SETTLE_ITERATIONS} "
                            f"Newton iterations (residual {self.initial_residual:.2g} of the load); use 'unloaded'")
        self.v[:] = 0.0

    def _nodes_in(self, lo, hi) -> np.ndarray:
        p = self.mesh.points
        tol = 1e-9 * max(1.0, float(np.ptp(p)))
        return np.all((p >= np.asarray(lo) - tol) & (p <= np.asarray(hi) + tol), axis=1)

    def _system(self) -> tuple:
        """The arguments after (u, v, a) of the compiled dynamics: mass, forces, held dofs, mesh, material."""
        f = self.force
        return (self.mass, self.f_ext + self.f_coupling, self._free, f.cells, self.geo.dndx, self.geo.wdet, self.mat,
                self.lam, self.mu, self.alpha, self.beta, f.fe, self.f_int, self._kv, f.jmin)

    def _check_inversion(self, jm: float, when: str) -> None:
        if jm <= 0.0:
            e = int(np.argmin(self.force.jmin))
            raise Unstable(f"solid {self.name!r}: element {e} inverted (det F <= 0) {when}")

    def _accelerate(self) -> None:
        """a (and f_int) for the current u, v and loads."""
        self._check_inversion(accelerations(self.u, self.v, self.a, *self._system()), "in the current state")

    def step(self, dt: float, t_new: float, substeps: int = 1) -> None:
        """Advance by dt in ``substeps`` equal central-difference steps (each <= dt_next for stability)."""
        if self.static:
            return
        # held dofs follow their prescribed displacement: u stays at u_fixed (a = 0, v = 0 there)
        jm = central_difference(substeps, dt / substeps, self.u, self.v, self.a, *self._system())
        self._check_inversion(jm, f"by t = {t_new:.6g} s")
        if not np.all(np.isfinite(self.u)):
            raise Unstable(f"solid {self.name!r}: non-finite displacement at t = {t_new:.6g} s")

    # -- checkpoint ----------------------------------------------------------------------------------
    STATE = ("u", "v", "a", "f_int", "_kv", "f_coupling")

    def checkpoint(self) -> dict:
        """u, v, a and the forces of the last step, and the reference mesh (a resume refuses another mesh)."""
        tree = {name.lstrip("_"): getattr(self, name) for name in self.STATE}
        tree.update(points=self.mesh.points, cells=self.mesh.cells)
        return tree

    def restore(self, tree: dict, key: str) -> None:
        if tree["points"].shape != self.mesh.points.shape or not (
                np.array_equal(tree["points"], self.mesh.points) and np.array_equal(tree["cells"], self.mesh.cells)):
            raise CaseError(f"{key}.mesh: not the mesh of the checkpoint ({len(tree['points'])} nodes there, "
                            f"{len(self.mesh.points)} now); a resumed run keeps its mesh")
        for name in self.STATE:
            setattr(self, name, np.ascontiguousarray(tree[name.lstrip("_")]))

    # -- output ------------------------------------------------------------------------------------
    def kinetic_energy(self) -> float:
        return float(0.5 * np.sum(self.mass[:, None] * self.v**2))

    def strain_energy(self) -> float:
        return float(strain_energy(self.mesh.cells, self.geo.dndx, self.geo.wdet, self.u, self.mat, self.lam, self.mu))

    def reaction(self) -> np.ndarray:
        """Sum of the support forces on the held nodes: f_int - f_ext + M a there (a = 0 on held dofs)."""
        r = (self.f_int - self.f_ext) * self.fixed
        return r.sum(axis=0)

    def element_stress(self) -> tuple[np.ndarray, np.ndarray]:
        """Cauchy stress (ne, 3, 3) averaged over each element's quadrature points, and the Green-Lagrange strain."""
        ne, nq, _, dim = self.geo.dndx.shape
        F = np.empty((ne, nq, dim, dim))
        P = np.empty_like(F)
        quadrature_stresses(self.mesh.cells, self.geo.dndx, self.u, self.mat, self.lam, self.mu, F, P)
        if self.mat == 0:
            sig2 = P  # small strain: sigma = P
        else:
            sig2 = cauchy(P, F)
        sig = np.zeros((ne, nq, 3, 3))
        sig[..., :dim, :dim] = sig2
        if dim == 2 and not self.plane_stress:
            # plane strain: sigma_33 from the material with F33 = 1
            if self.mat == NEO_HOOKEAN:
                J = np.linalg.det(F)
                sig[..., 2, 2] = self.lam * np.log(J) / J
            else:
                nu_ratio = self.lam / (2 * (self.lam + self.mu))
                sig[..., 2, 2] = nu_ratio * (sig2[..., 0, 0] + sig2[..., 1, 1])
        strain = 0.5 * (np.einsum("...ki,...kj->...ij", F, F) - np.eye(dim))
        return sig.mean(axis=1), strain.mean(axis=1)

    @staticmethod
    def von_mises(sig: np.ndarray) -> np.ndarray:
        s = sig - np.trace(sig, axis1=-2, axis2=-1)[..., None, None] * np.eye(3) / 3
        return np.sqrt(1.5 * np.einsum("...ij,...ij->...", s, s))

    def displacement_at(self, point) -> np.ndarray:
        """Displacement interpolated at a reference point (shape functions of the element that contains it)."""
        el = self.mesh.element
        p = np.asarray(point, dtype=float)
        corners = self.mesh.points[self.mesh.cells[:, : el.corners]]
        # barycentric coordinates of the corner simplex (exact for straight-sided elements)
        T = np.transpose(corners[:, 1:] - corners[:, :1], (0, 2, 1))
        xi = np.linalg.solve(T, (p - corners[:, 0])[..., None])[..., 0]
        bary = np.concatenate([1 - xi.sum(axis=1, keepdims=True), xi], axis=1)
        e = int(np.argmax(bary.min(axis=1)))
        n = el.shape(xi[e])
        return n @ self.u[self.mesh.cells[e]]

    def parts(self) -> list[tuple[str, np.ndarray, dict, dict]]:
        sig, strain = self.element_stress()
        pts = self.mesh.points
        data = {"displacement": self.u, "velocity": self.v}
        cells = {"cauchy_stress": sig.reshape(len(sig), 9), "von_mises": self.von_mises(sig),
                 "green_strain": strain.reshape(len(strain), -1)}
        return [(f"solid_{self.name}", pts + self.u, data, cells)]
