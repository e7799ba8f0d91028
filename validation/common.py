"""What every validation script shares: where results go and how they are written."""

from __future__ import annotations

import json
from pathlib import Path

RESULTS = Path(__file__).parent / "results"


def save(name: str, fig, metrics: dict, dpi: int = 120) -> None:
    """validation/results/NAME.png and NAME.json; the metrics are printed too."""
    RESULTS.mkdir(exist_ok=True)
    fig.savefig(RESULTS / f"{name}.png", dpi=dpi)
    (RESULTS / f"{name}.json").write_text(json.dumps(metrics, indent=2) + "\n")
    print(json.dumps(metrics, indent=2))


REUSE = False  # validation/convergence.py --reuse: take a finished run folder as it is instead of running again


CASES = Path(__file__).parents[1] / "cases"


def load(name: str, overrides):
    """cases/NAME.toml with ``overrides``."""
    from sphfem.case import load_case

    return load_case(CASES / f"{name}.toml", list(overrides))


def probes(out: str):
    """A run folder's probes.csv (as far as the run got: rows are written at outputs and checkpoints)."""
    import numpy as np

    return np.genfromtxt(Path(out) / "probes.csv", delimiter=",", names=True)


def run_case(name: str, overrides, out: str):
    """Run cases/NAME.toml with ``overrides`` into ``out`` (a progress bar on a terminal); return (summary, probes).
    With REUSE, a folder whose run completed to the case's end time is read instead (its case is not compared:
    the caller vouches for it)."""
    import sys

    from sphfem.simulation import Simulation

    case = load(name, overrides)
    done = Path(out) / "summary.json"
    summary = json.loads(done.read_text()) if REUSE and done.exists() else None
    if summary is None or summary.get("status") != "completed" or summary.get("t_end", 0.0) < case.time.end * (1 - 1e-9):
        summary = Simulation(case, out, CASES).run(progress=sys.stderr.isatty())  # the case's files beside it
    return case, summary, probes(out)


def save_run(name: str, plot, metrics: dict, figsize=(6.4, 4.4), dpi: int = 130) -> None:
    """One run's figure (``plot(ax, [metrics])``) and metrics (keys starting with '_' are traces, not saved)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
    plot(ax, [metrics])
    save(name, fig, {k: v for k, v in metrics.items() if not k.startswith("_")}, dpi=dpi)


def every(interval: float, first: float, record):
    """A Simulation hook calling ``record(t, state, fluid_mask)`` at the first step at or past ``first``, then
    every ``interval`` of simulated time (the fluid's particle state, the mask of its fluid particles)."""
    due = [first]

    def hook(s):
        if s.t < due[0] - 1e-9:
            return
        due[0] += interval
        st = s.fluid.state
        record(s.t, st, st.fluid == 1)

    return hook

