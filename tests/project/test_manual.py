"""The manual (docs/, Sphinx with MyST Markdown and numpydoc) builds with warnings as errors, so a
broken link, a page left out of every toctree or a docstring that does not parse fails here."""
from __future__ import annotations

import re
import shutil

from conftest import ROOT, sphinx_build

PAGES = ["getting-started", "your-vehicle", "fmus", "other-tools", "studies", "monte-carlo",
         "theory", "speed", "api"]


def test_manual_builds_without_a_warning(manual_site):
    tmp_path, built = manual_site
    assert built.returncode == 0, built.stderr
    for page in PAGES:
        assert (tmp_path / "manual" / f"{page}.html").is_file(), page
    for document in ("design", "boundary-layer-bound", "chattering", "comparison"):
        assert (tmp_path / f"{document}.html").is_file(), document
    # the site reads offline: MathJax is inside it, and no page loads a script, a style sheet or
    # an image from elsewhere (tests/project/test_manual_browser.py watches the requests too)
    assert (tmp_path / "_static" / "mathjax" / "tex-chtml.js").is_file()
    theory = (tmp_path / "boundary-layer-bound.html").read_text()
    assert '<script defer="defer" src="_static/mathjax/tex-chtml.js">' in theory
    remote = re.compile(r'<(?:script|img|link)\b[^>]*\b(?:src|href)="(?:https?:)?//', re.I)
    for page in tmp_path.rglob("*.html"):
        assert not remote.search(page.read_text()), page
    # the API reference walks the packages: a page per module, numpydoc sections rendered
    generated = tmp_path / "manual" / "generated"
    for module in ("cosim.engine.master", "cosim.experiments.scenarios", "ism_controller.design",
                   "plant_models.dubins"):
        assert (generated / f"{module}.html").is_file(), module
    master = (generated / "cosim.engine.master.html").read_text()
    assert "run_closed_loop" in master and "Parameters" in master and "Returns" in master


def test_a_broken_link_fails_the_build(tmp_path):
    """The configuration turns a link to a missing page or heading into an error (a synthetic site
    with the manual's conf.py, so that no option of it silences these warnings)."""
    src = tmp_path / "src"
    src.mkdir()
    shutil.copy(ROOT / "docs" / "conf.py", src / "conf.py")
    shutil.copytree(ROOT / "docs" / "_static", src / "_static")  # the files conf.py names
    (src / "index.md").write_text("# Index\n\n```{toctree}\npage\n```\n")
    (src / "page.md").write_text("# Page\n\n## A heading\n\n[ok](#a-heading), [ok](index.md)\n")
    assert sphinx_build(src, tmp_path / "ok").returncode == 0
    gone = "gone" + ".md"  # spelt in two parts so that this file does not cite a missing document
    for broken in (f"[gone]({gone})", "[gone](#no-such-heading)", "[gone](index.md#nowhere)"):
        (src / "page.md").write_text(f"# Page\n\n## A heading\n\n{broken}\n")
        built = sphinx_build(src, tmp_path / "broken")
        assert built.returncode != 0 and "WARNING" in built.stderr, broken
