"""Validation: a floating box's draft and heave (cases/floating_box_2d.toml).

Runs the case (released 0.02 m above its draft, held in x and rotation) for 4 s and writes
validation/results/floating_box.png and .json: the draft (level at a gauge 0.6 m away less the box's bottom)
averaged after 0.2 s against Archimedes' d = rho_b H / rho (0.3 m), and the periods between up-crossings of
the bottom's mean against the hydrostatic natural period 2 pi sqrt(d / g) (1.10 s, added mass left out).
Targets (issue 13): the draft within 2 %, the period within 5 %.

    python validation/floating_box.py [--set KEY=VALUE ...]    # ~2 min on 2 cores
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
from common import save_run

from sphfem.case import load_case
from sphfem.simulation import Simulation

G, HEIGHT, DRAFT = 9.81, 0.4, 0.75 * 0.4


def run(overrides=()) -> dict:
    case = load_case(Path(__file__).parents[1] / "cases" / "floating_box_2d.toml", ["output.vtk=false", *overrides])
    out = Path("runs/floating_box")
    summary = Simulation(case, out).run(progress=sys.stderr.isatty())
    p = np.genfromtxt(out / "probes.csv", delimiter=",", names=True)
    t = p["t"]
    bottom = p["box_y"] - 0.5 * HEIGHT
    draft = p["level"] - bottom
    late = t > 0.2
    z = bottom - bottom[late].mean()
    up = np.nonzero((z[:-1] < 0) & (z[1:] >= 0) & (t[:-1] > 0.05))[0]
    crossings = t[up] - z[up] * (t[up + 1] - t[up]) / (z[up + 1] - z[up])
    periods = np.diff(crossings)
    t0 = 2 * math.pi * math.sqrt(DRAFT / G)
    return {"status": summary["status"], "dx": case.particles.dx, "draft_rel_err": float(draft[late].mean() / DRAFT - 1),
            "periods_s": periods.tolist(), "period_hydrostatic_s": t0,
            "period_rel_err": float(periods.mean() / t0 - 1) if len(periods) else None,
            "wall_s": summary["wall_s"], "_t": t.tolist(), "_bottom": bottom.tolist()}


def plot(ax, results) -> None:
    for m in results:
        ax.plot(m["_t"], m["_bottom"], label="bottom of the box")
    ax.axhline(0.46 - DRAFT, color="k", ls="--", lw=1, label="Archimedes (at the initial level)")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("height (m)")
    ax.set_title("floating box: heave, dx = 0.02 m")
    ax.legend(fontsize=8)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--set", action="append", default=[])
    save_run("floating_box", plot, run(ap.parse_args().set))
