"""Cost per step of the SPHERIC Test 2 case at about 10k, 100k and 1M particles (3-D); fits the exponent b of
step_s ~ N^b. Compile time is excluded (warm-up steps). Writes benchmarks/results/scaling.json.

    python benchmarks/scaling.py [--sizes 10000 100000 1000000] [--steps 5]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from sphfem.bench import bench


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="+", default=[10_000, 100_000, 1_000_000])
    ap.add_argument("--steps", type=int, default=5)
    args = ap.parse_args()
    rows = []
    for n in args.sizes:
        r = bench(n, args.steps)
        print(json.dumps(r), flush=True)
        rows.append(r)
    n = np.array([r["particles"] for r in rows], dtype=float)
    t = np.array([r["step_s"] for r in rows])
    slope = float(np.polyfit(np.log(n), np.log(t), 1)[0])
    print(f"step time ~ N^{slope:.3f}")
    out = Path(__file__).parent / "results"
    out.mkdir(exist_ok=True)
    (out / "scaling.json").write_text(json.dumps({"runs": rows, "exponent": slope}, indent=1) + "\n")


if __name__ == "__main__":
    main()
