"""Long work shows how long it will take: a study's ETA is the rate measured on its finished
runs (per run and per step, so a mix of long and short runs is not misjudged), and drawing a
path costs a fixed number of artists however many segments it has."""
from __future__ import annotations

import json
import re
from types import SimpleNamespace

import pytest
from matplotlib.figure import Figure

from cosim.studies import executor

#: the machine's true cost of a run: a fixed start and a cost per communication step [s]
PER_RUN, PER_STEP = 0.4, 2e-5


class FakeSpec:
    def __init__(self, steps: int, i: int):
        self.cost = steps
        self.i = i

    def label(self) -> str:
        return f"run {self.i}"


def _clock_seconds(line: str) -> float:
    m, s = re.search(r"ETA (\d+):(\d\d)\b", line).groups()
    return 60 * int(m) + int(s)


def test_the_eta_is_the_measured_rate_of_runs_and_steps(monkeypatch):
    now = [100.0]
    monkeypatch.setattr(executor, "time", SimpleNamespace(monotonic=lambda: now[0]))
    # the long runs first (a sweep from small h up): the runs left are cheap ones
    specs = [FakeSpec(100_000, i) for i in range(10)] + [FakeSpec(1_000, 10 + i) for i in range(90)]
    lines: list[str] = []
    meter = executor.StudyProgress(specs, skipped=0, out=lines.append, interval=0.0)
    for spec in specs[:20]:
        now[0] += PER_RUN + PER_STEP * spec.cost
        meter.update(spec, {"verdict": "ok"})
    left = sum(PER_RUN + PER_STEP * s.cost for s in specs[20:])  # 80 x 0.42 s = 33.6 s
    assert meter.eta() == pytest.approx(left, rel=1e-9)  # a linear model fitted exactly
    assert _clock_seconds(lines[-1]) == round(left)
    # the weighing by steps and a guessed overhead alone says about a fifth of it
    guessed = (now[0] - 100.0) * meter.cost_left / meter.cost_done
    assert guessed < 0.3 * left


def test_the_eta_before_two_runs_is_the_weighed_guess_and_nan_before_any(monkeypatch):
    now = [0.0]
    monkeypatch.setattr(executor, "time", SimpleNamespace(monotonic=lambda: now[0]))
    specs = [FakeSpec(1_000, i) for i in range(3)]
    meter = executor.StudyProgress(specs, skipped=0, out=None)
    assert meter.eta() != meter.eta()  # NaN: nothing measured yet
    now[0] = 1.0
    meter.update(specs[0], {"verdict": "ok"})
    assert meter.eta() == pytest.approx(2.0)  # two more runs of the same cost


def _artists_of_path_figure(tmp_path, monkeypatch, document: dict) -> int:
    from cosim.experiments.plotting import plot_path

    counted = {}
    save = Figure.savefig

    def count(self, fname, *args, **kwargs):
        counted["n"] = sum(len(ax.lines) + len(ax.collections) for ax in self.axes)
        return save(self, fname, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", count)
    plot_path(json.dumps(document), tmp_path / "path.png", dpi=40)
    return counted["n"]


def test_drawing_a_path_takes_the_same_artists_for_3_or_3000_segments(tmp_path, monkeypatch):
    short = {"start": [0, 0, 0], "segments": [{"line": 1}, {"arc": [3, 10]}, {"line": 1}]}
    long_ = {"start": [0, 0, 0], "segments": [{"line": 0.5} if i % 2 == 0 else
                                              {"arc": [3, 10 if (i // 36) % 2 else -10]}
                                              for i in range(3000)]}
    assert _artists_of_path_figure(tmp_path, monkeypatch, long_) == _artists_of_path_figure(
        tmp_path, monkeypatch, short)
