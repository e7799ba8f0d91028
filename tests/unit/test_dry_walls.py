"""Dry boundary particles skip the pair walk (PairParams.skip_dry): the same numbers, bit for bit."""

from dataclasses import fields

import numpy as np
import pytest

from sphfem.case import load_case
from sphfem.simulation import Simulation
from tests.conftest import CASES


# (case, overrides, fraction of the boundary particles dry after 30 steps at least): a channel's walls are all
# wet, but its periodic axis checks the cell walk's wrap
@pytest.mark.parametrize("name, overrides, dry_fraction", [("dam_break_2d.toml", [], 0.2),
                                                           ("spheric_test2.toml", ["particles.dx=0.06"], 0.2),
                                                           ("couette_2d.toml", ["particles.dx=5e-5"], 0.0)])
def test_skipping_dry_walls_changes_nothing(name, overrides, dry_fraction):
    sims = []
    for skip in (True, False):
        sim = Simulation(load_case(CASES / name, ["output.vtk=false", *overrides]))
        sim.fluid.params = sim.fluid.params._replace(skip_dry=skip)
        for _ in range(30):
            sim.step()
        sims.append(sim)
    a, b = (s.state for s in sims)
    for f in fields(a):
        assert np.array_equal(getattr(a, f.name), getattr(b, f.name)), f.name
    dry = (a.fluid == 0) & ~np.any(a.acc != 0, axis=1)
    assert dry.sum() >= dry_fraction * np.sum(a.fluid == 0)  # dry walls: the skip has work to save
