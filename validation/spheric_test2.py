"""Validation: SPHERIC Test 2 (Kleefsman et al. 2005): 3-D dam break against a box.

Runs cases/spheric_test2.toml (default dx = 0.025 m, t <= 2 s) and compares the gauges H1-H4 and the pressures
P1-P4 with the MARIN record. Writes validation/results/spheric_test2.png and spheric_test2.json:

* NMAE of H2 and H4: mean |h_sim - h_exp| / max h_exp over 0 <= t <= t_end
* P1: peak value and time, and arrival time (first > 1 kPa), against 11.2 kPa at 0.415 s (arrival 0.394 s); the
  peak also after a 5 ms moving average (the record is sampled at 1 kHz by sensors 9 mm across, while the
  probe is instantaneous and carries the weakly compressible model's acoustic ringing)

    python validation/spheric_test2.py [--dx 0.025] [--end 2.0] [--out runs/validation_spheric_test2] [--reuse]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from common import save  # noqa: E402

from sphfem.case import load_case  # noqa: E402
from sphfem.simulation import Simulation  # noqa: E402

HERE = Path(__file__).parent


def nmae(t, sim, t_ref, ref):
    sel = t_ref <= t[-1]
    s = np.interp(t_ref[sel], t, sim)
    return float(np.mean(np.abs(s - ref[sel])) / np.max(np.abs(ref[sel])))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dx", type=float, default=0.025)
    ap.add_argument("--end", type=float, default=2.0)
    ap.add_argument("--out", default="runs/validation_spheric_test2")
    ap.add_argument("--reuse", action="store_true", help="recompute the metrics of an existing run folder")
    args = ap.parse_args()
    if args.reuse:
        summary = json.loads((Path(args.out) / "summary.json").read_text())
    else:
        case = load_case(HERE.parent / "cases" / "spheric_test2.toml",
                         [f"particles.dx={args.dx}", f"time.end={args.end}", "output.interval=0.1"])
        summary = Simulation(case, args.out).run(progress=True)
    sim = np.genfromtxt(Path(args.out) / "probes.csv", delimiter=",", names=True)
    ref = np.genfromtxt(HERE / "reference" / "spheric_test2_kleefsman_2005.csv", delimiter=",", names=True)
    t, tr = sim["t"], ref["t_s"]
    p1 = sim["P1"]
    k = int(np.argmax(p1))
    arrive = t[np.argmax(p1 > 1000.0)] if np.any(p1 > 1000.0) else float("nan")
    width = max(1, int(round(0.005 / np.median(np.diff(t)))))
    p1_avg = np.convolve(p1, np.ones(width) / width, mode="same")
    kf = int(np.argmax(p1_avg))
    metrics = {
        "dx": args.dx,
        "particles": summary["n_fluid"] + summary["n_boundary"],
        "removed_particles": summary["removed_particles"],
        "t_end": args.end,
        "nmae_H2": nmae(t, sim["H2"], tr, ref["H2_m"]),
        "nmae_H4": nmae(t, sim["H4"], tr, ref["H4_m"]),
        "nmae_H1": nmae(t, sim["H1"], tr, ref["H1_m"]),
        "nmae_H3": nmae(t, sim["H3"], tr, ref["H3_m"]),
        "P1_peak_Pa": float(p1[k]),
        "P1_peak_t_s": float(t[k]),
        "P1_arrival_t_s": float(arrive),
        "P1_peak_5ms_average_Pa": float(p1_avg[kf]),
        "P1_peak_5ms_average_t_s": float(t[kf]),
        "P1_peak_exp_Pa": 11.2e3,
        "P1_peak_exp_t_s": 0.415,
        "P1_arrival_exp_t_s": 0.394,
        "wall_s": summary["wall_s"],
        "particle_steps_per_s": summary["particle_steps_per_s"],
    }
    fig, axes = plt.subplots(2, 4, figsize=(16, 6.5), constrained_layout=True, sharex=True)
    for j, name in enumerate(["H1", "H2", "H3", "H4"]):
        ax = axes[0, j]
        ax.plot(tr, ref[f"{name}_m"], color="tab:blue", lw=0.8, label="experiment (MARIN)")
        ax.plot(t, sim[name], "k", lw=1.2, label=f"sphfem dx = {args.dx} m")
        ax.set(title=f"{name} water height", ylabel="h (m)", xlim=(0, args.end))
        ax.grid(alpha=0.3)
    for j, name in enumerate(["P1", "P2", "P3", "P4"]):
        ax = axes[1, j]
        ax.plot(tr, ref[f"{name}_Pa"] / 1e3, color="tab:blue", lw=0.8, label="experiment (MARIN)")
        ax.plot(t, sim[name] / 1e3, "k", lw=1.2, label="sphfem")
        ax.set(title=f"{name} pressure on the box", ylabel="p (kPa)", xlabel="t (s)")
        ax.grid(alpha=0.3)
    axes[0, 0].legend()
    fig.suptitle("SPHERIC Test 2 (Kleefsman et al. 2005)")
    save("spheric_test2", fig, metrics, dpi=110)


if __name__ == "__main__":
    main()
