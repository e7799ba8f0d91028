"""Cost of dry walls: boundary particles with no fluid in their neighbour cells skip the pair walk
(``PairParams.skip_dry``, the same numbers bit for bit). Step time with and without the skip, alternated in one
process after the compile steps, on the paper's 3-D water case (a tank of dry walls around a column) and on
SPHERIC Test 2 (``sphfem bench``'s case).

Writes benchmarks/results/dry_walls.json.

    python benchmarks/dry_walls.py [--steps 10] [--rounds 3]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numba as nb
import numpy as np

from sphfem.bench import spheric_case
from sphfem.case import load_case
from sphfem.paths import CASES
from sphfem.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]


def step_time(sim: Simulation, steps: int) -> float:
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.step()
    return (time.perf_counter() - t0) / steps


def measure(label: str, case, steps: int, rounds: int) -> dict:
    sims = {}
    for skip in (False, True):
        sim = Simulation(case)
        sim.fluid.params = sim.fluid.params._replace(skip_dry=skip)
        for _ in range(3):  # compile and settle
            sim.step()
        sims[skip] = sim
    times = {False: [], True: []}
    for _ in range(rounds):
        for skip in (False, True):
            times[skip].append(step_time(sims[skip], steps))
    s = sims[True].state
    boundary = s.fluid == 0
    dry = boundary & ~np.any(s.acc != 0, axis=1)
    walk, skip = statistics.median(times[False]), statistics.median(times[True])
    return {"case": label, "particles": int(s.n), "boundary": int(boundary.sum()), "dry_boundary": int(dry.sum()),
            "step_s_walk_all": walk, "step_s_skip_dry": skip, "speedup": walk / skip}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    paper = load_case(CASES / "paper_water_obstacle_3d.toml", ["particles.dx=0.03", "output.vtk=false"])
    results = [measure("paper_water_obstacle_3d, dx = 0.03", paper, args.steps, args.rounds),
               measure("spheric_test2 at ~150k particles", spheric_case(150_000, 10**6), args.steps, args.rounds)]
    out = {"threads": nb.get_num_threads(), "results": results}
    print(json.dumps(out, indent=2))
    (ROOT / "benchmarks" / "results" / "dry_walls.json").write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
