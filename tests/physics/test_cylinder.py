"""Cylinder obstacles (a circle in 2-D, a vertical pier in 3-D): Archimedes on a submerged pipe, and the particles."""

import numpy as np
import pytest

from sphfem.case import load_case
from sphfem.geometry.shapes import cylinder_depth
from sphfem.sph.system import build_particles
from tests.conftest import CASES

R, CENTRE = 0.1, np.array([0.5, 0.2])


@pytest.mark.parametrize("walls", ["dynamic", "mdbc"])
def test_submerged_cylinder_buoyancy(run_case, walls):
    """Held under still water: the fluid force is rho g pi R^2 up (within 4 % at R/dx = 5; measured +2.5 %, +0.8 %
    at R/dx = 10; with mdbc, the ghosts mirrored through the circle, +2.2 %) and nothing sideways; no fluid gets
    inside."""
    summary, probes, sim = run_case("submerged_cylinder_2d.toml", "particles.dx=0.02", "time.end=1.5", "output.vtk=false",
                                    f'physics.wall_pressure="{walls}"')
    assert summary["status"] == "completed" and summary["removed_particles"] == 0
    late = probes["t"] >= 0.75
    buoyancy = 1000.0 * 9.81 * np.pi * R**2
    assert probes["F_y"][late].mean() == pytest.approx(buoyancy, rel=0.04)
    assert np.abs(probes["F_x"]).max() < 1e-6 * buoyancy  # the lattice is symmetric about the pipe
    s = sim.state
    fl = s.fluid == 1
    assert np.linalg.norm(s.pos[fl, :2] - CENTRE, axis=1).min() > R


def test_pier_particles_3d():
    """A vertical cylinder standing in a fluid block: its boundary particles fill the cylinder to its layers, and
    no fluid particle is inside it or within dx/2 of its surface."""
    text = (CASES / "hydrostatic_3d.toml").read_text()
    case = load_case(text + '\n[[obstacle]]\nname = "pier"\nshape = "cylinder"\nmin = [0.15, 0.15, 0.0]\n'
                     'max = [0.25, 0.25, 0.3]\n')
    state, d = build_particles(case)
    lo, hi = np.array([0.15, 0.15, 0.0]), np.array([0.25, 0.25, 0.3])
    pier = (state.fluid == 0) & (state.body == 0)
    depth = cylinder_depth(state.pos[pier], lo, hi)
    assert pier.sum() > 0 and depth.min() >= 0 and depth.max() < case.particles.boundary_layers * d.dx
    fl = state.fluid == 1
    assert cylinder_depth(state.pos[fl], lo, hi).max() <= -0.5 * d.dx + 1e-12
    # about the particles of a cylinder shell: (pi R^2 - pi (R - 3 dx)^2) H + 2 caps... here the floor cap only
    r, layers = 0.05, case.particles.boundary_layers
    shell = np.pi * (r**2 - max(r - layers * d.dx, 0.0) ** 2) * 0.3 + np.pi * max(r - layers * d.dx, 0) ** 2 * 2 * layers * d.dx
    assert pier.sum() == pytest.approx(shell / d.dx**3, rel=0.25)
