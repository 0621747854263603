"""The options and argument types every ``ism-cosim`` subcommand shares, defined once."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

__all__ = ["ExactParser", "positive_float", "positive_int", "floats", "words", "ints",
           "path_radius", "disturbance_kinds", "orderings", "add_fmu_options", "add_fmu_dir_option",
           "add_scenario_arguments", "scenario_from", "scenario_given",
           "path_text", "command_line"]


class ExactParser(argparse.ArgumentParser):
    """A parser that takes options only as spelled: argparse's prefix matching would read
    ``--h`` as ``--help`` where no ``--h`` is defined, and refuse ``--p`` as ambiguous where
    ``--p`` and ``--path`` are; subparsers inherit the class (add_subparsers)."""

    def __init__(self, *args, **kwargs):
        kwargs["allow_abbrev"] = False
        super().__init__(*args, **kwargs)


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
    from ..engine.master import ORDERINGS

    return ORDERINGS


def add_fmu_options(p: argparse.ArgumentParser) -> None:
    """Where the FMUs come from (cosim.engine.locate): --fmu-dir, else those shipped in the package."""
    add_fmu_dir_option(p)
    p.add_argument("--fmi-version", type=int, choices=(2, 3), default=2,
                   help="FMI version of the FMUs (default: %(default)s)")


def add_fmu_dir_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--fmu-dir", default=None,
                   help="root of the FMUs, <dir>/fmi<version>/<Model>.fmu (default: the FMUs "
                        "shipped in the package)")


def path_text(text: str) -> str:
    """The ``--path`` value as the FMUs' string parameter: a built-in name, an inline document,
    or the contents of a JSON file (parsed later, once, with the command's design)."""
    from ism_controller.paths import BUILTIN_DOCUMENTS

    value = text.strip()
    if value in BUILTIN_DOCUMENTS or value.startswith("{"):
        return value
    f = Path(value)
    if not f.is_file():
        if f.suffix or "/" in value:
            raise argparse.ArgumentTypeError(f"path file not found: {value}")
        raise argparse.ArgumentTypeError(
            f"unknown path {value!r}: give a built-in path ({', '.join(BUILTIN_DOCUMENTS)}) "
            "or a JSON path document file")
    try:
        return f.read_text(encoding="utf-8").strip()
    except (OSError, UnicodeDecodeError) as e:
        raise argparse.ArgumentTypeError(f"cannot read {f}: {e}") from None


#: option dest -> Scenario field, for the options of add_scenario_arguments
_OVERRIDES = ("R", "v", "tau_omega", "delay_omega", "d1_bar", "d2_bar", "p", "q", "y_R_d", "phi", "allow_q_below_p",
              "disturbance", "plant_d1_bar", "plant_d2_bar", "d1_freq", "d2_freq", "seed", "path",
              "h", "ordering", "fmi_version", "t_end", "controller")


def add_scenario_arguments(p: argparse.ArgumentParser, *, phi: bool = True, plant: bool = True,
                           initial: bool = True, cosim: bool = True, controller: bool = False,
                           path: bool = True, fmi: bool = True, omit: tuple[str, ...] = ()) -> None:
    """``--scenario FILE.toml`` (cosim.experiments.scenario) and the options that override it, each left
    None unless given, so that the file, then cosim.experiments.scenario.Scenario, gives the rest.  The
    options whose dest is in ``omit`` are left out (the command gives the name another meaning)."""
    g = _OmittingGroup(p.add_argument_group(
        "scenario", "a scenario file and the values that override it (defaults: the paper's "
                    "Sec. 4; the manual, 'Your vehicle and your path')"), omit)
    g.add_argument("--scenario", default=None, metavar="FILE.toml",
                   help="the whole run as one TOML document (ism-cosim scenario init)")
    g.add_argument("--R", type=float, help="vehicle: minimum turning radius R [m] (eq. 2)")
    g.add_argument("--v", type=float, help="vehicle: speed v [m/s]")
    g.add_argument("--tau-omega", dest="tau_omega", type=float,
                   help="vehicle: first-order lag of the applied turn rate [s] (0: none; "
                        "docs/chattering.md)")
    g.add_argument("--delay-omega", dest="delay_omega", type=float,
                   help="vehicle: transport delay of the turn-rate command [s] (0: none; "
                        "co-simulation only)")
    g.add_argument("--d1-bar", type=float, help="design: bound of d1 (speed) of Theorems 1-2")
    g.add_argument("--d2-bar", type=float, help="design: bound of d2 (turn rate) of Theorems 1-2")
    g.add_argument("--p", type=float, help="design: shape of S, eq. (13)")
    g.add_argument("--q", type=float, help="design: sliding-manifold slope, eq. (18)")
    g.add_argument("--y-R-d", dest="y_R_d", type=float, help="design: (y/R)_d, intercept of S, eq. (10)")
    if phi:
        g.add_argument("--phi", type=float,
                       help="design: boundary-layer width of eq. (15)-(16); 0 = sign law (8)")
    g.add_argument("--allow-q-below-p", action="store_const", const=True, default=None,
                   help="design: admit q < p, the paper's conditions eq. (13) and (18) alone; S "
                        "is then not invariant (the corrected Theorem 1 needs q >= p)")
    if plant:
        g.add_argument("--disturbance", choices=disturbance_kinds(), help="disturbance profile")
        g.add_argument("--plant-d1-bar", type=float,
                       help="the plant's bound of d1 (default: the design's --d1-bar)")
        g.add_argument("--plant-d2-bar", type=float,
                       help="the plant's bound of d2 (default: the design's --d2-bar)")
        g.add_argument("--d1-freq", type=positive_float, help="frequency of d1 [Hz]")
        g.add_argument("--d2-freq", type=positive_float, help="frequency of d2 [Hz]")
        g.add_argument("--seed", type=int, help="disturbance seed")
    if path:
        g.add_argument("--path", type=path_text, metavar="NAME|FILE.json",
                       help="reference path: paper, straight, circle or a JSON path document")
    if initial:
        g.add_argument("--y-tilde0", type=float, help="initial lateral error [m]")
        g.add_argument("--theta-tilde0-deg", type=float, help="initial heading error [deg]")
    if cosim:
        g.add_argument("--h", type=positive_float,
                       help="communication step = controller sampling period [s]")
        g.add_argument("--ordering", choices=orderings(),
                       help="master ordering: gauss-seidel (no delay) or jacobi (one step of delay)")
        g.add_argument("--t-end", type=positive_float, help="stop time [s] (default: 3 L/v)")
    if fmi:
        g.add_argument("--fmi-version", type=int, choices=(2, 3), help="FMI version of the FMUs")
    if controller:
        from ..experiments.compare import CONTROLLERS

        g.add_argument("--controller", choices=tuple(CONTROLLERS), help="the controller FMU")


class _OmittingGroup:
    """An argument group that drops the options named in ``omit`` (by dest)."""

    def __init__(self, group, omit: tuple[str, ...]):
        self._group, self._omit = group, set(omit)

    def add_argument(self, *names, **kwargs):
        dest = kwargs.get("dest") or names[0].lstrip("-").replace("-", "_")
        if dest not in self._omit:
            self._group.add_argument(*names, **kwargs)


def scenario_given(args, skip: tuple[str, ...] = ()) -> bool:
    """Whether the command line gives a scenario file or an option that overrides a value of
    the run (the FMI version and the controller choose FMUs, not values; ``skip``: options the
    command uses otherwise, as in :func:`scenario_from`)."""
    values = [n for n in (*_OVERRIDES, "y_tilde0", "theta_tilde0_deg")
              if n not in ("fmi_version", "controller", *skip)]
    return bool(getattr(args, "scenario", None)) or any(
        getattr(args, name, None) is not None for name in values)


def scenario_from(args, check: bool = True, skip: tuple[str, ...] = (), default=None):
    """The cosim.experiments.scenario.Scenario of a command: ``--scenario`` (else ``default``, else the
    defaults), then every option given (but those in ``skip``, which the command uses
    otherwise); checked once (cosim.experiments.scenario.check_scenario) unless ``check`` is false."""
    from dataclasses import replace

    from ..experiments.scenario import Scenario, checked, read_scenario

    start = (read_scenario(args.scenario) if getattr(args, "scenario", None)
             else default if default is not None else Scenario())
    given = {name: getattr(args, name) for name in _OVERRIDES
             if name not in skip and getattr(args, name, None) is not None}
    y0, th0 = getattr(args, "y_tilde0", None), getattr(args, "theta_tilde0_deg", None)
    if y0 is not None or th0 is not None:
        base = start.errors()[0]
        given["initial_errors"] = ((base[0] if y0 is None else y0, base[1] if th0 is None else th0),)
    s = replace(start, **given)
    source = f"scenario {args.scenario}" if getattr(args, "scenario", None) else "scenario"
    return checked(s, getattr(args, "fmu_dir", None), source) if check else s


def command_line(args, words: list[str]) -> str:
    """How to rerun the command (for reports and scenario.toml): its arguments as given."""
    import shlex

    return "ism-cosim " + shlex.join(getattr(args, "argv", None) or words)
