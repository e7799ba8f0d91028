"""``sphfem bench``: throughput of the SPHERIC Test 2 case at a chosen particle count.

Compile time (the first steps) is measured apart from the timed steps.
"""

from __future__ import annotations

import time
import tracemalloc
from importlib import resources

import numba as nb
import numpy as np

from .case.load import load_case
from .sph.neighbours import cell_coord


@nb.njit(cache=True, parallel=True)
def count_pairs(pos, fluid, offsets, lo, inv_cell, dims, radius, out):
    """Neighbours within ``radius`` of each particle that the pair pass evaluates (boundary-boundary skipped)."""
    r2max = radius * radius
    for i in nb.prange(pos.shape[0]):
        cx = cell_coord(pos[i, 0], lo[0], inv_cell, dims[0])
        cy = cell_coord(pos[i, 1], lo[1], inv_cell, dims[1])
        cz = cell_coord(pos[i, 2], lo[2], inv_cell, dims[2])
        x0, x1 = max(cx - 1, 0), min(cx + 1, dims[0] - 1)
        k = 0
        for z in range(max(cz - 1, 0), min(cz + 1, dims[2] - 1) + 1):
            for y in range(max(cy - 1, 0), min(cy + 1, dims[1] - 1) + 1):
                row = dims[0] * (y + dims[1] * z)
                for j in range(offsets[x0 + row], offsets[x1 + row + 1]):
                    if j == i or (fluid[i] == 0 and fluid[j] == 0):
                        continue
                    d0 = pos[i, 0] - pos[j, 0]
                    d1 = pos[i, 1] - pos[j, 1]
                    d2 = pos[i, 2] - pos[j, 2]
                    if d0 * d0 + d1 * d1 + d2 * d2 < r2max:
                        k += 1
        out[i] = k


def spheric_case(particles: int, steps: int):
    """The shipped SPHERIC Test 2 case with dx chosen to give about ``particles`` particles."""
    from .simulation import build_particles

    text = resources.files("sphfem").joinpath("cases/spheric_test2.toml").read_text()
    dx = 0.02
    for _ in range(4):
        case = load_case(text, [f"particles.dx={dx}", f"time.max_steps={steps}", "output.vtk=false"])
        n = build_particles(case)[0].n
        dx *= (n / particles) ** (1.0 / 2.7)
    return load_case(text, [f"particles.dx={dx}", f"time.max_steps={steps}", "output.vtk=false"])


def bench(particles: int = 150_000, steps: int = 20, warmup: int = 2) -> dict:
    from .simulation import Simulation

    case = spheric_case(particles, warmup + steps)
    t0 = time.perf_counter()
    sim = Simulation(case)
    for _ in range(warmup):
        sim.step()
    compile_s = time.perf_counter() - t0
    tracemalloc.start()
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.step()
    elapsed = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    fluid = sim.fluid
    s, g = fluid.state, fluid.grid
    counts = np.zeros(s.n, dtype=np.int64)
    count_pairs(s.pos, s.fluid, fluid.cells.offsets, g.lo, 1.0 / g.cell, g.dims, 2.0 * fluid.derived.h, counts)
    fl = s.fluid == 1
    persistent = s.nbytes + fluid.cells.nbytes
    return {
        "particles": s.n,
        "fluid": int(fl.sum()),
        "dx": case.particles.dx,
        "neighbours_mean": float(counts[fl].mean()),
        "particle_steps_per_s": s.n * steps / elapsed,
        "pairs_per_s": float(counts.sum()) * steps / elapsed,
        "step_s": elapsed / steps,
        "compile_s": compile_s,
        "bytes_per_particle": (persistent + peak) / s.n,
        "threads": nb.get_num_threads(),
        "threading_layer": nb.threading_layer(),
    }
