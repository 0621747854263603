"""What every study's figures share: matplotlib imported when a figure is drawn (so that the
studies import without it) and one way to write a figure."""

from __future__ import annotations

from pathlib import Path

__all__ = ["pyplot", "save"]

#: resolution of every study figure
DPI = 120


def pyplot():
    """``matplotlib.pyplot``; the backend is the command line's choice (cosim.cli)."""
    import matplotlib.pyplot as plt

    return plt


def save(fig, out: str | Path) -> Path:
    """Fit the titles (cosim.experiments.figure_layout), lay out, write and close ``fig``;
    returns the written path."""
    from ..experiments.figure_layout import fit_titles

    fit_titles(fig)
    fig.tight_layout()
    out = Path(out)
    fig.savefig(out, dpi=DPI)
    pyplot().close(fig)
    return out
