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
from .sph.neighbours import walk_pairs


def spheric_case(particles: int, steps: int, device: str = "cpu", precision: str = "float64"):
    """The shipped SPHERIC Test 2 case with dx chosen to give about ``particles`` particles, on ``device``, its pair
    pass in ``precision``."""
    from .sph.system import build_particles

    text = resources.files("sphfem").joinpath("cases/spheric_test2.toml").read_text()
    dx = 0.02
    coarsest = None  # the coarsest dx that keeps two particles across the box's shortest side
    for _ in range(4):
        case = load_case(text, [f"particles.dx={dx}", f"time.max_steps={steps}", "output.vtk=false"])
        if coarsest is None:
            box = min(min(hi - lo for lo, hi in zip(o.min, o.max)) for o in case.obstacle)
            coarsest = box / 2.0
        n = build_particles(case)[0].n
        if dx >= coarsest and n > 1.5 * particles:
            raise ValueError(f"the smallest SPHERIC Test 2 holds {n} particles (dx = {coarsest:g} m, two particles "
                             f"across its box, {box:g} m), more than 1.5 times the {particles} asked for")
        dx = min(coarsest, dx * (n / particles) ** (1.0 / 2.7))
    return load_case(text, [f"particles.dx={dx}", f"time.max_steps={steps}", "output.vtk=false",
                            f'compute.device="{device}"', f'compute.precision="{precision}"'])


def bench(particles: int = 150_000, steps: int = 20, warmup: int = 2, device: str = "cpu",
          precision: str = "float64") -> dict:
    """Throughput of ``steps`` timed steps after ``warmup`` (compile) steps; on a GPU the timed steps include the
    one device synchronisation per step that the time step needs."""
    from .simulation import Simulation, device_label

    case = spheric_case(particles, warmup + steps, device, precision)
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
    none = np.zeros(0, dtype=np.int64)
    walk_pairs(s.pos, s.fluid, fluid.cells.offsets, g.args, 2.0 * fluid.derived.h, none, none, counts)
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
        "device": device_label(case),
        "precision": precision,
    }
