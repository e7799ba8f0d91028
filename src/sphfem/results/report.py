"""``sphfem report RUN_DIR``: plots, pictures of the flow and an HTML page, from a run folder alone.

Writes ``RUN_DIR/report/``:

- ``probes_<group>.png``: one figure per probe group (pressures, forces, heights, velocities, fronts, energy and
  mass, displacements, stresses, reactions), in SI units with the case's title;
- ``design.png``: the force on every obstacle and solid and the pressure on its upstream face (design.csv);
- ``snapshot_<k>.png``: the flow at chosen times -- 2-D: particles coloured by pressure, speed or phase, walls
  grey, solids by von Mises stress; 3-D: three orthographic views (side, top, end) -- drawn offscreen (Agg);
- ``flow.gif`` (and ``flow.mp4`` where ffmpeg is found): every snapshot in turn;
- ``index.html``: the summary numbers, the design numbers and every picture above.
"""

from __future__ import annotations

import html
import shutil
from functools import lru_cache
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import meshio  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402

from .run import Run, read_probes, read_run  # noqa: E402

DPI = 100
FIGSIZE = (8.0, 4.5)  # inches: 800 x 450 pixels
GROUPS = {  # probe kind -> (group, y label)
    "pressure": ("pressures", "pressure (Pa)"),
    "force": ("forces", "force (N, N/m in 2-D)"),
    "moment": ("moments", "moment (N m, N m/m in 2-D)"),
    "height": ("heights", "surface elevation (m)"),
    "velocity": ("velocities", "velocity (m/s), depth (m)"),
    "front": ("fronts", "front position (m)"),
    "kinetic_energy": ("energy", "kinetic energy (J, J/m in 2-D)"),
    "mass": ("mass", "fluid mass (kg, kg/m in 2-D)"),
    "displacement": ("displacements", "displacement (m)"),
    "von_mises_max": ("stresses", "largest von Mises stress (Pa)"),
    "reaction": ("reactions", "support reaction (N)"),
}
COLORS = {"pressure": ("pressure", "Pa"), "speed": ("speed", "m/s"), "phase": ("phase", "")}


def _columns(run: Run, pr) -> list[str]:
    names = run.probes.dtype.names
    return [c for c in names if c == pr.name or (c.startswith(pr.name + "_") and c[len(pr.name) + 1:] in
                                                 ("x", "y", "z", "depth"))]


def probe_figures(run: Run, folder: Path) -> list[Path]:
    """One PNG per probe group; returns the files written."""
    groups: dict[str, list] = {}
    for pr in run.case.probe:
        groups.setdefault(pr.kind, []).append(pr)
    t = run.probes["t"]
    out = []
    for kind, probes in groups.items():
        group, ylabel = GROUPS[kind]
        fig, ax = plt.subplots(figsize=FIGSIZE, dpi=DPI)
        for pr in probes:
            for c in _columns(run, pr):
                ax.plot(t, run.probes[c], label=c, lw=1.2)
        ax.set_xlabel("t (s)")
        ax.set_ylabel(ylabel)
        ax.set_title(f"{run.title}: {group}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
        fig.tight_layout()
        path = folder / f"probes_{group}.png"
        fig.savefig(path)
        plt.close(fig)
        out.append(path)
    return out


def design_figure(run: Run, folder: Path) -> Path | None:
    path = run.path / "design.csv"
    if not path.exists():
        return None
    d = read_probes(path)
    names = [n[:-3] for n in d.dtype.names if n.endswith("_Fx")]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(FIGSIZE[0], 1.5 * FIGSIZE[1]), dpi=DPI, sharex=True)
    for n in names:
        a1.plot(d["t"], d[f"{n}_Fx"], label=f"{n}: force along the flow", lw=1.2)
        a2.plot(d["t"], d[f"{n}_x0_p"], label=f"{n}: upstream face, face-averaged", lw=1.2)
    a1.set_ylabel("force (N, N/m in 2-D)")
    a2.set_ylabel("pressure (Pa)")
    a2.set_xlabel("t (s)")
    a1.set_title(f"{run.title}: loads on the obstacles")
    for a in (a1, a2):
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.tight_layout()
    out = folder / "design.png"
    fig.savefig(out)
    plt.close(fig)
    return out


@lru_cache(maxsize=8)
def _points(path: Path) -> tuple[np.ndarray, dict]:
    """A snapshot's points and point data, read once for the colour limits and the picture (read only)."""
    mesh = meshio.read(path)
    return mesh.points, mesh.point_data


def _field(data: dict, color: str) -> np.ndarray:
    if color == "speed":
        return np.linalg.norm(data["velocity"], axis=1)
    return np.asarray(data[color], float)


def _views(dim: int) -> list[tuple[int, int, str]]:
    if dim == 2:
        return [(0, 1, "")]
    return [(0, 2, "side (x-z)"), (0, 1, "top (x-y)"), (1, 2, "end (y-z)")]


def snapshot_figure(run: Run, t: float, files: dict[str, Path], color: str, limits, path: Path) -> Path:
    """The flow at one snapshot (see the module docstring); each particle drawn about its spacing dx wide."""
    case = run.case
    dim = case.dim
    views = _views(dim)
    size = case.tank.size
    spans = [(1.1 * size[i], (1.1 if j != dim - 1 else 1.3) * size[j]) for i, j, _ in views]
    width = FIGSIZE[0] if dim == 2 else 1.6 * FIGSIZE[0]
    panel = 0.78 * width / sum(w for w, _ in spans)  # inches per metre, shared by the views
    height = max(3.0, panel * max(hgt for _, hgt in spans) + 1.0)
    fig, axes = plt.subplots(1, len(views), figsize=(width, height), dpi=DPI, squeeze=False,
                             gridspec_kw={"width_ratios": [w for w, _ in spans]})
    field, unit = COLORS[color]
    dot = (0.9 * case.particles.dx * panel * 72.0) ** 2  # points^2
    sc = solid = None
    for ax, (i, j, label) in zip(axes[0], views):
        if "boundary" in files:
            pts, bdata = _points(files["boundary"])
            if dim == 3:  # the tank's walls would hide the flow: its outline, and the obstacles' particles
                pts = pts[np.asarray(bdata["body"]) >= 0]
                ax.add_patch(plt.Rectangle((0, 0), size[i], size[j], fill=False, ec="0.4", lw=1))
            ax.scatter(pts[:, i], pts[:, j], s=dot, c="0.65", lw=0, rasterized=True)
        if "fluid" in files:
            pts, data = _points(files["fluid"])
            order = np.argsort(pts[:, 3 - i - j]) if dim == 3 else slice(None)  # nearer particles drawn last
            sc = ax.scatter(pts[order, i], pts[order, j], s=dot, c=_field(data, color)[order], cmap="viridis",
                            vmin=limits[0], vmax=limits[1], lw=0, rasterized=True)
        for name, f in files.items():
            if name.startswith("solid_"):
                solid = _draw_solid(ax, f, i, j, dim) or solid
        ax.set_xlim(-0.05 * size[i], 1.05 * size[i])
        ax.set_ylim(-0.05 * size[j], 1.05 * size[j] if j != dim - 1 else 1.25 * size[j])
        ax.set_aspect("equal")
        ax.set_xlabel(f"{'xyz'[i]} (m)")
        ax.set_ylabel(f"{'xyz'[j]} (m)")
        if label:
            ax.set_title(label, fontsize=9)
    if sc is not None:
        fig.colorbar(sc, ax=axes[0].tolist(), label=f"{field} ({unit})" if unit else field, shrink=0.9, pad=0.02)
    if solid is not None:
        fig.colorbar(solid, ax=axes[0].tolist(), label="solid: von Mises (Pa)", shrink=0.5, location="bottom",
                     pad=0.2 if dim == 2 else 0.25)
    fig.suptitle(f"{run.title}: t = {t:.4g} s")
    fig.savefig(path)
    plt.close(fig)
    return path


def _draw_solid(ax, path: Path, i: int, j: int, dim: int):
    """Draw a solid's mesh coloured by von Mises stress; returns the mappable (None without stresses)."""
    mesh = meshio.read(path)
    vm = mesh.cell_data.get("von_mises")
    cells = mesh.cells[0].data
    if dim == 2 and vm is not None:
        corners = cells[:, :3]
        polys = mesh.points[corners][:, :, [i, j]]
        pc = PolyCollection(polys, array=np.asarray(vm[0]), cmap="magma", edgecolors="none")
        ax.add_collection(pc)
        return pc
    if vm is not None:  # 3-D: the elements' centres, coloured by their stress, the nearest drawn last
        centres = mesh.points[cells].mean(axis=1)
        order = np.argsort(centres[:, 3 - i - j])
        return ax.scatter(centres[order, i], centres[order, j], s=4, c=np.asarray(vm[0])[order], cmap="magma", lw=0)
    ax.scatter(mesh.points[:, i], mesh.points[:, j], s=2, c="tab:red", lw=0)
    return None


def _limits(run: Run, snaps, color: str) -> tuple[float, float]:
    """Colour limits shared by all snapshots: the 1st-99th percentiles of the field over them."""
    vals = []
    for _, files in snaps:
        if "fluid" in files:
            vals.append(_field(_points(files["fluid"])[1], color))
    v = np.concatenate(vals) if vals else np.zeros(1)
    lo, hi = (float(x) for x in np.percentile(v, [1, 99])) if v.size else (0.0, 1.0)
    return (lo, hi) if hi > lo else (lo, lo + 1.0)


def animation(frames: list[Path], folder: Path) -> list[Path]:
    """flow.gif from the snapshot images (and flow.mp4 where ffmpeg is found)."""
    from matplotlib.animation import FFMpegWriter, PillowWriter

    if not frames:
        return []
    images = [plt.imread(f) for f in frames]
    h, w = images[0].shape[:2]
    fig = plt.figure(figsize=(w / DPI, h / DPI), dpi=DPI)
    ax = fig.add_axes([0, 0, 1, 1])
    ax.axis("off")
    im = ax.imshow(images[0])
    out = []
    writers = [("flow.gif", PillowWriter(fps=4))]
    if shutil.which("ffmpeg"):
        writers.append(("flow.mp4", FFMpegWriter(fps=4)))
    for name, writer in writers:
        with writer.saving(fig, str(folder / name), DPI):
            for frame in images:
                im.set_data(frame)
                writer.grab_frame()
        out.append(folder / name)
    plt.close(fig)
    return out


def _table(rows: list[tuple[str, object]]) -> str:
    cells = "\n".join(f"<tr><th>{html.escape(str(k))}</th><td>{html.escape(_fmt(v))}</td></tr>" for k, v in rows)
    return f"<table>\n{cells}\n</table>"


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _flatten(prefix: str, d: dict) -> list[tuple[str, object]]:
    rows = []
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            rows += _flatten(key + ".", v)
        else:
            rows.append((key, v))
    return rows


SUMMARY_KEYS = ("status", "t_end", "steps", "n_fluid", "n_boundary", "removed_particles", "removed_fraction",
                "created_particles", "wall_s", "wall_s_total", "particle_steps_per_s", "threads", "sphfem_version")


def index_html(run: Run, figures: list[Path], snapshots: list[Path], movies: list[Path], folder: Path) -> Path:
    s = run.summary
    summary = _table([(k, s[k]) for k in SUMMARY_KEYS if k in s])
    design = "".join(f"<h3>{html.escape(name)}</h3>\n{_table(_flatten('', d))}\n"
                     for name, d in (s.get("design") or {}).items()) or "<p>No obstacle or solid in this case.</p>"

    def img(p: Path) -> str:
        return f'<figure><img src="{p.name}" alt="{p.stem}"><figcaption>{p.stem}</figcaption></figure>'

    movie = "".join(f'<p><a href="{m.name}">{m.name}</a></p>' + (img(m) if m.suffix == ".gif" else "") for m in movies)
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(run.title)}</title>
<style>
body {{ font-family: sans-serif; max-width: 1250px; margin: 1em auto; padding: 0 1em; }}
table {{ border-collapse: collapse; margin: 0.5em 0; }} th, td {{ border: 1px solid #ccc; padding: 2px 8px;
text-align: left; font-size: 0.9em; }} figure {{ display: inline-block; margin: 0.5em; }}
img {{ max-width: 100%; border: 1px solid #eee; }} figcaption {{ font-size: 0.8em; color: #555; }}
</style></head><body>
<h1>{html.escape(run.title)}</h1>
<p>Run folder: <code>{html.escape(str(run.path))}</code> &middot; <a href="../summary.json">summary.json</a>
&middot; <a href="../probes.csv">probes.csv</a> &middot; <a href="../case.resolved.toml">case.resolved.toml</a></p>
<h2>Summary</h2>
{summary}
<h2>Design numbers</h2>
{design}
<h2>Probes</h2>
{''.join(img(f) for f in figures)}
<h2>The flow</h2>
{''.join(img(f) for f in snapshots)}
{movie}
</body></html>
"""
    path = folder / "index.html"
    path.write_text(page)
    return path


def report(run_dir: str | Path, times: list[float] | None = None, color: str = "pressure", movie: bool = True,
           progress: bool = False) -> Path:
    """Write RUN_DIR/report/ (see the module docstring); returns the index.html path.

    ``times``: snapshot times to draw (the nearest snapshot of each); default four spread over the run.
    """
    run = read_run(run_dir)
    _points.cache_clear()  # a folder rerun since the last report holds new files under the same names
    folder = run.path / "report"
    if folder.exists():  # the folder is the report's own: no picture of an earlier report is left
        shutil.rmtree(folder)
    folder.mkdir()
    figures = probe_figures(run, folder)
    d = design_figure(run, folder)
    if d is not None:
        figures.append(d)
    snaps = run.snapshots
    if times is not None:
        chosen = [run.snapshot_near(t) for t in times]
    elif len(snaps) > 4:
        chosen = [snaps[round(k * (len(snaps) - 1) / 3)] for k in range(4)]
    else:
        chosen = list(snaps)
    every = snaps if movie else []
    limits = _limits(run, chosen or every, color)
    work = [(t, f, folder / f"snapshot_{k}.png") for k, (t, f) in enumerate(chosen)]
    work += [(t, f, folder / f"frame_{k:04d}.png") for k, (t, f) in enumerate(every)]
    if progress:
        from tqdm import tqdm

        work = tqdm(work, desc="rendering", unit="image")
    pictures = [snapshot_figure(run, t, f, color, limits, p) for t, f, p in work]
    shots = pictures[: len(chosen)]
    frames = pictures[len(chosen):]
    movies = animation(frames, folder) if movie else []
    for f in frames:
        f.unlink()
    return index_html(run, figures, shots, movies, folder)
