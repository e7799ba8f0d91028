"""Diagnosis: where the no-slip wall of an STL tube lies, from Poiseuille flow through it.

The settling sphere of issue 13 (cases/settling_sphere_3d.toml) sinks on the axis of an STL tube of bore R = 0.04 m,
and its wall factor (Haberman & Sayre, K(a/R = 0.25) = 1.979) falls by 1.7 % for each 0.005 of a/R: a no-slip
wall standing a fraction of dx outside the tube's surface would let the sphere sink a few per cent fast. Steady
Poiseuille flow through the same bore measures where it stands: the oil (nu = 0.02 m^2/s, the sphere case's) driven
along the tube's axis (x) by a body force g in a tank periodic along it (no gravity; 400 Pa of background
pressure, as cases/sphere_array_3d.toml) reaches u(r) = g (R^2 - r^2) / (4 nu),
so the flow rate Q = pi g R^4 / (8 nu) and the centre speed u0 = g R^2 / (4 nu); an effective radius R_eff reads
Q / Q_exact = (R_eff / R)^4 (the profile's curvature fixes g / (4 nu), so the fit of u against r^2 gives R_eff
too). The tube is an annulus (bore R, outer radius 0.065 m, as settling_tube.stl) longer than the period, written
here with trimesh; the oil fills the square inscribed in its wall, cut to the bore.

    python validation/tube_poiseuille.py                 # a = 4 dx of the sphere case (dx = 2.5 mm), ~5 minutes
    python validation/tube_poiseuille.py --dx 0.0016667  # its a = 6 dx
    python validation/tube_poiseuille.py --set particles.relax=100 --name tube_poiseuille_relax   # packed

Writes validation/results/NAME.json and .png (NAME: tube_poiseuille unless --name says).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
from common import save_run

R, R_OUT, SIDE, NU, U0 = 0.04, 0.065, 0.14, 0.02, 0.1
CENTRE = SIDE / 2


def case_text(dx: float, length: float, end: float, g: float) -> str:
    return f"""
title = "Poiseuille flow through the settling sphere's STL tube"
dim = 3
[particles]
dx = {dx!r}
[tank]
size = [{length!r}, {SIDE}, {SIDE}]
periodic = [true, false, false]
lid = true
[[fluid]]
name = "oil"
min = [0.0, 0.03, 0.03]
max = [{length!r}, 0.11, 0.11]
[[obstacle]]
name = "tube"
shape = "stl"
path = "tube.stl"
translate = [{length / 2!r}, {CENTRE}, {CENTRE}]
[physics]
viscosity = "laminar"
nu = {NU}
c0 = 10.0
shifting = true
background_pressure = 400.0
gravity = [{g!r}, 0.0, 0.0]
[time]
end = {end!r}
[output]
interval = {end!r}
probe_interval = {end / 20!r}
vtk = false
"""


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dx", type=float, default=0.0025)
    ap.add_argument("--end", type=float, default=0.2, help="s (the slowest mode decays in R^2 / (5.78 nu) = 0.014 s)")
    ap.add_argument("--name", default="tube_poiseuille", help="the results' name in validation/results")
    ap.add_argument("--set", action="append", default=[], help="a case key, KEY=VALUE")
    args = ap.parse_args()

    import trimesh

    from sphfem.case import load_case
    from sphfem.simulation import Simulation

    dx = args.dx
    length = 12 * dx  # the period must hold 3 kernel supports 2h: 12 dx covers h up to 2 dx
    g = 4.0 * NU * U0 / R**2  # the centre speed U0 = 0.1 m/s, as the sphere's settling speed
    out = Path("runs") / args.name
    out.mkdir(parents=True, exist_ok=True)
    tube = trimesh.creation.annulus(r_min=R, r_max=R_OUT, height=length + 10 * dx, sections=256)  # 5 dx beyond each end
    tube.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, [0, 1, 0]))  # its axis along x
    tube.export(out / "tube.stl")
    (out / "case.toml").write_text(case_text(dx, length, args.end, g))
    case = load_case(out / "case.toml", args.set)
    sim = Simulation(case, out / "run")
    summary = sim.run(progress=sys.stderr.isatty())
    s = sim.fluid.state
    fl = s.fluid == 1
    r = np.hypot(s.pos[fl, 1] - CENTRE, s.pos[fl, 2] - CENTRE)
    w = s.vel[fl, 0]
    q = float(np.sum(w * s.mass[fl] / s.rho[fl]) / length)  # flow rate: the volume flux averaged over the period
    q_exact = math.pi * g * R**4 / (8.0 * NU)
    inner = r < 0.8 * R  # the fit of u = A - B r^2 away from the wall's kernel reach
    B, A = np.polyfit(r[inner] ** 2, w[inner], 1)
    B = -B
    metrics = {
        "dx": dx, "overrides": args.set, "h_over_dx": case.h_over_dx, "R_over_dx": R / dx, "status": summary["status"],
        "t_end": summary.get("t_end"), "fluid_particles": int(fl.sum()), "wall_s": summary["wall_s"],
        "g": g, "flow_rate_rel_err": q / q_exact - 1.0,
        "R_eff_from_flow_rate_over_R": (q / q_exact) ** 0.25,
        "R_eff_from_flow_rate_minus_R_over_dx": ((q / q_exact) ** 0.25 - 1.0) * R / dx,
        "centre_speed_fit": float(A), "centre_speed_exact": g * R**2 / (4 * NU),
        "curvature_fit_over_exact": float(B / (g / (4 * NU))),
        "R_eff_from_profile_over_R": float(math.sqrt(A / B) / R),
        "R_eff_from_profile_minus_R_over_dx": float((math.sqrt(A / B) - R) / dx),
        "_r": r, "_w": w,
    }
    save_run(args.name, plot, metrics)


def plot(ax, results) -> None:
    m = results[0]
    ax.plot(m["_r"] / R, m["_w"], ",", alpha=0.5, label="SPH particles")
    rr = np.linspace(0, 1, 50)
    ax.plot(rr, m["g"] / (4 * NU) * R**2 * (1 - rr**2), "k--", label="Poiseuille, no slip at R")
    ax.set_xlabel("r / R")
    ax.set_ylabel("axial speed (m/s)")
    ax.set_title(f"Poiseuille flow in the STL tube, R = {m['R_over_dx']:.0f} dx")
    ax.legend()


if __name__ == "__main__":
    main()
