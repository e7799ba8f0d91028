"""Particle shifting (Sun et al. 2017) and the free-surface classes of the pair pass."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from sphfem.case.schema import Case
from sphfem.sph.system import FluidSystem
from sphfem.state import INTERIOR, SURFACE


def still_box(dx=0.02, **physics):
    return Case.model_validate({
        "dim": 2, "particles": {"dx": dx}, "tank": {"size": [0.6, 0.5]},
        "fluid": [{"min": [0.0, 0.0], "max": [0.6, 0.3]}], "physics": physics, "time": {"end": 0.1}})


def spacing_spread(pos: np.ndarray, fluid: np.ndarray, keep: np.ndarray) -> float:
    """Relative spread (std / mean) of the distance from each interior fluid particle to its nearest neighbour."""
    pts = pos[fluid == 1, :2]
    d, _ = cKDTree(pts).query(pts[keep[fluid == 1]], k=2)
    return float(d[:, 1].std() / d[:, 1].mean())


def test_free_surface_classes_of_a_still_box():
    sysm = FluidSystem(still_box(shifting=True))
    s = sysm.state
    fl = s.fluid == 1
    y = s.pos[fl, 1]
    surf = s.surf[fl]
    dx = 0.02
    # the top row is free surface, everything deeper than 2h = 4 dx inside (walls count as neighbours)
    assert np.all(surf[y > 0.3 - dx] == SURFACE)
    assert np.all(surf[y < 0.3 - 4 * dx] == INTERIOR)


def test_shifting_makes_a_disordered_lattice_regular():
    """Shifts along -g_i (without the flow) spread a randomly perturbed lattice out again: the spread of the
    nearest-neighbour distance falls by more than half."""
    sysm = FluidSystem(still_box(shifting=True))
    s = sysm.state
    rng = np.random.default_rng(1)
    fl = s.fluid == 1
    h = sysm.derived.h
    inner = fl & (s.pos[:, 1] < 0.2) & (s.pos[:, 0] > 0.1) & (s.pos[:, 0] < 0.5)
    s.pos[inner, :2] += rng.uniform(-0.2, 0.2, (int(inner.sum()), 2)) * 0.02
    ids = s.pid[inner].copy()
    before = spacing_spread(s.pos, s.fluid, np.isin(s.pid, ids))
    for _ in range(40):
        sysm._sort()
        sysm._rates()
        s = sysm.state
        # dr = -A h (U dt) g with A = 4 and U dt = h / 40 (a step at Mach 0.1 and CFL 0.25)
        s.pos[s.fluid == 1] += -4.0 * h * (h / 40) * s.shift[s.fluid == 1]
    after = spacing_spread(s.pos, s.fluid, np.isin(s.pid, ids))
    assert after < 0.5 * before, (before, after)


@pytest.mark.parametrize("shifting", [True, False])
def test_classes_do_not_depend_on_shifting(shifting):
    s = FluidSystem(still_box(shifting=shifting)).state
    fl = s.fluid == 1
    assert np.sum(s.surf[fl] == SURFACE) == 30  # one row of 0.6 / 0.02 particles
