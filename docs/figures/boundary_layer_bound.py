"""The figure that opens docs/boundary-layer-bound.md: the boundary layer's ultimate bound in the
(y_tilde, theta_tilde) plane with the adversarial runs of its "Numerical checks" inside it.

    python docs/figures/boundary_layer_bound.py [--out docs/boundary_layer_bound.png] [--force]

The runs are the continuous-time reference (cosim.experiments.reference, DOP853), the paper's
design with phi = 0.05 on a 400 m line, initial error (0.1 m, 0), both bounds of the disturbance
in antiphase at twice the layer's natural frequency; the last half of each 120 s run is drawn.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))  # the checkout's packages, installed or not

from cosim.experiments.reference import simulate_reference  # noqa: E402
from cosim.experiments.scenarios import resolve_path  # noqa: E402
from ism_controller.boundary_layer import layer_bound  # noqa: E402
from ism_controller.design import DesignParameters  # noqa: E402

from figure_cli import figure_command  # noqa: E402  (docs/figures/, the script's folder)

PHI = 0.05
LINE = '{"start": [0, 0, 0], "segments": [{"line": 400}]}'
T_END = 120.0
#: the profiles of the page's table, at d1_freq = 2 omega_n/(2 pi) = 0.9115 Hz
PROFILES = ("antiphase_sine", "antiphase_square")
D_FREQ = 0.9115


def draw(out: Path, t_end: float = T_END) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    design = DesignParameters()
    bound = layer_bound(design, PHI, resolve_path(LINE, design))
    y_low, y_high = 1e3 * bound.y_tilde_min, 1e3 * bound.y_tilde_max
    th_max = 1e3 * bound.theta_tilde_max
    y0 = 1e3 * bound.Y0
    fig, ax = plt.subplots(figsize=(7.0, 4.2), dpi=90)
    ax.add_patch(plt.Rectangle((y_low, -th_max), y_high - y_low, 2 * th_max, fill=True,
                               facecolor="0.92", edgecolor="k", lw=1.2,
                               label=r"ultimate bound (B): $\tilde y$, $1-\cos\tilde\theta \leq \gamma\phi$"))
    ax.axvline(-y0, color="k", ls="--", lw=0.8)
    ax.axvline(y0, color="k", ls="--", lw=0.8, label=r"$|\tilde y| \leq Y_0$ (the invariant set K)")
    times = np.linspace(0.0, t_end, int(t_end / 0.005) + 1)
    late = times >= t_end / 2
    for profile, color in zip(PROFILES, ("tab:blue", "tab:orange")):
        run = simulate_reference((0.0, 0.1, 0.0), times, PHI, path_name=LINE, disturbance=profile,
                                 d1_freq=D_FREQ, d2_freq=D_FREQ)
        ax.plot(1e3 * run["y_tilde"][late], 1e3 * run["theta_tilde"][late], color=color, lw=0.8,
                label=f"{profile}, last half of {t_end:g} s")
    ax.set_xlabel(r"$\tilde y$ (y_tilde) [mm]")
    ax.set_ylabel(r"$\tilde\theta$ (theta_tilde) [mrad]")
    ax.set_title(rf"paper's design, $\phi$ = {PHI}, straight line: the adversarial runs stay inside")
    ax.set_xlim(-1.15 * y0, 1.15 * y0)
    ax.set_ylim(-1.3 * th_max, 1.3 * th_max)
    ax.legend(loc="lower center", fontsize=8, framealpha=0.9, ncol=2)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def main(argv=None) -> int:
    def options(parser):
        parser.add_argument("--t-end", type=float, default=T_END, help="length of each run [s]")

    return figure_command(__doc__, ROOT / "docs" / "boundary_layer_bound.png", options,
                          lambda args: draw(args.out, args.t_end), argv)


if __name__ == "__main__":
    sys.exit(main())
