"""Threading-layer and oversubscription benchmark of `sphfem bench`.

For each numba threading layer: 1 thread, 2 threads, and 2 threads while another process keeps one core busy
(as on a shared CI or workstation machine). Prints one JSON line per run and a table; writes
benchmarks/results/threads.json.

    python benchmarks/threads.py [--particles 150000] [--steps 10] [--layers workqueue omp tbb]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import subprocess
import sys
import time
from pathlib import Path


def spin(stop):
    while not stop.is_set():
        sum(i * i for i in range(10000))


def bench(layer: str, threads: int, particles: int, steps: int) -> dict:
    env = dict(os.environ, NUMBA_THREADING_LAYER=layer, NUMBA_NUM_THREADS=str(threads))
    out = subprocess.run([sys.executable, "-m", "sphfem.cli", "bench", "--particles", str(particles),
                          "--steps", str(steps)], capture_output=True, text=True, env=env, timeout=1800)
    if out.returncode != 0:
        return {"layer": layer, "threads": threads, "error": out.stderr.strip().splitlines()[-1:]}
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--particles", type=int, default=150_000)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--layers", nargs="+", default=["workqueue", "omp", "tbb"])
    args = ap.parse_args()
    rows = []
    for layer in args.layers:
        for threads, busy in ((1, False), (2, False), (2, True)):
            stop = mp.Event()
            hog = mp.Process(target=spin, args=(stop,)) if busy else None
            if hog:
                hog.start()
                time.sleep(0.5)
            try:
                r = bench(layer, threads, args.particles, args.steps)
            finally:
                if hog:
                    stop.set()
                    hog.join()
            r.update(layer=layer, threads=threads, busy_core=busy)
            print(json.dumps(r), flush=True)
            rows.append(r)
    print(f"\n{'layer':10s} {'threads':>7s} {'busy':>5s} {'particle-steps/s':>17s} {'vs 1 thread':>11s}")
    for layer in args.layers:
        base = next((r for r in rows if r["layer"] == layer and r["threads"] == 1 and "error" not in r), None)
        for r in rows:
            if r["layer"] != layer or "error" in r:
                continue
            ratio = r["particle_steps_per_s"] / base["particle_steps_per_s"] if base else float("nan")
            print(f"{layer:10s} {r['threads']:7d} {str(r['busy_core']):>5s} {r['particle_steps_per_s']:17.3g} {ratio:11.2f}")
    out = Path(__file__).parent / "results"
    out.mkdir(exist_ok=True)
    (out / "threads.json").write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
