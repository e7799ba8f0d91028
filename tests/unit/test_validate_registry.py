"""The validation set: the README's table is the one `sphfem validate --quick` writes (same benchmarks and targets,
in order), and every benchmark's case is shipped."""

import re

from sphfem.paths import CASES
from sphfem.results.validate import BENCHMARKS, ELSEWHERE, README_BEGIN, README_END
from tests.conftest import ROOT


def test_readme_table_is_the_registry():
    text = (ROOT / "README.md").read_text()
    table = text.split(README_BEGIN, 1)[1].split(README_END, 1)[0]
    targets = re.findall(r"^\| [^|]* \| [^|]* \| ([a-zA-Z0-9_.]+): ", table, flags=re.M)
    assert targets == [t.metric for b in BENCHMARKS for t in b.targets]
    for b in BENCHMARKS:
        assert f"(`{b.case}`)" in table and (CASES / b.case).exists()
    for name in ELSEWHERE:
        assert name in table
