"""Cost of a checkpoint of a 3-D state: the SPHERIC Test 2 case (``sphfem bench``'s case) at ~150k particles.

Measures, after a few steps: writing checkpoint.h5 (seconds, bytes, bytes per particle), reading it back and
restoring a simulation from it (``Simulation.resume``, which also rebuilds the case), and, as the baseline in the
same run, one step of the same simulation, so the cost reads as "a checkpoint costs K steps". Each timing is the
median of ``--repeat`` tries.

Writes benchmarks/results/checkpoint.json.

    python benchmarks/checkpoint.py [--particles 150000] [--repeat 5]
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

import numba as nb

from sphfem.bench import spheric_case
from sphfem.io.checkpoint import FILE, read_checkpoint
from sphfem.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]


def median_time(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--particles", type=int, default=150_000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    case = spheric_case(args.particles, 10**6)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        out.mkdir()
        sim = Simulation(case, out)
        for _ in range(3):  # compile and settle
            sim.step()
        step_s = median_time(sim.step, args.repeat)
        write_s = median_time(sim.write_checkpoint, args.repeat)
        size = (out / FILE).stat().st_size
        read_s = median_time(lambda: read_checkpoint(out / FILE), args.repeat)
        resume_s = median_time(lambda: Simulation.resume(out), max(1, args.repeat // 2))
        n = sim.state.n
    result = {
        "case": "spheric_test2 (3-D)",
        "particles": n,
        "dx": case.particles.dx,
        "file_bytes": size,
        "bytes_per_particle": size / n,
        "state_bytes_per_particle": sim.state.nbytes / n,
        "write_s": write_s,
        "read_s": read_s,
        "resume_s": resume_s,
        "step_s": step_s,
        "write_in_steps": write_s / step_s,
        "threads": nb.get_num_threads(),
    }
    print(json.dumps(result, indent=2))
    dest = ROOT / "benchmarks" / "results" / "checkpoint.json"
    dest.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
