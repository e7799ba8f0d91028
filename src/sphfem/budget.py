"""What a case will cost, known before it is built: memory and step counts, and the refusals that follow.

``sphfem check`` and :class:`sphfem.simulation.Simulation` refuse, with the numbers, a case that could not finish:

- one whose estimated memory exceeds the memory available now (the kernel would kill it halfway);
- a solid so stiff (or so finely meshed) that it needs more than :data:`MAX_SUBSTEPS` FEM sub-steps per fluid
  step, or, alone, more than :data:`MAX_SOLID_STEPS` steps to ``time.end``.
"""

from __future__ import annotations

import math

import numpy as np
import psutil

from .case.load import CaseError
from .case.schema import Case
from .geometry.shapes import obstacle_mesh, polygon_area
from .sph.sources import inflow

# peak bytes per particle of a run: the particle state (~170 B), its sorted copy made each step, the cell keys and
# the step's work arrays; `sphfem bench` measures ~520 B at 150k particles (benchmarks/results), rounded up
BYTES_PER_PARTICLE = 600
BYTES_PER_CELL = 8  # the cell list's offsets
BYTES_PER_ELEMENT = 4096  # a quadratic tetrahedron's shape-function gradients, forces, stiffness entries
BYTES_PER_NODE = 256
MAX_SUBSTEPS = 10_000
MAX_SOLID_STEPS = 1e8
GiB = 2.0**30


def _cells(lo, hi, dx: float) -> float:
    return float(np.prod([max(1.0, (b - a) / dx) for a, b in zip(lo, hi)]))  # inf, not an error, for absurd sizes


def _block_cells(b, dx: float) -> float:
    """Lattice cells a fluid block fills: its box's; a polygon's area or an STL surface's volume over dx^dim
    (the bounding box of a turned slab is several times its volume)."""
    if b.shape == "polygon":
        return max(1.0, polygon_area(b.vertices) / dx**2)
    if b.shape == "stl":
        return max(1.0, abs(float(obstacle_mesh(b).volume)) / dx**3)
    return _cells(b.min, b.max, dx)


def particle_count(case: Case) -> float:
    """About how many particles the case will hold: fluid blocks, tank walls, obstacles, sources (float: a hostile
    case may hold more than any integer type)."""
    if not case.fluid:
        return 0.0
    with np.errstate(all="ignore"):
        return _particle_count(case)


def _particle_count(case: Case) -> float:
    dim, dx = case.dim, np.float64(case.particles.dx)  # numpy: a tiny dx gives inf, not ZeroDivisionError
    layers = case.particles.boundary_layers
    size = case.tank.size
    n = sum(_block_cells(b, dx) for b in case.fluid)
    # tank walls: the shell of `layers` particles around the inner box (a lid when closed)
    outer = [s + 2 * layers * dx for s in size]
    shell = float(np.prod(outer[:-1])) * (size[-1] + layers * dx * (2 if case.tank.lid else 1)) - float(np.prod(size))
    n += max(0.0, shell) / dx**dim
    for o in case.obstacle:
        surface = 2 * sum(float(np.prod([o.max[b] - o.min[b] for b in range(dim) if b != a])) for a in range(dim))
        n += surface * layers / dx ** (dim - 1)
    for src in case.source:
        duration = max(0.0, min(case.time.end, src.end if src.end is not None else math.inf) - src.start)
        rate, area = inflow(src, dim)
        n += rate * duration / dx**dim
        if src.kind == "inlet":  # and its buffer
            n += area * case.inlet_layers / dx ** (dim - 1)
    return n


def memory_estimate(case: Case) -> tuple[float, str]:
    """(bytes, what they are) the run will need at its peak."""
    parts = []
    total = 0.0
    n = particle_count(case)
    if n:
        dim = case.dim
        h = case.h_over_dx * np.float64(case.particles.dx)
        pad = (case.particles.boundary_layers + 1) * case.particles.dx + 2 * h
        hi = [s + 2 * pad for s in case.tank.size]
        hi[-1] = (1.0 if case.tank.lid else 2.0) * case.tank.size[-1] + 2 * pad
        with np.errstate(all="ignore"):
            cells = _cells([0.0] * dim, hi, 2.0 * h)
        total += n * BYTES_PER_PARTICLE + cells * BYTES_PER_CELL
        parts.append(f"{n:.3g} particles at ~{BYTES_PER_PARTICLE} B")
    for spec in case.solid:
        m = spec.mesh
        quadratic = spec.element in ("t6", "t10")
        if m.kind in ("rectangle", "box"):
            cells = float(np.prod(m.divisions))
            elements = cells * (2 if m.kind == "rectangle" else 6)
            nodes = float(np.prod([(2 if quadratic else 1) * d + 1 for d in m.divisions]))
        elif m.kind == "polygon":
            x, y = np.asarray(m.vertices, float).T
            area = 0.5 * abs(float(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1))))
            elements = 2.0 * area / max(m.size, 1e-150) ** 2
            nodes = elements * (2 if quadratic else 0.5)
        else:
            continue  # a mesh file: its size is known once read
        total += elements * BYTES_PER_ELEMENT + nodes * BYTES_PER_NODE
        parts.append(f"solid {spec.name!r}: {elements:.3g} elements")
    return total, ", ".join(parts)


def check_memory(case: Case) -> float:
    """Refuse a case that needs more memory than is available now; returns the estimate (bytes)."""
    need, what = memory_estimate(case)
    avail = float(psutil.virtual_memory().available)
    if not need <= avail:  # also catches inf / nan from absurd sizes
        key = "particles.dx" if case.fluid else "solid.mesh"
        raise CaseError(f"{key}: the case needs about {need / GiB:.3g} GiB ({what}), more than the "
                        f"{avail / GiB:.3g} GiB of memory available; coarsen it or use a larger machine")
    return need


def check_steps(case: Case, index: int, dt_solid: float, fluid_dt: float | None) -> None:
    """Refuse dynamic solid ``index`` when its stable step ``dt_solid`` is so small that the run could not finish."""
    spec = case.solid[index]
    what = (f"solid[{index}] ({spec.name!r}, E = {spec.E:g} Pa, density {spec.density:g} kg/m^3): its stable step "
            f"{dt_solid:.3g} s")
    if fluid_dt is not None:
        ratio = fluid_dt / dt_solid if dt_solid > 0 else math.inf  # 0 s: a degenerate element
        if not ratio <= MAX_SUBSTEPS:
            raise CaseError(f"{what} is {ratio:.3g} times below the fluid's {fluid_dt:.3g} s, more than "
                            f"{MAX_SUBSTEPS} FEM sub-steps per fluid step; lower E, coarsen the mesh or use "
                            "analysis = 'static'")
    else:
        steps = case.time.end / dt_solid if dt_solid > 0 else math.inf
        if not steps <= MAX_SOLID_STEPS:
            raise CaseError(f"{what} needs {steps:.3g} steps to time.end = {case.time.end:g} s, more than "
                            f"{MAX_SOLID_STEPS:.0e}; lower E, coarsen the mesh or shorten time.end")
