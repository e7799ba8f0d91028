"""Simulation: build(case) -> step() / run(). The one time loop of sphfem.

    sim = Simulation(load_case("cases/dam_break_2d.toml"), out_dir="runs/db")
    summary = sim.run()

``run`` writes the run folder: ``case.resolved.toml``, ``summary.json``, ``probes.csv`` and ``vtk/``. It stops
cleanly on Ctrl-C and with a diagnosis when the run goes unstable (NaN, particles leaving the domain, the time
step collapsing), keeping the last good output.
"""

from __future__ import annotations

import math
import platform
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numba as nb
import numpy as np

from . import __version__
from .case.load import resolved_toml
from .case.schema import Case
from .geometry.lattice import box_shell, fluid_box, remove_inside, surface_height, tank_walls
from .io.atomic import write_json, write_text
from .io.probes import ProbeSet, probes_csv
from .io.vtk import PvdSeries, write_points_vtu
from .sph.eos import EOS, density_at_pressure, pressures
from .sph.integrator import KEEP, OUT_OF_DOMAIN, kick, kick_drift, stable_dt
from .sph.kernels import KERNELS
from .sph.neighbours import CellList, Grid
from .sph.terms import VISCOSITY, PairParams, compute_rates
from .state import BOUNDARY, FLUID, Particles


class Unstable(RuntimeError):
    """The run went unstable; the message is the diagnosis."""


@dataclass(slots=True)
class Derived:
    """Numbers resolved from the case (SI units)."""

    dim: int
    dx: float
    h: float
    c0: float
    gravity: np.ndarray  # (3,)
    h_max: float
    domain_lo: np.ndarray  # (3,)
    domain_hi: np.ndarray  # (3,)


def build_particles(case: Case) -> tuple[Particles, Derived]:
    """Lattices for fluid, tank walls and obstacles, with the hydrostatic initial density."""
    dim = case.dim
    dx = case.particles.dx
    layers = case.particles.boundary_layers
    ph = case.physics
    size = case.tank.size
    obstacles = [(o.min, o.max) for o in case.obstacle]
    tol = 1e-9 * dx

    fluid_parts, fluid_body = [], []
    for k, b in enumerate(case.fluid):
        pts = remove_inside(fluid_box(b.min, b.max, dx), obstacles, tol)
        fluid_parts.append(pts)
        fluid_body.append(np.full(pts.shape[0], k, dtype=np.int32))
    xf = np.concatenate(fluid_parts)
    walls = tank_walls(size, dx, layers, case.stagger)
    bound_parts = [walls]
    bound_body = [np.full(walls.shape[0], -1, dtype=np.int32)]
    for k, (lo, hi) in enumerate(obstacles):
        pts = box_shell(lo, hi, dx, layers)
        bound_parts.append(pts)
        bound_body.append(np.full(pts.shape[0], k, dtype=np.int32))
    xb = np.concatenate(bound_parts)

    g = np.zeros(3)
    g[:dim] = case.gravity
    gmag = float(np.linalg.norm(g))
    h_max = max(b.max[-1] for b in case.fluid)
    c0 = ph.c0 if ph.c0 is not None else ph.c0_factor * math.sqrt(max(gmag, 1e-12) * h_max)

    blocks = [(b.min, b.max) for b in case.fluid]
    eid = EOS[ph.eos]

    def hydrostatic(points: np.ndarray, margin: float) -> np.ndarray:
        top = surface_height(points, blocks, margin)
        depth = np.where(np.isfinite(top), top - points[:, -1], 0.0)
        return density_at_pressure(eid, ph.rho0 * gmag * np.maximum(depth, 0.0), ph.rho0, c0, ph.gamma)

    rho_f = hydrostatic(xf, 0.0)
    rho_b = np.maximum(hydrostatic(xb, (layers + 0.5) * dx), ph.rho0)

    n = xf.shape[0] + xb.shape[0]
    pos = np.zeros((n, 3))
    pos[:, :dim] = np.concatenate([xf, xb])
    rho = np.concatenate([rho_f, rho_b])
    fluid = np.concatenate([np.full(xf.shape[0], FLUID, np.uint8), np.full(xb.shape[0], BOUNDARY, np.uint8)])
    state = Particles(
        pos=pos,
        vel=np.zeros((n, 3)),
        acc=np.zeros((n, 3)),
        rho=rho,
        drho=np.zeros(n),
        p=np.zeros(n),
        mass=np.full(n, ph.rho0 * dx**dim),
        fluid=fluid,
        body=np.concatenate(fluid_body + bound_body),
        pid=np.arange(n, dtype=np.int64),
    )
    pressures(eid, state.rho, ph.rho0, c0, ph.gamma, state.p)
    h = case.h_over_dx * dx
    pad = (layers + 1) * dx + 2.0 * h
    lo = np.zeros(3)
    hi = np.zeros(3)
    lo[:dim] = -pad
    hi[:dim] = np.asarray(size) + pad
    hi[dim - 1] = 1.5 * size[-1] + pad  # open top: room for splashes
    return state, Derived(dim, dx, h, c0, g, h_max, lo, hi)


def _git_hash() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5,
                             cwd=Path(__file__).parent)
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


class Simulation:
    """A weakly compressible SPH run built from a validated :class:`Case`."""

    def __init__(self, case: Case, out_dir: str | Path | None = None):
        self.case = case
        self.out_dir = Path(out_dir) if out_dir is not None else None
        self.state, self.derived = build_particles(case)
        d = self.derived
        ph = case.physics
        self.params = PairParams(
            dim=d.dim, kernel=KERNELS[ph.kernel], h=d.h, c0=d.c0, rho0=ph.rho0,
            viscosity=VISCOSITY[ph.viscosity], alpha=ph.alpha,
            mu=ph.nu * ph.rho0 if ph.viscosity == "laminar" else 0.0,
            delta=ph.delta if ph.density_diffusion else 0.0,
            gx=float(d.gravity[0]), gy=float(d.gravity[1]), gz=float(d.gravity[2]),
        )
        self._eos = EOS[ph.eos]
        self.grid = Grid.covering(d.domain_lo[: d.dim], d.domain_hi[: d.dim], 2.0 * d.h, d.dim)
        self.cells = CellList(self.grid)
        self.n_chunks = max(1, 4 * nb.get_num_threads())
        self._vmax2 = np.zeros(self.n_chunks)
        self._amax2 = np.zeros(self.n_chunks)
        self.t = 0.0
        self.steps = 0
        self.removed = 0
        self.removed_outside = 0
        self.removed_mass = 0.0
        self.n_fluid0 = int(np.sum(self.state.fluid == FLUID))
        self.probes = ProbeSet(case, d.h, KERNELS[ph.kernel])
        self.probe_rows: list[list[float]] = []
        self.hooks: list[Callable[["Simulation"], None]] = []
        t0 = time.perf_counter()
        self._sort()
        self._rates()
        self._setup_s = time.perf_counter() - t0
        vmax, amax = self._maxima_after_kick(0.0)
        self.dt = stable_dt(d.h, d.c0, vmax, amax, case.time.cfl, ph.nu if ph.viscosity == "laminar" else 0.0)
        self.dt_first = self.dt

    # -- the building blocks of a step -------------------------------------------------------------
    def _sort(self) -> None:
        order = self.cells.sort(self.state.pos)
        self.state = self.state.take(order)

    def _rates(self) -> None:
        s, g = self.state, self.grid
        compute_rates(s.pos, s.vel, s.rho, s.mass, s.p, s.fluid, self.cells.offsets, g.lo, 1.0 / g.cell, g.dims,
                      self.params, s.acc, s.drho)

    def _maxima_after_kick(self, dt: float) -> tuple[float, float]:
        s = self.state
        kick(s.vel, s.acc, s.rho, s.drho, s.fluid, dt, self.case.physics.rho0, self.n_chunks, self._vmax2, self._amax2)
        return math.sqrt(float(np.max(self._vmax2))), math.sqrt(float(np.max(self._amax2)))

    def _remove_flagged(self, flag: np.ndarray) -> None:
        s = self.state
        gone = flag != KEEP
        self.removed += int(gone.sum())
        self.removed_outside += int(np.sum(flag == OUT_OF_DOMAIN))
        self.removed_mass += float(s.mass[gone].sum())
        self.state = s.take(np.nonzero(~gone)[0])
        if self.removed > self.case.time.max_removed * self.n_fluid0:
            raise Unstable(
                f"{self.removed} fluid particles ({100 * self.removed / self.n_fluid0:.1f} %) removed by t = {self.t:.6g} s, "
                f"{self.removed_outside} outside the domain and {self.removed - self.removed_outside} with density "
                f"outside physics.density_limits (limit time.max_removed = {self.case.time.max_removed}); "
                "the flow is unstable or the tank too small"
            )

    def step(self) -> None:
        """Advance one leapfrog step of size ``self.dt`` and choose the next dt."""
        s = self.state
        d = self.derived
        ph = self.case.physics
        dt = self.dt
        flag = np.empty(s.n, dtype=np.uint8)
        kick_drift(s.pos, s.vel, s.acc, s.rho, s.drho, s.p, s.fluid, dt, self._eos, ph.rho0, d.c0, ph.gamma,
                   d.domain_lo, d.domain_hi, ph.density_limits[0] * ph.rho0, ph.density_limits[1] * ph.rho0, flag)
        self.t += dt
        self.steps += 1
        if flag.any():
            self._remove_flagged(flag)
        self._sort()
        self._rates()
        vmax, amax = self._maxima_after_kick(dt)
        if not (math.isfinite(vmax) and math.isfinite(amax)):
            raise Unstable(f"non-finite velocity or acceleration at step {self.steps}, t = {self.t:.6g} s")
        self.dt = stable_dt(d.h, d.c0, vmax, amax, self.case.time.cfl, ph.nu if ph.viscosity == "laminar" else 0.0)
        if self.dt < self.case.time.dt_collapse * self.dt_first:
            raise Unstable(
                f"time step collapsed to {self.dt:.3g} s (first dt {self.dt_first:.3g} s) at step {self.steps}, "
                f"t = {self.t:.6g} s: max |v| = {vmax:.3g} m/s, max |a| = {amax:.3g} m/s^2"
            )
        for hook in self.hooks:
            hook(self)

    # -- output ------------------------------------------------------------------------------------
    def resolved_case_toml(self) -> str:
        d = self.derived
        return resolved_toml(self.case, {"physics": {"c0": d.c0, "gravity": [float(v) for v in d.gravity[: d.dim]]},
                                         "particles": {"h_over_dx": self.case.h_over_dx, "stagger": self.case.stagger}})

    def _snapshot(self, pvd: PvdSeries, index: int) -> None:
        s = self.state
        files = []
        for part, sel in (("fluid", s.fluid == FLUID), ("boundary", s.fluid == BOUNDARY)):
            name = f"{part}_{index:05d}.vtu"
            data = {"velocity": s.vel[sel], "density": s.rho[sel], "pressure": s.p[sel], "id": s.pid[sel],
                    "body": s.body[sel]}
            if part == "boundary":
                data["fluid_force"] = s.mass[sel, None] * s.acc[sel]
            write_points_vtu(pvd.folder / name, s.pos[sel], data)
            files.append(name)
        pvd.add(self.t, files)

    def _write_probes(self) -> None:
        if self.out_dir is not None:
            write_text(self.out_dir / "probes.csv", probes_csv(self.probes.columns, self.probe_rows))

    def summary(self, status: str, wall_s: float, compile_s: float, loop_s: float, loop_steps: int) -> dict:
        s = self.state
        n = s.n
        rate = n * loop_steps / loop_s if loop_s > 0 and loop_steps > 0 else 0.0
        return {
            "status": status,
            "n_fluid": int(np.sum(s.fluid == FLUID)),
            "n_boundary": int(np.sum(s.fluid == BOUNDARY)),
            "steps": self.steps,
            "t_end": self.t,
            "dt_first": self.dt_first,
            "h": self.derived.h,
            "c0": self.derived.c0,
            "wall_s": wall_s,
            "compile_s": compile_s,
            "particle_steps_per_s": rate,
            "removed_particles": self.removed,
            "removed_outside_domain": self.removed_outside,
            "removed_bad_density": self.removed - self.removed_outside,
            "removed_mass": self.removed_mass,
            "sphfem_version": __version__,
            "git": _git_hash(),
            "python": platform.python_version(),
            "numpy": np.__version__,
            "numba": nb.__version__,
            "threads": nb.get_num_threads(),
            "threading_layer": _threading_layer(),
        }

    def run(self, progress: bool = False, echo: Callable[[str], None] | None = None) -> dict:
        """Run to ``time.end`` (or ``time.max_steps``), writing the run folder. Returns the summary."""
        case = self.case
        out = self.out_dir
        pvd = None
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
            write_text(out / "case.resolved.toml", self.resolved_case_toml())
            if case.output.vtk:
                pvd = PvdSeries(out / "vtk")
        t_end = case.time.end
        interval = case.output.interval
        next_vtk = interval if interval > 0 else math.inf
        next_probe = case.output.probe_interval
        self.probe_rows.append(self.probes.sample(self.t, self.state, self.cells))
        if pvd is not None:
            self._snapshot(pvd, 0)
        n_vtk = 1
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=t_end, unit="s", unit_scale=False, dynamic_ncols=True,
                       bar_format="{l_bar}{bar}| t={n:.4f}/{total:.4g} s [{elapsed}<{remaining}{postfix}]")
        status = "completed"
        start = time.perf_counter()
        first_step_s = 0.0
        loop_start = start
        last_refresh = start
        steps_at_loop = 0
        try:
            while self.t < t_end * (1 - 1e-12) and (case.time.max_steps == 0 or self.steps < case.time.max_steps):
                self.dt = min(self.dt, t_end - self.t) if t_end - self.t > 0.01 * self.dt else self.dt
                t0 = time.perf_counter()
                self.step()
                if self.steps == 1:
                    first_step_s = time.perf_counter() - t0
                    loop_start = time.perf_counter()
                    steps_at_loop = self.steps
                if self.t >= next_probe - 1e-12:
                    self.probe_rows.append(self.probes.sample(self.t, self.state, self.cells))
                    next_probe += case.output.probe_interval * max(1, math.floor((self.t - next_probe) / case.output.probe_interval) + 1)
                if self.t >= next_vtk - 1e-12:
                    if pvd is not None:
                        self._snapshot(pvd, n_vtk)
                        n_vtk += 1
                    self._write_probes()
                    next_vtk += interval
                if bar is not None and time.perf_counter() - last_refresh > 0.5:
                    last_refresh = time.perf_counter()
                    bar.n = min(self.t, t_end)
                    el = last_refresh - loop_start
                    bar.set_postfix_str(f"{(self.steps - steps_at_loop) / el if el > 0 else 0:.0f} steps/s", refresh=False)
                    bar.refresh()
        except KeyboardInterrupt:
            status = f"interrupted at t = {self.t:.6g} s"
        except Unstable as exc:
            status = f"unstable: {exc}"
        finally:
            if bar is not None:
                bar.n = min(self.t, t_end)
                bar.close()
        wall = time.perf_counter() - start
        loop_s = time.perf_counter() - loop_start
        loop_steps = self.steps - steps_at_loop
        typical = loop_s / loop_steps if loop_steps > 0 else 0.0
        compile_s = max(0.0, self._setup_s + first_step_s - 2 * typical)
        if status == "completed":
            if not self.probe_rows or self.probe_rows[-1][0] < self.t:
                self.probe_rows.append(self.probes.sample(self.t, self.state, self.cells))
            if pvd is not None and (not pvd.entries or pvd.entries[-1][0] < self.t):
                self._snapshot(pvd, n_vtk)
        summary = self.summary(status, wall, compile_s, loop_s, loop_steps)
        if out is not None:
            self._write_probes()
            write_json(out / "summary.json", summary)
        if echo is not None:
            echo(f"{status}: {self.steps} steps to t = {self.t:.4g} s in {wall:.1f} s "
                 f"({summary['particle_steps_per_s']:.3g} particle-steps/s)")
        return summary


def _threading_layer() -> str:
    try:
        return nb.threading_layer()
    except ValueError:
        return "not initialised"
