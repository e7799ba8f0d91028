"""The paper's 3-D case with an elastic obstacle (cases/paper_water_elastic_obstacle_3d.toml) at coarse resolution.

Plots the obstacle's top displacement, the fluid force on it and its largest von Mises stress against time, with
the time of first contact (Ren & Shu 2020 report 0.34 s for water against their obstacle). Writes
validation/results/paper_elastic_3d.png and paper_elastic_3d.json.

Before the water arrives (|F_x| > 1 N) the obstacle should stand still under its weight (solid.initial = 'static'):
the largest departure of the top displacement and of the von Mises stress from their values at t = 0 is reported
(target 1 %).

    python validation/paper_elastic_3d.py [--dx 0.03] [--end 3.0] [--set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from common import save  # noqa: E402

from sphfem.case import load_case  # noqa: E402
from sphfem.simulation import Simulation  # noqa: E402

HERE = Path(__file__).parent


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dx", type=float, default=0.03)
    ap.add_argument("--end", type=float, default=3.0)
    ap.add_argument("--out", default="runs/validation_paper_elastic_3d")
    ap.add_argument("--set", action="append", default=[], help="case override KEY=VALUE")
    ap.add_argument("--name", default="paper_elastic_3d", help="name of the results files")
    args = ap.parse_args()
    case = load_case(HERE.parent / "cases" / "paper_water_elastic_obstacle_3d.toml",
                     [f"particles.dx={args.dx}", f"time.end={args.end}", "output.interval=0.1", *args.set])
    summary = Simulation(case, args.out).run(progress=sys.stderr.isatty())
    p = np.genfromtxt(Path(args.out) / "probes.csv", delimiter=",", names=True)
    contact = p["t"][np.argmax(np.abs(p["F_obstacle_x"]) > 1.0)] if np.any(np.abs(p["F_obstacle_x"]) > 1.0) else np.nan
    metrics = {"dx": args.dx, "particles": summary["n_fluid"] + summary["n_boundary"], "status": summary["status"],
               "first_contact_s": float(contact), "paper_first_contact_s": 0.34,
               "top_x_max_m": float(p["top_x"].max()), "F_x_max_N": float(p["F_obstacle_x"].max()),
               "vm_max_Pa": float(p["vm_max"].max()), "removed_particles": summary["removed_particles"],
               "wall_s": summary["wall_s"]}
    before = p["t"] < contact if np.isfinite(contact) else np.ones(p["t"].size, bool)
    top = np.sqrt(p["top_x"] ** 2 + p["top_y"] ** 2 + p["top_z"] ** 2)
    for key, series in (("top_displacement", top), ("vm_max", p["vm_max"])):
        ref = series[0]
        metrics[f"{key}_static"] = float(ref)
        metrics[f"{key}_max_rel_change_before_contact"] = float(np.max(np.abs(series[before] - ref)) / abs(ref))
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True, constrained_layout=True)
    axes[0].plot(p["t"], 1e3 * p["top_x"], "k", lw=1)
    axes[0].set(ylabel="top displacement x (mm)", title=f"Elastic obstacle (E = 1 MPa), dx = {args.dx} m")
    axes[1].plot(p["t"], p["F_obstacle_x"], "k", lw=1)
    axes[1].set(ylabel="F_x on obstacle (N)")
    axes[2].plot(p["t"], p["vm_max"] / 1e3, "k", lw=1)
    axes[2].set(ylabel="max von Mises (kPa)", xlabel="t (s)")
    for ax in axes:
        ax.axvline(0.34, color="tab:red", ls=":", lw=1)
        ax.grid(alpha=0.3)
    save(args.name, fig, metrics, dpi=110)


if __name__ == "__main__":
    main()
