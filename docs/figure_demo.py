"""Make docs/demo.png, the README's picture: the embedded demo (2-D dam break against a block) at three times.

    python docs/figure_demo.py
"""

from importlib import resources
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from sphfem.case import load_case  # noqa: E402
from sphfem.simulation import Simulation  # noqa: E402

HERE = Path(__file__).parent


def main() -> None:
    case = load_case(resources.files("sphfem").joinpath("demo.toml").read_text(), ["output.vtk=false"])
    sim = Simulation(case)
    times = [0.0, 0.45, 0.9]
    fig, axes = plt.subplots(len(times) + 1, 1, figsize=(8, 9.5), constrained_layout=True,
                             gridspec_kw={"height_ratios": [1] * len(times) + [0.9]})
    force = []
    for ax, t in zip(axes, times):
        while sim.t < t:
            sim.step()
            force.append((sim.t, *sim.sample()[2:4]))
        s = sim.state
        fl = s.fluid == 1
        sc = ax.scatter(s.pos[fl, 0], s.pos[fl, 1], c=s.p[fl] / 1e3, s=1.5, cmap="viridis", vmin=0, vmax=4)
        ax.scatter(s.pos[~fl, 0], s.pos[~fl, 1], c="0.5", s=0.5)
        ax.set(aspect="equal", xlim=(-0.05, 1.66), ylim=(-0.05, 0.62), title=f"t = {sim.t:.2f} s")
        ax.set_xticks([])
        ax.set_yticks([])
    fig.colorbar(sc, ax=axes[: len(times)], label="pressure (kPa)", shrink=0.6)
    f = np.array(force)
    axes[-1].plot(f[:, 0], f[:, 1], "k", lw=1)
    axes[-1].set(xlabel="t (s)", ylabel="F_x on block (N/m)", title="horizontal force on the block")
    axes[-1].grid(alpha=0.3)
    fig.savefig(HERE / "demo.png", dpi=110)


if __name__ == "__main__":
    main()
