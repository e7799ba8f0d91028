"""Validation: a lake at rest on a bumpy raster (cases/terrain_lake_at_rest_3d.toml, terrain_bumps.asc).

Runs the case to 2 s and writes validation/results/terrain_lake.png and .json: the largest and RMS fluid speed
against sqrt(g H) (H = 0.12 m) every 0.1 s, the probes' pressures over the last second against rho g (0.12 - z),
and the lowest fluid particle's height above the ground. Targets (issue 12): after settling, the largest speed
below 1 % of sqrt(g H), the probe pressures within 2 % of hydrostatic, no particle below the terrain.

    python validation/terrain_lake.py [--set KEY=VALUE ...] [--name NAME]    # ~3-5 min on 2 cores
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
from common import every, save_run

from sphfem.case import load_case
from sphfem.geometry.terrain import load_terrain
from sphfem.simulation import Simulation

LEVEL, G, RHO, END = 0.12, 9.81, 1000.0, 2.0
PROBES = {"p_deep": 0.03, "p_mid": 0.06, "p_bump": 0.09}


def run(overrides=()) -> dict:
    case = load_case(Path(__file__).parents[1] / "cases" / "terrain_lake_at_rest_3d.toml",
                     [f"time.end={END}", "output.vtk=false", *overrides])
    sim = Simulation(case, "runs/terrain_lake")
    terrain = load_terrain(case.terrain)
    trace = {"t": [], "vmax": [], "vrms": [], "lowest": []}
    scale = math.sqrt(G * LEVEL)

    def record(t, st, fl):
        v = np.linalg.norm(st.vel[fl], axis=1)
        trace["t"].append(t)
        trace["vmax"].append(float(v.max() / scale))
        trace["vrms"].append(float(np.sqrt(np.mean(v**2)) / scale))
        trace["lowest"].append(float((st.pos[fl, 2] - terrain.height(st.pos[fl, :2])).min()))

    sim.hooks.append(every(0.1, 0.1, record))
    summary = sim.run(progress=sys.stderr.isatty())
    probes = np.genfromtxt(Path("runs/terrain_lake") / "probes.csv", delimiter=",", names=True)
    late = probes["t"] >= END - 1.0
    m = {"status": summary["status"], "dx": case.particles.dx, "removed_particles": summary["removed_particles"],
         "vmax_over_sqrt_gH_end": trace["vmax"][-1], "vrms_over_sqrt_gH_end": trace["vrms"][-1],
         "lowest_above_ground_m": min(trace["lowest"]), "wall_s": summary["wall_s"]}
    for name, z in PROBES.items():
        m[f"{name}_rel_err"] = float(probes[name][late].mean() / (RHO * G * (LEVEL - z)) - 1.0)
    m["_trace"] = trace
    return m


def plot(ax, results) -> None:
    for m in results:
        tr = m["_trace"]
        ax.semilogy(tr["t"], tr["vmax"], label="largest speed / sqrt(gH)")
        ax.semilogy(tr["t"], tr["vrms"], label="RMS speed / sqrt(gH)")
    ax.axhline(0.01, color="k", ls="--", lw=1, label="target 1 %")
    ax.set_xlabel("t (s)")
    ax.set_title(f"lake at rest on a bumpy raster, dx = {results[0]['dx']:g} m")
    ax.legend(fontsize=8)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--name", default="terrain_lake", help="the results' name in validation/results")
    args = ap.parse_args()
    save_run(args.name, plot, run(args.set))
