"""Validation: where a tank at rest's pressure meets zero, against dx (the lake's probes, issue 12).

A flat tank holding water 0.12 m deep (the depth of cases/terrain_lake_at_rest_3d.toml) runs 1 s (2-D) or 2 s
(3-D) from rest; in its last state the interior particles' pressure (more than 2 dx from the walls, the floor and
the top particle) is fitted against height, p = rho g s (L - z), and the script reports the slope s, the level L
against the water's 0.12 m (in dx), what the fit gives at the lake's probe heights (z = 0.03, 0.06, 0.09 m)
against rho g (0.12 - z), and the largest and RMS speed against sqrt(g H). Writes validation/results/
surface_level.json and .png.

    python validation/surface_level.py                  # 2-D, dx = 0.01, 0.005, 0.0025 m: ~5 min
    python validation/surface_level.py --3d             # also 3-D, 0.3 x 0.3 m, dx = 0.01, cubic and bcc: +21 min
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from common import save_run

from sphfem.case import load_case
from sphfem.simulation import Simulation

H, G, RHO = 0.12, 9.81, 1000.0
PROBES = (0.03, 0.06, 0.09)  # m: the lake's p_deep, p_mid, p_bump heights


def run(dim: int, dx: float, lattice: str | None = None) -> dict:
    """One tank: 2-D on the square lattice, 3-D on ``lattice`` (particles.lattice)."""
    width = 0.6 if dim == 2 else 0.3
    size = [width, 2 * H] if dim == 2 else [width, width, 2 * H]
    particles = {"dx": dx} if lattice is None else {"dx": dx, "lattice": lattice}
    end = 1.0 if dim == 2 else 2.0
    case = load_case({"dim": dim, "particles": particles, "tank": {"size": size},
                      "fluid": [{"min": [0.0] * dim, "max": [*size[:-1], H]}], "time": {"end": end},
                      "output": {"vtk": False}})
    sim = Simulation(case, f"runs/surface_level_{dim}d_{dx:g}_{lattice or 'square'}")
    summary = sim.run(progress=False)
    st = sim.fluid.state
    fl = st.fluid == 1
    x, p = st.pos[fl, :dim], st.p[fl]
    z, top = x[:, -1], x[:, -1].max()
    inner = (z > 2 * dx) & (z < top - 2 * dx)
    for k in range(dim - 1):
        inner &= (x[:, k] > 2 * dx) & (x[:, k] < width - 2 * dx)
    b, a = np.polyfit(z[inner], p[inner], 1)
    speed = np.linalg.norm(st.vel[fl], axis=1) / math.sqrt(G * H)
    m = {"dim": dim, "dx": dx, "lattice": lattice or "square", "status": summary["status"],
         "t_end": end, "n_fluid": int(fl.sum()), "slope_over_rho_g": float(-b / (RHO * G)),
         "level_offset_dx": float((-a / b - H) / dx), "top_particle_below_H_dx": float((H - top) / dx),
         "vmax_over_sqrt_gH": float(speed.max()), "vrms_over_sqrt_gH": float(np.sqrt(np.mean(speed**2))),
         "wall_s": summary["wall_s"]}
    for zp in PROBES:
        m[f"p_at_{zp:g}_rel_err"] = float((a + b * zp) / (RHO * G * (H - zp)) - 1.0)
    print(m, flush=True)
    return m


def plot(ax, results) -> None:
    for dim in (2, 3):
        rows = [m for m in results[0]["runs"] if m["dim"] == dim]
        for lattice in sorted({m["lattice"] for m in rows}):
            sel = [m for m in rows if m["lattice"] == lattice]
            ax.plot([m["dx"] for m in sel], [1e3 * m["level_offset_dx"] * m["dx"] for m in sel], "o-",
                    label=f"{dim}-D, {lattice}")
    ax.set(xscale="log", xlabel="dx (m)", ylabel="zero-pressure level - 0.12 m (mm)",
           title="where the pressure of water 0.12 m deep at rest meets zero")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--3d", dest="three", action="store_true", help="also the 3-D tank at dx = 0.01 m")
    args = ap.parse_args()
    runs = [run(2, dx) for dx in (0.01, 0.005, 0.0025)]
    if args.three:
        runs += [run(3, 0.01, lattice) for lattice in ("cubic", "bcc")]
    save_run("surface_level", plot, {"water_depth_m": H, "runs": runs})
