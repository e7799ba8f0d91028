"""Validation: a free disc in simple shear turns at half the shear rate (issue 13: a turning body's viscous torque).

A neutrally buoyant disc of radius a = 0.01 m, held in place but free to turn, midway in a plane Couette flow of
oil (a periodic channel H = 0.1 m deep, the lid moving at U = 0.1 m/s, nu = 5e-3 m^2/s: Re = gdot a^2 / nu = 0.02).
In Stokes flow a torque-free cylinder in unbounded simple shear turns with the fluid's rotation, Omega = -gdot / 2
(Jeffery 1922); the walls 4.5 a above and below slow it by an amount this check does not compute. With the
viscous torque of Morris' Laplacian form alone the disc turns at about gdot (the form gives a turning body's
surface mu du/dn, and for a rigid rotation that drags instead of leaving it free); with the full stress
(sphfem.coupling.rigid) near gdot / 2. Writes validation/results/sheared_disc.png and .json: Omega over the run
and its mean over the second half against -gdot / 2, with and without the full stress (``--laplacian``).

    python validation/sheared_disc.py [--dx DX] [--laplacian]   # ~1 min on 2 cores at dx = 0.002 m (a = 5 dx)
"""

from __future__ import annotations

import argparse

import numpy as np
from common import save_run
from spinning_disc import NU, A, oil_box

from sphfem.case import load_case
from sphfem.simulation import Simulation

H, U, END = 0.1, 0.1, 2.0


def case_text(dx: float) -> str:
    lo, hi = H / 2 - A, H / 2 + A
    tank = f"\nlid_velocity = [{U}, 0.0]\nperiodic = [true, false]"
    return f"""title = "free disc in a plane Couette flow (Jeffery's rotation)"
{oil_box(dx, H, tank)}[[body]]
name = "disc"
shape = "sphere"
min = [{lo}, {lo}]
max = [{hi}, {hi}]
density = 1000.0
fixed = ["x", "y"]
[time]
end = {END}
[output]
interval = {END}
vtk = false
"""


def run(dx: float, laplacian: bool) -> dict:
    sim = Simulation(load_case(case_text(dx), []))
    if laplacian:  # the Laplacian form's torque alone, as before the turning body took the full stress
        for c in sim.couplings:
            c.laminar = False
    body = sim.bodies.bodies[0]
    t, omega = [], []
    while sim.t < END - 1e-12:
        sim.step()
        t.append(sim.t)
        omega.append(float(body.omega[2]))
    t, omega = np.array(t), np.array(omega)
    jeffery = -0.5 * U / H
    value = float(omega[t >= 0.5 * END].mean())
    return {"dx": dx, "a_over_dx": A / dx, "reynolds": U / H * A * A / NU, "full_stress": not laplacian,
            "omega": value, "jeffery_omega": jeffery, "rel_err_jeffery": value / jeffery - 1.0,
            "_t": t[::10].tolist(), "_omega": omega[::10].tolist()}


def plot(ax, results) -> None:
    for m in results:
        form = "full stress" if m["full_stress"] else "Laplacian form"
        ax.plot(m["_t"], np.abs(m["_omega"]), label=f"sphfem, a = {m['a_over_dx']:.0f} dx, {form}")
        ax.axhline(abs(m["jeffery_omega"]), color="k", ls="--", label="gdot / 2 (unbounded Stokes flow)")
    ax.set(xlabel="t (s)", ylabel="|Omega| (rad/s)", title="free disc in plane Couette flow, Re = 0.02", ylim=(0, None))
    ax.legend(fontsize=8)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--dx", type=float, default=0.002)
    ap.add_argument("--laplacian", action="store_true", help="the Laplacian form's torque alone (before)")
    args = ap.parse_args()
    save_run("sheared_disc_laplacian" if args.laplacian else "sheared_disc", plot, run(args.dx, args.laplacian))
