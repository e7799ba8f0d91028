"""The pair pass in float32 (``[compute] precision = "float32"``): mixed precision, as a consumer GPU wants it.

The pair pass is where the arithmetic is (about 170 pairs a particle in 3-D, some 150 operations each); the
kicks, the drift and the equation of state are a few dozen operations a particle. So in float32 mode the pair pass
runs on float32 copies of what it reads, in float32 arithmetic (the float32 build of
:func:`sphfem.sph.terms.particle_rates`, :mod:`sphfem.precision`), and its rates are taken back into the float64
state; the particle state, the integrator and everything that reads the state (couplings, probes, output,
checkpoints) stay float64. A drift dt v of 1e-5 m added to a float32 position 3 m from the origin would be rounded
to 2.4e-7 m (2 %), and a particle creeping at 1 mm/s would not move at all: the positions, and their update, stay
float64, and the pair pass reads them as float32 offsets from the grid's lower corner (a pair's distance is then
exact to 6e-8 of the domain's size, 1e-5 dx for a 3 m tank at dx = 0.015 m). DualSPHysics stores float32 offsets
within each particle's cell instead, to keep 16 bytes of position a particle; here the float64 positions cost 24
and the copy 12.
"""

from __future__ import annotations

import numpy as np

from ..precision import module
from ..state import Particles
from .neighbours import GridArgs

F32 = np.float32


def params32(prm, terms32):
    """The pair pass's scalars as the float32 build takes them (its own PairParams, floats as float32)."""
    values = {k: (F32(v) if isinstance(v, float) else v) for k, v in prm._asdict().items()}
    return terms32.PairParams(**values)


def grid32(g: GridArgs, neighbours32) -> GridArgs:
    """The grid for positions taken from its lower corner: lo = 0, float32 edges and lengths."""
    values = {k: (F32(0.0) if k.startswith("lo") else F32(v) if isinstance(v, float) else v)
              for k, v in g._asdict().items()}
    return neighbours32.GridArgs(**values)


def faces32(faces: np.ndarray, lo) -> np.ndarray:
    """The no-slip planes n . x = c (n_faces, 4) for positions taken from the grid's lower corner ``lo``, in
    float32."""
    out = np.array(faces, dtype=np.float64)
    out[:, 3] -= out[:, :3] @ np.asarray(lo, dtype=np.float64)
    return np.ascontiguousarray(out, dtype=F32)


class Float32Rates:
    """The float32 pair pass with its scratch arrays (grown as the particle count does)."""

    def __init__(self):
        self.terms = module("sph.terms", "float32")
        self.neighbours = module("sph.neighbours", "float32")
        self._n = -1

    def _scratch(self, n: int) -> None:
        if n == self._n:
            return
        self._n = n
        v3 = lambda: np.zeros((n, 3), F32)  # noqa: E731
        v1 = lambda: np.zeros(n, F32)  # noqa: E731
        self.pos, self.vel, self.vcon, self.acc, self.shift = v3(), v3(), v3(), v3(), v3()
        self.rho, self.mass, self.p, self.mu, self.drho, self.gdot = v1(), v1(), v1(), v1(), v1(), v1()

    def __call__(self, s: Particles, vcon, rho0, faces, offsets, wet, g: GridArgs, prm, surf) -> None:
        """:func:`sphfem.sph.terms.compute_rates` on ``s`` (float64), computed in float32."""
        self._scratch(s.n)
        lo = np.array([g.lo0, g.lo1, g.lo2])
        np.subtract(s.pos, lo, out=self.pos, casting="same_kind")
        for name in ("vel", "rho", "mass", "p", "mu"):
            np.copyto(getattr(self, name), getattr(s, name), casting="same_kind")
        np.copyto(self.vcon, vcon, casting="same_kind")
        self.terms.compute_rates(self.pos, self.vel, self.vcon, self.rho, self.mass, self.p, s.fluid, s.phase,
                                 rho0.astype(F32), s.face, faces32(faces, lo), self.mu, offsets, wet,
                                 grid32(g, self.neighbours), params32(prm, self.terms), self.acc, self.drho,
                                 self.gdot, self.shift, s.surf, surf)
        s.acc[:] = self.acc
        s.drho[:] = self.drho
        s.gdot[:] = self.gdot
        s.shift[:] = self.shift
        if prm.wetting:  # boundary particles' entries receive the wetting fluid's viscosity
            boundary = s.fluid == 0
            s.mu[boundary] = self.mu[boundary]
