"""``ism-cosim scenario init`` and ``scenario check``: the commented template of a scenario file
(cosim.experiments.scenario), and every inadmissible value of one, at once.

    ism-cosim scenario init --out FILE.toml
        The paper's Sec. 4 values, each key with its meaning and equation.
    ism-cosim scenario check FILE.toml [design and plant options] [--fmu-dir DIR]
        Theorems 1-2 with the corrected q range, eq. (10) on the path, the FMUs' ranges; each
        message led by its key (``design.q: ...``); exit status 1 if anything is inadmissible.
"""

from __future__ import annotations

import sys

from .options import add_fmu_dir_option, add_scenario_arguments, scenario_from
from .outputs import add_force_option, claim

__all__ = ["register"]


def register(sub) -> None:
    scenario = sub.add_parser("scenario", help="write a scenario file, or check one")
    ssub = scenario.add_subparsers(dest="scenario_command", required=True)

    p = ssub.add_parser("init", help="write the commented template (the paper's values)")
    p.add_argument("--out", required=True, help="the TOML file to write")
    add_force_option(p, "the file")
    p.set_defaults(handler=_cmd_init)

    p = ssub.add_parser("check", help="report every inadmissible value of a scenario file")
    p.add_argument("file", metavar="FILE.toml", help="the scenario file")
    add_fmu_dir_option(p)
    add_scenario_arguments(p, controller=True)
    p.set_defaults(handler=_cmd_check)


def _cmd_init(args) -> int:
    from ..experiments.scenario import template_toml

    (out,) = claim(args, [args.out])
    out.write_text(template_toml(), encoding="utf-8")
    print(f"wrote {out}")
    return 0


def _cmd_check(args) -> int:
    from ..experiments.scenario import ScenarioError, check_scenario

    args.scenario = args.file
    try:
        s = scenario_from(args, check=False)
    except ScenarioError as e:  # unknown keys, wrong types: the values cannot be judged yet
        print(e, file=sys.stderr)
        return 1
    problems = check_scenario(s, args.fmu_dir)
    if problems:
        print(f"{args.file}: {len(problems)} inadmissible value(s):", file=sys.stderr)
        for problem in problems:
            print(f"  {problem}", file=sys.stderr)
        return 1
    path = s.reference_path
    print(f"{args.file}: admissible. R = {s.R:g} m, v = {s.v:g} m/s, p = {s.p:g}, q = {s.q:g}, "
          f"(y/R)_d = {s.y_R_d:g}, phi = {s.phi:g}; path {len(path.segments)} segments, "
          f"length {path.length:.6g} m, min |R_hat| = {path.min_radius:g} m; controller "
          f"{s.controller}, FMI {s.fmi_version}, h = {s.h:g} s")
    return 0
