"""``ism-cosim benchmark``: the iSM against pure pursuit, Stanley, rear-wheel feedback and LQR,
each tuned with the same budget, on a held-out set (cosim.studies.benchmark, docs/rivals.md)."""

from __future__ import annotations

from pathlib import Path

from ..engine.locate import resolve_fmu
from .options import add_fmu_dir_option, command_line, floats, positive_int, words
from .outputs import add_force_option, claim_study

__all__ = ["register"]


def register(sub) -> None:
    from ..studies.benchmark.spec import (CONTROLLERS, HELD_OUT_DISTURBANCES, HELD_OUT_H, PLANTS,
                                          T_MAX, TAU_LAG)

    p = sub.add_parser(
        "benchmark", help="the iSM against the controllers users pick instead, tuned alike",
        description="Tune every controller with the same budget (Optuna TPE, the same number of "
                    "trials on the same training runs), run the tuned controllers on a held-out "
                    "set (the paper's path, random paths, a closed circuit; disturbances, steps, "
                    "actuator lag; each plant), and write results.csv (resumable), summary.csv, "
                    "winners.csv, winners.png and report.md (docs/rivals.md).")
    add_fmu_dir_option(p)
    p.add_argument("--fmi-version", type=int, choices=(2, 3), default=2, help="FMI version of the FMUs")
    p.add_argument("--controller", type=words, default=",".join(CONTROLLERS),
                   help=f"comma-separated controllers from {', '.join(CONTROLLERS)}")
    p.add_argument("--plant", type=words, default="dubins",
                   help=f"comma-separated plants from {', '.join(PLANTS)}; the first is the "
                        "plant of the tuning")
    p.add_argument("--trials", type=positive_int, default=30,
                   help="tuning trials per controller [-], each on the whole training set")
    p.add_argument("--training-paths", type=positive_int, default=3,
                   help="random training paths [-], each under the random and telegraph "
                        "disturbances")
    p.add_argument("--held-out-paths", type=positive_int, default=2,
                   help="random held-out paths [-], besides the paper's path and a circuit")
    p.add_argument("--disturbance", type=words, default=",".join(HELD_OUT_DISTURBANCES),
                   help="comma-separated held-out disturbance profiles")
    p.add_argument("--h", type=floats, default=",".join(f"{h:g}" for h in HELD_OUT_H),
                   help="comma-separated held-out communication steps [s]")
    p.add_argument("--tau-omega", type=floats, default=f"0,{TAU_LAG:g}",
                   help="comma-separated held-out actuator lags [s] (0: none)")
    p.add_argument("--t-end", type=float, default=T_MAX,
                   help="longest run [s], training and held-out (an open path's run ends at "
                        "its end, a circuit's after one lap)")
    p.add_argument("--study-seed", type=int, default=0,
                   help="the benchmark's seed: training and held-out paths, initial errors, "
                        "disturbance seeds, the sampler")
    p.add_argument("--cpu-time", default=None, metavar="CSV",
                   help="CPU time per controller step from benchmarks/bench_rival_step.py, "
                        "for the table's ratio to the iSM (default: none, the table has no CPU column)")
    p.add_argument("--workers", type=positive_int, default=None,
                   help="local worker processes (default: the available cores)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="send the runs to an existing Dask cluster, e.g. tcp://10.0.0.5:8786 "
                        "(default: none, the local pool)")
    p.add_argument("--no-plot", action="store_true", help="skip the figure")
    add_force_option(p, "another benchmark's results in --out, or other files of the benchmark's names")
    p.add_argument("--out", default="results/benchmark",
                   help="output directory; the same command resumes the benchmark it holds")
    p.set_defaults(handler=_cmd_benchmark)


def _cmd_benchmark(args) -> int:
    from ..studies.benchmark.study import OUTPUTS, run_benchmark

    out = Path(args.out)
    if args.cpu_time and not Path(args.cpu_time).is_file():
        raise ValueError(f"--cpu-time {args.cpu_time}: file not found")
    # a benchmark folder holds one benchmark: the same command resumes it, another is refused
    claim_study(args, out, {"study": "benchmark", "controller": args.controller,
                            "plant": args.plant, "trials": args.trials,
                            "training_paths": args.training_paths,
                            "held_out_paths": args.held_out_paths,
                            "disturbance": args.disturbance, "h": args.h,
                            "tau_omega": args.tau_omega, "t_end": args.t_end,
                            "study_seed": args.study_seed, "fmi_version": args.fmi_version},
                OUTPUTS)
    command = command_line(args, ["benchmark"])
    print(f"benchmark: {', '.join(args.controller)} on {', '.join(args.plant)}, {args.trials} "
          f"trials each, into {out}", flush=True)
    result = run_benchmark(
        lambda model: resolve_fmu(model, args.fmi_version, args.fmu_dir),
        controllers=args.controller, plants=args.plant, trials=args.trials,
        training_paths=args.training_paths, held_out_random=args.held_out_paths,
        study_seed=args.study_seed, out=out,
        grid={"disturbances": tuple(args.disturbance), "hs": tuple(args.h),
              "lags": tuple(args.tau_omega)},
        workers=args.workers, scheduler=args.scheduler, cpu_time=args.cpu_time, t_max=args.t_end,
        plots=not args.no_plot, command=command, progress=lambda s: print(s, flush=True))
    print(result.summary[["plant", "controller", "runs", "failed", "rms_y", "max_y"]]
          .to_string(index=False))
    print("wrote " + ", ".join(str(f) for f in result.files))
    return 0
