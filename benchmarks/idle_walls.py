"""Gain of skipping idle walls (issue 11, item 5): the step time of a case with and without the skip.

A wall particle with no fluid within reach (no cell around it holds fluid: a flag per cell from the sort) gets
its zero rates without walking its 3^dim cells. Both runs of each case in one process, alternated round by
round, the compile steps excluded; the skip changes no result (the walk would sum nothing). Writes
benchmarks/results/idle_walls.json.

    python benchmarks/idle_walls.py [--steps 10] [--rounds 3]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numba as nb
import numpy as np

from sphfem.case import load_case
from sphfem.simulation import Simulation

CASES = Path(__file__).resolve().parents[1] / "cases"
RUNS = {  # name: (case file, overrides)
    "paper_water_obstacle_3d dx=0.03": ("paper_water_obstacle_3d.toml", ["particles.dx=0.03"]),
    "spheric_test2 (shipped dx)": ("spheric_test2.toml", []),
}


def dry_fraction(sim: Simulation) -> float:
    """The fraction of boundary particles that skip the pair pass in the current state."""
    f = sim.fluid
    s = f.state
    g = f.grid
    dims = g.dims
    cell = np.minimum(((s.pos - g.lo) / g.cell).astype(np.int64), dims - 1).clip(0)
    wet = f._wet.reshape(dims[2], dims[1], dims[0])
    pad = np.pad(wet, 1)
    near = np.zeros_like(wet)
    for oz in (-1, 0, 1) if dims[2] > 1 else (0,):
        for oy in (-1, 0, 1):
            for ox in (-1, 0, 1):
                near |= pad[1 + oz: 1 + oz + dims[2], 1 + oy: 1 + oy + dims[1], 1 + ox: 1 + ox + dims[0]]
    b = s.fluid == 0
    c = cell[b]
    return float(np.mean(near[c[:, 2], c[:, 1], c[:, 0]] == 0))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    out = {"threads": nb.get_num_threads(), "steps_per_round": args.steps, "rounds": args.rounds, "cases": {}}
    for label, (name, overrides) in RUNS.items():
        sims = {}
        for skip in (True, False):
            sim = Simulation(load_case(CASES / name, [*overrides, "output.vtk=false"]), None)
            sim.fluid.skip_idle_walls = skip
            for _ in range(2):  # compile
                sim.step()
            sims[skip] = sim
        times = {True: [], False: []}
        for _ in range(args.rounds):
            for skip, sim in sims.items():
                t0 = time.perf_counter()
                for _ in range(args.steps):
                    sim.step()
                times[skip].append((time.perf_counter() - t0) / args.steps)
        s = sims[True].fluid.state
        row = {
            "particles": s.n, "boundary": int(np.sum(s.fluid == 0)), "t_end": sims[True].t,
            "dry_boundary_fraction": dry_fraction(sims[True]),
            "step_s_skip": min(times[True]), "step_s_walk_all": min(times[False]),
        }
        row["speedup"] = row["step_s_walk_all"] / row["step_s_skip"]
        out["cases"][label] = row
        print(label, json.dumps(row))
    path = Path(__file__).resolve().parent / "results" / "idle_walls.json"
    path.write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
