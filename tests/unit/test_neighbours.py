"""Cell-linked list against scipy's cKDTree, particles on cell edges included."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from sphfem.sph.neighbours import Grid, neighbour_lists


def check_against_kdtree(pos3, dim, radius, grid):
    start, index = neighbour_lists(pos3, radius, grid)
    tree = cKDTree(pos3[:, :dim])
    ref = tree.query_ball_point(pos3[:, :dim], r=radius * (1 - 1e-12))
    total = 0
    for i, nb in enumerate(ref):
        expect = sorted(j for j in nb if j != i)
        got = index[start[i]:start[i + 1]].tolist()
        assert got == expect, f"particle {i}"
        total += len(expect)
    return total


@pytest.mark.parametrize("dim", [2, 3])
def test_random_particles(dim):
    rng = np.random.default_rng(1 + dim)
    n = 3000 if dim == 2 else 4000
    radius = 0.06 if dim == 2 else 0.12
    pos = np.zeros((n, 3))
    pos[:, :dim] = rng.uniform(0.0, 1.0, size=(n, dim))
    grid = Grid.covering(np.zeros(dim), np.ones(dim), radius, dim)
    assert check_against_kdtree(pos, dim, radius, grid) > 10 * n


@pytest.mark.parametrize("dim", [2, 3])
def test_particles_on_cell_edges(dim):
    """A lattice whose spacing divides the cell: many particles lie exactly on cell faces and at the radius."""
    cell = 0.1
    axis = np.arange(0.0, 1.0 + 1e-9, cell / 2)
    mesh = np.meshgrid(*([axis] * dim), indexing="ij")
    pos = np.zeros((mesh[0].size, 3))
    for a in range(dim):
        pos[:, a] = mesh[a].ravel()
    grid = Grid.covering(np.zeros(dim), np.ones(dim), cell, dim)
    # radius just below the cell so that no pair sits at exactly the radius (a tie decided by round-off)
    assert check_against_kdtree(pos, dim, 0.999 * cell, grid) > 0


@pytest.mark.parametrize("dim, periodic", [(2, [True, False]), (3, [True, True, False]), (3, [False, True, False])])
def test_periodic_images_match_kdtree_boxsize(dim, periodic):
    """With periodic axes the cell walk finds the images across the period (cKDTree with boxsize)."""
    rng = np.random.default_rng(7)
    n = 2000
    radius = 0.11
    pos = np.zeros((n, 3))
    pos[:, :dim] = rng.uniform(0.0, 1.0, size=(n, dim))
    grid = Grid.covering(np.zeros(dim), np.ones(dim), radius, dim, periodic)
    start, index = neighbour_lists(pos, radius, grid)
    # cKDTree wraps every axis with a box size; a huge box makes an axis effectively non-periodic
    box = np.where(periodic, 1.0, 1e6)
    tree = cKDTree(pos[:, :dim], boxsize=box)
    ref = tree.query_ball_point(pos[:, :dim], r=radius * (1 - 1e-12))
    for i, nb in enumerate(ref):
        assert index[start[i]:start[i + 1]].tolist() == sorted(j for j in nb if j != i)
