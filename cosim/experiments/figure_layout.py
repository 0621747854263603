"""Titles that fit their figure: every figure the project writes wraps its suptitle and its axes
titles to the room they have before it is laid out and saved.

Matplotlib clips a title wider than the canvas, and ``tight_layout`` makes room for a title's
lines but never breaks one; ``Text(wrap=True)`` wraps only while drawing, after the layout has
been computed, so the wrapped lines would overlap the axes.  Hence the wrapping here, measured
with the figure's renderer.  Mathtext (``$...$``) is kept whole.
"""

from __future__ import annotations

import re

__all__ = ["fit_titles"]

#: a word of a title: a mathtext group with what follows it up to a space, or a plain word
_WORD = re.compile(r"\S*\$[^$]*\$\S*|\S+")
#: share of the room a title may fill (its extent is measured on one line, the wrapped lines'
#: widths vary with the break points)
_FILL = 0.96
#: how far an axes title may reach beyond its axes, into the margins (as a share of its width)
_OVERHANG = 1.15


def _wrap(text: str, chars: int) -> str:
    lines, line = [], ""
    for word in _WORD.findall(text):
        if line and len(line) + 1 + len(word) > chars:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}" if line else word
    return "\n".join(lines + [line])


def _fit(text, room: float, renderer) -> None:
    if text is None or not text.get_visible() or not text.get_text():
        return
    original = " ".join(text.get_text().split("\n"))
    while True:
        width = text.get_window_extent(renderer).width
        longest = max(len(line) for line in text.get_text().split("\n"))
        if width <= _FILL * room or longest <= 8:
            return
        wrapped = _wrap(original, min(longest - 1, int(longest * _FILL * room / width)))
        if wrapped == text.get_text():  # one word wider than the room: nothing left to break
            return
        text.set_text(wrapped)


def fit_titles(fig) -> None:
    """Wrap ``fig``'s suptitle to the figure's width and each axes title to its axes' width
    (wider than that, a title runs into its neighbour's or off the canvas)."""
    renderer = fig.canvas.get_renderer()
    _fit(getattr(fig, "_suptitle", None), fig.bbox.width, renderer)
    for ax in fig.axes:
        if ax.get_visible():
            _fit(ax.title, min(_OVERHANG * ax.bbox.width, fig.bbox.width), renderer)
