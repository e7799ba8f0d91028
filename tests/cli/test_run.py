"""`sphfem run`: the demo, every shipped case for a few steps, the run folder, Ctrl-C and unstable runs."""

import json
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest

from sphfem.case import load_case
from sphfem.simulation import Simulation
from tests.conftest import CASES, cli_in_process, read_probes


def sphfem(*args, **kw):
    return subprocess.run([sys.executable, "-m", "sphfem.cli", *args], capture_output=True, text=True, timeout=600, **kw)


def check_run_folder(out):
    assert not list(out.rglob("*.part*")), "temporary files left behind"
    summary = json.loads((out / "summary.json").read_text())
    for key in ("n_fluid", "n_boundary", "steps", "t_end", "wall_s", "compile_s", "particle_steps_per_s",
                "removed_particles", "sphfem_version"):
        assert key in summary
    probes = read_probes(out / "probes.csv")
    assert probes["t"][0] == 0.0 and np.all(np.diff(probes["t"]) > 0)
    pvd = ET.parse(out / "vtk" / "sphfem.pvd").getroot()
    files = [d.get("file") for d in pvd.iter("DataSet")]
    assert files and all((out / "vtk" / f).exists() for f in files)
    expect = {"fluid": {"velocity", "density", "pressure"}, "boundary": {"pressure", "fluid_force"},
              "solid": {"displacement", "velocity"}, "body": {"velocity", "orientation", "angular_velocity"}}
    for f in files[-3:]:
        mesh = meshio.read(out / "vtk" / f)
        assert expect[f.split("_")[0]] <= set(mesh.point_data)
    # the resolved case is a valid case with every default filled in
    resolved = load_case(out / "case.resolved.toml")
    if resolved.fluid:
        assert resolved.physics.c0 is not None and resolved.particles.h_over_dx is not None
    return summary, probes


def test_demo(tmp_path):
    out = tmp_path / "demo"
    res = sphfem("run", "--out", str(out), "--set", "time.end=0.01", "--set", "output.interval=0.005", "--quiet")
    assert res.returncode == 0, res.stderr
    summary, probes = check_run_folder(out)
    assert summary["status"] == "completed" and summary["t_end"] == pytest.approx(0.01)
    assert {"front", "F_block_x", "F_block_y", "p_block", "H_column", "energy"} <= set(probes)
    assert probes["H_column"][0] == pytest.approx(0.3, abs=0.01)


def test_a_cold_start_says_it_compiles(tmp_path, monkeypatch):
    """A run that will compile the pair pass says so before the seconds it takes; one that finds it cached (this
    test's second run) says nothing of it."""
    from sphfem.sph import terms

    args = ("run", "--out", str(tmp_path / "cold"), "--set", "time.max_steps=2", "--quiet")
    monkeypatch.setattr(terms, "pair_pass_compiled", lambda precision="float64": False)
    rc, err = cli_in_process(*args)
    assert rc == 0 and "sphfem: compiling the kernels for this machine" in err, err
    monkeypatch.undo()
    assert terms.pair_pass_compiled()  # the run above compiled it or found it cached
    rc, err = cli_in_process(*args, "--overwrite")
    assert rc == 0 and "compiling" not in err, err


SHIPPED = sorted(p.name for p in CASES.glob("*.toml"))


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_case_runs_a_few_steps(tmp_path, name):
    case = load_case(CASES / name)
    coarse = ["time.max_steps=3", "output.interval=0"]
    periodic = case.tank is not None and any(case.tank.periodic or [])  # a period is a whole number of dx: kept
    if case.dim == 3 and not periodic:  # 0.05 m, or finer where a body would hold no particle at that spacing
        extents = [min(np.subtract(b.max, b.min)) for b in case.body if b.min is not None and b.max is not None]
        coarse.append(f"particles.dx={min([0.05] + [0.5 * e for e in extents])}")
    case = load_case(CASES / name, coarse)
    sim = Simulation(case, tmp_path / "run", CASES)
    summary = sim.run()
    assert summary["status"] == "completed" and summary["steps"] == (3 if sim.dynamic else 0)
    check_run_folder(tmp_path / "run")


def test_unstable_run_stops_with_diagnosis_and_keeps_output(tmp_path):
    out = tmp_path / "unstable"
    res = sphfem("run", str(CASES / "dam_break_2d.toml"), "--out", str(out), "--quiet",
                 "--set", "time.dt_collapse=0.9", "--set", "output.interval=0.002")
    assert res.returncode == 3, res.stderr
    assert "time step collapsed" in res.stderr
    summary, _ = check_run_folder(out)
    assert summary["status"].startswith("unstable: time step collapsed")


def test_nan_is_caught(tmp_path):
    case = load_case(CASES / "dam_break_2d.toml", ["output.interval=0.001"])
    sim = Simulation(case, tmp_path / "nan")

    def poison(s):
        if s.steps == 20:
            s.state.acc[np.argmax(s.state.fluid), 0] = np.nan

    sim.hooks.append(poison)
    summary = sim.run()
    assert summary["status"].startswith("unstable") and "non-finite" in summary["status"]
    assert summary["steps"] == 20  # the step that met the NaN is not counted
    check_run_folder(tmp_path / "nan")


@pytest.mark.parametrize("velocity, removed", [([-1e4, 0.0, 0.0], 1), ([0.0, 1e4, 0.0], 0)])
def test_particle_leaving_the_domain_is_removed_and_counted(velocity, removed):
    """Through the wall (x < 0) a particle leaves the domain and is removed and counted; above the open top it is
    in flight and falls back, so it stays."""
    case = load_case(CASES / "dam_break_2d.toml", ["time.max_steps=10", "output.vtk=false"])
    sim = Simulation(case)

    def fling(s):
        if s.steps == 3:
            i = int(np.argmax(s.state.fluid))
            s.state.vel[i] = velocity

    sim.hooks.append(fling)
    summary = sim.run()
    assert summary["status"] == "completed"
    assert summary["removed_particles"] == removed and summary["n_fluid"] == sim.fluid.n_fluid0 - removed
    assert summary["removed_outside_domain"] == removed


def test_ctrl_c_stops_cleanly(tmp_path):
    out = tmp_path / "interrupted"
    proc = subprocess.Popen([sys.executable, "-m", "sphfem.cli", "run", str(CASES / "dam_break_2d.toml"), "--out",
                             str(out), "--quiet", "--set", "output.interval=0.002"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 300
    while time.time() < deadline and len(list((out / "vtk").glob("fluid_*.vtu"))) < 3:
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    summary, _ = check_run_folder(out)
    assert summary["status"].startswith("interrupted")


def test_bench_prints_one_json_line():
    res = sphfem("bench", "--particles", "8000", "--steps", "2")
    assert res.returncode == 0, res.stderr
    lines = res.stdout.strip().splitlines()
    assert len(lines) == 1
    out = json.loads(lines[0])
    for key in ("particles", "neighbours_mean", "particle_steps_per_s", "pairs_per_s", "compile_s", "bytes_per_particle"):
        assert out[key] > 0
    assert 4000 < out["particles"] < 16000
    assert 100 < out["neighbours_mean"] < 250  # h = sqrt(3) dx in 3-D: ~170 within 2h in the bulk


def test_check_estimates_from_a_rate_measured_here(tmp_path, monkeypatch, capsys):
    """Before any run the estimate says its rate is assumed; after a run it uses the rate that run measured."""
    from sphfem import rates
    from sphfem.cli import main

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))  # numba's cache folder is set at import: unmoved
    case = str(CASES / "dam_break_elastic_plate_2d.toml")
    assert main(["check", case]) == 0
    assert "assumed" in capsys.readouterr().out
    sim = Simulation(load_case(case, ["time.max_steps=120", "output.vtk=false"]), tmp_path / "run", CASES)
    summary = sim.run()
    measured = rates.load()
    assert measured[rates.sph_key(2, summary["threads"])] == summary["particle_steps_per_s"]
    assert main(["check", case]) == 0
    line = [x for x in capsys.readouterr().out.splitlines() if x.startswith("estimate")][0]
    assert "assumed" not in line and f"{summary['particle_steps_per_s']:.3g} particle-steps/s measured" in line
    assert "FEM element-steps" in line


def test_check_says_what_each_pressure_probe_reads(capsys):
    """A pressure probe on a wall face reads the wall's load unless it says otherwise; `sphfem check` tells which."""
    from sphfem.cli import main

    assert main(["check", str(CASES / "buchner_dam_break_2d.toml")]) == 0
    out = capsys.readouterr().out
    assert "P1: the wall's load on a 0.009 m face, 1000 Hz" in out
    assert "P1_fluid: the fluid's pressure on a 0.009 m face, 1000 Hz" in out
    assert main(["check", str(CASES / "hydrostatic_2d.toml")]) == 0
    assert "p_mid: the fluid's pressure at the point" in capsys.readouterr().out


def test_bench_below_the_smallest_case_is_one_line():
    """A particle count SPHERIC Test 2 cannot be built that small at: one line naming --particles, exit 2."""
    code, err = cli_in_process("bench", "--particles", "2000", "--steps", "1")
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("sphfem: error: --particles 2000:"), err
