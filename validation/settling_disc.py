"""Validation: a disc settling between two walls at Re < 1 (cases/settling_disc_2d.toml).

Runs the case for 1.2 s and writes validation/results/settling_disc.png and .json: the disc's settling speed,
averaged over 0.6-1.2 s, against the terminal speed of Faxen's drag for a cylinder midway between two plane
walls (Faxen 1946, as given by Happel & Brenner 1965; the case file has it; a/l <= 0.5). Target (issue 13, its
2-D analogue of the sphere with the tank's wall correction): within 5 %.

    python validation/settling_disc.py [--set KEY=VALUE ...]    # ~2 min on 2 cores (a = 5 dx)
    python validation/settling_disc.py --towed [--set ...]      # the disc towed at Faxen's speed: its drag

``--towed`` moves the disc at Faxen's terminal speed (``motion = "prescribed"``) and writes
settling_disc_towed.json: the fluid's force on it over 0.6-1.2 s less rho g V, against Faxen's drag (with
``--set physics.gravity=[0.0,0.0]`` the fluid is under no pressure; docs/validation.md).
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


def towed(overrides=()) -> dict:
    """The disc moved down at Faxen's speed: its drag (N/m) over 0.6-1.2 s against Faxen's."""
    path = Path(__file__).parents[1] / "cases" / "settling_disc_2d.toml"
    plain = load_case(path)
    b = plain.body[0]
    a = 0.5 * (b.max[0] - b.min[0])
    rho, mu = plain.physics.rho0, plain.physics.rho0 * plain.physics.nu
    u = faxen_speed(a, 0.5 * plain.tank.size[0], b.density - rho, mu)
    free = f"density = {b.density}\nfixed = [\"x\", \"rz\"]"
    if free not in path.read_text():
        raise SystemExit(f"{path.name}: the disc's lines {free!r} are not in the case; --towed cannot replace them")
    text = path.read_text().replace(free, f"motion = \"prescribed\"\nvelocity_table = [[0.0, 0.0, {-u!r}], [10.0, 0.0, {-u!r}]]")
    text += '\n[[probe]]\nname = "F"\nkind = "force"\nbody = "disc"\n'
    case = load_case(text, ["output.vtk=false", *overrides])
    out = Path("runs/settling_disc_towed")
    summary = Simulation(case, out).run(progress=sys.stderr.isatty())
    p = np.genfromtxt(out / "probes.csv", delimiter=",", names=True)
    buoyancy = -rho * case.gravity[1] * math.pi * a * a
    drag = p["F_y"] - buoyancy
    faxen = (b.density - rho) * 9.81 * math.pi * a * a  # the drag at Faxen's speed balances the submerged weight
    late = p["t"] >= 0.6
    return {"status": summary["status"], "dx": case.particles.dx, "a_over_dx": a / case.particles.dx,
            "speed": u, "faxen_drag": faxen, "drag": float(drag[late].mean()),
            "drag_rel_err": float(drag[late].mean() / faxen - 1.0), "wall_s": summary["wall_s"],
            "_t": p["t"].tolist(), "_drag": (drag / faxen).tolist()}


def plot_towed(ax, results) -> None:
    for m in results:
        ax.plot(m["_t"], m["_drag"], label=f"SPH, a = {m['a_over_dx']:.0f} dx")
    ax.axhline(1.0, color="k", ls="--", lw=1, label="Faxen")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("drag / Faxen's")
    ax.set_title("disc towed between two walls at Faxen's speed")
    ax.legend(fontsize=8)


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
    ap.add_argument("--towed", action="store_true")
    ap.add_argument("--name", default=None, help="the results' name in validation/results (default "
                    "settling_disc, or settling_disc_towed with --towed)")
    args = ap.parse_args()
    if args.towed:
        save_run(args.name or "settling_disc_towed", plot_towed, towed(args.set))
    else:
        save_run(args.name or "settling_disc", plot, run(args.set))
