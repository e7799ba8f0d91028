"""Results do not depend on the number of threads: every parallel loop writes only its own rows, and the maxima
are taken per chunk. The suite's workers run one numba thread each (conftest.py), so this test runs 1 and 2
threads in processes of their own and asks for the same particles bit for bit. On one thread the drivers run
their plain twins (sphfem/threaded.py), so the 1-thread run is also the plain loops against the parallel ones."""

import os
import subprocess
import sys

import numpy as np

from ..conftest import CASES

CODE = """
import sys, numpy as np
from sphfem.case import load_case
from sphfem.simulation import Simulation
case = load_case(sys.argv[1], sys.argv[3:])
sim = Simulation(case, None)
for _ in range(15):
    sim.step()
s = sim.fluid.state
o = np.argsort(s.pid)
np.savez(sys.argv[2], pos=s.pos[o], vel=s.vel[o], rho=s.rho[o], p=s.p[o], dt=sim.dt)
"""


def _run(threads: int, out, case, *overrides):
    env = {**os.environ, "NUMBA_NUM_THREADS": str(threads)}
    subprocess.run([sys.executable, "-c", CODE, str(case), str(out), *overrides], check=True, env=env, timeout=900,
                   capture_output=True)
    return np.load(out)


def test_one_and_two_threads_give_the_same_particles(tmp_path):
    # a Bingham slump: the pair pass with its viscous terms, the rheology update, the kicks, the maxima
    case = CASES / "bingham_dam_break_2d.toml"
    one = _run(1, tmp_path / "one.npz", case, "particles.dx=0.02")
    two = _run(2, tmp_path / "two.npz", case, "particles.dx=0.02")
    for key in ("pos", "vel", "rho", "p", "dt"):
        assert np.array_equal(one[key], two[key]), key


def test_one_thread_runs_the_plain_twin():
    import numba as nb

    from sphfem.sph.neighbours import cell_ids

    assert cell_ids.serial is not cell_ids.parallel
    assert cell_ids.serial.py_func.__qualname__ == "cell_ids_serial"  # its own entry in numba's cache
    assert cell_ids.serial.targetoptions.get("parallel") is None and cell_ids.parallel.targetoptions["parallel"]
    assert cell_ids.current() is (cell_ids.serial if nb.get_num_threads() == 1 else cell_ids.parallel)
