"""``ism-cosim design``, ``run``, ``paper`` and ``compare``: one design check, one closed loop,
the paper's Sec. 4 runs (Fig. 1) and the comparison with the baselines."""

from __future__ import annotations

import math
import sys
from pathlib import Path

from ..tables import format_value, markdown_table
from .options import (add_cosim_options, add_design_options, add_initial_error_options,
                      add_path_argument, design_from, path_radius, positive_float,
                      read_path_argument, words)

__all__ = ["register"]


def register(sub) -> None:
    p = sub.add_parser("paper", help="the paper's Sec. 4 runs and Fig. 1")
    add_cosim_options(p, "results/paper")
    add_path_argument(p)
    p.set_defaults(handler=_cmd_paper)

    p = sub.add_parser("design", help="check a design against Theorems 1-2")
    add_design_options(p)
    p.add_argument("--path-radius", type=path_radius, default=2.0,
                   help="minimum |R_hat| of the path for eq. (10) (default: %(default)s, the paper "
                        "path); 'none' skips the check")
    p.add_argument("--path", type=read_path_argument, default=None, metavar="NAME|FILE.json",
                   help="the reference path (built-in name or JSON document): eq. (10) on its "
                        "tightest segment and the boundary-layer bound's (A2) on each segment "
                        "(replaces --path-radius)")
    p.add_argument("--phi", type=float, default=0.0,
                   help="boundary-layer width of eq. (15)-(16): with phi > 0, print the "
                        "boundary layer's ultimate bound and its conditions (A1), (A2) "
                        "(docs/boundary-layer-bound.md) (default: %(default)s, the sign law)")
    p.add_argument("--json", action="store_true",
                   help="print the whole design report as JSON (Theorems 1-2 with the corrected "
                        "q range, eq. (10) on the path, the boundary-layer bound and its "
                        "conditions; NaN as null, a line's radius as \"inf\")")
    p.add_argument("--suggest", action="store_true",
                   help="print a complete admissible design for the vehicle (--R, --v) and the "
                        "disturbance bounds (--d1-bar, --d2-bar): Remark 1's largest S, a q in the "
                        "corrected range and R_low (--p, --q, --y-R-d are not used)")
    p.set_defaults(handler=_cmd_design)

    p = sub.add_parser("counterexample",
                       help="Theorem 1 needs q >= p: the sign law in continuous time from the corner "
                            "of S, with q < p and with q = p, and its figure")
    add_design_options(p)
    p.set_defaults(p=0.5, q=0.3)
    p.add_argument("--t-end", type=positive_float, default=4.0,
                   help="duration of each solution [s] (default: %(default)s)")
    p.add_argument("--out", default="results/counterexample/theorem1_counterexample.png",
                   help="the figure (default: %(default)s)")
    p.set_defaults(handler=_cmd_counterexample)

    p = sub.add_parser("run", help="one co-simulated closed loop")
    add_cosim_options(p, None)
    add_initial_error_options(p)
    p.add_argument("--t-end", type=positive_float, default=None,
                   help="stop time [s] (default: 3x the path travel time at v: a safety stop on "
                        "an open path, where the run ends at the path end; three laps on a closed "
                        "path)")
    add_path_argument(p)
    p.add_argument("--d1-freq", type=positive_float, default=None,
                   help="the plant's d1_freq [Hz] (default: the plant's, 0.5); the antiphase "
                        "profiles run d2 at it too")
    p.add_argument("--d2-freq", type=positive_float, default=None,
                   help="the plant's d2_freq [Hz] (default: the plant's, 0.7)")
    p.add_argument("--from-results", default=None, metavar="FILE",
                   help="replay one row of a Monte-Carlo results.csv (with --run-id): every other "
                        "parameter comes from the row; exit status 1 if the outcomes differ")
    p.add_argument("--run-id", default=None, help="the run id of the row to replay")
    p.set_defaults(handler=_cmd_run)

    from ..compare import CONTROLLERS, DEFAULT_CONTROLLERS

    p = sub.add_parser("compare", help="iSM against the Balluchi, FOSM, SOSM and LQDG baselines "
                                       "(the paper's Fig. 1 comparison)")
    add_cosim_options(p, "results/compare")
    add_path_argument(p)
    p.add_argument("--controllers", default=",".join(DEFAULT_CONTROLLERS),
                   help="comma-separated controllers to compare, from "
                        f"{', '.join(CONTROLLERS)} (default: all)")
    p.add_argument("--dpi", type=int, default=110, help="resolution of the figure (default: %(default)s)")
    p.set_defaults(handler=_cmd_compare)


def _print_metrics(metrics: dict) -> None:
    width = max(map(len, metrics))
    for k, v in metrics.items():
        print(f"  {k:<{width}}  {format_value(v)}")


def _design_radii(args, params) -> list[float] | None:
    """|R_hat| of the segments the design is checked on: those of --path, else an arc of
    --path-radius and a line (the tightest segment and the loosest; None: no path)."""
    if args.path is not None:
        from ..scenarios import resolve_path

        return [seg.radius for seg in resolve_path(args.path, params).segments]
    return None if args.path_radius is None else [args.path_radius, math.inf]


def _cmd_design(args) -> int:
    import json

    from ism_controller.boundary_layer import design_report, layer_bound
    from ism_controller.design import check_design, format_design, suggest_design

    params = design_from(args)
    if not (math.isfinite(args.phi) and args.phi >= 0):
        print(f"ism-cosim design: --phi must be a finite number >= 0, got {args.phi!r}",
              file=sys.stderr)
        return 2
    if args.suggest:
        try:
            suggestion = suggest_design(params.R, params.v, params.d1_bar, params.d2_bar)
        except ValueError as e:
            print(f"ism-cosim design --suggest: {e}", file=sys.stderr)
            return 2
        params = suggestion.design
        if not args.json:  # with --json the report alone, so that it parses
            print("Suggested design (Remark 1's largest S, the corrected q range):")
            for reason in suggestion.reasons:
                print(f"  - {reason}")
            print(f"  options: {suggestion.options()}")
            print()
    radii = _design_radii(args, params)
    radius = None if radii is None else min(radii)
    ok = check_design(params, radius, args.phi).ok
    if args.json:
        print(json.dumps(design_report(params, radii, args.phi), indent=2, allow_nan=False))
        return 0 if ok else 1
    print(format_design(params, radius))
    if args.phi > 0:
        print("\n".join(layer_bound(params, args.phi, radii=radii or [math.inf]).lines()))
    # format_design already lists every violated condition; the exit status tells scripts.
    return 0 if ok else 1


def _cmd_replay(args) -> int:
    from ..studies.mc_study import REPLAY_COLUMNS, replay_run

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


def _cmd_counterexample(args) -> int:
    """The counterexample of docs/design.md, "Theorem 1: the missing condition q >= p"."""
    from dataclasses import replace

    import numpy as np

    from ism_controller.sliding_reference import counterexample_runs

    from ..plotting import plot_theorem1_counterexample

    design = design_from(args)
    if not design.q < design.p:
        print(f"ism-cosim counterexample: needs q < p (got q = {design.q:g}, p = {design.p:g}); "
              "with q >= p the corrected Theorem 1 holds and there is nothing to show", file=sys.stderr)
        return 2
    runs = counterexample_runs(design, t_end=args.t_end)
    rows = []
    for label, by_d in runs.items():
        dq = design if label == "q" else replace(design, q=design.p)
        for d, run in by_d.items():
            inside = run.in_S(dq)
            g2 = run.gamma2(dq)[run.theta_tilde <= 0]
            rows.append({"q": dq.q, "d1": d[0], "d2": d[1], "left S": not bool(inside.all()),
                         "min Gamma2": float(np.min(g2)),
                         "first exit [s]": float(run.time[np.argmin(inside)]) if not inside.all()
                         else math.nan})
    import pandas as pd

    print(markdown_table(pd.DataFrame(rows), ".4g"))
    out = plot_theorem1_counterexample(runs, design, args.out)
    print(f"wrote {out}")
    return 0


def _cmd_run(args) -> int:
    import textwrap

    if args.from_results:
        return _cmd_replay(args)

    from ..chattering import assess, predicted_onset
    from ..locate import fmu_files
    from ..scenarios import MODELS, run_scenario

    controller, plant = fmu_files(MODELS, args.fmi_version, args.fmu_dir)
    res = run_scenario(controller, plant, args.y_tilde0, math.radians(args.theta_tilde0_deg),
                       h=args.h, phi=args.phi, disturbance=args.disturbance, seed=args.seed,
                       ordering=args.ordering, path_name=args.path, t_end=args.t_end,
                       d1_freq=args.d1_freq, d2_freq=args.d2_freq)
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

    from ..plotting import plot_fig1
    from ..locate import fmu_files
    from ..scenarios import MODELS, resolve_path, run_paper_scenario

    fmu_files(MODELS, args.fmi_version, args.fmu_dir)  # fail fast (exit 2) before any work
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    where = "" if args.path == "paper" else f" on {_path_words(args.path)}"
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
        "Metrics as in docs/design.md, \"Metrics\" (bounds and rates over the last half of each "
        "run; theta_tilde_bound in rad).\n\n" + md)
    print(md, end="")
    print(f"wrote {fig}, {out / 'summary.csv'}, {out / 'summary.md'}")
    return 0


def _path_words(path: str) -> str:
    return f"the {path} path" if not path.lstrip().startswith("{") else "the given path"


def _cmd_compare(args) -> int:
    """``ism-cosim compare``: run, print the table, write comparison.png/.csv/.md to --out."""
    from ..compare import CONTROLLERS, ordering_report, plot_comparison, run_comparison
    from ..locate import fmu_files

    keys = words(args.controllers)
    unknown = [k for k in keys if k not in CONTROLLERS]
    if unknown or not keys:
        raise ValueError(f"--controllers: unknown {', '.join(unknown) or '(empty)'}; "
                         f"choose from {', '.join(CONTROLLERS)}")
    # fail fast (exit 2) before any work
    fmu_files([CONTROLLERS[k].model for k in keys] + ["DubinsPlant"], args.fmi_version, args.fmu_dir)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    setting = (f"FMI {args.fmi_version}, h = {args.h:g} s, {args.ordering}, phi = {args.phi:g} "
               f"(iSM, Balluchi), {args.disturbance} disturbance (seed {args.seed})")
    where = _path_words(args.path)
    print(f"comparison on {where}: {', '.join(keys)}; {setting}", flush=True)

    def progress(key, i, n, res):
        m = res.meta
        print(f"  {key} run {i}/{n}: y_tilde0 = {m['y_tilde0']:g} m, theta_tilde0 = "
              f"{math.degrees(m['theta_tilde0']):g} deg: {m['steps']} steps, stopped by "
              f"{m['stopped_by']} at t = {m['t_final']:.3f} s", flush=True)

    cmp = run_comparison(args.fmu_dir, args.fmi_version, keys, h=args.h,
                         disturbance=args.disturbance, seed=args.seed, ordering=args.ordering,
                         phi=args.phi, progress=progress, path_name=args.path)
    fig = plot_comparison(cmp, out / "comparison.png", dpi=args.dpi,
                          title=f"iSM and baselines: {setting}")
    cmp.table.to_csv(out / "comparison.csv", index=False)
    cmp.summary.to_csv(out / "comparison_summary.csv", index=False)
    report = ordering_report(cmp.table)
    text = (f"Comparison on {where}: {setting}.\n"
            "Errors from the plant pose (eq. 4); settling to 0.02 m / 2 deg; bounds "
            "(y_tilde_bound [m], theta_tilde_bound [rad]) and rates of plant.omega_applied over "
            "the last half of each run; mean_speed = time average of plant.v_applied [m/s]; "
            "t_path_end = first time s_hat >= path length [s]; y_tilde_max over the whole run.\n\n"
            + markdown_table(cmp.table) + "\nPer controller:\n\n" + markdown_table(cmp.summary)
            + f"\nPaper's ordering (iSM < SOSM < FOSM in settling time): {report['text']}.\n")
    (out / "comparison.md").write_text(text)
    print(text, end="")
    print(f"wrote {fig}, {out / 'comparison.csv'}, {out / 'comparison_summary.csv'}, "
          f"{out / 'comparison.md'}")
    return 0
