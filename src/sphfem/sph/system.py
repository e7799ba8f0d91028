"""The SPH fluid as one system of the simulation: particles, neighbour cells, one leapfrog step. It knows no other
system: boundary particles that a body moves are handed to it with the objects that move them.

:class:`FluidSystem` owns the particle state and knows nothing of the time loop: ``step(dt)`` advances it and
proposes the next time step (``dt_next``); :class:`sphfem.simulation.Simulation` picks the common step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numba as nb
import numpy as np
from scipy.spatial import cKDTree

from ..case.load import CaseError
from ..case.schema import Case
from ..errors import Unstable
from ..geometry.lattice import (
    LID_FACE,
    block_box,
    block_columns,
    box_cells,
    column_pressure,
    fluid_box,
    hydrostatic_pressure,
    layer_half,
    nearest_column,
    particle_volume,
    tank_edges,
    tank_faces,
    tank_walls,
)
from ..geometry.shapes import obstacle_bounds, obstacle_depth, obstacle_ghosts, obstacle_shell, outside_obstacles
from ..geometry.terrain import depth_below, floor_particles, layer_base, layer_pressure, load_terrain
from ..state import BOUNDARY, FLUID, LID, WALLS, Particles
from .boundary import WallPressure, box_ghosts, cover_debt, ground_table, guard_table, surface_planes
from .eos import EOS, density_at_pressure, pressures
from .integrator import (
    BAD_DENSITY,
    GUARDED,
    KEEP,
    NON_FINITE,
    OUT_OF_DOMAIN,
    continuity_velocity,
    ground_guard,
    kick,
    kick_drift,
    stable_dt,
)
from .kernels import KERNELS, kernel_w
from .materials import phase_of, phase_tables, resolve_materials, used_phases
from .neighbours import CellList, Grid, wet_cells
from .packing import relax
from .rheology import update_viscosity
from .sources import Inlet, Rain, advance_inlet
from .terms import VISCOSITY, PairParams, compute_rates

INLET = -3  # body id of source k's inlet buffer: INLET - k
FREE_SURFACE_DIV = {2: 1.5, 3: 2.75}  # div r below which a particle is at the free surface (DualSPHysics' values)
SPRAY_DIV = 0.25  # div r below this fraction of dim: spray, not shifted
SHIFT_MAX = 0.05  # longest shift in one step, in h
PACKED_GAP = 0.0  # dx: a fluid that is packed starts at every lattice point outside a curved surface or terrain
PACKED_CLEARANCE = 0.25  # dx: and keeps this far above a terrain while packed (a spacing under the first fluid layer)
DEPTH_MARGIN = 0.01  # dx: packing evaluates a solid's depth again at points that may have come this close to it


@dataclass(slots=True)
class Derived:
    """Numbers resolved from the case (SI units)."""

    dim: int
    dx: float
    h: float
    c0: float
    gravity: np.ndarray  # (3,)
    h_max: float
    domain_lo: np.ndarray  # (3,)
    domain_hi: np.ndarray  # (3,)
    periodic: np.ndarray  # (3,) uint8
    rho0: np.ndarray  # (n_phases + 1,) kg/m^3: each material's rest density, the boundary particles' last
    ghosts: np.ndarray  # (n_initial, 3) m: fixed ghost node of each initial particle id (ground, shaped obstacles), NaN if none
    planes: np.ndarray  # (n_initial, 4): the plane of each ground and obstacle particle id (with_planes), NaN if none
    packing: tuple[float, float] | None = None  # RMS of h |sum_j V_j grad W_ij| over the fluid before packing, after it


def with_planes(ph) -> bool:
    """Whether the ground's, obstacles' and bodies' particles get the plane they stand behind (the ``faces`` of
    :func:`sphfem.sph.terms.particle_rates`): for the laminar term's no-slip extrapolation and adami walls'
    Riemann term along the normal."""
    return ph.viscosity != "artificial" or ph.wall_pressure == "adami"


def sound_speed(case: Case) -> float:
    """c0 (m/s): physics.c0, or c0_factor sqrt(|g| H) with H the highest fluid level (a layer's depth)."""
    ph = case.physics
    if ph.c0 is not None:
        return ph.c0
    h_max = fluid_height(case)
    return ph.c0_factor * math.sqrt(max(float(np.linalg.norm(case.gravity)), 1e-12) * h_max)


def fluid_height(case: Case) -> float:
    """The highest fluid top above the floor (m): each box's top, or a layer's depth above the ground."""
    return max(b.max[-1] if b.depth is None else min(b.depth, b.max[-1]) for b in case.fluid)


def first_dt(case: Case) -> float:
    """The fluid's stable step at rest (s): sound speed, gravity and the largest viscosity of the materials in use."""
    materials = resolve_materials(case)
    laminar = case.physics.viscosity != "artificial"
    nu = max(materials[k].mu0 / materials[k].rho0 for k in used_phases(case)) if laminar else 0.0
    g = float(np.linalg.norm(case.gravity))
    return stable_dt(case.h_over_dx * case.particles.dx, sound_speed(case), 0.0, g, case.time.cfl, nu)


def tank_lattice(case: Case) -> np.ndarray | None:
    """The edges of the tank's body-centred cubes (:func:`sphfem.geometry.lattice.tank_edges`), which its fluid
    and walls share, or None on the cubic lattice. In an open tank the cubes stack up to the highest top of the
    fluid boxes (those without a level or a depth), so that it is whole."""
    if case.lattice != "bcc":
        return None
    tops = [b.max[-1] for b in case.fluid if b.level is None and b.depth is None]
    closed = case.tank.lid or bool((case.tank.periodic or [False])[-1])  # a lid, or a period vertically
    top = None if closed or not tops else max(tops)
    return tank_edges(case.tank.size, case.particles.dx, top)


def in_block(b, pts: np.ndarray, terrain, up: np.ndarray, dx: float, gap: float, half: float, size) -> np.ndarray:
    """Which lattice points (n, dim) lie in fluid block ``b``'s own region: its box (the cells of
    :func:`fluid_box`; a shaped block's points inside its polygon or surface), below its ``level`` by at least
    ``half`` (half the lattice's vertical layer spacing: :func:`sphfem.geometry.lattice.layer_half`), within its
    ``depth`` above the terrain's layer base (``gap``, :func:`sphfem.geometry.terrain.layer_base`); solids are
    not cut here; a shape is cut by the tank [0, ``size``]."""
    inside = np.ones(pts.shape[0], dtype=bool)
    box_lo, box_hi = block_box(b, dx, size)
    for a, (lo, n) in enumerate(zip(box_lo, box_cells(box_lo, box_hi, dx))):
        cell = np.floor((pts[:, a] - lo) / dx + 1e-9)
        inside &= (cell >= 0) & (cell < n)
    if b.shape != "box" and inside.any():  # the lattice points inside the shape (its depth as an obstacle's)
        inside[inside] = obstacle_depth(b, pts[inside]) > 1e-9 * dx
    if b.level is not None:  # below a surface level in the world: the height against gravity
        inside &= pts @ up <= b.level - half + 1e-9 * dx
    if b.depth is not None:  # a layer: depth (vertically) of lattice rows from the lowest one allowed
        inside &= depth_below(terrain, pts) < b.depth + layer_base(terrain, pts, dx, gap) - 1e-9 * dx
    return inside


def clear_of_solids(pts: np.ndarray, obstacles, cut_trees, terrain, dx: float, gap: float = 0.5) -> np.ndarray:
    """Which lattice points (n, dim) fluid may start at: outside the obstacles (:func:`outside_obstacles`, ``gap``
    dx outside a shape that is not a box), outside each body's surface and at least dx/2 from its particles
    (``cut_trees``: (depth function, KD-tree or None)), and ``gap`` dx off a terrain along its normal.

    ``gap = 0.5`` keeps the first fluid layer off the walls' outer particles (dx/2 inside the surface) as on a
    flat floor, but leaves on average dx/2 of the lattice empty along a surface between two lattice levels (the
    fluid short of mass by that much); ``gap = 0`` fills it, for a packing to spread out (:func:`pack_fluid`)."""
    clear = outside_obstacles(pts, obstacles, dx, gap)
    for depth, tree in cut_trees:
        clear &= depth(pts) <= 1e-9 * dx
        if tree is not None and clear.any():
            dist, _ = tree.query(pts[clear])
            clear[np.nonzero(clear)[0][dist < 0.5 * dx * (1.0 - 1e-9)]] = False
    if terrain is not None:  # a lake: the box above the ground, dx/2 off it along the normal
        clear &= depth_below(terrain, pts) * terrain.normal(pts[:, :2])[:, 2] >= (gap - 1e-9) * dx
    return clear


def seat_on_ground(walls: np.ndarray, terrain, size) -> np.ndarray:
    """The tank's side walls (n, 3) raised to stand on a terrain: each column of wall particles moved up by the
    ground's height at its foot (its footprint clipped into the tank), so that its lowest particle lies dx/2
    above the surface, a spacing above the ground's top particles. (Cut from the lattice where the ground lies
    between two lattice levels, the columns left gaps of up to 1.5 dx above the ground's particles at the foot
    of the walls, and packing pushed fluid into them.)"""
    return walls + np.column_stack([np.zeros((len(walls), 2)), terrain.height(np.clip(walls[:, :2], 0.0, size[:2]))])


def air_points(case: Case, fluid_tree: cKDTree, terrain, cut_trees, up: np.ndarray, reach: float) -> np.ndarray:
    """The lattice points within ``reach`` of the fluid blocks that lie in no block's region, clear of every solid
    and inside the tank (periodic axes wrapped), and at least dx/2 from every fluid point (``fluid_tree``, a KD-tree
    of them): the air that holds the free surface in :func:`pack_fluid`."""
    dx = case.particles.dx
    size = np.asarray(case.tank.size, float)
    periodic = np.asarray(case.tank.periodic or [False] * case.dim, bool)
    k = math.ceil(reach / dx - 1e-9)
    edges = tank_lattice(case)
    half = layer_half(dx, edges)
    parts = []
    for b in case.fluid:
        lo, hi = block_box(b, dx, size)
        pts = fluid_box(lo - k * dx, lo + (box_cells(lo, hi, dx) + k) * dx, dx, edges)
        pts[:, periodic] = np.mod(pts[:, periodic], size[periodic])
        inside = np.all((pts[:, ~periodic] > 0.0) & (pts[:, ~periodic] < size[~periodic]), axis=1)
        pts = pts[inside]
        for other in case.fluid:
            pts = pts[~in_block(other, pts, terrain, up, dx, PACKED_GAP, half, size)]
        parts.append(pts[clear_of_solids(pts, case.obstacle, cut_trees, terrain, dx, PACKED_GAP)])
    air = np.concatenate(parts)
    if len(air) and fluid_tree.n:
        dist, _ = fluid_tree.query(air)
        air = air[dist >= 0.5 * dx]
    if len(air):  # the same point from two blocks' lattices
        _, first = np.unique(np.round(air / (1e-6 * dx)), axis=0, return_index=True)
        air = air[np.sort(first)]
    return air


def open_lattice(case: Case, xf: np.ndarray, xb: np.ndarray, terrain, cut_trees, solids, up: np.ndarray, gap: float,
                 half: float, reach: float) -> np.ndarray:
    """The points of the tank's fluid lattice within ``reach`` of a boundary particle (``xb``) that no fluid
    holds at the start: inside the tank, clear of every solid (obstacles, bodies' ``cut_trees``, the terrain, and
    ``solids``: functions telling which points lie inside an FEM body), at least dx/2 from every boundary
    particle, and in no fluid block's region (:func:`in_block`; a packed fluid does not stand on the lattice) nor
    within dx/2 of a fluid point (``xf``). Fluid that reaches a wall later fills them
    (:func:`sphfem.sph.boundary.cover_debt`)."""
    dx, dim = case.particles.dx, case.dim
    pts = fluid_box(np.zeros(dim), case.tank.size, dx, tank_lattice(case))
    near = cKDTree(xb).query(pts, distance_upper_bound=reach)[0]
    pts = pts[(near < reach) & (near >= 0.5 * dx * (1.0 - 1e-9))]
    for b in case.fluid:
        pts = pts[~in_block(b, pts, terrain, up, dx, gap, half, case.tank.size)]
    pts = pts[clear_of_solids(pts, case.obstacle, cut_trees, terrain, dx)]
    for inside in solids:
        if len(pts):
            pts = pts[~inside(pts)]
    if len(pts) and len(xf):
        pts = pts[cKDTree(xf).query(pts)[0] >= 0.5 * dx * (1.0 - 1e-9)]
    return pts


def pack_fluid(case: Case, xf: np.ndarray, xb: np.ndarray, terrain, cut_trees, up: np.ndarray):
    """The fluid points (n, dim) packed for ``particles.relax`` iterations against the boundary particles ``xb``
    and the air (:mod:`sphfem.sph.packing`); and the RMS residual h |sum_j V_j grad W_ij| before and after."""
    dim, dx = case.dim, case.particles.dx
    h = case.h_over_dx * dx
    reach = 2.0 * h + 2.0 * dx
    tree = cKDTree(xf)
    fixed = np.concatenate([xb, air_points(case, tree, terrain, cut_trees, up, reach)])
    dist, _ = tree.query(fixed, distance_upper_bound=reach)
    fixed = fixed[np.isfinite(dist)]
    per = np.asarray(case.tank.periodic or [False] * dim, bool)
    both = np.concatenate([xf, fixed])
    lo = np.where(per, 0.0, both.min(axis=0) - reach)
    hi = np.where(per, np.asarray(case.tank.size, float), both.max(axis=0) + reach)
    grid = Grid.covering(lo, hi, 2.0 * h, dim, per)
    unbounded = (np.full(dim, -np.inf), np.full(dim, np.inf))
    depths = ([(lambda x, o=o: obstacle_depth(o, x), obstacle_bounds(o)) for o in case.obstacle]
              + [(depth, unbounded) for depth, _ in cut_trees])
    size = np.asarray(case.tank.size, float)
    # where each solid's depth was last evaluated at each point, and what it was: a depth is 1-Lipschitz, so a point
    # that has moved s since then is at most that depth + s deep, and one that cannot have reached the surface is
    # not evaluated again (an STL's signed distance, 10 s an iteration for the settling tube's 57 k points, now
    # only the points near the surface; the same result)
    seen = [(np.full((len(xf), dim), np.nan), np.full(len(xf), np.inf)) for _ in depths]

    def keep(pts):  # back out of the solids: above the ground, outside each shape, inside the tank's walls
        x = pts[:, :dim]
        if terrain is not None:
            n = terrain.normal(x[:, :2])
            below = np.minimum(depth_below(terrain, x) * n[:, 2] - PACKED_CLEARANCE * dx, 0.0)
            x -= below[:, None] * n
        for (depth, (lo, hi)), (x_seen, d_seen) in zip(depths, seen):
            near = np.all((x > np.asarray(lo) - dx) & (x < np.asarray(hi) + dx), axis=1)
            moved = np.linalg.norm(x - x_seen, axis=1)  # NaN (never evaluated): evaluate
            near &= ~(d_seen + moved < -DEPTH_MARGIN * dx)
            near = np.nonzero(near)[0]
            if not len(near):  # (trimesh's signed distance fails on no points)
                continue
            d = depth(x[near])
            x_seen[near] = x[near]
            d_seen[near] = d
            hit = d > -1e-6 * dx
            if hit.any():
                inside = near[hit]
                x[inside] -= (d[hit, None] + 1e-6 * dx) * _unit_gradient(depth, x[inside], 1e-3 * dx)
        walled = ~per
        walled[-1] = False  # the open top
        x[:, walled] = np.clip(x[:, walled], 0.0, size[walled])
        return pts

    def in_3d(a):  # the cell walk takes (n, 3) points
        return np.column_stack([a, np.zeros((len(a), 3 - dim))])

    packed, history = relax(in_3d(xf), in_3d(fixed), dx, h, dim, grid, case.particles.relax, keep)
    return packed[:, :dim], (float(history[0]), float(history.min()))


def _unit_gradient(f, x: np.ndarray, e: float) -> np.ndarray:
    """Unit gradient (n, dim) of a scalar field f(points (n, dim)) by central differences of step e."""
    g = np.empty_like(x)
    for a in range(x.shape[1]):
        d = np.zeros(x.shape[1])
        d[a] = e
        g[:, a] = (f(x + d) - f(x - d)) / (2 * e)
    return g / np.maximum(np.linalg.norm(g, axis=1, keepdims=True), 1e-300)


def build_particles(case: Case, extra: list[tuple[np.ndarray, int]] = (), cuts=(), solids=()) -> tuple[Particles, Derived]:
    """Lattices for fluid, tank walls and obstacles, with the hydrostatic initial density.

    ``extra``: more boundary particles as (points (n, dim), body id), appended last in that order (the
    boundary particles of FEM bodies and rigid bodies; body ids after the rigid obstacles'). ``cuts``: the shapes
    the fluid is cut from (the rigid bodies), each as (signed depth function of points (n, dim), its boundary
    particles (m, dim)): the fluid keeps the lattice points outside the surface and at least dx/2 from the
    particles. (A cut dx/2 outside a curved surface leaves the fluid on average dx off it while the body's outer
    particles lie dx/2 inside: a held disc then takes 2.7-7.6 % too much buoyancy; docs/validation.md.)
    ``solids``: functions of points (n, dim) telling which lie inside an FEM body, whose ``extra`` particles fill
    only its outer layers (for the dynamic walls' cover debt, :func:`sphfem.sph.boundary.cover_debt`).
    """
    dim = case.dim
    dx = case.particles.dx
    layers = case.particles.boundary_layers
    ph = case.physics
    size = case.tank.size

    materials = resolve_materials(case)
    rho0, _, _ = phase_tables(materials, ph.rho0)
    wall_phase = len(materials)
    laminar = ph.viscosity != "artificial"
    planed = with_planes(ph)

    terrain = load_terrain(case.terrain) if case.terrain is not None else None
    up = case.up
    fluid_parts, fluid_body, fluid_phase, fluid_vel = [], [], [], []
    cut_trees = [(depth, cKDTree(body_pts) if len(body_pts) else None) for depth, body_pts in cuts]
    gap = PACKED_GAP if case.particles.relax else 0.5  # dx off curved solids and terrain (clear_of_solids)
    edges = tank_lattice(case)
    volume, half = particle_volume(dx, dim, edges), layer_half(dx, edges)
    for k, b in enumerate(case.fluid):
        pts = fluid_box(*block_box(b, dx, size), dx, edges)
        pts = pts[in_block(b, pts, terrain, up, dx, gap, half, size)
                  & clear_of_solids(pts, case.obstacle, cut_trees, terrain, dx, gap)]
        for other in case.fluid[:k] if b.shape != "box" else ():  # a shape overlapping an earlier block
            pts = pts[~in_block(other, pts, terrain, up, dx, gap, half, size)]
        if not len(pts):
            raise CaseError(f"fluid[{k}] ({b.name}): holds no fluid particle at dx = {dx:g} (thinner than a spacing, "
                            "or covered by the terrain, solids or other blocks); widen it or use a finer particles.dx")
        fluid_parts.append(pts)
        fluid_body.append(np.full(pts.shape[0], k, dtype=np.int32))
        fluid_phase.append(np.full(pts.shape[0], phase_of(case, b.material), dtype=np.int32))
        fluid_vel.append(np.tile(np.pad(np.asarray(b.velocity or [0.0] * dim, float), (0, 3 - dim)), (pts.shape[0], 1)))
    xf = np.concatenate(fluid_parts)
    lattice_f = xf  # before the jitter and the packing: a shaped block's columns (its initial pressure)
    if case.particles.jitter > 0:  # an ensemble member: the same lattice, shuffled a little (seeded)
        rng = np.random.default_rng(case.particles.seed)
        xf = xf + rng.uniform(-case.particles.jitter, case.particles.jitter, xf.shape) * dx
    phase_f = np.concatenate(fluid_phase)
    periodic = case.tank.periodic or [False] * dim
    walls, wall_face = tank_walls(size, dx, layers, case.stagger, periodic, case.tank.lid,
                                  floor=terrain is None and not periodic[-1], edges=edges)
    wall_volume = [np.full(len(walls), volume)]
    if terrain is not None:  # the side walls stand on the ground (under it, its own layers hold the corner)
        walls = seat_on_ground(walls, terrain, size)
        ground, ground_ghosts, ground_volume = floor_particles(terrain, size, dx, layers, layers * dx)
        walls = np.concatenate([walls, ground])
        wall_volume.append(ground_volume)
        wall_face = np.concatenate([wall_face, np.full(len(ground), -1, np.int32)])
    bound_parts = [walls]
    bound_body = [np.where(wall_face == LID_FACE, LID, WALLS).astype(np.int32)]
    # ghost nodes fixed at the start (mDBC, mirror): the ground's, and those of obstacles that are not boxes
    static = [(len(walls) - len(ground), ground_ghosts)] if terrain is not None else []
    # with laminar viscosity (or adami walls), the planes that the ground's and the obstacles' particles stand
    # behind (the no-slip velocity extrapolation of sph.terms and adami's wall Riemann term, as for the tank's
    # faces), from their ghost nodes
    slip = [(len(walls) - len(ground), ground, ground_ghosts)] if terrain is not None and planed else []
    first = len(walls)
    for k, o in enumerate(case.obstacle):
        pts = obstacle_shell(o, dx, layers)
        # along a periodic axis the obstacle may run on beyond the period: its particles inside it stand for it
        for a in range(dim):
            if periodic[a]:
                pts = pts[(pts[:, a] >= 0.0) & (pts[:, a] < size[a])]
        if o.shape != "box" and (ph.wall_pressure == "mdbc" or planed):
            ghost = obstacle_ghosts(o, pts)
            if ph.wall_pressure == "mdbc":
                static.append((first, ghost))
        elif planed:  # a box (mDBC takes a box's ghosts from its faces as it goes: WallPressure)
            ghost = box_ghosts(pts, o.min, o.max, size, dim, 0.01 * dx)
        if planed:
            slip.append((first, pts, ghost))
        first += len(pts)
        bound_parts.append(pts)
        bound_body.append(np.full(pts.shape[0], k, dtype=np.int32))
    for pts, body in extra:
        bound_parts.append(pts)
        bound_body.append(np.full(pts.shape[0], body, dtype=np.int32))
    xb = np.concatenate(bound_parts)
    packing = None
    if case.particles.relax:
        xf, packing = pack_fluid(case, xf, xb, terrain, cut_trees, up)

    g = np.zeros(3)
    g[:dim] = case.gravity
    g_down = max(0.0, -float(g[dim - 1]))  # the vertical component makes the hydrostatic initial pressure
    h_max = fluid_height(case)
    c0 = sound_speed(case)

    # the initial pressure at rest: boxes stacked by their weight per area (a box under a level, a layer on the
    # ground by theirs); a shape by the height of its own columns, or its level or layer, on its own points and on
    # the boundary particles under and beside its columns
    rho_of = [rho0[phase_of(case, b.material)] for b in case.fluid]

    def weight(k, b):
        return (b.min, b.max, rho_of[k], b.level) if b.level is not None else (b.min, b.max, rho_of[k])

    boxes = [(k, b) for k, b in enumerate(case.fluid) if b.shape == "box"]
    blocks = [weight(k, b) for k, b in boxes if b.depth is None]
    layer_blocks = [(b.min, b.max, rho_of[k], b.depth) for k, b in boxes if b.depth is not None]
    eid = EOS[ph.eos]
    margin = (layers + 0.5) * dx
    p_f = (hydrostatic_pressure(xf, blocks, g_down, 0.0, g[:dim])
           + layer_pressure(terrain, xf, layer_blocks, g_down, 0.0, dx, gap))
    p_b = (hydrostatic_pressure(xb, blocks, g_down, margin, g[:dim])
           + layer_pressure(terrain, xb, layer_blocks, g_down, margin, dx, gap))
    block_of = np.concatenate(fluid_body)
    spread = 0.0 if edges is None else 0.5 * float(np.max(edges[:-1]))  # bcc: the other sublattice's columns
    for k, b in enumerate(case.fluid):
        if b.shape == "box":
            continue
        own = block_of == k  # never empty: an empty block is refused above
        centre, top = block_columns(lattice_f[own], spread)
        if b.level is None and b.depth is None:
            p_f[own] += column_pressure(xf[own], centre, top, rho_of[k], g_down, half, dx)
            p_b += column_pressure(xb, centre, top, rho_of[k], g_down, half, margin + half)
            continue
        beside = nearest_column(xb, centre, margin + half) >= 0
        if b.depth is not None:
            layer = [(b.min, b.max, rho_of[k], b.depth)]
            p_f[own] += layer_pressure(terrain, xf[own], layer, g_down, 0.0, dx, gap)
            p_b[beside] += layer_pressure(terrain, xb[beside], layer, g_down, np.inf, dx, gap)
        else:
            p_f[own] += hydrostatic_pressure(xf[own], [weight(k, b)], g_down, 0.0, g[:dim])
            p_b[beside] += hydrostatic_pressure(xb[beside], [weight(k, b)], g_down, np.inf, g[:dim])
    rho_f = density_at_pressure(eid, p_f, rho0[phase_f], c0, ph.gamma)
    rho_b = np.maximum(density_at_pressure(eid, p_b, ph.rho0, c0, ph.gamma), ph.rho0)
    h = case.h_over_dx * dx
    if ph.dry_wall_debt:  # the cover the fluid that reaches a wall later will give it (sph.boundary)
        open_pts = open_lattice(case, xf, xb, terrain, cut_trees, solids, up, gap, half, 2.0 * h)
        rho_b -= ph.rho0 * cover_debt(xb, open_pts, volume, KERNELS[ph.kernel], h, dim, size, periodic)

    n = xf.shape[0] + xb.shape[0]
    n_b = xb.shape[0]
    pos = np.zeros((n, 3))
    pos[:, :dim] = np.concatenate([xf, xb])
    rho = np.concatenate([rho_f, rho_b])
    fluid = np.concatenate([np.full(xf.shape[0], FLUID, np.uint8), np.full(xb.shape[0], BOUNDARY, np.uint8)])
    phase = np.concatenate([phase_f, np.full(n_b, wall_phase, np.int32)])
    mu_f = np.array([m.mu0 if laminar else 0.0 for m in materials])[phase_f]
    state = Particles(
        pos=pos,
        vel=np.concatenate([*fluid_vel, np.zeros((n - xf.shape[0], 3))]),
        acc=np.zeros((n, 3)),
        rho=rho,
        drho=np.zeros(n),
        p=np.zeros(n),
        mass=rho0[phase] * np.concatenate([np.full(xf.shape[0], volume), *wall_volume, np.full(n_b - len(walls), dx**dim)]),
        fluid=fluid,
        body=np.concatenate(fluid_body + bound_body),
        pid=np.arange(n, dtype=np.int64),
        # tank walls come first among the boundary particles
        face=np.concatenate([np.full(xf.shape[0], -1, np.int32), wall_face, np.full(n_b - len(walls), -1, np.int32)]),
        mu=np.concatenate([mu_f, np.zeros(n_b)]),
        gdot=np.zeros(n),
        phase=phase,
        shift=np.zeros((n, 3)),
        surf=np.zeros(n, np.uint8),
    )
    pressures(eid, state.rho, state.phase, rho0, c0, ph.gamma, state.p)
    wall = state.fluid == BOUNDARY
    state.p[wall] = np.maximum(state.p[wall], 0.0)  # a wall particle below rho0 (its cover debt) has pressure 0
    if case.tank.lid_velocity is not None:
        state.vel[state.body == LID, :dim] = case.tank.lid_velocity
    pad = (layers + 1) * dx + 2.0 * h
    lo = np.zeros(3)
    hi = np.zeros(3)
    lo[:dim] = -pad
    hi[:dim] = np.asarray(size) + pad
    # open top: cells for splashes up to twice the tank height (above, a particle in flight is binned in the top row)
    hi[dim - 1] = (1.0 if case.tank.lid else 2.0) * size[-1] + pad
    per = np.zeros(3, dtype=np.uint8)
    per[:dim] = periodic
    for a in range(dim):
        if per[a]:
            lo[a], hi[a] = 0.0, size[a]
    ghosts = np.full((n, 3), np.nan)  # by particle id; NaN where the ghost is not fixed
    for start, gh in static:
        ghosts[xf.shape[0] + start: xf.shape[0] + start + len(gh), :dim] = gh
    planes = np.full((n, 4), np.nan)  # by particle id; NaN where the particle has no plane fixed from the start
    for start, pts, gh in slip:
        planes[xf.shape[0] + start: xf.shape[0] + start + len(gh)] = surface_planes(pts, gh)
    return state, Derived(dim, dx, h, c0, g, h_max, lo, hi, per, rho0, ghosts, planes, packing)


class FluidSystem:
    """Weakly compressible SPH fluid with dynamic boundary particles, built from a validated :class:`Case`."""

    def __init__(self, case: Case, boundaries=(), movers=None, cuts=(), solids=()):
        """``boundaries``: sets of boundary particles that another system moves, (points (n, dim), body id) each
        (the surfaces of FEM bodies); ``movers(pids)``, given each set's particle ids, returns the objects that move
        them (:class:`sphfem.coupling.stepping.Coupling`): the fluid asks them only to ``locate`` their particles
        after a sort, to ``move_particles`` onto their body at the start, and (mDBC) for ``ghosts``. ``cuts``: the
        depth functions of bodies the fluid is cut from; ``solids``: which points lie inside each FEM body
        (:func:`build_particles`)."""
        self.case = case
        self._gpu = None  # the particles on the GPU (compute.device = 'cuda'), after the first rates
        self.state, self.derived = build_particles(case, list(boundaries), cuts, solids)
        first = self.state.n - sum(len(points) for points, _ in boundaries)
        pids = []
        for points, _ in boundaries:
            pids.append(np.arange(first, first + len(points)))
            first += len(points)
        self.movers = list(movers(pids)) if movers is not None else []
        d = self.derived
        ph = case.physics
        self.shifting = ph.resolved_shifting
        self.scheme = ph.resolved_scheme
        fs_div = ph.free_surface_div if ph.free_surface_div is not None else FREE_SURFACE_DIV[d.dim]
        self.params = PairParams(
            dim=d.dim, kernel=KERNELS[ph.kernel], h=d.h, c0=d.c0,
            viscosity=VISCOSITY[ph.viscosity], alpha=ph.alpha,
            delta=ph.delta if ph.density_diffusion and self.scheme == "delta_sph" else 0.0,
            gx=float(d.gravity[0]), gy=float(d.gravity[1]), gz=float(d.gravity[2]),
            hx=0.0, hy=float(d.gravity[1]) if d.dim == 2 else 0.0, hz=float(d.gravity[2]) if d.dim == 3 else 0.0,
            shifting=self.shifting, w_dx=float(kernel_w(KERNELS[ph.kernel], d.dx, d.h, d.dim)),
            fs_div=fs_div, spray_div=SPRAY_DIV * d.dim, riemann=self.scheme == "riemann",
            wall_delta=ph.wall_diffusion,
            wetting=ph.viscosity != "artificial" and bool(case.body),  # rigid bodies' full viscous stress
            p_back=ph.background_pressure,
            wall_debt=ph.dry_wall_debt,
            wall_riemann=ph.wall_pressure == "adami" and self.scheme == "riemann",
        )
        self._surf = np.zeros(self.state.n, np.uint8)
        self._vcon = np.zeros((self.state.n, 3))  # the continuity equation's velocities (scratch of _rates)
        self._eos = EOS[ph.eos]
        self.materials = resolve_materials(case)
        self._rho0, self._law, self._law_prm = phase_tables(self.materials, ph.rho0)
        # the second half kick floors a wall particle's density at rho0 (the last entry, the walls' phase), except
        # where the walls carry a cover debt (build_particles), which their density below rho0 holds
        self._kick_rho0 = self._rho0.copy()
        if ph.dry_wall_debt:
            self._kick_rho0[-1] = 0.0
        laminar = ph.viscosity != "artificial"
        used = used_phases(case)
        self._nu = max(self.materials[k].mu0 / self.materials[k].rho0 for k in used) if laminar else 0.0
        # the rheology pass runs only where some phase in use is not Newtonian
        self._rheology = laminar and any(not self.materials[k].newtonian for k in used)
        self._next_pid = self.state.n
        self._row_of_pid = np.zeros(self._next_pid, dtype=np.int64)
        self.sources = []
        self.created = {src.name: [0, 0.0] for src in case.source}  # particles, kg
        for k, src in enumerate(case.source):
            if src.kind == "rain":
                self.sources.append(Rain(src, d.dim, d.dx))
            else:
                inlet = Inlet(src, d.dim, d.dx, case.inlet_layers)
                self.sources.append(inlet)
                self._add(inlet.initial(), inlet.velocity, phase_of(case, src.material), INLET - k, BOUNDARY)
        self.grid = Grid.covering(d.domain_lo[: d.dim], d.domain_hi[: d.dim], 2.0 * d.h, d.dim, d.periodic[: d.dim])
        # above an open top a particle is in flight, not lost: it falls back (the cells above the grid's top
        # row are that row: the walk stays exact, only slower where many fly that high)
        self._limit_hi = d.domain_hi.copy()
        if not case.tank.lid and not d.periodic[d.dim - 1]:
            self._limit_hi[d.dim - 1] = np.inf
        self.cells = CellList(self.grid)
        self._wet = np.zeros(self.grid.n_cells, np.uint8)  # cells holding fluid (idle walls skip the pair pass)
        self.skip_idle_walls = True
        self._grid_args = self.grid.args
        self._faces, self._mover_planes, self._plane_of_pid = self._slip_planes(with_planes(ph))
        self._rates32 = None
        if case.compute.precision == "float32":  # the pair pass in float32 (sph.mixed)
            from .mixed import Float32Rates

            self._rates32 = Float32Rates()
        self._rated = False  # no pair pass yet (the wall pressure's first update covers every wall particle)
        mirrored = np.array([[not p, not p] for p in d.periodic[: d.dim]], dtype=bool)
        mirrored[d.dim - 1, 1] = case.tank.lid
        self._guard = guard_table(case, mirrored, d.dx)
        self._ground = ground_table(case)
        self.guarded = 0  # times the wall guard put a fluid particle back in front of a wall (or above the ground)
        self.walls = None
        if ph.wall_pressure != "dynamic":
            self.walls = WallPressure(ph.wall_pressure, case.tank.size, mirrored,
                                      [(o.min, o.max) if o.shape == "box" else None for o in case.obstacle],
                                      d.dim, d.dx, d.gravity, self._eos, ph.rho0, d.c0, ph.gamma, self.movers,
                                      d.ghosts)
        self.n_chunks = max(1, 4 * nb.get_num_threads())
        self._vmax2 = np.zeros(self.n_chunks)
        self._amax2 = np.zeros(self.n_chunks)
        self.removed = 0
        self.removed_outside = 0
        self.removed_mass = 0.0
        self.removed_density_range = [np.inf, -np.inf]  # rho / rho0 of the particles removed for their density
        self.n_fluid0 = int(np.sum(self.state.fluid == FLUID))
        self._sort()
        if self.movers:  # onto the bodies' initial shape (a body may start deformed under its weight)
            for c in self.movers:
                c.move_particles(self.state, 0.0)
            self._sort()
        self._rates(0.0)
        vmax, amax = self._maxima_after_kick(0.0)
        self.dt_next = stable_dt(d.h, d.c0, vmax, amax, case.time.cfl, self._nu)
        self.vmax, self.amax = vmax, amax
        self._compact_out = False
        if case.compute.device == "cuda":
            from .gpu import DeviceFluid

            self._gpu = DeviceFluid(self._grid_args, self._rho0, self._faces, d.domain_lo, self._limit_hi, d.periodic,
                                    self._guard, self._kick_rho0, case.compute.precision)
            # the couplings' particles in a compact host copy, in a fixed order (their ids never change)
            pids = np.concatenate([c.pids for c in self.movers]) if self.movers else np.zeros(0, np.int64)
            self._gpu.set_movers(pids, self._next_pid)
            self._compact_row = np.zeros(self._next_pid, dtype=np.int64)
            self._compact_row[pids] = np.arange(len(pids))
            full = {f.name: getattr(self._state, f.name) for f in fields(Particles)}
            self._compact = Particles(**{k: np.zeros((len(pids),) + a.shape[1:], a.dtype) for k, a in full.items()})

    def _slip_planes(self, planed: bool) -> tuple[np.ndarray, list[np.ndarray], np.ndarray | None]:
        """The planes of the no-slip term (``faces`` of :func:`sphfem.sph.terms.particle_rates`): the tank's faces,
        then, where ``planed`` (:func:`with_planes`), one plane for each ground, obstacle and body particle (fixed from the start,
        or the movers' current planes, :meth:`_update_planes`), its row set in the particle's ``face``; each
        mover's rows in that table; and every initial particle's ``face`` by id (for :meth:`restore`; None without
        planes of their own)."""
        faces = tank_faces(self.case.tank.size)
        if not planed:
            return faces, [], None
        s = self.state  # still in particle-id order
        fixed = np.nonzero(~np.isnan(self.derived.planes[:, 0]))[0]
        own = np.concatenate([fixed] + [c.pids for c in self.movers]).astype(np.int64)
        rows = len(faces) + np.arange(len(own))
        s.face[own] = rows
        table = np.zeros((len(faces) + len(own), 4))
        table[: len(faces)] = faces
        table[rows[: len(fixed)]] = self.derived.planes[fixed]
        movers, first = [], len(faces) + len(fixed)
        for c in self.movers:
            movers.append(np.arange(first, first + len(c.pids)))
            first += len(c.pids)
        return table, movers, s.face.copy()

    def _update_planes(self) -> bool:
        """The movers' no-slip planes in their current shape and pose; True if there are any."""
        for c, rows in zip(self.movers, self._mover_planes):
            self._faces[rows] = c.planes()
        return bool(self._mover_planes)

    def coupling_state(self) -> Particles:
        """The particles as the couplings see them (:attr:`state` on the CPU). On the GPU backend, while the
        device holds the newest state, a compact host copy of the couplings' boundary particles only
        (acceleration, mass, position, velocity, viscosity; taken once a step), their rows located in it; hand it
        back with :meth:`coupling_done` after moving them."""
        gpu = self._gpu
        if gpu is None or gpu.n_movers == 0 or not gpu.device_current:
            s = self.state
            if gpu is not None:
                self._locate(s)
            return s
        if not self._compact_out:
            gpu.take_rows(self._compact)
            for c in self.movers:
                c.locate(self._compact_row)
            self._compact_out = True
        return self._compact

    def coupling_done(self) -> None:
        """The couplings have moved their particles in :meth:`coupling_state`: onto the device (GPU backend)."""
        if self._compact_out:
            self._gpu.put_rows(self._compact)
            self._compact_out = False

    def _locate(self, s: Particles) -> None:
        """The movers' rows in the full state ``s``."""
        self._row_of_pid[s.pid] = np.arange(s.n)
        for c in self.movers:
            c.locate(self._row_of_pid)

    # -- the particle state, wherever it is current -----------------------------------------------------------
    @property
    def state(self) -> Particles:
        """The particles (host arrays). On the GPU backend a read copies the device state to the host first, when
        the host copy is behind, and lets the next device step upload it again (the reader may change it)."""
        gpu = self._gpu
        if gpu is not None:
            if not gpu.host_current:
                self._state, self._surf = gpu.download(self.cells.offsets)
            gpu.device_current = False
        return self._state

    @state.setter
    def state(self, value: Particles) -> None:
        self._state = value
        if self._gpu is not None:
            self._gpu.device_current = False
            self._gpu.host_current = True

    def view(self) -> Particles:
        """The particles for reading only (probes, output, checkpoints): on the GPU backend the host copy, brought
        up to date when it is behind, while the device keeps the state (nothing is uploaded again)."""
        gpu = self._gpu
        if gpu is not None and not gpu.host_current:
            self._state, self._surf = gpu.download(self.cells.offsets)
        return self._state

    # -- the building blocks of a step -------------------------------------------------------------
    def _sort(self) -> None:
        order = self.cells.sort(self.state.pos)
        # the counting sort is stable: where no particle changed cells (a tank at rest, most steps) the order is
        # the one the state already has, and copying every array into it again is a tenth of a small case's step
        if not (order[1:] > order[:-1]).all():  # a permutation that increases is the identity
            self.state = self.state.take(order)
        if self.movers:
            self._locate(self.state)

    def _rates(self, dt: float = 0.0) -> None:
        """The pair pass at the end of a step of size ``dt`` (0: the first pass)."""
        s = self.state
        if self.walls is not None:
            self.walls.update(s, self.cells, self.params.kernel, self.derived.h, everywhere=not self._rated)
        self._rated = True
        self._update_planes()
        if self._surf.shape[0] != s.n:
            self._surf = np.zeros(s.n, np.uint8)
        if self.skip_idle_walls:
            wet_cells(s.fluid, self.cells.offsets, self._wet)
        else:  # every cell counts as wet: every wall particle walks its cells (the cost before, for benchmarks)
            self._wet[:] = 1
        if self._vcon.shape[0] != s.n:
            self._vcon = np.zeros((s.n, 3))
        continuity_velocity(s.vel, s.acc, s.fluid, 0.5 * dt, self._vcon)
        if self._rates32 is not None:
            self._rates32(s, self._vcon, self._rho0, self._faces, self.cells.offsets, self._wet, self._grid_args,
                          self.params, self._surf)
        else:
            compute_rates(s.pos, s.vel, self._vcon, s.rho, s.mass, s.p, s.fluid, s.phase, self._rho0, s.face,
                          self._faces, s.mu, self.cells.offsets, self._wet, self._grid_args, self.params, s.acc, s.drho,
                          s.gdot, s.shift, s.surf, self._surf)
        s.surf, self._surf = self._surf, s.surf
        if self._rheology:
            self._nu = update_viscosity(s.gdot, s.fluid, s.phase, self._law, self._law_prm, self._rho0, s.mu)

    def _maxima_after_kick(self, dt: float) -> tuple[float, float]:
        s = self.state
        kick(s.vel, s.acc, s.rho, s.drho, s.fluid, s.phase, dt, self._kick_rho0, self.n_chunks, self._vmax2, self._amax2)
        return math.sqrt(float(np.max(self._vmax2))), math.sqrt(float(np.max(self._amax2)))

    def _guard_ground(self) -> None:
        """The ground guard (:func:`sphfem.sph.integrator.ground_guard`) after the drift, where a terrain has
        mirror, mDBC or Adami walls; counted with the wall guard's."""
        if self._ground is None:
            return
        s = self.state
        hit = np.empty(s.n, dtype=np.uint8)
        ground_guard(s.pos, s.vel, s.fluid, self._ground[0], self._ground[1], hit)
        self.guarded += int(hit.sum())

    def _remove_flagged(self, flag: np.ndarray, t: float) -> None:
        if np.any(flag == NON_FINITE):
            raise Unstable(f"non-finite position or density of {int(np.sum(flag == NON_FINITE))} fluid particles at t = {t:.6g} s")
        guarded = flag == GUARDED
        self.guarded += int(guarded.sum())
        gone = (flag != KEEP) & ~guarded
        if not gone.any():  # (on the GPU backend the state stays on the device)
            return
        s = self.state
        self.removed += int(gone.sum())
        self.removed_outside += int(np.sum(flag == OUT_OF_DOMAIN))
        self.removed_mass += float(s.mass[gone].sum())
        bad = flag == BAD_DENSITY
        if bad.any():
            r = s.rho[bad] / self._rho0[s.phase[bad]]
            self.removed_density_range = [min(self.removed_density_range[0], float(r.min())),
                                          max(self.removed_density_range[1], float(r.max()))]
        self.state = s.take(np.nonzero(~gone)[0])
        if self.removed > self.case.time.max_removed * self.n_fluid0:
            raise Unstable(
                f"{self.removed} fluid particles ({100 * self.removed / self.n_fluid0:.1f} %) removed by t = {t:.6g} s, "
                f"{self.removed_outside} outside the domain and {self.removed - self.removed_outside} with density "
                f"outside physics.density_limits (limit time.max_removed = {self.case.time.max_removed}); "
                "the flow is unstable or the tank too small"
            )

    def _add(self, points: np.ndarray, velocity: np.ndarray, phase: int, body: int, kind: int) -> None:
        """Append particles of ``phase`` at rest density (fluid, or boundary ``kind`` for an inlet buffer)."""
        n = points.shape[0]
        if n == 0:
            return
        d = self.derived
        pos = np.zeros((n, 3))
        pos[:, : d.dim] = points
        rho0 = float(self._rho0[phase])
        mu = self.materials[phase].mu0 if self.case.physics.viscosity != "artificial" else 0.0
        new = Particles(
            pos=pos, vel=np.tile(velocity, (n, 1)), acc=np.zeros((n, 3)), rho=np.full(n, rho0), drho=np.zeros(n),
            p=np.zeros(n), mass=np.full(n, rho0 * d.dx**d.dim), fluid=np.full(n, kind, np.uint8),
            body=np.full(n, body, np.int32), pid=np.arange(self._next_pid, self._next_pid + n, dtype=np.int64),
            face=np.full(n, -1, np.int32), mu=np.full(n, mu), gdot=np.zeros(n), phase=np.full(n, phase, np.int32),
            shift=np.zeros((n, 3)), surf=np.zeros(n, np.uint8))
        self._next_pid += n
        self.state = self.state.append(new)
        if self._next_pid > self._row_of_pid.shape[0]:
            self._row_of_pid = np.zeros(2 * self._next_pid, dtype=np.int64)

    def _run_sources(self, t0: float, t1: float) -> None:
        """Create the rain drops due in [t0, t1]; move inlet buffers and release the layers past their face."""
        case = self.case
        for k, (src, spec) in enumerate(zip(self.sources, case.source)):
            phase = phase_of(case, spec.material)
            if isinstance(src, Rain):
                pts = src.emit(t0, t1)
                self._add(pts, src.velocity, phase, len(case.fluid) + k, FLUID)
                count = pts.shape[0]
            else:
                move, pts = src.advance(t0, t1)
                args = (INLET - k, src.axis, src.sign, move, float(spec.min[src.axis]), len(case.fluid) + k)
                if self._gpu is not None and self._gpu.device_current:  # the buffer moves on the device
                    count = self._gpu.inlet(*args)
                else:
                    s = self.state
                    count = advance_inlet(s.pos, s.fluid, s.body, *args)
                self._add(pts, src.velocity, phase, INLET - k, BOUNDARY)
            self.created[spec.name][0] += count
            self.created[spec.name][1] += count * float(self._rho0[phase]) * self.derived.dx**self.derived.dim

    def step(self, dt: float, t_new: float) -> None:
        """Advance one leapfrog step of size dt (ending at ``t_new``); sets ``dt_next``."""
        if self._gpu is not None:
            self._step_device(dt, t_new)
            return
        s = self.state
        d = self.derived
        ph = self.case.physics
        flag = np.empty(s.n, dtype=np.uint8)
        # particle shift of this drift: dr = -A h U_max dt g_i (Sun et al. 2017), at most SHIFT_MAX h
        coef = -ph.shifting_coefficient * d.h * self.vmax * dt
        kick_drift(s.pos, s.vel, s.acc, s.rho, s.drho, s.p, s.fluid, s.phase, dt, self._eos, self._rho0, d.c0,
                   ph.gamma, d.domain_lo, self._limit_hi, d.periodic, self._guard, ph.density_limits[0],
                   ph.density_limits[1], flag,
                   s.shift, coef, SHIFT_MAX * d.h if self.shifting else 0.0, s.surf, ph.surface_floor)
        if flag.any():
            self._remove_flagged(flag, t_new)
        self._guard_ground()
        if self.sources:
            self._run_sources(t_new - dt, t_new)
        self._sort()
        self._rates(dt)
        vmax, amax = self._maxima_after_kick(dt)
        if not (math.isfinite(vmax) and math.isfinite(amax)):
            raise Unstable(f"non-finite fluid velocity or acceleration at t = {t_new:.6g} s")
        self.dt_next = stable_dt(d.h, d.c0, vmax, amax, self.case.time.cfl, self._nu)
        self.vmax, self.amax = vmax, amax

    def _step_device(self, dt: float, t_new: float) -> None:
        """:meth:`step` on the GPU: the same parts in the same order; removals, sources, the mirror / mDBC wall
        update and the movers' rows run on the host copy (:mod:`sphfem.sph.gpu`)."""
        gpu = self._gpu
        d = self.derived
        ph = self.case.physics
        if not gpu.device_current:
            gpu.upload(self._state, self._surf)
        gpu.host_current = False
        coef = -ph.shifting_coefficient * d.h * self.vmax * dt
        flagged = gpu.kick_drift(dt, self._eos, d.c0, ph.gamma, ph.density_limits[0], ph.density_limits[1], coef,
                                 SHIFT_MAX * d.h if self.shifting else 0.0, ph.surface_floor)
        if flagged:
            flag = gpu.field("flag")
            self._remove_flagged(flag, t_new)
        self._guard_ground()  # on the host copy (where there is a ground guard), as the mDBC wall update below
        if self.sources:
            self._run_sources(t_new - dt, t_new)
        if not gpu.device_current:
            gpu.upload(self._state, self._surf)
        gpu.host_current = False
        gpu.sort()
        gpu.locate_movers()
        if self.walls is not None:
            s = self.state
            self._locate(s)  # the mDBC ghosts of the movers read this full copy
            self.walls.update(s, self.cells, self.params.kernel, d.h, everywhere=not self._rated)
            gpu.upload(s, self._surf)
            gpu.host_current = False
        if self._update_planes():
            gpu.set_faces(self._faces)
        gpu.rates(self.params, dt)
        if self._rheology:
            self._nu = gpu.viscosity(self._law, self._law_prm)
        v2, a2 = gpu.kick(dt)
        vmax, amax = math.sqrt(v2), math.sqrt(a2)
        if not (math.isfinite(vmax) and math.isfinite(amax)):
            raise Unstable(f"non-finite fluid velocity or acceleration at t = {t_new:.6g} s")
        self.dt_next = stable_dt(d.h, d.c0, vmax, amax, self.case.time.cfl, self._nu)
        self.vmax, self.amax = vmax, amax

    # -- checkpoint ----------------------------------------------------------------------------------
    def checkpoint(self) -> dict:
        """Everything a resumed run needs to continue bit for bit (the rest is rebuilt from the case)."""
        s = self.view()
        names = list(self.created)
        return {
            "particles": {f.name: getattr(s, f.name) for f in fields(s)},
            "surf_buffer": self._surf,
            "vmax": self.vmax, "amax": self.amax, "dt_next": self.dt_next, "nu": self._nu,
            "rated": self._rated, "next_pid": self._next_pid, "n_fluid0": self.n_fluid0,
            "removed": self.removed, "removed_outside": self.removed_outside, "removed_mass": self.removed_mass,
            "guarded": self.guarded, "removed_density_range": np.array(self.removed_density_range),
            "created_particles": np.array([self.created[k][0] for k in names], dtype=np.int64).reshape(-1),
            "created_mass": np.array([self.created[k][1] for k in names], dtype=np.float64).reshape(-1),
            "sources": {str(k): src.checkpoint() for k, src in enumerate(self.sources)},
        }

    def restore(self, tree: dict) -> None:
        """Put back the state of :meth:`checkpoint` (the system was built from the same case)."""
        arrays = tree["particles"]
        self.state = Particles(**{f.name: np.ascontiguousarray(arrays[f.name]) for f in fields(Particles)})
        if self._plane_of_pid is not None:  # the planes' rows of this build (a checkpoint may predate them)
            s = self._state
            known = s.pid < len(self._plane_of_pid)
            s.face[known] = self._plane_of_pid[s.pid[known]]
        self._surf = np.ascontiguousarray(tree["surf_buffer"])
        self.vmax, self.amax, self.dt_next, self._nu = tree["vmax"], tree["amax"], tree["dt_next"], tree["nu"]
        self._rated = tree["rated"]
        self._next_pid = tree["next_pid"]
        self.n_fluid0 = tree["n_fluid0"]
        self.removed, self.removed_outside = tree["removed"], tree["removed_outside"]
        self.removed_mass = tree["removed_mass"]
        self.guarded = int(tree.get("guarded", 0))  # (a checkpoint may predate the wall guard)
        self.removed_density_range = [float(v) for v in tree["removed_density_range"]]
        for k, name in enumerate(self.created):
            self.created[name] = [int(tree["created_particles"][k]), float(tree["created_mass"][k])]
        for k, src in enumerate(self.sources):
            src.restore(tree["sources"][str(k)])
        self._row_of_pid = np.zeros(max(self._next_pid, self.state.n), dtype=np.int64)
        # the saved state is cell-sorted (a step ends with the sort): sorting it again is the identity (the
        # counting sort is stable) and gives the cell offsets and the movers' rows
        self._sort()

    # -- output ------------------------------------------------------------------------------------
    def parts(self) -> list[tuple[str, np.ndarray, dict, dict]]:
        """(name, points, point_data, cell_data) for the VTK snapshot."""
        s = self.view()
        out = []
        for part, sel in (("fluid", s.fluid == FLUID), ("boundary", s.fluid == BOUNDARY)):
            data = {"velocity": s.vel[sel], "density": s.rho[sel], "pressure": s.p[sel], "id": s.pid[sel],
                    "body": s.body[sel], "phase": s.phase[sel]}
            if part == "fluid" and self._rheology:
                data["viscosity"] = s.mu[sel]
                data["shear_rate"] = s.gdot[sel]
            if part == "boundary":
                data["fluid_force"] = s.mass[sel, None] * s.acc[sel]
            out.append((part, s.pos[sel], data, {}))
        return out

    def summary(self) -> dict:
        s = self.view()
        return {
            "n_fluid": int(np.sum(s.fluid == FLUID)),
            "n_boundary": int(np.sum(s.fluid == BOUNDARY)),
            "h": self.derived.h,
            "c0": self.derived.c0,
            "removed_particles": self.removed,
            "removed_outside_domain": self.removed_outside,
            "removed_bad_density": self.removed - self.removed_outside,
            "removed_mass": self.removed_mass,
            "removed_fraction": self.removed / max(1, self.n_fluid0),
            "removed_density_range": self.removed_density_range if self.removed > self.removed_outside else None,
            "wall_guarded": self.guarded,
            **({"packing_residual": list(self.derived.packing)} if self.derived.packing is not None else {}),
            "created_particles": sum(c[0] for c in self.created.values()),
            "created_mass": sum(c[1] for c in self.created.values()),
            "sources": {name: {"particles": c[0], "mass": c[1]} for name, c in self.created.items()},
            "materials": [m.describe() for m in self.materials],
            **({"device_copied_bytes": self._gpu.copied} if self._gpu is not None else {}),
        }

    def resolved(self) -> dict:
        d = self.derived
        return {"physics": {"c0": d.c0, "gravity": [float(v) for v in d.gravity[: d.dim]], "scheme": self.scheme,
                            "shifting": self.shifting},
                "particles": {"h_over_dx": self.case.h_over_dx, "stagger": self.case.stagger, "lattice": self.case.lattice}}
