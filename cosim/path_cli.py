"""``ism-cosim path ...`` (registered by cosim.cli) and the ``--path`` option of the commands
that co-simulate.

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
import math
from pathlib import Path

__all__ = ["read_path_argument", "add_path_parser", "command"]


def read_path_argument(text: str) -> str:
    """The ``--path`` value as the FMUs' string parameter: a built-in name, an inline document,
    or the contents of a JSON file; the document is checked here (with the default design's
    R_low for ``"radius": "R_low"``), so a bad one stops the command before any run."""
    from ism_controller.design import DesignParameters, R_low
    from ism_controller.paths import BUILTIN_DOCUMENTS, PathError, parse_path

    value = text.strip()
    source = ""
    if value not in BUILTIN_DOCUMENTS and not value.startswith("{"):
        f = Path(value)
        if not f.is_file():
            if f.suffix or "/" in value:
                raise argparse.ArgumentTypeError(f"path file not found: {value}")
            raise argparse.ArgumentTypeError(
                f"unknown path {value!r}: give a built-in path ({', '.join(BUILTIN_DOCUMENTS)}) "
                "or a JSON path document file")
        try:
            value = f.read_text(encoding="utf-8").strip()
        except (OSError, UnicodeDecodeError) as e:
            raise argparse.ArgumentTypeError(f"cannot read {f}: {e}") from None
        source = f"{f}: "
    d = DesignParameters()
    try:
        parse_path(value, R_low=R_low(d.R, d.p, d.y_R_d))
    except PathError as e:
        raise argparse.ArgumentTypeError(f"{source}{e}") from None
    return value


def add_path_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("--path", type=read_path_argument, default="paper", metavar="NAME|FILE.json",
                   help="reference path: paper, straight, circle or a JSON path document "
                        "(README, 'Your own path') (default: %(default)s)")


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


def _radius(text: str):
    if text.strip() == "R_low":
        return "R_low"
    try:
        r = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number or R_low, got {text!r}") from None
    if not (math.isfinite(r) and r > 0):
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return r


def add_path_parser(sub) -> None:
    """Add ``path plan`` and ``path show`` to the ``ism-cosim`` subparsers."""
    from .cli import add_design_options

    path = sub.add_parser("path", help="plan a Dubins path, or draw a path with its tube and eq. (10)")
    psub = path.add_subparsers(dest="path_command", required=True, metavar="{plan,show}")

    p = psub.add_parser("plan", help="shortest Dubins path through poses, written as a document",
                        description="Join consecutive poses by the shortest Dubins path of turning "
                                    "radius --radius and write it as a segments-form document.")
    p.add_argument("--poses", type=_poses, required=True, metavar='"x,y,deg;x,y,deg;..."',
                   help="poses: position [m] and heading [deg, from the x axis]")
    p.add_argument("--radius", type=_radius, required=True, metavar="R|R_low",
                   help="turning radius [m], or R_low: the smallest the design admits (eq. 10)")
    p.add_argument("--closed", action="store_true", help="plan back to the first pose (a circuit)")
    p.add_argument("--out", required=True, help="output JSON file")
    add_design_options(p)

    p = psub.add_parser("show", help="draw a path, its tube of S and where eq. (10) fails")
    p.add_argument("file", type=read_path_argument, metavar="FILE.json|NAME",
                   help="path document file or built-in name")
    p.add_argument("--out", required=True, help="output PNG file")
    p.add_argument("--dpi", type=int, default=120, help="resolution (default: %(default)s)")
    add_design_options(p)


def _design(args):
    from ism_controller.design import DesignParameters

    return DesignParameters(R=args.R, v=args.v, d1_bar=args.d1_bar, d2_bar=args.d2_bar,
                            p=args.p, q=args.q, y_R_d=args.y_R_d)


def _cmd_plan(args) -> int:
    from ism_controller.design import R_low, path_radius_violation
    from ism_controller.paths import DEG, parse_path, path_document, plan_poses

    d = _design(args)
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
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(path_document(path) + "\n", encoding="utf-8")
    print(f"wrote {out}")
    return 0


def _cmd_show(args) -> int:
    from ism_controller.design import R_low, path_radius_violation
    from ism_controller.paths import parse_path

    from .plotting import plot_path

    d = _design(args)
    path = parse_path(args.file, R_low=R_low(d.R, d.p, d.y_R_d))
    fig = plot_path(path, args.out, design=d, dpi=args.dpi)
    problem = path_radius_violation(path, d)
    print(f"{len(path.segments)} segments, length {path.length:.6g} m"
          + (", closed" if path.closed else "") + f", min |R_hat| = {path.min_radius:g} m; "
          + (problem if problem else "eq. (10) holds"))
    print(f"wrote {fig}")
    return 0


def command(args) -> int:
    return {"plan": _cmd_plan, "show": _cmd_show}[args.path_command](args)
