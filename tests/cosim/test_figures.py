"""Every figure the commands write can be read: its titles and labels inside the canvas (measured
with the renderer), every axes that is drawn has data and limits of non-zero width, an empty
result is said in words, and each legend lists an entry once.  Checked on the figures of
``run``, ``paper`` and ``compare`` with one initial error, ``path show``, ``counterexample`` and
a Monte-Carlo study in which no run leaves S."""
from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.figure import Figure

from cosim.cli import main

#: how far (in pixels) a text's extent may reach past the canvas: antialiasing, not clipping
EDGE_PX = 1.0


def _texts(fig):
    texts = [getattr(fig, "_suptitle", None)]
    for ax in fig.axes:
        texts += [ax.title, ax._left_title, ax._right_title, ax.xaxis.label, ax.yaxis.label,
                  *ax.texts]
    for legend in _legends(fig):
        texts += legend.get_texts()
    return [t for t in texts if t is not None and t.get_visible() and t.get_text().strip()]


def _legends(fig):
    return [lg for lg in [ax.get_legend() for ax in fig.axes] + list(fig.legends) if lg is not None]


def _has_data(ax) -> bool:
    for line in ax.lines:
        xy = np.asarray(line.get_xydata(), dtype=float)
        if xy.size and np.isfinite(xy).all(axis=1).any():
            return True
    for c in ax.collections:
        if len(c.get_offsets()) and np.isfinite(np.asarray(c.get_offsets(), float)).any():
            return True
        if any(len(p.vertices) for p in c.get_paths()):
            return True
    return bool(ax.patches or ax.images)


def figure_problems(fig) -> list[str]:
    """What makes ``fig`` hard to read, each problem in words (empty: none)."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    width, height = fig.bbox.width, fig.bbox.height
    problems = []
    for t in _texts(fig):
        e = t.get_window_extent(renderer)
        if e.x0 < -EDGE_PX or e.y0 < -EDGE_PX or e.x1 > width + EDGE_PX or e.y1 > height + EDGE_PX:
            problems.append(f"text {t.get_text()!r} is clipped: {e} outside 0..{width}x0..{height}")
    for i, ax in enumerate(fig.axes):
        if not ax.get_visible():
            continue
        if not ax.axison:
            if not any(t.get_visible() and t.get_text().strip() for t in ax.texts):
                problems.append(f"axes {i} is hidden and says nothing")
            continue
        if not _has_data(ax):
            problems.append(f"axes {i} ({ax.get_title()!r}) is drawn without data")
        for name, (lo, hi) in (("x", ax.get_xlim()), ("y", ax.get_ylim())):
            if not (math.isfinite(lo) and math.isfinite(hi) and hi != lo):
                problems.append(f"axes {i} ({ax.get_title()!r}): degenerate {name} limits {lo, hi}")
    for legend in _legends(fig):
        labels = [t.get_text() for t in legend.get_texts()]
        doubled = sorted({x for x in labels if labels.count(x) > 1})
        if doubled:
            problems.append(f"legend lists {doubled} more than once")
    return problems


@pytest.fixture
def written(monkeypatch):
    """Every figure saved while the test runs: {file name: (its problems, its texts)}."""
    found: dict[str, tuple[list[str], list[str]]] = {}
    save = Figure.savefig

    def checked_save(self, fname, *args, **kwargs):
        found[str(fname)] = (figure_problems(self), [t.get_text() for t in _texts(self)])
        return save(self, fname, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", checked_save)
    return found


ONE_ERROR = ["--y-tilde0", "-0.5", "--theta-tilde0-deg", "30"]


def test_the_figures_of_the_commands_are_readable(fmu_dir, tmp_path, written, capsys):
    vehicle = ["--R", "1.5", "--v", "2", "--d1-bar", "0.2", "--d2-bar", "0.05", "--p",
               "0.20833333333333337", "--q", "0.6041666666666667",
               "--path", '{"start": [0, 0, 0], "segments": [{"line": 3}, {"arc": [2.5, 180]}]}']
    fmus = ["--fmu-dir", str(fmu_dir)]  # the run below chatters: the sign law at h = 2 ms
    commands = [
        ["run", *fmus, *vehicle, "--h", "0.002", "--t-end", "3", "--out", str(tmp_path / "run")],
        ["paper", *fmus, *ONE_ERROR, "--h", "0.01", "--out", str(tmp_path / "paper")],
        ["compare", *fmus, *ONE_ERROR, "--h", "0.01", "--controller", "ism,lqdg",
         "--out", str(tmp_path / "compare")],
        ["path", "show", "paper", "--out", str(tmp_path / "path.png")],
        ["counterexample", "--t-end", "1", "--out", str(tmp_path / "counterexample.png")],
        # a small Monte-Carlo study on one line, in which no sign-law run leaves S
        ["study", "monte-carlo", *fmus, "--n", "6", "--study-seed", "0", "--path", "straight",
         "--h", "0.005", "--workers", "1", "--out", str(tmp_path / "mc")],
    ]
    for argv in commands:
        assert main(argv) == 0, argv
    capsys.readouterr()
    names = {name.rsplit("/", 1)[-1] for name in written}
    assert {"run.png", "fig1.png", "comparison.png", "path.png", "counterexample.png",
            "phase_portrait.png", "max_exit_vs_h.png"} <= names
    assert {name: p for name, (p, _) in written.items() if p} == {}
    # no run left S: the figure says so (where it would otherwise draw empty axes)
    (texts,) = [t for name, (_, t) in written.items() if name.endswith("max_exit_vs_h.png")]
    assert any(t.startswith("no run left S") for t in texts)


def test_the_checks_find_what_they_look_for():
    """The checker itself: a clipped title, an empty axes and a doubled legend entry."""
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(4, 3))
    fig.suptitle("a title far wider than this small figure of four inches can ever show " * 2)
    a.plot([0, 1], [0, 1], label="boundary of S")
    a.plot([0, 1], [1, 0], label="boundary of S")
    a.legend()
    problems = " | ".join(figure_problems(fig))
    plt.close(fig)
    assert "is clipped" in problems and "without data" in problems and "more than once" in problems
