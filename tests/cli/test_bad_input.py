"""Malformed case files: one line on stderr naming the key, exit status 2, never a traceback."""

import subprocess
import sys
import textwrap

import pytest

from tests.conftest import cli_in_process

GOOD = textwrap.dedent(
    """
    dim = 2
    [particles]
    dx = 0.01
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
    """
)

STIFF = textwrap.dedent(
    """
    [[solid]]
    name = "s"
    element = "t3"
    E = 1e30
    nu = 0.3
    density = 1000.0
    mesh = { kind = "rectangle", min = [0.8, 0.0], max = [0.9, 0.1], divisions = [2, 2] }
    """
)

BAD = {
    "unknown key": (GOOD.replace("dx = 0.01", "dx = 0.01\ndxx = 2"), "particles.dxx: unknown key"),
    "unknown section": (GOOD + "\n[solver]\nfoo = 1\n", "solver: unknown section"),
    "wrong type": (GOOD.replace("end = 0.01", 'end = "soon"'), "time.end = 'soon'"),
    "negative dx": (GOOD.replace("dx = 0.01", "dx = -0.01"), "particles.dx = -0.01"),
    "missing section": (GOOD.replace("[time]\nend = 0.01", ""), "time: missing section"),
    "missing key": (GOOD.replace("size = [1.0, 0.5]", ""), "tank.size: missing"),
    "invalid toml": (GOOD.replace("dim = 2", "dim = = 2"), "invalid TOML"),
    "fluid outside tank": (GOOD.replace("max = [0.3, 0.2]", "max = [1.3, 0.2]"), "fluid[0]: box"),
    "fluid overlaps obstacle": (GOOD.replace("max = [0.3, 0.2]", "max = [0.65, 0.2]"), "fluid[0] (fluid) overlaps obstacle[0]"),
    "wrong vector length": (GOOD.replace("size = [1.0, 0.5]", "size = [1.0, 0.5, 1.0]"), "tank.size = [1.0, 0.5, 1.0]"),
    "bad kernel name": (GOOD + "\n[physics]\nkernel = \"gauss\"\n", "physics.kernel = 'gauss'"),
    "bad dim": (GOOD.replace("dim = 2", "dim = 4"), "dim = 4"),
    "force probe with two targets": (GOOD.replace('obstacle = "block"', 'obstacle = "block"\nsolid = ""'),
                                     "probe[0]: 'force' takes one of obstacle, solid or body, not obstacle and solid"),
    "bcc lattice in 2-D": (GOOD.replace("dx = 0.01", 'dx = 0.01\nlattice = "bcc"'), "particles.lattice = 'bcc': only in a 3-D case"),
    "probe on unknown obstacle": (GOOD.replace('obstacle = "block"', 'obstacle = "wall"'),
                                  "probe[0]: 'force' needs obstacle = one of ['block']"),
    "empty fluid list": ("fluid = []\n" + GOOD.replace("[[fluid]]\nmin = [0.0, 0.0]\nmax = [0.3, 0.2]", ""),
                         "neither [[fluid]] nor [[solid]]"),
    "sensor face off the walls": (GOOD + '\n[[probe]]\nname = "P"\nkind = "pressure"\nposition = [0.5, 0.2]\ndiameter = 0.01\n',
                                  "probe[1].position = [0.5, 0.2]: a sensor face"),
    "sensor face and size": (GOOD + '\n[[probe]]\nname = "P"\nkind = "pressure"\nposition = [1.0, 0.05]\ndiameter = 0.01\n'
                             'size = 0.01\n', "probe[1].size = 0.01: give diameter"),
    "sampling on a force probe": (GOOD.replace('obstacle = "block"', 'obstacle = "block"\nsampling = 1000.0'),
                                  "probe[0].sampling = 1000.0: only for kind 'pressure'"),
    "wall reading in the fluid": (GOOD + '\n[[probe]]\nname = "P"\nkind = "pressure"\nposition = [0.5, 0.2]\n'
                                  'reading = "wall"\n', "probe[1].position = [0.5, 0.2]: reading = 'wall' needs"),
    "reading on a force probe": (GOOD.replace('obstacle = "block"', 'obstacle = "block"\nreading = "fluid"'),
                                 "probe[0].reading = 'fluid': only for kind 'pressure'"),
    "unknown reading": (GOOD + '\n[[probe]]\nname = "P"\nkind = "pressure"\nposition = [1.0, 0.05]\n'
                        'reading = "membrane"\n', "probe[1].reading = 'membrane'"),
    "negative sampling": (GOOD + '\n[[probe]]\nname = "P"\nkind = "pressure"\nposition = [1.0, 0.05]\nsampling = -1.0\n',
                          "probe[1].sampling = -1.0"),
    "unknown scheme": (GOOD + "\n[physics]\nscheme = \"godunov\"\n", "physics.scheme = 'godunov'"),
    "unknown solid initial state": (GOOD.replace("[time]", "[[solid]]\nname = \"s\"\nelement = \"t3\"\nE = 1e6\nnu = 0.3\n"
                                                 "density = 1000.0\ninitial = \"relaxed\"\nmesh = { kind = \"rectangle\", "
                                                 "min = [0.8, 0.0], max = [0.9, 0.1], divisions = [2, 2] }\n[time]"),
                                    "solid[0].initial = 'relaxed'"),
    "dx too large": (GOOD.replace("dx = 0.01", "dx = 0.4"), "tank.size[1] = 0.5"),
    "unknown material": (GOOD.replace("max = [0.3, 0.2]", 'max = [0.3, 0.2]\nmaterial = "mud"'),
                         "fluid[0].material = 'mud': no such [[material]]"),
    "sediment without Cv": (GOOD + '\n[[material]]\nname = "mud"\nsediment = "glenwood_1"\n',
                            "material[0].sediment = 'glenwood_1': needs Cv"),
    "bad sediment": (GOOD + '\n[[material]]\nname = "mud"\nCv = 0.4\nsediment = "clay"\n',
                     "material[0].sediment = 'clay'"),
    "bingham without laminar": (GOOD + '\n[[material]]\nname = "mud"\nrheology = "bingham"\ntau_y = 10.0\n',
                                "material[0].rheology = 'bingham': needs physics.viscosity"),
    "fluid blocks overlap": (GOOD.replace("[[obstacle]]", "[[fluid]]\nmin = [0.2, 0.1]\nmax = [0.4, 0.3]\n[[obstacle]]"),
                             "fluid[1] (fluid) overlaps fluid[0]"),
    "rain in the wall": (GOOD + '\n[[source]]\nname = "r"\nkind = "rain"\nmin = [-0.1]\nmax = [0.5]\n'
                         'height = 0.4\nintensity = 50.0\n', "source[0]: rain area min [-0.1]"),
    "rain over the obstacle": (GOOD + '\n[[source]]\nname = "r"\nkind = "rain"\nmin = [0.5]\nmax = [0.8]\n'
                               'height = 0.05\nintensity = 50.0\n', "overlaps obstacle[0]"),
    "rain too intense": (GOOD + '\n[[source]]\nname = "r"\nkind = "rain"\nmin = [0.4]\nmax = [0.5]\n'
                         'height = 0.4\nintensity = 1e8\n', "source[0].intensity = 1e+08 mm/h"),
    "inlet buffer in the wall": (GOOD + '\n[[source]]\nname = "in"\nkind = "inlet"\nmin = [0.01, 0.3]\n'
                                 'max = [0.01, 0.4]\nvelocity = [1.0, 0.0]\n', "overlaps the tank's walls"),
    "inlet not flat": (GOOD + '\n[[source]]\nname = "in"\nkind = "inlet"\nmin = [0.4, 0.3]\n'
                       'max = [0.5, 0.4]\nvelocity = [1.0, 0.0]\n', "must be flat along exactly one axis"),
    "inlet velocity along its face": (GOOD + '\n[[source]]\nname = "in"\nkind = "inlet"\nmin = [0.5, 0.3]\n'
                                      'max = [0.5, 0.4]\nvelocity = [1.0, 1.0]\n', "must be normal to its face"),
    "cylinder without a square footprint": (GOOD.replace('name = "block"', 'name = "block"\nshape = "cylinder"')
                                            .replace("max = [0.7, 0.1]", "max = [0.7, 0.2]"),
                                            "a cylinder's box needs a square footprint"),
    "misspelt key": (GOOD + "\n[physics]\nkernal = \"muller\"\n", "did you mean 'physics.kernel'?"),
    "NaN value": (GOOD.replace("end = 0.01", "end = nan"), "time.end = nan: Input should be a finite number"),
    "infinite value": (GOOD.replace("size = [1.0, 0.5]", "size = [inf, 0.5]"), "tank.size[0] = inf"),
    "more memory than the machine": (GOOD.replace("dx = 0.01", "dx = 1e-6"), "particles.dx: the case needs about"),
    "solid too stiff for the fluid step": (GOOD.replace("[time]", STIFF + "[time]"),
                                           "more than 10000 FEM sub-steps per fluid step"),
    "solid alone too stiff": ("dim = 2\n" + STIFF + "[time]\nend = 1.0\n", "more than 1e+08"),
    "periodic vertical axis under gravity": (GOOD.replace("size = [1.0, 0.5]", "size = [1.0, 0.5]\nperiodic = [true, true]"),
                                              "the vertical axis can be periodic only without vertical gravity"),
    "background pressure at a free surface": (GOOD + "\n[physics]\nbackground_pressure = 100.0\n",
                                              "physics.background_pressure = 100: needs a closed box"),
    "fluid velocity of the wrong length": (GOOD.replace("max = [0.3, 0.2]", "max = [0.3, 0.2]\nvelocity = [1.0, 0.0, 0.0]"),
                                           "fluid[0].velocity"),
}


def run_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "sphfem.cli", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=120)


@pytest.mark.parametrize("name", list(BAD))
def test_bad_case_gives_one_line_and_status_2(tmp_path, name):
    """``sphfem check`` called in this process (an interpreter's start-up per case cost the suite a minute; the
    tests below run the command itself)."""
    text, expected = BAD[name]
    path = tmp_path / "case.toml"
    path.write_text(text)
    rc, err = cli_in_process("check", str(path))
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert lines[0].startswith("sphfem: error: ")
    assert expected in lines[0]


def test_binary_file_gives_one_line(tmp_path):
    """An .stl or .msh passed by mistake (check and run): one line, status 2."""
    path = tmp_path / "body.stl"
    path.write_bytes(bytes(range(256)) * 20)
    for command in ("check", "run"):
        res = run_cli(command, str(path), *(["--out", str(tmp_path / "out")] if command == "run" else []))
        assert res.returncode == 2, res.stderr
        assert res.stderr.count("\n") == 1 and "not a TOML case file" in res.stderr


def test_check_piped_to_a_closed_reader(tmp_path):
    """`sphfem check case | head -1`: the reader leaves early (here: before the first line); no BrokenPipeError traceback."""
    path = tmp_path / "case.toml"
    path.write_text(GOOD)
    cmd = f"{sys.executable} -m sphfem.cli check {path} | true"  # the reader is gone before the first line
    res = subprocess.run(cmd, shell=True, capture_output=True, text=True, timeout=120)
    assert "Traceback" not in res.stderr and "Error" not in res.stderr, res.stderr


def test_missing_file_and_bad_override(tmp_path):
    res = run_cli("check", str(tmp_path / "nope.toml"))
    assert res.returncode == 2 and "cannot read the case file" in res.stderr
    path = tmp_path / "case.toml"
    path.write_text(GOOD)
    res = run_cli("check", str(path), "--set", "time.cfl=2")
    assert res.returncode == 2 and "time.cfl = 2" in res.stderr and len(res.stderr.strip().splitlines()) == 1
    res = run_cli("check", str(path), "--set", "time")
    assert res.returncode == 2 and "expected KEY=VALUE" in res.stderr
    # a list index written the Python way names the key (it once made an internal error)
    res = run_cli("check", str(path), "--set", "fluid[0].max=[0.1, 0.1]")
    assert res.returncode == 2 and "fluid[0]: unknown section" in res.stderr, res.stderr
    assert len(res.stderr.strip().splitlines()) == 1


def test_good_case_checks(tmp_path):
    path = tmp_path / "case.toml"
    path.write_text(GOOD)
    res = run_cli("check", str(path))
    assert res.returncode == 0, res.stderr
    assert "particles" in res.stdout and "c0" in res.stdout and "first dt" in res.stdout


def test_overrides_leave_the_callers_dict_alone():
    """A case given as a dict with overrides: the overrides go into the loaded case, not into the caller's dict."""
    import tomllib

    from sphfem.case import load_case

    data = tomllib.loads(GOOD)
    before = tomllib.loads(GOOD)
    case = load_case(data, ["time.end=0.5", "physics.nu=0.01"])
    assert case.time.end == 0.5 and data == before
