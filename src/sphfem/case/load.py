"""Case loading: TOML -> ``--set`` overrides -> schema validation -> geometric checks.

Every problem becomes a :class:`CaseError` whose message is one line naming the key, the value and what is
allowed; the command line prints it and exits with status 2.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import tomli_w
from pydantic import ValidationError

from .schema import Case


class CaseError(Exception):
    """A bad case file or parameter; the message is one line."""


def _loc(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def _describe(err: dict) -> str:
    # pydantic puts the union member or function name in the location; drop those parts
    loc = tuple(p for p in err["loc"] if not (isinstance(p, str) and ("[" in p or p.startswith("function-"))))
    key = _loc(loc) or "case"
    kind = err["type"]
    value = err.get("input")
    if kind == "extra_forbidden":
        tables = value if isinstance(value, list) else [value]
        what = "section" if value and all(isinstance(v, dict) for v in tables) else "key"
        return f"{key}: unknown {what}; see docs/case-reference.md for the keys allowed"
    if kind == "missing":
        what = "section" if key.count(".") == 0 and key in Case.model_fields and key not in ("dim", "title") else "key"
        return f"{key}: missing {what}"
    msg = err["msg"].removeprefix("Value error, ")
    if kind == "value_error":
        return f"{key}: {msg}" if key != "case" else msg
    return f"{key} = {value!r}: {msg}"


def parse_value(text: str) -> Any:
    """A ``--set`` value is read as a TOML value (``0.2``, ``true``, ``[1, 2]``, ``"tait"``); bare words are strings."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def apply_overrides(data: dict, overrides: list[str]) -> dict:
    """Apply ``KEY=VALUE`` overrides in place; KEY is dotted, list items by index (``probe.0.position``)."""
    for item in overrides:
        if "=" not in item:
            raise CaseError(f"--set {item!r}: expected KEY=VALUE, e.g. --set time.end=0.2")
        key, text = item.split("=", 1)
        parts = key.strip().split(".")
        node: Any = data
        for k, part in enumerate(parts[:-1]):
            if isinstance(node, list):
                if not part.isdigit() or int(part) >= len(node):
                    raise CaseError(f"--set {key}: {'.'.join(parts[:k])} has {len(node)} entries, not index {part!r}")
                node = node[int(part)]
            else:
                node = node.setdefault(part, {})
            if not isinstance(node, dict | list):
                raise CaseError(f"--set {key}: {'.'.join(parts[:k + 1])} is a value, not a section")
        last = parts[-1]
        if isinstance(node, list):
            if not last.isdigit() or int(last) >= len(node):
                raise CaseError(f"--set {key}: index {last!r} out of range (list of {len(node)})")
            node[int(last)] = parse_value(text.strip())
        else:
            node[last] = parse_value(text.strip())
    return data


def load_case(source: str | Path | dict, overrides: list[str] | None = None) -> Case:
    """Read a case from a TOML path, TOML text (``str`` containing a newline) or a dict; validate it fully."""
    if isinstance(source, dict):
        data = source
    else:
        text = str(source)
        if "\n" not in text:
            path = Path(text)
            try:
                text = path.read_text()
            except OSError as exc:
                raise CaseError(f"{path}: cannot read the case file ({exc.strerror})") from None
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise CaseError(f"invalid TOML: {exc}") from None
    data = apply_overrides(data, overrides or [])
    try:
        case = Case.model_validate(data)
    except ValidationError as exc:
        raise CaseError(_describe(exc.errors()[0])) from None
    check_geometry(case)
    return case


def _boxes_overlap(a0, a1, b0, b1, tol) -> bool:
    return all(x0 < y1 - tol and y0 < x1 - tol for x0, x1, y0, y1 in zip(a0, a1, b0, b1))


def _solid_box(sol):
    """Box of a rectangle / box solid mesh."""
    m = sol.mesh
    if m.kind in ("rectangle", "box"):
        return m.min, m.max
    return None, None  # polygons (not convex in general) and files: checked against the mesh at build


def check_geometry(case: Case) -> None:
    """Checks that need more than one key: boxes inside the tank, no fluid in an obstacle, probe references."""
    solid_names = [b.name for b in case.solid]
    for n in solid_names:
        if solid_names.count(n) > 1:
            raise CaseError(f"solid.name = {n!r}: used twice; names must be unique")
    for k, pr in enumerate(case.probe):
        if pr.kind in ("displacement", "von_mises_max", "reaction"):
            if pr.solid not in solid_names:
                raise CaseError(f"probe[{k}].solid = {pr.solid!r}: no such solid (have {solid_names})")
        elif not case.fluid:
            raise CaseError(f"probe[{k}].kind = {pr.kind!r}: a fluid probe in a case without fluid")
    if case.tank is None:
        return
    dx = case.particles.dx
    size = case.tank.size
    tol = 1e-9 * max(size)
    tank = " x ".join(f"[0, {s:g}]" for s in size)
    per = case.tank.periodic or [False] * case.dim
    if per[-1]:
        raise CaseError(f"tank.periodic = {per}: the vertical axis cannot be periodic")
    h = case.h_over_dx * dx
    for k, (L, p) in enumerate(zip(size, per)):
        if p and abs(L / dx - round(L / dx)) > 1e-6 * L / dx:
            raise CaseError(f"tank.size[{k}] = {L}: a periodic length must be a multiple of dx = {dx:g}")
        if p and L < 6 * h * (1 + 1e-9):
            raise CaseError(f"tank.size[{k}] = {L}: a periodic length must be at least 6 h = {6 * h:g}")
    if case.tank.lid_velocity is not None and not case.tank.lid:
        raise CaseError("tank.lid_velocity: needs tank.lid = true")
    for k, s in enumerate(size):
        if s <= 0:
            raise CaseError(f"tank.size[{k}] = {s}: must be > 0")
        if s < 2 * dx:
            raise CaseError(f"tank.size[{k}] = {s}: smaller than 2 dx = {2 * dx:g}; use a finer particles.dx")
    boxes = [(f"fluid[{k}]", b.min, b.max) for k, b in enumerate(case.fluid)]
    boxes += [(f"obstacle[{k}]", o.min, o.max) for k, o in enumerate(case.obstacle)]
    for key, lo, hi in boxes:
        for a in range(case.dim):
            if hi[a] - lo[a] < dx - tol:
                raise CaseError(f"{key}: extent {hi[a] - lo[a]:g} m along axis {a} is below dx = {dx:g} (min {lo}, max {hi})")
            if lo[a] < -tol or hi[a] > size[a] + tol:
                raise CaseError(f"{key}: box min {lo}, max {hi} lies outside the tank {tank}")
    for k, b in enumerate(case.fluid):
        for m, o in enumerate(case.obstacle):
            if _boxes_overlap(b.min, b.max, o.min, o.max, tol):
                raise CaseError(f"fluid[{k}] ({b.name}) overlaps obstacle[{m}] ({o.name}); fluid may only touch it")
    for k, b in enumerate(case.fluid):
        for m, sol in enumerate(case.solid):
            lo, hi = _solid_box(sol)
            if lo is not None and _boxes_overlap(b.min, b.max, lo, hi, tol):
                raise CaseError(f"fluid[{k}] ({b.name}) overlaps solid[{m}] ({sol.name}); fluid may only touch it")
    names = [o.name for o in case.obstacle]
    for n in names:
        if names.count(n) > 1:
            raise CaseError(f"obstacle.name = {n!r}: used twice; names must be unique")
    probe_names = [p.name for p in case.probe]
    for k, pr in enumerate(case.probe):
        if probe_names.count(pr.name) > 1 or pr.name == "t":
            raise CaseError(f"probe[{k}].name = {pr.name!r}: must be unique and not 't'")
        if pr.kind == "force" and pr.obstacle not in names and pr.solid not in solid_names:
            raise CaseError(f"probe[{k}]: 'force' needs obstacle = one of {names} or solid = one of {solid_names}")
        if pr.position is not None and pr.kind in ("pressure", "height"):
            for a, x in enumerate(pr.position):
                if not (-tol <= x <= size[a] + tol):
                    raise CaseError(f"probe[{k}].position = {pr.position}: outside the tank {tank}")
    lo, hi = case.physics.density_limits
    if not 0 < lo < 1 < hi:
        raise CaseError(f"physics.density_limits = {[lo, hi]}: needs 0 < lo < 1 < hi (fractions of rho0)")
    if case.physics.rheology != "newtonian" and case.physics.viscosity != "laminar":
        raise CaseError(f"physics.rheology = {case.physics.rheology!r}: needs physics.viscosity = 'laminar'")
    if case.physics.viscosity == "laminar" and case.physics.nu <= 0 and case.physics.rheology in ("newtonian", "bingham"):
        raise CaseError(f"physics.nu = {case.physics.nu}: must be > 0 with viscosity = 'laminar'")


def resolved_toml(case: Case, extra: dict | None = None) -> str:
    """The case with every default filled in (None values are written as their resolved numbers by the caller)."""
    data = case.model_dump(exclude_none=True)
    if extra:
        for section, values in extra.items():
            data.setdefault(section, {}).update(values)
    return tomli_w.dumps(data)
