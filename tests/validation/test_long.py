"""Long validation runs (``python -m pytest -m validation``): each runs a script of validation/ and checks its
metrics against the targets of the issues. Not in the default suite (minutes to tens of minutes each).
"""

import json
import subprocess
import sys

import pytest

from tests.conftest import ROOT

pytestmark = pytest.mark.validation


def run_script(*args: str) -> None:
    subprocess.run([sys.executable, *args], cwd=ROOT, check=True, timeout=7200, capture_output=True)


def metrics(name: str) -> dict:
    return json.loads((ROOT / "validation" / "results" / f"{name}.json").read_text())


def test_dam_break_2d():
    run_script("validation/dam_break_2d.py")
    m = metrics("dam_break_2d")
    assert m["rms_rel_martin_moyce_T_le_3"] < 0.10  # the target; measured 0.139 (see README)


def test_spheric_test2():
    run_script("validation/spheric_test2.py")
    m = metrics("spheric_test2")
    assert m["nmae_H2"] < 0.10 and m["nmae_H4"] < 0.10
    assert m["P1_peak_5ms_average_Pa"] == pytest.approx(11.2e3, rel=0.3)  # measured 41.5 kPa at dx = 0.025


def test_turek_hron_csm3():
    run_script("validation/turek_hron_csm3.py")
    m = metrics("turek_hron_csm3")
    assert m["rel_err_mean"] < 0.05 and m["rel_err_amplitude"] < 0.05 and m["rel_err_frequency"] < 0.03


def test_hydrostatic_plate():
    run_script("validation/coupled_2d.py", "hydrostatic_plate")
    assert metrics("hydrostatic_plate")["rel_err"] < 0.03


@pytest.mark.parametrize("name", ["dam_break_elastic_plate", "elastic_gate"])
def test_coupled_runs_complete(name):
    run_script("validation/coupled_2d.py", name)
    assert metrics(name)["status"] == "completed"
