"""Generalised Newtonian rheology: effective viscosity mu(gamma_dot) of each law, as small numba functions.

Laws (case-file names), gamma_dot the shear rate (1/s), every result capped at ``mu_max``:

newtonian
    mu = mu0.
power_law
    mu = K gamma_dot^(n - 1) (Ostwald-de Waele).
bingham
    Bingham plastic regularised after Papanastasiou (1987): mu = mu_p + tau_y (1 - exp(-m gamma_dot)) / gamma_dot.
herschel_bulkley
    Herschel-Bulkley-Papanastasiou (Mitsoulis 2007): mu = K gamma_dot^(n - 1) + tau_y (1 - exp(-m gamma_dot)) / gamma_dot.

The regularised yield term tends to tau_y m as gamma_dot -> 0 and is evaluated there by its series, so a fluid
at rest gets the finite viscosity tau_y m (+ mu_p), not a division by zero.

Each step the pair pass measures every fluid particle's shear rate sqrt(2 D:D) (:mod:`sphfem.sph.terms`) and
:func:`update_viscosity` sets its viscosity for the next step from the law of its phase (``physics.rheology`` or its ``[[material]]``).
"""

from __future__ import annotations

import math

import numba as nb

from ..threaded import threaded

NEWTONIAN = 0
POWER_LAW = 1
BINGHAM = 2
HERSCHEL_BULKLEY = 3
RHEOLOGY: dict[str, int] = {"newtonian": NEWTONIAN, "power_law": POWER_LAW, "bingham": BINGHAM,
                            "herschel_bulkley": HERSCHEL_BULKLEY}


@nb.njit(cache=True, inline="always")
def _yield_term(tau_y: float, m: float, gd: float) -> float:
    """tau_y (1 - exp(-m gd)) / gd, with its series below m gd = 1e-6."""
    x = m * gd
    if x < 1e-6:
        return tau_y * m * (1.0 - 0.5 * x)
    return tau_y * (1.0 - math.exp(-x)) / gd


@nb.njit(cache=True, inline="always")
def effective_viscosity(law: int, gd: float, mu0: float, K: float, n: float, tau_y: float, m: float,
                        mu_max: float) -> float:
    """mu(gamma_dot) in Pa s. mu0 is the Newtonian or plastic (Bingham) viscosity; K, n the consistency and index."""
    if law == NEWTONIAN:
        mu = mu0
    elif law == POWER_LAW:
        mu = K * max(gd, 1e-12) ** (n - 1.0)
    elif law == BINGHAM:
        mu = mu0 + _yield_term(tau_y, m, gd)
    else:
        mu = K * max(gd, 1e-12) ** (n - 1.0) + _yield_term(tau_y, m, gd)
    return mu if mu < mu_max else mu_max


@threaded(cache=True)
def update_viscosity(gdot, fluid, phase, law, prm, rho0, mu):
    """:func:`particle_viscosity` of every particle (the CPU driver; the CUDA one is :mod:`sphfem.sph.gpu`);
    returns the largest mu / rho0 (m^2/s, for the viscous time step)."""
    for i in nb.prange(gdot.shape[0]):
        particle_viscosity(i, gdot, fluid, phase, law, prm, rho0, mu)
    top = 0.0
    for i in range(gdot.shape[0]):
        if fluid[i] == 1:
            nu = mu[i] / rho0[phase[i]]
            if nu > top:
                top = nu
    return top


@nb.njit(cache=True, inline="always")
def particle_viscosity(i, gdot, fluid, phase, law, prm, rho0, mu) -> float:
    """mu[i] = mu(gdot[i]) for a fluid particle by the law of its phase; returns its mu / rho0 (0 for boundary
    particles).

    ``law`` (n_phases,) law ids, ``prm`` (n_phases, 6) [mu0, K, n, tau_y, m, mu_max], ``rho0`` (n_phases,) kg/m^3
    (:func:`sphfem.sph.materials.phase_tables`).
    """
    if fluid[i] != 1:
        return 0.0
    k = phase[i]
    mu[i] = effective_viscosity(law[k], gdot[i], prm[k, 0], prm[k, 1], prm[k, 2], prm[k, 3], prm[k, 4], prm[k, 5])
    return mu[i] / rho0[k]
