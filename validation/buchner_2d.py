"""Validation: Buchner (2002) 2-D dam break against a wall, in the setup of Marrone et al. (2011).

Runs cases/buchner_dam_break_2d.toml at H/dx = RESOLUTION and compares the far-wall pressure P1 (the wall's load on
the sensor face, 9 mm, averaged at 1 kHz; P1_fluid, the fluid's kernel pressure there, beside it) with Buchner's
record (src/sphfem/reference/buchner_2002_pressure_P1.csv):

* first-impact peak: largest p/(rho g H) for t sqrt(g/H) in [2.3, 3.6] (experiment 0.687 at 2.77)
* arrival: first time p/(rho g H) exceeds 0.1 (experiment, interpolated: 2.49)
* quasi-static mean over t sqrt(g/H) in [3.3, 5.0], when the water stands against the wall (experiment 0.548)

Writes validation/results/buchner_2d.png and .json.

With ``--seeds``, an ensemble: one run per seed, each with its initial fluid particles jittered by ``--jitter`` dx
(1e-6 by default: a round-off-sized difference; seed 0 is the run without jitter), all traces in one figure, and
each member's metrics with their mean, standard deviation and range in one results file (named NAME_ensemble).
At H/dx = 50 and 100 the first impact and the quasi-static mean depend on such differences
(docs/validation.md); the ensemble says by how much.

    python validation/buchner_2d.py [--resolution 100] [--out runs/validation_buchner] [--set KEY=VALUE ...] [--name NAME]
                                    [--seeds 0,1,2,3,4] [--jitter 1e-6] [--reuse]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import common
import numpy as np
from common import run_case, save_run

from sphfem.results.benchmarks import BUCHNER_H, BUCHNER_PEAK_WINDOW, buchner_metrics, buchner_reference

HERE = Path(__file__).parent
H, G, RHO = BUCHNER_H, 9.81, 1000.0
FIRST_IMPACT = (BUCHNER_PEAK_WINDOW[0], 3.0)  # t sqrt(g/H): the first impact, before the run-up sheet can leave the wall


def reference() -> tuple[np.ndarray, np.ndarray]:
    return buchner_reference()


def metrics_of(t_star, p1, point) -> dict:
    return buchner_metrics(t_star, p1, point)


def run(resolution: int, out: str, overrides=(), end: float = 1.8) -> dict:
    """Run the case at H/dx = resolution into ``out``; return the metrics (and the traces under '_trace')."""
    _, summary, data = run_case("buchner_dam_break_2d",
                                [f"particles.dx={H / resolution}", f"time.end={end}", "output.interval=0.1", *overrides], out)
    t_star = data["t"] * np.sqrt(G / H)
    scale = RHO * G * H
    m = {"resolution_H_over_dx": resolution, "dx": H / resolution, "status": summary["status"],
         "n_fluid": summary["n_fluid"], "removed_particles": summary["removed_particles"]}
    m.update(metrics_of(t_star, data["P1"] / scale, data["P1_point"] / scale))
    if "P1_fluid" in data.dtype.names:  # the fluid's kernel pressure on P1's face, for comparison
        fluid = metrics_of(t_star, data["P1_fluid"] / scale, data["P1_point"] / scale)
        m.update({f"fluid_{k}": fluid[k] for k in ("P1_peak_sim", "P1_peak_rel_err", "P1_arrival_rel_err",
                                                  "P1_quasi_static_rel_err")})
    first = (t_star >= FIRST_IMPACT[0]) & (t_star <= FIRST_IMPACT[1])
    m["first_impact_sim"] = float(np.max(data["P1"][first] / scale))  # the window's first part: 0.687 measured
    m["wall_s"] = summary["wall_s"]
    m["_trace"] = (t_star, data["P1"] / scale, data["P1_point"] / scale)
    return m


def plot(ax, results: list[dict]) -> None:
    tr, pr = reference()
    ax.plot(tr, pr, "o", mfc="none", color="black", ms=4, label="Buchner 2002 (P1)")
    for m in results:
        t, p, _ = m["_trace"]
        seed = f", seed {m['seed']}" if "seed" in m else ""
        ax.plot(t, p, lw=1.0, label=f"sphfem H/dx = {m['resolution_H_over_dx']} (9 mm face, 1 kHz){seed}")
    ax.set(xlabel=r"$t\sqrt{g/H}$", ylabel=r"$p/(\rho g H)$", xlim=(2.0, 7.3), title="Buchner 2-D dam break, P1")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--resolution", type=int, default=100, help="H / dx")
    ap.add_argument("--out", default=None)
    ap.add_argument("--end", type=float, default=1.8)
    ap.add_argument("--set", action="append", default=[], help="case override KEY=VALUE")
    ap.add_argument("--name", default="buchner_2d", help="the results' name in validation/results")
    ap.add_argument("--seeds", help="an ensemble: comma-separated jitter seeds (0: no jitter)")
    ap.add_argument("--jitter", type=float, default=1e-6, help="the ensemble's jitter (dx)")
    ap.add_argument("--reuse", action="store_true", help="read a member's run folder that ran to its end instead of "
                    "running it again")
    args = ap.parse_args()
    common.REUSE = args.reuse
    out = args.out or f"runs/validation_buchner_{args.resolution}"
    if args.seeds is None:
        save_run(args.name, plot, run(args.resolution, out, args.set, args.end), figsize=(7, 4.2))
        return
    members = []
    for seed in (int(v) for v in args.seeds.split(",")):
        jitter = [f"particles.jitter={args.jitter}", f"particles.seed={seed}"] if seed else []
        m = run(args.resolution, f"{out}_seed{seed}", [*args.set, *jitter], args.end)
        m.update(seed=seed, jitter_dx=args.jitter if seed else 0.0)
        members.append(m)
        print(json.dumps({k: v for k, v in m.items() if not k.startswith("_")}), flush=True)
    save_ensemble(f"{args.name}_ensemble", members)


def save_ensemble(name: str, members: list[dict]) -> None:
    """The members' traces in one figure; their metrics, and each metric's mean, sd and range, in one file."""
    rows = [{k: v for k, v in m.items() if not k.startswith("_")} for m in members]
    spread = {}
    for key in ("P1_peak_sim", "P1_peak_t_sim", "P1_arrival_sim", "P1_quasi_static_sim", "P1_peak_rel_err",
                "P1_arrival_rel_err", "P1_quasi_static_rel_err", "first_impact_sim"):
        v = np.array([r[key] for r in rows])
        spread[key] = {"mean": float(v.mean()), "sd": float(v.std(ddof=1)) if len(v) > 1 else 0.0,
                       "min": float(v.min()), "max": float(v.max())}
    save_run(name, lambda ax, _: plot(ax, members),
             {"resolution_H_over_dx": rows[0]["resolution_H_over_dx"], "members": rows, "spread": spread},
             figsize=(7, 4.2))


if __name__ == "__main__":
    main()
