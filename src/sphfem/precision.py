"""The working precision of the pair pass: float64 (the default) or float32 (``[compute] precision``).

numba types a Python float literal as float64 and promotes float32 arithmetic that meets one (``x * 0.5`` with
``x`` float32 is float64), so compiling the physics for float32 arrays alone would still compute in float64. The
float32 build of a module is therefore the same source with every float literal (and ``math.pi``) typed
float32: :func:`module` loads ``sphfem.<name>`` again as ``sphfem._float32.<name>``, its syntax tree rewritten so
that each float literal ``c`` reads ``_real_(c)``, with ``_real_ = numpy.float32``, and its relative imports
resolved inside ``sphfem._float32`` (the float32 build of ``sph.terms`` calls the float32 build of
``sph.kernels``). The rewritten source is written to a cache folder (:func:`_source_dir`), so that numba caches
the build under a file of its own and a traceback shows the code that ran. One source of physics, two builds;
the float64 build is the module itself, untouched.

What the rewrite cannot see, a float32 argument meeting an int64 (``x * i``: float64 in numba), is kept out of
the physics by writing such constants as floats (``2.0 * h``, not ``2 * h``): ``tests/unit/test_precision.py``
compiles the float32 pair pass and counts its float64 values.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import importlib
import importlib.abc
import importlib.util
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

PREFIX = "sphfem._float32"


class _Real32(ast.NodeTransformer):
    """Float literals and ``math.pi`` -> ``_real_(...)``."""

    def visit_Constant(self, node: ast.Constant):
        if type(node.value) is float:
            return ast.copy_location(ast.Call(ast.Name("_real_", ast.Load()), [node], []), node)
        return node

    def visit_Attribute(self, node: ast.Attribute):
        self.generic_visit(node)
        if isinstance(node.value, ast.Name) and node.value.id == "math" and node.attr in ("pi", "e", "inf"):
            return ast.copy_location(ast.Call(ast.Name("_real_", ast.Load()), [node], []), node)
        return node

    def visit_JoinedStr(self, node):  # f-strings hold no arithmetic
        return node

    def visit_arg(self, node):  # annotations are not code
        return node

    def visit_AnnAssign(self, node: ast.AnnAssign):
        node.value = self.visit(node.value) if node.value is not None else None
        return node

    def visit_FunctionDef(self, node: ast.FunctionDef):
        node.returns = None
        node.body = [self.visit(b) for b in node.body]
        node.args.defaults = [self.visit(d) for d in node.args.defaults]
        node.args.kw_defaults = [self.visit(d) if d is not None else None for d in node.args.kw_defaults]
        node.decorator_list = [self.visit(d) for d in node.decorator_list]
        return node


@functools.cache
def _source_dir() -> Path:
    """Where the rewritten sources go: under numba's cache folder (``NUMBA_CACHE_DIR``), else the user's cache
    folder, in a folder of this installation's own (two installations must not share one: numba keys its cache on
    a source file's time stamp, and each would rewrite the other's file); a temporary folder where neither can be
    written."""
    here = str(Path(__file__).resolve().parent)
    tag = hashlib.sha1(here.encode()).hexdigest()[:12]
    bases = [os.environ.get("NUMBA_CACHE_DIR"), os.environ.get("XDG_CACHE_HOME"), os.path.expanduser("~/.cache")]
    for base in bases:
        if not base:
            continue
        out = Path(base) / "sphfem" / f"float32-{tag}"
        try:
            out.mkdir(parents=True, exist_ok=True)
            if os.access(out, os.W_OK):
                return out
        except OSError:
            continue
    return Path(tempfile.mkdtemp(prefix="sphfem-float32-"))


def rewrite(source: str) -> str:
    """The float32 source of a module: every float literal typed float32."""
    tree = _Real32().visit(ast.parse(source))
    return ast.unparse(ast.fix_missing_locations(tree))


class _Finder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Imports ``sphfem._float32.X`` as the float32 build of ``sphfem.X``."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname != PREFIX and not fullname.startswith(PREFIX + "."):
            return None
        original = "sphfem" + fullname[len(PREFIX):]
        spec = importlib.util.find_spec(original)
        if spec is None or spec.origin is None:
            return None
        package = spec.submodule_search_locations is not None
        out = importlib.util.spec_from_loader(fullname, self, origin=spec.origin, is_package=package)
        out.loader_state = spec.origin
        return out

    def create_module(self, spec):
        return None

    def exec_module(self, module):
        rel = module.__name__[len(PREFIX):].lstrip(".").replace(".", os.sep)
        if module.__spec__.submodule_search_locations is not None:  # a package: its modules only, not its init
            module.__path__ = [str(_source_dir() / rel)]
            return
        origin = Path(module.__spec__.loader_state)
        out = _source_dir() / (rel + ".py")
        text = rewrite(origin.read_text())
        out.parent.mkdir(parents=True, exist_ok=True)
        if not out.exists() or out.read_text() != text:  # numba keys its cache on the file's time stamp
            tmp = out.with_suffix(f".{os.getpid()}.tmp")
            tmp.write_text(text)
            os.replace(tmp, out)
        module.__file__ = str(out)
        module.__dict__["_real_"] = np.float32
        exec(compile(text, str(out), "exec"), module.__dict__)


_FINDER = _Finder()


def module(name: str, precision: str = "float64"):
    """``sphfem.<name>`` built for ``precision`` ("float64": the module itself)."""
    if precision == "float64":
        return importlib.import_module("sphfem." + name)
    if precision != "float32":
        raise ValueError(f"precision {precision!r}: float64 or float32")
    if _FINDER not in sys.meta_path:
        sys.meta_path.insert(0, _FINDER)
    return importlib.import_module(PREFIX + "." + name)


__all__ = ["module", "rewrite"]
