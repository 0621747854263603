"""Markdown tables of result DataFrames: the one writer behind summary.md, comparison.md and the
study reports, so every table in the project is formatted by the same rule."""

from __future__ import annotations


import numpy as np
import pandas as pd

__all__ = ["format_value", "markdown_table"]


def format_value(value, fmt: str = ".4g") -> str:
    """One value as the tables print it: floats with ``fmt``, Booleans as yes/no."""
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (float, np.floating)):
        return format(value, fmt)  # nan, inf and -inf as themselves
    return str(value)


def markdown_table(df: pd.DataFrame, floatfmt: str = ".4g", formats: dict | None = None) -> str:
    """A GitHub-flavoured Markdown table of ``df``: floats with ``floatfmt`` (or ``formats[col]``),
    Booleans as yes/no."""
    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for _, row in df.iterrows():
        lines.append("| " + " | ".join(format_value(row[c], (formats or {}).get(c, floatfmt))
                                       for c in cols) + " |")
    return "\n".join(lines) + "\n"
