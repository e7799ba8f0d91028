"""particles.jitter: the ensemble members' initial disorder is bounded, seeded and reproducible."""

import numpy as np

from sphfem.case import load_case
from sphfem.sph.system import build_particles
from tests.conftest import CASES


def fluid_positions(*overrides):
    state, d = build_particles(load_case(CASES / "dam_break_2d.toml", list(overrides)))
    return state.pos[state.fluid == 1], d.dx


def test_jitter_is_bounded_seeded_and_reproducible():
    base, dx = fluid_positions()
    a, _ = fluid_positions("particles.jitter=0.1", "particles.seed=3")
    b, _ = fluid_positions("particles.jitter=0.1", "particles.seed=3")
    c, _ = fluid_positions("particles.jitter=0.1", "particles.seed=4")
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    shift = np.abs(a - base)[:, :2]
    assert shift.max() <= 0.1 * dx and shift.max() > 0.09 * dx  # uniform in [-0.1, 0.1] dx, and it is used
    assert abs(float(np.mean(a - base))) < 0.01 * dx  # no drift of the block as a whole
