"""Removed fluid: the shipped 2-D cases run to their end (and the dam break on to t = 5 s: the wave strikes the far
wall, plunges and sloshes), with the fraction of fluid particles removed (target <= 0.1 %, none for density in
the water cases). Writes validation/results/removals.json.

    python validation/removals.py [CASE ...]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from common import RESULTS

from sphfem.case import load_case
from sphfem.simulation import Simulation

HERE = Path(__file__).parent
CASES = {  # case file: overrides
    "dam_break_2d": ["time.end=5.0"],
    "dam_break_elastic_plate_2d": [],
    "elastic_gate_2d": [],
    "buchner_dam_break_2d": ["particles.dx=0.012"],  # H/dx = 50 (the shipped H/dx = 100 is in the convergence study)
    "hydrostatic_plate_2d": [],
}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("cases", nargs="*", default=list(CASES))
    args = ap.parse_args()
    path = RESULTS / "removals.json"
    out = json.loads(path.read_text()) if path.exists() else {}
    for name in args.cases:
        case = load_case(HERE.parent / "cases" / f"{name}.toml", ["output.vtk=false", *CASES[name]])
        s = Simulation(case, f"runs/removals_{name}").run(progress=sys.stderr.isatty())
        out[name] = {k: s[k] for k in ("status", "t_end", "n_fluid", "removed_particles", "removed_fraction",
                                       "removed_outside_domain", "removed_bad_density", "wall_s")}
        out[name]["overrides"] = CASES[name]
        path.write_text(json.dumps(out, indent=2) + "\n")
        print(name, json.dumps(out[name]), flush=True)


if __name__ == "__main__":
    main()
