"""Validation: a sphere settling on the axis of a tube at Re < 1 (cases/settling_sphere_3d.toml).

Runs the case and writes validation/results/settling_sphere.png and .json: the sphere's speed averaged over the
second half of the run against Stokes' terminal speed with the wall correction of Haberman & Sayre (1958) for a
sphere on the axis of a long cylinder (Happel & Brenner 1965, ch. 7), F = 6 pi mu a U K(a / R). Target (issue
13: a sphere sinking in a viscous fluid at Re < 1 reaches Stokes' terminal velocity with the wall correction for
the tank): within 5 %.

    python validation/settling_sphere.py [--set KEY=VALUE ...]    # ~30 min on 2 cores (a = 4 dx, 185 k particles)
    python validation/settling_sphere.py --set particles.dx=0.002 --name settling_sphere_a5dx    # ~1 h (5 dx)
    python validation/settling_sphere.py --set particles.dx=0.0016667 --name settling_sphere_a6dx    # ~3 h (6 dx)
    python validation/settling_sphere.py --reuse    # measure runs/settling_sphere as it is, if it ran to its end
    python validation/settling_sphere.py --stopped [--set ...]    # ... as far as it got, if it was stopped
"""

from __future__ import annotations

import argparse

import common
from common import run_case, save_run

TUBE_RADIUS = 0.04  # m, the bore of cases/tube.stl


def haberman_sayre(lam: float) -> float:
    """Drag factor K = F / (6 pi mu a U) of a sphere of radius a on the axis of a cylinder of radius R, lam = a/R
    (Haberman & Sayre 1958; within about 1 % of the exact values for lam <= 0.6)."""
    return (1.0 - 0.75857 * lam**5) / (1.0 - 2.1050 * lam + 2.0865 * lam**3 - 1.7068 * lam**5 + 0.72603 * lam**6)


def terminal_speed(a: float, radius: float, drho: float, mu: float, g: float = 9.81) -> float:
    """Stokes' terminal speed (m/s) with the wall factor: (4/3) pi a^3 drho g = 6 pi mu a U K."""
    return 2.0 * drho * g * a * a / (9.0 * mu * haberman_sayre(a / radius))


CASE, OUT = "settling_sphere_3d", "runs/settling_sphere"


def run(overrides=(), stopped: bool = False) -> dict:
    """Run the case (or, with ``stopped``, read runs/settling_sphere as far as it got) and measure it."""
    overrides = ["output.vtk=false", *overrides]
    if stopped:
        case, p = common.load(CASE, overrides), common.probes(OUT)
        summary = {"status": f"stopped at t = {p['t'][-1]:.4f} s (the case ends at {case.time.end:g} s)",
                   "wall_s": None}
        return measure(case, summary, p, float(p["t"][-1]))
    case, summary, p = run_case(CASE, overrides, OUT)
    return measure(case, summary, p, case.time.end)


def measure(case, summary: dict, p, t_end: float) -> dict:
    """The sphere's speed averaged over the second half of [0, t_end] (and, to show it has settled, over the
    last quarter) against Stokes' terminal speed with the tube's wall factor."""
    b = case.body[0]
    a = 0.5 * (b.max[0] - b.min[0])
    rho = case.physics.rho0
    u = terminal_speed(a, TUBE_RADIUS, b.density - rho, rho * case.physics.nu)
    speed = float(-p["v_ball_z"][p["t"] >= 0.5 * t_end].mean())
    last = float(-p["v_ball_z"][p["t"] >= 0.75 * t_end].mean())
    return {"status": summary["status"], "dx": case.particles.dx, "a_over_dx": a / case.particles.dx,
            "a_over_R": a / TUBE_RADIUS, "wall_factor": haberman_sayre(a / TUBE_RADIUS), "terminal_speed": u,
            "stokes_speed_unbounded": u * haberman_sayre(a / TUBE_RADIUS), "t_end": t_end, "speed": speed,
            "speed_rel_err": speed / u - 1.0, "speed_last_quarter_rel_err": last / u - 1.0,
            "reynolds": 2 * a * speed / case.physics.nu, "wall_s": summary["wall_s"], "_t": p["t"].tolist(),
            "_v": (-p["v_ball_z"]).tolist()}


def plot(ax, results) -> None:
    for m in results:
        ax.plot(m["_t"], m["_v"], label=f"sphfem, a = {m['a_over_dx']:.0f} dx")
        ax.axhline(m["terminal_speed"], color="k", lw=1, label="Stokes with Haberman & Sayre's wall factor")
        ax.axhline(m["stokes_speed_unbounded"], color="k", ls=":", lw=1, label="Stokes, unbounded")
    ax.set(xlabel="t (s)", ylabel="settling speed (m/s)", title=f"sphere on a tube's axis, a/R = {results[0]['a_over_R']:.2f}")
    ax.legend(fontsize=8)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--reuse", action="store_true", help="measure runs/settling_sphere if it ran to its end")
    ap.add_argument("--stopped", action="store_true",
                    help="measure runs/settling_sphere as far as it got (a run stopped before its end, to its last "
                    "checkpoint), over the second half of the time it reached")
    ap.add_argument("--name", default="settling_sphere", help="the results' name in validation/results")
    args = ap.parse_args()
    common.REUSE = args.reuse
    save_run(args.name, plot, run(args.set, args.stopped))
