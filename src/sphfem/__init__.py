"""sphfem: SPH fluid flows (water, viscous fluid, debris flow) striking obstacles, after Ren & Shu (2020)."""

__version__ = "0.1.0"

from ._threads import configure_threads  # noqa: E402

configure_threads(__version__)
