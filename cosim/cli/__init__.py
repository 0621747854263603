"""``ism-cosim``: the command line, the one place that parses arguments.

Subcommands::

    ism-cosim design [--R 0.8 --v 0.8 --d1-bar 0.1 --d2-bar 0.1 --p 0.182 --q 0.59 ...]
        Theorems 1-2 check (eqs. (10), (13), (18), (19)); exit status 1 if inadmissible.
    ism-cosim design --h H --tau-omega T --delay-omega D [--ordering O --no-measure --json]
        The limit cycle the vehicle's lag, delay and step give the sign law, the boundary layer
        phi that removes it (docs/chattering.md) with its bound, measured on the FMUs.
    ism-cosim run [--scenario FILE.toml] [--y-tilde0 -0.5 --theta-tilde0-deg 30 --h 1e-3 ...]
        One co-simulated closed loop; prints the metrics of docs/design.md, "Metrics" and a
        chattering verdict (cosim.experiments.chattering); writes run.csv, run.png (the four-panel figure)
        and scenario.toml to --out (default results/run).
    ism-cosim run --from-results DIR/results.csv --run-id ID
        Replays one row of a Monte-Carlo study and compares its outcomes with the table.
    ism-cosim paper [--fmi-version 2 --h 1e-3 --disturbance random ...] [--out results/paper]
        The four initial errors of the paper's Fig. 1; writes fig1.png, summary.csv, summary.md.
    ism-cosim path plan --poses "x,y,deg;..." --radius R|R_low --out FILE.json
    ism-cosim path show FILE.json --out FILE.png
        Plan a Dubins path through poses; draw a path with the tube of S and eq. (10).

    ism-cosim compare [--controller ism,balluchi,fosm,sosm,lqdg ...] [--out results/compare]
        iSM and the baselines from the paper's four initial errors; writes comparison.png,
        comparison.csv, comparison_summary.csv, comparison.md.
    ism-cosim study step-size [--h-min 5e-4 --h-max 0.2 --phi 0,1e-4,1e-3,1e-2 ...] [--scheduler ADDR]
        Step-size / boundary-layer sweep (resumable; local pool or Dask); results.csv, plots, report.md.
    ism-cosim study cosim-error [--h ... --phi 0.01]
        Co-simulation error against a monolithic continuous-time reference and its order in h.
    ism-cosim study monte-carlo [--n 1000 --study-seed 0 ...] [--workers K | --scheduler ADDR]
        Monte-Carlo verification of Theorems 1-2 and the boundary-layer bound (resumable).
    ism-cosim scenario init --out FILE.toml
    ism-cosim scenario check FILE.toml
        The commented template of a scenario file (the paper's values); every inadmissible
        value of one, each named by its key (cosim.experiments.scenario).
    ism-cosim fmus --out DIR
        Copy the FMUs shipped in the package to DIR/fmi2/<Model>.fmu and DIR/fmi3/<Model>.fmu.
    ism-cosim export [--out results/export --fmi-version 2 --h 1e-3 --disturbance random ...]
        The closed loop for other tools: ClosedLoop.ssp (SSP 1.0) and ClosedLoop.fmu (container).

``run``, ``paper``, ``compare``, ``study step-size``, ``study cosim-error``, ``export``,
``design`` and ``path plan|show`` take ``--scenario FILE.toml`` (cosim.experiments.scenario) and the design
and plant options that override it (options.add_scenario_arguments), among them
``--path NAME|FILE.json``: a built-in path or a JSON path document (passed inline to the
controller FMU). Every output folder gets the scenario that ran, scenario.toml. Options are
taken only as spelled (no prefix matching).

One module per group of subcommands (closed_loop, studies, paths, tools), the shared options in
options.py; library modules never import this package.
The FMUs are those shipped in the package unless ``--fmu-dir DIR`` is given (cosim.engine.locate).
Every command that writes checks its output places before any work and replaces nothing
without ``--force`` (outputs.py). Option names follow one convention (the manual, "Command-line
conventions"). Exit status: 0 ok, 1 inadmissible design or an FMU error, 2 FMUs not found, bad
usage or an output place that cannot or may not be written, 130 interrupted (Ctrl-C; a study
keeps its finished runs and the same command resumes it).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from . import benchmark, closed_loop, paths, scenario, studies, tools
from .options import ExactParser

__all__ = ["main", "build_parser"]


def build_parser() -> argparse.ArgumentParser:
    parser = ExactParser(
        prog="ism-cosim",
        description="Robust Dubins path tracking (iSM controller) as FMI co-simulation.",
    )
    sub = parser.add_subparsers(dest="command", required=True)  # usage lists every command
    for module in (closed_loop, studies, benchmark, paths, scenario, tools):
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ism-cosim`` (returns the exit status)."""
    from ..engine.fmus import FmuError
    from ..engine.locate import FmuNotFoundError
    from ..experiments.scenario import ScenarioError
    from ..studies.executor import StudyInterrupted
    from .outputs import OutputError

    import matplotlib

    matplotlib.use("Agg")  # the command line only writes figure files; it never needs a display
    args = build_parser().parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)  # for reports: how to rerun
    try:
        return args.handler(args)
    except StudyInterrupted as e:
        print(f"interrupted: {e}", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the output piped into a reader that stopped early (| head)
        # Python would report the failed flush of stdout at exit: point it at devnull instead
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except OutputError as e:
        print(f"ism-cosim: {e}", file=sys.stderr)
        return 2
    except FmuNotFoundError as e:
        print(f"ism-cosim: {e}", file=sys.stderr)
        return 2
    except FmuError as e:
        print(f"ism-cosim: FMU error: {e}", file=sys.stderr)
        return 1
    except ScenarioError as e:  # inadmissible values as the design check's exit status; a
        print(f"ism-cosim: {e}", file=sys.stderr)  # malformed file as bad usage
        return 1 if e.inadmissible else 2
    except ValueError as e:  # bad option values that only the master or the FMUs can judge
        print(f"ism-cosim: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
