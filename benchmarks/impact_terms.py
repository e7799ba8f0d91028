"""Cost of the impact-load terms per step: the SPHERIC Test 2 case (``sphfem bench``'s case) with

* each scheme and option in one process, alternated (compile steps excluded): delta-SPH without shifting (the
  terms of the code before), + shifting, the Riemann scheme, Riemann + shifting (the water default), + mDBC walls;
* ``sphfem bench`` of this tree against the same command in a git worktree of ``--baseline`` (the code before
  these terms), each in its own process, alternated, in the same run.

Writes benchmarks/results/impact_terms.json (seconds per step and ratios).

    python benchmarks/impact_terms.py [--particles 60000] [--steps 20] [--baseline 5282d85]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numba as nb

from sphfem.bench import spheric_case
from sphfem.case import load_case
from sphfem.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = {
    "delta_sph": ['physics.scheme="delta_sph"', "physics.shifting=false"],
    "delta_sph+shifting": ['physics.scheme="delta_sph"', "physics.shifting=true"],
    "riemann": ['physics.scheme="riemann"', "physics.shifting=false"],
    "riemann+shifting (default)": [],
    "riemann+shifting+mdbc": ['physics.wall_pressure="mdbc"'],
}
BENCH = "import json, sys; from sphfem.bench import bench; print(json.dumps(bench(int(sys.argv[1]), int(sys.argv[2]))))"


def step_time(sim: Simulation, steps: int) -> float:
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.step()
    return (time.perf_counter() - t0) / steps


def in_process(particles: int, steps: int) -> dict:
    base = spheric_case(particles, 10**6)
    text = (ROOT / "cases" / "spheric_test2.toml").read_text()
    sims = {name: Simulation(load_case(text, [f"particles.dx={base.particles.dx}", "output.vtk=false", *over]))
            for name, over in CONFIGS.items()}
    for sim in sims.values():
        step_time(sim, 3)  # compile, and past the first steps
    times = {name: [] for name in sims}
    for _ in range(3):
        for name, sim in sims.items():
            times[name].append(step_time(sim, max(1, steps // 3)))
    best = {name: min(t) for name, t in times.items()}
    ref = best["delta_sph"]
    return {"dx": base.particles.dx, "particles": sims["delta_sph"].state.n, "step_s": best,
            "over_delta_sph": {name: t / ref for name, t in best.items()}}


def bench_in(src: Path, particles: int, steps: int) -> dict:
    env = dict(os.environ, PYTHONPATH=str(src))
    out = subprocess.run([sys.executable, "-c", BENCH, str(particles), str(steps)], env=env, check=True,
                         capture_output=True, text=True, cwd=tempfile.gettempdir())
    return json.loads(out.stdout.strip().splitlines()[-1])


def against_baseline(ref: str, particles: int, steps: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "before"
        subprocess.run(["git", "worktree", "add", "--detach", str(tree), ref], cwd=ROOT, check=True, capture_output=True)
        try:
            runs = {"before": [], "now": []}
            for _ in range(2):  # alternate; the first of each also compiles (bench excludes it)
                runs["before"].append(bench_in(tree / "src", particles, steps))
                runs["now"].append(bench_in(ROOT / "src", particles, steps))
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT, capture_output=True)
    best = {k: max(r["particle_steps_per_s"] for r in v) for k, v in runs.items()}
    return {"baseline": ref, "particles": runs["now"][0]["particles"], "particle_steps_per_s": best,
            "now_over_before": best["now"] / best["before"],
            "bytes_per_particle": {k: v[-1]["bytes_per_particle"] for k, v in runs.items()}}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--particles", type=int, default=60_000)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--baseline", default="5282d85", help="git ref of the code before the impact-load terms")
    args = ap.parse_args()
    out = {"threads": nb.get_num_threads(), "terms": in_process(args.particles, args.steps),
           "bench": against_baseline(args.baseline, args.particles, args.steps)}
    path = Path(__file__).parent / "results" / "impact_terms.json"
    path.write_text(json.dumps(out, indent=2) + "\n")
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
