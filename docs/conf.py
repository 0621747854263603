"""Sphinx configuration of the manual (MyST Markdown, numpydoc API reference).

Build: ``python -m sphinx -W -b html docs build/docs`` (tests/project/test_manual.py does it with warnings
as errors, so a broken link, a missing page or a docstring that does not parse fails the suite).
"""
from __future__ import annotations

import os
import re
import shutil
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))  # the packages documented are the checkout's, installed or not
# ... and so are the commands whose output a page shows (`command-output`, run from the checkout)
os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))

project = "ism-dubins-fmi"
author = "the ism-dubins-fmi authors"
copyright = "the ism-dubins-fmi authors"

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
    "sphinx_copybutton",
    # `command-output`: what a command prints, shown as it prints it when the manual is built
    "sphinxcontrib.programoutput",
    # MathJax 3 shipped inside the package and copied into _static/mathjax: the site typesets
    # its mathematics without a network (tests/project/test_manual_browser.py checks that no
    # page loads anything but the site's own files)
    "sphinx-mathjax-offline",
]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}  # .rst: the API pages autosummary generates
root_doc = "index"
exclude_patterns = ["_build"]

# MyST: `#some-heading` links within and across pages resolve to headings down to level 3.
myst_heading_anchors = 3
# Mathematics is LaTeX that GitHub's Markdown view renders too: `$...$` inline, `$$ ... $$` display,
# labelled by a MyST target line `(label)=` and a blank line before the block (GitHub shows the
# line as text and leaves the block alone; MyST's `$$ (label)` after the closing `$$` is not
# GitHub's math syntax, and the `{math}` directive GitHub does not render at all), and
# `[eq. (9)](#label)` a link to it. The number is `\tag{9}` inside the LaTeX, shown by both
# renderers (the paper's, or a page's own such as C1; _number_equations_by_their_tags below).
myst_enable_extensions = ["dollarmath", "amsmath"]

# The API reference: autosummary walks the packages recursively (docs/manual/api.md), so a
# module that moves or appears is documented without a list to edit. Its pages are generated
# on every build; the folder is emptied first, so a page of a module that is gone cannot stay.
API_PAGES = DOCS / "manual" / "generated"
shutil.rmtree(API_PAGES, ignore_errors=True)
autosummary_generate = True
autosummary_imported_members = False
# Each object is documented once, in the module that defines it: a package's __all__ re-exports
# it under a second name, which would document it twice (and make cross-references ambiguous).
autodoc_default_options = {"members": True, "member-order": "bysource", "ignore-module-all": True}
autodoc_typehints = "none"          # numpydoc's Parameters sections carry the types
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False

# Furo: a sidebar that becomes a menu on a phone, search, and the page's table of contents
html_theme = "furo"
html_title = "ism-dubins-fmi manual"
html_static_path = ["_static"]
html_favicon = "_static/favicon.svg"  # a page without one makes the browser ask for /favicon.ico
# sphinx-copybutton puts a copy button on every code block (the commands to paste)


# Docstrings write absolute values as in the paper, |y_tilde|, which reStructuredText would read
# as substitution references. No Sphinx option turns those off, so this hook escapes the bars of
# every |...| outside inline literals before autodoc and autosummary parse a docstring.
_LITERAL = re.compile(r"(``.+?``)")
_ABS = re.compile(r"(?<![\\\w|])\|(?=[^\s|])([^|\n]*?[^\s|\\])\|")


def _escape_absolute_values(app, what, name, obj, options, lines):
    for i, line in enumerate(lines):
        parts = _LITERAL.split(line)
        lines[i] = "".join(p if p.startswith("``") else _ABS.sub(r"\\|\1\\|", p) for p in parts)


_TAG = re.compile(r"\\tag\{([^{}]*)\}")


def _number_equations_by_their_tags(app, doctree):
    """A display equation labelled by a `(label)=` target whose LaTeX carries its number,
    `\\tag{C1}`, is numbered C1 by Sphinx (its number beside it, with a link to it) and reaches
    MathJax without the \\tag, which Sphinx's number replaces (and which amsmath would refuse
    inside the `split` Sphinx wraps a multi-line equation in). GitHub's view renders the \\tag
    itself. The target's id is on the block (docutils moves it there), so links to the label
    land on the equation."""
    from docutils import nodes

    for node in doctree.findall(nodes.math_block):
        tag = _TAG.search(node.astext())
        if tag and node.get("ids"):
            node.children = [nodes.Text(_TAG.sub("", node.astext(), count=1))]
            node["number"] = tag.group(1)


def setup(app):
    app.connect("autodoc-process-docstring", _escape_absolute_values)
    app.connect("doctree-read", _number_equations_by_their_tags)
