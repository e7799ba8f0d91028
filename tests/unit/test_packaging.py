"""Every data file the package opens with importlib.resources is listed in pyproject's package-data, so that a
plain (non-editable) ``pip install .`` ships it: the README's first command runs the embedded demo this way."""

import fnmatch
import re
import tomllib

from tests.conftest import ROOT


def test_resources_are_package_data():
    patterns = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]["sphfem"]
    used = set()
    for path in (ROOT / "src" / "sphfem").rglob("*.py"):
        used |= set(re.findall(r'joinpath\("([^"]+)"\)', path.read_text()))
    assert "demo.toml" in used
    for name in used:
        assert any(fnmatch.fnmatch(name, p) for p in patterns), f"{name} is not in package-data {patterns}"
        assert (ROOT / "src" / "sphfem" / name).exists()
