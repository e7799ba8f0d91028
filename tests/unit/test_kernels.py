"""Kernel properties on a lattice: partition of unity, zero first moment, gradient moment I."""

import itertools

import numpy as np
import pytest

from sphfem.sph.kernels import KERNELS, kernel_f, kernel_lap_visc, kernel_w, kernel_w_spiky


def lattice_offsets(dim: int, h_over_dx: float, shift: float) -> np.ndarray:
    n = int(np.ceil(2 * h_over_dx)) + 2
    axis = np.arange(-n, n + 1, dtype=float)
    pts = np.array(list(itertools.product(axis, repeat=dim)))
    return pts + shift  # unit spacing; the evaluation point sits at -shift relative to the lattice


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("name", list(KERNELS))
@pytest.mark.parametrize("shift", [0.0, 0.37])
def test_partition_of_unity_and_moments(name, dim, shift):
    kid = KERNELS[name]
    h = 2.5  # in units of dx (h/dx = 2.5): the lattice sums converge to 1e-3 here for every kernel
    x = lattice_offsets(dim, h, shift)
    r = np.linalg.norm(x, axis=1)
    w = np.array([kernel_w(kid, ri, h, dim) for ri in r])
    assert w.sum() == pytest.approx(1.0, abs=1e-3)
    first = (w[:, None] * x).sum(axis=0)
    np.testing.assert_allclose(first, 0.0, atol=1e-3)
    # sum_j V_j (x_j - x_i) (x) grad_i W_ij = I (the gradient of x), with grad_i W_ij = F (x_i - x_j) = -F x
    f = np.array([kernel_f(kid, ri, h, dim) if ri > 0 else 0.0 for ri in r])
    m = np.einsum("ja,jb->ab", x, -f[:, None] * x)
    np.testing.assert_allclose(m, np.eye(dim), atol=1e-2)  # gradients converge slower (spiky: 8e-3)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("name", list(KERNELS))
def test_gradient_is_derivative_of_kernel(name, dim):
    """F = (dW/dr)/r matches a finite difference of W (for muller: of the spiky kernel)."""
    kid = KERNELS[name]
    h = 0.7
    for r in np.linspace(0.05, 1.95, 17) * h:
        eps = 1e-6 * h
        if name == "muller":
            dw = (kernel_w_spiky(r + eps, h, dim) - kernel_w_spiky(r - eps, h, dim)) / (2 * eps)
        else:
            dw = (kernel_w(kid, r + eps, h, dim) - kernel_w(kid, r - eps, h, dim)) / (2 * eps)
        assert kernel_f(kid, r, h, dim) * r == pytest.approx(dw, rel=1e-5, abs=1e-9 / h ** (dim + 1))


@pytest.mark.parametrize("dim", [2, 3])
def test_muller_kernels_normalised(dim):
    """Spiky kernel integrates to 1; viscosity Laplacian has the paper's 45/(pi H^6) (3-D) factor."""
    h = 1.0
    rs = np.linspace(0, 2 * h, 200001)
    shell = 2 * np.pi * rs if dim == 2 else 4 * np.pi * rs**2
    spiky = np.array([kernel_w_spiky(r, h, dim) for r in rs])
    assert np.trapezoid(spiky * shell, rs) == pytest.approx(1.0, rel=1e-6)
    hh = 2 * h
    expect = 45 / (np.pi * hh**6) * hh if dim == 3 else 40 / (np.pi * hh**5) * hh
    assert kernel_lap_visc(0.0, h, dim) == pytest.approx(expect, rel=1e-12)
    assert kernel_w(KERNELS["muller"], 2.0 * h, h, dim) == 0.0
