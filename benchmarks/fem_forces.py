"""Elements per second of the FEM internal-force pass (total Lagrangian), T4 and T10, linear / svk / neo_hookean.

Compile time is excluded (one warm-up call). Writes benchmarks/results/fem_forces.json.

    python benchmarks/fem_forces.py [--cells 30 30 30] [--repeat 10]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numba as nb
import numpy as np

from sphfem.fem.assembly import InternalForce, geometry
from sphfem.fem.materials import MATERIALS, lame
from sphfem.fem.mesh import box


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cells", type=int, nargs=3, default=[30, 30, 30])
    ap.add_argument("--repeat", type=int, default=10)
    args = ap.parse_args()
    lam, mu = lame(1e6, 0.3)
    rows = []
    for element in ("t4", "t10"):
        mesh = box([0, 0, 0], [1, 1, 1], args.cells, element)
        geo = geometry(mesh)
        rng = np.random.default_rng(0)
        u = 1e-3 * rng.standard_normal(mesh.points.shape)
        out = np.zeros_like(u)
        for material, mid in MATERIALS.items():
            f = InternalForce(mesh, geo, mid, lam, mu)
            t0 = time.perf_counter()
            f(u, out)
            compile_s = time.perf_counter() - t0
            t0 = time.perf_counter()
            for _ in range(args.repeat):
                f(u, out)
            dt = (time.perf_counter() - t0) / args.repeat
            row = {"element": element, "material": material, "elements": len(mesh.cells), "nodes": len(mesh.points),
                   "elements_per_s": len(mesh.cells) / dt, "pass_s": dt, "first_call_s": compile_s,
                   "threads": nb.get_num_threads()}
            print(json.dumps(row), flush=True)
            rows.append(row)
    out_dir = Path(__file__).parent / "results"
    out_dir.mkdir(exist_ok=True)
    (out_dir / "fem_forces.json").write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
