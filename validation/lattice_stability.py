"""Diagnosis: the linear stability of water at rest in a closed 3-D box (issue 12: the tank and the lake at rest).

Water fills a closed cubic box (dynamic walls, a lid); its velocities are damped (tau = 0.05 s) for ``--settle``
seconds to bring it near rest, then the pair pass is linearised about that state by central differences: with the
fluid's positions x, velocities v and every particle's density rho as the state, x' = v, v' = a(x, rho, v),
rho' = D(x, v, rho). The eigenvalues of that Jacobian with a positive real part are growth rates (1/s) of small
motions. Without a velocity-dependent force (the artificial viscosity is set to 0 here: it acts only on
approaching pairs and has no derivative at rest) the growth comes from two parts of v' = A_x x + A_rho rho with
rho = D_v x: A_x, the pressure term's geometric stiffness (p_i + p_j times the kernel's Hessian), and A_rho D_v,
the density's response (the acoustic stiffness); the script reports their shares of the fastest mode (its
Rayleigh quotients; exact without density diffusion, whose block the split leaves out). Particle shifting acts
in the drift, not in the pass: it is off here. Writes validation/results/lattice_stability_<scheme>_<h/dx>.json.

    python validation/lattice_stability.py [--size 0.12] [--h-over-dx 1.732] [--scheme riemann|delta_sph]
                                          [--no-diffusion]     # ~1 minute at the defaults (216 fluid particles)
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile

import numpy as np
from common import RESULTS

from sphfem.case import load_case
from sphfem.simulation import Simulation
from sphfem.sph.eos import pressures

DX = 0.02


def case_text(size: float, h_over_dx: float, scheme: str, diffusion: bool, settle: float, lattice: str = "cubic") -> str:
    return f"""title = "closed box at rest (linear stability)"
dim = 3
[particles]
dx = {DX}
h_over_dx = {h_over_dx}
lattice = "{lattice}"
[tank]
size = [{size}, {size}, {size}]
lid = true
[[fluid]]
min = [0.0, 0.0, 0.0]
max = [{size}, {size}, {size}]
[physics]
scheme = "{scheme}"
shifting = false
density_diffusion = {str(diffusion).lower()}
alpha = 0.0
[time]
end = {max(settle, 1e-3)}
[output]
vtk = false
interval = 10.0
"""


def jacobian(sim: Simulation) -> tuple[np.ndarray, int]:
    """The pass's Jacobian about the current state (fluid velocities set to 0), and the number of fluid particles."""
    f = sim.fluid
    s = f.state
    ph = sim.case.physics
    fl = np.flatnonzero(s.fluid == 1)
    n, big_n = fl.size, s.n
    x0, r0 = s.pos.copy(), s.rho.copy()

    def rates(x, v, rho):
        s.pos[:] = x0
        s.pos[fl] = x
        s.vel[:] = 0.0
        s.vel[fl] = v
        s.rho[:] = rho
        pressures(f._eos, s.rho, s.phase, f._rho0, f.derived.c0, ph.gamma, s.p)
        f._rates(0.0)
        return s.acc[fl].copy().ravel(), s.drho.copy()

    size = 6 * n + big_n
    jac = np.zeros((size, size))
    jac[: 3 * n, 3 * n : 6 * n] = np.eye(3 * n)
    still = np.zeros((n, 3))
    steps = (1e-7, 1e-6, 1e-6)  # m, m/s, kg/m^3
    for block, eps in enumerate(steps):
        width = 3 * n if block < 2 else big_n
        col0 = (0, 3 * n, 6 * n)[block]
        for k in range(width):
            out = []
            for sign in (1.0, -1.0):
                x, v, rho = x0[fl].copy(), still.copy(), r0.copy()
                if block == 0:
                    x[k // 3, k % 3] += sign * eps
                elif block == 1:
                    v[k // 3, k % 3] += sign * eps
                else:
                    rho[k] += sign * eps
                out.append(rates(x, v, rho))
            jac[3 * n : 6 * n, col0 + k] = (out[0][0] - out[1][0]) / (2 * eps)
            jac[6 * n :, col0 + k] = (out[0][1] - out[1][1]) / (2 * eps)
    s.pos[:], s.rho[:] = x0, r0
    return jac, n


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=float, default=0.12)
    ap.add_argument("--h-over-dx", type=float, default=math.sqrt(3.0))
    ap.add_argument("--scheme", choices=("riemann", "delta_sph"), default="riemann")
    ap.add_argument("--no-diffusion", action="store_true", help="delta_sph without its density diffusion")
    ap.add_argument("--settle", type=float, default=0.5, help="seconds of damped settling before linearising")
    ap.add_argument("--lattice", choices=("cubic", "bcc"), default="cubic", help="the fluid's starting lattice")
    args = ap.parse_args()
    sim = Simulation(load_case(case_text(args.size, args.h_over_dx, args.scheme, not args.no_diffusion, args.settle,
                                         args.lattice), []), tempfile.mkdtemp())
    last = [0.0]

    def damp(s):
        dt, last[0] = s.t - last[0], s.t
        q = s.fluid.state
        q.vel[q.fluid == 1] *= math.exp(-dt / 0.05)

    sim.hooks.append(damp)
    if args.settle > 0:
        sim.run(progress=False)
    jac, n = jacobian(sim)
    rates = np.linalg.eigvals(jac)
    growth = np.sort(rates.real)[::-1]
    a_x = jac[3 * n : 6 * n, : 3 * n]
    acoustic = jac[3 * n : 6 * n, 6 * n :] @ jac[6 * n :, 3 * n : 6 * n]
    mu, vec = np.linalg.eig(a_x + acoustic)
    top = vec[:, np.argmax(mu.real)].real
    top /= np.linalg.norm(top)
    name = (f"lattice_stability_{args.scheme}{'_nodiff' if args.no_diffusion else ''}_{args.h_over_dx:.3f}"
            + ("" if args.lattice == "cubic" else f"_{args.lattice}"))
    result = {"size": args.size, "dx": DX, "h_over_dx": args.h_over_dx, "lattice": args.lattice, "scheme": args.scheme,
              "density_diffusion": not args.no_diffusion, "fluid_particles": n,
              "fastest_growth_rates": [float(g) for g in growth[:6]],
              "fastest_mode_geometric": float(top @ a_x @ top), "fastest_mode_acoustic": float(top @ acoustic @ top),
              "fastest_mode_vertical_share": float(np.sum(top[2::3] ** 2))}
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / f"{name}.json").write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
