"""Validation: SPHERIC Test 2 (Kleefsman et al. 2005): 3-D dam break against a box.

Runs cases/spheric_test2.toml (default dx = 0.02 m, t <= 2 s) and compares the gauges H1-H4 and the pressures
P1-P4 (sampled at 1 kHz like the MARIN record) with the experiment. Writes validation/results/spheric_test2.png
and .json:

* NMAE of H1-H4: mean |h_sim - h_exp| / max h_exp over 0 <= t <= t_end (target <= 5 % each)
* P1: peak and its time, arrival (first > 1 kPa) against 11.2 kPa at 0.415 s and 0.394 s (targets +-30 %, 10 ms);
  mean over 0.5-1.5 s against the experiment's (target 15 %); the lowest sample of P1-P4 (target >= -5 kPa)

    python validation/spheric_test2.py [--dx 0.02] [--end 2.0] [--out DIR] [--set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from common import run_case

from sphfem.paths import REFERENCE

HERE = Path(__file__).parent
MEAN_WINDOW = (0.5, 1.5)


def nmae(t, sim, t_ref, ref):
    sel = t_ref <= t[-1]
    s = np.interp(t_ref[sel], t, sim)
    return float(np.mean(np.abs(s - ref[sel])) / np.max(np.abs(ref[sel])))


def reference():
    return np.genfromtxt(REFERENCE / "spheric_test2_kleefsman_2005.csv", delimiter=",", names=True)


def metrics_of(sim, ref) -> dict:
    t, tr = sim["t"], ref["t_s"]
    p1 = sim["P1"]
    k = int(np.argmax(p1))
    m = {}
    for name in ("H1", "H2", "H3", "H4"):
        m[f"nmae_{name}"] = nmae(t, sim[name], tr, ref[f"{name}_m"])
    m.update({
        "P1_peak_Pa": float(p1[k]),
        "P1_peak_t_s": float(t[k]),
        "P1_arrival_t_s": float(t[np.argmax(p1 > 1000.0)]) if np.any(p1 > 1000.0) else float("nan"),
        "P1_point_peak_Pa": float(np.max(sim["P1_point"])),
        "P1_peak_exp_Pa": float(np.max(ref["P1_Pa"])),
        "P1_peak_exp_t_s": float(tr[np.argmax(ref["P1_Pa"])]),
        "P1_arrival_exp_t_s": float(tr[np.argmax(ref["P1_Pa"] > 1000.0)]),
    })
    m["P1_peak_rel_err"] = m["P1_peak_Pa"] / m["P1_peak_exp_Pa"] - 1.0
    m["P1_arrival_err_s"] = m["P1_arrival_t_s"] - m["P1_arrival_exp_t_s"]
    if t[-1] >= MEAN_WINDOW[1]:
        sel, selr = (t >= MEAN_WINDOW[0]) & (t <= MEAN_WINDOW[1]), (tr >= MEAN_WINDOW[0]) & (tr <= MEAN_WINDOW[1])
        m["P1_mean_0.5_1.5_Pa"] = float(p1[sel].mean())
        m["P1_mean_0.5_1.5_exp_Pa"] = float(ref["P1_Pa"][selr].mean())
        m["P1_mean_rel_err"] = m["P1_mean_0.5_1.5_Pa"] / m["P1_mean_0.5_1.5_exp_Pa"] - 1.0
    m["P1_P4_min_Pa"] = float(min(sim[f"P{j}"].min() for j in range(1, 5)))
    return m


def run(dx: float, out: str, overrides=(), end: float = 2.0) -> dict:
    _, summary, sim = run_case("spheric_test2", [f"particles.dx={dx}", f"time.end={end}", "output.interval=0.1",
                                                 *overrides], out)
    m = {"dx": dx, "status": summary["status"], "particles": summary["n_fluid"] + summary["n_boundary"],
         "removed_particles": summary["removed_particles"], "t_end": float(sim["t"][-1])}
    m.update(metrics_of(sim, reference()))
    m["wall_s"] = summary["wall_s"]
    m["particle_steps_per_s"] = summary["particle_steps_per_s"]
    m["_probes"] = sim
    return m


def plot(axes, results: list[dict]) -> None:
    ref = reference()
    tr = ref["t_s"]
    for j, name in enumerate(["H1", "H2", "H3", "H4"]):
        ax = axes[0, j]
        ax.plot(tr, ref[f"{name}_m"], color="tab:blue", lw=0.8, label="experiment (MARIN)")
        for m in results:
            ax.plot(m["_probes"]["t"], m["_probes"][name], lw=1.0, label=f"sphfem dx = {m['dx']} m")
        ax.set(title=f"{name} water height", ylabel="h (m)", xlim=(0, max(m["t_end"] for m in results)))
        ax.grid(alpha=0.3)
    for j, name in enumerate(["P1", "P2", "P3", "P4"]):
        ax = axes[1, j]
        ax.plot(tr, ref[f"{name}_Pa"] / 1e3, color="tab:blue", lw=0.8, label="experiment (MARIN)")
        for m in results:
            ax.plot(m["_probes"]["t"], m["_probes"][name] / 1e3, lw=1.0, label=f"sphfem dx = {m['dx']} m (1 kHz)")
        ax.set(title=f"{name} pressure on the box", ylabel="p (kPa)", xlabel="t (s)")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)


def main() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from common import save

    ap = argparse.ArgumentParser()
    ap.add_argument("--dx", type=float, default=0.02)
    ap.add_argument("--end", type=float, default=2.0)
    ap.add_argument("--out", default=None)
    ap.add_argument("--set", action="append", default=[], help="case override KEY=VALUE")
    args = ap.parse_args()
    m = run(args.dx, args.out or f"runs/validation_spheric_test2_{args.dx}", args.set, args.end)
    fig, axes = plt.subplots(2, 4, figsize=(16, 6.5), constrained_layout=True, sharex=True)
    plot(axes, [m])
    fig.suptitle("SPHERIC Test 2 (Kleefsman et al. 2005)")
    m.pop("_probes")
    save("spheric_test2", fig, m, dpi=110)


if __name__ == "__main__":
    main()
