"""Make docs/demo.png, the README's picture, with `sphfem report`: the embedded demo (2-D dam break against a
block) run to its end, its report's snapshots at three times stacked over its force plot.

    python docs/figure_demo.py
"""

import tempfile
from importlib import resources
from pathlib import Path

from PIL import Image

from sphfem.case import load_case
from sphfem.results.report import report
from sphfem.simulation import Simulation

HERE = Path(__file__).parent


def main() -> None:
    case = load_case(resources.files("sphfem").joinpath("demo.toml").read_text())
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "demo"
        Simulation(case, out).run()
        report(out, times=[0.0, 0.45, 0.9], movie=False)
        parts = [Image.open(out / "report" / f"snapshot_{k}.png").convert("RGB") for k in range(3)]
        parts.append(Image.open(out / "report" / "probes_forces.png").convert("RGB"))
        width = max(p.width for p in parts)
        sheet = Image.new("RGB", (width, sum(p.height for p in parts)), "white")
        y = 0
        for p in parts:
            sheet.paste(p, ((width - p.width) // 2, y))
            y += p.height
        sheet.save(HERE / "demo.png", optimize=True)


if __name__ == "__main__":
    main()
