"""Case loading: TOML -> ``--set`` overrides -> schema validation -> geometric checks.

Every problem becomes a :class:`CaseError` whose message is one line naming the key, the value and what is
allowed; the command line prints it and exits with status 2.
"""

from __future__ import annotations

import copy
import difflib
import tomllib
import typing
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w
from pydantic import BaseModel, ValidationError

from ..geometry.shapes import ShapeError, obstacle_bounds, polygon_area
from ..geometry.terrain import TerrainError, check_cover, load_terrain
from ..io.sensors import find_face
from ..rigid.shape import as_obstacle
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


def _known_keys(loc: tuple) -> list[str]:
    """The keys allowed in the section at ``loc`` (list indices skipped), for a 'did you mean' hint."""
    model = Case
    for part in loc:
        if isinstance(part, int):
            continue
        field = model.model_fields.get(part)
        if field is None:
            return []
        inner = [a for a in _flatten(field.annotation) if isinstance(a, type) and issubclass(a, BaseModel)]
        if not inner:
            return []
        model = inner[0]
    return list(model.model_fields)


def _flatten(annotation) -> list:
    args = typing.get_args(annotation)
    return [annotation] if not args else [x for a in args for x in _flatten(a)]


def _describe(err: dict) -> str:
    # pydantic puts the union member or function name in the location; drop those parts (never the last: that is
    # the user's own key, which may hold any character, e.g. an unknown "body[1]")
    raw = err["loc"]
    loc = tuple(p for k, p in enumerate(raw) if k == len(raw) - 1
                or not (isinstance(p, str) and ("[" in p or p.startswith("function-"))))
    key = _loc(loc) or "case"
    kind = err["type"]
    value = err.get("input")
    if kind == "extra_forbidden":
        tables = value if isinstance(value, list) else [value]
        what = "section" if value and all(isinstance(v, dict) for v in tables) else "key"
        near = difflib.get_close_matches(str(loc[-1]), _known_keys(loc[:-1]), n=1, cutoff=0.6)
        hint = f"did you mean {_loc(loc[:-1] + (near[0],))!r}? " if near else ""
        return f"{key}: unknown {what}; {hint}see docs/case-reference.md for the keys allowed"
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
        data = copy.deepcopy(source)  # overrides are applied in place: the caller's dict stays as it was
    else:
        text = str(source)
        if "\n" not in text:
            path = Path(text)
            try:
                text = path.read_text()
            except OSError as exc:
                raise CaseError(f"{path}: cannot read the case file ({exc.strerror})") from None
            except UnicodeDecodeError as exc:
                raise CaseError(f"{path}: not a TOML case file (byte {exc.start} is not UTF-8 text); a mesh file "
                                "goes in [solid.mesh] path, the case is a .toml file") from None
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise CaseError(f"invalid TOML: {exc}") from None
    data = apply_overrides(data, overrides or [])
    base = Path(str(source)).parent if not isinstance(source, dict) and "\n" not in str(source) else Path.cwd()
    _resolve_paths(data, base)
    try:
        case = Case.model_validate(data)
    except ValidationError as exc:
        raise CaseError(_describe(exc.errors()[0])) from None
    check_geometry(case)
    return case


def _resolve_paths(data: dict, base: Path) -> None:
    """The terrain's raster and obstacles' STL paths relative to the case file's folder become absolute (the
    resolved case then runs from anywhere)."""
    terrain = data.get("terrain")
    if isinstance(terrain, dict) and isinstance(terrain.get("path"), str) and not Path(terrain["path"]).is_absolute():
        terrain["path"] = str((base / terrain["path"]).resolve())
    for section in ("obstacle", "body", "fluid"):
        items = data.get(section)
        if not isinstance(items, list):
            continue
        for o in items:
            if isinstance(o, dict) and isinstance(o.get("path"), str) and not Path(o["path"]).is_absolute():
                o["path"] = str((base / o["path"]).resolve())


def _own_keys(where: str, what: str, item, only: dict[str, str]) -> None:
    """Keys that belong to another shape (``only``: key -> its shape; ``scale``: STL) are errors."""
    for key, shape in only.items():
        if getattr(item, key) is not None and item.shape != shape:
            raise CaseError(f"{where}.{key}: only with shape = {shape!r} (this {what} is {item.shape!r})")
    if item.scale != 1.0 and item.shape != "stl":
        raise CaseError(f"{where}.scale = {item.scale}: only with shape = 'stl' (this {what} is {item.shape!r})")


def _obstacle_shapes(case: Case, tol: float) -> None:
    """Keys that belong to other shapes are errors; a polygon's or STL surface's bounding box becomes min / max
    (of obstacles and of fluid blocks)."""
    only = {"vertices": "polygon", "path": "stl", "rotate": "stl", "translate": "stl"}
    items = [(f"obstacle[{k}]", "obstacle", o) for k, o in enumerate(case.obstacle)]
    items += [(f"fluid[{k}]", "fluid block", b) for k, b in enumerate(case.fluid)]
    for where, what, o in items:
        _own_keys(where, what, o, only)
        if o.shape not in ("polygon", "stl"):
            continue
        if o.shape == "polygon":
            v = np.asarray(o.vertices, dtype=float)
            edges = np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1)
            if edges.min() <= tol or polygon_area(v) <= tol * float(edges.max()):
                raise CaseError(f"{where}.vertices = {o.vertices}: a repeated corner or no area; give 3 or more "
                                "distinct corners of a polygon")
        try:
            lo, hi = obstacle_bounds(o)
        except ShapeError as exc:
            raise CaseError(f"{where}.path: {exc}") from None
        for key, given, value in (("min", o.min, lo), ("max", o.max, hi)):
            if given is not None and max(abs(a - b) for a, b in zip(given, value)) > tol:
                raise CaseError(f"{where}.{key} = {given}: the {o.shape}'s bounding box has {key} {value}; "
                                f"leave min and max out for shape = {o.shape!r}")
        o.min, o.max = lo, hi


def _check_bodies(case: Case, tol: float) -> None:
    """Rigid bodies: keys of their shape only, min / max filled in, inside the tank, names unique among the things
    probes name, contact pairs of known materials (and, without fluid, with a stiffness or a duration)."""
    only = {"vertices": "polygon", "path": "stl", "translate": "stl"}
    size = case.tank.size
    dx = case.particles.dx
    for k, b in enumerate(case.body):
        _own_keys(f"body[{k}]", "body", b, only)
        if b.shape in ("polygon", "stl"):
            try:
                lo, hi = obstacle_bounds(as_obstacle(b))
            except ShapeError as exc:
                raise CaseError(f"body[{k}].path: {exc}") from None
            if b.min is not None or b.max is not None:
                raise CaseError(f"body[{k}].min: leave min and max out for shape = {b.shape!r} (they come from it)")
            b.min, b.max = lo, hi
        ext = [h - lo_ for lo_, h in zip(b.min, b.max)]
        if min(ext) < dx - tol:
            raise CaseError(f"body[{k}] ({b.name}): extent {min(ext):g} m is below dx = {dx:g} (min {b.min}, max "
                            f"{b.max}); it would hold no boundary particle")
        if b.shape == "sphere" and max(ext) - min(ext) > tol:
            raise CaseError(f"body[{k}] ({b.name}): a sphere's box needs equal extents, got {ext}")
        if b.shape == "cylinder" and abs(ext[0] - ext[1]) > tol:
            raise CaseError(f"body[{k}] ({b.name}): a cylinder's box needs a square footprint, got {ext[0]:g} x "
                            f"{ext[1]:g} m")
        for a in range(case.dim):
            if b.min[a] < -tol or b.max[a] > size[a] + tol:
                raise CaseError(f"body[{k}] ({b.name}): box min {b.min}, max {b.max} lies outside the tank "
                                + " x ".join(f"[0, {s:g}]" for s in size))
    names = ([o.name for o in case.obstacle] + [s.name for s in case.solid] + [b.name for b in case.body]
             + ["walls", "terrain"])
    for b in case.body:
        if names.count(b.name) > 1:
            raise CaseError(f"body.name = {b.name!r}: used by another body, obstacle or solid (or reserved: walls, "
                            "terrain); names must be unique")
    known = {b.material for b in case.body} | {"wall"}
    for k, c in enumerate(case.contact):
        for m in c.materials:
            if m not in known:
                raise CaseError(f"contact[{k}].materials = {c.materials}: {m!r} is no body's material (have "
                                f"{sorted(known)})")
        if not case.fluid and c.stiffness is None and c.duration is None:
            raise CaseError(f"contact[{k}]: a case without fluid needs stiffness or duration")
    if not case.fluid:
        listed = {frozenset(c.materials) for c in case.contact}
        pairs = {frozenset((b.material, "wall")) for b in case.body if b.motion != "prescribed"}
        pairs |= {frozenset((a.material, b.material)) for i, a in enumerate(case.body) for b in case.body[i + 1:]}
        for pair in pairs:
            if pair not in listed:
                pair_names = sorted(pair) if len(pair) == 2 else sorted(pair) * 2
                raise CaseError(f"contact: no [[contact]] table for the materials {pair_names}; a case without "
                                "fluid needs one for each pair that can meet, with stiffness or duration")


def _check_terrain(case: Case) -> None:
    """A raster that reads, covers the tank and fits its height, in a tank that does not repeat."""
    if case.terrain is None:
        return
    if any(case.tank.periodic or []):
        raise CaseError(f"tank.periodic = {case.tank.periodic}: not with a terrain (the raster does not repeat)")
    if case.terrain.resample is not None and case.terrain.resample < 0.25 * case.particles.dx:
        raise CaseError(f"terrain.resample = {case.terrain.resample}: below dx/4 = {0.25 * case.particles.dx:g} m adds "
                        "nothing (the ground's particles are dx apart)")
    try:
        check_cover(load_terrain(case.terrain), case.tank.size, case.particles.dx)
    except TerrainError as exc:
        raise CaseError(f"terrain.path: {exc}") from None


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
        elif pr.kind in ("body_position", "body_velocity", "body_rotation"):
            if pr.body not in [b.name for b in case.body]:
                raise CaseError(f"probe[{k}].body = {pr.body!r}: no such body (have {[b.name for b in case.body]})")
        elif pr.kind == "contact_force":
            targets = [o.name for o in case.obstacle] + solid_names + [b.name for b in case.body]
            given = [w for w in (pr.body, pr.obstacle, pr.solid) if w is not None]
            if len(given) != 1 or given[0] not in targets:
                raise CaseError(f"probe[{k}]: 'contact_force' needs one of body, obstacle or solid naming one of "
                                f"{targets}")
            if not case.body:
                raise CaseError(f"probe[{k}].kind = 'contact_force': the case has no [[body]] to make contacts")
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
        g = case.physics.gravity
        if g is None or g[-1] != 0.0:
            raise CaseError(f"tank.periodic = {per}: the vertical axis can be periodic only without vertical gravity "
                            f"(physics.gravity = {g}; set its last component to 0)")
        if case.tank.lid:
            raise CaseError(f"tank.periodic = {per}: a periodic vertical axis has no lid (tank.lid = true)")
    if case.physics.background_pressure > 0.0 and not (case.tank.lid or per[-1]):
        raise CaseError(f"physics.background_pressure = {case.physics.background_pressure:g}: needs a closed box "
                        "(tank.lid = true or a periodic vertical axis); at a free surface it would blow the fluid apart")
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
    _obstacle_shapes(case, 1e-6 * max(size))
    _check_bodies(case, 1e-6 * max(size))
    _check_terrain(case)
    # along a periodic axis an obstacle may reach beyond the period (a pipe or a channel wall that runs on through
    # it: its particles are those inside the tank); a fluid box may not
    periodic = case.tank.periodic or [False] * case.dim
    def in_tank(v):  # a shape reaching into the walls is cut by the tank
        return [min(max(x, 0.0), s) for x, s in zip(v, size)]

    boxes = [(f"fluid[{k}]", b.min, b.max, [False] * case.dim) if b.shape == "box"
             else (f"fluid[{k}] ({b.shape} inside the tank)", in_tank(b.min), in_tank(b.max), [False] * case.dim)
             for k, b in enumerate(case.fluid)]
    boxes += [(f"obstacle[{k}]", o.min, o.max, periodic) for k, o in enumerate(case.obstacle)]
    for key, lo, hi, may_reach_beyond in boxes:
        for a in range(case.dim):
            if hi[a] - lo[a] < dx - tol:
                raise CaseError(f"{key}: extent {hi[a] - lo[a]:g} m along axis {a} is below dx = {dx:g} (min {lo}, max {hi})")
            if (lo[a] < -tol or hi[a] > size[a] + tol) and not may_reach_beyond[a]:
                raise CaseError(f"{key}: box min {lo}, max {hi} lies outside the tank {tank}")
    up = case.up
    for k, b in enumerate(case.fluid):
        if b.depth is not None and case.terrain is None:
            raise CaseError(f"fluid[{k}].depth = {b.depth}: a depth above the ground needs a [terrain]; without one "
                            "the box's top is the layer's surface")
        if b.depth is not None and b.level is not None:
            raise CaseError(f"fluid[{k}]: depth = {b.depth} and level = {b.level} both given; a block has one "
                            "surface, a level (a lake) or a depth above the ground (a layer)")
        if b.level is not None:
            corners = np.array(np.meshgrid(*zip(b.min, b.max), indexing="ij")).reshape(case.dim, -1).T
            lowest = float((corners @ up).min())
            if b.level <= lowest + 0.5 * dx:
                raise CaseError(f"fluid[{k}].level = {b.level}: the box's lowest corner is at height {lowest:.4g} m "
                                "(against gravity); a level at or below it keeps no fluid")
    for k, b in enumerate(case.fluid):  # a shaped block has its solids cut out
        for m, o in enumerate(case.obstacle):
            if b.shape == "box" and o.shape == "box" and _boxes_overlap(b.min, b.max, o.min, o.max, tol):
                raise CaseError(f"fluid[{k}] ({b.name}) overlaps obstacle[{m}] ({o.name}); fluid may only touch it")
    for m, o in enumerate(case.obstacle):
        if o.shape == "cylinder":
            if abs((o.max[0] - o.min[0]) - (o.max[1] - o.min[1])) > tol:
                raise CaseError(f"obstacle[{m}] ({o.name}): a cylinder's box needs a square footprint (x and y "
                                f"extents equal), got {o.max[0] - o.min[0]:g} x {o.max[1] - o.min[1]:g} m")
    for k, b in enumerate(case.fluid):
        for m, sol in enumerate(case.solid):
            lo, hi = _solid_box(sol)
            if b.shape == "box" and lo is not None and _boxes_overlap(b.min, b.max, lo, hi, tol):
                raise CaseError(f"fluid[{k}] ({b.name}) overlaps solid[{m}] ({sol.name}); fluid may only touch it")
    names = [o.name for o in case.obstacle]
    for n in names:
        if names.count(n) > 1:
            raise CaseError(f"obstacle.name = {n!r}: used twice; names must be unique")
    probe_names = [p.name for p in case.probe]
    for k, pr in enumerate(case.probe):
        if probe_names.count(pr.name) > 1 or pr.name == "t":
            raise CaseError(f"probe[{k}].name = {pr.name!r}: must be unique and not 't'")
        body_names = [b.name for b in case.body]
        if pr.kind in ("force", "moment") and (pr.obstacle not in names and pr.solid not in solid_names
                                               and pr.body not in body_names):
            raise CaseError(f"probe[{k}]: {pr.kind!r} needs obstacle = one of {names}, solid = one of {solid_names} "
                            f"or body = one of {body_names}")
        given = [w for w in ("obstacle", "solid", "body") if getattr(pr, w) is not None]
        if pr.kind in ("force", "moment") and len(given) > 1:
            raise CaseError(f"probe[{k}]: {pr.kind!r} takes one of obstacle, solid or body, not {' and '.join(given)}")
        if pr.position is not None and pr.kind in ("pressure", "height", "velocity"):
            for a, x in enumerate(pr.position):
                if not (-tol <= x <= size[a] + tol):
                    raise CaseError(f"probe[{k}].position = {pr.position}: outside the tank {tank}")
        _check_sensor(case, k, pr)
    velocity_probes = [p.name for p in case.probe if p.kind == "velocity"]
    for key, items in (("obstacle", case.obstacle), ("solid", case.solid)):
        for k, item in enumerate(items):
            if item.approach is not None and item.approach not in velocity_probes:
                raise CaseError(f"{key}[{k}].approach = {item.approach!r}: needs the name of a 'velocity' probe "
                                f"(have {velocity_probes})")
    lo, hi = case.physics.density_limits
    if not 0 < lo < 1 < hi:
        raise CaseError(f"physics.density_limits = {[lo, hi]}: needs 0 < lo < 1 < hi (fractions of rho0)")
    laminar = case.physics.viscosity != "artificial"
    if case.physics.rheology != "newtonian" and not laminar:
        raise CaseError(f"physics.rheology = {case.physics.rheology!r}: needs physics.viscosity = 'laminar'")
    if laminar and case.physics.nu <= 0 and case.physics.rheology in ("newtonian", "bingham"):
        raise CaseError(f"physics.nu = {case.physics.nu}: must be > 0 with viscosity = 'laminar'")
    _check_materials(case, laminar)
    _check_sources(case, tol)
    for k, a in enumerate(case.fluid):
        for m in range(k):
            b = case.fluid[m]
            if a.shape == b.shape == "box" and _boxes_overlap(a.min, a.max, b.min, b.max, tol):
                raise CaseError(f"fluid[{k}] ({a.name}) overlaps fluid[{m}] ({b.name}); boxes may only touch")


def _check_sensor(case: Case, k: int, pr) -> None:
    """A sensor face (diameter or size) and a sampling rate belong to pressure probes; a face lies on a wall."""
    if pr.reading != "auto" and pr.kind != "pressure":
        raise CaseError(f"probe[{k}].reading = {pr.reading!r}: only for kind 'pressure' (this probe is {pr.kind!r})")
    for key in ("diameter", "size", "sampling"):
        if getattr(pr, key) is not None and pr.kind != "pressure":
            raise CaseError(f"probe[{k}].{key} = {getattr(pr, key)}: only for kind 'pressure' (this probe is {pr.kind!r})")
    if pr.reading == "wall" and find_face(case, pr.position) is None:
        raise CaseError(f"probe[{k}].position = {pr.position}: reading = 'wall' needs a point on a tank wall or box "
                        "obstacle face (within dx/4)")
    if pr.diameter is not None and pr.size is not None:
        raise CaseError(f"probe[{k}].size = {pr.size}: give diameter (a round face) or size (a square one), not both")
    if (pr.diameter is not None or pr.size is not None) and find_face(case, pr.position) is None:
        raise CaseError(f"probe[{k}].position = {pr.position}: a sensor face (diameter or size) must lie on a tank wall "
                        f"or obstacle face (within dx/4)")


def _check_materials(case: Case, laminar: bool) -> None:
    names = [m.name for m in case.material]
    for k, mat in enumerate(case.material):
        if names.count(mat.name) > 1 or mat.name == "physics":
            raise CaseError(f"material[{k}].name = {mat.name!r}: must be unique and not 'physics'")
        if mat.sediment is not None:
            if mat.Cv is None:
                raise CaseError(f"material[{k}].sediment = {mat.sediment!r}: needs Cv (the sediment volume concentration)")
            for key in ("tau_y", "mu"):
                if getattr(mat, key) is not None:
                    raise CaseError(f"material[{k}].{key} = {getattr(mat, key)}: given by sediment = {mat.sediment!r} "
                                    "(O'Brien & Julien 1988); set one or the other")
            if mat.rheology not in (None, "bingham"):
                raise CaseError(f"material[{k}].rheology = {mat.rheology!r}: sediment = {mat.sediment!r} gives a "
                                "Bingham material")
        if mat.density is not None and mat.Cv is not None:
            raise CaseError(f"material[{k}].density = {mat.density}: given by Cv = {mat.Cv}; set one or the other")
        law = mat.rheology or ("bingham" if mat.sediment is not None else "newtonian")
        if law != "newtonian" and not laminar:
            raise CaseError(f"material[{k}].rheology = {law!r}: needs physics.viscosity = 'laminar' or 'laminar+artificial'")
        if laminar and law in ("newtonian", "bingham") and mat.mu is not None and mat.mu <= 0:
            raise CaseError(f"material[{k}].mu = {mat.mu}: must be > 0 with a laminar viscosity")
    refs = [(f"fluid[{k}].material", b.material) for k, b in enumerate(case.fluid)]
    refs += [(f"source[{k}].material", s.material) for k, s in enumerate(case.source)]
    for k, pr in enumerate(case.probe):
        if pr.material is not None and pr.kind not in ("front", "kinetic_energy", "mass"):
            raise CaseError(f"probe[{k}].material = {pr.material!r}: only for kind 'front', 'kinetic_energy' or 'mass'")
        if pr.material != "physics":
            refs.append((f"probe[{k}].material", pr.material))
    for key, name in refs:
        if name is not None and name not in names:
            raise CaseError(f"{key} = {name!r}: no such [[material]] (have {names})")


def _check_sources(case: Case, tol: float) -> None:
    """Sources inside the tank, clear of walls, obstacles, solids and the fluid at rest."""
    dx = case.particles.dx
    size = case.tank.size
    dim = case.dim
    names = [s.name for s in case.source]
    g_down = max(0.0, -case.gravity[-1])
    solids = [_solid_box(sol) for sol in case.solid]
    for k, src in enumerate(case.source):
        key = f"source[{k}]"
        if names.count(src.name) > 1:
            raise CaseError(f"{key}.name = {src.name!r}: used twice; names must be unique")
        if src.end is not None and src.end <= src.start:
            raise CaseError(f"{key}.end = {src.end}: must be after start = {src.start}")
        if src.kind == "rain":
            lo, hi = list(src.min) + [src.height], list(src.max) + [src.height]
            for a in range(dim - 1):
                if not (-tol <= lo[a] and hi[a] <= size[a] + tol and hi[a] - lo[a] >= dx - tol):
                    raise CaseError(f"{key}: rain area min {src.min}, max {src.max} must lie inside the tank "
                                    f"[0, {size[a]:g}] along axis {a} and span at least dx = {dx:g}")
            top = (1.0 if case.tank.lid else 1.5) * size[-1]
            if not (0.5 * dx <= src.height <= top - 0.5 * dx):
                raise CaseError(f"{key}.height = {src.height}: must lie in [dx/2, {top - 0.5 * dx:g}] m (inside the "
                                "tank, clear of its floor and top)")
            q = src.intensity / 3.6e6
            v0 = -(src.velocity[-1]) if src.velocity is not None else 0.0
            cycle = dx / q  # time before a drop position is used again
            fall = v0 * cycle + 0.5 * g_down * cycle**2
            if fall < 2 * dx:
                raise CaseError(f"{key}.intensity = {src.intensity:g} mm/h: at dx = {dx:g} m each drop position is used "
                                f"again every {cycle:.3g} s, in which a drop falls {fall:.3g} m < 2 dx; use a lower "
                                "intensity, a downward velocity or a finer dx")
            lo[-1] -= 0.5 * dx  # the drops' own layer
            hi[-1] += 0.5 * dx
        else:
            flat = [a for a in range(dim) if abs(src.max[a] - src.min[a]) <= tol]
            if len(flat) != 1:
                raise CaseError(f"{key}: inlet face min {src.min}, max {src.max} must be flat along exactly one axis "
                                "(min = max there)")
            axis = flat[0]
            u = src.velocity
            if u[axis] == 0 or any(u[a] != 0 for a in range(dim) if a != axis):
                raise CaseError(f"{key}.velocity = {u}: an inlet's velocity must be normal to its face (only "
                                f"component {axis} non-zero)")
            for a in range(dim):
                if a != axis and src.max[a] - src.min[a] < dx - tol:
                    raise CaseError(f"{key}: inlet face spans {src.max[a] - src.min[a]:g} m along axis {a}, below dx")
            depth = case.inlet_layers * dx
            lo, hi = list(src.min), list(src.max)
            if u[axis] > 0:
                lo[axis] -= depth
            else:
                hi[axis] += depth
        where = " x ".join(f"[{a:g}, {b:g}]" for a, b in zip(lo, hi))
        for a in range(dim):
            if lo[a] < -tol or hi[a] > size[a] + tol:
                raise CaseError(f"{key} ({src.kind}) occupies {where}, which overlaps the tank's walls; move it "
                                "inside the tank")
        others = [(f"obstacle[{m}]", o.min, o.max) for m, o in enumerate(case.obstacle)]
        others += [(f"solid[{m}]", b0, b1) for m, (b0, b1) in enumerate(solids) if b0 is not None]
        others += [(f"fluid[{m}]", b.min, b.max) for m, b in enumerate(case.fluid)]
        for other, b0, b1 in others:
            if _boxes_overlap(lo, hi, b0, b1, tol):
                raise CaseError(f"{key} ({src.kind}) occupies {where}, which overlaps {other}")


def resolved_toml(case: Case, extra: dict | None = None) -> str:
    """The case with every default filled in (None values are written as their resolved numbers by the caller)."""
    data = case.model_dump(exclude_none=True)
    if extra:
        for section, values in extra.items():
            data.setdefault(section, {}).update(values)
    return tomli_w.dumps(data)
