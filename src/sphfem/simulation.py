"""Simulation: build(case) -> step() / run(). The one time loop of sphfem.

    sim = Simulation(load_case("cases/dam_break_2d.toml"), out_dir="runs/db")
    summary = sim.run()

A simulation holds systems -- the SPH fluid (:class:`sphfem.sph.system.FluidSystem`) and FEM bodies
(:class:`sphfem.fem.body.SolidBody`) -- and advances them with one common time step, the smallest of their
stable steps (the fluid's CFL step and each body's smallest-element step), as Ren & Shu (2020) do.

The loop owns the probes (:mod:`sphfem.io.probes`) and the design numbers of the obstacles
(:mod:`sphfem.io.design`), sampled together at every probe time.

``run`` writes the run folder: ``case.resolved.toml``, ``summary.json``, ``probes.csv``, ``design.csv``, ``vtk/``
and ``checkpoint.h5`` (:mod:`sphfem.io.checkpoint`: every ``output.checkpoint_interval`` seconds of wall time, on
Ctrl-C / SIGTERM and at the end). ``Simulation.resume(run_dir)`` rebuilds a run from its checkpoint and continues
it bit for bit. A run stops cleanly on Ctrl-C / SIGTERM (after the step under way), with a diagnosis when it goes
unstable (NaN, particles leaving the domain, the time step collapsing), and with one line when its output cannot
be written (unwritable folder, full disk); every file is written atomically, so the last good output is kept.
"""

from __future__ import annotations

import copy
import json
import math
import platform
import signal
import subprocess
import threading
import time
from functools import partial
from pathlib import Path
from typing import Callable

import numba as nb
import numpy as np

from . import __version__, rates
from .budget import check_memory
from .case.load import CaseError, load_case, resolved_toml
from .case.schema import Case
from .coupling.rigid import RigidCoupling
from .coupling.stepping import Coupling
from .coupling.surface import inside_mesh, seed
from .errors import OutputError, Unstable
from .fem.body import SolidBody
from .io import checkpoint
from .io.atomic import write_json, write_text
from .io.design import DesignTracker, design_numbers
from .io.probes import ProbeSet, probe_columns, probes_csv, sample_probes
from .io.vtk import PvdSeries, write_vtu
from .rigid.system import BodySystem
from .sph.kernels import KERNELS
from .sph.system import FluidSystem, first_dt


def _git_hash() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5,
                             cwd=Path(__file__).parent)
        return out.stdout.strip() if out.returncode == 0 else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


# what a resumed run may change: its length, its guards and its output (the physics stays that of the checkpoint)
RESUMABLE = ("title", "time.end", "time.max_steps", "time.dt_collapse", "time.max_removed", "output", "compute")


def case_changes(old, new, key: str = "") -> list[tuple[str, object, object]]:
    """(dotted key, old, new) where two case dumps differ, leaving out the keys of :data:`RESUMABLE`."""
    if any(key == k or key.startswith(k + ".") for k in RESUMABLE):
        return []
    if isinstance(old, dict) and isinstance(new, dict):
        out = []
        for k in list(old) + [k for k in new if k not in old]:
            out += case_changes(old.get(k), new.get(k), f"{key}.{k}" if key else k)
        return out
    if isinstance(old, list) and isinstance(new, list) and len(old) == len(new) and old and isinstance(old[0], dict):
        return [c for k, (a, b) in enumerate(zip(old, new)) for c in case_changes(a, b, f"{key}[{k}]")]
    return [] if old == new else [(key, old, new)]


ARITHMETIC = (ZeroDivisionError, OverflowError, FloatingPointError, ValueError)


class Simulation:
    """A run built from a validated :class:`Case`: an SPH fluid, FEM bodies, or both."""

    def __init__(self, case: Case, out_dir: str | Path | None = None, case_dir: str | Path | None = None):
        self.case = case
        self.out_dir = Path(out_dir) if out_dir is not None else None
        t0 = time.perf_counter()
        check_device(case)
        check_memory(case)
        base = Path(case_dir) if case_dir is not None else None
        fluid_dt = first_dt(case) if case.fluid else None
        self.solids = [SolidBody(case, k, base, fluid_dt) for k in range(len(case.solid))]
        # in a fluid case every solid is an elastic obstacle, coupled through its boundary particles
        # the couplings join each FEM body to the fluid: boundary particles seeded on its surface ride on it
        attachments = [seed(b.mesh, case.particles.dx, case.particles.boundary_layers, case.tank.size)
                       for b in self.solids] if case.fluid else []
        self.bodies = BodySystem(case, fluid_dt, []) if case.body else None
        bodies = self.bodies.bodies if self.bodies is not None else []
        n_obst = len(case.obstacle)
        boundaries = [(a.points, n_obst + k) for k, a in enumerate(attachments)]
        boundaries += [(b.world(b.local)[:, : case.dim], n_obst + len(self.solids) + k) for k, b in enumerate(bodies)]
        cuts = [(b.depth, b.world(b.local)[:, : case.dim]) for b in bodies]
        dx = case.particles.dx if case.particles is not None else 0.0

        def couple(pids):
            fem = [Coupling(b, a, p) for b, a, p in zip(self.solids, attachments, pids)]
            laminar = case.physics.viscosity != "artificial"
            return fem + [RigidCoupling(b, p, dx, laminar) for b, p in zip(bodies, pids[len(fem):])]

        try:
            solids = [partial(inside_mesh, b.mesh) for b in self.solids]
            self.fluid = FluidSystem(case, boundaries, couple, cuts, solids) if case.fluid else None
        except ARITHMETIC as exc:
            raise Unstable(f"the fluid's first evaluation failed ({type(exc).__name__}: {exc}): its numbers leave "
                           "floating-point range; check the case's magnitudes (density, sound speed, gravity)") from None
        if self.bodies is not None and self.fluid is not None:  # bodies strike the FEM solids' boundary particles
            self.bodies.attach_solids([(c.body.name, lambda c=c: c.surface("x"), lambda c=c: c.surface("v"),
                                        c.add_contact) for c in self.fluid.movers if isinstance(c, Coupling)])
        self.couplings = self.fluid.movers if self.fluid is not None else []
        # the probes belong to the loop: they read the fluid's cell-sorted state through its cells
        self.probes = ProbeSet(case, self.fluid.derived.h, KERNELS[case.physics.kernel]) if self.fluid else None
        self.subcycle = case.coupling.subcycle
        self.case_dir = base
        self._setup_s = time.perf_counter() - t0
        self.t = 0.0
        self.steps = 0
        self.hooks: list[Callable[["Simulation"], None]] = []
        self.timing = {"fluid": 0.0, "solids": 0.0, "bodies": 0.0, "transfer": 0.0}  # wall s in each part of step()
        self.element_steps = 0  # FEM element-steps taken (sub-steps included), for the measured rate
        self.probe_columns = probe_columns(case)
        self.probe_rows: list[list[float]] = []
        self.design = self._design_tracker()
        self.dt = self._common_dt()
        self.dt_first = self.dt
        self.dt_prev = 0.0  # the last step's size
        # the output loop's place: next snapshot and probe times, snapshots written, the .pvd's entries
        self.next_vtk = case.output.interval if case.output.interval > 0 else math.inf
        self.next_probe = case.output.probe_interval
        self.n_vtk = 0
        self.pvd_entries: list[tuple[float, int, str]] = []
        self.resumed_from: dict | None = None  # t and step of the checkpoint this run continues
        self.wall_before = 0.0  # wall seconds of the runs before the resume
        self.checkpoints = {"written": 0, "write_s": 0.0, "bytes": 0, "t": None, "step": None}
        self._signal: str | None = None
        self._run_start: float | None = None  # perf_counter at the start of run()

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
            if self.bodies is not None:
                return min(self.fluid.dt_next, self.bodies.dt_motion(self.fluid.derived.h, self.case.time.cfl))
            return self.fluid.dt_next
        dts = [s.dt_next for s in self.solids]
        if self.fluid is not None:
            dts.append(self.fluid.dt_next)
        if self.bodies is not None:
            if self.fluid is not None:  # bodies sub-step their contacts; no point outruns the fluid's CFL
                d = self.fluid.derived
                dts.append(self.bodies.dt_motion(d.h, self.case.time.cfl))
            else:
                dts.append(self.bodies.dt_free(self.case.output.probe_interval))
        return min(dts) if dts else math.inf

    @property
    def dynamic(self) -> bool:
        return self.fluid is not None or self.bodies is not None or any(not s.static for s in self.solids)

    def step(self) -> None:
        """Advance every system by the common step ``self.dt`` and choose the next one."""
        try:
            self._step()
        except ARITHMETIC as exc:  # numba raises on a float division by zero; math on NaN raises
            raise Unstable(f"arithmetic failure at step {self.steps + 1}, t = {self.t:.6g} s ({type(exc).__name__}: "
                           f"{exc}): the numbers left floating-point range") from None

    def _step(self) -> None:
        dt = self.dt
        t_new = self.t + dt
        clock = time.perf_counter
        t0 = clock()
        coupled = self.fluid.coupling_state() if self.couplings else None
        for c in self.couplings:
            c.forces_to_nodes(coupled)
        t1 = clock()
        for body in self.solids:
            n = max(1, math.ceil(dt / body.dt_next * (1 - 1e-12)))
            body.step(dt, t_new, n)
            if not body.static:
                self.element_steps += n * len(body.mesh.cells)
        tb = clock()
        if self.bodies is not None:
            # the fluid kicks its particles with each force in two halves, the second in the next step: the bodies
            # take the force of the last evaluation with the same weight, (dt_prev + dt) / 2, so that the momentum
            # and angular momentum the fluid and the bodies exchange match exactly
            self.bodies.step(dt, self.t, 0.5 * (self.dt_prev + dt) / dt if self.fluid is not None else 1.0)
        self.dt_prev = dt
        t2 = clock()
        if self.couplings:
            coupled = self.fluid.coupling_state()
            for c in self.couplings:
                c.move_particles(coupled, dt)
            self.fluid.coupling_done()
        t3 = clock()
        if self.fluid is not None:
            self.fluid.step(dt, t_new)
            if self.probes.logging:
                self.probes.log(self.fluid.view(), self.fluid.cells, t_new, dt)
        t4 = clock()
        self.timing["transfer"] += (t1 - t0) + (t3 - t2)
        self.timing["solids"] += tb - t1
        self.timing["bodies"] += t2 - tb
        self.timing["fluid"] += t4 - t3
        self.t = t_new
        self.steps += 1
        self.dt = self._common_dt()
        if not self.dt >= self.case.time.dt_collapse * self.dt_first:
            f = self.fluid
            detail = f": max |v| = {f.vmax:.3g} m/s, max |a| = {f.amax:.3g} m/s^2" if f is not None else ""
            raise Unstable(
                f"time step collapsed to {self.dt:.3g} s (first dt {self.dt_first:.3g} s) at step {self.steps}, "
                f"t = {self.t:.6g} s{detail}"
            )
        for hook in self.hooks:
            hook(self)

    def sample(self) -> list[float]:
        fluid_values = self.probes.sample(self.fluid.view(), self.fluid.cells) if self.fluid is not None else []
        return sample_probes(self.t, self.case, fluid_values, self.solids, self.bodies)

    def _sample_rows(self) -> None:
        """A row of probes.csv and of design.csv at the current time."""
        self.probe_rows.append(self.sample())
        if self.design is not None:
            self.design.sample(self.t, self.fluid.view(), self.fluid.derived.rho0)

    def _design_tracker(self) -> DesignTracker | None:
        """Design numbers of every obstacle and solid of a fluid case (:mod:`sphfem.io.design`)."""
        if self.fluid is None or not (self.case.obstacle or self.solids):
            return None
        targets = [(o.name, k, np.asarray(o.min, float), np.asarray(o.max, float))
                   for k, o in enumerate(self.case.obstacle)]
        n_obst = len(self.case.obstacle)
        for k, b in enumerate(self.solids):
            pts = b.mesh.points
            targets.append((b.name, n_obst + k, pts.min(axis=0), pts.max(axis=0)))
        d = self.fluid.derived
        return DesignTracker(d.dim, d.dx, d.h, targets, self.case.tank.size)

    def design_numbers(self) -> dict:
        if self.design is None:
            return {}
        targets = {name: (float(hi[1] - lo[1]) if self.case.dim == 3 else 1.0, [f[2] for f in faces])
                   for (name, _, lo, hi), faces in zip(self.design.targets, self.design.faces)}
        return design_numbers(self.case, self.design.columns, self.design.rows, self.probe_columns, self.probe_rows,
                              targets)

    # -- checkpoint and resume -----------------------------------------------------------------------
    def checkpoint_tree(self) -> dict:
        """The state of every system and of the output loop (:mod:`sphfem.io.checkpoint`)."""
        out = self.case.output
        rows = np.array(self.probe_rows, dtype=np.float64).reshape(len(self.probe_rows), len(self.probe_columns))
        loop = {"t": self.t, "steps": self.steps, "dt": self.dt, "dt_first": self.dt_first, "dt_prev": self.dt_prev,
                "next_vtk": self.next_vtk, "next_probe": self.next_probe, "n_vtk": self.n_vtk,
                "interval": out.interval, "probe_interval": out.probe_interval,
                "probe_columns": ",".join(self.probe_columns), "probe_rows": rows,
                "pvd_times": np.array([e[0] for e in self.pvd_entries], dtype=np.float64),
                "pvd_parts": np.array([e[1] for e in self.pvd_entries], dtype=np.int64),
                "pvd_files": "\n".join(e[2] for e in self.pvd_entries),
                "wall_s": self.wall_before + self._wall_now(), "timing": dict(self.timing)}
        tree = {"loop": loop, "solids": {str(k): b.checkpoint() for k, b in enumerate(self.solids)}}
        if self.bodies is not None:
            tree["bodies"] = self.bodies.checkpoint()
        if self.fluid is not None:
            tree["fluid"] = self.fluid.checkpoint()
        if self.design is not None:
            tree["design"] = self.design.checkpoint()
        if self.probes is not None:
            tree["probes"] = self.probes.checkpoint()
        return tree

    def _wall_now(self) -> float:
        return time.perf_counter() - self._run_start if self._run_start is not None else 0.0

    def write_checkpoint(self) -> Path:
        """Write ``checkpoint.h5`` into the run folder (atomically) and flush the probes; returns its path."""
        if self.out_dir is None:
            raise OutputError("a checkpoint needs a run folder (out_dir)")
        t0 = time.perf_counter()
        self._write_probes()
        meta = {"sphfem_version": __version__, "git": _git_hash(), "t": self.t, "step": self.steps,
                "case": json.dumps(self.case.model_dump(mode="json")), "case_toml": self.resolved_case_toml(),
                "case_dir": str(self.case_dir.resolve()) if self.case_dir is not None else "",
                "threads": nb.get_num_threads(), "written": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
        path = self.out_dir / checkpoint.FILE
        size = checkpoint.write_checkpoint(path, self.checkpoint_tree(), meta)
        self.checkpoints.update(written=self.checkpoints["written"] + 1, bytes=size, t=self.t, step=self.steps,
                                write_s=self.checkpoints["write_s"] + time.perf_counter() - t0)
        return path

    def restore(self, tree: dict) -> None:
        """Put back a :meth:`checkpoint_tree` of a simulation built from the same case (physics unchanged)."""
        loop = tree["loop"]
        if loop["probe_columns"] != ",".join(self.probe_columns):
            raise CaseError("probe: the probes differ from the checkpoint's; a resumed run keeps its probes")
        for k, body in enumerate(self.solids):
            body.restore(tree["solids"][str(k)], f"solid[{k}]")
        if self.bodies is not None:
            self.bodies.restore(tree["bodies"])
        if self.fluid is not None:
            self.fluid.restore(tree["fluid"])
        if self.design is not None:
            self.design.restore(tree["design"])
        if self.probes is not None:
            self.probes.restore(tree["probes"])
        self.t, self.steps, self.dt, self.dt_first = loop["t"], loop["steps"], loop["dt"], loop["dt_first"]
        self.dt_prev = loop.get("dt_prev", 0.0)
        self.next_vtk, self.next_probe, self.n_vtk = loop["next_vtk"], loop["next_probe"], loop["n_vtk"]
        out = self.case.output
        if out.interval != loop["interval"]:  # output intervals may change on resume: count from now
            self.next_vtk = self.t + out.interval if out.interval > 0 else math.inf
        if out.probe_interval != loop["probe_interval"]:
            self.next_probe = self.t + out.probe_interval
        self.probe_rows = [[float(v) for v in row] for row in loop["probe_rows"]]
        files = loop["pvd_files"].split("\n") if loop["pvd_files"] else []
        self.pvd_entries = [(float(t), int(p), f) for t, p, f in zip(loop["pvd_times"], loop["pvd_parts"], files)]
        self.timing.update({k: float(v) for k, v in loop["timing"].items()})  # (a checkpoint may predate a key)
        self.wall_before = loop["wall_s"]
        self.resumed_from = {"t": self.t, "step": self.steps}

    @classmethod
    def resume(cls, run_dir: str | Path, case: Case | None = None, overrides: list[str] | None = None) -> "Simulation":
        """The run in ``run_dir``, rebuilt from its newest checkpoint, ready to ``run()`` on.

        ``case``: the case to go on with (``sphfem run CASE --resume``); default the checkpoint's own, with
        ``overrides`` (``--set``). Refuses (:class:`CaseError`) a case whose physics differs from the checkpoint's:
        only the keys of :data:`RESUMABLE` may change (raise ``time.end`` to extend a run).
        """
        run_dir = Path(run_dir)
        try:
            tree, meta = checkpoint.read_checkpoint(run_dir / checkpoint.FILE)
        except checkpoint.CheckpointError as exc:
            raise CaseError(str(exc)) from None
        saved = json.loads(meta["case"])
        if case is None:
            case = load_case(copy.deepcopy(saved), overrides)
        # a key the checkpoint's case lacks was added to sphfem after it was written: that run had its default
        changes = case_changes(load_case(copy.deepcopy(saved)).model_dump(mode="json"), case.model_dump(mode="json"))
        if changes:
            key, old, new = changes[0]
            raise CaseError(f"{key} = {new!r}: the checkpoint in {run_dir} was run with {old!r}; a resumed run may "
                            "change only time.end, time.max_steps, time.dt_collapse, time.max_removed, title, "
                            "output.* and compute.* (start a new run in another folder to change the physics)")
        sim = cls(case, run_dir, meta["case_dir"] or None)
        sim.restore(tree)
        return sim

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
        for body in self.bodies.bodies if self.bodies is not None else []:
            name, points, point_data, cells = body.part()
            fname = f"{name}_{index:05d}.vtu"
            write_vtu(pvd.folder / fname, points, point_data, cells)
            files.append(fname)
        pvd.add(self.t, files)

    def _write_probes(self) -> None:
        if self.out_dir is not None:
            write_text(self.out_dir / "probes.csv", probes_csv(self.probe_columns, self.probe_rows))
            if self.design is not None:
                write_text(self.out_dir / "design.csv", probes_csv(self.design.columns, self.design.rows))

    def _record_rates(self, summary: dict) -> None:
        threads = nb.get_num_threads()
        if self.fluid is not None:
            rates.record(rates.sph_key(self.case.dim, threads), summary["particle_steps_per_s"])
        if self.element_steps and self.timing["solids"] > 0:
            rates.record(rates.fem_key(threads), self.element_steps / self.timing["solids"])

    def summary(self, status: str, wall_s: float, compile_s: float, loop_s: float, loop_steps: int) -> dict:
        n = self.fluid.view().n if self.fluid is not None else sum(len(b.mesh.points) for b in self.solids) + (
            len(self.bodies.bodies) if self.bodies is not None else 0)
        rate = n * loop_steps / loop_s if loop_s > 0 and loop_steps > 0 else 0.0
        out = {"status": status}
        if self.fluid is not None:
            out.update(self.fluid.summary())
        else:
            out.update(n_fluid=0, n_boundary=0, removed_particles=0)
        out.update({
            "design": self.design_numbers(),
            "solids": {b.name: {"nodes": len(b.mesh.points), "elements": len(b.mesh.cells),
                                "element": b.mesh.element.name} for b in self.solids},
            "bodies": {b.name: {"mass": b.mass, "particles": len(b.local), "contact_points": len(b.contact_local),
                                "position": b.c[: b.dim].tolist(), "velocity": b.v[: b.dim].tolist()}
                       for b in (self.bodies.bodies if self.bodies is not None else [])},
            "body_substeps": self.bodies.substeps if self.bodies is not None else 0,
            "steps": self.steps,
            "t_end": self.t,
            "dt_first": self.dt_first,
            "wall_s": wall_s,
            "wall_s_total": self.wall_before + wall_s,
            "resumed_from": self.resumed_from,
            "checkpoint": dict(self.checkpoints),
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
            "device": device_label(self.case),
            "precision": self.case.compute.precision,
        })
        return out

    def _catch_signals(self) -> dict:
        """Ctrl-C and SIGTERM end the run after the step under way (then a checkpoint); a second Ctrl-C at once."""
        if threading.current_thread() is not threading.main_thread():
            return {}

        def handler(signum, frame):
            if self._signal is not None and signum == signal.SIGINT:
                raise KeyboardInterrupt
            self._signal = signal.Signals(signum).name

        return {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}

    def _start_output(self) -> PvdSeries | None:
        out = self.out_dir
        try:
            out.mkdir(parents=True, exist_ok=True)
            write_text(out / "case.resolved.toml", self.resolved_case_toml())
            return PvdSeries(out / "vtk", entries=self.pvd_entries) if self.case.output.vtk else None
        except OSError as exc:
            raise OutputError(f"cannot write the run folder {out}: {exc.strerror or exc}") from None

    def run(self, progress: bool = False, echo: Callable[[str], None] | None = None) -> dict:
        """Run to ``time.end`` (or ``time.max_steps``), writing the run folder. Returns the summary.

        A resumed simulation (:meth:`resume`) goes on from its checkpoint and rewrites probes.csv and the .pvd
        with the rows and snapshots up to the checkpoint followed by the new ones.
        """
        case = self.case
        out = self.out_dir
        pvd = self._start_output() if out is not None else None
        t_end = case.time.end if self.dynamic else 0.0
        interval = case.output.interval
        if self.resumed_from is None:
            self._sample_rows()
            if pvd is not None:
                self._snapshot(pvd, 0)
            self.n_vtk = 1
        every = case.output.checkpoint_interval if out is not None else 0.0
        bar = None
        if progress and self.dynamic:
            from tqdm import tqdm

            bar = tqdm(total=t_end, initial=min(self.t, t_end), unit="s", unit_scale=False, dynamic_ncols=True,
                       bar_format="{l_bar}{bar}| t={n:.4f}/{total:.4g} s [{elapsed}<{remaining}{postfix}]")
        status = "completed"
        whole = True  # the state is that of a finished step (a checkpoint of it is good)
        start = time.perf_counter()
        self._run_start = start
        first_step_s = 0.0
        loop_start = start
        last_refresh = last_checkpoint = start
        steps_at_loop = self.steps
        first = self.steps + 1
        self._signal = None
        handlers = self._catch_signals()
        try:
            while self.t < t_end * (1 - 1e-12) and (case.time.max_steps == 0 or self.steps < case.time.max_steps):
                if t_end - self.t <= 1.01 * self.dt:  # land on time.end: the last step is stretched by at most
                    self.dt = t_end - self.t  # 1 % or cut short, never a sliver and never past the end
                t0 = time.perf_counter()
                whole = False
                self.step()
                if self.steps == first:
                    first_step_s = time.perf_counter() - t0
                    loop_start = time.perf_counter()
                    steps_at_loop = self.steps
                if self.t >= self.next_probe - 1e-12:
                    self._sample_rows()
                    step = case.output.probe_interval
                    self.next_probe += step * (math.floor((self.t - self.next_probe) / step) + 1)
                if self.t >= self.next_vtk - 1e-12:
                    if pvd is not None:
                        self._snapshot(pvd, self.n_vtk)
                        self.n_vtk += 1
                    self._write_probes()
                    self.next_vtk += interval
                whole = True
                if self._signal is not None:
                    status = f"interrupted ({self._signal}) at t = {self.t:.6g} s"
                    break
                if every > 0 and time.perf_counter() - last_checkpoint >= every:
                    self.write_checkpoint()
                    last_checkpoint = time.perf_counter()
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
            whole = False  # the last checkpoint is the last good state
        except OSError as exc:
            status = _output_failed(exc, out)
            whole = False
        finally:
            for sig, old in handlers.items():
                signal.signal(sig, old)
            if bar is not None:
                bar.n = min(self.t, t_end)
                bar.close()
        wall = time.perf_counter() - start
        loop_s = time.perf_counter() - loop_start
        loop_steps = self.steps - steps_at_loop
        typical = loop_s / loop_steps if loop_steps > 0 else 0.0
        compile_s = max(0.0, (self._setup_s if self.resumed_from is None else 0.0) + first_step_s - 2 * typical)
        try:
            if out is not None and whole:
                self.write_checkpoint()  # before the last row and snapshot: a resumed run continues the loop
            if status == "completed":
                if self.probe_rows[-1][0] < self.t:
                    self._sample_rows()
                if pvd is not None and pvd.entries[-1][0] < self.t:
                    self._snapshot(pvd, self.n_vtk)
        except OSError as exc:
            status = _output_failed(exc, out)
        summary = self.summary(status, wall, compile_s, loop_s, loop_steps)
        if loop_steps >= 100:
            self._record_rates(summary)
        if out is not None:
            try:
                self._write_probes()
                write_json(out / "summary.json", summary)
            except OSError as exc:
                summary["status"] = status = _output_failed(exc, out)
        if echo is not None:
            echo(f"{status}: {self.steps} steps to t = {self.t:.4g} s in {wall:.1f} s "
                 f"({summary['particle_steps_per_s']:.3g} particle-steps/s)")
        return summary


def _output_failed(exc: OSError, out: Path | None) -> str:
    """The run's status when a write fails: the system's reason and the file (or the run folder)."""
    return f"output failed: {exc.strerror or exc} ({getattr(exc, 'filename', None) or out})"


def check_device(case: Case) -> None:
    """Refuse compute.device = 'cuda' (one line) where no GPU, driver or numba-cuda is there, and for a case without
    fluid (the GPU backend steps the fluid)."""
    if case.compute.device == "cpu":
        return
    if not case.fluid:
        raise CaseError("compute.device = 'cuda': the case has no [[fluid]]; the GPU backend steps the fluid "
                        "(use 'cpu')")
    from .sph.gpu import unavailable

    problem = unavailable()
    if problem is not None:
        raise CaseError(f"compute.device = 'cuda': {problem}; use 'cpu' or run on a machine with an NVIDIA GPU")


def device_label(case: Case) -> str:
    """'cpu', or the name of the GPU the case runs on."""
    if case.compute.device == "cpu":
        return "cpu"
    from .sph.gpu import device_name

    return device_name()


def _threading_layer() -> str:
    try:
        return nb.threading_layer()
    except ValueError:
        return "not initialised"
