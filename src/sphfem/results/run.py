"""``read_run(DIR)``: a run folder as Python objects, for notebooks and the report.

    run = sphfem.read_run("runs/my_case")
    run.probes["F_block_x"], run.probes["t"]     # numpy structured array, one field per probes.csv column
    run.summary["design"]["block"]["force_peak"] # summary.json as a dict
    run.snapshots                                # [(t, {"fluid": path, "boundary": path, "solid_NAME": path})]
    run.case                                     # the resolved case (sphfem.case.schema.Case)
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..case.load import CaseError, load_case
from ..case.schema import Case


@dataclass
class Run:
    """A run folder read back. ``probes`` has one field per probes.csv column (``t`` first)."""

    path: Path
    case: Case
    summary: dict
    probes: np.ndarray
    snapshots: list[tuple[float, dict[str, Path]]] = field(default_factory=list)

    @property
    def title(self) -> str:
        return self.case.title

    def snapshot_near(self, t: float) -> tuple[float, dict[str, Path]]:
        """The snapshot whose time is closest to ``t``."""
        if not self.snapshots:
            raise ValueError(f"{self.path}: no VTK snapshots (output.vtk = false?)")
        return min(self.snapshots, key=lambda s: abs(s[0] - t))


def read_probes(path: Path) -> np.ndarray:
    """probes.csv as a structured array (one row still gives a 1-element array)."""
    data = np.genfromtxt(path, delimiter=",", names=True, deletechars="")
    return np.atleast_1d(data)


def read_snapshots(pvd: Path) -> list[tuple[float, dict[str, Path]]]:
    """The .pvd's entries grouped by time: [(t, {part name: file})]; part names from the file names."""
    if not pvd.exists():
        return []
    by_time: dict[float, dict[str, Path]] = {}
    for d in ET.parse(pvd).getroot().iter("DataSet"):
        f = d.get("file")
        name = f.rsplit("_", 1)[0]
        by_time.setdefault(float(d.get("timestep")), {})[name] = pvd.parent / f
    return sorted(by_time.items())


def read_run(path: str | Path) -> Run:
    """Read a run folder written by ``sphfem run`` (or :meth:`Simulation.run`)."""
    path = Path(path)
    missing = [f for f in ("case.resolved.toml", "probes.csv") if not (path / f).exists()]
    if missing:
        raise CaseError(f"{path}: not a run folder (no {', '.join(missing)})")
    case = load_case(path / "case.resolved.toml")
    summary = json.loads((path / "summary.json").read_text()) if (path / "summary.json").exists() else {}
    return Run(path, case, summary, read_probes(path / "probes.csv"), read_snapshots(path / "vtk" / "sphfem.pvd"))
