"""The manual's variable tables, generated from the variable tables so they cannot drift.

``python build_fmu.py --tables`` rewrites the part of the manual's FMU reference
(docs/manual/fmus.md, :data:`PAGE`) between the markers below; a test fails when the page and
the tables disagree.
"""
from __future__ import annotations

from pathlib import Path

from cosim.engine.variables import Model

PAGE = Path("docs") / "manual" / "fmus.md"   # relative to the checkout

BEGIN = "<!-- BEGIN GENERATED VARIABLE TABLES (python build_fmu.py --tables) -->"
END = "<!-- END GENERATED VARIABLE TABLES -->"


def _range(v) -> str:
    if v.min is None and v.max is None:
        return ""
    lo = "" if v.min is None else f"{v.min:g} <= "
    hi = "" if v.max is None else f" <= {v.max:g}"
    return f"{lo}{v.name}{hi}"


def _start(v) -> str:
    if v.start is None:
        return ""
    if v.type == "String":
        return f'"{v.start}"'
    return f"{v.start:g}" if v.type == "Real" else str(v.start)


def model_table(model: Model) -> str:
    lines = [f"### {model.name}", "", model.description, "",
             "| name | causality | type | start | unit | range | description |",
             "|---|---|---|---|---|---|---|"]
    for v in model.variables:
        lines.append(f"| `{v.name}` | {v.causality} | {v.type} | {_start(v)} | {v.unit or ''} | "
                     f"{_range(v)} | {v.description.replace('|', chr(92) + '|')} |")
    return "\n".join(lines)


def tables(models: list[Model]) -> str:
    return "\n\n".join(model_table(m) for m in models)


def updated_page(text: str, models: list[Model]) -> str:
    if BEGIN not in text or END not in text:
        raise ValueError(f"{PAGE} lacks the markers {BEGIN!r} ... {END!r}")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return f"{head}{BEGIN}\n{tables(models)}\n{END}{tail}"


def write_page(path: Path, models: list[Model]) -> bool:
    """Rewrite the generated part of ``path``; returns True if it changed."""
    old = path.read_text()
    new = updated_page(old, models)
    if new != old:
        path.write_text(new)
    return new != old
