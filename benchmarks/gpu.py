"""GPU throughput (issue 11): particle-steps/s and pairs/s of SPHERIC Test 2 on the CUDA backend from 0.1 M to
10 M particles, with the card's name, in float64 and with the float32 pair pass (``compute.precision``), and the
2-core CPU at the smallest size for the ratio (same run).

Needs an NVIDIA GPU (numba-cuda); without one it says why in one line and exits 2. Writes
benchmarks/results/gpu.json.

    python benchmarks/gpu.py [--sizes 1e5,1e6,1e7] [--steps 20] [--cpu-size 1e5]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from sphfem.bench import bench
from sphfem.sph.gpu import device_name, unavailable


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1e5,1e6,1e7", help="particle counts, comma-separated")
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--cpu-size", type=float, default=1e5, help="particle count of the CPU run (0: none)")
    args = ap.parse_args()
    problem = unavailable()
    if problem is not None:
        print(f"benchmarks/gpu.py: {problem}", file=sys.stderr)
        return 2
    out = {"device": device_name(), "runs": []}
    for size in (float(v) for v in args.sizes.split(",")):
        for precision in ("float64", "float32"):
            row = bench(int(size), args.steps, device="cuda", precision=precision)
            out["runs"].append(row)
            print(json.dumps(row), flush=True)
    if args.cpu_size > 0:
        out["cpu"] = bench(int(args.cpu_size), max(3, args.steps // 4), device="cpu")
        print(json.dumps(out["cpu"]), flush=True)
    path = Path(__file__).resolve().parent / "results" / "gpu.json"
    path.write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
