"""Shared fixtures: the FMUs are built once per test session from the current sources."""
from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

MODELS = ("IsmController", "DubinsPlant", "BalluchiController", "FosmController", "SosmController",
          "LqdgController")
FMI_VERSIONS = (2, 3)


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    """Root holding fmi2/<Model>.fmu and fmi3/<Model>.fmu, freshly built (a few seconds), so a
    test never runs against FMUs left over from older sources."""
    import build_fmu

    from cosim import native

    out = tmp_path_factory.mktemp("fmu")
    assert build_fmu.main(["--out", str(out), "--work", str(out / "work"),
                           "--native-dir", str(out / "native")]) == 0
    # run_closed_loop (engine "auto") uses the native stepper built just now, not the one in
    # the package folder (cosim/data/native/, cosim.locate)
    os.environ[native.ENV_LIBRARY] = str(out / "native" / native.library_filename())
    return out


def fmu_path(root: Path, model: str, version: int) -> Path:
    return root / f"fmi{version}" / f"{model}.fmu"
