"""Results: what is read from run folders (``read_run``), design numbers, reports. This layer reads run folders
and never reaches into the solver beyond :class:`sphfem.simulation.Simulation`."""

from .run import Run, read_run

__all__ = ["Run", "read_run"]
