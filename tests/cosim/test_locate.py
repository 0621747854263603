"""FMU and native-library lookup (cosim/engine/locate.py): an explicit folder wins, else what the
package ships; a failed lookup names what is missing and how to build it."""
from __future__ import annotations

from pathlib import Path

import pytest
from conftest import FMI_VERSIONS, MODELS, fmu_path

from cosim.engine import locate
from cosim.cli import main
from cosim.engine.locate import FmuNotFoundError


@pytest.fixture
def shipped(monkeypatch, tmp_path):
    """Point the package's FMU folder somewhere (an empty folder unless told otherwise)."""
    def point(root: Path) -> Path:
        monkeypatch.setattr(locate, "SHIPPED_FMUS", root)
        return root
    point(tmp_path / "no-fmus-shipped")
    return point


def test_without_fmu_dir_the_shipped_fmus_are_used(fmu_dir, shipped):
    shipped(fmu_dir)
    assert locate.fmu_files(["IsmController", "DubinsPlant"], 3) == (
        fmu_path(fmu_dir, "IsmController", 3), fmu_path(fmu_dir, "DubinsPlant", 3))
    assert locate.fmu_root() == fmu_dir


def test_an_explicit_fmu_dir_wins_over_the_shipped_fmus(fmu_dir, shipped, tmp_path):
    shipped(fmu_dir)
    other = tmp_path / "other"
    (other / "fmi2").mkdir(parents=True)
    (other / "fmi2" / "IsmController.fmu").write_bytes(fmu_path(fmu_dir, "IsmController", 2).read_bytes())
    assert locate.fmu_file("IsmController", 2, other) == other / "fmi2" / "IsmController.fmu"
    with pytest.raises(FmuNotFoundError, match="DubinsPlant.fmu"):  # no fallback to the shipped one
        locate.fmu_file("DubinsPlant", 2, other)


def test_missing_shipped_fmus_are_named_with_how_to_build_them(shipped):
    with pytest.raises(FmuNotFoundError) as e:
        locate.fmu_files(["IsmController", "DubinsPlant"], 2)
    msg = str(e.value)
    assert "no-fmus-shipped/fmi2/IsmController.fmu" in msg and "fmi2/DubinsPlant.fmu" in msg
    assert "pip install ." in msg and "python build_fmu.py" in msg and "--fmu-dir" in msg


def test_missing_fmus_in_an_explicit_folder_say_how_to_build_there(tmp_path):
    with pytest.raises(FmuNotFoundError) as e:
        locate.fmu_file("SosmController", 3, tmp_path / "mine")
    assert f"{tmp_path / 'mine' / 'fmi3' / 'SosmController.fmu'}" in str(e.value)
    assert f"python build_fmu.py --out {tmp_path / 'mine'}" in str(e.value)


def test_bad_fmi_version_is_a_value_error(fmu_dir):
    with pytest.raises(ValueError, match="fmi_version must be 2 or 3"):
        locate.fmu_file("IsmController", 1, fmu_dir)


def test_resolve_fmu_takes_a_path_or_a_model_name(fmu_dir, tmp_path):
    path = fmu_path(fmu_dir, "FosmController", 2)
    assert locate.resolve_fmu(str(path), 3, tmp_path) == path  # a path ignores the folder
    assert locate.resolve_fmu("FosmController", 3, fmu_dir) == fmu_path(fmu_dir, "FosmController", 3)
    with pytest.raises(FmuNotFoundError, match="gone.fmu"):
        locate.resolve_fmu(tmp_path / "gone.fmu", 2, fmu_dir)


def test_native_library_environment_variable_wins_over_the_shipped_one(monkeypatch, tmp_path):
    monkeypatch.setenv(locate.ENV_LIBRARY, str(tmp_path / "lib.so"))
    assert locate.native_library() == tmp_path / "lib.so"
    monkeypatch.delenv(locate.ENV_LIBRARY)
    assert locate.native_library() == locate.SHIPPED_NATIVE / locate.library_filename()
    assert locate.SHIPPED_NATIVE.parent == locate.SHIPPED_FMUS.parent == locate.PACKAGE_DATA


def test_fmus_command_copies_every_shipped_fmu(fmu_dir, shipped, tmp_path, capsys):
    shipped(fmu_dir)
    out = tmp_path / "out"
    assert main(["fmus", "--out", str(out)]) == 0
    expected = {p.relative_to(fmu_dir).as_posix() for p in fmu_dir.glob("fmi[23]/*.fmu")}
    assert {f"fmi{v}/{m}.fmu" for v in FMI_VERSIONS for m in MODELS} <= expected
    written = {p.relative_to(out).as_posix() for p in out.rglob("*.fmu")}
    assert written == expected
    for name in expected:
        assert (out / name).read_bytes() == (fmu_dir / name).read_bytes()
    assert capsys.readouterr().out.count("wrote ") == len(expected)


def test_fmus_command_without_shipped_fmus_exits_2_saying_how_to_build(shipped, tmp_path, capsys):
    assert main(["fmus", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "no FMUs in" in err and "python build_fmu.py" in err
    assert not (tmp_path / "out").exists()


def test_run_without_fmu_dir_co_simulates_the_shipped_fmus(fmu_dir, shipped, tmp_path, capsys):
    shipped(fmu_dir)
    assert main(["run", "--fmi-version", "3", "--h", "0.05", "--t-end", "0.5", "--no-plot",
                 "--out", str(tmp_path / "run")]) == 0
    assert "10 steps, stopped by t_end" in capsys.readouterr().out
