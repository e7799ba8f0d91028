"""numba settings made before numba starts: threading layer and cache folder (see README, "Threads").

The user's own NUMBA_THREADING_LAYER / NUMBA_CACHE_DIR settings win.
"""

from __future__ import annotations

import os
from pathlib import Path


def cache_base() -> Path:
    """sphfem's cache folder: ``$XDG_CACHE_HOME/sphfem``, default ``~/.cache/sphfem`` (compiled code, rates)."""
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "sphfem"


def configure_threads(version: str) -> None:
    os.environ.setdefault("NUMBA_THREADING_LAYER", "workqueue")
    # one compiled-code cache per sphfem version: numba's cache index pickles the argument types, and an index
    # written by another version can name a class that no longer exists (an import error at the first call)
    os.environ.setdefault("NUMBA_CACHE_DIR", str(cache_base() / f"numba-{version}"))
