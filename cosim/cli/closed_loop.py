"""``ism-cosim design``, ``run``, ``paper`` and ``compare``: one design check, one closed loop,
the paper's Sec. 4 runs (Fig. 1) and the comparison with the baselines."""

from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path

from ..experiments.scenario import SCENARIO_FILE
from ..experiments.tables import format_value, markdown_table
from .options import (add_fmu_dir_option, add_scenario_arguments,
                      command_line, floats, path_radius, positive_float, positive_int,
                      scenario_from, warn_initial_errors, words)
from .outputs import add_force_option, claim

__all__ = ["register"]

#: where ``ism-cosim run`` writes unless told
RUN_OUT = "results/run"

#: a run's CSV above this size [bytes] draws a warning that offers --record-every
CSV_WARN_BYTES = 100e6


def register(sub) -> None:
    p = sub.add_parser("paper", help="the paper's Sec. 4 runs and Fig. 1")
    add_fmu_dir_option(p)
    add_scenario_arguments(p)
    p.add_argument("--out", default="results/paper", help="output directory (default: %(default)s)")
    add_force_option(p)
    p.set_defaults(handler=_cmd_paper)

    p = sub.add_parser("design", help="check a design against Theorems 1-2; with --h, the "
                                      "sampled loop's guarantee (h_max, S_h, the bands; "
                                      "docs/sampled-loop.md); with the vehicle's --tau-omega, "
                                      "--delay-omega or --h, recommend a boundary layer phi")
    add_fmu_dir_option(p)
    add_scenario_arguments(p, initial=False, cosim=True, fmi=True)
    p.add_argument("--path-radius", type=path_radius, default=argparse.SUPPRESS,
                   help="minimum |R_hat| of the path for eq. (10) (default: that of the "
                        "scenario's path, 2 m for the paper path; with it the boundary-layer "
                        "bound's (A2) is checked on an arc of that radius and a line); 'none' "
                        "skips the check")
    p.add_argument("--json", action="store_true",
                   help="print the whole design report as JSON (Theorems 1-2 with the corrected "
                        "q range, eq. (10) on the path, the boundary-layer bound and its "
                        "conditions; NaN as null, a line's radius as \"inf\")")
    p.add_argument("--suggest", action="store_true",
                   help="print a complete admissible design for the vehicle (--R, --v) and the "
                        "disturbance bounds (--d1-bar, --d2-bar): Remark 1's largest S, a q in the "
                        "corrected range and R_low (--p, --q, --y-R-d are not used)")
    p.add_argument("--no-measure", action="store_true",
                   help="with a recommended phi: skip the two short co-simulation runs that "
                        "measure its switching rate and errors")
    p.add_argument("--reduction", type=positive_float, default=None,
                   help="with a recommended phi: by how many times it must lower the rate at "
                        "which omega changes sign [-] (default: 10; --tradeoff recommends from a "
                        "budget instead)")
    g = p.add_argument_group(
        "law trade-off", "--tradeoff runs the sign law, the implicit law and the layer at a range "
                         "of phi on the scenario's own path, vehicle, h and ordering and "
                         "recommends the law that meets a budget (docs/implicit-law.md)")
    g.add_argument("--tradeoff", action="store_true",
                   help="measure the trade-off and recommend a law (needs one budget below)")
    g.add_argument("--max-y-tilde", type=positive_float, default=None,
                   help="budget: late max |y_tilde| [m], also on the arcs; the law with the "
                        "least total variation of omega within it (default: none; give this or "
                        "--max-omega-tv)")
    g.add_argument("--max-omega-tv", type=positive_float, default=None,
                   help="budget: total variation of omega [rad/s per s]; the law with the "
                        "smallest late |y_tilde| within it (default: none; give this or "
                        "--max-y-tilde)")
    g.add_argument("--tradeoff-phi", type=floats, default=None,
                   help="comma-separated layers phi > 0 [-] of the trade-off (default: 8 "
                        "log-spaced from 0.001 to 0.5)")
    g.add_argument("--out", default="results/tradeoff",
                   help="folder of tradeoff.png and tradeoff.json (default: %(default)s)")
    add_force_option(g)
    _add_vehicle_arguments(p)
    p.set_defaults(handler=_cmd_design)

    p = sub.add_parser("counterexample",
                       help="Theorem 1 needs q >= p: the sign law in continuous time from the corner "
                            "of S, with q < p and with q = p, and its figure")
    add_scenario_arguments(p, phi=False, plant=False, path=False, initial=False, cosim=False,
                           fmi=False)
    p.add_argument("--t-end", type=positive_float, default=4.0,
                   help="duration of each solution [s] (default: %(default)s)")
    p.add_argument("--out", default="results/counterexample/theorem1_counterexample.png",
                   help="the figure (default: %(default)s)")
    add_force_option(p)
    p.set_defaults(handler=_cmd_counterexample)

    p = sub.add_parser("run", help="one co-simulated closed loop")
    add_fmu_dir_option(p)
    add_scenario_arguments(p, controller=True)
    p.add_argument("--out", default=None,
                   help="output directory for run.csv, run.png and scenario.toml, or a CSV file "
                        f"FILE.csv (the figure FILE.png and scenario.toml next to it) (default: "
                        f"{RUN_OUT}; with --from-results: the replayed run's CSV, if given)")
    p.add_argument("--no-plot", action="store_true", help="skip the figure")
    p.add_argument("--dpi", type=int, default=110, help="resolution of the figure (default: %(default)s)")
    p.add_argument("--record-every", type=positive_int, default=1, metavar="N",
                   help="record every N-th communication step (and the last) in run.csv and "
                        "the figure; the switching metrics count the recorded samples only")
    add_force_option(p)
    p.add_argument("--from-results", default=None, metavar="FILE",
                   help="replay one row of a Monte-Carlo or chattering results.csv (with "
                        "--run-id): every other "
                        "parameter comes from the row; exit status 1 if the outcomes differ "
                        "(default: none, run the scenario)")
    p.add_argument("--run-id", default=None,
                   help="the run id of the row to replay (default: none; needed with "
                        "--from-results)")
    p.set_defaults(handler=_cmd_run)

    from ..experiments.compare import CONTROLLERS, DEFAULT_CONTROLLERS

    p = sub.add_parser("compare", help="iSM against the Balluchi, FOSM, SOSM and LQDG baselines "
                                       "(the paper's Fig. 1 comparison)")
    add_fmu_dir_option(p)
    add_scenario_arguments(p)
    p.add_argument("--out", default="results/compare", help="output directory (default: %(default)s)")
    p.add_argument("--controller", dest="controllers", default=",".join(DEFAULT_CONTROLLERS),
                   metavar="NAME,...",
                   help="comma-separated controllers to compare, from "
                        f"{', '.join(CONTROLLERS)} (default: all; a scenario's controller.model "
                        "is not used here)")
    p.add_argument("--dpi", type=int, default=110, help="resolution of the figure (default: %(default)s)")
    add_force_option(p)
    p.set_defaults(handler=_cmd_compare)


def _print_metrics(metrics: dict) -> None:
    width = max(map(len, metrics))
    for k, v in metrics.items():
        print(f"  {k:<{width}}  {format_value(v)}")


def _path_chosen(args) -> bool:
    """Whether the user names what eq. (10) is checked on: --path, --path-radius or a scenario
    file's [path]; without, ``design --suggest`` checks no path (the paper's is a default, not
    the user's)."""
    from ..experiments.scenario import names_path

    return (hasattr(args, "path_radius") or getattr(args, "path", None) is not None
            or bool(args.scenario and names_path(args.scenario)))


def _design_radii(args, scenario, params) -> list[float] | None:
    """|R_hat| of the segments the design is checked on: an arc of --path-radius and a line
    (the tightest segment and the loosest) if given, else those of the scenario's path, judged
    with ``params`` (its "radius": "R_low" is this design's); None: no path, or none that
    this design can build (the report says why).  A malformed path document is refused as
    every command refuses it (cosim.experiments.scenario.scenario_path)."""
    if hasattr(args, "path_radius"):
        return None if args.path_radius is None else [args.path_radius, math.inf]
    from ..experiments.scenario import scenario_path

    source = f"scenario {args.scenario}" if args.scenario else "scenario"
    path = scenario_path(scenario.path, params, source)
    return None if path is None else [seg.radius for seg in path.segments]


def _builtin_paths(params) -> dict[str, tuple[float, bool]]:
    """Each built-in path's min |R_hat| [m] and whether eq. (10) admits it for ``params``."""
    from ism_controller.design import path_radius_violation
    from ism_controller.paths import BUILTIN_DOCUMENTS, parse_path

    paths = {name: parse_path(doc) for name, doc in BUILTIN_DOCUMENTS.items()}
    return {name: (p.min_radius, path_radius_violation(p, params) is None)
            for name, p in paths.items()}


def _builtin_paths_line(params) -> str:
    """Eq. (10) for a design whose path is not yet chosen: the R_low every path must respect and
    the built-in paths it refuses."""
    from ism_controller.design import R_low

    paths = _builtin_paths(params)
    refused = [f"{name} (min |R_hat| = {r:g} m)" for name, (r, ok) in paths.items() if not ok]
    admitted = [name for name, (_, ok) in paths.items() if ok]
    return (f"eq. (10) on your path: every arc needs |R_hat| >= R_low = "
            f"{R_low(params.R, params.p, params.y_R_d):.6g} m; of the built-in paths this design "
            f"refuses {', '.join(refused) or 'none'} and admits {', '.join(admitted) or 'none'}. "
            "Check your path with --path NAME|FILE.json or --scenario FILE.toml.")


def _add_vehicle_arguments(p) -> None:
    from ism_controller.car_equivalence import VEHICLES
    from plant_models.vehicle_parameters import PARAMETER_SETS

    g = p.add_argument_group("car-like vehicle (docs/manual/your-vehicle.md)")
    g.add_argument("--vehicle", choices=["dubins", *VEHICLES], default=None,
                   help="the vehicle the design is for: with bicycle or single_track, the "
                        "equivalent bounds (d1_bar, d2_bar) it presents, with their conditions, "
                        "replace --d1-bar, --d2-bar (which become the car's own disturbance "
                        "bounds) (default: the scenario's vehicle.model, else dubins)")
    g.add_argument("--parameter-set", choices=sorted(PARAMETER_SETS), default=None,
                   help="the car's documented parameters (plant_models/vehicle_parameters.py) "
                        "(default: the scenario's vehicle.parameter_set, else indoor_robot)")
    g.add_argument("--speed-tolerance", type=float, default=0.0,
                   help="how far the car's speed may stay from v, relative [-] (default: "
                        "%(default)s)")
    g.add_argument("--tau-delta", type=float, default=None,
                   help="the car's steering lag [s] (default: the scenario's vehicle.tau_delta, "
                        "else 0)")
    g.add_argument("--delay-delta", type=float, default=None,
                   help="the car's steering dead time [s] (default: the scenario's "
                        "vehicle.delay_delta, else 0)")


def _car_equivalence(args, scenario, params):
    """The equivalent bounds of --vehicle (printed unless --json) and the design and scenario
    with them and the steering chain as the Dubins actuator; unchanged for the Dubins vehicle."""
    from dataclasses import replace

    from ism_controller.car_equivalence import equivalent_bounds

    given = {k: getattr(args, a) for k, a in (("vehicle_model", "vehicle"),
                                               ("parameter_set", "parameter_set"),
                                               ("tau_delta", "tau_delta"),
                                               ("delay_delta", "delay_delta"))
             if getattr(args, a) is not None}
    car_scenario = replace(scenario, **given)
    if not car_scenario.car:
        return scenario, params, None
    for name in ("tau_delta", "delay_delta"):
        if not (math.isfinite(getattr(car_scenario, name)) and getattr(car_scenario, name) >= 0):
            raise ValueError(f"{name} must be a finite number >= 0 [s]")
    # the car's parameters as the scenario's [vehicle] gives them to the plant
    eq = equivalent_bounds(car_scenario.vehicle_model, car_scenario.car_parameters(), params.R,
                           params.v, params.d1_bar, params.d2_bar, args.speed_tolerance)
    if not args.json:
        print(f"{car_scenario.parameter_set}: " + eq.format())
        print()
    params = replace(params, d1_bar=eq.d1_bar, d2_bar=eq.d2_bar)
    scenario = replace(scenario, d1_bar=eq.d1_bar, d2_bar=eq.d2_bar,
                       tau_omega=max(scenario.tau_omega, eq.tau_omega),
                       delay_omega=max(scenario.delay_omega, eq.delay_omega))
    return scenario, params, eq


def _cmd_design(args) -> int:
    import json
    import textwrap
    from dataclasses import replace

    from ism_controller.boundary_layer import design_report, layer_bound, plain_data
    from ism_controller.design import check_design, format_design, suggest_design

    scenario = scenario_from(args, check=False)  # the report below is the check
    params = scenario.design
    phi = scenario.phi
    if not (math.isfinite(phi) and phi >= 0):
        print(f"ism-cosim design: --phi must be a finite number >= 0, got {phi!r}",
              file=sys.stderr)
        return 2
    try:
        scenario, params, car = _car_equivalence(args, scenario, params)
    except ValueError as e:
        print(f"ism-cosim design --vehicle: {e}", file=sys.stderr)
        return 2
    on_path = True
    if args.suggest:
        try:
            suggestion = suggest_design(params.R, params.v, params.d1_bar, params.d2_bar)
        except ValueError as e:
            print(f"ism-cosim design --suggest: {e}", file=sys.stderr)
            return 2
        params = suggestion.design
        on_path = _path_chosen(args)
        if not args.json:  # with --json the report alone, so that it parses
            print("Suggested design (Remark 1's largest S, the corrected q range):")
            for reason in suggestion.reasons:
                print(f"  - {reason}")
            print(f"  options: {suggestion.options()}")
            if not on_path:
                print(textwrap.fill(_builtin_paths_line(params), width=100, initial_indent="  ",
                                    subsequent_indent="    "))
            print()
    radii = _design_radii(args, scenario, params) if on_path else None
    radius = None if radii is None else min(radii)
    ok = check_design(params, radius, phi).ok
    if args.tradeoff:
        return _tradeoff(args, scenario, params, ok)
    vehicle = _vehicle_layer(args, scenario if on_path else replace(scenario, path="straight"),
                             params, radii) if ok else None
    sampled = None
    if args.h is not None:
        from ism_controller.sampled_loop import sampled_guarantee

        sampled = sampled_guarantee(params, radii, scenario.h, scenario.ordering, phi,
                                    scenario.tau_omega, scenario.delay_omega)
    if args.json:
        report = design_report(params, radii, phi)
        if not on_path:
            report["eq10"]["builtin_paths_refused"] = [
                name for name, (_, ok) in _builtin_paths(params).items() if not ok]
        if car is not None:
            from dataclasses import asdict

            report["car_equivalence"] = plain_data(asdict(car))
        if sampled is not None:
            report["sampled_loop"] = plain_data(sampled.as_dict())
        if vehicle is not None:
            rec, measured = vehicle
            report["vehicle_layer"] = plain_data(
                None if rec is None else {**rec.as_dict(), "measured": (
                    None if measured is None else measured.as_dict())})
        print(json.dumps(report, indent=2, allow_nan=False))
        return 0 if ok else 1
    print(format_design(params, radius))
    if phi > 0:
        print("\n".join(layer_bound(params, phi, radii=radii or [math.inf]).lines()))
    if sampled is not None:
        print("\n".join(sampled.lines()))
    if vehicle is not None:
        rec, measured = vehicle
        print()
        if rec is None:
            print("no chattering to remove: tau_omega = delay_omega = h = 0 is the ideal sliding "
                  "mode (docs/chattering.md)")
        else:
            print(f"vehicle: R = {params.R:g} m, v = {params.v:g} m/s, tau_omega = "
                  f"{scenario.tau_omega:g} s, delay_omega = {scenario.delay_omega:g} s; "
                  f"h = {scenario.h:g} s, {scenario.ordering}")
            print("\n".join(rec.lines()))
            if measured is not None:
                print("\n".join(measured.lines()))
    # format_design already lists every violated condition; the exit status tells scripts.
    return 0 if ok else 1


def _tradeoff(args, scenario, params, ok: bool) -> int:
    """``ism-cosim design --tradeoff``: the design check, then the laws measured on the
    scenario and the recommendation for the budget (cosim.experiments.tradeoff)."""
    import json
    from dataclasses import replace

    from ism_controller.design import format_design

    from ..experiments.plotting import plot_tradeoff
    from ..experiments.scenario import checked
    from ..experiments.tradeoff import measure_tradeoff, recommend

    if not args.json:
        print(format_design(params, None))
    if not ok:
        return 1
    recommend([], args.max_y_tilde, args.max_omega_tv)  # exactly one budget, before any run
    out = Path(args.out)
    files = claim(args, [out / "tradeoff.png", out / "tradeoff.json"])
    s = checked(replace(scenario, R=params.R, v=params.v, d1_bar=params.d1_bar,
                        d2_bar=params.d2_bar, p=params.p, q=params.q, y_R_d=params.y_R_d),
                args.fmu_dir, "scenario")
    print("measuring the laws on the scenario's FMUs ...", file=sys.stderr, flush=True)
    t = measure_tradeoff(s, args.tradeoff_phi, max_y_tilde=args.max_y_tilde,
                         max_omega_tv=args.max_omega_tv, fmu_dir=args.fmu_dir,
                         progress=lambda line: print(line, file=sys.stderr, flush=True))
    plot_tradeoff(t, files[0])
    files[1].write_text(json.dumps(t.as_dict(), indent=2, default=str) + "\n")
    if args.json:
        print(json.dumps(t.as_dict(), indent=2, default=str))
    else:
        print("\n".join(t.lines()))
        print("wrote " + ", ".join(str(f) for f in files))
    return 0 if t.met else 1


def _vehicle_layer(args, scenario, params, radii):
    """(recommendation, measurement) of ``ism-cosim design`` when the vehicle has a lag or a
    delay or --h is given (docs/chattering.md); None otherwise.  The measurement (two FMU runs,
    cosim.experiments.layer_check) is None with --no-measure."""
    from dataclasses import replace

    from ism_controller.vehicle_layer import REDUCTION, recommend_phi

    from ..experiments.layer_check import check_layer
    from ..experiments.scenario import checked

    if not (scenario.tau_omega > 0 or scenario.delay_omega > 0 or args.h is not None):
        return None
    rec = recommend_phi(params, v=params.v, R=params.R, tau_omega=scenario.tau_omega,
                        delay_omega=scenario.delay_omega, h=scenario.h,
                        ordering=scenario.ordering, radii=radii or [math.inf],
                        reduction=args.reduction or REDUCTION)
    if rec is None or args.no_measure:
        return rec, None
    run = checked(replace(scenario, R=params.R, v=params.v, d1_bar=params.d1_bar,
                          d2_bar=params.d2_bar, p=params.p, q=params.q, y_R_d=params.y_R_d),
                  args.fmu_dir, "scenario")
    if not args.json:
        print(f"measuring phi = 0 and phi = {rec.phi:.4g} on the FMUs (two runs; --no-measure "
              "skips them) ...", file=sys.stderr)
    return rec, check_layer(run, rec, args.fmu_dir, t_end=scenario.t_end)


def _replay(results_csv: str, run_id: str, fmu_dir):
    """The replay of a Monte-Carlo or a chattering study's row (told apart by the table's
    columns) and the line that says which run it is."""
    from ..studies.chattering.spec import ACTUATOR_PARAMETERS, replay_chattering_run
    from ..studies.monte_carlo.study import replay_run

    with open(results_csv, newline="") as f:
        header = next(csv.reader(f), [])
    if set(ACTUATOR_PARAMETERS) <= set(header):
        rep = replay_chattering_run(results_csv, run_id, fmu_dir)
        s = rep.spec
        return rep, (f"replay of chattering run {run_id}: {s.label()}, path {s.path[:60]}, "
                     f"{s.disturbance} (seed {s.seed}), y_tilde0 = {s.y_tilde0:.6g} m, "
                     f"theta_tilde0 = {s.theta_tilde0_deg:.6g} deg")
    rep = replay_run(results_csv, run_id, fmu_dir)
    s = rep.spec
    return rep, (f"replay of run {run_id} ({s.population}): path {s.path[:60]}, h = {s.h:.6g} s, "
                 f"{s.ordering}, phi = {s.phi:g}, {s.disturbance} x {s.disturbance_scale:g} "
                 f"(seed {s.seed}), y_tilde0 = {s.y_tilde0:.6g} m, theta_tilde0 = "
                 f"{s.theta_tilde0_deg:.6g} deg, p = {s.p:.6g}, q = {s.q:.6g}")


def _cmd_replay(args) -> int:
    if not args.run_id:
        raise ValueError("--from-results needs --run-id ID (a run_id of the table)")
    if not Path(args.from_results).is_file():
        raise ValueError(f"--from-results: results table not found: {args.from_results}")
    if args.out:
        claim(args, [Path(args.out)])
    rep, what = _replay(args.from_results, args.run_id, args.fmu_dir)
    print(what)
    width = max(map(len, rep.columns))
    for c in rep.columns:
        print(f"  {c:<{width}}  stored {rep.stored[c]:<24} replayed {rep.replayed[c]}")
    if rep.replayed.get("error"):
        print(f"  error: {rep.replayed['error']}")
    if args.out and rep.result is not None:
        out = Path(args.out)
        rep.result.to_dataframe().to_csv(out, index=False)
        print(f"wrote {out}")
    print("replayed outcomes identical to the table" if rep.identical else
          "REPLAY DIFFERS from the table")
    return 0 if rep.identical else 1


def _cmd_counterexample(args) -> int:
    """The counterexample of docs/design.md, "Theorem 1: the missing condition q >= p"."""
    from dataclasses import replace

    import numpy as np

    from ism_controller.sliding_reference import COUNTEREXAMPLE, counterexample_runs

    from ..experiments.plotting import plot_theorem1_counterexample

    # the paper's vehicle and bounds, and a design with q < p (sliding_reference.COUNTEREXAMPLE)
    from ..experiments.scenario import Scenario

    design = scenario_from(args, check=False, default=Scenario(p=COUNTEREXAMPLE.p,
                                                               q=COUNTEREXAMPLE.q)).design
    if not design.q < design.p:
        print(f"ism-cosim counterexample: needs q < p (got q = {design.q:g}, p = {design.p:g}); "
              "with q >= p the corrected Theorem 1 holds and there is nothing to show", file=sys.stderr)
        return 2
    claim(args, [args.out])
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

    from ..experiments.chattering import assess, predicted_onset
    from ..experiments.compare import run_metrics
    from ..experiments.scenario import run_loop, write_scenario

    s = scenario_from(args)
    y0, th0 = s.one_error("run (paper and compare run several)")
    out = Path(args.out or RUN_OUT)
    csv = out if out.suffix == ".csv" else out / "run.csv"
    claim(args, [csv, csv.parent / SCENARIO_FILE]
          + ([] if args.no_plot else [csv.with_suffix(".png")]))
    warn_initial_errors(s, [(y0, th0)])
    res = run_loop(s, args.fmu_dir, record_every=args.record_every)
    print(f"closed loop: {s.controller}, FMI {s.fmi_version}, h = {s.h:g} s, {s.ordering}, "
          f"phi = {s.phi:g}, disturbance = {s.disturbance} (seed {s.seed}), "
          f"y_tilde0 = {y0:g} m, theta_tilde0 = {th0:g} deg; R = {s.R:g} m, v = {s.v:g} m/s")
    print(f"  {res.meta['steps']} steps, stopped by {res.meta['stopped_by']}")
    if s.controller == "ism":
        metrics, verdict = assess(res, onset_h=predicted_onset(s.phi, s.ordering, s.design,
                                                              path_name=s.reference_path))
        _print_metrics(metrics)
        print(textwrap.fill(f"chattering ({verdict.code}): {verdict.text}", width=100,
                            subsequent_indent="  "))
        if s.phi == 0 and (s.tau_omega > 0 or s.delay_omega > 0):
            print(textwrap.fill(_actuator_cycle(s, res), width=100, subsequent_indent="  "))
    else:  # a baseline has no sigma or in_S: the comparison's metrics, from the plant pose
        _print_metrics(run_metrics(res, s.reference_path))
    if args.record_every > 1:
        print(f"  (recorded every {args.record_every} steps: the switching metrics count the "
              "recorded samples)")
    frame = res.to_dataframe()
    _warn_csv_size(frame, csv, args.record_every)
    frame.to_csv(csv, index=False)
    written = [csv, write_scenario(s, csv.parent, command_line(args, ["run"]), [(y0, th0)])]
    if not args.no_plot:
        from ..experiments.plotting import plot_run

        written.append(plot_run(res, s, csv.with_suffix(".png"), dpi=args.dpi))
    print("wrote " + ", ".join(map(str, written)))
    return 0


def _warn_csv_size(frame, csv: Path, record_every: int) -> None:
    """Warn before writing a CSV much larger than :data:`CSV_WARN_BYTES` (estimated from the
    text of its first rows) and say how --record-every shrinks it."""
    sample = frame.iloc[:1000]
    if sample.empty:
        return
    size = len(sample.to_csv(index=False)) * len(frame) / len(sample)
    if size > CSV_WARN_BYTES:
        factor = math.ceil(size / CSV_WARN_BYTES) * record_every
        print(f"warning: writing {csv}, about {size / 1e6:.0f} MB ({len(frame)} rows); "
              f"--record-every {factor} keeps it near {CSV_WARN_BYTES / 1e6:.0f} MB",
              file=sys.stderr, flush=True)


def _actuator_cycle(s, res) -> str:
    """The sign law's limit cycle that the vehicle's lag and delay predict (docs/chattering.md),
    next to the one measured in the run's last half."""
    from ism_controller.chattering_prediction import predict_limit_cycle
    from ..experiments.chattering import measure_result, outside_line_reason

    p = predict_limit_cycle(s.design, v=s.v, R=s.R, tau_omega=s.tau_omega,
                            delay_omega=s.delay_omega, h=s.h, ordering=s.ordering)
    m = measure_result(res)
    reasons = [r for r in ((p.reason if not p.valid else ""),
                           outside_line_reason(res, s.reference_path)) if r]
    where = f" (outside its validity range: {'; '.join(reasons)})" if reasons else ""
    return (f"actuator limit cycle (tau_omega = {s.tau_omega:g} s, delay_omega = "
            f"{s.delay_omega:g} s; docs/chattering.md): predicted for a straight line without "
            f"disturbance{where}: switching rate {p.switching_rate:.4g}/s, theta_tilde "
            f"amplitude {p.amplitude_theta_tilde:.4g} rad, y_tilde {p.amplitude_y_tilde * 1e3:.4g} "
            f"mm; measured here: {m.switching_rate:.4g}/s, {m.amplitude_theta_tilde:.4g} rad, "
            f"{m.amplitude_y_tilde * 1e3:.4g} mm. ism-cosim design --tau-omega "
            f"{s.tau_omega:g} --delay-omega {s.delay_omega:g} --h {s.h:g} recommends a boundary "
            "layer.")


def _paper_errors_deg() -> list[tuple[float, float]]:
    from ..experiments.scenarios import PAPER_INITIAL_ERRORS

    return [(y, round(math.degrees(th), 9)) for y, th in PAPER_INITIAL_ERRORS]  # 30, not 29.999...


def _cmd_paper(args) -> int:
    import numpy as np
    import pandas as pd

    from ..engine.locate import fmu_files
    from ..experiments.metrics import summarize
    from ..experiments.plotting import plot_fig1
    from ..experiments.scenario import run_loop, write_scenario
    from ..experiments.scenarios import MODELS

    s = scenario_from(args)
    if s.controller != "ism":
        raise ValueError(f"controller.model: the paper scenario runs iSM, not {s.controller!r} "
                         "(ism-cosim compare runs the baselines)")
    fmu_files(MODELS, s.fmi_version, args.fmu_dir)  # fail fast (exit 2) before any work
    out = Path(args.out)
    claim(args, [out / f for f in ("fig1.png", "summary.csv", "summary.md", SCENARIO_FILE)])
    errors = s.errors(_paper_errors_deg())
    warn_initial_errors(s, errors)
    where = "" if s.path == "paper" else f" on {_path_words(s.path)}"
    setting = (f"FMI {s.fmi_version}, h = {s.h:g} s, {s.ordering}, phi = {s.phi:g}, "
               f"disturbance = {s.disturbance} (seed {s.seed}); R = {s.R:g} m, v = {s.v:g} m/s, "
               f"p = {s.p:g}, q = {s.q:g}")
    print(f"paper scenario (Sec. 4){where}: {setting}")
    results, rows = [], []
    for i, error in enumerate(errors, start=1):
        res = run_loop(s, args.fmu_dir, error)
        results.append(res)
        rows.append({"y_tilde0": error[0], "theta_tilde0_deg": error[1], **summarize(res),
                     "stopped_by": res.meta["stopped_by"]})
        m = res.meta
        print(f"  run {i}/{len(errors)}: y_tilde0 = {m['y_tilde0']:g} m, theta_tilde0 = "
              f"{np.degrees(m['theta_tilde0']):g} deg: {m['steps']} steps, "
              f"stopped by {m['stopped_by']} at t = {m['t_final']:.3f} s", flush=True)
    summary = pd.DataFrame(rows)
    fig = plot_fig1({"iSM": results}, s.reference_path, out / "fig1.png", design=s.design,
                    title=f"iSM, FMI {s.fmi_version} co-simulation, h = {s.h:g} s, "
                          f"{s.disturbance} disturbance, R = {s.R:g} m, v = {s.v:g} m/s")
    summary.to_csv(out / "summary.csv", index=False)
    md = markdown_table(summary)
    (out / "summary.md").write_text(
        f"Paper scenario{where}: {setting}.\n"
        "Metrics as in docs/design.md, \"Metrics\" (bounds and rates over the last half of each "
        "run; theta_tilde_bound in rad).\n\n" + md)
    toml = write_scenario(s, out, command_line(args, ["paper"]), errors)
    print(md, end="")
    print(f"wrote {fig}, {out / 'summary.csv'}, {out / 'summary.md'}, {toml}")
    return 0


def _path_words(path: str) -> str:
    return f"the {path} path" if not path.lstrip().startswith("{") else "the given path"


def _cmd_compare(args) -> int:
    """``ism-cosim compare``: run, print the table, write comparison.png/.csv/.md to --out."""
    from ..experiments.compare import CONTROLLERS, ordering_report, plot_comparison, run_comparison
    from ..engine.locate import fmu_files
    from ..experiments.scenario import write_scenario

    s = scenario_from(args)
    keys = words(args.controllers)
    unknown = [k for k in keys if k not in CONTROLLERS]
    if unknown or not keys:
        raise ValueError(f"--controller: unknown {', '.join(unknown) or '(empty)'}; "
                         f"choose from {', '.join(CONTROLLERS)}")
    # fail fast (exit 2) before any work
    fmu_files([CONTROLLERS[k].model for k in keys] + ["DubinsPlant"], s.fmi_version, args.fmu_dir)
    out = Path(args.out)
    claim(args, [out / f for f in ("comparison.png", "comparison.csv", "comparison_summary.csv",
                                   "comparison.md", SCENARIO_FILE)])
    errors = s.errors(_paper_errors_deg())
    warn_initial_errors(s, errors)
    setting = (f"FMI {s.fmi_version}, h = {s.h:g} s, {s.ordering}, phi = {s.phi:g} "
               f"(iSM, Balluchi), {s.disturbance} disturbance (seed {s.seed}), R = {s.R:g} m, "
               f"v = {s.v:g} m/s")
    where = _path_words(s.path)
    print(f"comparison on {where}: {', '.join(keys)}; {setting}", flush=True)

    def progress(key, i, n, res):
        m = res.meta
        print(f"  {key} run {i}/{n}: y_tilde0 = {m['y_tilde0']:g} m, theta_tilde0 = "
              f"{math.degrees(m['theta_tilde0']):g} deg: {m['steps']} steps, stopped by "
              f"{m['stopped_by']} at t = {m['t_final']:.3f} s", flush=True)

    cmp = run_comparison(args.fmu_dir, s.fmi_version, keys,
                         initial_errors=[(y, math.radians(th)) for y, th in errors], h=s.h,
                         disturbance=s.disturbance, seed=s.seed, ordering=s.ordering, phi=s.phi,
                         design=s.design, path_name=s.path, t_end=s.t_end,
                         plant_params=s.plant_overrides(), progress=progress,
                         plant_model=s.plant_model)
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
    toml = write_scenario(s, out, command_line(args, ["compare"]), errors)
    print(text, end="")
    print(f"wrote {fig}, {out / 'comparison.csv'}, {out / 'comparison_summary.csv'}, "
          f"{out / 'comparison.md'}, {toml}")
    return 0
