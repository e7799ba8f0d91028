"""The typed case: every key of a case file, with its unit, default and help text.

This schema is the one source of defaults. ``sphfem check`` and ``sphfem run`` validate a TOML case against it
(unknown keys and wrong types are errors), and the resolved case, every default filled in, is saved with each run.
``docs/case-reference.md`` is generated from it (``python -m sphfem.case.reference``).

Coordinates: x is the tank's length, then (3-D) y its width; the last axis is vertical (y in 2-D, z in 3-D).
The tank's inner floor corner is the origin.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator


def _f(default, help: str, unit: str = "", **kw):
    extra = {"unit": unit} if unit else None
    return Field(default, description=help, json_schema_extra=extra, **kw)


class Section(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, validate_default=True, allow_inf_nan=False)


class Particles(Section):
    dx: float = _f(..., "initial particle spacing", "m", gt=0.0)
    h_over_dx: float | None = _f(
        None,
        "smoothing length h / dx (kernel support 2h); default 2.0 in 2-D, sqrt(3) in 3-D: below these a square "
        "lattice under gravity rearranges and a tank at rest keeps moving at ~1 % of sqrt(gH)",
        "",
        ge=0.5,
        le=4.0,
    )
    boundary_layers: int = _f(3, "layers of dynamic boundary particles in walls and obstacles", "", ge=2, le=6)
    stagger: bool | None = _f(
        None,
        "offset every second wall layer by half a spacing (Crespo et al. 2007); default on in 2-D, off in 3-D, "
        "where staggered layers leave uneven edges and corners that keep a tank at rest moving",
    )
    lattice: Literal["cubic", "bcc"] | None = _f(
        None,
        "the fluid's starting lattice: 'cubic' (spacing dx) or, in 3-D, 'bcc' (body-centred cubes of edge about "
        "2^(1/3) dx, each particle holding dx^3): under the hydrostatic pressure the simple cubic lattice is not a "
        "stable state of the pressure force in 3-D and a tank at rest leaves it, the body-centred one is; with "
        "'bcc' the tank's walls continue the fluid's lattice (docs/method.md); default 'bcc' in 3-D without a "
        "terrain, else 'cubic'",
    )
    jitter: float = _f(0.0, "random displacement of each initial fluid particle along each axis, uniform in "
                       "[-jitter, jitter] dx (members of an ensemble: `sphfem sweep --ensemble`)", "", ge=0.0, le=0.25)
    seed: int = _f(0, "seed of the jitter", "", ge=0)
    relax: int = _f(0, "iterations of packing relaxation of the initial fluid particles against the walls, "
                    "obstacles, terrain and bodies (each moved down the gradient of its kernel sum, the free "
                    "surface held; sph/packing.py): for fluid cut along surfaces that do not lie on the lattice. "
                    "0: the lattice as cut", "", ge=0, le=2000)


class Tank(Section):
    size: list[float] = _f(..., "inner size of the open-top tank: [length, height] in 2-D, [length, width, height] in 3-D", "m")
    periodic: list[bool] | None = _f(
        None, "per axis: periodic instead of walled (the vertical axis only without vertical gravity: a box "
        "periodic on every axis, a periodic array of bodies); a periodic length must be a multiple of dx and at "
        "least 6 h. Obstacles may reach beyond the tank along a periodic axis (a pipe running on through the "
        "period: its particles inside the tank stand for it; reach beyond by a multiple of dx)")
    lid: bool = _f(False, "close the top with a wall like the floor (channels)")
    lid_velocity: list[float] | None = _f(None, "velocity of the lid's particles (a moving wall, e.g. Couette flow)", "m/s")
    slope: float = _f(
        0.0, "inclination of the tank (a flume) about its cross-stream axis, its floor falling towards +x: the case "
        "is set up and computed in the channel frame (x along the floor, the last axis normal to it), gravity "
        "rotated by the slope; positions, probes and output are in that frame", "degrees", ge=-60.0, le=60.0)


class TerrainSpec(Section):
    path: str = _f(..., "elevation raster: ESRI ASCII grid (.asc) or GeoTIFF (.tif, needs the 'sites' extra), "
                   "relative to the case file's folder")
    crop: list[float] | None = _f(None, "[x0, y0, x1, y1] in the raster's coordinates: use the cells whose centres "
                                  "lie inside; default the whole raster", "m")
    offset: list[float] | None = _f(None, "[x, y, z] subtracted from the raster's coordinates (case = (raster - "
                                    "offset) * scale); default the crop's lower-left corner and its lowest "
                                    "elevation", "m")
    scale: float = _f(1.0, "factor from the raster's units to the case's metres (a model-scale site: 1/50)", "", gt=0.0)
    resample: float | None = _f(None, "resample the raster bilinearly to this cell size before use (case frame); "
                                "default the raster's own cells", "m", gt=0.0)


# the keys of a polygon or STL shape, as obstacles and fluid blocks take them
VERTICES_HELP = "'polygon': the corners [x, y] in order (3 or more)"
STL_PATH_HELP = "'stl': the STL file (ASCII or binary), relative to the case file's folder; units m after `scale`"
STL_SCALE_HELP = "'stl': factor on the file's coordinates (0.001 for a file in mm)"
STL_ROTATE_HELP = "'stl': turns about the x, y and z axes through the file's origin, in that order, after scaling"
STL_TRANSLATE_HELP = "'stl': displacement after scaling and turning"


class FluidBlock(Section):
    name: str = _f("fluid", "label of the block")
    shape: Literal["box", "polygon", "stl"] = _f(
        "box", "'box': the box [min, max]; 'polygon' (2-D): the polygon through `vertices`; 'stl' (3-D): the inside "
        "of the closed surface of the STL file `path` (a landslide source, a reservoir of any shape). A shape's "
        "fluid stands on the tank's lattice, at the points inside it; obstacles and bodies inside it are cut out, "
        "and where it overlaps another block the block listed first keeps the fluid")
    min: list[float] | None = _f(None, "lower corner of the box of fluid; for 'polygon' and 'stl' filled in from "
                                 "the shape", "m")
    max: list[float] | None = _f(None, "upper corner of the box of fluid", "m")
    vertices: list[list[float]] | None = _f(None, VERTICES_HELP, "m")
    path: str | None = _f(None, STL_PATH_HELP)
    scale: float = _f(1.0, STL_SCALE_HELP, "", gt=0.0)
    rotate: list[float] | None = _f(None, STL_ROTATE_HELP, "degrees")
    translate: list[float] | None = _f(None, STL_TRANSLATE_HELP, "m")
    level: float | None = _f(
        None, "the surface of the water at rest: the box keeps the fluid below this height, measured against gravity "
        "from the case frame's origin (with tank.slope, the world height above the floor's upstream end: a "
        "reservoir with a level surface on a slope); default: the box's top", "m")
    depth: float | None = _f(
        None, "with a terrain: the fluid inside the box that lies within this height above the ground, measured "
        "along the vertical (a release layer, a landslide source on a slope; on a plane of slope theta its thickness "
        "normal to the ground is depth cos(theta)); it starts with the pressure of a layer sliding on the ground, "
        "rho g cos^2(theta) times the vertical depth below its surface", "m", gt=0.0)
    material: str | None = _f(None, "name of a [[material]]; default: the fluid of [physics] (rho0, nu, rheology)")
    velocity: list[float] | None = _f(
        None, "initial velocity of the block's particles (a flow started near its steady state: a periodic channel "
        "or array); default at rest", "m/s")


Sediment = Literal["aspen_pit_1", "aspen_pit_4", "aspen_natural_soil", "aspen_mine_fill", "aspen_natural_soil_source",
                   "aspen_mine_fill_source", "glenwood_1", "glenwood_2", "glenwood_3", "glenwood_4"]


class Material(Section):
    name: str = _f(..., "name used by [[fluid]], [[source]] and probes")
    density: float | None = _f(
        None, "rest density; default: from Cv (rho_w + Cv (rho_s - rho_w)), else physics.rho0", "kg/m^3", gt=0.0)
    rheology: Literal["newtonian", "power_law", "bingham", "herschel_bulkley"] | None = _f(
        None, "viscosity law (sph/rheology.py); default 'bingham' with sediment, else 'newtonian'")
    mu: float | None = _f(
        None, "dynamic viscosity (newtonian) or plastic viscosity (bingham); default: from sediment, else 1e-3",
        "Pa s", ge=0.0)
    K: float = _f(0.0, "power_law, herschel_bulkley: consistency", "Pa s^n", ge=0.0)
    n: float = _f(1.0, "power_law, herschel_bulkley: flow index", "", gt=0.0)
    tau_y: float | None = _f(None, "bingham, herschel_bulkley: yield stress; default: from sediment, else 0", "Pa", ge=0.0)
    m: float = _f(1000.0, "bingham, herschel_bulkley: Papanastasiou regularisation exponent", "s", gt=0.0)
    mu_max: float | None = _f(None, "cap on the effective viscosity; default physics.mu_max", "Pa s", gt=0.0)
    Cv: float | None = _f(None, "sediment volume concentration of a debris mixture", "", gt=0.0, lt=1.0)
    sediment: Sediment | None = _f(
        None, "O'Brien & Julien (1988, Table 2) sample whose fits tau_y = a2 exp(b2 Cv), eta = a1 exp(b1 Cv) give the "
        "yield stress and plastic viscosity (needs Cv)")
    rho_s: float = _f(2650.0, "density of the sediment grains (with Cv)", "kg/m^3", gt=0.0)
    rho_w: float = _f(1000.0, "density of the water (with Cv)", "kg/m^3", gt=0.0)


class Source(Section):
    name: str = _f(..., "label, used in summary.json")
    kind: Literal["rain", "inlet"] = _f(
        ..., "'rain': particles created at rest (or at `velocity`) at `height` above an area, falling under gravity; "
        "'inlet': fluid entering through a face at `velocity`, pushed by a buffer of moving particles behind it")
    material: str | None = _f(None, "name of a [[material]]; default: the fluid of [physics]")
    min: list[float] = _f(
        ..., "rain: lower corner of the area ([x] in 2-D, [x, y] in 3-D); inlet: lower corner of the face (dim "
        "numbers, equal to max along the axis the face is normal to)", "m")
    max: list[float] = _f(..., "rain: upper corner of the area; inlet: upper corner of the face", "m")
    height: float | None = _f(None, "rain: height at which the drops are created", "m")
    intensity: float | None = _f(None, "rain: rainfall intensity", "mm/h", gt=0.0)
    velocity: list[float] | None = _f(
        None, "inlet: velocity of the entering fluid (its component normal to the face must not be 0); rain: "
        "initial velocity of the drops (default at rest)", "m/s")
    start: float = _f(0.0, "time the source starts", "s", ge=0.0)
    end: float | None = _f(None, "time the source stops; default: never", "s", gt=0.0)
    seed: int = _f(0, "rain: seed of the order in which the drop positions are filled", "", ge=0)


APPROACH_HELP = ("name of a 'velocity' probe upstream: its velocity and flow depth over the impact give the "
                 "impact coefficient alpha = F / (rho v^2 h w) and the Froude number in the design numbers")


class Obstacle(Section):
    name: str = _f(..., "name used by probes (kind = 'force', 'moment')")
    type: Literal["rigid"] = _f("rigid", "'rigid': fixed boundary particles")
    shape: Literal["box", "cylinder", "polygon", "stl"] = _f(
        "box", "'box': the box [min, max]; 'cylinder': in 2-D the circle, in 3-D the vertical cylinder (a pier), "
        "inscribed in it (its footprint a square); 'polygon' (2-D): the polygon through `vertices`; 'stl' (3-D): "
        "the closed surface of the STL file `path`. Fluid blocks may surround every shape but a box (the fluid "
        "inside is cut)")
    min: list[float] | None = _f(None, "lower corner of the box (of the cylinder's bounding box); for 'polygon' and "
                                 "'stl' filled in from the shape", "m")
    max: list[float] | None = _f(None, "upper corner of the box", "m")
    vertices: list[list[float]] | None = _f(None, VERTICES_HELP, "m")
    path: str | None = _f(None, STL_PATH_HELP)
    scale: float = _f(1.0, STL_SCALE_HELP, "", gt=0.0)
    rotate: list[float] | None = _f(None, STL_ROTATE_HELP, "degrees")
    translate: list[float] | None = _f(None, STL_TRANSLATE_HELP, "m")
    approach: str | None = _f(None, APPROACH_HELP)


SHAPE_KEYS = {"box": ["min", "max"], "cylinder": ["min", "max"], "sphere": ["min", "max"], "polygon": ["vertices"],
              "stl": ["path"]}  # the keys each obstacle or body shape needs


def _shape_keys(where: str, item, dim: int, checks: list) -> None:
    """An obstacle's or fluid block's shape: the keys it needs are given, it belongs to the case's dimension, its
    vertices and turns have their lengths (appended to ``checks`` as (key, value, length))."""
    for w in SHAPE_KEYS[item.shape]:
        if getattr(item, w) is None:
            raise ValueError(f"{where}.{w}: missing key (needed with shape = {item.shape!r})")
    if item.shape in ("polygon", "stl") and dim != (2 if item.shape == "polygon" else 3):
        raise ValueError(f"{where}.shape = {item.shape!r}: only in a {5 - dim}-D case "
                         f"({'polygon' if dim == 3 else 'stl'} is the {dim}-D one)")
    if item.shape == "polygon":
        if len(item.vertices) < 3:
            raise ValueError(f"{where}.vertices: {len(item.vertices)} corners, a polygon needs 3 or more")
        checks += [(f"{where}.vertices[{j}]", v, 2) for j, v in enumerate(item.vertices)]
    checks += [(f"{where}.{w}", getattr(item, w), 3) for w in ("rotate", "translate") if getattr(item, w) is not None]


class Body(Section):
    name: str = _f(..., "name used by probes (body_position, body_velocity, body_rotation, contact_force)")
    shape: Literal["box", "cylinder", "sphere", "polygon", "stl"] = _f(
        "box", "'box': the box [min, max]; 'cylinder': the circle (2-D) or vertical cylinder (3-D) inscribed in it; "
        "'sphere': the disc (2-D) or sphere (3-D) inscribed in it (equal extents); 'polygon' (2-D): through "
        "`vertices`; 'stl' (3-D): the closed surface of the file `path`. Fluid inside the body is cut")
    min: list[float] | None = _f(None, "lower corner of the box (of the cylinder's, sphere's bounding box) at the "
                                 "start, before `rotate`; 'polygon', 'stl': filled in from the shape", "m")
    max: list[float] | None = _f(None, "upper corner", "m")
    vertices: list[list[float]] | None = _f(None, "'polygon': the corners [x, y] in order (3 or more)", "m")
    path: str | None = _f(None, "'stl': the STL file, relative to the case file's folder")
    scale: float = _f(1.0, "'stl': factor on the file's coordinates", "", gt=0.0)
    translate: list[float] | None = _f(None, "'stl': displacement of the file's surface after scaling", "m")
    rotate: list[float] | None = _f(None, "initial orientation: turns about the x, y and z axes through the centre "
                                    "of mass, in that order (2-D: one angle, counter-clockwise)", "degrees")
    density: float | None = _f(None, "density of the (uniform) body; give it or `mass`", "kg/m^3", gt=0.0)
    mass: float | None = _f(None, "mass (2-D: per metre of thickness); with a density, the density wins",
                            "kg", gt=0.0)
    centre: list[float] | None = _f(None, "centre of mass at the start; default the shape's centroid", "m")
    inertia: list[float] | None = _f(
        None, "inertia about the centre of mass, in the case's axes before `rotate`: 2-D [Izz] (per metre), 3-D "
        "[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]; default that of the uniform shape", "kg m^2")
    velocity: list[float] | None = _f(None, "initial velocity of the centre of mass", "m/s")
    angular_velocity: list[float] | None = _f(None, "initial angular velocity: 2-D [wz], 3-D [wx, wy, wz]", "rad/s")
    motion: Literal["free", "pinned", "prescribed"] = _f(
        "free", "'free': moved by the fluid, gravity and contacts (6 degrees of freedom, 3 in 2-D; hold some with "
        "`fixed`); 'pinned': turns about `pivot` (3-D: about `axis` through it, a hinge; without one, a ball "
        "joint); 'prescribed': moves with `velocity_table` and `angular_velocity_table` (a gate, a paddle)")
    fixed: list[Literal["x", "y", "z", "rx", "ry", "rz"]] = _f(
        [], "'free': held degrees of freedom, translations of the centre of mass along x, y, z and rotations "
        "about the case's axes (heave only: ['x', 'rz'] in 2-D)")
    pivot: list[float] | None = _f(None, "'pinned': the point the body turns about", "m")
    axis: list[float] | None = _f(None, "'pinned', 3-D: direction of the hinge through `pivot`")
    velocity_table: list[list[float]] | None = _f(
        None, "'prescribed': rows [t, vx, vy(, vz)] of the centre's velocity, linear between rows, held after the "
              "last (at rest before the first)", "s, m/s")
    angular_velocity_table: list[list[float]] | None = _f(
        None, "'prescribed': rows [t, wz] (2-D) or [t, wx, wy, wz] (3-D), as `velocity_table`", "s, rad/s")
    material: str = _f("rock", "contact material, named by [[contact]] tables (the tank, terrain, obstacles and "
                       "solids are 'wall')", pattern=r"^[A-Za-z_][A-Za-z0-9_]*$")


class Contact(Section):
    materials: list[str] = _f(..., "the two contact materials of the pair (bodies' `material`, 'wall')",
                              min_length=2, max_length=2)
    friction: float = _f(0.5, "Coulomb friction coefficient mu (friction angle atan mu)", "", ge=0.0)
    restitution: float = _f(0.5, "coefficient of restitution of a normal impact", "", gt=0.0, le=1.0)
    stiffness: float | None = _f(
        None, "normal spring of the linear spring-dashpot law per contact point (2-D: per metre of thickness); "
        "default from `duration`", "N/m", gt=0.0)
    duration: float | None = _f(
        None, "duration of a one-point impact, which sets the stiffness of each body against each thing it meets "
        "(k = m (pi^2 + ln^2 e) / duration^2, m the pair's reduced mass); default 40 first fluid steps (a case "
        "without fluid needs one of the two)", "s", gt=0.0)


class Physics(Section):
    gravity: list[float] | None = _f(None, "gravity vector; default: 9.81 m/s^2 down the vertical axis", "m/s^2")
    rho0: float = _f(1000.0, "reference density", "kg/m^3", gt=0.0)
    eos: Literal["linear", "tait"] = _f("linear", "equation of state: 'linear' p = c0^2 (rho - rho0) (Ren & Shu 2020), 'tait'")
    gamma: float = _f(7.0, "Tait exponent", "", gt=0.0)
    c0: float | None = _f(None, "speed of sound; default c0_factor * sqrt(g H_max)", "m/s", gt=0.0)
    c0_factor: float = _f(
        10.0, "c0 = c0_factor * sqrt(g H_max), g = the magnitude of gravity, H_max the highest fluid top above the floor",
        "", gt=0.0)
    kernel: Literal["wendland_c2", "cubic_spline", "muller"] = _f("wendland_c2", "smoothing kernel")
    viscosity: Literal["artificial", "laminar", "laminar+artificial"] = _f(
        "artificial", "viscosity model: Monaghan's artificial viscosity, Morris' laminar viscosity with the fluid's "
        "rheology, or both (alpha stabilises a low-viscosity phase, e.g. rain water, beside a viscous one)")
    alpha: float = _f(0.01, "artificial viscosity coefficient (Monaghan 1992)", "", ge=0.0)
    nu: float = _f(1.0e-6, "kinematic viscosity for 'laminar' (for 'bingham': the plastic viscosity / rho0)", "m^2/s", ge=0.0)
    rheology: Literal["newtonian", "power_law", "bingham", "herschel_bulkley"] = _f(
        "newtonian", "viscosity law for 'laminar' (sph/rheology.py): the effective viscosity from each particle's shear rate")
    K: float = _f(0.0, "power_law, herschel_bulkley: consistency", "Pa s^n", ge=0.0)
    n: float = _f(1.0, "power_law, herschel_bulkley: flow index", "", gt=0.0)
    tau_y: float = _f(0.0, "bingham, herschel_bulkley: yield stress", "Pa", ge=0.0)
    m: float = _f(1000.0, "bingham, herschel_bulkley: Papanastasiou regularisation exponent", "s", gt=0.0)
    mu_max: float | None = _f(None, "cap on the effective viscosity (none by default)", "Pa s", gt=0.0)
    wall_pressure: Literal["dynamic", "mirror", "mdbc", "adami"] = _f(
        "dynamic", "walls: 'dynamic' boundary particles (Crespo et al. 2007: density from continuity; the fluid "
        "stands off about h), 'mirror' (tank walls: the fluid's pressure at each wall particle's mirror image plus "
        "the hydrostatic difference, after English et al. 2022 at zeroth order) or 'mdbc' (English et al. 2022 at "
        "first order, tank walls, obstacles of every shape and FEM bodies: pressure and its gradient at the mirror "
        "image), or 'adami' (Adami, Hu & Adams 2012, as SPHinXsys: every fixed wall and obstacle particle takes "
        "the fluid's pressure around it plus the hydrostatic difference, and with the Riemann scheme the "
        "fluid-wall pairs take its dissipation along the wall's normal instead of the artificial viscosity: no "
        "friction on a sliding flow); with mirror, mdbc or adami the fluid rests dx/2 from the face, as no-slip "
        "viscous films need (sph/boundary.py); the tank's faces, box obstacles and a terrain are then guarded "
        "(a fluid particle that crossed them is put back)")
    shifting: bool | None = _f(
        None, "particle shifting (Sun et al. 2017's delta-plus-SPH, after Lind et al. 2012) with free-surface "
        "detection: particles drift a little from crowded towards empty places, keeping the distribution regular; "
        "default on with viscosity = 'artificial' (water), off for laminar flows")
    shifting_coefficient: float = _f(
        4.0, "A in the shift dr = -A h U_max dt sum_j [1 + 0.2 (W_ij/W(dx))^4] grad W_ij V_j (Sun et al.'s "
        "CFL Ma (2h)^2 written with the step: A = 4)", "", gt=0.0, le=20.0)
    free_surface_div: float | None = _f(
        None, "divergence of position below which a particle is at the free surface (shifts only along it); "
        "default 1.5 in 2-D, 2.75 in 3-D (the bulk is 2 or 3)", "", gt=0.0, lt=3.0)
    surface_floor: bool = _f(
        True, "free-surface and spray particles take no tension: their density is floored at rho0 (p >= 0), "
        "instead of being pulled apart towards the density limits")
    scheme: Literal["delta_sph", "riemann"] | None = _f(
        None, "'riemann': the low-dissipation linearised Riemann solver of Zhang, Hu & Adams (2017) in the momentum "
        "and continuity equations (density_diffusion and alpha are then not used); 'delta_sph': delta-SPH density "
        "diffusion and Monaghan's artificial viscosity; default 'riemann' with viscosity = 'artificial' (water: "
        "lower impact-pressure overshoot than delta-SPH, see docs/method.md), else 'delta_sph' (the laminar "
        "flows were validated with it)")
    density_diffusion: bool = _f(True, "delta-SPH density diffusion (Molteni & Colagrossi 2009, Fourtakas et al. 2019)")
    delta: float = _f(0.1, "density diffusion coefficient", "", ge=0.0, le=1.0)
    wall_diffusion: float = _f(
        0.0, "density diffusion coefficient of the dynamic boundary particles (0: off): each wall particle's density "
        "relaxes towards the fluid's beside it (less the hydrostatic difference), as delta-SPH's does between fluid "
        "particles; without it a wall particle keeps the density an impact gave it. An option under test: at 0.1 "
        "the run-up sheet of the Buchner dam break stays on the wall, but the wall's load after the impact reads "
        "lower (docs/validation.md)", "", ge=0.0, le=1.0)
    dry_wall_debt: bool = _f(
        False, "dynamic walls only: each wall particle starts below its hydrostatic density by the fluid cover it "
        "lacks at the start, so that a wall the flow wets later holds it dx/2 off as a wall wet from the start does "
        "(the flow otherwise rides about h above a dry floor); an option under test: it brings SPHERIC Test 2's "
        "gauges and P1 onto the experiment but slows thin fronts on dry floors (docs/validation.md)")
    background_pressure: float = _f(
        0.0, "a uniform pressure added to every particle's in the momentum equation (Morris et al. 1997), for a "
        "fluid that fills a closed or periodic box: there the pressure of slow viscous flow swings about zero, and "
        "walls and bodies, which push but never pull, would cut off its negative half. Outputs and probes report "
        "the pressure without it. Keep it a few times the flow's own pressure swings: under a pressure p the "
        "particles' lattice resists shear like a solid of shear modulus 0.02-0.04 p (docs/validation.md). Not with "
        "a free surface (it would blow the surface apart)", "Pa", ge=0.0)
    density_limits: list[float] = _f(
        [0.7, 2.0],
        "a guard against instability: fluid particles whose density leaves [lo, hi] * rho0 are removed, counted "
        "and named in summary.json (after DualSPHysics' RhopOut, whose 1.3 would remove spray: a lone drop "
        "striking a wall at speed v compresses to about rho0 (1 + v / c0) and bounces back; SPHERIC Test 2's spray "
        "reached 1.30 rho0; 2.0 keeps drops up to about 0.6 c0)",
        "",
        min_length=2,
        max_length=2,
    )


    @property
    def water(self) -> bool:
        """No laminar viscosity: the defaults of water apply (the Riemann scheme, shifting)."""
        return self.viscosity == "artificial"

    @property
    def resolved_scheme(self) -> str:
        return self.scheme or ("riemann" if self.water else "delta_sph")

    @property
    def resolved_shifting(self) -> bool:
        return self.shifting if self.shifting is not None else self.water


class Time(Section):
    end: float = _f(..., "simulated end time", "s", gt=0.0)
    cfl: float = _f(0.2, "Courant number of the time step", "", gt=0.0, le=1.0)
    dt_collapse: float = _f(1.0e-3, "stop as unstable when dt falls below this fraction of the first dt", "", gt=0.0, lt=1.0)
    max_steps: int = _f(0, "stop after this many steps (0: no limit)", "", ge=0)
    max_removed: float = _f(0.05, "stop as unstable when this fraction of the fluid particles has left the domain", "", gt=0.0, le=1.0)


class Output(Section):
    interval: float = _f(0.05, "time between VTK snapshots (0: first and last only)", "s", ge=0.0)
    probe_interval: float = _f(0.001, "time between probe rows in probes.csv", "s", gt=0.0)
    vtk: bool = _f(True, "write vtk/*.vtu snapshots and vtk/sphfem.pvd")
    checkpoint_interval: float = _f(
        600.0, "wall-clock time between checkpoints (checkpoint.h5, for `sphfem resume`); one is also written on "
        "Ctrl-C / SIGTERM and at the end; 0: only those", "s", ge=0.0)


class Compute(Section):
    device: Literal["cpu", "cuda"] = _f(
        "cpu", "where the fluid steps: 'cpu' (numba, all cores) or 'cuda' (an NVIDIA GPU through numba-cuda; "
        "the particles stay on the GPU between outputs)")
    precision: Literal["float64", "float32"] = _f(
        "float64", "arithmetic of the pair pass: 'float64', or 'float32' (mixed precision for GPUs whose float64 is "
        "slow: the pair pass in float32, the particle state and the time integration in float64; docs/performance.md)")


class MeshSpec(Section):
    kind: Literal["rectangle", "box", "polygon", "file"] = _f(
        ..., "'rectangle' (2-D) and 'box' (3-D): structured; 'polygon': Delaunay (2-D); 'file': any mesh meshio reads")
    min: list[float] | None = _f(None, "rectangle / box: lower corner", "m")
    max: list[float] | None = _f(None, "rectangle / box: upper corner", "m")
    divisions: list[int] | None = _f(None, "rectangle / box: cells per axis (each split into 2 triangles / 6 tetrahedra)")
    vertices: list[list[float]] | None = _f(None, "polygon: corner points in order", "m")
    size: float | None = _f(None, "polygon: element size", "m", gt=0.0)
    path: str | None = _f(None, "file: mesh file, relative to the case file")


class Fix(Section):
    min: list[float] = _f(..., "lower corner of the region whose nodes are held", "m")
    max: list[float] = _f(..., "upper corner of the region", "m")
    components: list[int] | None = _f(None, "held components (0 = x, 1 = y, 2 = z); default all")
    displacement: list[float] | None = _f(None, "prescribed displacement of the held components; default 0", "m")


class Load(Section):
    kind: Literal["gravity", "nodal", "pressure", "traction"] = _f(
        ..., "body force; a force at the node nearest a point; a pressure or a traction on the boundary faces in a region")
    acceleration: list[float] | None = _f(None, "gravity: acceleration; default physics.gravity", "m/s^2")
    position: list[float] | None = _f(None, "nodal: where the force acts (nearest node)", "m")
    force: list[float] | None = _f(None, "nodal: the force (in 2-D on the whole thickness)", "N")
    min: list[float] | None = _f(None, "pressure, traction: lower corner of the region holding the loaded faces", "m")
    max: list[float] | None = _f(None, "pressure, traction: upper corner of the region", "m")
    pressure: float | None = _f(None, "pressure: value, positive pushes into the body", "Pa")
    traction: list[float] | None = _f(None, "traction: force per area on the faces (reference configuration)", "Pa")


class Solid(Section):
    name: str = _f(..., "name used by probes")
    mesh: MeshSpec
    element: Literal["t3", "t6", "t4", "t10"] = _f(..., "t3 / t6 triangles (2-D), t4 / t10 tetrahedra (3-D)")
    material: Literal["linear", "svk", "neo_hookean"] = _f("linear", "linear (small strain), St. Venant-Kirchhoff or Neo-Hookean")
    E: float = _f(..., "Young's modulus", "Pa", gt=0.0)
    nu: float = _f(..., "Poisson's ratio", "", gt=-1.0, lt=0.5)
    density: float = _f(..., "density", "kg/m^3", gt=0.0)
    plane: Literal["strain", "stress"] = _f("strain", "2-D: plane strain or plane stress")
    thickness: float = _f(1.0, "2-D: out-of-plane thickness (forces and masses scale with it)", "m", gt=0.0)
    damping: list[float] = _f([0.0, 0.0], "Rayleigh damping [alpha (1/s), beta (s)]: C = alpha M + beta K", "", min_length=2, max_length=2)
    analysis: Literal["dynamic", "static"] = _f("dynamic", "explicit dynamics, or one linear static solve")
    cfl: float = _f(0.8, "solid time step as a fraction of l_min / c_d", "", gt=0.0, le=1.0)
    initial: Literal["static", "unloaded"] | None = _f(
        None, "dynamic analysis: start at rest in equilibrium under the case's loads (gravity, nodal, pressure, "
        "traction; a static solve, Newton iterations for svk / neo_hookean) or 'unloaded' (u = 0: the loads then "
        "set the body ringing); default 'static' for an elastic obstacle in a fluid case, else 'unloaded'")
    approach: str | None = _f(None, "in a fluid case: " + APPROACH_HELP)
    fix: list[Fix] = Field(default_factory=list, description="held nodes ([[solid.fix]] tables)")
    load: list[Load] = Field(default_factory=list, description="loads ([[solid.load]] tables)")


class Coupling(Section):
    subcycle: bool = _f(
        True,
        "FEM bodies take several explicit steps inside each fluid step (the fluid sees their time-averaged "
        "velocity); false: every system takes the smallest stable step, as Ren & Shu (2020) do",
    )


ProbeKind = Literal["pressure", "height", "front", "force", "moment", "kinetic_energy", "mass", "velocity", "displacement",
                    "von_mises_max", "reaction", "body_position", "body_velocity", "body_rotation", "contact_force"]


class Probe(Section):
    name: str = _f(..., "column name in probes.csv: letters, digits and _, not starting with a digit",
                   pattern=r"^[A-Za-z_][A-Za-z0-9_]*$")
    kind: ProbeKind = _f(..., "what is measured")
    position: list[float] | None = _f(
        None,
        "'pressure', 'velocity', 'displacement': the point; 'height': [x] in 2-D, [x, y] in 3-D; 'moment': the "
        "point the moment is taken about",
        "m",
    )
    axis: list[float] | None = _f(None, "'moment', 3-D: direction of the axis through `position` (e.g. the toe line "
                                  "of a barrier for its overturning moment): the moment about it, one column; "
                                  "default: the moment vector about the point, three columns")
    obstacle: str | None = _f(None, "'force', 'moment', 'contact_force': name of the rigid obstacle")
    body: str | None = _f(None, "'body_position', 'body_velocity', 'body_rotation': name of the [[body]]; "
                          "'force', 'moment': the fluid's on the body; 'contact_force': the bodies' contact force "
                          "on the body (else on `obstacle` or `solid`)")
    solid: str | None = _f(None, "'displacement', 'von_mises_max', 'reaction', or 'force' / 'moment' on an elastic "
                           "obstacle: name of the solid")
    diameter: float | None = _f(
        None, "'pressure': diameter of a round sensor face on a wall or obstacle face (in 2-D the face's width); the "
        "pressure is averaged over the face; default: the value at the point", "m", gt=0.0)
    size: float | None = _f(None, "'pressure': side of a square sensor face (instead of diameter)", "m", gt=0.0)
    sampling: float | None = _f(
        None, "'pressure': sampling rate of the sensor's logger: each value is the time average over the last "
        "sample period 1/sampling, as a transducer and its logger record; default: the value at the probe time",
        "Hz", gt=0.0)
    reading: Literal["auto", "fluid", "wall"] = _f(
        "auto", "'pressure': 'wall', on a tank wall or box obstacle face, the wall's load as a transducer's "
        "membrane feels it: the normal force of the fluid on the boundary particles behind the face per unit of "
        "face area (kernel-averaged along the face, h wide; without a face, the load at the point); 'fluid', the "
        "fluid's kernel pressure (averaged over the sensor face's points); 'auto', 'wall' for a point on such a "
        "face, else 'fluid'")
    direction: list[float] | None = _f(None, "'front': the horizontal direction the front is followed along ([dx] in "
                                       "2-D, [dx, dy] in 3-D); default +x", "")
    material: str | None = _f(None, "'front', 'kinetic_energy', 'mass': count only the particles of this [[material]] "
                              "('physics' for the fluid of [physics]); default all fluid")


class Case(Section):
    title: str = _f("sphfem case", "free text")
    dim: Literal[2, 3] = _f(..., "2 or 3")
    particles: Particles | None = Field(None, description="particle spacing and boundary layers (needed with fluid)")
    tank: Tank | None = Field(None, description="the tank (needed with fluid)")
    terrain: TerrainSpec | None = Field(None, description="3-D: the floor from an elevation raster; fluid blocks are "
                                        "cut where they lie under it (a lake: a box up to its level)")
    fluid: list[FluidBlock] = Field(default_factory=list, description="blocks of fluid ([[fluid]] tables): boxes, "
                                    "polygons (2-D), STL volumes (3-D)")
    material: list[Material] = Field(default_factory=list, description="fluid materials ([[material]] tables): "
                                     "density and rheology of each phase; a debris mixture from its Cv")
    source: list[Source] = Field(default_factory=list, description="rain and inlets ([[source]] tables)")
    obstacle: list[Obstacle] = Field(default_factory=list, description="rigid boxes ([[obstacle]] tables)")
    physics: Physics = Field(default_factory=Physics)
    time: Time
    output: Output = Field(default_factory=Output)
    compute: Compute = Field(default_factory=Compute, description="the hardware a run uses")
    solid: list[Solid] = Field(default_factory=list, description="deformable FEM bodies ([[solid]] tables); "
                               "in a fluid case each is an elastic obstacle coupled to the fluid")
    body: list[Body] = Field(default_factory=list, description="rigid bodies ([[body]] tables): boulders, logs, "
                             "floating boxes, gates; moved by the fluid, gravity and contacts")
    contact: list[Contact] = Field(default_factory=list, description="contact laws between pairs of materials "
                                   "([[contact]] tables); a pair not listed uses the defaults")
    coupling: Coupling = Field(default_factory=Coupling, description="SPH-FEM coupling")
    probe: list[Probe] = Field(default_factory=list, description="probes ([[probe]] tables)")

    @model_validator(mode="after")
    def _lengths(self) -> "Case":
        d = self.dim
        if not self.fluid and not self.solid and not self.body:
            raise ValueError("the case has neither [[fluid]] nor [[solid]] nor [[body]]: nothing to simulate")
        if self.particles is not None and self.particles.lattice == "bcc" and d != 3:
            raise ValueError(f"particles.lattice = 'bcc': only in a 3-D case (dim = {d}; in 2-D the square lattice "
                             "is stable at the default h/dx = 2)")
        if self.physics.dry_wall_debt and self.physics.wall_pressure != "dynamic":
            raise ValueError(f"physics.dry_wall_debt = true: only with wall_pressure = 'dynamic' (not "
                             f"{self.physics.wall_pressure!r}, whose walls take their pressure from the fluid)")
        for section in ("particles", "tank"):
            if (self.fluid or self.body) and getattr(self, section) is None:
                raise ValueError(f"{section}: missing section (needed with [[fluid]] and [[body]])")
        checks = [("tank.size", self.tank.size, d)] if self.tank is not None else []
        for k, b in enumerate(self.body):
            need = SHAPE_KEYS[b.shape] + {"free": [], "pinned": ["pivot"], "prescribed": ["velocity_table"]}[b.motion]
            for w in need:
                if getattr(b, w) is None:
                    raise ValueError(f"body[{k}].{w}: missing key (needed with shape = {b.shape!r}, motion = {b.motion!r})")
            if b.density is None and b.mass is None and b.motion != "prescribed":
                raise ValueError(f"body[{k}]: needs density or mass (motion = {b.motion!r})")
            if b.shape in ("polygon", "stl") and d != (2 if b.shape == "polygon" else 3):
                raise ValueError(f"body[{k}].shape = {b.shape!r}: only in a {5 - d}-D case")
            if b.fixed and b.motion != "free":
                raise ValueError(f"body[{k}].fixed: only with motion = 'free'")
            bad = [w for w in b.fixed if w in (("z", "rx", "ry") if d == 2 else ())]
            if bad:
                raise ValueError(f"body[{k}].fixed = {b.fixed}: {bad[0]!r} is not a degree of freedom in 2-D "
                                 "(x, y, rz)")
            rot = 1 if d == 2 else 3
            checks += [(f"body[{k}].{w}", getattr(b, w), n) for w, n in
                       (("min", d), ("max", d), ("centre", d), ("velocity", d), ("pivot", d), ("rotate", rot),
                        ("angular_velocity", rot), ("inertia", 1 if d == 2 else 6), ("translate", 3),
                        ("axis", 3)) if getattr(b, w) is not None]
            if b.axis is not None and d == 2:
                raise ValueError(f"body[{k}].axis: only in 3-D (a 2-D body turns about the out-of-plane axis)")
            checks += [(f"body[{k}].vertices[{j}]", v, 2) for j, v in enumerate(b.vertices or [])]
            for w, n in (("velocity_table", d + 1), ("angular_velocity_table", rot + 1)):
                table = getattr(b, w)
                if table is not None:
                    if b.motion != "prescribed":
                        raise ValueError(f"body[{k}].{w}: only with motion = 'prescribed'")
                    checks += [(f"body[{k}].{w}[{j}]", row, n) for j, row in enumerate(table)]
                    times = [row[0] for row in table if row]
                    if any(b2 <= a2 for a2, b2 in zip(times, times[1:])):
                        raise ValueError(f"body[{k}].{w}: the times (first column) must increase")
        if self.tank is not None:
            for key in ("periodic", "lid_velocity"):
                if getattr(self.tank, key) is not None:
                    checks.append((f"tank.{key}", getattr(self.tank, key), d))
        for k, sol in enumerate(self.solid):
            m = sol.mesh
            if m.kind in ("rectangle", "box"):
                need = 2 if m.kind == "rectangle" else 3
                if need != d:
                    raise ValueError(f"solid[{k}].mesh.kind = {m.kind!r}: a {need}-D mesh in a {d}-D case")
                checks += [(f"solid[{k}].mesh.{w}", getattr(m, w), d) for w in ("min", "max", "divisions")]
            elif m.kind == "polygon":
                if d != 2 or not m.vertices or len(m.vertices) < 3 or m.size is None:
                    raise ValueError(f"solid[{k}].mesh: 'polygon' needs dim = 2, 3 or more vertices and size")
                checks += [(f"solid[{k}].mesh.vertices[{j}]", v, 2) for j, v in enumerate(m.vertices)]
            elif m.path is None:
                raise ValueError(f"solid[{k}].mesh.path: missing key (needed with kind = 'file')")
            if (sol.element in ("t3", "t6")) != (d == 2):
                raise ValueError(f"solid[{k}].element = {sol.element!r}: not a {d}-D element (2-D: t3, t6; 3-D: t4, t10)")
            for j, fx in enumerate(sol.fix):
                checks += [(f"solid[{k}].fix[{j}].{w}", getattr(fx, w), d) for w in ("min", "max")]
            for j, ld in enumerate(sol.load):
                need = {"gravity": [], "nodal": ["position", "force"], "pressure": ["min", "max", "pressure"],
                        "traction": ["min", "max", "traction"]}[ld.kind]
                for w in need:
                    if getattr(ld, w) is None:
                        raise ValueError(f"solid[{k}].load[{j}].{w}: missing key (needed with kind = {ld.kind!r})")
                checks += [(f"solid[{k}].load[{j}].{w}", getattr(ld, w), d) for w in ("position", "force", "min", "max", "traction")
                           if getattr(ld, w) is not None]
        checks += [(f"solid[{k}].load[{j}].acceleration", ld.acceleration, d) for k, sol in enumerate(self.solid)
                   for j, ld in enumerate(sol.load) if ld.acceleration is not None]
        for k, b in enumerate(self.fluid):
            _shape_keys(f"fluid[{k}]", b, d, checks)
        checks += [(f"fluid[{k}].{w}", getattr(b, w), d) for k, b in enumerate(self.fluid) for w in ("min", "max", "velocity")
                   if getattr(b, w) is not None]
        for k, src in enumerate(self.source):
            n_pts = d - 1 if src.kind == "rain" else d
            checks += [(f"source[{k}].{w}", getattr(src, w), n_pts) for w in ("min", "max")]
            need = ["height", "intensity"] if src.kind == "rain" else ["velocity"]
            for w in need:
                if getattr(src, w) is None:
                    raise ValueError(f"source[{k}].{w}: missing key (needed with kind = {src.kind!r})")
            if src.velocity is not None:
                checks.append((f"source[{k}].velocity", src.velocity, d))
        for k, o in enumerate(self.obstacle):
            _shape_keys(f"obstacle[{k}]", o, d, checks)
            checks += [(f"obstacle[{k}].{w}", getattr(o, w), d) for w in ("min", "max") if getattr(o, w) is not None]
        if self.physics.gravity is not None:
            checks.append(("physics.gravity", self.physics.gravity, d))
        if self.terrain is not None:
            if d != 3 or not self.fluid:
                raise ValueError("terrain: needs dim = 3 and [[fluid]] (a raster is the floor of a 3-D tank)")
            checks += [(f"terrain.{w}", getattr(self.terrain, w), n) for w, n in (("crop", 4), ("offset", 3))
                       if getattr(self.terrain, w) is not None]
        for k, pr in enumerate(self.probe):
            if pr.kind in ("pressure", "velocity", "displacement", "moment"):
                checks.append((f"probe[{k}].position", pr.position, d))
            if pr.direction is not None:
                if pr.kind != "front":
                    raise ValueError(f"probe[{k}].direction: only for kind 'front'")
                checks.append((f"probe[{k}].direction", pr.direction, d - 1))
                if math.fsum(a * a for a in pr.direction) == 0.0:
                    raise ValueError(f"probe[{k}].direction = {pr.direction}: a direction needs a non-zero component")
            if pr.axis is not None:
                if pr.kind != "moment" or d != 3:
                    raise ValueError(f"probe[{k}].axis: only for kind 'moment' in a 3-D case")
                checks.append((f"probe[{k}].axis", pr.axis, 3))
                if math.fsum(a * a for a in pr.axis) == 0.0:
                    raise ValueError(f"probe[{k}].axis = {pr.axis}: a direction needs a non-zero component")
            elif pr.kind == "height":
                checks.append((f"probe[{k}].position", pr.position, d - 1))
        for key, value, n in checks:
            if value is None or len(value) != n:
                what = f"{n} numbers for dim = {d}" if "table" not in key else f"{n} numbers (t and the components)"
                raise ValueError(f"{key} = {value}: needs {what}")
        return self

    @property
    def h_over_dx(self) -> float:
        if self.particles is not None and self.particles.h_over_dx is not None:
            return self.particles.h_over_dx
        return 2.0 if self.dim == 2 else 3.0**0.5

    @property
    def inlet_layers(self) -> int:
        """Layers of an inlet's buffer: as deep as the kernel support 2h, and no fewer than the wall layers."""
        return max(self.particles.boundary_layers, math.ceil(2.0 * self.h_over_dx - 1e-9))

    @property
    def stagger(self) -> bool:
        if self.particles is not None and self.particles.stagger is not None:
            return self.particles.stagger
        return self.dim == 2

    @property
    def lattice(self) -> str:
        if self.particles is not None and self.particles.lattice is not None:
            return self.particles.lattice
        return "bcc" if self.dim == 3 and self.terrain is None else "cubic"

    @property
    def up(self) -> np.ndarray:
        """Unit vector against gravity in the case's frame: the world's up (heights, ``fluid.level``)."""
        g = np.asarray(self.gravity, dtype=float)
        return -g / max(float(np.linalg.norm(g)), 1e-300)

    @property
    def gravity(self) -> list[float]:
        """Gravity in the case's frame: physics.gravity (default 9.81 m/s^2 down the last axis), turned by
        tank.slope into the channel frame (x down the floor: g_x = g sin(slope), g_normal = -g cos(slope))."""
        if self.physics.gravity is not None:
            g = list(self.physics.gravity)
        else:
            g = [0.0] * self.dim
            g[-1] = -9.81
        slope = self.tank.slope if self.tank is not None else 0.0
        if slope != 0.0:
            a = math.radians(slope)
            gx, gz = g[0], g[-1]
            g[0] = gx * math.cos(a) - gz * math.sin(a)
            g[-1] = gx * math.sin(a) + gz * math.cos(a)
        return g
