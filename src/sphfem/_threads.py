"""Threading layer choice for numba's parallel loops (see README, "Threads").

Set before numba starts its thread pool. The user's own NUMBA_THREADING_LAYER / OMP_* settings win.
"""

from __future__ import annotations

import os


def configure_threads() -> None:
    os.environ.setdefault("NUMBA_THREADING_LAYER", "workqueue")
