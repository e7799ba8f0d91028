"""Validation: Turek & Hron (2006) CSM3, the FEM solid alone (elastic beam swinging under gravity).

Runs cases/turek_hron_csm3.toml for 10 s (default T6, 70 x 4 cells) and compares u_x, u_y of point A with the
FEATFLOW reference curve and the published values u_y = -63.607 +- 65.160 mm, f = 1.0995 Hz.
Writes validation/results/turek_hron_csm3.png and turek_hron_csm3.json.

    python validation/turek_hron_csm3.py [--divisions 70 4] [--element t6] [--end 10]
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
from sphfem.paths import REFERENCE  # noqa: E402
from sphfem.simulation import Simulation  # noqa: E402

HERE = Path(__file__).parent


def mean_amp_freq(t, y, t_from):
    sel = t >= t_from
    t, y = t[sel], y[sel]
    mean = 0.5 * (y.max() + y.min())
    amp = 0.5 * (y.max() - y.min())
    z = y - mean
    up = np.nonzero((z[:-1] < 0) & (z[1:] >= 0))[0]
    tc = t[up] - z[up] * (t[up + 1] - t[up]) / (z[up + 1] - z[up])
    freq = (len(tc) - 1) / (tc[-1] - tc[0]) if len(tc) > 1 else float("nan")
    return float(mean), float(amp), float(freq)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--divisions", type=int, nargs=2, default=[70, 4])
    ap.add_argument("--element", default="t6")
    ap.add_argument("--end", type=float, default=10.0)
    ap.add_argument("--out", default="runs/validation_turek_hron_csm3")
    args = ap.parse_args()
    case = load_case(HERE.parent / "cases" / "turek_hron_csm3.toml",
                     [f"solid.0.mesh.divisions={args.divisions}", f'solid.0.element="{args.element}"',
                      f"time.end={args.end}", "output.interval=0.5"])
    summary = Simulation(case, args.out).run(progress=True)
    sim = np.genfromtxt(Path(args.out) / "probes.csv", delimiter=",", names=True)
    ref = np.genfromtxt(REFERENCE / "turek_hron_csm3_point_A.csv", delimiter=",", names=True)
    m, a, f = mean_amp_freq(sim["t"], sim["A_y"], 0.0)
    mr, ar, fr = mean_amp_freq(ref["time"], ref["Uy"], 0.0)
    pub = {"mean_mm": -63.607, "amplitude_mm": 65.160, "frequency_hz": 1.0995}
    metrics = {
        "element": args.element,
        "divisions": args.divisions,
        "nodes": summary["solids"]["beam"]["nodes"],
        "uy_mean_mm": 1e3 * m, "uy_amplitude_mm": 1e3 * a, "frequency_hz": f,
        "published": pub,
        "reference_curve": {"uy_mean_mm": 1e3 * mr, "uy_amplitude_mm": 1e3 * ar, "frequency_hz": fr},
        "rel_err_mean": abs(1e3 * m - pub["mean_mm"]) / abs(pub["mean_mm"]),
        "rel_err_amplitude": abs(1e3 * a - pub["amplitude_mm"]) / pub["amplitude_mm"],
        "rel_err_frequency": abs(f - pub["frequency_hz"]) / pub["frequency_hz"],
        "rms_uy_vs_curve_mm": float(1e3 * np.sqrt(np.mean((np.interp(ref["time"], sim["t"], sim["A_y"])
                                                            - ref["Uy"])[ref["time"] <= sim["t"][-1]] ** 2))),
        "steps": summary["steps"],
        "wall_s": summary["wall_s"],
    }
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True, constrained_layout=True)
    for ax, comp, rc in ((axes[0], "A_x", "Ux"), (axes[1], "A_y", "Uy")):
        ax.plot(ref["time"], 1e3 * ref[rc], color="tab:blue", lw=1.0, label="FEATFLOW reference")
        ax.plot(sim["t"], 1e3 * sim[comp], "k--", lw=1.0, label=f"sphfem {args.element} {args.divisions[0]}x{args.divisions[1]}")
        ax.set(ylabel=f"{rc[0].lower()}_{rc[1]} at A (mm)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="lower left")
    axes[1].set(xlabel="t (s)", xlim=(0, args.end))
    fig.suptitle("Turek-Hron CSM3: displacement of point A")
    save("turek_hron_csm3", fig, metrics, dpi=120)


if __name__ == "__main__":
    main()
