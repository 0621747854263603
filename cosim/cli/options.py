"""The options and argument types every ``ism-cosim`` subcommand shares, defined once."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

__all__ = ["ExactParser", "positive_float", "positive_int", "floats", "words", "ints",
           "path_radius", "disturbance_kinds", "orderings", "add_fmu_options", "add_fmu_dir_option",
           "add_scenario_arguments", "scenario_from", "scenario_given",
           "path_text", "command_line", "warn_initial_errors", "HelpFormatter", "FileText", "RENAMED"]


class HelpFormatter(argparse.HelpFormatter):
    """argparse's help with every default shown: an option whose help does not say its default
    gets ``(default: VALUE)``; one whose default is None (a value left to the scenario or the
    command) says in words what it defaults to (tests/cosim/test_cli_convention.py checks)."""

    def _get_help_string(self, action):
        text = action.help or ""
        if ("default" in text or any(action.default is x for x in (None, False, argparse.SUPPRESS))
                or not action.option_strings or action.required):
            return text
        default = action.default
        if isinstance(default, (list, tuple)):
            shown = ",".join(f"{x:g}" if isinstance(x, float) else str(x) for x in default)
            return f"{text} (default: {shown.replace('%', '%%')})"
        return f"{text} (default: %(default)s)"


class ExactParser(argparse.ArgumentParser):
    """A parser that takes options only as spelled: argparse's prefix matching would read
    ``--h`` as ``--help`` where no ``--h`` is defined, and refuse ``--p`` as ambiguous where
    ``--p`` and ``--path`` are; subparsers inherit the class (add_subparsers), and with it the
    help that shows every default (:class:`HelpFormatter`)."""

    def __init__(self, *args, **kwargs):
        kwargs["allow_abbrev"] = False
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message):
        given = {w.split("=", 1)[0] for w in message.split()} if "unrecognized" in message else ()
        renamed = [f"{old} is spelled {new}" for old, new in RENAMED.items() if old in given]
        if renamed:
            message += ("; " + "; ".join(renamed) + " (one option name for one concept in "
                        "every command: the manual, 'Command-line conventions')")
        super().error(message)


#: spellings that name a concept by another word or in the plural -> the one name of that
#: concept in every command (docs/manual/cli.md); given, they are refused with this advice
RENAMED = {"--orderings": "--ordering", "--disturbances": "--disturbance",
           "--profiles": "--disturbance", "--seeds": "--seed", "--paths": "--path",
           "--controllers": "--controller", "--no-plots": "--no-plot",
           "--initial-errors": "--paper-error"}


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


class FileText(str):
    """The contents of a file the command reads, with the file (``source``), so that no output
    of the command is written over it (cosim.cli.outputs)."""

    source: Path


def path_text(text: str) -> str:
    """The ``--path`` value as the FMUs' string parameter: a built-in name, an inline document,
    or the contents of a JSON file (a :class:`FileText`; parsed later, once, with the command's
    design)."""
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
        content = FileText(f.read_text(encoding="utf-8").strip())
    except (OSError, UnicodeDecodeError) as e:
        raise argparse.ArgumentTypeError(f"cannot read {f}: {e}") from None
    content.source = f
    return content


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
                   help="the whole run as one TOML document (ism-cosim scenario init) (default: "
                        "none, the paper's Sec. 4 values)")
    g.add_argument("--R", type=float, help="vehicle: minimum turning radius R [m] (eq. 2)")
    g.add_argument("--v", type=float, help="vehicle: speed v [m/s]")
    g.add_argument("--tau-omega", dest="tau_omega", type=float,
                   help="vehicle: first-order lag of the applied turn rate [s] (0: none; "
                        "docs/chattering.md)")
    g.add_argument("--delay-omega", dest="delay_omega", type=float,
                   help="vehicle: transport delay of the turn-rate command [s] (0: none; "
                        "co-simulation only)")
    g.add_argument("--d1-bar", type=float,
                   help="design: bound of d1 (relative speed disturbance) of Theorems 1-2 [-]")
    g.add_argument("--d2-bar", type=float,
                   help="design: bound of d2 (relative turn-rate disturbance) of Theorems 1-2 [-]")
    g.add_argument("--p", type=float, help="design: shape of S, eq. (13) [-]")
    g.add_argument("--q", type=float, help="design: sliding-manifold slope, eq. (18) [-]")
    g.add_argument("--y-R-d", dest="y_R_d", type=float,
                   help="design: (y/R)_d, intercept of S, eq. (10) [-]")
    if phi:
        g.add_argument("--phi", type=float,
                       help="design: boundary-layer width of eq. (15)-(16); 0 = sign law (8) [-]")
    g.add_argument("--allow-q-below-p", action="store_const", const=True, default=None,
                   help="design: admit q < p, the paper's conditions eq. (13) and (18) alone; S "
                        "is then not invariant (the corrected Theorem 1 needs q >= p) (default: "
                        "the scenario's, else off)")
    if plant:
        g.add_argument("--disturbance", choices=disturbance_kinds(), help="disturbance profile")
        g.add_argument("--plant-d1-bar", type=float,
                       help="the plant's bound of d1 [-] (default: the design's --d1-bar)")
        g.add_argument("--plant-d2-bar", type=float,
                       help="the plant's bound of d2 [-] (default: the design's --d2-bar)")
        g.add_argument("--d1-freq", type=positive_float,
                       help="frequency of d1 [Hz] (default: the scenario's, else the plant FMU's)")
        g.add_argument("--d2-freq", type=positive_float,
                       help="frequency of d2 [Hz] (default: the scenario's, else the plant FMU's)")
        g.add_argument("--seed", type=int, help="disturbance seed [-]")
    if path:
        g.add_argument("--path", type=path_text, metavar="NAME|FILE.json",
                       help="reference path: paper, straight, circle or a JSON path document")
    if initial:
        g.add_argument("--y-tilde0", type=float,
                       help="initial lateral error [m] (default: the scenario's, else the "
                            "command's own initial errors)")
        g.add_argument("--theta-tilde0-deg", type=float,
                       help="initial heading error [deg], in (-180, 180] (default: the "
                            "scenario's, else the command's own initial errors)")
    if cosim:
        g.add_argument("--h", type=positive_float,
                       help="communication step = controller sampling period [s], well below "
                            "the loop's time scale R/v")
        g.add_argument("--ordering", choices=orderings(),
                       help="master ordering: gauss-seidel (no delay) or jacobi (one step of delay)")
        g.add_argument("--t-end", type=positive_float,
                       help="stop time [s] (default: the scenario's, else 3 L/v)")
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
        if dest in self._omit:
            return
        help_text = kwargs.get("help", "")
        if "default" not in help_text:  # the value a run takes when neither file nor option gives it
            from ..experiments.scenario import Scenario

            value = getattr(Scenario(), dest)
            shown = f"{value:g}" if isinstance(value, float) else value
            kwargs["help"] = f"{help_text} (default: the scenario's, else {shown})"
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

    from ..experiments.scenario import Scenario, checked, read_scenario, step_warning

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
    if not check:
        return s
    s = checked(s, getattr(args, "fmu_dir", None), source)
    note = step_warning(s)
    if note:
        print(f"warning: {note}", file=sys.stderr, flush=True)
    return s


def warn_initial_errors(s, errors) -> None:
    """Print a warning for every initial error outside S or not nearest s = 0 of the path;
    ValueError for one beyond the path (cosim.experiments.scenario.initial_error_notes)."""
    from ..experiments.scenario import initial_error_notes

    warnings, problems = initial_error_notes(s, errors)
    if problems:
        raise ValueError("; ".join(problems))
    for text in warnings:
        print(f"warning: {text}", file=sys.stderr, flush=True)


def command_line(args, words: list[str]) -> str:
    """How to rerun the command (for reports and scenario.toml): its arguments as given."""
    import shlex

    return "ism-cosim " + shlex.join(getattr(args, "argv", None) or words)
