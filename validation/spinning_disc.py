"""Validation: the viscous torque on a disc spinning in a closed square tank at Re < 1 (issue 13: bodies that turn in
a viscous fluid; the no-slip of a curved body's surface).

A disc of radius a = 0.01 m turns at Omega = 2 rad/s (``motion = "prescribed"``) at the centre of a closed square
tank of side L = 0.1 m full of oil (nu = 5e-3 m^2/s, no gravity; Re = Omega a^2 / nu = 0.04). In Stokes flow the
torque per unit length on a cylinder turning inside a fixed coaxial one of radius R is 4 pi mu Omega a^2 R^2 /
(R^2 - a^2) (circular Couette flow); the square tank lies between its inscribed and circumscribed circles, R = L/2
and L/sqrt(2), which bound the torque within 2 % (Stokes flow's least dissipation). Writes
validation/results/spinning_disc.png and .json: the torque over 0.5-1 s against those bounds.

Morris' laminar term gives a wall the traction mu du/dn of the Laplacian form, not the full viscous stress mu
(grad u + grad u^T) . n. For a translating body the two agree on its no-slip surface (there grad u^T . n = 0); for a
turning one they differ by the curvature term: in circular Couette flow u = A r + B / r the full stress at the
disc is -2 mu B / a^2, the Laplacian form's -mu B (1 / a^2 + 1 / R^2), (1 + a^2 / R^2) / 2 of it (about half). So
the check also reports the torque against the Laplacian form's: that one measures the no-slip of the curved
surface alone.

    python validation/spinning_disc.py [--dx DX]     # ~2 min on 2 cores at dx = 0.002 m (a = 5 dx)
"""

from __future__ import annotations

import argparse
import math
import tempfile
from pathlib import Path

import numpy as np
from common import save_run

from sphfem.case import load_case
from sphfem.simulation import Simulation

A, L, NU, RHO, OMEGA, END = 0.01, 0.1, 5e-3, 1000.0, 2.0, 1.0


def couette_torque(radius: float, a: float = A, mu: float = RHO * NU, omega: float = OMEGA) -> float:
    """Torque per unit length (N m/m) on a cylinder of radius a turning at omega inside a fixed one of ``radius``."""
    return 4.0 * math.pi * mu * omega * a * a * radius * radius / (radius * radius - a * a)


def oil_box(dx: float, size: float, tank_extra: str = "") -> str:
    """The case keys of a closed 2-D box of oil without gravity (shared with ``sheared_disc.py``)."""
    return f"""dim = 2
[particles]
dx = {dx}
[tank]
size = [{size}, {size}]
lid = true{tank_extra}
[[fluid]]
min = [0.0, 0.0]
max = [{size}, {size}]
[physics]
gravity = [0.0, 0.0]
viscosity = "laminar"
nu = {NU}
rho0 = {RHO}
c0 = 2.0
"""


def case_text(dx: float) -> str:
    lo, hi = L / 2 - A, L / 2 + A
    return f"""title = "disc spinning in a closed square tank (circular Couette bounds)"
{oil_box(dx, L)}[[body]]
name = "disc"
shape = "sphere"
min = [{lo}, {lo}]
max = [{hi}, {hi}]
motion = "prescribed"
mass = 1.0
velocity_table = [[0.0, 0.0, 0.0]]
angular_velocity_table = [[0.0, {OMEGA}]]
[time]
end = {END}
[output]
interval = {END}
vtk = false
"""


def run(dx: float) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "spinning_disc.toml"
        path.write_text(case_text(dx))
        sim = Simulation(load_case(path, []))
        t, torque = [], []
        while sim.t < END - 1e-12:
            sim.step()
            t.append(sim.t)
            torque.append(-float(sim.bodies.bodies[0].t_fluid[2]))  # the fluid's moment resists the turn
    t, torque = np.array(t), np.array(torque)
    late = t >= 0.5 * END
    value = float(torque[late].mean())
    radii = (L / math.sqrt(2), L / 2)
    full = [couette_torque(r) for r in radii]
    laplacian = [couette_torque(r) * 0.5 * (1.0 + A * A / (r * r)) for r in radii]
    return {"dx": dx, "a_over_dx": A / dx, "reynolds": OMEGA * A * A / NU, "torque": value,
            "full_stress_bounds": full, "rel_err_full_stress": float(value / np.mean(full) - 1.0),
            "laplacian_form_bounds": laplacian, "rel_err_laplacian_form": float(value / np.mean(laplacian) - 1.0),
            "_t": t[::10].tolist(), "_torque": torque[::10].tolist()}


def plot(ax, results) -> None:
    for m in results:
        ax.plot(m["_t"], m["_torque"], label=f"sphfem, a = {m['a_over_dx']:.0f} dx")
        for bounds, colour, name in ((m["full_stress_bounds"], "k", "circular Couette, R = L/2 to L/sqrt 2"),
                                     (m["laplacian_form_bounds"], "tab:orange", "the same, Laplacian-form traction")):
            ax.axhspan(*sorted(bounds), color=colour, alpha=0.25, label=name)
    ax.set(xlabel="t (s)", ylabel="viscous torque (N m/m)", title="disc spinning in a closed square tank, Re = 0.04",
           ylim=(0, None))
    ax.legend(fontsize=8)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--dx", type=float, default=0.002)
    args = ap.parse_args()
    save_run("spinning_disc", plot, run(args.dx))
