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
