"""The figure that opens docs/chattering.md: the predicted limit cycle of the sign law against the
one the FMUs measure, for the paper's vehicle with a 30 ms steering lag, h = 1 ms, Gauss-Seidel,
on a straight line without disturbance.

    python docs/figures/chattering_cycle.py [--out docs/chattering_cycle.png] [--force]

The prediction is ``predict_limit_cycle`` (the exact cycle of the page's "The exact cycle
(Tsypkin)" at the sampling's mean delay, with its claimed tolerance); the measurement is the last
half of a run of 40 predicted periods through the shipped FMUs (``cosim.experiments.scenario.run_loop``).
"""
from __future__ import annotations

import json
import sys
from dataclasses import replace
from pathlib import Path


ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))  # the checkout's packages, installed or not

from cosim.experiments.chattering import measure_result  # noqa: E402
from cosim.experiments.scenario import Scenario, run_loop  # noqa: E402
from ism_controller.chattering_prediction import predict_limit_cycle  # noqa: E402

from figure_cli import figure_command  # noqa: E402  (docs/figures/, the script's folder)

TAU = 0.030
H = 0.001
ORDERING = "gauss-seidel"
PERIODS = 40


def draw(out: Path, fmu_dir: Path | None = None, periods: int = PERIODS) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = Scenario()
    pred = predict_limit_cycle(s.design, v=s.v, R=s.R, tau_omega=TAU, delay_omega=0.0, h=H,
                               ordering=ORDERING)
    t_end = periods * pred.period
    line = json.dumps({"start": [0, 0, 0], "segments": [{"line": 1.2 * s.v * t_end + 1}]})
    run = run_loop(replace(s, phi=0.0, tau_omega=TAU, delay_omega=0.0, disturbance="none",
                           path=line, h=H, ordering=ORDERING, t_end=t_end,
                           initial_errors=((pred.amplitude_y_tilde, 0.0),)), fmu_dir)
    meas = measure_result(run)
    t = run["time"]
    th = 1e3 * run["controller.theta_tilde"]
    y = 1e3 * run["controller.y_tilde"]
    late = t >= t_end / 2
    Th, Y, tol = 1e3 * pred.amplitude_theta_tilde, 1e3 * pred.amplitude_y_tilde, pred.tolerance

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9.0, 3.8), dpi=90,
                                   gridspec_kw={"width_ratios": [1.6, 1]})
    shown = t >= t_end - 4 * pred.period
    ax1.plot(t[shown], th[shown], color="tab:blue", lw=1.0, label="measured (FMUs)")
    for sign in (1, -1):
        ax1.axhspan(sign * Th * (1 - tol), sign * Th * (1 + tol), color="tab:orange", alpha=0.25, lw=0)
        ax1.axhline(sign * Th, color="tab:orange", ls="--", lw=1.2,
                    label="predicted amplitude, claimed tolerance" if sign > 0 else None)
    ax1.set_xlabel("t [s]")
    ax1.set_ylabel(r"$\tilde\theta$ (theta_tilde) [mrad]")
    ax1.set_title(f"period: predicted {1e3 * pred.period:.0f} ms, measured {1e3 * meas.period:.0f} ms",
                  fontsize=10)
    ax1.set_ylim(-1.9 * Th, 1.4 * Th)
    ax1.legend(loc="lower center", fontsize=8, framealpha=0.9, ncol=2)
    ax2.plot(y[late], th[late], color="tab:blue", lw=0.8, label="measured, last half")
    ax2.add_patch(plt.Rectangle((-Y, -Th), 2 * Y, 2 * Th, fill=False, ec="tab:orange", ls="--",
                                lw=1.2, label="predicted amplitudes"))
    ax2.set_xlabel(r"$\tilde y$ (y_tilde) [mm]")
    ax2.set_ylabel(r"$\tilde\theta$ [mrad]")
    ax2.set_xlim(-1.5 * Y, 1.5 * Y)
    ax2.set_ylim(-1.9 * Th, 1.4 * Th)
    ax2.legend(loc="lower center", fontsize=8, framealpha=0.9)
    fig.suptitle(rf"sign law, paper's vehicle, steering lag $\tau$ = {1e3 * TAU:g} ms, "
                 f"h = {1e3 * H:g} ms, {ORDERING}, straight line", fontsize=10)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    print(f"predicted: period {pred.period:.4g} s, theta_tilde {pred.amplitude_theta_tilde:.4g} rad, "
          f"y_tilde {pred.amplitude_y_tilde:.4g} m (tolerance {pred.tolerance:.3g})")
    print(f"measured:  period {meas.period:.4g} s, theta_tilde {meas.amplitude_theta_tilde:.4g} rad, "
          f"y_tilde {meas.amplitude_y_tilde:.4g} m")
    return out


def main(argv=None) -> int:
    def options(parser):
        parser.add_argument("--fmu-dir", type=Path, default=None,
                            help="folder of fmi2/ and fmi3/ FMUs (default: the package's)")
        parser.add_argument("--periods", type=int, default=PERIODS,
                            help="run length in predicted periods")

    return figure_command(__doc__, ROOT / "docs" / "chattering_cycle.png", options,
                          lambda args: draw(args.out, args.fmu_dir, args.periods), argv)


if __name__ == "__main__":
    sys.exit(main())
