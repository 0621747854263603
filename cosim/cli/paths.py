"""``ism-cosim path plan`` and ``path show``: Dubins paths through poses, and a path drawn with
its tube of S and eq. (10).

    ism-cosim path plan --poses "x,y,deg;x,y,deg;..." --radius R|R_low [design options] --out FILE.json
        Shortest Dubins legs between the poses (docs/design.md, "Paths: Dubins"); prints each
        leg's word and piece lengths and writes the path as a segments-form document.
    ism-cosim path show FILE.json|NAME --out FILE.png [design options]
        The path, its segments, the tube |y_tilde| <= (y/R)_d R of S, and in red the arcs where
        eq. (10) fails for the design.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .options import add_scenario_arguments, path_text, positive_float, scenario_from
from .outputs import add_force_option, claim

__all__ = ["register"]

#: from this many segments on, path show says what it is drawing (a few seconds per 10,000)
_MANY_SEGMENTS = 10_000


def register(sub) -> None:
    path = sub.add_parser("path", help="plan a Dubins path, or draw a path with its tube and eq. (10)")
    psub = path.add_subparsers(dest="path_command", required=True)

    p = psub.add_parser("plan", help="shortest Dubins path through poses, written as a document",
                        description="Join consecutive poses by the shortest Dubins path of turning "
                                    "radius --radius and write it as a segments-form document.")
    p.add_argument("--poses", type=_poses, required=True, metavar='"x,y,deg;x,y,deg;..."',
                   help="poses: position [m] and heading [deg, from the x axis]")
    p.add_argument("--radius", type=_radius, required=True, metavar="R|R_low",
                   help="turning radius [m], or R_low: the smallest the design admits (eq. 10)")
    p.add_argument("--closed", action="store_true", help="plan back to the first pose (a circuit)")
    p.add_argument("--out", required=True, help="output JSON file")
    add_force_option(p)
    add_scenario_arguments(p, plant=False, initial=False, cosim=False, path=False, fmi=False)
    p.set_defaults(handler=_cmd_plan)

    p = psub.add_parser("show", help="draw a path, its tube of S and where eq. (10) fails")
    p.add_argument("file", type=path_text, nargs="?", default=None, metavar="FILE.json|NAME",
                   help="path document file or built-in name (default: the scenario's path)")
    p.add_argument("--out", required=True, help="output PNG file")
    p.add_argument("--dpi", type=int, default=120, help="resolution (default: %(default)s)")
    add_force_option(p)
    add_scenario_arguments(p, plant=False, initial=False, cosim=False, path=False, fmi=False)
    p.set_defaults(handler=_cmd_show)


def _poses(text: str) -> list:
    poses = []
    for i, item in enumerate(t for t in text.split(";") if t.strip()):
        try:
            x, y, h = (float(v) for v in item.split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"pose {i + 1} {item.strip()!r} is not 'x,y,heading_deg'") from None
        poses.append([x, y, h])
    if len(poses) < 2:
        raise argparse.ArgumentTypeError("give at least two poses 'x,y,deg;x,y,deg'")
    return poses


def _radius(text: str) -> float | str:
    """A turning radius > 0, or R_low: the smallest the design admits (eq. 10)."""
    return "R_low" if text.strip() == "R_low" else positive_float(text)


def _cmd_plan(args) -> int:
    from ism_controller.design import R_low, path_radius_violation, path_tube_violation
    from ism_controller.paths import DEG, parse_path, path_document, plan_poses

    claim(args, [args.out])
    d = scenario_from(args, check=False).design  # the path below is checked against it
    r_low = R_low(d.R, d.p, d.y_R_d)
    doc = {"poses": args.poses, "radius": args.radius}
    if args.closed:
        doc["closed"] = True
    path = parse_path(json.dumps(doc), R_low=r_low)
    r = r_low if args.radius == "R_low" else args.radius
    poses = [(x, y, h * DEG) for x, y, h in args.poses]
    _, legs = plan_poses(poses, r, args.closed)
    print(f"Dubins path through {len(args.poses)} poses, turning radius {r:g} m"
          + (" (R_low of the design)" if args.radius == "R_low" else "")
          + (", closed" if args.closed else ""))
    n = len(args.poses)
    for k, leg in enumerate(legs, start=1):
        pieces = ", ".join(f"{c} {r * p:.4g} m" for c, p in zip(leg.word.word, leg.word.pieces))
        print(f"  leg {k}: poses[{leg.start}] -> poses[{leg.goal % n}]: {leg.word.word}, "
              f"{leg.word.length:.6g} m ({pieces})")
    print(f"  {len(path.segments)} segments, length {path.length:.6g} m, "
          f"min |R_hat| = {path.min_radius:g} m")
    problem = path_radius_violation(path, d)
    print(f"  {problem}" if problem else f"  eq. (10): min |R_hat| >= R_low = {r_low:.4g} m: ok")
    tube = path_tube_violation(path, d)
    print(f"  {tube}" if tube else "  the tube of S does not overlap itself: ok")
    out = Path(args.out)
    out.write_text(path_document(path) + "\n", encoding="utf-8")
    print(f"wrote {out}")
    return 0


def _cmd_show(args) -> int:
    from dataclasses import replace

    from ism_controller.design import path_radius_violation, path_tube_violation

    from ..experiments.plotting import plot_path
    from ..experiments.scenario import checked, scenario_path

    claim(args, [args.out])
    scenario = scenario_from(args, check=False)  # the figure shows where eq. (10) fails
    if args.file is not None:
        scenario = replace(scenario, path=args.file)
    d = scenario.design
    # parsed as every command parses it, so that a malformed document is refused in one set of words
    path = scenario_path(scenario.path, d, f"scenario {args.scenario}" if args.scenario else "scenario")
    if path is None:  # a design without R_low: its check names the violated conditions
        checked(scenario, None, "scenario")
    if len(path.segments) >= _MANY_SEGMENTS:
        print(f"path show: drawing {len(path.segments)} segments ...", file=sys.stderr, flush=True)
    fig = plot_path(path, args.out, design=d, dpi=args.dpi)
    problem = path_radius_violation(path, d) or path_tube_violation(path, d)
    print(f"{len(path.segments)} segments, length {path.length:.6g} m"
          + (", closed" if path.closed else "") + f", min |R_hat| = {path.min_radius:g} m; "
          + (problem if problem else "eq. (10) holds, the tube of S does not overlap itself"))
    print(f"wrote {fig}")
    return 0
