"""Sphinx configuration of the manual (MyST Markdown, numpydoc API reference).

Build: ``python -m sphinx -W -b html docs build/docs`` (tests/project/test_manual.py does it with warnings
as errors, so a broken link, a missing page or a docstring that does not parse fails the suite).
"""
from __future__ import annotations

import re
import shutil
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))  # the packages documented are the checkout's, installed or not

project = "ism-dubins-fmi"
author = "the ism-dubins-fmi authors"
copyright = "the ism-dubins-fmi authors"

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}  # .rst: the API pages autosummary generates
root_doc = "index"
exclude_patterns = ["_build"]

# MyST: `#some-heading` links within and across pages resolve to headings down to level 3.
myst_heading_anchors = 3
# MyST: $...$ and $$ ... $$ (label) math
myst_enable_extensions = ["dollarmath"]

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

html_theme = "alabaster"
html_title = "ism-dubins-fmi manual"
# the variable tables and the result tables are wide: a wider page than alabaster's 940 px
html_theme_options = {"page_width": "1280px", "body_max_width": "none"}


# Docstrings write absolute values as in the paper, |y_tilde|, which reStructuredText would read
# as substitution references. No Sphinx option turns those off, so this hook escapes the bars of
# every |...| outside inline literals before autodoc and autosummary parse a docstring.
_LITERAL = re.compile(r"(``.+?``)")
_ABS = re.compile(r"(?<![\\\w|])\|(?=[^\s|])([^|\n]*?[^\s|\\])\|")


def _escape_absolute_values(app, what, name, obj, options, lines):
    for i, line in enumerate(lines):
        parts = _LITERAL.split(line)
        lines[i] = "".join(p if p.startswith("``") else _ABS.sub(r"\\|\1\\|", p) for p in parts)


def setup(app):
    app.connect("autodoc-process-docstring", _escape_absolute_values)
