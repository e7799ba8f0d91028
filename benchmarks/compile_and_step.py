"""Cold-start compile time and step time of this tree against a baseline git ref, in the same run.

Each tree runs in processes of its own (the baseline from a git worktree), alternated:

* cold, with an empty numba cache: the case is built and stepped twice, what a first run after an install waits
  (numba compiling the kernels, plus the case's set-up, about a second);
* warm, ``--rounds`` alternated processes per tree and case: the median over the processes of each one's median
  block of steps (blocks of about 0.1 s after three steps).

Not in one process: two simulations stepped side by side there (the baseline's package imported under another
name) do not time alike, whichever is built first steps 30 % faster in the 2-D case, in either order. Cases: the
shipped 2-D dam break (2 k particles) and SPHERIC Test 2 at dx = 0.04 m (37 k, 3-D). Writes
benchmarks/results/compile_and_step.json.

    python benchmarks/compile_and_step.py [--baseline 44a21a4] [--rounds 8]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numba as nb

ROOT = Path(__file__).resolve().parents[1]
# name: (case file, overrides, steps per timed block, blocks)
CASES = {"dam_break_2d": ("dam_break_2d.toml", [], 40, 20),
         "spheric_test2_dx0.04": ("spheric_test2.toml", ["particles.dx=0.04"], 2, 10)}
RUN = """
import json, statistics, sys, time
from sphfem.case import load_case
from sphfem.simulation import Simulation
path, block, blocks, over = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4:]
t0 = time.perf_counter()
sim = Simulation(load_case(path, ["output.vtk=false", "time.end=100", *over]))
sim.step()
sim.step()
first = time.perf_counter() - t0
sim.step()
times = []
for _ in range(blocks):
    t0 = time.perf_counter()
    for _ in range(block):
        sim.step()
    times.append((time.perf_counter() - t0) / block)
print(json.dumps({"first_s": first, "step_s": statistics.median(times) if times else 0.0, "particles": sim.state.n}))
"""


def run_in(tree: Path, case: str, cache: str, cold: bool = False) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree / "src"), NUMBA_CACHE_DIR=cache)
    name, over, block, blocks = CASES[case]
    out = subprocess.run([sys.executable, "-c", RUN, str(ROOT / "cases" / name), str(block), str(0 if cold else blocks),
                          *over], env=env, check=True, capture_output=True, text=True, cwd=tempfile.gettempdir())
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--baseline", default="44a21a4", help="git ref of the code before (default: the pair pass inlined "
                    "into its parallel loop, the grid a tuple of arrays)")
    ap.add_argument("--rounds", type=int, default=8)
    args = ap.parse_args()
    out: dict = {"baseline": args.baseline, "threads": nb.get_num_threads(), "cold_first_run_s": {}, "step_s": {}}
    with tempfile.TemporaryDirectory() as tmp:
        before = Path(tmp) / "before"
        subprocess.run(["git", "worktree", "add", "--detach", str(before), args.baseline], cwd=ROOT, check=True,
                       capture_output=True)
        trees = {"before": before, "now": ROOT}
        caches = {k: str(Path(tmp) / f"cache_{k}") for k in trees}
        try:
            for k, tree in trees.items():  # the 2-D case compiles every fluid kernel (2-D and 3-D share them)
                out["cold_first_run_s"][k] = run_in(tree, "dam_break_2d", caches[k], cold=True)["first_s"]
            for case in CASES:
                times: dict = {k: [] for k in trees}
                for r in range(args.rounds):
                    for k in (list(trees) if r % 2 == 0 else list(trees)[::-1]):
                        res = run_in(trees[k], case, caches[k])
                        times[k].append(res["step_s"])
                med = {k: statistics.median(v) for k, v in times.items()}
                out["step_s"][case] = {"particles": res["particles"], **med, "now_over_before": med["now"] / med["before"],
                                       "per_process": times}
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(before)], cwd=ROOT, capture_output=True)
    c = out["cold_first_run_s"]
    out["cold_now_over_before"] = c["now"] / c["before"]
    path = Path(__file__).parent / "results" / "compile_and_step.json"
    path.write_text(json.dumps(out, indent=2) + "\n")
    print(json.dumps({k: v for k, v in out.items() if k != "step_s"} | {"step_s": {
        case: {k: v for k, v in r.items() if k != "per_process"} for case, r in out["step_s"].items()}}, indent=2))


if __name__ == "__main__":
    main()
