"""The replay of one stored row of a study's results table: read the row, rebuild its spec,
find the FMUs it ran (the same instantiation tokens) and run it again; the outcomes compare by
the exact text the store wrote.  Shared by the studies whose rows replay (``ism-cosim run
--from-results``: Monte-Carlo, chattering)."""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

from ..engine.locate import resolve_fmu
from .spec import fmu_info
from .store import _cell

__all__ = ["Replay", "stored_row", "spec_from_row", "replay_fmus"]


@dataclass
class Replay:
    """One row of a results table run again: its spec, the stored row (the strings the store
    wrote), the replayed row and the co-simulation (None if the run failed); ``columns`` are
    the outcomes compared."""

    spec: object
    stored: dict
    replayed: dict
    result: object
    columns: tuple[str, ...]

    @property
    def identical(self) -> bool:
        """Every compared outcome is the exact text the store wrote (floats by repr)."""
        return all(self.stored[c] == _cell(self.replayed[c]) for c in self.columns)


def stored_row(results_csv: str | Path, run_id: str) -> dict:
    """The row of ``run_id`` in a results table, as the strings the store wrote;
    FileNotFoundError or ValueError saying what is missing."""
    import csv

    path = Path(results_csv)
    if not path.is_file():
        raise FileNotFoundError(f"results table not found: {path}")
    with open(path, newline="") as f:
        row = next((r for r in csv.DictReader(f) if r.get("run_id") == run_id), None)
    if row is None:
        raise ValueError(f"run id {run_id!r} is not in {path}")
    return row


def spec_from_row(cls, row: dict, table: str):
    """The spec (dataclass ``cls``) of a results row (a dict of strings, as csv.DictReader
    gives it); the floats were written by their repr, so they read back bit-identical.
    ``table`` names the study in the error for a row of another table."""
    kinds = {f.name: f.type for f in fields(cls)}
    missing = [c for c in kinds if c not in row]
    if missing:
        raise ValueError(f"the row lacks the columns {', '.join(missing)}: not a {table} "
                         "results table")
    conv = {"int": int, "float": float, "str": str}
    return cls(**{k: conv[t](row[k]) for k, t in kinds.items()})


def replay_fmus(spec, run_id: str, fmu_dir: str | Path | None = None) -> list[Path]:
    """The (controller, plant) FMUs of a stored spec in ``fmu_dir`` (default: those shipped in
    the package, cosim.engine.locate): the row's model names and FMI version; ValueError if they were
    built from other sources than the row's (their instantiation tokens differ)."""
    fmus = []
    for model, token in ((spec.controller, spec.controller_token), (spec.plant, spec.plant_token)):
        fmu = resolve_fmu(model, spec.fmi_version, fmu_dir)
        info = fmu_info(fmu)
        if info.token != token:
            raise ValueError(f"{fmu} was built from other sources than the FMU of run {run_id} "
                             f"(token {info.token} != {token}): rebuild the FMUs of that run")
        fmus.append(fmu)
    return fmus
