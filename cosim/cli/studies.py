"""``ism-cosim study ...``: the step-size / boundary-layer sweep, the co-simulation error study
and the Monte-Carlo verification of Theorems 1-2 (cosim.studies)."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from ..engine.locate import resolve_fmu
from ..experiments.scenario import SCENARIO_FILE
from .options import (add_fmu_dir_option, add_scenario_arguments, command_line, floats, ints,
                      path_text, positive_int, scenario_from, scenario_given, warn_initial_errors,
                      words)
from .outputs import add_force_option, claim, claim_study

__all__ = ["register"]

#: the files of each resumable study in its folder (beside study.json): those --force
#: replaces; the figures and tables are rewritten from results.csv on every resume
_STEP_SIZE_FILES = ("results.csv", "worst_case.csv", "exponents.csv", "exponents_worst_case.csv",
                    "onset.csv", "metrics_vs_h.png", "onset.png", "report.md", SCENARIO_FILE)
_CHATTERING_FILES = ("results.csv", "regimes.csv", "chattering_vs_tau_h.png", "report.md",
                     SCENARIO_FILE)
_MONTE_CARLO_FILES = ("results.csv", "counts.csv", "phase_portrait.png", "max_exit_vs_h.png",
                      "report.md", SCENARIO_FILE)


def _study_fmu_options(p: argparse.ArgumentParser, **scenario_groups) -> None:
    add_fmu_dir_option(p)
    add_scenario_arguments(p, **scenario_groups)
    p.add_argument("--controller-fmu", default="IsmController",
                   help="controller: a model name (in --fmu-dir, else among the shipped FMUs) "
                        "or a path to an .fmu (default: %(default)s)")
    p.add_argument("--plant-fmu", default="DubinsPlant",
                   help="plant: a model name (as --controller-fmu) or a path to an .fmu "
                        "(default: %(default)s)")


def _refuse_actuator(s, why: str) -> None:
    """A study whose runs apply no actuator lag or delay (``why``) refuses a scenario that has
    one."""
    from ..experiments.scenario import ACTUATOR_PARAMETERS

    for name in ACTUATOR_PARAMETERS:
        if getattr(s, name) != 0:
            raise ValueError(f"vehicle.{name}: {why}; leave vehicle.{name} out (got "
                             f"{getattr(s, name)!r}); ism-cosim study chattering and study "
                             "step-size run the vehicle's lag and delay, ism-cosim design "
                             "--tau-omega T --delay-omega D predicts and measures their chattering")


def _add_actuator_sweep(p: argparse.ArgumentParser, tau_default: str, delay_default: str) -> None:
    """The plant's actuator lags and delays a study sweeps, each delay with every lag."""
    p.add_argument("--tau-omega", dest="tau_omegas", type=floats, default=None,
                   help=f"comma-separated actuator lags [s], >= 0 (default: {tau_default})")
    p.add_argument("--delay-omega", dest="delay_omegas", type=floats, default=None,
                   help="comma-separated turn-rate delays [s], >= 0, each with every "
                        f"--tau-omega (default: {delay_default})")


def _fmu_identity(*fmus) -> dict:
    """What a study's fingerprint says of its FMUs: model name and instantiation token."""
    from ..studies.spec import fmu_info

    return {f"{i.model_name}": i.token for i in map(fmu_info, fmus)}


def _study_fingerprint(study: str, scenario, errors, grid: dict, *fmus) -> dict:
    """What a study folder's study.json records (cosim.cli.outputs.claim_study): the study, its
    complete base scenario, its grid and its FMUs."""
    from dataclasses import asdict

    return {"study": study, "scenario": asdict(scenario.resolved(errors)), "grid": grid,
            "fmus": _fmu_identity(*fmus)}


def _add_execution_options(p: argparse.ArgumentParser, default_out: str) -> None:
    """Where a resumable study runs (local pool or Dask, cosim.studies.executor) and writes."""
    p.add_argument("--workers", type=positive_int, default=None,
                   help="local worker processes (default: the available cores)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="send the runs to an existing Dask cluster, e.g. tcp://10.0.0.5:8786 "
                        "(default: none, the local pool)")
    p.add_argument("--max-runs", type=positive_int, default=None,
                   help="stop after this many new runs (rerun the command to continue) "
                        "(default: no limit)")
    p.add_argument("--no-plot", action="store_true", help="skip the figures")
    p.add_argument("--out", default=default_out,
                   help="output directory; the same command resumes the study it holds "
                        "(default: %(default)s)")
    add_force_option(p, "another study's results in --out, or other files of the study's names")


def register(sub) -> None:
    from ..engine.master import ORDERINGS
    from ..studies.spec import PROFILES

    study = sub.add_parser("study", help="step-size / boundary-layer studies")
    ssub = study.add_subparsers(dest="study", required=True)

    p = ssub.add_parser(
        "step-size", help="sweep h and phi; exponents, user bounds, chattering onset",
        description="Sweep log-spaced communication steps h and boundary layers phi over initial "
                    "errors, disturbance profiles and orderings. Writes results.csv (one row per "
                    "run; an interrupted study resumes), metrics_vs_h.png, onset.png and report.md.")
    _study_fmu_options(p, phi=False, plant=False, initial=False, cosim=False,
                       omit=("tau_omega", "delay_omega"))
    p.add_argument("--h-min", type=float, default=5e-4, help="smallest h [s] (default: %(default)s)")
    p.add_argument("--h-max", type=float, default=0.2, help="largest h [s] (default: %(default)s)")
    p.add_argument("--n-h", type=positive_int, default=10,
                   help="number of log-spaced h values (default: %(default)s)")
    p.add_argument("--h", dest="h_list", type=floats, default=None,
                   help="explicit comma-separated h values [s] (default: --h-min/--h-max/--n-h)")
    p.add_argument("--phi", type=floats, default=[0.0, 1e-4, 1e-3, 1e-2],
                   help="comma-separated boundary layers [-]; 0 = sign law")
    p.add_argument("--law", type=words, default=None,
                   help="comma-separated IsmController laws from sign, layer, implicit: sign and "
                        "implicit run at phi = 0, layer at every phi > 0 of --phi (default: "
                        "every --phi with the sign law, whose phi > 0 is the layer)")
    _add_actuator_sweep(p, "the scenario's vehicle.tau_omega, 0",
                        "the scenario's vehicle.delay_omega, 0")
    p.add_argument("--paper-error", default="paper", metavar="all|INDEX,...",
                   help="which of the paper's four initial errors: 'paper' or 'all' (the four) "
                        "or 1-based indices, e.g. 1,3; with --initial-error, 'paper' takes none "
                        "of them")
    p.add_argument("--initial-error", nargs=2, type=float, action="append", default=None,
                   metavar=("Y_TILDE0", "THETA_TILDE0_DEG"),
                   help="an initial error of your own [m] [deg]; repeatable (default: the "
                        "scenario's, else the paper's)")
    p.add_argument("--disturbance", dest="disturbances", type=words, default=None,
                   metavar="PROFILE,...",
                   help=f"comma-separated profiles from {', '.join(PROFILES)}; 'constant' is the "
                        "worst constant case d1 = +d1_bar, d2 = -d2_bar (default: the scenario's "
                        "profile, random)")
    p.add_argument("--seed", dest="seeds", type=ints, default=None, metavar="SEED,...",
                   help="comma-separated disturbance seeds of the random/telegraph profiles [-] "
                        "(default: the scenario's seed, 0)")
    p.add_argument("--ordering", dest="orderings", type=words, default=list(ORDERINGS),
                   metavar="ORDERING,...", help="comma-separated master orderings")
    p.add_argument("--t-end", type=float, default=None,
                   help="safety stop [s] (default: the scenario's, else 3x the path travel time; "
                        "runs end at the path end)")
    p.add_argument("--max-y-tilde", type=float, default=None,
                   help="bound on the y_tilde bound [m] (default: none)")
    p.add_argument("--max-theta-tilde-deg", type=float, default=None,
                   help="bound on the theta_tilde bound [deg] (default: none)")
    p.add_argument("--max-switching-rate", type=float, default=None,
                   help="bound on the switching rate [sign changes of omega per s] (default: "
                        "none)")
    _add_execution_options(p, "results/step-size")
    p.set_defaults(handler=_cmd_step_size)

    p = ssub.add_parser(
        "cosim-error", help="co-simulation error vs a monolithic continuous-time reference",
        description="Compare the FMU co-simulation of the boundary-layer loop with a python-control "
                    "nonlinear reference of the whole loop (DOP853, rtol 1e-10) and fit the order "
                    "of the error in h.")
    _study_fmu_options(p, phi=False, cosim=False)
    p.add_argument("--h", dest="h_list", type=floats, default=[1e-3, 2e-3, 4e-3, 8e-3, 1.6e-2],
                   help="comma-separated h values [s]")
    p.add_argument("--phi", type=float, default=None,
                   help="boundary layer (> 0) [-] (default: the scenario's phi if > 0, else 0.01)")
    p.add_argument("--ordering", dest="orderings", type=words, default=list(ORDERINGS),
                   metavar="ORDERING,...", help="comma-separated master orderings")
    p.add_argument("--t-end", type=float, default=None,
                   help="compared interval [0, t_end] [s] (default: the scenario's t_end, else 15)")
    p.add_argument("--no-plot", action="store_true", help="skip the figure")
    p.add_argument("--out", default="results/cosim-error", help="output directory (default: %(default)s)")
    add_force_option(p)
    p.set_defaults(handler=_cmd_cosim_error)

    _register_monte_carlo(ssub)
    _register_chattering(ssub)
    _register_car_robustness(ssub)


def _initial_errors(args, scenario) -> list[tuple[float, float]]:
    from ..experiments.scenarios import PAPER_INITIAL_ERRORS

    paper = [(y, round(math.degrees(th), 9)) for y, th in PAPER_INITIAL_ERRORS]
    if (scenario.initial_errors is not None and args.initial_error is None
            and args.paper_error == "paper"):  # the options given win over the file
        return list(scenario.initial_errors)
    chosen: list[tuple[float, float]] = []
    if args.initial_error is None or args.paper_error != "paper":
        if args.paper_error.strip().lower() in ("paper", "all"):
            chosen = list(paper)
        else:
            try:
                idx = [int(i) for i in words(args.paper_error)]
            except ValueError:
                raise ValueError(f"--paper-error must be 'paper', 'all' or indices 1..4, "
                                 f"got {args.paper_error!r}") from None
            bad = [i for i in idx if not 1 <= i <= len(paper)]
            if bad:
                raise ValueError(f"--paper-error indices must be in 1..{len(paper)}, got {bad}")
            chosen = [paper[i - 1] for i in idx]
    chosen += [tuple(e) for e in (args.initial_error or [])]
    return chosen


def _cmd_step_size(args) -> int:
    from ..studies.step_size.analysis import Bounds
    from ..studies.step_size.spec import log_spaced
    from ..studies.step_size.study import run_step_size_study

    from ..experiments.scenario import write_scenario

    s = scenario_from(args, skip=("phi",))  # --phi here is the swept list
    controller = resolve_fmu(args.controller_fmu, s.fmi_version, args.fmu_dir)
    plant = resolve_fmu(args.plant_fmu, s.fmi_version, args.fmu_dir)
    hs = sorted(set(args.h_list)) if args.h_list else log_spaced(args.h_min, args.h_max, args.n_h)
    actuators = [(tau, delay) for tau in sorted(set(args.tau_omegas or [s.tau_omega]))
                 for delay in sorted(set(args.delay_omegas or [s.delay_omega]))]
    errors = _initial_errors(args, s)
    disturbances = args.disturbances or [s.disturbance]
    seeds = args.seeds or [s.seed]
    grid = {"h": hs, "phi": args.phi, "initial_errors": errors, "disturbance": disturbances,
            "seed": seeds, "ordering": args.orderings, "law": args.law or ["sign"],
            "actuator": actuators}
    claim_study(args, args.out, _study_fingerprint("step-size", s, errors, grid, controller, plant),
                _STEP_SIZE_FILES)
    warn_initial_errors(s, errors)
    print(f"step-size study: {controller.name} + {plant.name} (FMI {s.fmi_version}), "
          f"R = {s.R:g} m, v = {s.v:g} m/s, p = {s.p:g}, q = {s.q:g}, "
          f"h = {', '.join(f'{h:g}' for h in hs)} s, phi = {', '.join(f'{p:g}' for p in args.phi)}, "
          f"{len(errors)} initial error(s), disturbances {', '.join(disturbances)}, "
          f"orderings {', '.join(args.orderings)}, laws {', '.join(args.law or ['sign'])}, "
          f"(tau_omega, delay_omega) = {', '.join(f'({t:g}, {d:g})' for t, d in actuators)} s",
          flush=True)
    command = command_line(args, ["study", "step-size"])
    write_scenario(s, args.out, command, errors,
                   what="The base scenario; the study sweeps h, phi, the orderings, the profiles "
                        "and the seeds of")
    study = run_step_size_study(
        controller, plant, h_values=hs, phis=args.phi, initial_errors=errors,
        disturbances=disturbances, orderings=args.orderings, seeds=seeds, design=s.design,
        path=s.path, t_end=s.t_end, out=args.out, laws=args.law, actuators=actuators,
        bounds=Bounds(args.max_y_tilde, args.max_theta_tilde_deg, args.max_switching_rate),
        workers=args.workers, scheduler=args.scheduler, max_runs=args.max_runs,
        plots=not args.no_plot, progress=lambda text: print(text, flush=True), command=command,
        plant_params=s.plant_overrides())
    run = study.run
    print(f"{run.ran} run(s) in {run.elapsed:.1f} s ({run.skipped} already done, "
          f"{run.failed} failed); {len(study.rows)} of {run.total} rows in {args.out}/results.csv")
    e = study.curve_exponents
    if not e.empty:
        print("fitted exponents (worst case over the cases; metric ~ h^a):")
        for _, r in e.iterrows():
            print(f"  {r['controller']} {r['law']} phi={r['phi']:g} {r['ordering']}: y bound "
                  f"{r['y_tilde_bound_exponent']:.2f}, theta bound {r['theta_tilde_bound_exponent']:.2f}, "
                  f"switching rate {r['switching_rate_exponent']:.2f} (h {r['h_min']:g}..{r['h_max']:g} s)")
    for _, r in study.onset.iterrows():
        lo, hi = r["predicted_min"], r["predicted_max"]
        predicted = f"{lo:.3g} s" if math.isclose(lo, hi, rel_tol=1e-9) else f"{lo:.3g} .. {hi:.3g} s"
        print(f"  onset phi={r['phi']:g} {r['ordering']} {r['disturbance']}: measured in "
              f"({r['h_inside']:.3g}, {r['h_outside']:.3g}] s, predicted {predicted}")
    for _, r in study.targets.iterrows():
        print(f"  implicit law: {r['target']}: {'met' if r['met'] else 'MISSED'}, worst "
              f"{r['worst']:.3g}" + (f" ({r['where']})" if r["where"] else ""))
    print("wrote " + ", ".join(str(f) for f in study.files))
    return 0


def _cmd_cosim_error(args) -> int:
    from ..studies.cosim_error.study import run_cosim_error_study

    from dataclasses import replace

    from ..experiments.scenario import write_scenario

    s = scenario_from(args, skip=("phi", "t_end"))
    _refuse_actuator(s, "the continuous-time reference of the study models no actuator lag or "
                        "delay")
    phi = args.phi if args.phi is not None else (s.phi if s.phi > 0 else 0.01)
    t_end = args.t_end if args.t_end is not None else (15.0 if s.t_end is None else s.t_end)
    s = replace(s, phi=phi, t_end=t_end)
    y0, th0 = s.one_error("the co-simulation error study")
    controller = resolve_fmu(args.controller_fmu, s.fmi_version, args.fmu_dir)
    plant = resolve_fmu(args.plant_fmu, s.fmi_version, args.fmu_dir)
    out = Path(args.out)
    claim(args, [out / f for f in ("cosim_error.csv", "cosim_error_orders.csv", SCENARIO_FILE)]
          + ([] if args.no_plot else [out / "cosim_error.png"]))
    warn_initial_errors(s, [(y0, th0)])
    print(f"co-simulation error vs the continuous-time reference: R = {s.R:g} m, v = {s.v:g} m/s, "
          f"phi = {phi:g}, {s.disturbance} disturbance, t in [0, {t_end:g}] s", flush=True)
    study = run_cosim_error_study(
        controller, plant, out=out, h_values=args.h_list, phi=phi, orderings=args.orderings,
        y_tilde0=y0, theta_tilde0_deg=th0, disturbance=s.disturbance, seed=s.seed,
        design=s.design, path=s.path, t_end=t_end, progress=lambda text: print(text, flush=True),
        plots=not args.no_plot, plant_params=s.plant_overrides())
    write_scenario(s, out, command_line(args, ["study", "cosim-error"]), [(y0, th0)],
                   what="The base scenario; the study sweeps h and the orderings of")
    for _, r in study.orders.iterrows():
        print(f"  {r['ordering']}: order {r['position_error_order']:.2f} (position), "
              f"{r['heading_error_order']:.2f} (heading), {r['y_tilde_error_order']:.2f} (y_tilde)")
    print("wrote " + ", ".join(str(f) for f in study.files))
    return 0


# --- study monte-carlo ---------------------------------------------------------------------
def _range(text: str) -> tuple[float, float]:
    values = floats(text)
    if len(values) != 2:
        raise argparse.ArgumentTypeError(f"need LOW,HIGH, got {text!r}")
    return (values[0], values[1])


def _populations(text: str) -> tuple[tuple[str, float], ...]:
    out = []
    for item in words(text):
        name, _, w = item.partition("=")
        try:
            out.append((name.strip(), float(w)))
        except ValueError:
            raise argparse.ArgumentTypeError(f"need NAME=WEIGHT items, got {item!r}") from None
    return tuple(out)


#: range option dest -> what it leaves drawn when the study has a scenario as its base
#: (cosim.studies.monte_carlo.spec.VARIABLE)
_MC_VARIED = {"R_range": "R", "v_range": "v", "d1_bar_range": "d1_bar", "d2_bar_max": "d2_bar",
              "p_max": "design", "eta_range": "eta", "phi_range": "phi", "layer_probability": "phi",
              "freq_range": "freq", "profiles": "profiles", "orderings": "orderings",
              "paths": "paths"}


def _drawn_paths(text: str):
    """The Monte-Carlo ``--path``: built-in names and/or 'random', comma-separated (a tuple:
    drawn with equal probability), else one path (a name, document or file, held fixed)."""
    from ism_controller.paths import BUILTIN_DOCUMENTS

    from ..studies.monte_carlo.spec import RANDOM_PATH

    names = tuple(words(text))
    if names and all(n in BUILTIN_DOCUMENTS or n == RANDOM_PATH for n in names):
        return names
    return path_text(text)


class _StudySeedAction(argparse.Action):
    """``--seed`` given to the Monte-Carlo study: refused with what to give instead (there
    ``--seed`` would be the disturbance seed, which every run draws)."""

    def __call__(self, parser, namespace, values, option_string=None):
        parser.error("--seed is the disturbance seed, which every Monte-Carlo run draws; the "
                     "study's own seed is --study-seed")


def _register_monte_carlo(ssub) -> None:
    from ..studies.monte_carlo.spec import POPULATIONS, Ranges

    r = Ranges()
    p = ssub.add_parser(
        "monte-carlo", help="Monte-Carlo verification of Theorems 1-2 and the boundary-layer bound",
        description="Sample designs, paths, initial errors (inside S and in a shell outside it), "
                    "disturbances (at and beyond the bounds), h and orderings from --study-seed; run them "
                    "resumably on a local pool or Dask; write results.csv, counts.csv, "
                    "phase_portrait.png, max_exit_vs_h.png and report.md. Ranges: "
                    "cosim/studies/monte_carlo/spec.py. With --scenario (or any of the scenario's "
                    "options) the scenario is the base: its vehicle, design, path, disturbance, "
                    "h, phi and ordering are held fixed, but for those whose range option is "
                    "given; every run still draws its population, initial error and "
                    "disturbance seed.")
    p.add_argument("--n", type=positive_int, default=1000,
                   help="number of runs; a larger --n extends a stored study")
    p.add_argument("--study-seed", type=int, default=0,
                   help="the study's seed, from which every run is drawn [-]")
    p.add_argument("--seed", action=_StudySeedAction, nargs="?", help=argparse.SUPPRESS)
    add_fmu_dir_option(p)
    # the study draws the initial errors, the disturbance seeds and the stop time itself; the
    # path, the profile and the ordering are drawn from the lists below
    add_scenario_arguments(p, initial=False,
                           omit=("seed", "t_end", "tau_omega", "delay_omega", "path",
                                 "disturbance", "ordering"))
    p.add_argument("--path", type=_drawn_paths, default=None, metavar="NAME,...|FILE.json",
                   help="comma-separated built-in paths and/or 'random' (the general path "
                        "generator), drawn with equal probability, or one path document held "
                        f"fixed (default: the scenario's, else {','.join(r.paths)})")
    p.add_argument("--disturbance", dest="profiles", type=words, default=None,
                   metavar="PROFILE,...",
                   help="disturbance profiles drawn with equal probability (default: the "
                        "scenario's, else all)")
    p.add_argument("--ordering", dest="orderings", type=words, default=None,
                   metavar="ORDERING,...",
                   help="master orderings drawn with equal probability (default: the "
                        "scenario's, else both)")
    p.add_argument("--populations", type=_populations,
                   default=r.populations, metavar="NAME=W,...",
                   help=f"population weights, names {', '.join(POPULATIONS)} (default: "
                        + ",".join(f"{n}={w:g}" for n, w in r.populations) + ")")
    for name, attr, unit in (("R", "R", "[m]"), ("v", "v", "[m/s]"), ("d1-bar", "d1_bar", "[-]"),
                             ("eta", "eta", "h v/R [-], log-uniform"),
                             ("phi", "phi", "[-], log-uniform"),
                             ("freq", "freq", "[Hz], log-uniform")):
        lo, hi = getattr(r, attr)
        p.add_argument(f"--{name}-range", dest=f"{attr}_range", type=_range, default=None,
                       metavar="LOW,HIGH", help=f"range of {attr} {unit} (default: {lo:g},{hi:g})")
    p.add_argument("--d2-bar-max", type=float, default=None,
                   help=f"largest d2_bar [-] (below the eq. (19) limit) (default: {r.d2_bar_max:g})")
    p.add_argument("--p-max", type=float, default=None,
                   help=f"largest p [-]; with a scenario, draws the design p, q (default: "
                        f"{r.p_max:g})")
    p.add_argument("--layer-probability", type=float, default=None,
                   help=f"probability of a boundary layer phi > 0 [-] (default: "
                        f"{r.layer_probability:g})")
    p.add_argument("--shell", type=float, default=r.shell,
                   help="width of the shell outside S, in exit depth (units of R) [-]")
    _add_execution_options(p, "results/monte-carlo")
    p.set_defaults(handler=_cmd_monte_carlo)


def _monte_carlo_ranges(args):
    """The study's ranges from the options, and its base scenario (None without one)."""
    from ..studies.monte_carlo.spec import Ranges, ranges_from_scenario

    # --path: a tuple of names is drawn from; one document is the base scenario's path
    args.paths = args.path if isinstance(args.path, tuple) else None
    if args.paths is not None:
        args.path = None

    given = {dest: getattr(args, dest) for dest in _MC_VARIED if getattr(args, dest) is not None}
    ranges = Ranges(**{dest.removesuffix("_range"): value if not isinstance(value, list) else tuple(value)
                       for dest, value in given.items()},
                    shell=args.shell, populations=tuple(args.populations))
    if not scenario_given(args):
        return ranges, None
    s = scenario_from(args)
    _refuse_actuator(s, "the Monte-Carlo study verifies Theorems 1-2, which model no actuator "
                        "lag or delay")
    return ranges_from_scenario(s, ranges, {_MC_VARIED[d] for d in given}), s


def _cmd_monte_carlo(args) -> int:
    from ..experiments.scenario import write_scenario
    from ..studies.monte_carlo.study import run_monte_carlo_study

    ranges, base = _monte_carlo_ranges(args)
    fmi_version = base.fmi_version if base else (args.fmi_version or 2)
    controller = resolve_fmu("IsmController", fmi_version, args.fmu_dir)
    plant = resolve_fmu("DubinsPlant", fmi_version, args.fmu_dir)
    command = command_line(args, ["study", "monte-carlo"])
    from dataclasses import asdict

    fingerprint = {"study": "monte-carlo", "study_seed": args.study_seed,
                   "ranges": asdict(ranges), "fmus": _fmu_identity(controller, plant)}
    claim_study(args, args.out, fingerprint, _MONTE_CARLO_FILES)
    if base is not None:
        write_scenario(base, args.out, command, (),
                       what="The base scenario; every run draws its population, initial error and "
                            "disturbance seed, and the quantities named by range options, for")
    paths = [ranges.base.path[:40]] if ranges.base.path else list(ranges.paths)
    print(f"Monte-Carlo study: {args.n} runs from study seed {args.study_seed}, {controller.name} + "
          f"{plant.name} (FMI {fmi_version}), paths {', '.join(paths)}"
          + (", the scenario as the base" if base else ""), flush=True)
    study = run_monte_carlo_study(
        controller, plant, n=args.n, seed=args.study_seed, ranges=ranges, out=args.out,
        workers=args.workers, scheduler=args.scheduler, max_runs=args.max_runs,
        plots=not args.no_plot, progress=lambda s: print(s, flush=True), fmu_dir=args.fmu_dir,
        command=command)
    run = study.run
    rate = f", {run.ran / run.elapsed:.1f} runs/s" if run.ran and run.elapsed > 0 else ""
    print(f"{run.ran} run(s) in {run.elapsed:.1f} s{rate} ({run.skipped} already done, "
          f"{run.failed} failed); {len(study.rows)} of {run.total} rows in {args.out}/results.csv")
    for _, r in study.counts.iterrows():
        print(f"  {r['group']}: {r['runs']} runs, left S {r['left_S']} (upper95 "
              f"{r['left_S_upper95']:.3g}), not converged {r['not_converged']} (upper95 "
              f"{r['not_converged_upper95']:.3g})")
    print("wrote " + ", ".join(str(f) for f in study.files))
    return 0


# --- study chattering ----------------------------------------------------------------------
def _chattering_default():
    """The base scenario of the chattering study when no --scenario is given: the setting of
    the limit-cycle prediction, the loop near sigma = 0 on a line without disturbance, reached
    from a small initial error."""
    from ..experiments.scenario import Scenario

    return Scenario(path="straight", disturbance="none", initial_errors=((0.1, 0.0),))


def _register_chattering(ssub) -> None:
    from ..engine.master import ORDERINGS
    from ..studies.chattering.spec import DEFAULT_T_END

    p = ssub.add_parser(
        "chattering", help="limit cycle from actuator lag, delay and h: predicted vs measured",
        description="Sweep the plant's actuator lag tau_omega, its delay delay_omega, h and the "
                    "orderings for the sign law near sigma = 0 (by default on a straight path "
                    "without disturbance); measure the switching rate and the amplitudes of "
                    "theta_tilde, y_tilde and sigma on the FMUs next to their prediction. Writes "
                    "results.csv (one row per run; an interrupted study resumes), regimes.csv, "
                    "chattering_vs_tau_h.png and report.md (docs/study-chattering.md).")
    _study_fmu_options(p, phi=False, cosim=False, omit=("tau_omega", "delay_omega"))
    _add_actuator_sweep(p, "the scenario's vehicle.tau_omega if not 0, else 0,0.01,0.03",
                        "the scenario's vehicle.delay_omega if not 0, else 0,0.01")
    p.add_argument("--h", dest="h_list", type=floats, default=[1e-3, 2e-3, 4e-3, 8e-3],
                   help="comma-separated h values [s]")
    p.add_argument("--ordering", dest="orderings", type=words, default=list(ORDERINGS),
                   metavar="ORDERING,...", help="comma-separated master orderings")
    p.add_argument("--t-end", type=float, default=None,
                   help=f"length of each run [s]; the cycle is measured over its last half "
                        f"(default: the scenario's t_end, else {DEFAULT_T_END:g})")
    p.add_argument("--tolerance", type=float, default=None,
                   help="relative error up to which the prediction holds at a grid point, for "
                        "the regime table [-] (default: the tolerance the derivation claims at "
                        "each point)")
    _add_execution_options(p, "results/chattering")
    p.set_defaults(handler=_cmd_chattering)


def _cmd_chattering(args) -> int:
    from dataclasses import replace

    from ..experiments.scenario import write_scenario
    from ..studies.chattering.spec import DEFAULT_T_END
    from ..studies.chattering.study import run_chattering_study
    from ..studies.chattering.report import describe_point

    s = scenario_from(args, skip=("t_end",), default=_chattering_default())
    taus = sorted(set(args.tau_omegas or ([s.tau_omega] if s.tau_omega else [0.0, 0.01, 0.03])))
    delays = sorted(set(args.delay_omegas or ([s.delay_omega] if s.delay_omega
                                              else [0.0, 0.01])))
    t_end = args.t_end if args.t_end is not None else (DEFAULT_T_END if s.t_end is None
                                                       else s.t_end)
    s = replace(s, t_end=t_end)
    y0, th0 = s.one_error("the chattering study")
    controller = resolve_fmu(args.controller_fmu, s.fmi_version, args.fmu_dir)
    plant = resolve_fmu(args.plant_fmu, s.fmi_version, args.fmu_dir)
    hs = sorted(set(args.h_list))
    grid = {"tau_omega": taus, "delay_omega": delays, "h": hs, "ordering": args.orderings}
    claim_study(args, args.out, _study_fingerprint("chattering", s, [(y0, th0)], grid, controller,
                                                   plant), _CHATTERING_FILES)
    warn_initial_errors(s, [(y0, th0)])
    print(f"chattering study: {controller.name} + {plant.name} (FMI {s.fmi_version}), "
          f"R = {s.R:g} m, v = {s.v:g} m/s, q = {s.q:g}, path {s.path[:40]}, {s.disturbance} "
          f"disturbance, tau_omega = {', '.join(f'{x:g}' for x in taus)} s, "
          f"delay_omega = {', '.join(f'{x:g}' for x in delays)} s, "
          f"h = {', '.join(f'{h:g}' for h in hs)} s, orderings {', '.join(args.orderings)}",
          flush=True)
    command = command_line(args, ["study", "chattering"])
    write_scenario(s, args.out, command, [(y0, th0)],
                   what="The base scenario; the study sweeps tau_omega, delay_omega, h and the "
                        "orderings of")
    study = run_chattering_study(
        controller, plant, tau_omegas=taus, delay_omegas=delays, h_values=hs,
        orderings=args.orderings,
        design=s.design, path=s.path, disturbance=s.disturbance, seed=s.seed,
        initial_error=(y0, th0), t_end=t_end, tolerance=args.tolerance, out=args.out,
        workers=args.workers, scheduler=args.scheduler, max_runs=args.max_runs,
        plots=not args.no_plot, progress=lambda text: print(text, flush=True), command=command,
        plant_params=s.plant_overrides())
    run = study.run
    print(f"{run.ran} run(s) in {run.elapsed:.1f} s ({run.skipped} already done, "
          f"{run.failed} failed); {len(study.rows)} of {run.total} rows in {args.out}/results.csv")
    for name, what in (("valid", "inside the prediction's validity range"),
                       ("all", "over the whole grid")):
        point = study.worst.get(name)
        print(f"worst relative error {what}: "
              + (describe_point(point) if point else "no grid point"))
    print("wrote " + ", ".join(str(f) for f in study.files))
    return 0


def _register_car_robustness(ssub) -> None:
    from ..studies.car_robustness import CASES

    p = ssub.add_parser(
        "car-robustness", help="the Dubins design on car-like plants: lateral error and exits "
                               "from S against speed, mu, steering lag and dead time",
        description="Run the iSM designed for the Dubins vehicle (d1_bar = d2_bar = 0.1) on the "
                    "BicyclePlant and SingleTrackPlant with documented parameter sets, moving "
                    "one factor at a time; mark where the equivalent disturbance predicts the "
                    "guarantees (docs/manual/your-vehicle.md). Writes results.csv, "
                    "car_robustness.png and report.md.")
    add_fmu_dir_option(p)
    p.add_argument("--case", type=lambda t: [c for c in t.split(",") if c],
                   default=list(CASES),
                   help=f"comma-separated cases from {', '.join(CASES)} (default: all)")
    p.add_argument("--h", type=float, default=2e-3, help="communication step [s] (default: "
                                                         "%(default)s)")
    p.add_argument("--out", default="results/car-robustness",
                   help="output directory (default: %(default)s)")
    p.add_argument("--force", action="store_true", help="overwrite the results of an earlier run")
    p.set_defaults(handler=_cmd_car_robustness)


def _cmd_car_robustness(args) -> int:
    import pandas as pd

    from ..studies.car_robustness import CASES, plot_study, report_text, run_study

    unknown = [c for c in args.case if c not in CASES]
    if unknown or not args.case:
        print(f"ism-cosim study car-robustness: unknown case(s) {', '.join(unknown) or '(none)'}; "
              f"cases: {', '.join(CASES)}", file=sys.stderr)
        return 2
    if not (args.h > 0):
        print(f"ism-cosim study car-robustness: --h must be > 0, got {args.h!r}", file=sys.stderr)
        return 2
    out = Path(args.out)
    written = [out / n for n in ("results.csv", "car_robustness.png", "report.md")]
    if any(f.exists() for f in written) and not args.force:
        print(f"ism-cosim study car-robustness: {out} holds the results of an earlier run; "
              "--force overwrites them", file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)
    rows = run_study(args.case, args.fmu_dir, h=args.h, progress=lambda line: print(line, flush=True))
    pd.DataFrame(rows).to_csv(written[0], index=False)
    plot_study(rows, written[1])
    written[2].write_text(report_text(rows) + "\n", encoding="utf-8")
    print(report_text(rows))
    print(f"wrote {', '.join(map(str, written))}")
    return 0
