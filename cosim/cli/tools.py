"""``ism-cosim fmus`` and ``export``: the FMUs, and the closed loop as one SSP archive or one
container FMU, for other tools."""

from __future__ import annotations

import math
import sys

from .options import (add_fmu_options, add_initial_error_options, add_path_argument,
                      add_scenario_options, positive_float)

__all__ = ["register"]


def register(sub) -> None:
    p = sub.add_parser("fmus", help="copy the FMUs shipped in the package to a folder, for other tools")
    p.add_argument("--out", required=True, help="writes OUT/fmi2/<Model>.fmu and OUT/fmi3/<Model>.fmu")
    p.set_defaults(handler=_cmd_fmus)

    p = sub.add_parser("export", help="the closed loop as an SSP archive and a container FMU")
    add_fmu_options(p)
    add_scenario_options(p)
    add_initial_error_options(p)
    p.add_argument("--t-end", type=positive_float, default=None,
                   help="stop time of the default experiment [s] (default: 3x the path travel time)")
    add_path_argument(p)
    p.add_argument("--no-container", action="store_true",
                   help="write only ClosedLoop.ssp (no fmu-manipulation-toolbox needed)")
    p.add_argument("--out", default="results/export",
                   help="output directory for ClosedLoop.ssp and ClosedLoop.fmu (default: %(default)s)")
    p.set_defaults(handler=_cmd_export)


def _cmd_fmus(args) -> int:
    from ..locate import export_fmus

    for path in export_fmus(args.out):
        print(f"wrote {path}")
    return 0


def _cmd_export(args) -> int:
    from ..export import export
    from ..export.container import ContainerBuildError

    try:
        written = export(args.out, args.fmu_dir, args.fmi_version, container=not args.no_container,
                         h=args.h, y_tilde0=args.y_tilde0,
                         theta_tilde0=math.radians(args.theta_tilde0_deg), phi=args.phi,
                         disturbance=args.disturbance, seed=args.seed, path_name=args.path,
                         t_end=args.t_end)
    except ContainerBuildError as e:
        print(f"ism-cosim: {e}", file=sys.stderr)
        return 2
    for path in written.values():
        print(f"wrote {path}")
    return 0
