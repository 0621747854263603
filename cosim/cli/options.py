"""The options and argument types every ``ism-cosim`` subcommand shares, defined once."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

__all__ = ["positive_float", "positive_int", "floats", "words", "ints", "path_radius",
           "disturbance_kinds", "orderings", "add_fmu_options", "add_initial_error_options",
           "add_scenario_options", "add_cosim_options",
           "add_design_options", "design_from", "read_path_argument", "add_path_argument"]


def positive_float(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(x) and x > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return x


def positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {n}")
    return n


def floats(text: str) -> list[float]:
    try:
        values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a comma-separated list of numbers: {text!r}") from None
    if not values:
        raise argparse.ArgumentTypeError("empty list")
    return values


def words(text: str) -> list[str]:
    return [w.strip() for w in text.split(",") if w.strip()]


def ints(text: str) -> list[int]:
    try:
        return [int(x) for x in words(text)]
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a comma-separated list of integers: {text!r}") from None


def path_radius(text: str) -> float | None:
    """A positive radius, or 'none' to leave out the eq. (10) check."""
    if text.strip().lower() == "none":
        return None
    return positive_float(text)


def disturbance_kinds() -> tuple[str, ...]:
    from plant_models.disturbances import KINDS

    return tuple(KINDS)


def orderings() -> tuple[str, ...]:
    from ..master import ORDERINGS

    return ORDERINGS


def add_fmu_options(p: argparse.ArgumentParser) -> None:
    """Where the FMUs come from (cosim.locate): --fmu-dir, else those shipped in the package."""
    p.add_argument("--fmu-dir", default=None,
                   help="root of the FMUs, <dir>/fmi<version>/<Model>.fmu (default: the FMUs "
                        "shipped in the package)")
    p.add_argument("--fmi-version", type=int, choices=(2, 3), default=2,
                   help="FMI version of the FMUs (default: %(default)s)")


def add_initial_error_options(p: argparse.ArgumentParser) -> None:
    """The initial Frenet error at s = 0 of the path."""
    p.add_argument("--y-tilde0", type=float, default=-0.5, help="initial lateral error [m]")
    p.add_argument("--theta-tilde0-deg", type=float, default=30.0, help="initial heading error [deg]")


def add_scenario_options(p: argparse.ArgumentParser) -> None:
    """The communication step, boundary layer and disturbance of a closed loop."""
    p.add_argument("--h", type=positive_float, default=1e-3,
                   help="communication step = controller sampling period [s] (default: %(default)s)")
    p.add_argument("--phi", type=float, default=0.0,
                   help="boundary-layer width of eq. (15)-(16); 0 = sign law (8) (default: %(default)s)")
    p.add_argument("--disturbance", choices=disturbance_kinds(), default="random",
                   help="disturbance profile of the plant (default: %(default)s)")
    p.add_argument("--seed", type=int, default=0, help="disturbance seed (default: %(default)s)")


def add_cosim_options(p: argparse.ArgumentParser, default_out: str | None) -> None:
    """The FMUs and the scenario of one co-simulated closed loop."""
    add_fmu_options(p)
    add_scenario_options(p)
    p.add_argument("--ordering", choices=orderings(), default="gauss-seidel",
                   help="master ordering: gauss-seidel (no delay) or jacobi (one step of delay)")
    p.add_argument("--out", default=default_out, help="output " + (
        "directory (default: %(default)s)" if default_out else "CSV file of the recorded signals"))


def add_design_options(p: argparse.ArgumentParser) -> None:
    """The iSM design (default: the paper's Sec. 4 values)."""
    from ism_controller.design import DesignParameters

    d = DesignParameters()
    p.add_argument("--R", type=float, default=d.R, help="minimum turning radius R [m]")
    p.add_argument("--v", type=float, default=d.v, help="speed v [m/s]")
    p.add_argument("--d1-bar", type=float, default=d.d1_bar, help="bound of d1 (speed)")
    p.add_argument("--d2-bar", type=float, default=d.d2_bar, help="bound of d2 (turn rate)")
    p.add_argument("--p", type=float, default=d.p, help="shape of S, eq. (13)")
    p.add_argument("--q", type=float, default=d.q, help="sliding-manifold slope, eq. (18)")
    p.add_argument("--y-R-d", dest="y_R_d", type=float, default=d.y_R_d,
                   help="(y/R)_d, intercept of S, eq. (10)")
    p.add_argument("--allow-q-below-p", action="store_true",
                   help="admit q < p, the paper's conditions eq. (13) and (18) alone; S is then not "
                        "invariant (the corrected Theorem 1 needs q >= p)")


def design_from(args):
    """The DesignParameters of add_design_options."""
    from ism_controller.design import DesignParameters

    return DesignParameters(R=args.R, v=args.v, d1_bar=args.d1_bar, d2_bar=args.d2_bar,
                            p=args.p, q=args.q, y_R_d=args.y_R_d,
                            allow_q_below_p=args.allow_q_below_p)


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
