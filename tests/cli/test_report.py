"""`sphfem report`: the files exist, the images are whole pictures of the expected size, the page's links resolve."""

import subprocess
import sys
from html.parser import HTMLParser

import matplotlib.pyplot as plt
import numpy as np
import pytest
from PIL import Image

from sphfem import read_run
from sphfem.case import load_case
from sphfem.results.report import DPI, FIGSIZE, report
from sphfem.simulation import Simulation
from tests.conftest import CASES


class Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.links = []

    def handle_starttag(self, tag, attrs):
        self.links += [v for k, v in attrs if k in ("src", "href")]


RUNS = {
    "2-D with an elastic plate": ("dam_break_elastic_plate_2d.toml", ["particles.dx=0.02", "time.end=0.03",
                                                                      "output.interval=0.01"], 800),
    "3-D": ("spheric_test2.toml", ["particles.dx=0.06", "time.end=0.02", "output.interval=0.005"], 1280),
}


@pytest.mark.parametrize("label", list(RUNS))
def test_report(tmp_path, label):
    name, overrides, width = RUNS[label]
    out = tmp_path / "run"
    Simulation(load_case(CASES / name, overrides), out, CASES).run()
    run = read_run(out)
    assert run.probes["t"][0] == 0.0 and len(run.snapshots) >= 4
    page = report(out)
    folder = out / "report"
    parser = Links()
    parser.feed(page.read_text())
    assert parser.links
    for link in parser.links:
        assert (folder / link).resolve().exists(), link
    kinds = {pr.kind for pr in run.case.probe}
    figures = sorted(folder.glob("probes_*.png"))
    assert len(figures) == len(kinds)
    for f in figures + [folder / "design.png"]:
        img = plt.imread(f)
        assert img.shape[1] == FIGSIZE[0] * DPI and img.std() > 0.01, f  # a picture, not a blank
    snaps = sorted(folder.glob("snapshot_*.png"))
    assert len(snaps) == 4
    for f in snaps:
        img = plt.imread(f)
        assert img.shape[1] == width and img.shape[0] >= 300 and img.std() > 0.01, f
    with Image.open(folder / "flow.gif") as gif:
        assert gif.n_frames == len(run.snapshots)
    assert not list(folder.glob("frame_*"))
    if label.startswith("2-D"):  # the design numbers of the plate are in the page
        assert "force_peak" in page.read_text() and "plate" in run.summary["design"]


def test_report_command_and_a_folder_that_is_no_run(tmp_path):
    out = tmp_path / "run"
    Simulation(load_case(CASES / "dam_break_2d.toml", ["time.end=0.01", "output.interval=0.005"]), out).run()
    cmd = [sys.executable, "-m", "sphfem.cli", "report"]
    res = subprocess.run(cmd + [str(out), "--quiet", "--times", "0,0.01", "--color", "speed", "--no-movie"],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert len(list((out / "report").glob("snapshot_*.png"))) == 2 and not (out / "report" / "flow.gif").exists()
    res = subprocess.run(cmd + [str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "not a run folder" in res.stderr
    res = subprocess.run(cmd + [str(out), "--color", "vorticity"], capture_output=True, text=True, timeout=300)
    assert res.returncode == 2 and "--color 'vorticity'" in res.stderr


def test_read_run_gives_the_probes_and_the_summary(tmp_path):
    out = tmp_path / "run"
    sim = Simulation(load_case(CASES / "dam_break_2d.toml", ["time.end=0.01", "output.interval=0.005"]), out)
    summary = sim.run()
    run = read_run(out)
    assert run.summary["steps"] == summary["steps"]
    assert list(run.probes.dtype.names) == sim.probe_columns
    assert np.allclose(run.probes["t"], [r[0] for r in sim.probe_rows], rtol=1e-8)
    t, files = run.snapshot_near(0.006)
    assert t == pytest.approx(0.005, abs=2e-4) and files["fluid"].exists()  # the first step at or after 0.005 s


@pytest.mark.browser
def test_report_in_a_real_browser(tmp_path):
    """Headless Chromium (Debian's `chromium`) loads the page: every image decodes, and the screenshot shows the
    plots (a good part of the page is drawn, not a blank or broken layout)."""
    import shutil

    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        pytest.skip("no chromium (apt install chromium)")
    out = tmp_path / "run"
    Simulation(load_case(CASES / "dam_break_elastic_plate_2d.toml", ["particles.dx=0.02", "time.end=0.03",
                                                                     "output.interval=0.01"]), out, CASES).run()
    page = report(out)
    check = page.with_name("check.html")
    script = ("<script>window.onload=function(){var im=[].slice.call(document.images);document.title='loaded:'+"
              "im.filter(function(i){return i.complete&&i.naturalWidth>0}).length+'/'+im.length;}</script></body>")
    check.write_text(page.read_text().replace("</body>", script))
    flags = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--virtual-time-budget=5000"]
    dom = subprocess.run(flags + ["--dump-dom", check.as_uri()], capture_output=True, text=True, timeout=120).stdout
    n = len(list((out / "report").glob("*.png"))) + len(list((out / "report").glob("*.gif")))
    assert f"<title>loaded:{n}/{n}</title>" in dom
    shot = tmp_path / "page.png"
    subprocess.run(flags + [f"--screenshot={shot}", "--window-size=1280,2400", page.as_uri()], capture_output=True,
                   timeout=120)
    img = np.asarray(Image.open(shot).convert("L"), float) / 255
    assert img.shape == (2400, 1280)
    drawn = img < 0.9
    assert drawn.mean() > 0.015  # text, tables, axes and curves (0.028 measured), not an empty page
    plots = drawn[1200:, 20:830]  # below the tables: the plots, 800 pixels wide in the left column
    assert plots.mean() > 0.01 and drawn[1200:, 900:].mean() < 0.2 * plots.mean()  # not squeezed or spilled
