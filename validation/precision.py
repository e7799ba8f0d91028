"""Validation: the float32 pair pass (``compute.precision = "float32"``, issue 11) against float64.

Each case runs twice, float64 then float32, the same in everything else, and the script reports each run's own
errors against the analytic solution or the experiment and the two runs' difference:

* the shipped 2-D tank at rest (1 m of water, dx = 0.02 m, 1 s): the probes' means over 0.5-1 s against
  rho g (H - z), the largest speed against sqrt(g H), the probes' largest difference between the runs;
* the shipped 3-D tank at rest (0.4 m of water, dx = 0.02 m, 0.8 s): the floor probe and the largest speed;
* the shipped dam break (Martin & Moyce, a / dx = 20 and 40, to T = 6): the RMS of Z(T) for T <= 3 against both
  data sets, the late front speed, and the largest difference of the two fronts in dx;
* with ``--spheric``, SPHERIC Test 2 at dx = 0.04 m to 1.5 s: P1's peak, arrival and mean, the gauges' NMAE.

The wall time of each run is written too (this host is shared: a ratio of one pair of runs is not a benchmark;
``benchmarks/precision.py`` times the pair pass alone). Writes validation/results/precision.json and .png.

    python validation/precision.py             # ~12 min on 2 cores
    python validation/precision.py --spheric   # SPHERIC Test 2 at dx = 0.04 m to 1.5 s instead (results
                                               # precision_spheric.json)
"""

from __future__ import annotations

import math

import numpy as np
from common import run_case, save

from sphfem.results.benchmarks import DAM_BREAK_A, dam_break_metrics, dam_break_references, spheric_metrics

RHO, G = 1000.0, 9.81
PRECISIONS = ("float64", "float32")


def _settled(data, name, t0):
    return float(np.mean(data[name][data["t"] >= t0]))


def _vmax(out: str) -> float:
    """The largest fluid speed of a run's last state (its checkpoint at the end)."""
    import h5py

    with h5py.File(f"{out}/checkpoint.h5") as f:
        part = f["state/fluid/particles"]
        fl = part["fluid"][()] == 1
        return float(np.linalg.norm(part["vel"][()][fl], axis=1).max())


def hydrostatic_2d(precision: str) -> dict:
    case, summary, data = run_case("hydrostatic_2d", ["output.vtk=false", f'compute.precision="{precision}"'],
                                   f"runs/precision/hydrostatic_2d_{precision}")
    depth = 1.0
    m = {"status": summary["status"], "wall_s": summary["wall_s"], "n_fluid": summary["n_fluid"]}
    for pr in case.probe:
        if pr.kind != "pressure":
            continue
        z = pr.position[1]
        m[f"{pr.name}_rel_err"] = _settled(data, pr.name, 0.5) / (RHO * G * (depth - z)) - 1.0
    m["vmax_over_sqrt_gH"] = _vmax(f"runs/precision/hydrostatic_2d_{precision}") / math.sqrt(G * depth)
    m["_data"] = data
    return m


def hydrostatic_3d(precision: str) -> dict:
    case, summary, data = run_case("hydrostatic_3d", ["output.vtk=false", f'compute.precision="{precision}"'],
                                   f"runs/precision/hydrostatic_3d_{precision}")
    depth = 0.4
    m = {"status": summary["status"], "wall_s": summary["wall_s"], "n_fluid": summary["n_fluid"],
         "p_bottom_rel_err": _settled(data, "p_bottom", 0.4) / (RHO * G * (depth - 0.01)) - 1.0}
    m["vmax_over_sqrt_gH"] = _vmax(f"runs/precision/hydrostatic_3d_{precision}") / math.sqrt(G * depth)
    m["_data"] = data
    return m


def dam_break(precision: str, resolution: int) -> dict:
    a = DAM_BREAK_A
    case, summary, data = run_case("dam_break_2d", [f"particles.dx={a / resolution}", "output.vtk=false",
                                                     f"time.end={6.0 / math.sqrt(2 * G / a)}",
                                                     f'compute.precision="{precision}"'],
                                   f"runs/precision/dam_break_{resolution}_{precision}")
    m = {"status": summary["status"], "wall_s": summary["wall_s"], "n_fluid": summary["n_fluid"],
         "removed_particles": summary["removed_particles"]}
    m.update(dam_break_metrics(data["t"] * math.sqrt(2 * G / a), data["front"] / a))
    m["_data"] = data
    return m


def spheric(precision: str, dx: float = 0.04) -> dict:
    case, summary, data = run_case("spheric_test2", [f"particles.dx={dx}", "output.vtk=false", "time.end=1.5",
                                                      f'compute.precision="{precision}"'],
                                   f"runs/precision/spheric_{dx:g}_{precision}")
    m = {"status": summary["status"], "wall_s": summary["wall_s"], "n_fluid": summary["n_fluid"],
         "removed_particles": summary["removed_particles"]}
    m.update(spheric_metrics(data))
    m["_data"] = data
    return m


def main() -> None:
    import argparse

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spheric", action="store_true", help="SPHERIC Test 2 at dx = 0.04 m to 1.5 s only (~25 min)")
    args = ap.parse_args()
    out: dict = {}
    runs = {"hydrostatic_2d": hydrostatic_2d, "hydrostatic_3d": hydrostatic_3d,
            "dam_break_20": lambda p: dam_break(p, 20), "dam_break_40": lambda p: dam_break(p, 40)}
    if args.spheric:
        runs = {"spheric_0.04": spheric}
    traces = {}
    for name, fn in runs.items():
        pair = {p: fn(p) for p in PRECISIONS}
        a, b = pair["float64"]["_data"], pair["float32"]["_data"]
        entry = {p: {k: v for k, v in m.items() if not k.startswith("_")} for p, m in pair.items()}
        names = [n for n in a.dtype.names if n not in ("t", "mass", "energy") and not n.startswith("_")]
        n = min(len(a), len(b))
        for col in names:
            entry[f"{col}_largest_difference"] = float(np.max(np.abs(a[col][:n] - b[col][:n])))
        if "front" in names:
            dx = DAM_BREAK_A / int(name.rsplit("_", 1)[1])
            entry["front_largest_difference_dx"] = entry["front_largest_difference"] / dx
        entry["wall_ratio_float32_over_float64"] = entry["float32"]["wall_s"] / entry["float64"]["wall_s"]
        out[name] = entry
        traces[name] = (a, b)
        print(name, entry, flush=True)
    if args.spheric:
        fig, ax = plt.subplots(figsize=(6.4, 4))
        a, b = traces["spheric_0.04"]
        ax.plot(a["t"], a["P1"] / 1e3, label="P1, float64")
        ax.plot(b["t"], b["P1"] / 1e3, "--", label="P1, float32")
        ax.set(xlabel="t (s)", ylabel="p (kPa)", title="SPHERIC Test 2, dx = 0.04 m")
        ax.legend()
        save("precision_spheric", fig, out)
        return
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    a, b = traces["hydrostatic_2d"]
    for col in ("p_bottom", "p_mid"):
        axes[0].plot(a["t"], a[col] / 1e3, label=f"{col}, float64")
        axes[0].plot(b["t"], b[col] / 1e3, "--", label=f"{col}, float32")
    axes[0].set(xlabel="t (s)", ylabel="p (kPa)", title="2-D tank at rest, dx = 0.02 m")
    axes[0].legend(fontsize=7)
    mm, ko = dam_break_references()
    axes[1].plot(mm[:, 0], mm[:, 1], "ko", ms=3, label="Martin & Moyce 1952")
    for name in ("dam_break_20", "dam_break_40"):
        a, b = traces[name]
        k = math.sqrt(2 * G / DAM_BREAK_A)
        axes[1].plot(a["t"] * k, a["front"] / DAM_BREAK_A, label=f"a/{name[-2:]}, float64")
        axes[1].plot(b["t"] * k, b["front"] / DAM_BREAK_A, "--", label=f"a/{name[-2:]}, float32")
    axes[1].set(xlabel="T = t sqrt(2g/a)", ylabel="Z = z / a", title="dam break front", xlim=(0, 6))
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    save("precision", fig, out)


if __name__ == "__main__":
    main()
