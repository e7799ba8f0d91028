from sphfem.case.reference import render
from tests.conftest import ROOT


def test_case_reference_is_current():
    """docs/case-reference.md is generated from the schema; regenerate with python -m sphfem.case.reference."""
    assert (ROOT / "docs" / "case-reference.md").read_text() == render()
