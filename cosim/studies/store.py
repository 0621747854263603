"""The results table of a study: a CSV file that survives interruption.

Rules that make an interrupted study resumable without lost or duplicated rows:

- one writer: only the process that runs the study appends (workers return rows to it), and
  an exclusive ``flock`` on the file keeps a second study from writing into the same table;
- a row is written as one complete line in a single ``write`` on an ``O_APPEND`` descriptor,
  then flushed to disk (``fsync``) before the run counts as finished;
- a line counts only when it ends with a newline and has exactly the header's number of
  fields, so a line torn by a kill mid-write is ignored on load and cut off before the next
  append;
- rows are keyed by their deterministic run id (:attr:`cosim.studies.step_size.spec.RunSpec.run_id`);
  loading keeps the first row of each id, and a resumed study skips the ids it finds.

Floats are written with ``repr`` (shortest round-trip), so a row reads back bit-identical.
The csv module and pandas do the parsing; what no library does is the line discipline above.
"""

from __future__ import annotations

import csv
import fcntl
import io
import json
import math
import os
import warnings
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

__all__ = ["ResultsStore", "read_results", "StoreLockedError", "MANIFEST", "write_manifest",
           "read_manifest", "manifest_difference"]

#: the file beside a study's results table that says which study the folder holds
MANIFEST = "study.json"


class StoreLockedError(RuntimeError):
    """Another process is writing to the same results table."""


def _cell(value) -> str:
    if isinstance(value, bool) or type(value).__name__ == "bool_":
        return "True" if value else "False"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(value)
    # one row is one line: a message with line breaks is flattened
    return str(value).replace("\r", " ").replace("\n", " ")


def _line(values: Sequence) -> bytes:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow([_cell(v) for v in values])
    return buf.getvalue().encode()


def _complete_lines(data: bytes) -> tuple[list[str], int]:
    """Newline-terminated lines of ``data`` and the byte length they cover (a torn tail,
    without its newline, is left out)."""
    end = data.rfind(b"\n") + 1
    return data[:end].decode(errors="replace").splitlines(), end


def _parse(lines: list[str], columns: Sequence[str] | None, source: Path) -> tuple[list[str], list[list[str]]]:
    if not lines:
        return list(columns or ()), []
    header = next(csv.reader([lines[0]]))
    if columns is not None and list(columns) != header:
        raise ValueError(
            f"{source} holds a results table with other columns than this study writes; "
            "use another output directory (or remove the file)")
    rows, seen, bad, dup = [], set(), 0, 0
    for fields in csv.reader(lines[1:]):
        if len(fields) != len(header):
            bad += 1
            continue
        if fields[0] in seen:
            dup += 1
            continue
        seen.add(fields[0])
        rows.append(fields)
    if bad or dup:
        warnings.warn(f"{source}: ignored {bad} malformed and {dup} duplicate row(s)", stacklevel=3)
    return header, rows


def _frame(header: list[str], rows: list[list[str]]) -> pd.DataFrame:
    if not header:
        return pd.DataFrame()
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    buf.seek(0)
    text_columns = {c: str for c in ("run_id", "error", "controller_token", "plant_token",
                                     "prediction_digest") if c in header}
    df = pd.read_csv(buf, dtype=text_columns, keep_default_na=False,
                     na_values={c: ["nan"] for c in header if c not in text_columns})
    return df


def read_results(path: str | Path, columns: Sequence[str] | None = None) -> pd.DataFrame:
    """The rows of a results table: complete lines only, one row per run id (the first)."""
    path = Path(path)
    if not path.exists():
        return pd.DataFrame(columns=list(columns or ()))
    lines, _ = _complete_lines(path.read_bytes())
    return _frame(*_parse(lines, columns, path))


class ResultsStore:
    """Append-only results table, used as a context manager around a study.

    ::

        with ResultsStore(path, COLUMNS) as store:
            done = store.done_ids
            store.append(row)
    """

    def __init__(self, path: str | Path, columns: Sequence[str]):
        self.path = Path(path)
        self.columns = tuple(columns)
        self._fd: int | None = None
        self.done_ids: set[str] = set()

    def __enter__(self) -> ResultsStore:
        self.open()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def open(self) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_APPEND, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise StoreLockedError(f"{self.path} is being written by another study") from None
        try:
            data = self.path.read_bytes()
            lines, end = _complete_lines(data)
            if end < len(data):  # a torn last line: cut it off before appending
                os.ftruncate(fd, end)
            header, rows = _parse(lines, self.columns, self.path)
            if not lines:
                os.ftruncate(fd, 0)
                self._write(fd, _line(self.columns))
            self.done_ids = {r[0] for r in rows}
        except BaseException:
            os.close(fd)
            raise
        self._fd = fd

    @staticmethod
    def _write(fd: int, data: bytes) -> None:
        # One write() of the whole line on an O_APPEND descriptor; a short write (disk full,
        # signal) is completed rather than leaving a torn line behind.
        view = memoryview(data)
        while view:
            n = os.write(fd, view)
            view = view[n:]
        os.fsync(fd)

    def append(self, row: dict) -> None:
        """Write one row (a dict with every column) durably; rows of ids already in the
        table are skipped (returns without writing)."""
        if self._fd is None:
            raise RuntimeError("ResultsStore is not open")
        missing = [c for c in self.columns if c not in row]
        if missing:
            raise ValueError(f"row lacks columns {', '.join(missing)}")
        rid = str(row[self.columns[0]])
        if rid in self.done_ids:
            return
        self._write(self._fd, _line([row[c] for c in self.columns]))
        self.done_ids.add(rid)

    def close(self) -> None:
        if self._fd is not None:
            try:
                fcntl.flock(self._fd, fcntl.LOCK_UN)
            finally:
                os.close(self._fd)
                self._fd = None

    def load(self) -> pd.DataFrame:
        return read_results(self.path, self.columns)


# --- the study a folder holds --------------------------------------------------------------
def _flat(doc, prefix: str = "") -> dict:
    """``{"scenario": {"R": 0.8}}`` as ``{"scenario.R": 0.8}`` (lists stay values)."""
    if not isinstance(doc, dict):
        return {prefix: doc}
    out = {}
    for key, value in doc.items():
        out.update(_flat(value, f"{prefix}.{key}" if prefix else str(key)))
    return out


def _canonical(fingerprint: dict) -> dict:
    # through JSON, so that tuples compare as the lists read back and floats by their repr
    return json.loads(json.dumps(fingerprint, sort_keys=True, allow_nan=True))


def write_manifest(folder: str | Path, fingerprint: dict) -> Path:
    """Write ``folder/study.json``: what the study in the folder is (its kind, its base
    scenario and its grid, as the command gives them), so that it resumes only itself."""
    path = Path(folder) / MANIFEST
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_canonical(fingerprint), indent=1, sort_keys=True) + "\n",
                    encoding="utf-8")
    return path


def read_manifest(folder: str | Path) -> dict | None:
    path = Path(folder) / MANIFEST
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {"study.json": "unreadable"}


def manifest_difference(folder: str | Path, fingerprint: dict) -> tuple[str, object, object] | None:
    """None if ``folder`` holds the study of ``fingerprint`` (or no manifest), else the first
    differing key (dotted, e.g. ``scenario.v``) with the value held and the value given."""
    held = read_manifest(folder)
    if held is None:
        return None
    old, new = _flat(held), _flat(_canonical(fingerprint))
    for key in sorted(set(old) | set(new)):
        if old.get(key, "(none)") != new.get(key, "(none)"):
            return key, old.get(key, "(none)"), new.get(key, "(none)")
    return None
