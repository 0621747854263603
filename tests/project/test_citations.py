"""No tracked file cites a document that is not in the repository.

- Every Markdown file name a tracked text file mentions ("README.md", "docs/comparison.md", a
  Markdown link, a path in a comment) must be a tracked file, relative to the repository root or
  to the citing file's folder. Absolute paths ("/tmp/...") are never in the repository. URLs are
  ignored. Exempt are the names of the Markdown files the project writes (a bare file name that
  is a whole string literal in the project's Python code, such as the study's report): they are
  outputs, not documents.
- Every citation of the design document by section, the file name followed by a comma and the
  quoted heading (several joined by "and" or commas; quotes escaped inside string literals; the
  heading may wrap onto a continued comment line), names a heading of docs/design.md, and so does
  the unquoted form (the file name, a comma and the heading's text).
"""
from __future__ import annotations

import os
import re
import subprocess

import pytest
from conftest import ROOT

DESIGN = "docs/design" + ".md"  # spelt in two parts so this file does not cite it itself

_URL = re.compile(r"[A-Za-z][A-Za-z0-9+.-]*://\S+")
_MD_NAME = re.compile(r"(?<![\w.\-/])((?:/|~/|\.\.?/)?(?:[\w-]+/)*\w[\w.-]*\.md)(?!\w)")
_OUTPUT_LITERAL = re.compile(r"""["'](\w[\w.-]*\.md)["']""")
_CITATION = re.compile(re.escape(DESIGN) + r",")
_LEADERS = re.compile(r"(?:\s|#|\*|//)*")       # white space and comment leaders between lines
_QUOTED = re.compile(r'\\?"([^"\\]{1,160})\\?"')
_JOIN = re.compile(r"\s*(?:,\s*and|,|and)\s*")
_HEADING = re.compile(r"#{1,6}\s+(.+?)\s*#*\s*$")


def tracked_files(root=ROOT) -> list[str]:
    out = subprocess.run(["git", "ls-files", "-z"], cwd=root, check=True, capture_output=True)
    return [n for n in out.stdout.decode().split("\0") if n]


def read_text(root, name: str) -> str | None:
    """The file's text, or None for a binary file (or one that is not there)."""
    path = root / name
    if not path.is_file():
        return None
    data = path.read_bytes()
    if b"\0" in data:
        return None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return None


def headings(markdown: str) -> list[str]:
    """ATX headings outside fenced code blocks, in order."""
    found, fenced = [], False
    for line in markdown.splitlines():
        if line.lstrip().startswith(("```", "~~~")):
            fenced = not fenced
            continue
        m = _HEADING.match(line)
        if m and not fenced:
            found.append(m.group(1))
    return found


def _one_line(text: str) -> str:
    """Text that wraps onto continued comment lines, as one line."""
    return re.sub(r"\s*\n(?:\s|#|\*|//)*", " ", text).strip()


def cited_sections(text: str, known: list[str]) -> list[tuple[int, str, bool]]:
    """(line number, cited heading, whether it exists) for every section citation in ``text``."""
    out = []
    for m in _CITATION.finditer(text):
        line = text.count("\n", 0, m.start()) + 1
        pos = _LEADERS.match(text, m.end()).end()
        q = _QUOTED.match(text, pos)
        if q:
            while q:
                name = _one_line(q.group(1))
                out.append((line, name, name in known))
                j = _JOIN.match(text, q.end())
                q = _QUOTED.match(text, _LEADERS.match(text, j.end()).end()) if j else None
        elif pos < len(text) and text[pos].isupper():
            rest = _one_line(text[pos:pos + 200])
            match = max((h for h in known if rest.startswith(h)), key=len, default=None)
            out.append((line, match or re.match(r"[^)\];,\n]*", rest).group(0).rstrip(". "),
                        match is not None))
    return out


def output_names(root, files: list[str]) -> set[str]:
    """Bare Markdown file names that are whole string literals in the project's Python code."""
    names = set()
    for f in files:
        if f.endswith(".py"):
            names |= set(_OUTPUT_LITERAL.findall(read_text(root, f) or ""))
    return names


def missing_documents(root, files: list[str]) -> list[str]:
    """``file:line: name`` for every Markdown file name that is not a tracked file."""
    tracked = set(files)
    outputs = output_names(root, files)
    problems = []
    for f in files:
        text = read_text(root, f)
        if text is None:
            continue
        text = _URL.sub(lambda m: " " * len(m.group(0)), text)
        for m in _MD_NAME.finditer(text):
            name = m.group(1)
            candidates = [] if name.startswith(("/", "~")) else [
                os.path.normpath(name), os.path.normpath(os.path.join(os.path.dirname(f), name))]
            if any(c.replace(os.sep, "/") in tracked for c in candidates):
                continue
            if "/" not in name and name in outputs:
                continue
            problems.append(f"{f}:{text.count(chr(10), 0, m.start()) + 1}: {name}")
    return problems


def missing_sections(root, files: list[str]) -> list[str]:
    known = headings(read_text(root, DESIGN) or "")
    problems = []
    for f in files:
        text = read_text(root, f)
        if text is None:
            continue
        problems += [f"{f}:{line}: {name!r}" for line, name, ok in cited_sections(text, known)
                     if not ok]
    return problems


# --- the repository --------------------------------------------------------------------------
def test_every_mentioned_markdown_file_is_in_the_repository():
    problems = missing_documents(ROOT, tracked_files())
    assert not problems, "cited documents that are not in the repository:\n" + "\n".join(problems)


def test_every_cited_design_section_exists():
    problems = missing_sections(ROOT, tracked_files())
    assert not problems, (f"citations of {DESIGN} sections that it does not have (its headings: "
                          f"{', '.join(headings((ROOT / DESIGN).read_text()))}):\n"
                          + "\n".join(problems))


def test_the_design_is_cited_by_section_name_never_by_number():
    by_number = re.compile(r"design\.md,?\s+(?:§|sec(?:tion)?s?\.?)\s*\d", re.I)
    problems = [f"{f}:{text.count(chr(10), 0, m.start()) + 1}: {m.group(0)!r}"
                for f in tracked_files() for text in [read_text(ROOT, f) or ""]
                for m in by_number.finditer(text)]
    assert not problems, "\n".join(problems)


def test_design_headings_are_unique_so_citations_are_unambiguous():
    names = headings((ROOT / DESIGN).read_text())
    assert len(names) > 20
    assert len(names) == len(set(names)), sorted(n for n in names if names.count(n) > 1)


# --- the checks themselves, on a small synthetic repository ----------------------------------
@pytest.fixture
def repo(tmp_path):
    def make(files: dict[str, str]):
        for name, text in files.items():
            (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
            (tmp_path / name).write_text(text)
        subprocess.run(["git", "init", "-q"], cwd=tmp_path, check=True)
        subprocess.run(["git", "add", "."], cwd=tmp_path, check=True)
        return tmp_path, tracked_files(tmp_path)
    return make


def test_missing_and_absolute_documents_are_found_urls_and_outputs_are_not(repo):
    # File names are spelt in parts so that this file does not mention them itself.
    a, b, gone, notes, report = (n + ".md" for n in ("docs/a", "b", "gone", "/tmp/notes", "report"))
    root, files = repo({
        "README.md": f"See {a}, [b]({b}), {gone} and {notes}; https://example.org/{gone}\n",
        a: "Back to ../" + f"README.md and the neighbour {b}.\n",
        "docs/" + b: "",
        "pkg/run.py": f'out = "{report}"  # a study writes {report}\n',
    })
    assert missing_documents(root, files) == [f"README.md:1: {b}", f"README.md:1: {gone}",
                                              f"README.md:1: {notes}"]


def test_section_citations_quoted_chained_escaped_wrapped_and_unquoted(repo):
    design = "# D\n\n## Metrics\n\n### Master: orderings\n\n```\n## Not a heading\n```\n"
    code = (f'# ({DESIGN}, "Metrics" and "Master: orderings")\n'
            f'x = "({DESIGN}, \\"Metrics\\")"\n'
            f'# ({DESIGN},\n#  "Master:\n#  orderings")\n'
            f'# ({DESIGN}, Master: orderings) and ({DESIGN}, or elsewhere)\n'
            f'# ({DESIGN}, "Not a heading") ({DESIGN}, "Gone") ({DESIGN}, Gone too)\n')
    root, files = repo({DESIGN: design, "m.py": code})
    assert headings(design) == ["D", "Metrics", "Master: orderings"]
    assert missing_sections(root, files) == ["m.py:7: 'Not a heading'", "m.py:7: 'Gone'",
                                             "m.py:7: 'Gone too'"]
