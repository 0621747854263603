"""``ism-cosim path plan|show`` and ``--path NAME|FILE.json`` (docs/manual/your-vehicle.md, "Your own path")."""

import json

import numpy as np
import pandas as pd
import pytest

from cosim.cli import main
from cosim.experiments.scenarios import controller_parameters, default_t_end, initial_pose, resolve_path
from ism_controller.design import DesignParameters, R_low
from ism_controller.paths import DEG, parse_path, random_path_document, wrap_angle


def test_path_plan_writes_a_segments_document(tmp_path, capsys):
    out = tmp_path / "plan.json"
    rc = main(["path", "plan", "--poses", "0,0,0; 10,0,90; 4,6,180", "--radius", "1.5",
               "--out", str(out)])
    assert rc == 0
    text = capsys.readouterr().out
    assert text.count("leg ") == 2 and "poses[0] -> poses[1]" in text
    words = [line.split(": ")[2].split(",")[0] for line in text.splitlines() if "leg " in line]
    from ism_controller.dubins import WORDS

    assert all(w in WORDS for w in words)
    doc = json.loads(out.read_text())
    assert set(doc) == {"start", "segments"}
    p = parse_path(out.read_text())
    end = p.segments[-1].end()
    assert (end[0], end[1]) == pytest.approx((4.0, 6.0), abs=1e-9)
    assert abs(wrap_angle(end[2] - 180 * DEG)) < 1e-9
    # the file is the same path as the poses document
    q = parse_path(json.dumps({"poses": [[0, 0, 0], [10, 0, 90], [4, 6, 180]], "radius": 1.5}))
    assert p.length == pytest.approx(q.length, rel=1e-12)
    assert f"length {q.length:.6g} m" in text


def test_path_plan_R_low_uses_the_design(tmp_path, capsys):
    out = tmp_path / "tight.json"
    rc = main(["path", "plan", "--poses", "0,0,0;6,6,90;0,10,180", "--radius", "R_low",
               "--R", "0.5", "--out", str(out), "--closed"])
    assert rc == 0
    p = parse_path(out.read_text())
    r_low = R_low(0.5, DesignParameters().p, 1.0)
    assert p.closed and p.min_radius == pytest.approx(r_low, rel=1e-12)
    assert "eq. (10)" in capsys.readouterr().out


def test_path_plan_refuses_bad_poses(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(["path", "plan", "--poses", "0,0;1,1,0", "--radius", "1", "--out", str(tmp_path / "x")])
    assert e.value.code == 2
    assert "is not 'x,y,heading_deg'" in capsys.readouterr().err
    rc = main(["path", "plan", "--poses", "0,0,0;0,0,0", "--radius", "1", "--out", str(tmp_path / "x")])
    assert rc == 2 and "path: poses[1]: equals poses[0]" in capsys.readouterr().err


def test_path_show_draws_and_checks_eq_10(tmp_path, capsys):
    f = tmp_path / "w.json"
    f.write_text('{"waypoints": [[0, 0], [6, 0], [6, 5], [1, 5]], "radius": 1.0}')
    out = tmp_path / "w.png"
    assert main(["path", "show", str(f), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    # radius 1 < R_low = 1.156 of the paper's design: the fillets fail eq. (10)
    assert "segment 1 has |R_hat| = 1 m, below R_low = 1.15599 m" in text
    assert out.stat().st_size > 10_000
    assert main(["path", "show", "paper", "--out", str(tmp_path / "paper.png")]) == 0
    assert "eq. (10) holds" in capsys.readouterr().out


def test_missing_file_and_bad_document_exit_2(tmp_path, capsys):
    for argv in (["run", "--path", str(tmp_path / "none.json")],
                 ["path", "show", str(tmp_path / "none.json"), "--out", str(tmp_path / "o.png")],
                 ["compare", "--path", "nowhere"]):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 2
    err = capsys.readouterr().err
    assert "path file not found" in err and "unknown path 'nowhere'" in err
    bad = tmp_path / "bad.json"
    bad.write_text('{"start": [0, 0, 0], "segments": [{"arc": [-1, 90]}]}')
    # the document is judged with the command's design, before any run or output folder
    assert main(["paper", "--path", str(bad), "--out", str(tmp_path / "p")]) == 1
    assert "path: segments[0].arc: radius must be > 0, got -1" in capsys.readouterr().err
    assert main(["study", "step-size", "--path", str(bad), "--out", str(tmp_path / "s")]) == 1
    assert "path: segments[0].arc" in capsys.readouterr().err
    assert not (tmp_path / "p").exists() and not (tmp_path / "s").exists()


def test_initial_pose_on_a_random_path_gives_the_requested_errors():
    rng = np.random.default_rng(17)
    for form in ("segments", "waypoints", "poses"):
        for closed in (False, True):
            doc = random_path_document(rng, 1.2, form=form, closed=closed)
            p = parse_path(doc)
            for y0, th0 in ((-0.5, 0.5), (0.5, -0.5), (0.3, 0.2)):
                pose = initial_pose(y0, th0, path=doc)
                assert pose == initial_pose(y0, th0, path=p)
                y_t, th_t, s, _ = p.frenet_errors(*pose)
                assert y_t == pytest.approx(y0, abs=1e-12) and th_t == pytest.approx(th0, abs=1e-12)
                assert min(s, p.length - s) == pytest.approx(0.0, abs=1e-9)


def test_documents_pass_inline_and_closed_paths_run_three_laps():
    doc = '{"waypoints": [[0, 0], [8, 0], [8, 6], [0, 6]], "radius": "R_low", "closed": true}'
    d = DesignParameters()
    assert controller_parameters(d, 0.0, doc)["path"] == doc
    p = resolve_path(doc, d)
    assert p.min_radius == pytest.approx(R_low(d.R, d.p, d.y_R_d))
    assert default_t_end(doc, d) == pytest.approx(3 * p.length / d.v)
    assert controller_parameters(d, 0.0, p)["path"].startswith('{"start"')


def test_run_with_a_path_file(fmu_dir, tmp_path, capsys):
    f = tmp_path / "square.json"
    f.write_text('{"waypoints": [[0, 0], [6, 0], [6, 5], [0, 5]], "radius": 1.6, "closed": true}')
    out_csv = tmp_path / "run.csv"
    rc = main(["run", "--fmu-dir", str(fmu_dir), "--h", "0.01", "--path", str(f),
               "--y-tilde0", "0.3", "--theta-tilde0-deg", "10", "--out", str(out_csv)])
    assert rc == 0, capsys.readouterr().err
    text = capsys.readouterr().out
    assert "stopped by t_end" in text   # a closed path never ends: three laps
    df = pd.read_csv(out_csv)
    p = parse_path(f.read_text())
    assert df["time"].iloc[-1] == pytest.approx(3 * p.length / 0.8, abs=0.011)
    assert df["controller.y_tilde"].iloc[0] == pytest.approx(0.3, abs=1e-12)
    assert df["controller.path_length"].iloc[0] == pytest.approx(p.length, rel=1e-12)
    laps = df["controller.laps"].to_numpy()
    assert laps[0] == 0 and np.all(np.diff(laps) >= 0) and laps[-1] in (2, 3)  # about 3 laps
    # every lap is counted where s wraps from about L back to 0
    s = df["controller.s"].to_numpy()
    wraps = np.flatnonzero(np.diff(laps))
    assert np.all(s[wraps] > 0.9 * p.length) and np.all(s[wraps + 1] < 0.1 * p.length)
    assert not df["controller.path_done"].any()
    assert df["controller.in_S"].all()
    assert abs(df["controller.y_tilde"].iloc[-1]) < 0.05


def test_manual_your_own_path_examples(fmu_dir):
    import re

    from conftest import ROOT

    text = (ROOT / "docs" / "manual" / "your-vehicle.md").read_text()
    section = text.split("## Your own path", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```json\n(.*?)```", section, re.S)
    assert len(blocks) == 3
    files = {f.name: f.read_text() for f in (ROOT / "examples" / "paths").glob("*.json")}
    for block in blocks:   # each example of the page is an example file, and a valid path
        assert any(json.loads(block) == json.loads(t) for t in files.values()), block
        parse_path(block, R_low=R_low(0.8, 0.182, 1.0))
    snippet = re.search(r"\*\*In fmpy\*\*.*?```python\n(.*?)```", section, re.S).group(1)
    ns = {}
    # the snippet's FMU folder is the one `ism-cosim fmus --out fmus` writes
    exec(snippet.replace('"fmus/', f'"{fmu_dir.as_posix()}/')
         .replace('open("examples/', f'open("{(ROOT / "examples").as_posix()}/'), ns)
    assert ns["result"]["y_tilde"][-1] == pytest.approx(0.4, abs=1e-12)
    assert ns["result"]["time"][-1] == pytest.approx(0.1)  # the snippet's stop_time is applied
    p = parse_path(files["waypoints.json"], R_low=R_low(0.8, 0.182, 1.0))
    assert ns["result"]["path_length"][-1] == pytest.approx(p.length, rel=1e-12)
