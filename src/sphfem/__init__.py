"""sphfem: SPH fluid flows (water, viscous fluid, debris flow) striking obstacles, after Ren & Shu (2020)."""

__version__ = "0.1.0"

from ._threads import configure_threads  # noqa: E402

configure_threads(__version__)


def read_run(path):
    """A run folder as Python objects (probes, summary, snapshots, case): :func:`sphfem.results.read_run`."""
    from .results import read_run as _read_run

    return _read_run(path)
