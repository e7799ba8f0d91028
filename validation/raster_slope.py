"""Validation: raster in, raster out -- a plane tilted at 20 degrees as an elevation raster gives the run of
``tank.slope = 20``.

The same water in both: a block d = 0.1 m thick (normal to the floor) and 0.17 m long (0.16 m across in the
world: 16 dx at dx = 0.01), 0.6 m down a 1.9 m flume 0.1 m wide, released at rest and sliding down the
frictionless floor. Run once in the channel frame (``tank.slope = 20``: a box of fluid on a flat floor, gravity
turned) and once in the world frame on a raster of the plane (``[terrain]``, written here as an ESRI ASCII grid;
the block a ``fluid.depth`` of d / cos(20 deg) above the ground). ``--ends normal`` (the comparison issue 12's
target is judged on): the raster's block is the channel run's own, an STL box turned onto the plane (ends normal
to it, its length and thickness those the channel run's lattice holds). ``--ends vertical`` (the default, the
comparison before fluid blocks had shapes): a box whose ends are cut vertically through the mid-depth of the
channel run's ends, which keeps its volume but not its shape.
Both with the same c0. The front (the furthest fluid particle within 2h - dx/2 of the floor, measured along the
floor from the flume's upstream end) is taken every 0.01 s, and the block's centroid, which a frictionless floor
lets slide at g sin(theta) t^2 / 2 whatever the block's shape, is compared with that. Writes
validation/results/raster_slope.png and .json (named after --dx, --width and --set where they are not the
defaults). Target (issue 12): the two fronts within one dx. With vertical ends they differ at t = 0 by the ends'
shapes (the vertical cut's foot lies (d/2) tan(theta) = 1.8 dx beyond the normal cut's); the metrics give the
difference at the start, every 0.1 s, and the largest from 0.1 s on.

    python validation/raster_slope.py [--dx 0.01] [--end 0.4] [--width 0.1] [--ends normal] [--set KEY=VALUE ...]

2.5 minutes on 2 cores at dx = 0.01 m, 5.5 at 0.0075.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
from common import every, save_run

from sphfem.case import load_case
from sphfem.geometry.terrain import load_terrain, write_asc
from sphfem.simulation import Simulation

SLOPE, D, S0, LB, LENGTH, WIDTH, C0, G = 20.0, 0.1, 0.6, 0.17, 1.9, 0.1, 20.0, 9.81
CELL = 0.02  # raster cell (m); the raster runs 2 cells past the tank on every side

COMMON = """
dim = 3
[particles]
dx = {dx}
[physics]
c0 = {c0}
[time]
end = {end}
[output]
vtk = false
probe_interval = 0.01
[[probe]]
name = "mass"
kind = "mass"
"""


def slope_case(dx: float, end: float, width: float = WIDTH) -> str:
    # the cubic lattice, as the raster run's (a terrain's default), so that the two runs differ in their floors only
    return COMMON.format(dx=dx, c0=C0, end=end).replace("[particles]", '[particles]\nlattice = "cubic"') + f"""
[tank]
size = [{LENGTH}, {width}, {2.5 * D}]
slope = {SLOPE}
[[fluid]]
min = [{S0}, 0.0, 0.0]
max = [{S0 + LB}, {width}, {D}]
"""


def write_plane(path: Path, width: float = WIDTH) -> float:
    """The floor z = (x_last - x) tan(theta) on cells reaching 2 beyond the tank's footprint (x_last the last
    cell centre); returns its height at x = 0 (the flume's upstream end)."""
    a = math.radians(SLOPE)
    length = LENGTH * math.cos(a)
    nx, ny = int(math.ceil(length / CELL)) + 4, int(math.ceil(width / CELL)) + 4
    x = -2 * CELL + (np.arange(nx) + 0.5) * CELL
    top = x[-1] * math.tan(a)  # the lowest cell centre at z = 0
    z = top - x * math.tan(a)
    write_asc(path, np.repeat(z[:, None], ny, axis=1), CELL, (-2 * CELL, -2 * CELL), decimals=9)
    return top


def channel_block(dx: float) -> tuple[float, float]:
    """Length and thickness of the channel run's block as its lattice fills it (a box holds the count of dx
    nearest its extent: 23 x 13 at dx = 0.0075 for 0.17 x 0.1 m)."""
    return round(LB / dx) * dx, round(D / dx) * dx


def write_block(path: Path, dx: float, width: float = WIDTH) -> None:
    """The channel run's block (:func:`channel_block`) as a closed surface in the channel's frame, ends normal to
    the floor, reaching beyond its floor, top and sides, which the ground, the layer's depth and the tank cut."""
    import trimesh

    length, thick = channel_block(dx)
    lo, hi = np.array([S0, -CELL, -0.5 * thick]), np.array([S0 + length, width + CELL, 1.5 * thick])
    box = trimesh.creation.box(extents=hi - lo)
    box.apply_translation(0.5 * (lo + hi))
    box.export(path)


def raster_case(dx: float, end: float, asc: Path, width: float = WIDTH, ends: str = "vertical") -> str:
    """The world-frame run on the raster. ``ends``: 'vertical', a box cut through the channel run's ends at
    mid-depth, d / cos(theta) deep; 'normal', the channel run's block as its lattice fills it (an STL block turned
    onto the plane, ends normal to it, :func:`channel_block`)."""
    a = math.radians(SLOPE)
    top = write_plane(asc, width)
    if ends == "normal":
        write_block(asc.with_name("block.stl"), dx, width)
        depth = channel_block(dx)[1] / math.cos(a)
        block = f"""shape = "stl"
path = "{asc.with_name('block.stl')}"
rotate = [0.0, {-SLOPE}, 0.0]
translate = [0.0, 0.0, {top}]"""
    else:
        depth = D / math.cos(a)
        x0 = S0 * math.cos(a) + 0.5 * D * math.sin(a)  # vertical cuts through the channel run's ends at mid-depth
        x1 = (S0 + LB) * math.cos(a) + 0.5 * D * math.sin(a)
        block = f"""min = [{x0}, 0.0, 0.0]
max = [{x1}, {width}, {top + D / math.cos(a) + 0.05}]"""
    return COMMON.format(dx=dx, c0=C0, end=end) + f"""
[tank]
size = [{LENGTH * math.cos(a)}, {width}, {top + D / math.cos(a) + 0.1}]
[terrain]
path = "{asc}"
offset = [0.0, 0.0, 0.0]
[[fluid]]
{block}
depth = {depth}
"""


def along_floor(case, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance along the floor from the upstream end, and height normal to it, of points (n, 3)."""
    if case.terrain is None:
        return pos[:, 0], pos[:, 2]
    a = math.radians(SLOPE)
    normal = (pos[:, 2] - load_terrain(case.terrain).height(pos[:, :2])) * math.cos(a)
    return (pos[:, 0] - normal * math.sin(a)) / math.cos(a), normal


def run(name: str, text: str, out: Path, overrides=()) -> dict:
    case = load_case(text, list(overrides))
    sim = Simulation(case, out)
    trace = {"t": [], "front": [], "back": [], "centroid": []}
    h, dx = case.h_over_dx * case.particles.dx, case.particles.dx

    def record(t, st, fl):
        along, normal = along_floor(case, st.pos[fl])
        near = normal < 2.0 * h - 0.5 * dx
        trace["t"].append(t)
        trace["front"].append(float(along[near].max() + 0.5 * dx))
        trace["back"].append(float(along.min() - 0.5 * dx))
        trace["centroid"].append(float(along.mean()))

    sim.hooks.append(every(0.01, 0.0, record))
    summary = sim.run(progress=sys.stderr.isatty())
    probes = np.genfromtxt(out / "probes.csv", delimiter=",", names=True)
    return {"name": name, "status": summary["status"], "fluid_particles": summary["n_fluid"],
            "mass_start_kg": float(probes["mass"][0]), "removed_particles": summary["removed_particles"],
            "wall_s": summary["wall_s"], "front_every_0.1_s_m": trace["front"][::10], "_trace": trace}


def compare(a: dict, b: dict, dx: float) -> dict:
    ta, fa = np.array(a["_trace"]["t"]), np.array(a["_trace"]["front"])
    tb, fb = np.array(b["_trace"]["t"]), np.array(b["_trace"]["front"])
    n = min(ta.size, tb.size)
    diff = fb[:n] - fa[:n]
    later = ta[:n] >= 0.1 - 1e-9
    ideal = 0.5 * G * math.sin(math.radians(SLOPE)) * ta[:n] ** 2  # a frictionless block's centroid

    def centroid_lag(m):  # the centroid's travel against the frictionless block's, every 0.1 s from 0.1 s
        c = np.array(m["_trace"]["centroid"][:n])
        return [float((c[k] - c[0]) / ideal[k] - 1.0) for k in range(10, n, 10)]

    return {"dx": dx, "slope_deg": SLOPE, "layer_m": D, "largest_front_difference_m": float(np.abs(diff).max()),
            "largest_front_difference_over_dx": float(np.abs(diff).max() / dx),
            "front_difference_at_start_over_dx": float(diff[0] / dx),
            "largest_front_difference_from_0.1_s_over_dx": float(np.abs(diff[later]).max() / dx),
            "front_difference_every_0.1_s_over_dx": [float(diff[k] / dx) for k in range(0, n, 10)],
            "front_difference_at_end_m": float(diff[-1]), "front_run_m": float(fa[n - 1] - fa[0]),
            "mass_ratio_raster_to_slope": b["mass_start_kg"] / a["mass_start_kg"],
            "centroid_travel_rel_err_every_0.1_s": {"slope": centroid_lag(a), "raster": centroid_lag(b)},
            "runs": [{k: v for k, v in m.items() if not k.startswith("_")} for m in (a, b)],
            "_traces": (a["_trace"], b["_trace"])}


def plot(ax, results) -> None:
    for m in results:
        ts, tr = m["_traces"]
        ax.plot(ts["t"], ts["front"], label="tank.slope = 20: front")
        ax.plot(tr["t"], tr["front"], "--", label="raster of the plane: front")
        ax.plot(ts["t"], ts["back"], label="tank.slope = 20: back")
        ax.plot(tr["t"], tr["back"], "--", label="raster: back")
        ax.set_title(f"a block sliding down a 20 degree plane, dx = {m['dx']:g} m: largest front difference "
                     f"{m['largest_front_difference_over_dx']:.2f} dx", fontsize=9)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("distance along the floor (m)")
    ax.legend(fontsize=8)


def set_label(kv: str) -> str:
    """A --set KEY=VALUE as it names the results: the key's last part and the value (numbers as %g;
    true/false as the bare key, a false one prefixed with "no")."""
    key, value = kv.split("=", 1)
    key = key.split(".")[-1]
    if value.lower() in ("true", "false"):
        return key if value.lower() == "true" else "no" + key
    try:
        return key + f"{float(value):g}"
    except ValueError:
        return key + value.strip("'\"")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dx", type=float, default=0.01)
    ap.add_argument("--end", type=float, default=0.4)
    ap.add_argument("--width", type=float, default=WIDTH, help="the channel's width (m)")
    ap.add_argument("--ends", choices=("vertical", "normal"), default="vertical",
                    help="the raster run's block: cut vertically (a box), or the channel run's own (an STL block)")
    ap.add_argument("--set", action="append", default=[], help="KEY=VALUE for both runs (results named after it)")
    args = ap.parse_args()
    name = "raster_slope" + ("" if args.dx == 0.01 else f"_{args.dx:g}") + (
        "" if args.width == 0.1 else f"_w{args.width:g}") + ("" if args.ends == "vertical" else "_normal_ends") + "".join(
        "_" + set_label(kv) for kv in args.set)
    root = Path("runs") / name
    root.mkdir(parents=True, exist_ok=True)
    a = run("slope", slope_case(args.dx, args.end, args.width), root / "slope", args.set)
    b = run("raster", raster_case(args.dx, args.end, (root / "plane.asc").resolve(), args.width, args.ends),
            root / "raster", args.set)
    save_run(name, plot, compare(a, b, args.dx))


if __name__ == "__main__":
    main()
