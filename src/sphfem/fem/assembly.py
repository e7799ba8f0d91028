"""Element integrals: reference geometry, internal forces (numba), lumped mass, linear stiffness, loads.

Total Lagrangian: f_int[a] = sum_q w_q det(J_q) t  P(F_q) . dN_a/dX(q), with F = I + sum_a u_a (x) dN_a/dX and
t the thickness in 2-D. The internal-force pass is one parallel loop over elements writing element vectors,
followed by a serial scatter to the nodes (no atomics, so it ports to a GPU with a coloured or atomic scatter).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from ..sph.integrator import FASTMATH
from .elements import mass_rule
from .materials import LINEAR, energy_density, stress
from .mesh import Mesh


@dataclass(slots=True)
class Geometry:
    """Reference-configuration data at the quadrature points.

    dndx (ne, nq, nodes, dim) 1/m -- shape-function gradients dN/dX
    wdet (ne, nq) m^dim (times thickness in 2-D) -- quadrature weight x det J
    """

    dndx: np.ndarray
    wdet: np.ndarray


def geometry(mesh: Mesh, thickness: float = 1.0) -> Geometry:
    el = mesh.element
    x = mesh.points[mesh.cells]  # (ne, nodes, dim)
    dn = np.stack([el.dshape(xi) for xi in el.points])  # (nq, nodes, dim)
    jac = np.einsum("eai,qaj->eqij", x, dn)  # dX_i/dxi_j
    det = np.linalg.det(jac)
    inv = np.linalg.inv(jac)  # dxi/dX
    dndx = np.einsum("qaj,eqjk->eqak", dn, inv)
    wdet = det * el.weights[None, :] * (thickness if el.dim == 2 else 1.0)
    return Geometry(np.ascontiguousarray(dndx), np.ascontiguousarray(wdet))


@nb.njit(cache=True, fastmath=FASTMATH, inline="always")
def _gradient(e, q, cells, dndx, u, F):
    """F = I + sum_a u_a (x) dN_a/dX at quadrature point q of element e."""
    nn, dim = dndx.shape[2], dndx.shape[3]
    for i in range(dim):
        for j in range(dim):
            s = 1.0 if i == j else 0.0
            for a in range(nn):
                s += u[cells[e, a], i] * dndx[e, q, a, j]
            F[i, j] = s


@nb.njit(cache=True, fastmath=FASTMATH, inline="always")
def _element_force(e, cells, dndx, wdet, u, mat, lam, mu, fe, F, P, work):
    """Internal force of element e into fe[e]; returns its smallest det F."""
    _, nq, nn, dim = dndx.shape
    for a in range(nn):
        for i in range(dim):
            fe[e, a, i] = 0.0
    jm = 1e300
    for q in range(nq):
        _gradient(e, q, cells, dndx, u, F)
        J = stress(mat, F, lam, mu, dim, P, work)
        if J < jm:
            jm = J
        w = wdet[e, q]
        for a in range(nn):
            for i in range(dim):
                s = 0.0
                for j in range(dim):
                    s += P[i, j] * dndx[e, q, a, j]
                fe[e, a, i] += w * s
    return jm


@nb.njit(cache=True, parallel=True, fastmath=FASTMATH)
def element_forces(cells, dndx, wdet, u, mat, lam, mu, fe, jmin):
    """fe (ne, nodes, dim): internal force of each element; jmin (ne,): smallest det F (inversion check)."""
    dim = dndx.shape[3]
    for e in nb.prange(dndx.shape[0]):
        F = np.empty((dim, dim))
        P = np.empty((dim, dim))
        work = np.empty((dim, dim))
        jmin[e] = _element_force(e, cells, dndx, wdet, u, mat, lam, mu, fe, F, P, work)


@nb.njit(cache=True, fastmath=FASTMATH)
def element_forces_serial(cells, dndx, wdet, u, mat, lam, mu, fe, jmin):
    """:func:`element_forces` in one thread: for the many small passes of FEM sub-cycling."""
    dim = dndx.shape[3]
    F = np.empty((dim, dim))
    P = np.empty((dim, dim))
    work = np.empty((dim, dim))
    for e in range(dndx.shape[0]):
        jmin[e] = _element_force(e, cells, dndx, wdet, u, mat, lam, mu, fe, F, P, work)


@nb.njit(cache=True)
def scatter(cells, fe, out):
    out[:] = 0.0
    ne, nn, dim = fe.shape
    for e in range(ne):
        for a in range(nn):
            n = cells[e, a]
            for i in range(dim):
                out[n, i] += fe[e, a, i]


@nb.njit(cache=True, parallel=True)
def quadrature_stresses(cells, dndx, u, mat, lam, mu, F, P):
    """F and the first Piola-Kirchhoff stress P at every quadrature point: (ne, nq, dim, dim) each."""
    dim = dndx.shape[3]
    for e in nb.prange(dndx.shape[0]):
        work = np.empty((dim, dim))
        for q in range(dndx.shape[1]):
            _gradient(e, q, cells, dndx, u, F[e, q])
            stress(mat, F[e, q], lam, mu, dim, P[e, q], work)


@nb.njit(cache=True)
def strain_energy(cells, dndx, wdet, u, mat, lam, mu):
    ne, nq, _, dim = dndx.shape
    F = np.empty((dim, dim))
    total = 0.0
    for e in range(ne):
        for q in range(nq):
            _gradient(e, q, cells, dndx, u, F)
            total += wdet[e, q] * energy_density(mat, F, lam, mu, dim)
    return total


class InternalForce:
    """f_int(u) for one mesh and material, with its scratch arrays."""

    def __init__(self, mesh: Mesh, geo: Geometry, mat: int, lam: float, mu: float):
        self.cells = mesh.cells
        self.geo = geo
        self.mat, self.lam, self.mu = mat, lam, mu
        ne, _, nn, dim = geo.dndx.shape
        self.fe = np.zeros((ne, nn, dim))
        self.jmin = np.zeros(ne)

    def __call__(self, u: np.ndarray, out: np.ndarray, linear: bool = False) -> np.ndarray:
        mat = LINEAR if linear else self.mat
        element_forces(self.cells, self.geo.dndx, self.geo.wdet, u, mat, self.lam, self.mu, self.fe, self.jmin)
        scatter(self.cells, self.fe, out)
        return out


def lumped_mass(mesh: Mesh, density: float, thickness: float = 1.0) -> np.ndarray:
    """HRZ lumped nodal masses (n,) kg: diagonal of the consistent mass scaled to the element mass."""
    el = mesh.element
    pts, w = mass_rule(el)
    x = mesh.points[mesh.cells]
    n = np.stack([el.shape(p) for p in pts])  # (nq, nodes)
    dn = np.stack([el.dshape(p) for p in pts])
    det = np.linalg.det(np.einsum("eai,qaj->eqij", x, dn))  # (ne, nq)
    t = thickness if el.dim == 2 else 1.0
    diag = density * t * np.einsum("eq,q,qa->ea", det, w, n * n)
    emass = density * t * np.einsum("eq,q->e", det, w)
    diag *= (emass / diag.sum(axis=1))[:, None]
    m = np.zeros(len(mesh.points))
    np.add.at(m, mesh.cells, diag)
    return m


def stiffness(mesh: Mesh, geo: Geometry, lam: float, mu: float):
    """Small-strain stiffness matrix (scipy CSR, ndof = n dim, dof = node * dim + component)."""
    from scipy.sparse import coo_matrix

    ne, nq, nn, dim = geo.dndx.shape
    ncomp = 3 if dim == 2 else 6
    # B (ne, nq, ncomp, nn*dim) in Voigt notation with engineering shear strains
    B = np.zeros((ne, nq, ncomp, nn * dim))
    g = geo.dndx
    if dim == 2:
        B[..., 0, 0::2] = g[..., 0]
        B[..., 1, 1::2] = g[..., 1]
        B[..., 2, 0::2] = g[..., 1]
        B[..., 2, 1::2] = g[..., 0]
        D = np.array([[lam + 2 * mu, lam, 0], [lam, lam + 2 * mu, 0], [0, 0, mu]])
    else:
        for i in range(3):
            B[..., i, i::3] = g[..., i]
        for k, (i, j) in enumerate(((1, 2), (0, 2), (0, 1))):
            B[..., 3 + k, i::3] = g[..., j]
            B[..., 3 + k, j::3] = g[..., i]
        D = np.full((3, 3), lam) + 2 * mu * np.eye(3)
        D = np.block([[D, np.zeros((3, 3))], [np.zeros((3, 3)), mu * np.eye(3)]])
    ke = np.einsum("eq,eqci,cd,eqdj->eij", geo.wdet, B, D, B)
    dofs = (mesh.cells[:, :, None] * dim + np.arange(dim)).reshape(ne, -1)
    rows = np.repeat(dofs, nn * dim, axis=1).ravel()
    cols = np.tile(dofs, (1, nn * dim)).ravel()
    n = len(mesh.points) * dim
    return coo_matrix((ke.ravel(), (rows, cols)), shape=(n, n)).tocsr()


def body_force(mesh: Mesh, density: float, g, thickness: float = 1.0) -> np.ndarray:
    """Consistent nodal forces of a body force density rho g: (n, dim) N."""
    el = mesh.element
    geo_w = geometry(mesh, thickness).wdet  # (ne, nq)
    n = np.stack([el.shape(p) for p in el.points])  # (nq, nodes)
    # the element quadrature integrates N (degree <= 2) exactly
    fe = density * np.einsum("eq,qa->ea", geo_w, n)[..., None] * np.asarray(g, dtype=float)[None, None, :]
    out = np.zeros((len(mesh.points), el.dim))
    np.add.at(out, mesh.cells, fe)
    return out


def facet_traction(mesh: Mesh, facets: np.ndarray, traction=None, pressure: float = 0.0,
                   thickness: float = 1.0) -> np.ndarray:
    """Consistent nodal forces of a surface load on boundary facets, in the reference configuration.

    ``traction`` (dim,) is a force per area (Pa); ``pressure`` p pushes into the body (traction -p n).
    Facets as :func:`mesh.boundary_facets` gives them, whose node order makes (t_y, -t_x) in 2-D and
    (x1 - x0) x (x2 - x0) in 3-D the outward normal of a positively oriented element.
    """
    from .elements import ELEMENTS

    dim = mesh.dim
    out = np.zeros((len(mesh.points), dim))
    quad = mesh.element.order == 2
    tvec = np.zeros(dim) if traction is None else np.asarray(traction, dtype=float)
    if dim == 2:
        # Gauss 3-point on [0, 1] along the edge (a, b[, mid])
        s = np.array([0.1127016653792583, 0.5, 0.8872983346207417])
        w = np.array([5 / 18, 8 / 18, 5 / 18])
        if quad:
            shapes = np.stack([(1 - s) * (1 - 2 * s), s * (2 * s - 1), 4 * s * (1 - s)], axis=1)
        else:
            shapes = np.stack([1 - s, s], axis=1)
        for f in facets:
            t = mesh.points[f[1]] - mesh.points[f[0]]
            length = np.linalg.norm(t)
            normal = np.array([t[1], -t[0]]) / length
            load = (tvec - pressure * normal) * length * thickness
            for sk in range(3):
                out[f[: shapes.shape[1]]] += w[sk] * shapes[sk][:, None] * load[None, :]
        return out
    tri = ELEMENTS["t6" if quad else "t3"]
    pts = ELEMENTS["t6"].points  # degree-2 rule, weights 1/6 each on the reference triangle
    shapes = np.stack([tri.shape(xi) for xi in pts])
    for f in facets:
        c = mesh.points[f[:3]]
        an = 0.5 * np.cross(c[1] - c[0], c[2] - c[0])
        area = np.linalg.norm(an)
        load = (tvec - pressure * an / area) * area
        for k in range(3):
            out[f[: shapes.shape[1]]] += shapes[k][:, None] * load[None, :] / 3.0
    return out


PARALLEL_ELEMENTS = 20000


@nb.njit(cache=True)
def accelerations(u, v, a, mass, f_ext, free, cells, dndx, wdet, mat, lam, mu, alpha, beta, fe, fint, kv, jmin):
    """a = M^-1 (f_ext - f_int(u) - alpha M v - beta K v) on free dofs (``free`` 1, held 0); fint = f_int(u).

    Returns the smallest det F of u (<= 0: an element inverted).
    """
    n, dim = u.shape
    # a parallel region per call costs more than a small mesh's whole pass: thread only big meshes
    big = cells.shape[0] >= PARALLEL_ELEMENTS
    if big:
        element_forces(cells, dndx, wdet, u, mat, lam, mu, fe, jmin)
    else:
        element_forces_serial(cells, dndx, wdet, u, mat, lam, mu, fe, jmin)
    scatter(cells, fe, fint)
    jm = jmin.min()  # before the K v pass below overwrites jmin
    if beta > 0.0:
        if big:
            element_forces(cells, dndx, wdet, v, LINEAR, lam, mu, fe, jmin)
        else:
            element_forces_serial(cells, dndx, wdet, v, LINEAR, lam, mu, fe, jmin)
        scatter(cells, fe, kv)
    for i in range(n):
        for d in range(dim):
            f = f_ext[i, d] - fint[i, d] - alpha * mass[i] * v[i, d]
            if beta > 0.0:
                f -= beta * kv[i, d]
            a[i, d] = f / mass[i] * free[i, d]
    return jm


@nb.njit(cache=True)
def central_difference(n_steps, dt, u, v, a, mass, f_ext, free, cells, dndx, wdet, mat, lam, mu, alpha, beta,
                       fe, fint, kv, jmin):
    """``n_steps`` explicit central-difference (kick-drift-kick) steps of one body, all in compiled code.

    Accelerations from :func:`accelerations`. Returns the smallest det F met (<= 0: an element inverted, and the
    loop stops there).
    """
    n, dim = u.shape
    jm = 1e300
    for _ in range(n_steps):
        for i in range(n):
            for d in range(dim):
                v[i, d] += 0.5 * dt * a[i, d]
                u[i, d] += dt * v[i, d] * free[i, d]
        jm = min(jm, accelerations(u, v, a, mass, f_ext, free, cells, dndx, wdet, mat, lam, mu, alpha, beta,
                                   fe, fint, kv, jmin))
        for i in range(n):
            for d in range(dim):
                v[i, d] += 0.5 * dt * a[i, d]
        if jm <= 0.0:
            break
    return jm
