"""The float32 pair pass (``compute.precision = "float32"``, issue 11): float32 arithmetic throughout, the same
physics as the float64 build within float32's round-off, and the same on the CUDA simulator as on the CPU."""

import os

import numba as nb
import numpy as np
import pytest
from numba.core import ir

from sphfem.case import load_case
from sphfem.precision import module, rewrite
from sphfem.simulation import Simulation
from sphfem.sph.mixed import grid32, params32

from ..conftest import CASES


def test_rewrite_types_every_float_literal():
    src = "import math\ndef f(x: float, a) -> float:\n    return 0.5 * x + math.pi * a[1]\n"
    out = rewrite(src)
    assert "_real_(0.5)" in out and "_real_(math.pi)" in out and "a[1]" in out  # ints stay ints
    ns = {"_real_": np.float32}
    exec(out, ns)
    f = nb.njit(ns["f"])
    assert f(np.float32(2.0), np.ones(2, np.float32)) == pytest.approx(1.0 + np.pi, rel=1e-6)
    assert str(f.nopython_signatures[0].return_type) == "float32"  # the source as it is: float64


def _float64_results(dispatcher):
    """(line, expression) of every value the compiled function computes as float64 (inlined callees included)."""
    out = []
    for cres in dispatcher.overloads.values():
        tm = cres.type_annotation.typemap
        for block in cres.type_annotation.blocks.values():
            for st in block.body:
                if (isinstance(st, ir.Assign) and isinstance(st.value, ir.Expr)
                        and st.value.op in ("binop", "inplace_binop", "unary", "call")
                        and str(tm.get(st.target.name)) == "float64"):
                    out.append((st.loc.line, str(st.value)))
    return out


def test_the_float32_pair_pass_computes_in_float32():
    """The float32 build of the pair pass, compiled afresh (not from numba's cache, which keeps no types) for the
    float32 arrays of a dam break: not one float64 value among its arithmetic, every branch included (numba types
    the whole function whatever the case switches on). Without the rewrite numba promotes each product with a
    literal to float64."""
    case = load_case(CASES / "dam_break_2d.toml", ["particles.dx=0.02", "output.vtk=false",
                                                    'physics.viscosity="laminar+artificial"'])
    fluid = Simulation(case, None).fluid
    s = fluid.state
    terms = module("sph.terms", "float32")
    fresh = nb.njit(fastmath=True, error_model="numpy")(terms.particle_rates.py_func)  # not from the cache
    f32 = lambda a: np.ascontiguousarray(a, dtype=np.float32)  # noqa: E731
    fresh(0, s.n, f32(s.pos), f32(s.vel), f32(s.vel), f32(s.rho), f32(s.mass), f32(s.p), s.fluid, s.phase,
          f32(fluid._rho0), s.face, f32(fluid._faces), f32(s.mu), fluid.cells.offsets, fluid._wet,
          grid32(fluid._grid_args, module("sph.neighbours", "float32")), params32(fluid.params, terms),
          f32(s.acc), f32(s.drho), f32(s.gdot), f32(s.shift), s.surf, s.surf.copy())
    assert _float64_results(fresh) == []
    sig = next(iter(fresh.overloads))
    assert all(str(t) in ("float32", "array(float32, 2d, C)", "array(float32, 1d, C)") or "float" not in str(t)
               for t in sig if not str(t).startswith(("NamedTuple", "GridArgs", "PairParams")))


def _run(overrides, steps, device="cpu"):
    case = load_case(CASES / "dam_break_2d.toml", [*overrides, "output.vtk=false", f'compute.device="{device}"'])
    sim = Simulation(case, None)
    for _ in range(steps):
        sim.step()
    s = sim.fluid.state
    order = np.argsort(s.pid)
    return {name: getattr(s, name)[order] for name in ("pos", "vel", "rho", "acc")}


def test_float32_follows_float64_in_a_dam_break():
    """The shipped dam break at dx = 0.01 m, 300 steps: the float32 pair pass moves the particles by round-off only
    (measured 2.5e-7 m, 2.5e-5 dx; density 5.7e-5 kg/m^3), and it is not the float64 build in disguise (it
    differs)."""
    a = _run(["particles.dx=0.01"], 300)
    b = _run(["particles.dx=0.01", 'compute.precision="float32"'], 300)
    dpos = np.abs(a["pos"] - b["pos"]).max()
    assert 0.0 < dpos < 1e-6
    assert np.abs(a["rho"] - b["rho"]).max() < 1e-3 * 1000.0


@pytest.mark.skipif(os.environ.get("NUMBA_ENABLE_CUDASIM") != "1", reason="needs the CUDA simulator")
def test_float32_on_the_cuda_simulator_matches_the_cpu():
    """The device's float32 pass (cast kernels and the float32 build of the rates kernel) against the CPU's."""
    over = ["particles.dx=0.05", 'compute.precision="float32"']
    a = _run(over, 3)
    b = _run(over, 3, "cuda")
    for name in a:
        scale = float(np.abs(a[name]).max())
        assert np.abs(a[name] - b[name]).max() <= 1e-12 * scale, name
