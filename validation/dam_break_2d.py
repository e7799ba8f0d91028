"""Validation: 2-D dam break against Martin & Moyce (1952) and Koshizuka & Oka (1996).

Runs cases/dam_break_2d.toml at dx = a/RESOLUTION (default a/40, finer than the tests' a/20) to
T = t sqrt(2g/a) = 6 and writes validation/results/dam_break_2d.png and .json: the RMS relative error of Z(T) for
T <= 3 against both data sets, and the late front speed dZ/dT (T >= 4) against Martin & Moyce's over the same
T range (target 3 %).

    python validation/dam_break_2d.py [--resolution 40] [--out DIR] [--set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from common import run_case, save_run

from sphfem.results.benchmarks import DAM_BREAK_A, dam_break_metrics, dam_break_references

HERE = Path(__file__).parent
A, G = DAM_BREAK_A, 9.81
T_END = 6.0


def references():
    return dam_break_references()


def metrics_of(t_star, z) -> dict:
    return dam_break_metrics(t_star, z)


def run(resolution: int, out: str, overrides=()) -> dict:
    case, summary, data = run_case("dam_break_2d", [f"particles.dx={A / resolution}",
                                                     f"time.end={T_END / np.sqrt(2 * G / A)}", "output.interval=0.05",
                                                     *overrides], out)
    t_star = data["t"] * np.sqrt(2 * G / A)
    z = data["front"] / A
    m = {"dx": case.particles.dx, "resolution_a_over_dx": resolution, "status": summary["status"],
         "n_fluid": summary["n_fluid"], "removed_particles": summary["removed_particles"]}
    m.update(metrics_of(t_star, z))
    m["wall_s"] = summary["wall_s"]
    m["_trace"] = (t_star, z)
    return m


def plot(ax, results: list[dict]) -> None:
    mm, ko = references()
    for m in results:
        t, z = m["_trace"]
        ax.plot(t, z, "-", lw=1.1, label=f"sphfem, a/dx = {m['resolution_a_over_dx']}")
    ax.plot(mm[:, 0], mm[:, 1], "o", mfc="none", label="Martin & Moyce 1952 (a = 2.25 in)")
    ax.plot(ko[:, 0], ko[:, 1], "s", mfc="none", label="Koshizuka & Oka 1996")
    tt = np.linspace(0, T_END, 50)
    ax.plot(tt, 1 + 2 * tt, ":", color="grey", label="Ritter (shallow water)")
    ax.set(xlabel=r"$T = t\,\sqrt{2g/a}$", ylabel=r"$Z = x_{front}/a$", xlim=(0, T_END), ylim=(1, 10),
           title="2-D dam break, surge front")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--resolution", type=int, default=40, help="particles across the column width a")
    ap.add_argument("--out", default="runs/validation_dam_break_2d")
    ap.add_argument("--set", action="append", default=[], help="case override KEY=VALUE")
    args = ap.parse_args()
    save_run("dam_break_2d", plot, run(args.resolution, args.out, args.set), dpi=150)


if __name__ == "__main__":
    main()
