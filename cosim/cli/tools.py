"""``ism-cosim fmus`` and ``export``: the FMUs, and the closed loop as one SSP archive or one
container FMU, for other tools."""

from __future__ import annotations

import math
import sys

from pathlib import Path

from .options import add_fmu_dir_option, add_scenario_arguments, command_line, scenario_from
from .outputs import add_force_option, claim

__all__ = ["register"]


def register(sub) -> None:
    p = sub.add_parser("fmus", help="copy the FMUs shipped in the package to a folder, for other tools")
    p.add_argument("--out", required=True, help="writes OUT/fmi2/<Model>.fmu and OUT/fmi3/<Model>.fmu")
    add_force_option(p)
    p.set_defaults(handler=_cmd_fmus)

    p = sub.add_parser("export", help="the closed loop as an SSP archive and a container FMU")
    add_fmu_dir_option(p)
    add_scenario_arguments(p)
    p.add_argument("--no-container", action="store_true",
                   help="write only ClosedLoop.ssp (no fmu-manipulation-toolbox needed)")
    p.add_argument("--out", default="results/export",
                   help="output directory for ClosedLoop.ssp and ClosedLoop.fmu (default: %(default)s)")
    add_force_option(p)
    p.set_defaults(handler=_cmd_export)


def _cmd_fmus(args) -> int:
    from ..engine.locate import export_fmus, exported_fmus

    claim(args, [target for _, target in exported_fmus(args.out)])
    for path in export_fmus(args.out):
        print(f"wrote {path}")
    return 0


def _cmd_export(args) -> int:
    from ..importers.export import CONTAINER_FILE, PLANT_FILE, SSP_FILE, export
    from ..importers.export.container import CARRIES_SCENARIO, ContainerBuildError
    from ..experiments.scenario import SCENARIO_FILE, write_scenario

    s = scenario_from(args)
    if s.controller != "ism":
        raise ValueError(f"controller.model: the exported loop is iSM's, not {s.controller!r}")
    y0, th0 = s.one_error("the export's default parameter set")
    for name in ("d1_bar", "d2_bar"):
        plant = getattr(s, f"plant_{name}")
        if plant is not None and plant != getattr(s, name):
            # the container exposes one parameter for the controller's and the plant's bound
            raise ValueError(f"disturbance.{name}: the exported loop shares {name} between the "
                             f"controller and the plant; give the design's {getattr(s, name)!r} "
                             f"(or leave it out), not {plant!r}")
    names = [SSP_FILE, PLANT_FILE, SCENARIO_FILE] + ([] if args.no_container else [CONTAINER_FILE])
    claim(args, [Path(args.out) / n for n in names])
    try:
        written = export(args.out, args.fmu_dir, s.fmi_version, container=not args.no_container,
                         h=s.h, y_tilde0=y0, theta_tilde0=math.radians(th0), phi=s.phi,
                         disturbance=s.disturbance, seed=s.seed, path_name=s.path,
                         t_end=s.t_end, design=s.design, plant_overrides=s.plant_overrides())
    except ContainerBuildError as e:
        print(f"ism-cosim: {e}", file=sys.stderr)
        return 2
    written["scenario"] = write_scenario(s, args.out, command_line(args, ["export"]), [(y0, th0)])
    for path in written.values():
        print(f"wrote {path}")
    if "container" in written and s.fmi_version not in CARRIES_SCENARIO:
        print(f"note: the FMI {s.fmi_version}.0 {written['container'].name} keeps the FMUs' default "
              "parameters (fmu-manipulation-toolbox would re-apply start values over an importer's); "
              f"set the scenario's on it, or use {written['ssp'].name}, which carries them")
    return 0
