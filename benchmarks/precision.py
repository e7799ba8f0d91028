"""Speed of the float32 pair pass (``compute.precision = "float32"``, issue 11) against float64, on this CPU.

Each measurement runs in a process of its own (two simulations timed in one process do not time alike:
docs/performance.md), the two precisions alternated round by round; in each, a few steps compile and warm up,
then the pair pass alone (``FluidSystem._rates``, float32: with its casts in and out) and the whole step are timed
over ``--steps`` steps (medians). Writes benchmarks/results/precision.json.

On a CPU float32 arithmetic is as fast as float64 in these scalar loops; what float32 saves is memory traffic
(the pass reads 48 bytes a neighbour instead of 96) against the casts it adds. The mode is for GPUs whose float64
units are a fraction of their float32 ones (1/32 to 1/64 on consumer cards); none was lent to measure it on.

    python benchmarks/precision.py [--rounds 3] [--steps 10]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

CASES = Path(__file__).resolve().parents[1] / "cases"
RUNS = {  # name: (case file, overrides)
    "spheric_test2 dx=0.03": ("spheric_test2.toml", ["particles.dx=0.03"]),
    "dam_break_2d a/40": ("dam_break_2d.toml", ["particles.dx=0.00142875"]),
}


def one(label: str, precision: str, steps: int) -> dict:
    import numba as nb

    from sphfem.case import load_case
    from sphfem.simulation import Simulation

    name, overrides = RUNS[label]
    sim = Simulation(load_case(CASES / name, [*overrides, "output.vtk=false", f'compute.precision="{precision}"']),
                     None)
    for _ in range(3):  # compile, warm up
        sim.step()
    rates, whole = [], []
    fluid = sim.fluid
    for _ in range(steps):
        t0 = time.perf_counter()
        fluid._rates(sim.dt)
        rates.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        sim.step()
        whole.append(time.perf_counter() - t0)
    return {"particles": fluid.state.n, "threads": nb.get_num_threads(), "rates_s": statistics.median(rates),
            "step_s": statistics.median(whole)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--one", nargs=2, metavar=("CASE", "PRECISION"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one(args.one[0], args.one[1], args.steps)))
        return
    out = {"rounds": args.rounds, "steps": args.steps, "cases": {}}
    for label in RUNS:
        times = {"float64": [], "float32": []}
        for _ in range(args.rounds):
            for precision in times:
                proc = subprocess.run([sys.executable, __file__, "--steps", str(args.steps), "--one", label, precision],
                                      capture_output=True, text=True, check=True)
                times[precision].append(json.loads(proc.stdout.strip().splitlines()[-1]))
        row = {"particles": times["float64"][0]["particles"], "threads": times["float64"][0]["threads"]}
        for precision, rows in times.items():
            row[f"rates_s_{precision}"] = [r["rates_s"] for r in rows]
            row[f"step_s_{precision}"] = [r["step_s"] for r in rows]
        med = {k: statistics.median(v) for k, v in row.items() if isinstance(v, list)}
        row["rates_speedup"] = med["rates_s_float64"] / med["rates_s_float32"]
        row["step_speedup"] = med["step_s_float64"] / med["step_s_float32"]
        out["cases"][label] = row
        print(label, json.dumps(row), flush=True)
    path = Path(__file__).resolve().parent / "results" / "precision.json"
    path.write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
