"""`sphfem sweep` on a Dask LocalCluster: 4 variants, design numbers in sweep.csv, plots; a sweep killed halfway
and rerun finishes only the rest; an ensemble gives min / median / max."""

import csv
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from tests.conftest import CASES

pytest.importorskip("dask.distributed")

CASE = str(CASES / "dam_break_elastic_plate_2d.toml")
BASE = ["--set", "particles.dx=0.02", "--set", "output.vtk=false"]


def cmd(*args):
    return [sys.executable, "-m", "sphfem.cli", "sweep", CASE, *BASE, *args]


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_sweep_of_four_variants(tmp_path):
    out = tmp_path / "sweep"
    res = subprocess.run(cmd("--vary", "solid.0.E=1e6,4e6", "--vary", "physics.alpha=0.01,0.05", "--set",
                             "time.end=0.05", "--out", str(out), "--workers", "2"),
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    table = rows(out / "sweep.csv")
    assert len(table) == 4 and all(r["status"] == "completed" for r in table)
    assert {(r["solid.0.E"], r["physics.alpha"]) for r in table} == {(e, a) for e in ("1000000.0", "4000000.0")
                                                                     for a in ("0.01", "0.05")}
    assert all(float(r["plate.force_peak"]) >= 0 for r in table)
    for r in table:  # each variant is a normal run folder with its own case
        case = (out / r["run"] / "case.resolved.toml").read_text()
        assert f"E = {float(r['solid.0.E'])}" in case
    assert list(out.glob("sweep_plate.force_peak_vs_solid.0.E.png"))
    # --zip pairs the lists; lists of different lengths are refused in one line
    res = subprocess.run(cmd("--vary", "solid.0.E=1e6,4e6", "--vary", "physics.alpha=0.01", "--zip", "--out",
                             str(tmp_path / "zip")), capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "different lengths" in res.stderr


def test_sweep_killed_halfway_finishes_only_the_rest(tmp_path):
    out = tmp_path / "sweep"
    args = cmd("--vary", "physics.alpha=0.01,0.02,0.03,0.04", "--set", "time.end=0.15", "--out", str(out),
               "--workers", "1")
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)

    def completed():
        done = []
        for p in out.glob("v*/summary.json"):
            try:
                if json.loads(p.read_text())["status"] == "completed":
                    done.append(p.parent.name)
            except (OSError, ValueError):
                pass
        return done

    deadline = time.time() + 300
    while time.time() < deadline and len(completed()) < 2 and proc.poll() is None:
        time.sleep(0.1)
    os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its Dask workers
    proc.communicate(timeout=60)
    first = sorted(completed())
    assert 2 <= len(first) < 4, first
    stamps = {name: (out / name / "summary.json").stat().st_mtime_ns for name in first}
    res = subprocess.run(args, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    assert res.stderr.count(": skipped, completed") == len(first)
    assert all((out / name / "summary.json").stat().st_mtime_ns == stamps[name] for name in first)
    assert len(rows(out / "sweep.csv")) == 4 and sorted(completed()) == ["v000", "v001", "v002", "v003"]


def test_ensemble_spread(tmp_path):
    out = tmp_path / "sweep"
    res = subprocess.run(cmd("--vary", "solid.0.E=1e6", "--ensemble", "3", "--set", "time.end=0.4", "--out",
                             str(out), "--workers", "2"), capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    table = rows(out / "sweep.csv")
    assert [r["member"] for r in table] == ["0", "1", "2"]
    seeds = {(out / r["run"] / "case.resolved.toml").read_text().count("seed = ") for r in table}
    assert seeds == {1}
    spread = rows(out / "sweep_ensemble.csv")
    assert len(spread) == 1 and spread[0]["members"] == "3"
    lo, mid, hi = (float(spread[0][f"plate.force_peak.{k}"]) for k in ("min", "median", "max"))
    assert lo <= mid <= hi and hi > lo  # jittered members differ
