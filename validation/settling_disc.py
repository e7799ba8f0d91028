"""Validation: a disc settling between two walls at Re < 1 (cases/settling_disc_2d.toml).

Runs the case for 1.2 s and writes validation/results/settling_disc.png and .json: the disc's settling speed,
averaged over 0.6-1.2 s, against the terminal speed of Faxen's drag for a cylinder midway between two plane
walls (Faxen 1946, as given by Happel & Brenner 1965; the case file has it; a/l <= 0.5). Target (issue 13, its
2-D analogue of the sphere with the tank's wall correction): within 5 %.

    python validation/settling_disc.py [--set KEY=VALUE ...]    # ~5 min on 2 cores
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


def faxen_speed(a: float, half_width: float, drho: float, mu: float, g: float = 9.81) -> float:
    """Terminal speed (m/s) of a cylinder of radius a midway between walls half_width from it (Faxen)."""
    k = a / half_width
    denominator = math.log(half_width / a) - 0.9157 + 1.7244 * k**2 - 1.7302 * k**4 + 2.4056 * k**6 - 4.5913 * k**8
    return drho * g * math.pi * a * a * denominator / (4.0 * math.pi * mu)


def run(overrides=()) -> dict:
    case = load_case(Path(__file__).parents[1] / "cases" / "settling_disc_2d.toml", ["output.vtk=false", *overrides])
    out = Path("runs/settling_disc")
    summary = Simulation(case, out).run(progress=sys.stderr.isatty())
    p = np.genfromtxt(out / "probes.csv", delimiter=",", names=True)
    b = case.body[0]
    a = 0.5 * (b.max[0] - b.min[0])
    rho = case.physics.rho0
    u = faxen_speed(a, 0.5 * case.tank.size[0], b.density - rho, rho * case.physics.nu)
    late = p["t"] >= 0.6
    speed = float(-p["v_disc_y"][late].mean())
    return {"status": summary["status"], "dx": case.particles.dx, "a_over_dx": a / case.particles.dx,
            "faxen_speed": u, "speed": speed, "speed_rel_err": speed / u - 1.0,
            "reynolds": 2 * a * speed / case.physics.nu, "wall_s": summary["wall_s"],
            "_t": p["t"].tolist(), "_v": (-p["v_disc_y"]).tolist()}


def plot(ax, results) -> None:
    for m in results:
        ax.plot(m["_t"], m["_v"], label=f"SPH, a = {m['a_over_dx']:.0f} dx")
        ax.axhline(m["faxen_speed"], color="k", ls="--", lw=1, label="Faxen (walls at 5 a)")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("settling speed (m/s)")
    ax.set_title("disc settling between two walls, Re < 1")
    ax.legend(fontsize=8)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--set", action="append", default=[])
    save_run("settling_disc", plot, run(ap.parse_args().set))
