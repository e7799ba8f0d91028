"""Validation of the SPH-FEM coupling in 2-D: three benchmarks, one function each, selected by name.

hydrostatic_plate
    water 2 m deep on a clamped aluminium plate (Fourey et al. 2017 setup) at a finer resolution than the tests:
    mid-span deflection against the analytic -7.06e-5 m (thin-plate theory; shear adds ~3 % for L/h = 20).
dam_break_elastic_plate
    water column 0.146 x 0.292 m against a clamped rubber plate 0.08 x 0.012 m: tip displacement against time.
elastic_gate
    Antoci, Gallati & Sibilla (2007): free-end horizontal and vertical displacement of the gate to 0.4 s.
    Their measured curves are not shipped with this project, so the plot shows the simulation alone and no
    published figure was compared with.

Writes validation/results/<name>.png and <name>.json.

    python validation/coupled_2d.py hydrostatic_plate [--dx 0.0125]
    python validation/coupled_2d.py dam_break_elastic_plate
    python validation/coupled_2d.py elastic_gate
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


def run(case_name: str, overrides: list[str], out: str):
    case = load_case(HERE.parent / "cases" / case_name, overrides)
    summary = Simulation(case, out).run(progress=sys.stderr.isatty())
    return summary, np.genfromtxt(Path(out) / "probes.csv", delimiter=",", names=True)


def hydrostatic_plate(args) -> None:
    dx = args.dx or 0.0125
    ny = 2 if dx < 0.02 else 1
    summary, p = run("hydrostatic_plate_2d.toml", [f"particles.dx={dx}", f"solid.0.mesh.divisions=[{20 * ny}, {ny}]",
                                                   "time.end=1.5", "output.interval=0.5"], args.out)
    settled = p["t"] >= 0.75
    w = float(p["w_mid_y"][settled].mean())
    metrics = {"dx": dx, "plate_mesh": [20 * ny, ny], "w_mid_m": w, "w_analytic_m": -7.06e-5,
               "rel_err": abs(w / -7.06e-5 - 1), "F_plate_y_N_per_m": float(p["F_plate_y"][settled].mean()),
               "water_weight_N_per_m": 1000 * 9.81 * 2.0, "wall_s": summary["wall_s"], "status": summary["status"]}
    fig, ax = plt.subplots(figsize=(7, 4), constrained_layout=True)
    ax.plot(p["t"], 1e6 * p["w_mid_y"], "k", lw=1, label=f"sphfem dx = {dx} m, T6 {20 * ny}x{ny}")
    ax.axhline(-70.6, color="tab:red", ls="--", label="thin-plate theory, -70.6 µm")
    ax.set(xlabel="t (s)", ylabel="mid-span deflection (µm)", title="Water column on a clamped elastic plate")
    ax.grid(alpha=0.3)
    ax.legend()
    save("hydrostatic_plate", fig, metrics)


def dam_break_elastic_plate(args) -> None:
    over = ["output.interval=0.05"] + ([f"particles.dx={args.dx}"] if args.dx else [])
    summary, p = run("dam_break_elastic_plate_2d.toml", over, args.out)
    k = int(np.argmax(p["tip_x"]))
    metrics = {"tip_x_max_m": float(p["tip_x"][k]), "t_at_max_s": float(p["t"][k]),
               "first_contact_s": float(p["t"][np.argmax(np.abs(p["F_plate_x"]) > 1e-3)]),
               "vm_max_Pa": float(p["vm_max"].max()), "wall_s": summary["wall_s"], "status": summary["status"],
               "removed_particles": summary["removed_particles"]}
    fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True, constrained_layout=True)
    axes[0].plot(p["t"], 1e3 * p["tip_x"], "k", lw=1, label="horizontal")
    axes[0].plot(p["t"], 1e3 * p["tip_y"], "k--", lw=1, label="vertical")
    axes[0].set(ylabel="tip displacement (mm)", title="Dam break against an elastic plate")
    axes[0].legend()
    axes[1].plot(p["t"], p["F_plate_x"], "k", lw=1)
    axes[1].set(xlabel="t (s)", ylabel="F_x on the plate (N/m)")
    for ax in axes:
        ax.grid(alpha=0.3)
    save("dam_break_elastic_plate", fig, metrics)


def elastic_gate(args) -> None:
    over = ["output.interval=0.02"] + ([f"particles.dx={args.dx}"] if args.dx else [])
    summary, p = run("elastic_gate_2d.toml", over, args.out)
    kx = int(np.argmax(p["free_end_x"]))
    metrics = {"free_end_x_max_m": float(p["free_end_x"][kx]), "t_at_x_max_s": float(p["t"][kx]),
               "free_end_y_max_m": float(p["free_end_y"].max()), "wall_s": summary["wall_s"],
               "status": summary["status"], "removed_particles": summary["removed_particles"],
               "compared_with": "none: the published curves are not shipped with the project"}
    fig, ax = plt.subplots(figsize=(7, 4), constrained_layout=True)
    ax.plot(p["t"], p["free_end_x"], "k", lw=1, label="horizontal")
    ax.plot(p["t"], p["free_end_y"], "k--", lw=1, label="vertical")
    ax.set(xlabel="t (s)", ylabel="free-end displacement (m)", xlim=(0, 0.4), title="Elastic gate (Antoci et al. 2007)")
    ax.grid(alpha=0.3)
    ax.legend()
    save("elastic_gate", fig, metrics)


def main() -> None:
    cases = {f.__name__: f for f in (hydrostatic_plate, dam_break_elastic_plate, elastic_gate)}
    ap = argparse.ArgumentParser()
    ap.add_argument("case", choices=list(cases))
    ap.add_argument("--dx", type=float, default=None)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    args.out = args.out or f"runs/validation_{args.case}"
    cases[args.case](args)


if __name__ == "__main__":
    main()
