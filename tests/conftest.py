"""Shared fixtures: the FMUs are built once per test session from the current sources."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

MODELS = ("IsmController", "DubinsPlant")
FMI_VERSIONS = (2, 3)


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    """Root holding fmi2/<Model>.fmu and fmi3/<Model>.fmu, freshly built (a few seconds), so a
    test never runs against FMUs left over from older sources."""
    import build_fmu

    out = tmp_path_factory.mktemp("fmu")
    assert build_fmu.main(["--out", str(out), "--work", str(out / "work")]) == 0
    return out


def fmu_path(root: Path, model: str, version: int) -> Path:
    return root / f"fmi{version}" / f"{model}.fmu"
