"""What a parallel loop costs a small case on one thread (`sphfem/threaded.py`).

1. The launch: one call of a loop of 2 000 additions, plain (``njit``) and as a ``prange`` loop with one thread,
   for each threading layer (a process per layer: numba fixes the layer at its first parallel call).
2. A small case: the 2-D tank at rest narrowed to 0.5 m (3 k particles), 0.5 s on one thread, with the drivers'
   plain twins (the default on one thread) and with their parallel loops forced, each in a process of its own,
   alternated, each with a cold numba cache: the first short run's time is the compilation (reported apart),
   the steps are timed after it.

Prints one JSON line per measurement; writes benchmarks/results/launch.json.

    python benchmarks/launch.py [--rounds 2] [--layers workqueue omp]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

LAUNCH = r"""
import json, time, numpy as np, numba as nb
@nb.njit
def plain(x):
    for i in range(x.shape[0]):
        x[i] += 1.0
@nb.njit(parallel=True)
def loop(x):
    for i in nb.prange(x.shape[0]):
        x[i] += 1.0
x = np.zeros(2000)
out = {"layer": None}
for name, f in (("plain_us", plain), ("prange_us", loop)):
    f(x)
    t = time.perf_counter()
    for _ in range(5000):
        f(x)
    out[name] = (time.perf_counter() - t) / 5000 * 1e6
out["layer"] = nb.threading_layer()
print(json.dumps(out))
"""

CASE = r"""
import json, sys, time
from pathlib import Path
import sphfem
from sphfem.case import load_case
from sphfem.simulation import Simulation
from sphfem.threaded import Threaded
if sys.argv[1] == "parallel":
    Threaded.current = lambda self: self.parallel
cases = Path(sphfem.__file__).parent / "cases"
W = 0.5
narrow = [f"tank.size=[{W}, 1.2]", f"fluid.0.max=[{W}, 1.0]", "output.vtk=false", f"probe.0.position=[{W / 2}, 0.01]",
          f"probe.1.position=[{W / 2}, 0.5]", f"probe.2.position=[{W}, 0.5]", f"probe.3.position=[{W / 2}, 0.0]"]
t = time.perf_counter()
Simulation(load_case(cases / "hydrostatic_2d.toml", narrow + ["time.end=0.002"]), sys.argv[2] + "/warm").run()
compile_s = time.perf_counter() - t
s = Simulation(load_case(cases / "hydrostatic_2d.toml", narrow + ["time.end=0.5"]), sys.argv[2] + "/run").run()
print(json.dumps({"drivers": sys.argv[1], "compile_and_first_steps_s": compile_s, "steps": s["steps"],
                  "ms_per_step": 1e3 * s["wall_s"] / s["steps"], "particles": s["n_fluid"]}))
"""


def python(code: str, args, env) -> dict:
    out = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, env=env, timeout=1800)
    if out.returncode != 0:
        return {"error": out.stderr.strip().splitlines()[-1:]}
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--layers", nargs="+", default=["workqueue", "omp"])
    args = ap.parse_args()
    rows = []
    for layer in args.layers:
        r = python(LAUNCH, [], dict(os.environ, NUMBA_THREADING_LAYER=layer, NUMBA_NUM_THREADS="1"))
        r["what"] = "launch, 1 thread"
        print(json.dumps(r), flush=True)
        rows.append(r)
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.rounds):
            for drivers in ("serial", "parallel"):
                # a cache folder of its own: the compile time is a cold start's
                env = dict(os.environ, NUMBA_NUM_THREADS="1", NUMBA_CACHE_DIR=f"{tmp}/cache_{drivers}{k}")
                r = python(CASE, [drivers, f"{tmp}/{drivers}{k}"], env)
                r.update(what="2-D tank at rest, 1 thread", round=k)
                print(json.dumps(r), flush=True)
                rows.append(r)
    out = Path(__file__).parent / "results"
    out.mkdir(exist_ok=True)
    (out / "launch.json").write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
