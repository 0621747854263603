"""Where a command writes, checked before it does any work: the one rule of every command
that writes (run, paper, compare, counterexample, export, fmus, path plan|show, scenario init
and every study).

- Every place an output goes is checked first: its folder exists or can be made (no file in
  the way of a folder) and takes a file.  A bad place is one line that names it, exit status 2.
- Nothing already there is replaced without ``--force``.
- No output replaces one of the command's own inputs (its ``--scenario``, its ``--path`` file,
  its ``--from-results`` table), not even with ``--force``.
- A study folder holds one study (cosim.studies.store, study.json): the same command resumes
  it; another study is refused, naming the first key that differs, unless ``--force``
  replaces it.

What no library does here is the rule itself; the checks are os and tempfile calls.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from collections.abc import Iterable
from pathlib import Path

__all__ = ["OutputError", "add_force_option", "claim", "claim_study", "input_files"]


class OutputError(Exception):
    """An output place the command cannot or may not write (one line, exit status 2)."""


def add_force_option(p: argparse.ArgumentParser, what: str = "the files it writes") -> None:
    p.add_argument("--force", action="store_true",
                   help=f"replace {what} where they exist (never one of the command's inputs)")


def input_files(args) -> list[Path]:
    """The files the command reads: ``--scenario``, ``--from-results``, a ``--path`` file or
    the positional path file (cosim.cli.options.FileText)."""
    found = [getattr(args, name, None) for name in ("scenario", "from_results")]
    found += [getattr(getattr(args, name, None), "source", None) for name in ("path", "file")]
    return [Path(f) for f in found if f]


def _same(a: Path, b: Path) -> bool:
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def _check_place(folder: Path) -> None:
    """``folder`` exists as a folder or can be made, and a file can be created in it (probed in
    its nearest existing ancestor, so that nothing is made before every place is checked)."""
    ancestor = folder
    while not ancestor.exists():
        if ancestor.is_symlink():  # a dangling link cannot be made into a folder
            raise OutputError(f"cannot write to {folder}: {ancestor} is a broken link")
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise OutputError(f"cannot write to {folder}: {ancestor} is a file, not a folder")
    try:
        with tempfile.TemporaryFile(dir=ancestor):
            pass
    except OSError as e:
        raise OutputError(f"cannot write to {folder}: {e.strerror or e}") from None


def claim(args, files: Iterable[str | Path], *, force: bool | None = None) -> list[Path]:
    """Check every output file of a command before its work (module docstring) and make their
    folders; returns the files.  ``force`` defaults to the command's ``--force``."""
    force = bool(getattr(args, "force", False)) if force is None else force
    files = [Path(f) for f in files]
    inputs = input_files(args)
    for f in files:
        for given in inputs:
            if _same(f, given):
                raise OutputError(f"{f} is an input of this command ({given}); no output "
                                  "replaces it: give another --out")
    for folder in dict.fromkeys(f.parent for f in files):
        _check_place(folder)
    for f in files:
        if f.is_dir():
            raise OutputError(f"cannot write {f}: it is a folder")
    existing = [f for f in files if f.exists()]
    if existing and not force:
        more = f" (and {len(existing) - 1} more of its outputs)" if len(existing) > 1 else ""
        raise OutputError(f"{existing[0]} exists{more}: --force replaces it, or give another --out")
    for folder in dict.fromkeys(f.parent for f in files):
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise OutputError(f"cannot write to {folder}: {e.strerror or e}") from None
    return files


def _has_rows(table: Path) -> bool:
    """Whether a results table holds a row below its header."""
    try:
        with open(table, "rb") as f:
            return len(f.read(1 << 16).split(b"\n", 2)) > 2 or bool(f.read(1))
    except FileNotFoundError:
        return False


def claim_study(args, out: str | Path, fingerprint: dict, files: Iterable[str]) -> Path:
    """Check a study's folder ``out`` before its first run: the same study resumes; another
    one, or files of something else (``files``: the names the study writes), are refused
    unless ``--force``, which removes them first; then the folder's study.json records
    ``fingerprint`` (cosim.studies.store.write_manifest)."""
    from ..studies.store import MANIFEST, manifest_difference, write_manifest

    out = Path(out)
    names = (MANIFEST, *files)
    claim(args, [out / n for n in names], force=True)  # the places and the inputs
    force = bool(getattr(args, "force", False))
    existing = [out / n for n in names if (out / n).exists()]
    if (out / MANIFEST).exists():
        diff = manifest_difference(out, fingerprint)
        if diff is None:
            return out  # the same study: resume it
        if not _has_rows(out / "results.csv"):  # a study that stopped before its first run
            write_manifest(out, fingerprint)
            return out
        key, held, given = diff
        problem = (f"{out} holds another study ({key} = {held} there, {given} here); the "
                   "command that started it resumes it")
    elif existing:
        problem = f"{existing[0]} exists and is not this study's (no {MANIFEST} beside it)"
    else:
        write_manifest(out, fingerprint)
        return out
    if not force:
        raise OutputError(f"{problem}: --force replaces it, or give another --out")
    for f in existing:
        f.unlink()
    write_manifest(out, fingerprint)
    return out
