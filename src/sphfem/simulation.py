"""Simulation: build(case) -> step() / run(). The one time loop of sphfem.

    sim = Simulation(load_case("cases/dam_break_2d.toml"), out_dir="runs/db")
    summary = sim.run()

A simulation holds systems -- the SPH fluid (:class:`sphfem.sph.system.FluidSystem`) and FEM bodies
(:class:`sphfem.fem.body.SolidBody`) -- and advances them with one common time step, the smallest of their
stable steps (the fluid's CFL step and each body's smallest-element step), as Ren & Shu (2020) do.

``run`` writes the run folder: ``case.resolved.toml``, ``summary.json``, ``probes.csv`` and ``vtk/``. It stops
cleanly on Ctrl-C and with a diagnosis when the run goes unstable (NaN, particles leaving the domain, the time
step collapsing), keeping the last good output.
"""

from __future__ import annotations

import math
import platform
import subprocess
import time
from pathlib import Path
from typing import Callable

import numba as nb
import numpy as np

from . import __version__
from .case.load import resolved_toml
from .case.schema import Case
from .errors import Unstable
from .fem.body import SolidBody
from .io.atomic import write_json, write_text
from .io.probes import probe_columns, probes_csv, sample_probes
from .io.vtk import PvdSeries, write_vtu
from .sph.system import FluidSystem


def _git_hash() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5,
                             cwd=Path(__file__).parent)
        return out.stdout.strip() if out.returncode == 0 else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


class Simulation:
    """A run built from a validated :class:`Case`: an SPH fluid, FEM bodies, or both."""

    def __init__(self, case: Case, out_dir: str | Path | None = None, case_dir: str | Path | None = None):
        self.case = case
        self.out_dir = Path(out_dir) if out_dir is not None else None
        t0 = time.perf_counter()
        base = Path(case_dir) if case_dir is not None else None
        self.solids = [SolidBody(case, k, base) for k in range(len(case.solid))]
        # in a fluid case every solid is an elastic obstacle, coupled through its boundary particles
        self.fluid = FluidSystem(case, self.solids) if case.fluid else None
        self.couplings = self.fluid.couplings if self.fluid is not None else []
        self.subcycle = case.coupling.subcycle
        self._setup_s = time.perf_counter() - t0
        self.t = 0.0
        self.steps = 0
        self.hooks: list[Callable[["Simulation"], None]] = []
        self.timing = {"fluid": 0.0, "solids": 0.0, "transfer": 0.0}  # wall seconds spent in each part of step()
        self.probe_columns = probe_columns(case)
        self.probe_rows: list[list[float]] = []
        self.dt = self._common_dt()
        self.dt_first = self.dt

    # shortcuts to the fluid (tests, benchmarks, hooks)
    @property
    def state(self):
        return self.fluid.state

    @property
    def cells(self):
        return self.fluid.cells

    def _common_dt(self) -> float:
        """The fluid's step when FEM bodies sub-cycle, else the smallest stable step of all systems."""
        if self.fluid is not None and self.subcycle:
            return self.fluid.dt_next
        dts = [s.dt_next for s in self.solids]
        if self.fluid is not None:
            dts.append(self.fluid.dt_next)
        return min(dts) if dts else math.inf

    @property
    def dynamic(self) -> bool:
        return self.fluid is not None or any(not s.static for s in self.solids)

    def step(self) -> None:
        """Advance every system by the common step ``self.dt`` and choose the next one."""
        dt = self.dt
        t_new = self.t + dt
        clock = time.perf_counter
        t0 = clock()
        for c in self.couplings:
            c.forces_to_nodes(self.fluid.state)
        t1 = clock()
        for body in self.solids:
            body.step(dt, t_new, max(1, math.ceil(dt / body.dt_next * (1 - 1e-12))))
        t2 = clock()
        for c in self.couplings:
            c.move_particles(self.fluid.state, dt)
        t3 = clock()
        if self.fluid is not None:
            self.fluid.step(dt, t_new)
            if self.fluid.probes.logging:
                self.fluid.probes.log(self.fluid.state, self.fluid.cells, t_new, dt)
        t4 = clock()
        self.timing["transfer"] += (t1 - t0) + (t3 - t2)
        self.timing["solids"] += t2 - t1
        self.timing["fluid"] += t4 - t3
        self.t = t_new
        self.steps += 1
        self.dt = self._common_dt()
        if self.dt < self.case.time.dt_collapse * self.dt_first:
            f = self.fluid
            detail = f": max |v| = {f.vmax:.3g} m/s, max |a| = {f.amax:.3g} m/s^2" if f is not None else ""
            raise Unstable(
                f"time step collapsed to {self.dt:.3g} s (first dt {self.dt_first:.3g} s) at step {self.steps}, "
                f"t = {self.t:.6g} s{detail}"
            )
        for hook in self.hooks:
            hook(self)

    def sample(self) -> list[float]:
        return sample_probes(self.t, self.case, self.fluid, self.solids)

    # -- output ------------------------------------------------------------------------------------
    def resolved_case_toml(self) -> str:
        return resolved_toml(self.case, self.fluid.resolved() if self.fluid is not None else None)

    def _snapshot(self, pvd: PvdSeries, index: int) -> None:
        files = []
        parts = self.fluid.parts() if self.fluid is not None else []
        for body in self.solids:
            parts += body.parts()
        for name, points, point_data, cell_data in parts:
            fname = f"{name}_{index:05d}.vtu"
            cells = None
            if name.startswith("solid_"):
                body = next(b for b in self.solids if f"solid_{b.name}" == name)
                cells = (body.mesh.element.meshio, body.mesh.cells)
            write_vtu(pvd.folder / fname, points, point_data, cells, cell_data)
            files.append(fname)
        pvd.add(self.t, files)

    def _write_probes(self) -> None:
        if self.out_dir is not None:
            write_text(self.out_dir / "probes.csv", probes_csv(self.probe_columns, self.probe_rows))

    def summary(self, status: str, wall_s: float, compile_s: float, loop_s: float, loop_steps: int) -> dict:
        n = self.fluid.state.n if self.fluid is not None else sum(len(b.mesh.points) for b in self.solids)
        rate = n * loop_steps / loop_s if loop_s > 0 and loop_steps > 0 else 0.0
        out = {"status": status}
        if self.fluid is not None:
            out.update(self.fluid.summary())
        else:
            out.update(n_fluid=0, n_boundary=0, removed_particles=0)
        out.update({
            "solids": {b.name: {"nodes": len(b.mesh.points), "elements": len(b.mesh.cells),
                                "element": b.mesh.element.name} for b in self.solids},
            "steps": self.steps,
            "t_end": self.t,
            "dt_first": self.dt_first,
            "wall_s": wall_s,
            "compile_s": compile_s,
            "particle_steps_per_s": rate,
            "step_time_s": dict(self.timing),
            "sphfem_version": __version__,
            "git": _git_hash(),
            "python": platform.python_version(),
            "numpy": np.__version__,
            "numba": nb.__version__,
            "threads": nb.get_num_threads(),
            "threading_layer": _threading_layer(),
        })
        return out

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
        t_end = case.time.end if self.dynamic else 0.0
        interval = case.output.interval
        next_vtk = interval if interval > 0 else math.inf
        next_probe = case.output.probe_interval
        self.probe_rows.append(self.sample())
        if pvd is not None:
            self._snapshot(pvd, 0)
        n_vtk = 1
        bar = None
        if progress and self.dynamic:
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
                if t_end - self.t > 0.01 * self.dt:
                    self.dt = min(self.dt, t_end - self.t)
                t0 = time.perf_counter()
                self.step()
                if self.steps == 1:
                    first_step_s = time.perf_counter() - t0
                    loop_start = time.perf_counter()
                    steps_at_loop = self.steps
                if self.t >= next_probe - 1e-12:
                    self.probe_rows.append(self.sample())
                    step = case.output.probe_interval
                    next_probe += step * (math.floor((self.t - next_probe) / step) + 1)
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
            if self.probe_rows[-1][0] < self.t:
                self.probe_rows.append(self.sample())
            if pvd is not None and pvd.entries[-1][0] < self.t:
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
