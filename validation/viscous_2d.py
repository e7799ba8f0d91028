"""Validation of the viscous and yield-stress fluids, 2-D.

huppert
    cases/viscous_spreading_2d.toml: a viscous gravity current against Huppert's (1982) similarity solution
    x_N = 1.411 (g A^3 t / (3 nu))^(1/5). Fits x_N = c t^b over t in [t_fit, t_end] (well past the inertial phase)
    and reports b (target 0.20 +- 0.02) and the prefactor c / (g A^3 / (3 nu))^(1/5) (target 1.411 within 10 %).
slump
    cases/bingham_dam_break_2d.toml: a Bingham column collapses and stops; the arrested profile is compared with
    the shallow yield-stress deposit h(d) = sqrt(2 tau_y d / (rho g)) (Coussot, Proust & Ancey 1996), d the
    distance behind the front, where the deposit is shallow (h(d) <= 0.15 times its run-out: the front third).
    The surface is measured as the `height` probes do: where the kernel's fluid volume fraction falls through 1/2
    along a vertical line, every dx/2 along the deposit.

Writes validation/results/huppert_2d.{png,json} and bingham_slump_2d.{png,json}.

    python validation/viscous_2d.py huppert|slump [--dx DX] [--end T]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from common import save  # noqa: E402

from sphfem.case import load_case  # noqa: E402
from sphfem.simulation import Simulation  # noqa: E402
from sphfem.sph.interpolate import NO_GRAD, NO_MOMENTS, kernel_sums  # noqa: E402
from sphfem.sph.kernels import KERNELS  # noqa: E402

HERE = Path(__file__).parent
G = 9.81


def huppert(args) -> None:
    over = [f"time.end={args.end}"] + ([f"particles.dx={args.dx}"] if args.dx else []) + args.set
    case = load_case(HERE.parent / "cases" / "viscous_spreading_2d.toml", over)
    b = case.fluid[0]
    area = (b.max[0] - b.min[0]) * (b.max[1] - b.min[1])
    nu = case.physics.nu
    summary = Simulation(case, args.out or "runs/validation_huppert_2d").run(progress=True)
    p = np.genfromtxt(Path(args.out or "runs/validation_huppert_2d") / "probes.csv", delimiter=",", names=True)
    t, x = p["t"], p["front"]
    scale = (G * area**3 / (3 * nu)) ** 0.2
    sel = t >= args.t_fit
    slope, icpt = np.polyfit(np.log(t[sel]), np.log(x[sel]), 1)
    # prefactor with the exponent held at 1/5: least squares of x = c t^(1/5)
    c5 = float(np.sum(x[sel] * t[sel] ** 0.2) / np.sum(t[sel] ** 0.4))
    metrics = {"dx": case.particles.dx, "nu": nu, "area_m2": area, "t_fit_s": [args.t_fit, float(t[-1])],
               "n_fluid": summary["n_fluid"], "status": summary["status"],
               "exponent": float(slope), "exponent_target": 0.2,
               "prefactor_at_fitted_exponent": float(np.exp(icpt) / scale),
               "prefactor_at_exponent_0.2": c5 / scale, "prefactor_target": 1.411,
               "prefactor_rel_err": c5 / scale / 1.411 - 1.0, "wall_s": summary["wall_s"]}
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    ax.loglog(t[t > 0], x[t > 0], "k", lw=1.2, label=f"sphfem, dx = {case.particles.dx:g} m")
    tt = np.geomspace(0.1, t[-1], 50)
    ax.loglog(tt, 1.411 * scale * tt**0.2, "r--", lw=1, label=r"Huppert (1982): $1.411\,(gA^3t/3\nu)^{1/5}$")
    ax.axvspan(args.t_fit, t[-1], color="0.9", label="fit window")
    ax.set(xlabel="t (s)", ylabel="front position x_N (m)",
           title=f"Viscous gravity current: exponent {slope:.3f}, prefactor {c5 / scale:.3f}")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    save(args.name or "huppert_2d", fig, metrics)


def slump(args) -> None:
    over = [f"time.end={args.end}"] + ([f"particles.dx={args.dx}"] if args.dx else []) + args.set
    case = load_case(HERE.parent / "cases" / "bingham_dam_break_2d.toml", over)
    mat = case.material[0]
    out = Path(args.out or "runs/validation_bingham_slump_2d")
    sim = Simulation(case, out)
    summary = sim.run(progress=True)
    p = np.genfromtxt(out / "probes.csv", delimiter=",", names=True)
    s = sim.state
    fl = s.fluid == 1
    dx = case.particles.dx
    x, y = s.pos[fl, 0], s.pos[fl, 1]
    # free surface: the 1/2 crossing of the kernel volume fraction on vertical lines (as the height probes)
    xc = np.arange(0.25 * dx, x.max() + dx, 0.5 * dx)
    zs = np.arange(0.0, case.tank.size[1], 0.1 * dx)
    lines = np.zeros((xc.size * zs.size, 3))
    lines[:, 0] = np.repeat(xc, zs.size)
    lines[:, 1] = np.tile(zs, xc.size)
    ws = np.zeros(lines.shape[0])
    fs = np.zeros((lines.shape[0], 1))
    kernel_sums(lines, s.pos, s.rho, s.mass, s.p[:, None], s.fluid, sim.cells.offsets, sim.cells.grid.args,
                KERNELS[case.physics.kernel], sim.fluid.derived.h, 2, ws, fs, NO_MOMENTS, NO_GRAD)
    ws = ws.reshape(xc.size, zs.size)
    top = np.array([zs[np.nonzero(w >= 0.5)[0][-1]] if np.any(w >= 0.5) else 0.0 for w in ws])
    xc, top = xc[top > 0], top[top > 0]
    front = float(p["front"][-1])
    d = front - xc
    k = 2 * mat.tau_y / (mat.density * G)
    theory = np.sqrt(k * np.maximum(d, 0.0))
    shallow = (theory <= 0.15 * front) & (d > 3 * dx)
    err = np.abs(top[shallow] - theory[shallow]) / theory[shallow]
    inner = (d > 3 * dx) & (xc > 0.1 * front)  # the whole deposit but the wall region and the front tip
    err_all = np.abs(top[inner] - theory[inner]) / theory[inner]
    t = p["t"]
    late = t >= t[-1] - 0.5
    speed = float(np.polyfit(t[late], p["front"][late], 1)[0])
    peak_speed = float(np.max(np.gradient(p["front"], t)))
    metrics = {"dx": dx, "tau_y": mat.tau_y, "rho": mat.density, "mu_p": mat.mu, "m": mat.m, "mu_max": mat.mu_max,
               "status": summary["status"], "n_fluid": summary["n_fluid"], "t_end": float(t[-1]),
               "front_m": front, "front_speed_last_0.5s_m_per_s": speed,
               "front_speed_over_sqrt_gH": speed / np.sqrt(G * case.fluid[0].max[1]),
               "front_speed_peak_m_per_s": peak_speed, "creep_over_peak_speed": speed / peak_speed,
               "shallow_points": int(shallow.sum()), "shallow_d_range_m": [float(d[shallow].min()), float(d[shallow].max())]
               if shallow.any() else None,
               "profile_max_rel_err": float(err.max()) if err.size else None,
               "profile_mean_rel_err": float(err.mean()) if err.size else None,
               "profile_max_rel_err_whole_deposit": float(err_all.max()), "profile_mean_rel_err_whole_deposit":
               float(err_all.mean()), "wall_s": summary["wall_s"]}
    fig, axes = plt.subplots(2, 1, figsize=(8, 6.5), constrained_layout=True)
    axes[0].plot(x, y, ".", ms=1.5, color="tab:brown", label="particles at t_end")
    axes[0].plot(xc, top, "k", lw=1, label="deposit surface")
    dd = np.linspace(0, front, 200)
    axes[0].plot(front - dd, np.sqrt(k * dd), "r--", lw=1, label=r"$\sqrt{2\tau_y d/(\rho g)}$")
    axes[0].plot(xc[shallow], top[shallow], "o", mfc="none", color="tab:blue", ms=4, label="compared (shallow)")
    axes[0].set(xlabel="x (m)", ylabel="y (m)", aspect="equal",
                title=f"Bingham slump, tau_y = {mat.tau_y:g} Pa: deposit at t = {t[-1]:.2f} s")
    axes[0].legend(fontsize=8)
    axes[1].plot(t, p["front"], "k", lw=1)
    axes[1].set(xlabel="t (s)", ylabel="front (m)")
    for ax in axes:
        ax.grid(alpha=0.3)
    save(args.name or "bingham_slump_2d", fig, metrics)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("which", choices=["huppert", "slump"])
    ap.add_argument("--dx", type=float, default=None, help="particle spacing (default: the case's)")
    ap.add_argument("--end", type=float, default=None, help="end time (default: 10 s huppert, 3 s slump)")
    ap.add_argument("--t-fit", type=float, default=2.0, help="huppert: start of the fit window (s)")
    ap.add_argument("--out", default=None)
    ap.add_argument("--set", action="append", default=[], help="more case overrides (KEY=VALUE)")
    ap.add_argument("--name", default=None, help="name of the results files (default huppert_2d / bingham_slump_2d)")
    args = ap.parse_args()
    if args.end is None:
        args.end = 10.0 if args.which == "huppert" else 3.0
    (huppert if args.which == "huppert" else slump)(args)


if __name__ == "__main__":
    main()
