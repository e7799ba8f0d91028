"""Validation: a floating box's draft and heave (cases/floating_box_2d.toml).

Runs the case (released 0.02 m above its draft, held in x and rotation) for 4 s and writes
validation/results/floating_box[_DX].png and .json: the draft (level at a gauge 0.6 m away less the box's bottom)
averaged after 0.2 s against Archimedes' d = rho_b H / rho (0.3 m), and the box's heave against linear potential
flow in the same tank (sphfem.results.heave: the added mass of the water and the tank's sloshing, on a grid of
h = 0.005 m): the periods between up-crossings of the bottom's mean, and the RMS difference of the heave over
the run. The hydrostatic period 2 pi sqrt(d / g) (1.10 s, no added mass) is reported beside them.
Targets (issue 13): the draft within 2 %, the period within 5 %.

    python validation/floating_box.py [--dx 0.01] [--set KEY=VALUE ...]    # ~1 min on 2 cores (dx = 0.02)
    python validation/floating_box.py --plot-runs    # floating_box_dx.png: the runs at 0.02, 0.01, 0.005 m so far
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
from common import save_run

from sphfem.case import load_case
from sphfem.results.heave import Tank, heave, up_crossing_periods
from sphfem.simulation import Simulation

G, HEIGHT, DRAFT = 9.81, 0.4, 0.75 * 0.4
REFERENCE_GRID = 0.005  # m: the periods change by 0.1 % from 0.01 (tests/unit/test_heave_reference.py: 0.5 %)


def reference(case, t: np.ndarray) -> np.ndarray:
    """The bottom's height (m) after linear potential flow, for the case's tank, box and release."""
    body, level = case.body[0], case.fluid[0].max[1]
    width = body.max[0] - body.min[0]
    tank = Tank(length=case.tank.size[0], depth=level, x0=body.min[0], x1=body.max[0], draft=DRAFT,
                mass=body.density * width * HEIGHT)
    start = body.min[1] - (level - DRAFT)
    return level - DRAFT + heave(tank, REFERENCE_GRID, start, t)


def run(dx: float | None, overrides=()) -> dict:
    sets = [f"particles.dx={dx}"] if dx else []
    case = load_case(Path(__file__).parents[1] / "cases" / "floating_box_2d.toml",
                     ["output.vtk=false", *sets, *overrides])
    out = Path(f"runs/floating_box_{case.particles.dx}")
    summary = Simulation(case, out).run(progress=sys.stderr.isatty())
    p = np.genfromtxt(out / "probes.csv", delimiter=",", names=True)
    t = p["t"]
    bottom = p["box_y"] - 0.5 * HEIGHT
    draft = p["level"] - bottom
    late = t > 0.2
    ts = np.arange(0.0, t[-1] + 1e-9, case.output.probe_interval)
    ref = reference(case, ts)
    periods, ref_periods = up_crossing_periods(t, bottom), up_crossing_periods(ts, ref)
    n = min(len(periods), len(ref_periods))
    amplitude = float(np.abs(ref - ref[ts > 0.2].mean()).max())
    return {"status": summary["status"], "dx": case.particles.dx, "draft_rel_err": float(draft[late].mean() / DRAFT - 1),
            "periods_s": periods.tolist(), "periods_potential_flow_s": ref_periods.tolist(),
            "period_rel_err": float(periods[:n].mean() / ref_periods[:n].mean() - 1) if n else None,
            "period_hydrostatic_s": 2 * math.pi * math.sqrt(DRAFT / G),
            "heave_rms_diff_over_amplitude": float(np.sqrt(np.mean((np.interp(ts, t, bottom) - ref) ** 2)) / amplitude),
            "wall_s": summary["wall_s"], "_t": t.tolist(), "_bottom": bottom.tolist(), "_ts": ts.tolist(),
            "_ref": ref.tolist()}


def plot(ax, results) -> None:
    for m in results:
        ax.plot(m["_t"], m["_bottom"], label=f"sphfem, dx = {m['dx']} m")
    ax.plot(results[0]["_ts"], results[0]["_ref"], color="k", lw=1, label="linear potential flow")
    ax.axhline(0.46 - DRAFT, color="k", ls="--", lw=0.7, label="Archimedes (at the initial level)")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("bottom of the box (m)")
    ax.set_title("floating box: heave")
    ax.legend(fontsize=8)


def plot_runs() -> None:
    """validation/results/floating_box_dx.png: the heave of every run folder runs/floating_box_DX there is."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from common import RESULTS

    case = load_case(Path(__file__).parents[1] / "cases" / "floating_box_2d.toml", [])
    fig, ax = plt.subplots(figsize=(7.0, 4.2), constrained_layout=True)
    for dx in (0.02, 0.01, 0.005):
        probes = Path(f"runs/floating_box_{dx}/probes.csv")
        if probes.exists():
            p = np.genfromtxt(probes, delimiter=",", names=True)
            ax.plot(p["t"], p["box_y"] - 0.5 * HEIGHT, lw=1.0, label=f"sphfem, dx = {dx} m")
    ts = np.arange(0.0, case.time.end + 1e-9, case.output.probe_interval)
    ax.plot(ts, reference(case, ts), color="k", lw=1.2, label="linear potential flow")
    ax.set(xlabel="t (s)", ylabel="bottom of the box (m)", title="floating box: heave against linear potential flow")
    ax.legend(fontsize=8)
    fig.savefig(RESULTS / "floating_box_dx.png", dpi=130)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--dx", type=float, default=None)
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--plot-runs", action="store_true")
    args = ap.parse_args()
    if args.plot_runs:
        plot_runs()
        sys.exit(0)
    save_run("floating_box" if args.dx is None else f"floating_box_{args.dx}", plot, run(args.dx, args.set))
