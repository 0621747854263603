"""``ism-cosim``: command line for the design check, one closed loop and the paper's Sec. 4 runs.

Subcommands::

    ism-cosim design [--R 0.8 --v 0.8 --d1-bar 0.1 --d2-bar 0.1 --p 0.182 --q 0.59 ...]
        Theorems 1-2 check (eqs. (10), (13), (18), (19)); exit status 1 if inadmissible.
    ism-cosim run [--y-tilde0 -0.5 --theta-tilde0-deg 30 --h 1e-3 --phi 0 ...] [--out run.csv]
        One co-simulated closed loop; prints the DESIGN.md section 6 metrics and a chattering
        verdict (cosim.chattering).
    ism-cosim run --from-results DIR/results.csv --run-id ID
        Replays one row of a Monte-Carlo study and compares its outcomes with the table.
    ism-cosim paper [--fmi-version 2 --h 1e-3 --disturbance random ...] [--out results/paper]
        The four initial errors of the paper's Fig. 1; writes fig1.png, summary.csv, summary.md.
    ism-cosim path plan --poses "x,y,deg;..." --radius R|R_low --out FILE.json
    ism-cosim path show FILE.json --out FILE.png
        Plan a Dubins path through poses; draw a path with the tube of S and eq. (10).

``run``, ``paper``, ``compare`` and ``study step-size`` take ``--path NAME|FILE.json``: a
built-in path or a JSON path document (passed inline to the controller FMU).
    ism-cosim compare [--controllers ism,balluchi,fosm,sosm,lqdg ...] [--out results/compare]
        iSM and the baselines from the paper's four initial errors; writes comparison.png,
        comparison.csv, comparison_summary.csv, comparison.md.
    ism-cosim study step-size [--h-min 5e-4 --h-max 0.2 --phi 0,1e-4,1e-3,1e-2 ...] [--scheduler ADDR]
        Step-size / boundary-layer sweep (resumable; local pool or Dask); results.csv, plots, report.md.
    ism-cosim study cosim-error [--h ... --phi 0.01]
        Co-simulation error against a monolithic continuous-time reference and its order in h.
    ism-cosim study monte-carlo [--n 1000 --seed 0 ...] [--workers K | --scheduler ADDR]
        Monte-Carlo verification of Theorems 1-2 and the boundary-layer bound (resumable).

Exit status: 0 ok, 1 inadmissible design or an FMU error, 2 FMUs not built (run
``python build_fmu.py``) or bad usage.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Sequence

__all__ = ["main", "build_parser"]

ORDERINGS = ("gauss-seidel", "jacobi")


def _disturbance_kinds() -> tuple[str, ...]:
    from plant_models.disturbances import KINDS

    return tuple(KINDS)


def _path_radius(text: str) -> float | None:
    """A positive radius, or 'none' to leave out the eq. (10) check."""
    if text.strip().lower() == "none":
        return None
    return _positive_float(text)


def _positive_float(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(x) and x > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return x


def _add_cosim_options(p: argparse.ArgumentParser, default_out: str | None) -> None:
    p.add_argument("--fmu-dir", default="build/fmu",
                   help="root of the built FMUs, <dir>/fmi<version>/<Model>.fmu (default: %(default)s)")
    p.add_argument("--fmi-version", type=int, choices=(2, 3), default=2,
                   help="FMI version of the FMUs to co-simulate (default: %(default)s)")
    p.add_argument("--h", type=_positive_float, default=1e-3,
                   help="communication step = controller sampling period [s] (default: %(default)s)")
    p.add_argument("--phi", type=float, default=0.0,
                   help="boundary-layer width of eq. (15)-(16); 0 = sign law (8) (default: %(default)s)")
    p.add_argument("--disturbance", choices=_disturbance_kinds(), default="random",
                   help="disturbance profile of the plant (default: %(default)s)")
    p.add_argument("--seed", type=int, default=0, help="disturbance seed (default: %(default)s)")
    p.add_argument("--ordering", choices=ORDERINGS, default="gauss-seidel",
                   help="master ordering: gauss-seidel (no delay) or jacobi (one step of delay)")
    p.add_argument("--out", default=default_out, help="output " + (
        "directory (default: %(default)s)" if default_out else "CSV file of the recorded signals"))


def add_design_options(p: argparse.ArgumentParser) -> None:
    """The design of ``ism-cosim design`` (default: the paper's Sec. 4 values)."""
    from ism_controller.design import DesignParameters

    d = DesignParameters()
    p.add_argument("--R", type=float, default=d.R, help="minimum turning radius R [m]")
    p.add_argument("--v", type=float, default=d.v, help="speed v [m/s]")
    p.add_argument("--d1-bar", type=float, default=d.d1_bar, help="bound of d1 (speed)")
    p.add_argument("--d2-bar", type=float, default=d.d2_bar, help="bound of d2 (turn rate)")
    p.add_argument("--p", type=float, default=d.p, help="shape of S, eq. (13)")
    p.add_argument("--q", type=float, default=d.q, help="sliding-manifold slope, eq. (18)")
    p.add_argument("--y-R-d", dest="y_R_d", type=float, default=d.y_R_d,
                   help="(y/R)_d, intercept of S, eq. (10)")


def build_parser() -> argparse.ArgumentParser:
    from .path_cli import add_path_argument, add_path_parser

    parser = argparse.ArgumentParser(
        prog="ism-cosim",
        description="Robust Dubins path tracking (iSM controller) as FMI co-simulation.",
    )
    sub = parser.add_subparsers(dest="command", required=True,
                                metavar="{paper,design,run,compare,study,path}")

    p = sub.add_parser("paper", help="the paper's Sec. 4 runs and Fig. 1")
    _add_cosim_options(p, "results/paper")
    add_path_argument(p)

    p = sub.add_parser("design", help="check a design against Theorems 1-2")
    add_design_options(p)
    p.add_argument("--path-radius", type=_path_radius, default=2.0,
                   help="minimum |R_hat| of the path for eq. (10) (default: %(default)s, the paper "
                        "path); 'none' skips the check")

    p = sub.add_parser("run", help="one co-simulated closed loop")
    _add_cosim_options(p, None)
    p.add_argument("--y-tilde0", type=float, default=-0.5, help="initial lateral error [m]")
    p.add_argument("--theta-tilde0-deg", type=float, default=30.0,
                   help="initial heading error [deg]")
    p.add_argument("--t-end", type=_positive_float, default=None,
                   help="stop time [s] (default: 3x the path travel time at v: a safety stop on "
                        "an open path, where the run ends at the path end; three laps on a closed "
                        "path)")
    add_path_argument(p)
    p.add_argument("--from-results", default=None, metavar="FILE",
                   help="replay one row of a Monte-Carlo results.csv (with --run-id): every other "
                        "parameter comes from the row; exit status 1 if the outcomes differ")
    p.add_argument("--run-id", default=None, help="the run id of the row to replay")

    p = sub.add_parser("compare", help="iSM against the Balluchi, FOSM, SOSM and LQDG baselines "
                                       "(the paper's Fig. 1 comparison)")
    _add_cosim_options(p, "results/compare")
    add_path_argument(p)
    from .compare import add_arguments

    add_arguments(p)

    from .studies.cli import add_study_parser

    add_study_parser(sub)
    add_path_parser(sub)
    return parser


# --- output helpers ------------------------------------------------------------------------
def _fmt(value) -> str:
    if isinstance(value, (bool,)) or type(value).__name__ == "bool_":
        return "yes" if value else "no"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return f"{value:.4g}"
    return str(value)


def markdown_table(df) -> str:
    """A GitHub-flavoured Markdown table of a DataFrame (4 significant digits)."""
    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for _, row in df.iterrows():
        lines.append("| " + " | ".join(_fmt(row[c]) for c in cols) + " |")
    return "\n".join(lines) + "\n"


def _print_metrics(metrics: dict) -> None:
    width = max(map(len, metrics))
    for k, v in metrics.items():
        print(f"  {k:<{width}}  {_fmt(v)}")


# --- subcommands ---------------------------------------------------------------------------
def _cmd_design(args) -> int:
    from ism_controller.design import DesignParameters, check_design, format_design

    params = DesignParameters(R=args.R, v=args.v, d1_bar=args.d1_bar, d2_bar=args.d2_bar,
                              p=args.p, q=args.q, y_R_d=args.y_R_d)
    radius = args.path_radius
    print(format_design(params, radius))
    # format_design already lists every violated condition; the exit status tells scripts.
    return 0 if check_design(params, radius).ok else 1


def _cmd_replay(args) -> int:
    from .studies.mc_study import REPLAY_COLUMNS, replay_run

    if not args.run_id:
        raise ValueError("--from-results needs --run-id ID (a run_id of the table)")
    rep = replay_run(args.from_results, args.run_id, args.fmu_dir)
    s = rep.spec
    print(f"replay of run {args.run_id} ({s.population}): path {s.path[:60]}, h = {s.h:.6g} s, "
          f"{s.ordering}, phi = {s.phi:g}, {s.disturbance} x {s.disturbance_scale:g} "
          f"(seed {s.seed}), y_tilde0 = {s.y_tilde0:.6g} m, theta_tilde0 = "
          f"{s.theta_tilde0_deg:.6g} deg, p = {s.p:.6g}, q = {s.q:.6g}")
    width = max(map(len, REPLAY_COLUMNS))
    for c in REPLAY_COLUMNS:
        print(f"  {c:<{width}}  stored {rep.stored[c]:<24} replayed {rep.replayed[c]}")
    if rep.replayed.get("error"):
        print(f"  error: {rep.replayed['error']}")
    if args.out and rep.result is not None:
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        rep.result.to_dataframe().to_csv(out, index=False)
        print(f"wrote {out}")
    print("replayed outcomes identical to the table" if rep.identical else
          "REPLAY DIFFERS from the table")
    return 0 if rep.identical else 1


def _cmd_run(args) -> int:
    import textwrap

    if args.from_results:
        return _cmd_replay(args)

    from .chattering import assess, predicted_onset
    from .scenarios import fmu_paths, run_scenario

    controller, plant = fmu_paths(args.fmu_dir, args.fmi_version)
    res = run_scenario(controller, plant, args.y_tilde0, math.radians(args.theta_tilde0_deg),
                       h=args.h, phi=args.phi, disturbance=args.disturbance, seed=args.seed,
                       ordering=args.ordering, path_name=args.path, t_end=args.t_end)
    print(f"closed loop: FMI {args.fmi_version}, h = {args.h:g} s, {args.ordering}, "
          f"phi = {args.phi:g}, disturbance = {args.disturbance} (seed {args.seed}), "
          f"y_tilde0 = {args.y_tilde0:g} m, theta_tilde0 = {args.theta_tilde0_deg:g} deg")
    print(f"  {res.meta['steps']} steps, stopped by {res.meta['stopped_by']}")
    metrics, verdict = assess(res, onset_h=predicted_onset(args.phi, args.ordering,
                                                          path_name=args.path))
    _print_metrics(metrics)
    print(textwrap.fill(f"chattering ({verdict.code}): {verdict.text}", width=100,
                        subsequent_indent="  "))
    if args.out:
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        res.to_dataframe().to_csv(out, index=False)
        print(f"wrote {out}")
    return 0


def _cmd_paper(args) -> int:
    import numpy as np

    from ism_controller.design import DesignParameters

    from .plotting import plot_fig1
    from .scenarios import fmu_paths, resolve_path, run_paper_scenario

    fmu_paths(args.fmu_dir, args.fmi_version)  # fail fast (exit 2) before any work
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    where = "" if args.path == "paper" else (
        f" on the {args.path} path" if not args.path.startswith("{") else " on the given path")
    print(f"paper scenario (Sec. 4){where}: FMI {args.fmi_version}, h = {args.h:g} s, "
          f"{args.ordering}, phi = {args.phi:g}, disturbance = {args.disturbance} "
          f"(seed {args.seed})")

    def progress(i, n, res):
        m = res.meta
        print(f"  run {i}/{n}: y_tilde0 = {m['y_tilde0']:g} m, theta_tilde0 = "
              f"{np.degrees(m['theta_tilde0']):g} deg: {m['steps']} steps, "
              f"stopped by {m['stopped_by']} at t = {m['t_final']:.3f} s", flush=True)

    results, summary = run_paper_scenario(args.fmu_dir, args.fmi_version, h=args.h,
                                          disturbance=args.disturbance, seed=args.seed,
                                          ordering=args.ordering, phi=args.phi,
                                          progress=progress, path=args.path)
    d = DesignParameters()
    fig = plot_fig1({"iSM": results}, resolve_path(args.path, d), out / "fig1.png", design=d,
                    title=f"iSM, FMI {args.fmi_version} co-simulation, h = {args.h:g} s, "
                          f"{args.disturbance} disturbance")
    summary.to_csv(out / "summary.csv", index=False)
    md = markdown_table(summary)
    (out / "summary.md").write_text(
        f"Paper scenario{where}: FMI {args.fmi_version}, h = {args.h:g} s, ordering {args.ordering}, "
        f"phi = {args.phi:g}, disturbance {args.disturbance} (seed {args.seed}).\n"
        "Metrics as in DESIGN.md section 6 (bounds and rates over the last half of each run; "
        "theta_tilde_bound in rad).\n\n" + md)
    print(md, end="")
    print(f"wrote {fig}, {out / 'summary.csv'}, {out / 'summary.md'}")
    return 0


def _cmd_compare(args) -> int:
    from .compare import command

    return command(args)


def _cmd_study(args) -> int:
    from .studies.cli import command

    return command(args)


def _cmd_path(args) -> int:
    from .path_cli import command

    return command(args)


_COMMANDS = {"design": _cmd_design, "run": _cmd_run, "paper": _cmd_paper, "compare": _cmd_compare,
             "study": _cmd_study, "path": _cmd_path}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ism-cosim`` (returns the exit status)."""
    from .fmus import FmuError
    from .scenarios import FmuNotFoundError

    args = build_parser().parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)  # for reports: how to rerun
    try:
        return _COMMANDS[args.command](args)
    except FmuNotFoundError as e:
        print(f"ism-cosim: {e}", file=sys.stderr)
        print("ism-cosim: the FMUs are missing; run `python build_fmu.py` first.", file=sys.stderr)
        return 2
    except FmuError as e:
        print(f"ism-cosim: FMU error: {e}", file=sys.stderr)
        return 1
    except ValueError as e:  # bad option values that only the master or the FMUs can judge
        print(f"ism-cosim: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
