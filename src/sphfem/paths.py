"""Where the package's own data lives: the shipped cases and the reference data (experiments, with sources;
``reference/README.md``). Both are package data, installed with sphfem."""

from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
CASES = PACKAGE / "cases"
REFERENCE = PACKAGE / "reference"
