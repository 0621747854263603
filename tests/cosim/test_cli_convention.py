"""The option convention of docs/manual/cli.md, over every subparser of ``ism-cosim``: one
name per concept in the singular, every default shown, a unit on every number, every command
in its parent's usage."""

import argparse

import pytest

from cosim.cli import build_parser, main
from cosim.cli.options import RENAMED, floats, positive_float


def _parsers(parser=None, prefix=("ism-cosim",)):
    parser = parser or build_parser()
    yield prefix, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _parsers(sub, (*prefix, name))


def _options(parser):
    for action in parser._actions:
        if action.option_strings and action.help is not argparse.SUPPRESS \
                and not isinstance(action, argparse._HelpAction):
            yield action


PARSERS = list(_parsers())


def test_every_command_is_in_its_parents_usage():
    for name, parser in PARSERS:
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                usage = parser.format_usage()
                for command in action.choices:
                    assert command in usage, (name, command)


@pytest.mark.parametrize("name, parser", PARSERS, ids=[" ".join(n) for n, _ in PARSERS])
def test_options_follow_the_convention(name, parser):
    spelled = {s for a in _options(parser) for s in a.option_strings}
    assert not spelled & set(RENAMED), name  # the plural or other spellings of one concept
    for action in _options(parser):
        text = parser._get_formatter()._get_help_string(action) % {"default": action.default}
        flag = action.nargs == 0
        if not (flag or action.required):
            assert "default" in text, (name, action.option_strings, text)
        if action.type in (float, floats, positive_float):
            assert "[" in text, (name, action.option_strings, "no unit or [-]", text)
    # the concepts of the convention keep their one name wherever they appear
    dests = {a.option_strings[0]: a for a in _options(parser)}
    if "--seed" in dests:
        assert "disturbance seed" in dests["--seed"].help, name
    if "--study-seed" in dests:
        assert "--seed" not in dests or "disturbance" in dests["--seed"].help


def test_the_dimensionless_quantities_say_so():
    run = dict(PARSERS)[("ism-cosim", "run")]
    helps = {a.option_strings[0]: a.help for a in _options(run)}
    for option in ("--p", "--q", "--y-R-d", "--phi", "--d1-bar", "--d2-bar"):
        assert "[-]" in helps[option], option


def test_an_old_spelling_is_refused_with_the_name_to_use(capsys):
    with pytest.raises(SystemExit) as e:
        main(["study", "step-size", "--orderings", "jacobi"])
    assert e.value.code == 2
    assert "--orderings is spelled --ordering" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["study", "monte-carlo", "--seed", "3"])
    assert "--study-seed" in capsys.readouterr().err


def test_swept_options_take_comma_lists_where_single_ones_take_one_value():
    args = build_parser().parse_args(["study", "step-size", "--h", "1e-3,2e-3", "--ordering",
                                      "jacobi,gauss-seidel", "--disturbance", "none,random",
                                      "--seed", "1,2"])
    assert (args.h_list, args.orderings, args.disturbances, args.seeds) == (
        [1e-3, 2e-3], ["jacobi", "gauss-seidel"], ["none", "random"], [1, 2])
    args = build_parser().parse_args(["study", "monte-carlo", "--path", "paper,random",
                                      "--disturbance", "sine", "--ordering", "jacobi",
                                      "--study-seed", "4"])
    assert (args.path, args.profiles, args.orderings, args.study_seed) == (
        ("paper", "random"), ["sine"], ["jacobi"], 4)
    args = build_parser().parse_args(["compare", "--controller", "ism,lqdg"])
    assert args.controllers == "ism,lqdg"
