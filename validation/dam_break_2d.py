"""Validation: 2-D dam break against Martin & Moyce (1952) and Koshizuka & Oka (1996).

Runs cases/dam_break_2d.toml at dx = a/40 (finer than the tests' a/20) to T = t sqrt(2g/a) = 6 and writes
validation/results/dam_break_2d.png and dam_break_2d.json (RMS relative error of Z(T) for T <= 3 and over all
data points in the run, and the late front speed against Ritter's 2 sqrt(g H)).

    python validation/dam_break_2d.py [--resolution 40] [--out runs/validation_dam_break_2d]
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

HERE = Path(__file__).parent
A, G = 0.05715, 9.81


def rms_rel(t_star, z, ref, t_max):
    sel = (ref[:, 0] > 0) & (ref[:, 0] <= min(t_max, t_star[-1]))
    zi = np.interp(ref[sel, 0], t_star, z)
    return float(np.sqrt(np.mean(((zi - ref[sel, 1]) / ref[sel, 1]) ** 2))), int(sel.sum())


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--resolution", type=int, default=40, help="particles across the column width a")
    ap.add_argument("--out", default="runs/validation_dam_break_2d")
    args = ap.parse_args()
    t_end = 6.0 / np.sqrt(2 * G / A)
    case = load_case(HERE.parent / "cases" / "dam_break_2d.toml",
                     [f"particles.dx={A / args.resolution}", f"time.end={t_end}", "output.interval=0.05"])
    summary = Simulation(case, args.out).run(progress=True)
    data = np.genfromtxt(Path(args.out) / "probes.csv", delimiter=",", names=True)
    t_star = data["t"] * np.sqrt(2 * G / A)
    z = data["front"] / A
    mm = np.loadtxt(HERE / "reference" / "martin_moyce_1952_n2_a2.25in.csv", delimiter=",", skiprows=1)
    ko = np.loadtxt(HERE / "reference" / "koshizuka_oka_1996.csv", delimiter=",", skiprows=1)
    late = t_star >= 4.0
    speed = float(np.polyfit(t_star[late], z[late], 1)[0]) if late.sum() > 2 else float("nan")
    metrics = {
        "dx": case.particles.dx,
        "resolution_a_over_dx": args.resolution,
        "n_fluid": summary["n_fluid"],
        "rms_rel_martin_moyce_T_le_3": rms_rel(t_star, z, mm, 3.0)[0],
        "rms_rel_martin_moyce_all": rms_rel(t_star, z, mm, 99.0)[0],
        "rms_rel_koshizuka_oka_T_le_3": rms_rel(t_star, z, ko, 3.0)[0],
        "front_speed_T_ge_4_dZ_dT": speed,
        "ritter_speed_dZ_dT": 2.0,
        "wall_s": summary["wall_s"],
    }
    fig, ax = plt.subplots(figsize=(6.4, 4.4), constrained_layout=True)
    ax.plot(t_star, z, "k-", label=f"sphfem, a/dx = {args.resolution}")
    ax.plot(mm[:, 0], mm[:, 1], "o", mfc="none", label="Martin & Moyce 1952 (a = 2.25 in)")
    ax.plot(ko[:, 0], ko[:, 1], "s", mfc="none", label="Koshizuka & Oka 1996")
    tt = np.linspace(0, 6, 50)
    ax.plot(tt, 1 + 2 * tt, ":", color="grey", label="Ritter (shallow water)")
    ax.set(xlabel=r"$T = t\,\sqrt{2g/a}$", ylabel=r"$Z = x_{front}/a$", xlim=(0, 6), ylim=(1, 10),
           title="2-D dam break, surge front")
    ax.grid(alpha=0.3)
    ax.legend()
    save("dam_break_2d", fig, metrics, dpi=150)


if __name__ == "__main__":
    main()
