"""Rates measured on this machine, for ``sphfem check``'s run-time estimate.

Every run of 100 steps or more (and ``sphfem bench``) records its particle-steps per second (by dimension and
thread count) and, with FEM bodies, its element-steps per second, in ``rates.json`` in sphfem's cache folder
(``$XDG_CACHE_HOME/sphfem``, default ``~/.cache/sphfem``). ``check`` uses the newest; with none it assumes
:data:`ASSUMED_RATE` and says so.
"""

from __future__ import annotations

import json
from pathlib import Path

from ._threads import cache_base
from .io.atomic import write_json

ASSUMED_RATE = 1.0e6  # particle-steps/s on 2 cores (docs/performance.md)
ASSUMED_FEM_RATE = 5.0e6  # element-steps/s (benchmarks/fem_forces.py: 1.8-9.7e6 by element)


def _path() -> Path:
    return cache_base() / "rates.json"


def load() -> dict:
    try:
        return json.loads(_path().read_text())
    except (OSError, ValueError):
        return {}


def record(key: str, rate: float) -> None:
    """Remember ``rate`` under ``key`` (best effort: a read-only cache folder is no error)."""
    if not rate > 0:
        return
    data = load()
    data[key] = rate
    try:
        _path().parent.mkdir(parents=True, exist_ok=True)
        write_json(_path(), data)
    except OSError:
        pass


def sph_key(dim: int, threads: int) -> str:
    return f"sph_{dim}d_{threads}threads"


def fem_key(threads: int) -> str:
    return f"fem_{threads}threads"
