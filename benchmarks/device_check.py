"""Every GPU measurement of issue 11 in one run, for the first session lent an NVIDIA GPU.

The device time of such a session is short (15 minutes, a machine's start included), so this script does in one
call, most valuable first, what issue 11 asks to be measured on a GPU. Each stage runs in a process of its own
under its own time limit; the results file is rewritten (atomically) after every stage, so a stage that fails or
runs out of time leaves the others' numbers, and a stage cut off says how far it got:

1. ``card``: the GPU's name, memory and driver (nvidia-smi), numba and numba-cuda's versions.
2. ``throughput``: ``benchmarks/gpu.py``: particle-steps/s and pairs/s of SPHERIC Test 2 on the GPU from 0.1 M to
   10 M particles, float64 and float32 (target: >= 1e8 particle-steps/s from 1 M particles on one H100).
3. ``paper``: the paper's 3-D water case (cases/paper_water_obstacle_3d.toml, dx = 0.015 m, 310 k particles) to
   its end, 3 s, on the GPU in float64, VTK off (target: under 2 minutes); a progress line every 500 steps.
4. ``cpu``: ``sphfem bench`` on 2 threads at 0.1 M particles: the 2-core CPU baseline of the ratio.
5. ``tests``: the marked GPU tests (``python -m pytest -m gpu tests/unit/test_gpu.py``: the dam break on the GPU
   against the CPU, float64 and float32; that file alone, so that a test module needing a package the image
   lacks does not stop the collection).

Without a GPU it says why in one line and exits 2. On the device machine (a bare image with numba and
numba-cuda, without this project's other dependencies), first carry the wheels that ``benchmarks/device_wheels.sh``
downloads (docs/performance.md gives the whole command):

    python benchmarks/device_check.py --out DIR [--only card,paper] [--sizes 1e5,1e6,1e7] [--limit-paper 200]
        [--paper-set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STAGES = ("card", "throughput", "paper", "cpu", "tests")
LIMITS = {"card": 30, "throughput": 150, "paper": 150, "cpu": 90, "tests": 120}  # s: 9 min at most in all
PROGRESS = "progress "
RESULT = "result "

CARD = """
import json, subprocess, numba
from sphfem.sph.gpu import device_name
try:
    import numba_cuda
    version = numba_cuda.__version__
except ImportError:
    version = None
try:
    smi = subprocess.run(["nvidia-smi", "--query-gpu=name,memory.total,driver_version", "--format=csv,noheader"],
                         capture_output=True, text=True, timeout=20).stdout.strip()
except (OSError, subprocess.TimeoutExpired) as exc:
    smi = f"nvidia-smi: {exc}"
print(json.dumps({"nvidia_smi": smi, "device": device_name(), "numba": numba.__version__, "numba_cuda": version}))
"""

PAPER = f"""
import json, sys, time
from sphfem.case import load_case
from sphfem.simulation import Simulation
case = load_case({str(ROOT / "cases" / "paper_water_obstacle_3d.toml")!r},
                 ["output.vtk=false", 'compute.device="cuda"', 'compute.precision="float64"', *sys.argv[2:]])
sim = Simulation(case, sys.argv[1])
t0 = time.perf_counter()
def progress(s):
    if s.steps % 500 == 0:
        print({PROGRESS!r} + json.dumps({{"t": s.t, "steps": s.steps, "wall_s": time.perf_counter() - t0}}), flush=True)
sim.hooks.append(progress)
summary = sim.run(progress=False)
keep = ("status", "n_fluid", "n_boundary", "steps", "t_end", "wall_s", "compile_s", "particle_steps_per_s",
        "removed_particles", "device", "precision")
print({RESULT!r} + json.dumps({{k: summary.get(k) for k in keep}}), flush=True)
"""


def json_lines(text: str) -> list:
    """The JSON objects a stage printed, one a line (a ``progress`` or ``result`` prefix dropped)."""
    rows = []
    for line in text.splitlines():
        line = line.strip().removeprefix(PROGRESS).removeprefix(RESULT)
        if line.startswith("{"):
            try:
                rows.append(json.loads(line))
            except ValueError:
                pass
    return rows


def stage(name: str, argv: list[str], limit: float, env: dict | None = None) -> dict:
    """Run ``argv`` for at most ``limit`` s; its status, time, the JSON lines it printed and its output's tail."""
    t0 = time.perf_counter()
    # a session of its own, so that a stage cut off takes its children with it (the GPU tests start their own)
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                            env={**os.environ, "PYTHONUNBUFFERED": "1", **(env or {})}, start_new_session=True)
    try:
        out, err = proc.communicate(timeout=limit)
        status = "ok" if proc.returncode == 0 else f"exit {proc.returncode}"
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        status = f"cut off at its limit of {limit:g} s"
    return {"stage": name, "status": status, "seconds": round(time.perf_counter() - t0, 1), "json": json_lines(out),
            "tail": (out + err)[-3000:]}


def commands(name: str, args) -> tuple[list[str], dict | None]:
    py = sys.executable
    if name == "card":
        return [py, "-c", CARD], None
    if name == "throughput":
        return [py, str(ROOT / "benchmarks" / "gpu.py"), "--sizes", args.sizes, "--steps", str(args.steps),
                "--cpu-size", "0"], None
    if name == "paper":
        return [py, "-c", PAPER, tempfile.mkdtemp(prefix="sphfem_paper_"), *args.paper_set], None
    if name == "cpu":
        return [py, "-m", "sphfem.cli", "bench", "--particles", "100000", "--steps", "5"], {"NUMBA_NUM_THREADS": "2"}
    return [py, "-m", "pytest", "-m", "gpu", "-q", "-p", "no:cacheprovider", str(ROOT / "tests" / "unit" / "test_gpu.py")], None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="folder for device_check.json")
    ap.add_argument("--only", default=",".join(STAGES), help=f"comma-separated stages of {', '.join(STAGES)}")
    ap.add_argument("--sizes", default="1e5,1e6,1e7", help="the throughput stage's particle counts")
    ap.add_argument("--steps", type=int, default=20, help="the throughput stage's timed steps per size")
    ap.add_argument("--paper-set", action="append", default=[], metavar="KEY=VALUE",
                    help="an override of the paper case (a coarser dx where time is short)")
    for name in STAGES:
        ap.add_argument(f"--limit-{name}", type=float, default=LIMITS[name], help=f"s (default {LIMITS[name]})")
    args = ap.parse_args()
    chosen = [s.strip() for s in args.only.split(",") if s.strip()]
    wrong = [s for s in chosen if s not in STAGES]
    if wrong:
        print(f"benchmarks/device_check.py: --only {','.join(wrong)}: not a stage; the stages are {', '.join(STAGES)}",
              file=sys.stderr)
        return 2
    from sphfem.sph.gpu import unavailable

    problem = unavailable()
    if problem is not None:
        print(f"benchmarks/device_check.py: {problem}", file=sys.stderr)
        return 2
    from sphfem.io.atomic import write_json

    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "device_check.json"
    results = {"started": time.strftime("%Y-%m-%d %H:%M:%S"), "stages": []}
    for name in chosen:
        argv, env = commands(name, args)
        row = stage(name, argv, getattr(args, f"limit_{name}"), env)
        results["stages"].append(row)
        write_json(path, results)
        print(f"{name}: {row['status']} in {row['seconds']} s; {json.dumps(row['json'][-3:])}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
