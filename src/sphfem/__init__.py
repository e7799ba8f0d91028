"""sphfem: SPH fluid flows (water, viscous fluid, debris flow) striking obstacles, after Ren & Shu (2020)."""

from ._threads import configure_threads

__version__ = "0.1.0"

configure_threads()
