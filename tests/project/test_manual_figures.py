"""The theory pages open with a figure that a command the page names draws, and those commands
still draw them (the committed PNGs are what they draw at full length; here they run short)."""
from __future__ import annotations

import re
import subprocess
import sys

import pytest

from conftest import ROOT

#: theory page -> (its opening figure, the command the page names for it)
THEORY_FIGURES = {
    "docs/design.md": ("theorem1_counterexample.png", "ism-cosim counterexample"),
    "docs/manual/theory.md": ("../theorem1_counterexample.png", "ism-cosim counterexample"),
    "docs/boundary-layer-bound.md": ("boundary_layer_bound.png",
                                     "python docs/figures/boundary_layer_bound.py"),
    "docs/chattering.md": ("chattering_cycle.png", "python docs/figures/chattering_cycle.py"),
}


@pytest.mark.parametrize("page", sorted(THEORY_FIGURES))
def test_theory_page_opens_with_its_figure_and_names_its_command(page):
    figure, command = THEORY_FIGURES[page]
    text = (ROOT / page).read_text()
    body = [line for line in text.splitlines()[1:] if line.strip()]
    opening = re.fullmatch(r"!\[[^\]]+\]\(([^)]+)\)", body[0])
    assert opening and opening.group(1) == figure, body[0]
    png = (ROOT / page).parent / figure
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert png.stat().st_size < 300_000, "keep the committed figures small"
    assert f"`{command}" in text, f"{page} names the command that draws its figure"


def run_script(script: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / "docs" / "figures" / script), *args],
                          capture_output=True, text=True, cwd=ROOT)


def image_size(png) -> tuple[int, int]:
    from matplotlib import image

    return image.imread(png).shape[:2]


def test_boundary_layer_figure_is_drawn_and_not_overwritten(tmp_path):
    out = tmp_path / "bound.png"
    drawn = run_script("boundary_layer_bound.py", "--out", str(out), "--t-end", "4")
    assert drawn.returncode == 0, drawn.stderr
    assert image_size(out) == image_size(ROOT / "docs" / "boundary_layer_bound.png")
    again = run_script("boundary_layer_bound.py", "--out", str(out), "--t-end", "4")
    assert again.returncode == 2 and "--force" in again.stderr


def test_chattering_figure_is_drawn_from_the_fmus(fmu_dir, tmp_path):
    out = tmp_path / "cycle.png"
    drawn = run_script("chattering_cycle.py", "--out", str(out), "--fmu-dir", str(fmu_dir),
                       "--periods", "12")
    assert drawn.returncode == 0, drawn.stderr
    assert image_size(out) == image_size(ROOT / "docs" / "chattering_cycle.png")
    predicted, measured = (float(re.search(rf"{word}: +period ([0-9.e-]+) s", drawn.stdout).group(1))
                           for word in ("predicted", "measured"))
    tolerance = float(re.search(r"tolerance ([0-9.e-]+)\)", drawn.stdout).group(1))
    # the page's claim: the measured period lies within the prediction's claimed tolerance
    assert abs(measured - predicted) <= tolerance * predicted
