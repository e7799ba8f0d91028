"""``sphfem sweep CASE --vary KEY=V1,V2,... [--vary ...] [--zip] [--ensemble N]``: parameter studies on Dask.

The variants are the cartesian product of the ``--vary`` lists (or, with ``--zip``, their element-wise pairs);
with ``--ensemble N`` each variant is run N times with ``particles.jitter`` and seeds 0..N-1 (the spread of
impact peaks over initial particle disorder). Each run is a normal run folder ``SWEEP/vNNN[_mK]`` run on Dask
distributed: a LocalCluster of one-thread workers by default (numba is held to one thread per worker), or the
scheduler at ``--scheduler ADDRESS``. A variant already completed is skipped and one with a checkpoint resumes,
so rerunning a stopped sweep finishes only the rest. Results: ``sweep.csv`` (a row per run: the varied keys,
status and design numbers), ``sweep_ensemble.csv`` (min / median / max per variant, with ``--ensemble``) and a
plot of each design number against each numeric varied key.
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..case.load import CaseError, load_case
from ..errors import OutputError

DESIGN_KEYS = ("force_peak", "impulse", "force_quasi_static", "runup_max", "overflow_volume",
               "approach.alpha_peak", "approach.alpha_quasi_static", "approach.froude_impact")
ENSEMBLE_JITTER = 0.05  # dx


@dataclass
class Variant:
    index: int
    member: int
    values: dict  # varied key -> value
    overrides: list[str]
    folder: Path


def parse_vary(items: list[str]) -> list[tuple[str, list]]:
    """``KEY=V1,V2,...`` -> (KEY, [V1, V2, ...]) with TOML values (numbers, "strings", [lists], true); bare words
    are strings."""
    out = []
    for item in items:
        if "=" not in item:
            raise CaseError(f"--vary {item!r}: expected KEY=V1,V2,..., e.g. --vary material.0.tau_y=50,100,200")
        key, text = item.split("=", 1)
        try:
            values = tomllib.loads(f"v = [{text}]")["v"]
        except tomllib.TOMLDecodeError:
            values = [v.strip() for v in text.split(",")]
        if not values:
            raise CaseError(f"--vary {item!r}: no values")
        out.append((key.strip(), values))
    return out


def _toml(value) -> str:
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return repr(value)


def variants(vary: list[tuple[str, list]], zip_: bool, ensemble: int, out: Path, base: list[str]) -> list[Variant]:
    keys = [k for k, _ in vary]
    lists = [v for _, v in vary]
    if zip_:
        lengths = {len(v) for v in lists}
        if len(lengths) > 1:
            raise CaseError(f"--zip: the --vary lists have different lengths {[len(v) for v in lists]}")
        combos = list(zip(*lists))
    else:
        combos = list(itertools.product(*lists))
    result = []
    for i, combo in enumerate(combos):
        values = dict(zip(keys, combo))
        overrides = base + [f"{k}={_toml(v)}" for k, v in values.items()]
        for m in range(max(1, ensemble)):
            extra = [f"particles.jitter={ENSEMBLE_JITTER}", f"particles.seed={m}"] if ensemble > 1 else []
            name = f"v{i:03d}" + (f"_m{m:02d}" if ensemble > 1 else "")
            result.append(Variant(i, m, values, overrides + extra, out / name))
    return result


def run_variant(case_path: str, overrides: list[str], folder: str) -> dict:
    """One run, in a Dask worker: skipped when completed, resumed from its checkpoint, else started."""
    import numba

    from ..io.checkpoint import FILE
    from ..simulation import Simulation

    numba.set_num_threads(1)
    folder = Path(folder)
    done = folder / "summary.json"
    if done.exists():
        summary = json.loads(done.read_text())
        if summary.get("status") == "completed":
            return summary | {"sweep": "skipped"}
    try:
        if (folder / FILE).exists():
            sim = Simulation.resume(folder)
            how = "resumed"
        else:
            sim = Simulation(load_case(case_path, overrides), folder, Path(case_path).parent)
            how = "run"
        return sim.run() | {"sweep": how}
    except Exception as exc:  # the sweep goes on; the row says why this run failed
        return {"status": f"failed: {type(exc).__name__}: {exc}", "sweep": "failed"}


def _design_row(summary: dict) -> dict:
    row = {}
    for target, numbers in (summary.get("design") or {}).items():
        for key in DESIGN_KEYS:
            v = numbers
            for part in key.split("."):
                v = v.get(part) if isinstance(v, dict) else None
            if isinstance(v, int | float):
                row[f"{target}.{key}"] = v
    return row


def _client(scheduler: str | None, workers: int | None):
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise CaseError("sphfem sweep needs Dask: pip install 'sphfem[sweep]' (dask[distributed])") from None
    if scheduler:
        return Client(scheduler), None
    import os

    n = workers or max(1, (os.cpu_count() or 1))
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
    return Client(cluster), cluster


def sweep(case_path: str, vary_items: list[str], zip_: bool = False, ensemble: int = 1, out: Path | None = None,
          scheduler: str | None = None, workers: int | None = None, base: list[str] | None = None,
          echo=print) -> Path:
    """Run the sweep (module docstring); returns sweep.csv's path."""
    vary = parse_vary(vary_items)
    out = Path(out) if out is not None else Path("runs") / f"{Path(case_path).stem}-sweep"
    runs = variants(vary, zip_, ensemble, out, list(base or []))
    for v in runs:  # every variant is a valid case before anything runs
        try:
            load_case(case_path, v.overrides)
        except CaseError as exc:
            raise CaseError(f"variant {v.folder.name} ({', '.join(v.overrides)}): {exc}") from None
    definition = {"case": str(Path(case_path).resolve()), "vary": vary, "zip": zip_, "ensemble": ensemble,
                  "set": list(base or [])}
    try:
        out.mkdir(parents=True, exist_ok=True)
        spec = out / "sweep.json"
        if spec.exists() and json.loads(spec.read_text()) != json.loads(json.dumps(definition)):
            raise OutputError(f"{out}: holds another sweep (sweep.json differs); use another --out")
        spec.write_text(json.dumps(definition, indent=2) + "\n")
    except OSError as exc:
        raise OutputError(f"cannot write the sweep folder {out}: {exc.strerror or exc}") from None
    client, cluster = _client(scheduler, workers)
    try:
        from dask.distributed import as_completed

        futures = {client.submit(run_variant, case_path, v.overrides, str(v.folder), pure=False): v for v in runs}
        results = {}
        for k, fut in enumerate(as_completed(futures), 1):
            v = futures[fut]
            results[v.folder.name] = fut.result()
            echo(f"[{k}/{len(runs)}] {v.folder.name} {v.values} member {v.member}: "
                 f"{results[v.folder.name]['sweep']}, {results[v.folder.name]['status']}")
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return write_results(out, runs, results, [k for k, _ in vary], ensemble)


def write_results(out: Path, runs: list[Variant], results: dict, keys: list[str], ensemble: int) -> Path:
    rows = []
    for v in runs:
        s = results[v.folder.name]
        rows.append({"run": v.folder.name, "variant": v.index, "member": v.member, **v.values,
                     "status": s["status"], "t_end": s.get("t_end"), **_design_row(s)})
    columns = list(dict.fromkeys(c for r in rows for c in r))
    path = out / "sweep.csv"
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns)
        w.writeheader()
        w.writerows(rows)
    numbers = [c for c in columns if "." in c and c not in keys]
    if ensemble > 1:
        spread = []
        for i in sorted({r["variant"] for r in rows}):
            members = [r for r in rows if r["variant"] == i]
            row = {"variant": i, **{k: members[0][k] for k in keys}, "members": len(members)}
            for c in numbers:
                vals = [r[c] for r in members if isinstance(r.get(c), int | float)]
                if vals:
                    row.update({f"{c}.min": min(vals), f"{c}.median": float(np.median(vals)), f"{c}.max": max(vals)})
            spread.append(row)
        with open(out / "sweep_ensemble.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(dict.fromkeys(c for r in spread for c in r)))
            w.writeheader()
            w.writerows(spread)
    _plots(out, rows, keys, numbers)
    return path


def _plots(out: Path, rows: list[dict], keys: list[str], numbers: list[str]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for key in keys:
        xs = [r[key] for r in rows]
        if not all(isinstance(x, int | float) and not isinstance(x, bool) for x in xs):
            continue
        for c in numbers:
            pts = [(r[key], r[c]) for r in rows if isinstance(r.get(c), int | float) and math.isfinite(r[c])]
            if not pts:
                continue
            x, y = np.array(pts).T
            fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=100)
            ax.plot(x, y, "o", alpha=0.7)
            ux = np.unique(x)
            ax.plot(ux, [np.median(y[x == u]) for u in ux], "-", lw=1.2, label="median")
            ax.set_xlabel(key)
            ax.set_ylabel(c)
            ax.grid(alpha=0.3)
            fig.tight_layout()
            fig.savefig(out / f"sweep_{_safe(c)}_vs_{_safe(key)}.png")
            plt.close(fig)


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name)
