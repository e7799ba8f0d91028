"""Validation: dam break down a frictionless slope against the ideal-fluid front of Ancey et al. (2008).

Runs cases/slope_dam_break_2d.toml (a column H = 0.1 m deep, 0.2 m long) in a 3.6 m flume at 10 and 30 degrees,
at H/dx = 20 (the tests') and 40, until the front nears the flume's end, and writes
validation/results/slope_dam_break.png and .json: the front's error relative to the distance run, over the part of
the run the shallow-water solution covers (front >= 10 H past the dam), at the end, and the end speed.
Target (issue 12): within 10 % over the covered part.

    python validation/slope_dam_break.py      # ~3 min on 2 cores
    python validation/slope_dam_break.py --set physics.alpha=0.0 --name slope_dam_break_alpha0   # any case key
"""

from __future__ import annotations

import argparse

import numpy as np
from common import run_case, save_run

from sphfem.results.benchmarks import slope_front_exact, slope_front_metrics

H, X0, LENGTH = 0.1, 0.2, 3.6
ENDS = {10.0: 1.1, 30.0: 0.8}  # s: the exact front at ~3.4 m and ~3.2 m


def run(slope: float, resolution: int, overrides, name: str) -> dict:
    case, summary, data = run_case("slope_dam_break_2d", [
        f"tank.slope={slope}", f"particles.dx={H / resolution}", f"time.end={ENDS[slope]}",
        f"tank.size=[{LENGTH}, 0.3]", "output.vtk=false", *overrides], f"runs/{name}_{slope:g}_{resolution}")
    m = {"slope_deg": slope, "resolution_H_over_dx": resolution, "overrides": list(overrides),
         "status": summary["status"],
         "removed_particles": summary["removed_particles"], "wall_s": summary["wall_s"]}
    m.update(slope_front_metrics(data["t"], data["front"], slope, H, X0))
    m["_trace"] = (data["t"], data["front"])
    return m


def plot(ax, results) -> None:
    for m in results:
        t, x = m["_trace"]
        ax.plot(t, x, label=f"SPH {m['slope_deg']:g} deg, H/dx = {m['resolution_H_over_dx']}")
    for slope, end in ENDS.items():
        t = np.linspace(0.0, end, 200)
        ax.plot(t, slope_front_exact(t, slope, H, X0), "k--", lw=1)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("front x along the floor (m)")
    ax.set_title("dam break down a slope; dashed: ideal fluid (Ancey et al. 2008)")
    ax.legend(fontsize=8)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--set", action="append", default=[], help="a case key for every run, KEY=VALUE")
    ap.add_argument("--name", default="slope_dam_break", help="the results' name in validation/results")
    ap.add_argument("--resolutions", default="20,40", help="H/dx, comma-separated")
    args = ap.parse_args()
    results = [run(slope, int(res), args.set, args.name) for slope in ENDS for res in args.resolutions.split(",")]

    def plot_all(ax, _):
        plot(ax, results)

    save_run(args.name, plot_all, {"runs": [{k: v for k, v in m.items() if not k.startswith("_")} for m in results]})


if __name__ == "__main__":
    main()
