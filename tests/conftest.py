import io
import os
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import numpy as np
import pytest

# the GPU backend's tests run its kernels on numba's CUDA simulator (set before numba.cuda is first imported);
# the tests marked gpu run the real device in a subprocess of their own
os.environ.setdefault("NUMBA_ENABLE_CUDASIM", "1")
# with pytest-xdist each worker is one process: one numba thread each keeps the cores from being oversubscribed
if os.environ.get("PYTEST_XDIST_WORKER"):
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "cases"
REFERENCE = ROOT / "src" / "sphfem" / "reference"


def read_probes(path: Path) -> dict[str, np.ndarray]:
    data = np.genfromtxt(path, delimiter=",", names=True)
    return {name: np.atleast_1d(data[name]) for name in data.dtype.names}


def cli_in_process(*args: str) -> tuple[int, str]:
    """``sphfem ARGS`` called in this process (no interpreter start-up): the exit status and what went to stderr."""
    from sphfem.cli import main

    err, out = io.StringIO(), io.StringIO()
    with redirect_stderr(err), redirect_stdout(out):
        rc = main(list(args))
    return rc, err.getvalue()


@pytest.fixture
def run_case(tmp_path):
    """Run a shipped case (with overrides) into a temporary folder; return (summary, probes, simulation)."""
    from sphfem.case import load_case
    from sphfem.simulation import Simulation

    def _run(name: str, *overrides: str):
        case = load_case(CASES / name, list(overrides))
        sim = Simulation(case, tmp_path / name.removesuffix(".toml"))
        summary = sim.run()
        return summary, read_probes(sim.out_dir / "probes.csv"), sim

    return _run
