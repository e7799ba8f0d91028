"""Property-based input hardening: hostile case files never crash `sphfem check` or `sphfem run`.

Documents are built from the schema's own keys (every key of every section, list tables at index 0) set to hostile
values (wrong types, NaN, inf, 0, negative, huge, empty lists, wrong lengths, tables where scalars belong),
with keys deleted and unknown keys added, starting from small valid cases; and raw bytes. Every document must end
with exit 0 or 2 and at most one line on stderr (never a traceback, never an internal error); those `check`
accepts must also `run` for 3 steps with exit 0, 2 or 3. The seed is fixed: the same inputs on every run.
"""

import copy
import math
import tempfile
import textwrap
import tomllib
import typing
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st
from pydantic import BaseModel

from sphfem.budget import particle_count
from sphfem.case import load_case
from sphfem.case.schema import Case
from tests.conftest import cli_in_process as cli

SOLID = """
[[solid]]
name = "gate"
element = "t3"
E = 1e6
nu = 0.3
density = 1100.0
mesh = { kind = "rectangle", min = [0.8, 0.0], max = [0.82, 0.1], divisions = [1, 4] }
[[solid.fix]]
min = [0.8, 0.0]
max = [0.82, 0.0]
"""

BASES = [textwrap.dedent(t) for t in (
    """
    dim = 2
    [particles]
    dx = 0.05
    [tank]
    size = [1.0, 0.5]
    [[fluid]]
    min = [0.0, 0.0]
    max = [0.3, 0.2]
    [[obstacle]]
    name = "block"
    min = [0.6, 0.0]
    max = [0.7, 0.1]
    [time]
    end = 0.01
    [[probe]]
    name = "F"
    kind = "force"
    obstacle = "block"
    [[probe]]
    name = "P"
    kind = "pressure"
    position = [1.0, 0.05]
    diameter = 0.02
    sampling = 1000.0
    [[source]]
    name = "rain"
    kind = "rain"
    min = [0.1]
    max = [0.3]
    height = 0.4
    intensity = 100.0
    """,
    """
    dim = 2
    [particles]
    dx = 0.05
    [tank]
    size = [1.0, 0.5]
    [[fluid]]
    min = [0.0, 0.0]
    max = [0.3, 0.2]
    [[material]]
    name = "mud"
    rheology = "bingham"
    tau_y = 10.0
    [physics]
    viscosity = "laminar"
    [time]
    end = 0.01
    [[probe]]
    name = "d"
    kind = "displacement"
    solid = "gate"
    position = [0.82, 0.1]
    """ + SOLID,
    """
    dim = 3
    [particles]
    dx = 0.1
    [tank]
    size = [1.0, 0.5, 0.5]
    [[fluid]]
    min = [0.0, 0.0, 0.0]
    max = [0.3, 0.5, 0.2]
    [time]
    end = 0.01
    [[probe]]
    name = "H"
    kind = "height"
    position = [0.1, 0.25]
    """,
    """
    dim = 2
    [time]
    end = 0.01
    """ + SOLID,
    """
    dim = 2
    [particles]
    dx = 0.05
    [tank]
    size = [1.0, 0.4]
    periodic = [true, false]
    lid = true
    lid_velocity = [0.1, 0.0]
    [[source]]
    name = "inlet"
    kind = "inlet"
    min = [0.3, 0.1]
    max = [0.3, 0.3]
    velocity = [0.5, 0.0]
    [[fluid]]
    min = [0.0, 0.0]
    max = [1.0, 0.1]
    [physics]
    c0 = 20.0
    wall_pressure = "mdbc"
    [time]
    end = 0.01
    [[probe]]
    name = "m"
    kind = "mass"
    """,
)]
BASE_DOCS = [tomllib.loads(t) for t in BASES]


def _models(annotation):
    """The pydantic models inside an annotation (Model, Model | None, list[Model])."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation], False
    found, is_list = [], False
    for arg in typing.get_args(annotation):
        sub, sub_list = _models(arg)
        found += sub
        is_list |= sub_list or (typing.get_origin(annotation) is list and bool(sub))
    return found, is_list


def schema_keys(model=Case, prefix=()) -> list[tuple]:
    """Every key path of the schema with its annotation: (('particles', 'dx'), float | ...), (('fluid', 0, 'min'), ...)."""
    keys = []
    for name, field in model.model_fields.items():
        path = prefix + (name,)
        keys.append((path, field.annotation))
        models, is_list = _models(field.annotation)
        for m in models:
            keys += schema_keys(m, path + ((0,) if is_list else ()))
    return keys


KEYS = schema_keys()

FLOATS = st.one_of(st.sampled_from([0.0, -0.0, -1.0, 1e-300, 1e-9, 1e-3, 0.5, 1.0, 3.0, 1e3, 1e9, 1e300, -1e300]),
                   st.floats(allow_nan=False, allow_infinity=False))
INTS = st.one_of(st.integers(-3, 12), st.sampled_from([2**31, 2**40, 10**6]))


def typed(annotation):
    """Values of the right type (they pass the type check) but hostile magnitudes, lengths and choices."""
    if annotation is float:
        return FLOATS
    if annotation is bool:
        return st.booleans()
    if annotation is int:
        return INTS
    if annotation is str:
        return st.text(max_size=12)
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if origin is typing.Literal:
        return st.sampled_from(args)
    if origin is list and args:
        return st.lists(typed(args[0]), max_size=5)
    options = [typed(a) for a in args if a is not type(None) and not (isinstance(a, type) and issubclass(a, BaseModel))]
    return st.one_of(*options) if options else st.just({})

HOSTILE = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, 0, 0.0, -1, -1.0, 1e308, -1e308, 1e-308, 10**30, -(10**30), "",
                     "x" * 500, True, False, [], [0.0], [1.0, 2.0, 3.0, 4.0], [[1.0]], [math.nan, 1.0], [-1.0, -1.0],
                     {}, {"a": 1}, [{}], [{"a": 1}], "rectangle", "file", "tait", "bingham", "pressure"]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.text(max_size=20),
    st.lists(st.floats(-10, 10), max_size=5),
)


def _set(doc, path, value):
    node = doc
    for k, part in enumerate(path[:-1]):
        nxt = path[k + 1]
        if isinstance(part, int):
            if not isinstance(node, list):
                return
            if not node:
                node.append({})
            node = node[0]
        else:
            if not isinstance(node, dict):
                return
            if part not in node or not isinstance(node[part], dict | list):
                node[part] = [] if isinstance(nxt, int) else {}
            node = node[part]
    last = path[-1]
    if isinstance(node, dict):
        if value is _DELETE:
            node.pop(last, None)
        else:
            node[last] = value


_DELETE = object()


@st.composite
def documents(draw):
    doc = copy.deepcopy(draw(st.sampled_from(BASE_DOCS)))
    for _ in range(draw(st.integers(1, 3))):
        path, annotation = draw(st.sampled_from(KEYS))
        action = draw(st.sampled_from(["typed"] * 5 + ["hostile"] * 3 + ["delete", "unknown"]))
        if action == "delete":
            _set(doc, path, _DELETE)
        elif action == "unknown":
            _set(doc, path[:-1] + (draw(st.sampled_from(["dxx", "foo", "Size", "1"])),), copy.deepcopy(draw(HOSTILE)))
        else:
            _set(doc, path, copy.deepcopy(draw(typed(annotation) if action == "typed" else HOSTILE)))
    return tomli_w.dumps(doc).encode()


def assert_clean(rc, err, allowed, what):
    assert rc in allowed, f"{what}: exit {rc}: {err}"
    assert "Traceback" not in err and len(err.strip().splitlines()) <= 1, f"{what}: {err}"


SEEN = {"accepted": 0, "ran": 0, "total": 0}
MAX_RUN_PARTICLES = 2e5


@pytest.mark.xdist_group("fuzz")  # the next test reads this one's tally: one worker for both (--dist loadgroup)
@seed(20261215)
@settings(max_examples=600, deadline=None, database=None, suppress_health_check=list(HealthCheck))
@given(st.one_of(documents(), documents(), documents(), st.binary(max_size=400)))
def test_hostile_documents_never_crash(data):
    SEEN["total"] += 1
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "case.toml"
        path.write_bytes(data)
        rc, err = cli("check", str(path))
        assert_clean(rc, err, (0, 2), "check")
        if rc != 0:
            return
        SEEN["accepted"] += 1
        case = load_case(path)
        if particle_count(case) > MAX_RUN_PARTICLES:  # accepted, and legitimately large: too slow to run here
            return
        rc, err = cli("run", str(path), "--out", str(Path(tmp) / "run"), "--quiet", "--set", "time.max_steps=3",
                      "--set", "output.vtk=false")
        lines = err.strip().splitlines()
        assert rc in (0, 2, 3), f"run: exit {rc}: {err}"
        assert "Traceback" not in err and not any(line.startswith("sphfem: internal error") for line in lines), err
        if rc == 2:
            assert len(lines) == 1, err
        SEEN["ran"] += 1


@pytest.mark.xdist_group("fuzz")
def test_fuzz_reached_the_runs():
    """The generated inputs are not all refused at the first key: enough pass `check` to exercise `run`."""
    if SEEN["total"] == 0:
        pytest.skip("run together with test_hostile_documents_never_crash")
    assert SEEN["total"] >= 600 and SEEN["accepted"] >= 30, SEEN
