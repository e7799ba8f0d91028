"""Command line: ``sphfem run | resume | check | report | sweep | validate | bench``. Parsing and printing only;
the physics lives elsewhere.

Exit status: 0 done (validate: every target met; 1: some not met), 2 bad input (one line on stderr), 3 the run
went unstable, 4 the output could not be written (unwritable folder, full disk, a folder holding other results),
70 an internal error (a bug: please report it; ``SPHFEM_TRACEBACK=1`` shows the traceback), 130 interrupted
(Ctrl-C), 143 terminated (SIGTERM).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import sys
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np

from . import __version__
from .case.load import CaseError, load_case
from .errors import OutputError, Unstable

# what a run writes into its folder (``--overwrite`` removes these first, and only these)
RESULTS = ("case.resolved.toml", "summary.json", "probes.csv", "design.csv", "checkpoint.h5", "vtk", "report")


def _err(msg: str) -> int:
    print(f"sphfem: error: {msg}", file=sys.stderr)
    return 2


def _demo_text() -> str:
    return resources.files("sphfem").joinpath("demo.toml").read_text()


def _load(path: str | None, overrides: list[str]):
    source = _demo_text() if path is None else path
    return load_case(source, overrides)


def _out_dir(path: str | None, case_path: str | None) -> Path:
    if path is not None:
        return Path(path)
    stem = Path(case_path).stem if case_path else "demo"
    out = Path("runs") / stem
    k = 2
    while out.exists() and any(out.iterdir()):
        out = Path("runs") / f"{stem}-{k}"
        k += 1
    return out


def _held_results(out: Path) -> list[str]:
    return [name for name in RESULTS if (out / name).exists()]


def _title_of(out: Path) -> str:
    try:
        return repr(tomllib.loads((out / "case.resolved.toml").read_text()).get("title", "?"))
    except (OSError, ValueError):
        return "another run"


def _prepare_out(out: Path, overwrite: bool) -> None:
    """Refuse a folder holding a run's results unless ``overwrite`` (then remove those results, nothing else)."""
    if out.exists() and not out.is_dir():
        raise OutputError(f"--out {out}: is a file, not a folder")
    held = _held_results(out) if out.is_dir() else []
    if not held:
        return
    if not overwrite:
        raise OutputError(f"--out {out}: holds the results of {_title_of(out)} ({', '.join(held)}); use --overwrite "
                          "to replace them, --resume to continue that run, or another folder")
    try:
        for name in held:
            path = out / name
            shutil.rmtree(path) if path.is_dir() else path.unlink()
    except OSError as exc:
        raise OutputError(f"--overwrite: cannot remove {exc.filename}: {exc.strerror}") from None


def _run(sim, out: Path, quiet: bool) -> int:
    summary = sim.run(progress=not quiet, echo=lambda s: print(f"sphfem: {s}", file=sys.stderr))
    status = summary["status"]
    if status.startswith("unstable"):
        print(f"sphfem: run stopped: {status}; the last good output is kept in {out}", file=sys.stderr)
        return 3
    if status.startswith("output failed"):
        print(f"sphfem: error: {status}; the last good files are kept", file=sys.stderr)
        return 4
    if status.startswith("interrupted"):
        if sim.checkpoints["t"] is not None:
            print(f"sphfem: checkpoint at t = {sim.checkpoints['t']:.6g} s; go on with: sphfem resume {out}",
                  file=sys.stderr)
        return 143 if "SIGTERM" in status else 130
    return 0


def _say_if_compiling(precision: str = "float64") -> None:
    from .sph.terms import pair_pass_compiled

    if not pair_pass_compiled(precision):
        print("sphfem: compiling the kernels for this machine (the first run after an install or an upgrade: about "
              "20 s on 2 cores, more with elastic bodies; later runs load them from numba's cache)", file=sys.stderr)


def _with_device(args) -> list[str]:
    """The --set overrides, with --device as compute.device."""
    return args.set + ([f'compute.device="{args.device}"'] if args.device else [])


def cmd_run(args) -> int:
    case = _load(args.case, _with_device(args))
    out = _out_dir(args.out, args.case)
    from .simulation import Simulation, check_device

    check_device(case)  # before the folder is made
    if args.resume:
        if args.overwrite:
            return _err("--resume and --overwrite: choose one")
        _say_if_compiling(case.compute.precision)
        sim = Simulation.resume(out, case=case)
        print(f"sphfem: {case.title}: resuming {out} at t = {sim.t:.6g} s (step {sim.steps})", file=sys.stderr)
        return _run(sim, out, args.quiet)
    _prepare_out(out, args.overwrite)
    print(f"sphfem: {case.title} -> {out}", file=sys.stderr)
    for line in _material_lines(case):
        print(f"sphfem: material {line}", file=sys.stderr)
    _say_if_compiling(case.compute.precision)
    sim = Simulation(case, out, Path(args.case).parent if args.case else None)
    return _run(sim, out, args.quiet)


def cmd_resume(args) -> int:
    from .simulation import Simulation

    out = Path(args.run_dir)
    _say_if_compiling()
    sim = Simulation.resume(out, overrides=_with_device(args))
    if sim.t >= sim.case.time.end * (1 - 1e-12):
        print(f"sphfem: {out} already reached time.end = {sim.case.time.end:g} s; extend it with "
              f"--set time.end=...", file=sys.stderr)
    print(f"sphfem: {sim.case.title}: resuming {out} at t = {sim.t:.6g} s (step {sim.steps})", file=sys.stderr)
    return _run(sim, out, args.quiet)


def _pressure_lines(case) -> list[str]:
    """What each pressure probe reads (the default depends on where it stands)."""
    from .io.sensors import reading_of

    out = []
    for pr in case.probe:
        if pr.kind != "pressure":
            continue
        what = "the wall's load" if reading_of(case, pr) == "wall" else "the fluid's pressure"
        width = pr.diameter if pr.diameter is not None else pr.size
        face = f" on a {width:g} m face" if width is not None else " at the point"
        logger = f", {pr.sampling:g} Hz" if pr.sampling is not None else ""
        out.append(f"{pr.name}: {what}{face}{logger}")
    return out


def _material_lines(case) -> list[str]:
    """The materials in use, a debris mixture with its class (Ren & Shu 2020)."""
    from .sph.materials import resolve_materials, used_phases

    materials = resolve_materials(case)
    return [materials[k].describe() for k in used_phases(case)] if case.fluid else []


def cmd_check(args) -> int:
    case = _load(args.case, args.set)
    from .budget import GiB, check_memory
    from .fem.body import SolidBody
    from .geometry.terrain import load_terrain
    from .sph.system import build_particles, first_dt

    need = check_memory(case)
    lines: list[str] = []
    lines.append(f"case        {case.title}")
    lines.append(f"dimension   {case.dim}-D")
    dts = []
    particles = 0
    elements = []  # (elements, stable dt) of each dynamic solid
    if case.fluid:
        state, d = build_particles(case)
        n_fluid = int(state.fluid.sum())
        ph = case.physics
        dts.append(first_dt(case))
        particles = state.n
        lines.append(f"particles   {state.n} ({n_fluid} fluid, {state.n - n_fluid} boundary)")
        lines.append(f"dx, h       {d.dx:.6g} m, {d.h:.6g} m, {case.lattice} lattice")
        lines.append(f"c0          {d.c0:.6g} m/s")
        lines.append(f"scheme      {ph.resolved_scheme}, shifting {'on' if ph.resolved_shifting else 'off'}, "
                     f"walls {ph.wall_pressure}"
                     + (f" (density diffusion {ph.wall_diffusion:g})" if ph.wall_diffusion else ""))
        if case.compute.device == "cuda":
            from .sph.gpu import unavailable

            problem = unavailable()
            lines.append(f"device      cuda ({'available' if problem is None else 'not here: ' + problem})")
        if case.compute.precision != "float64":
            lines.append(f"precision   {case.compute.precision} pair pass (state and integration float64)")
        if case.tank.slope:
            g = case.gravity
            lines.append(f"slope       {case.tank.slope:g} degrees: gravity in the channel frame "
                         f"[{', '.join(f'{v:.4g}' for v in g)}] m/s^2")
        if case.terrain is not None:
            t = load_terrain(case.terrain)
            lines.append(f"terrain     {Path(case.terrain.path).name}: {t.x.size} x {t.y.size} cells, elevations "
                         f"{float(t.z.min()):.4g} .. {float(t.z.max()):.4g} m in the case frame")
        for o in case.obstacle:
            if o.shape != "box":
                lines.append(f"obstacle    {o.name}: {o.shape}, bounds {[round(v, 6) for v in o.min]} .. "
                             f"{[round(v, 6) for v in o.max]} m")
        lines += [f"material    {line}" for line in _material_lines(case)]
        for src in case.source:
            lines.append(f"source      {src.name}: {src.kind}")
        lines += [f"probe       {line}" for line in _pressure_lines(case)]
    base = Path(args.case).parent if args.case else None
    subcycle = bool(case.fluid) and case.coupling.subcycle
    for k, spec in enumerate(case.solid):
        body = SolidBody(case, k, base, dts[0] if case.fluid else None)
        if not body.static and not subcycle:
            dts.append(body.dt_next)
        if not body.static:
            elements.append((len(body.mesh.cells), body.dt_next))
        step = "static" if body.static else f"dynamic, stable dt {body.dt_next:.4g} s"
        if subcycle and dts:
            step += f", ~{math.ceil(dts[0] / body.dt_next)} sub-steps per fluid step"
        lines.append(f"solid       {spec.name}: {len(body.mesh.points)} nodes, {len(body.mesh.cells)} {spec.element} "
                     f"elements, {step}")
    if case.body:
        from .rigid.system import BodySystem

        system = BodySystem(case, dts[0] if case.fluid else None)  # the case's checks made its contact laws
        for b in system.bodies:
            mass = "kinematic" if b.kinematic else f"mass {b.mass:.4g} kg{'/m' if case.dim == 2 else ''}"
            lines.append(f"body        {b.name}: {b.spec.shape}, {b.motion}, {mass}, {len(b.local)} particles, "
                         f"{len(b.contact_local)} contact points")
        if not case.fluid:
            dts.append(system.dt_free(case.output.probe_interval))
    lines.append(f"memory      ~{need / GiB:.2g} GiB")
    if dts:
        dt = min(dts)
        steps = case.time.end / dt
        lines.append(f"first dt    {dt:.4g} s  (~{steps:.0f} steps to t = {case.time.end:g} s)")
        lines.append(_estimate(case, steps, dt, particles, elements))
    print("\n".join(lines))
    return 0


def _estimate(case, steps: float, dt: float, particles: int, elements: list[tuple[int, float]]) -> str:
    """The run time from the rates measured on this machine (:mod:`sphfem.rates`), FEM sub-steps included."""
    import numba

    from . import rates

    known = rates.load()
    threads = numba.get_num_threads()
    sph = known.get(rates.sph_key(case.dim, threads))
    fem = known.get(rates.fem_key(threads))
    # each body takes ceil(dt / dt_body) sub-steps per common step
    element_steps = steps * sum(n * math.ceil(dt / d * (1 - 1e-12)) for n, d in elements)
    seconds = steps * particles / (sph or rates.ASSUMED_RATE) + element_steps / (fem or rates.ASSUMED_FEM_RATE)
    parts = []
    if particles:
        parts.append(f"{sph or rates.ASSUMED_RATE:.3g} particle-steps/s " + ("measured" if sph else "assumed"))
    if elements:
        parts.append(f"{element_steps:.3g} FEM element-steps at {fem or rates.ASSUMED_FEM_RATE:.3g}/s "
                     + ("measured" if fem else "assumed"))
    note = "" if (sph or not particles) and (fem or not elements) else \
        "; no run measured on this machine yet: a run or `sphfem bench` measures it"
    return f"estimate    ~{seconds:.0f} s ({', '.join(parts)} at {threads} threads{note})"


def cmd_report(args) -> int:
    from .results.report import COLORS, report

    if args.color not in COLORS:
        return _err(f"--color {args.color!r}: one of {list(COLORS)}")
    times = None
    if args.times:
        try:
            times = [float(x) for x in args.times.split(",")]
        except ValueError:
            return _err(f"--times {args.times!r}: comma-separated times in s, e.g. 0.2,0.4")
    try:
        page = report(args.run_dir, times, args.color, movie=not args.no_movie, progress=not args.quiet)
    except OSError as exc:
        raise OutputError(f"cannot write the report in {args.run_dir}: {exc.strerror or exc}") from None
    print(f"sphfem: report: {page}", file=sys.stderr)
    return 0


def cmd_sweep(args) -> int:
    from .results.sweep import sweep

    if args.case is None or not Path(args.case).exists():
        return _err(f"sweep: {args.case}: no such case file")
    if not args.vary:
        return _err("sweep: give at least one --vary KEY=V1,V2,...")
    if args.ensemble < 1:
        return _err(f"--ensemble {args.ensemble}: must be >= 1")
    path = sweep(args.case, args.vary, args.zip, args.ensemble, Path(args.out) if args.out else None, args.scheduler,
                 args.workers, args.set, echo=lambda s: print(f"sphfem: {s}", file=sys.stderr))
    print(f"sphfem: sweep: {path}", file=sys.stderr)
    return 0


def cmd_validate(args) -> int:
    from .results.validate import validate

    level = "full" if args.full else "quick"
    only = args.only.split(",") if args.only else None
    ok, path = validate(level, Path(args.out) if args.out else None, only, Path(args.readme) if args.readme else None,
                        echo=lambda s: print(f"sphfem: {s}", file=sys.stderr))
    print(f"sphfem: validation report: {path} ({'every target met' if ok else 'targets not met'})", file=sys.stderr)
    return 0 if ok else 1


def cmd_bench(args) -> int:
    import numba

    from . import rates
    from .bench import bench

    try:
        result = bench(args.particles, args.steps, device=args.device, precision=args.precision)
    except ValueError as exc:
        return _err(f"--particles {args.particles}: {exc}")
    if args.device == "cpu" and args.precision == "float64":  # the run-time estimates of `sphfem check` are the CPU's
        rates.record(rates.sph_key(3, numba.get_num_threads()), result["particle_steps_per_s"])
    print(json.dumps(result))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="sphfem", description="SPH free-surface flows striking obstacles")
    p.add_argument("--version", action="version", version=f"sphfem {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run a case (the embedded demo without CASE)")
    r.add_argument("case", nargs="?", help="case file (TOML)")
    r.add_argument("--out", help="run folder (default runs/<case name>)")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a case key, e.g. time.end=0.2")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--resume", action="store_true", help="continue the run in --out from its checkpoint")
    r.add_argument("--overwrite", action="store_true", help="replace the results a folder holds")
    r.add_argument("--device", choices=("cpu", "cuda"), help="where the fluid steps (compute.device)")
    r.set_defaults(func=cmd_run)
    rs = sub.add_parser("resume", help="continue a stopped run from its newest checkpoint")
    rs.add_argument("run_dir", help="the run folder (holds checkpoint.h5)")
    rs.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="change time.end, time.max_steps or output.*, e.g. time.end=5 to extend the run")
    rs.add_argument("--quiet", action="store_true", help="no progress bar")
    rs.add_argument("--device", choices=("cpu", "cuda"), help="where the fluid steps from here (compute.device)")
    rs.set_defaults(func=cmd_resume)
    c = sub.add_parser("check", help="validate a case and print its size, h, c0, first dt and a run-time estimate")
    c.add_argument("case", nargs="?", help="case file (TOML; the demo without it)")
    c.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    c.set_defaults(func=cmd_check)
    rp = sub.add_parser("report", help="plots, pictures of the flow, an animation and index.html in RUN_DIR/report")
    rp.add_argument("run_dir", help="a run folder")
    rp.add_argument("--times", help="snapshot times to draw, comma-separated (s); default four over the run")
    rp.add_argument("--color", default="pressure", help="colour particles by pressure (default), speed or phase")
    rp.add_argument("--no-movie", action="store_true", help="no animation")
    rp.add_argument("--quiet", action="store_true", help="no progress bar")
    rp.set_defaults(func=cmd_report)
    sw = sub.add_parser("sweep", help="run variants of a case on Dask (a parameter study, an ensemble)")
    sw.add_argument("case", help="case file (TOML)")
    sw.add_argument("--vary", action="append", default=[], metavar="KEY=V1,V2,...", help="values of a case key")
    sw.add_argument("--zip", action="store_true", help="pair the --vary lists element by element, not all combinations")
    sw.add_argument("--ensemble", type=int, default=1, help="runs per variant with jittered initial particles")
    sw.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a key in every variant")
    sw.add_argument("--out", help="sweep folder (default runs/<case name>-sweep)")
    sw.add_argument("--scheduler", help="address of a Dask scheduler (default: a local cluster)")
    sw.add_argument("--workers", type=int, help="local cluster: one-thread workers (default: one per core)")
    sw.set_defaults(func=cmd_sweep)
    v = sub.add_parser("validate", help="run the validation set and judge every target (exit 0 only if all are met)")
    level = v.add_mutually_exclusive_group()
    level.add_argument("--quick", action="store_true", help="at the tests' resolution, minutes (default)")
    level.add_argument("--full", action="store_true", help="at the resolution of validation/, hours")
    v.add_argument("--only", help="comma-separated benchmark names")
    v.add_argument("--out", help="folder of the runs and the report (default runs/validate-LEVEL)")
    v.add_argument("--readme", help="rewrite the validation table of this README (between its markers)")
    v.set_defaults(func=cmd_validate)
    b = sub.add_parser("bench", help="time the SPHERIC Test 2 case; prints one JSON line")
    b.add_argument("--particles", type=int, default=150_000, help="approximate particle count (default 150000)")
    b.add_argument("--steps", type=int, default=20, help="timed steps after warm-up (default 20)")
    b.add_argument("--device", choices=("cpu", "cuda"), default="cpu", help="where the fluid steps (default cpu)")
    b.add_argument("--precision", choices=("float64", "float32"), default="float64",
                   help="arithmetic of the pair pass (compute.precision; default float64)")
    b.set_defaults(func=cmd_bench)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        # numpy's floating-point warnings are not messages for users: sphfem checks its numbers itself (NaN,
        # time step, inverted elements) and says what went wrong in one line
        with np.errstate(all="ignore"):
            rc = args.func(args)
        sys.stdout.flush()  # here, not at exit: a closed pipe is caught below
        return rc
    except CaseError as exc:
        return _err(str(exc))
    except OutputError as exc:
        print(f"sphfem: error: {exc}", file=sys.stderr)
        return 4
    except Unstable as exc:  # before the first step
        print(f"sphfem: run stopped: unstable: {exc}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("sphfem: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `sphfem check case.toml | head`: the reader left; nothing more to say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Exception as exc:  # a bug: one line, the traceback on request
        if os.environ.get("SPHFEM_TRACEBACK"):
            raise
        msg = " ".join(str(exc).split())[:300]
        print(f"sphfem: internal error: {type(exc).__name__}: {msg} (a bug: please report it with the case; "
              "SPHFEM_TRACEBACK=1 shows the traceback)", file=sys.stderr)
        return 70


if __name__ == "__main__":
    sys.exit(main())
