"""User paths through the controller FMUs: every controller against the Python
reference on random paths of every form, stepped so that the committed hint of the windowed
projection and the lap count are exercised; the paper path written as a document; the
refusals; strings of any length; and the closed loop on random admissible paths.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conftest import FMI_VERSIONS, fmu_path
from cosim.engine.fmus import Fmu, FmuError
from cosim.engine.master import run_closed_loop
from cosim.experiments.metrics import settling_time
from cosim.experiments.scenarios import PAPER_INITIAL_ERRORS, controller_parameters, initial_pose, plant_parameters
from ism_controller.baselines import SosmReference, balluchi_outputs, fosm_outputs, lqdg_outputs
from ism_controller.control_law import ism_outputs
from ism_controller.design import R_low as design_R_low
from ism_controller.paths import BUILTIN_DOCUMENTS, PathTracker, parse_path, random_path_document

R_LOW = design_R_low(0.8, 0.182, 1.0)  # IsmController's default design (the paper's)
CONTROLLERS = ("IsmController", "BalluchiController", "FosmController", "SosmController",
               "LqdgController")
ISM_DESIGN = dict(R=0.8, v=0.8, q=0.59, phi=0.0, p=0.182, d1_bar=0.1, d2_bar=0.1, y_R_d=1.0)
# A figure eight: two 270 deg arcs joined by lines that cross at the origin, where the global
# nearest point jumps between the branches and the windowed one must not.
FIGURE_EIGHT = json.dumps({"start": [0, 0, 45], "closed": True, "segments": [
    {"line": 2}, {"arc": [2, 270]}, {"line": 4}, {"arc": [2, -270]}, {"line": 2}]})


def _documents():
    rng = np.random.default_rng(8)
    docs = [random_path_document(rng, R_LOW, form=form, closed=closed, n_segments=10)
            for form in ("segments", "waypoints", "poses") for closed in (False, True)]
    return docs + [FIGURE_EIGHT]


DOCUMENTS = _documents()


def _walk(path, rng, h):
    """Poses along the path in order: the arc length advances by 0.02-0.4 m a step (now and
    then back a little, or a jump), off the path by up to 0.8 m, heading within 1 rad of the
    path's (sometimes anything). Closed paths are walked over 2.3 laps."""
    end = path.length * (2.3 if path.closed else 1.0) + (0.0 if path.closed else 0.6)
    s = -0.5 if not path.closed else 0.0
    poses = []
    while s < end and len(poses) < 1000:
        x, y, heading, _ = path.evaluate(s if path.closed else min(max(s, 0.0), path.length))
        offset = rng.uniform(-0.8, 0.8)
        turn = rng.uniform(-1.0, 1.0) if rng.random() < 0.9 else rng.uniform(-math.pi, math.pi)
        poses.append((x - offset * math.sin(heading), y + offset * math.cos(heading), heading + turn))
        r = rng.random()
        s += rng.uniform(-0.15, 0.0) if r < 0.1 else (rng.uniform(-2.0, 3.0) if r < 0.12
                                                       else rng.uniform(0.02, 0.4))
    return poses


def _reference(model, tracked, params):
    """The Python reference of `model` on the tracker (the FMU's windowed projection from its
    committed state): f(x, y, theta, t)."""
    if model == "IsmController":
        return lambda x, y, th, t: ism_outputs(x, y, th, tracked, **params)
    if model == "BalluchiController":
        return lambda x, y, th, t: balluchi_outputs(x, y, th, tracked, R=0.8, v=0.8)
    if model == "LqdgController":
        return lambda x, y, th, t: lqdg_outputs(x, y, th, tracked)
    if model == "FosmController":
        return lambda x, y, th, t: fosm_outputs(x, y, th, t, tracked)
    sosm = SosmReference(tracked)
    state = {"t": 0.0}

    def sosm_outputs(x, y, th, t):
        if t > state["t"]:
            sosm.step(t - state["t"])  # the FMU advanced its integrals over the step just taken
            state["t"] = t
        return sosm.outputs(x, y, th, t)
    return sosm_outputs


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("model", CONTROLLERS)
def test_every_output_matches_the_reference_on_random_paths_with_steps(fmu_dir, model, version):
    """Random paths of every form (open and closed) and a figure eight, walked with doSteps:
    every output equals the Python reference driven by the same committed projection (1e-12),
    the lap count included; on the figure eight the windowed projection keeps to its branch
    where the global nearest point is on the other one."""
    rng = np.random.default_rng(CONTROLLERS.index(model) + 10 * version)
    h = 0.05
    branch_kept = 0
    for doc in DOCUMENTS:
        path = parse_path(doc, R_low=R_LOW if model == "IsmController" else 0.8)
        tracker = PathTracker(path)
        reference = _reference(model, tracker, ISM_DESIGN)
        laps_seen = set()
        with Fmu(fmu_path(fmu_dir, model, version)) as fmu:
            fmu.setup()
            fmu.set(path=doc)
            fmu.exit_init()
            names = list(fmu.output_names)
            t = 0.0  # the FMU's own time: currentCommunicationPoint + h after each step
            for k, (x, y, theta) in enumerate(_walk(path, rng, h)):
                fmu.set(x=x, y=y, theta=theta)
                got = fmu.get(names)
                want = reference(x, y, theta, t)
                pr = tracker.project(x, y)
                assert set(got) == set(want)
                for name in names:
                    if isinstance(want[name], (bool, np.bool_)) or name == "laps":
                        assert got[name] == want[name], (name, k, doc[:60])
                    else:
                        assert got[name] == pytest.approx(want[name], rel=1e-12, abs=1e-12), \
                            (name, k, doc[:60])
                laps_seen.add(got["laps"])
                if doc == FIGURE_EIGHT and path.project(x, y).index != pr.index:
                    branch_kept += abs(path.project(x, y).s - pr.s) > 1.0
                fmu.do_step(k * h, h)
                t = k * h + h
                tracker.commit(pr)
        if path.closed:
            assert {1, 2} <= laps_seen, doc[:60]  # the walk went round at least twice
        else:
            assert laps_seen == {0}
    assert branch_kept > 0


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_the_paper_path_as_a_document_gives_the_builtin_trajectories_exactly(fmu_dir, version):
    """The built-in name is its document, parsed by the same code: every recorded signal of the
    closed loop is identical (==), also for the document written with other white space and
    other spellings of the same numbers."""
    document = BUILTIN_DOCUMENTS["paper"]
    respelled = ('\n { "segments" : [ {"arc":[2.0, 1.8e2]}, {"line":4e0},{"arc":[20e-1,-180]}],'
                 '"start":[0.0,4,180.00] }\t')
    controller = fmu_path(fmu_dir, "IsmController", version)
    plant = fmu_path(fmu_dir, "DubinsPlant", version)
    pose = initial_pose(*PAPER_INITIAL_ERRORS[0])
    runs = [run_closed_loop(controller, plant, h=1e-3, t_end=40.0,
                            controller_params=controller_parameters(path_name=p),
                            plant_params=plant_parameters(pose, disturbance="random", seed=4))
            for p in ("paper", document, respelled)]
    assert runs[0].meta["stopped_by"] == "path_done"
    for other in runs[1:]:
        assert np.array_equal(other.time, runs[0].time)
        for name in runs[0].keys():
            assert np.array_equal(other[name], runs[0][name]), name


def _refused(fmu_dir, model, version, **params) -> str:
    with Fmu(fmu_path(fmu_dir, model, version)) as fmu:
        fmu.setup()
        fmu.set(**params)
        with pytest.raises(FmuError) as info:
            fmu.exit_init()
        assert fmu.state == "error"
        return str(info.value)


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_refusals_are_error_statuses_with_the_messages_of_the_spec(fmu_dir, version):
    tight = json.dumps({"start": [0, 0, 0], "segments": [{"line": 2}, {"arc": [0.9, 90]},
                                                           {"arc": [0.9, -90]}]})
    msg = _refused(fmu_dir, "IsmController", version, path=tight)
    assert ("eq. (10) minimum path radius violated: segment 1 has |R_hat| = 0.9 m, below "
            "R_low = 1.15599 m (R = 0.8, p = 0.182, (y/R)_d = 1)") in msg
    msg = _refused(fmu_dir, "BalluchiController", version, path=tight, R=1.0)
    assert "segment 1 has |R_hat| = 0.9 m, below R_low = 1 m" in msg
    cases = [
        ({"start": [0, 0, 0], "segments": [{"line": 1}, {"arc": [1, 90]}], "closed": True},
         "Invalid path parameter: path: closed is true but the path ends 2.23607 m and 90 deg "
         "from its start"),
        ({"waypoints": [[0, 0], [2, 0], [2, 1], [4, 1]], "radius": 2.0},
         "Invalid path parameter: path: leg 1 (waypoints[1] to waypoints[2]) is 1 m long but its "
         "fillets need 4 m"),
        ({"start": [0, 0, 0], "segments": [{"arc": [1, 90], "line": 2}]},
         "Invalid path parameter: path: segments[0]: expected exactly one key, 'line' or 'arc'"),
    ]
    for model in CONTROLLERS:
        for doc, message in cases:
            assert message in _refused(fmu_dir, model, version, path=json.dumps(doc)), model
        msg = _refused(fmu_dir, model, version, path='{"start": [0, 0, 0], "segments": [{"line": 1]}')
        assert "Invalid path parameter: path: malformed JSON at character 45: " in msg, model


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_tightest_admissible_path_and_a_1000_segment_document_are_accepted(fmu_dir, version):
    """"radius": "R_low" gives a path at eq. (10)'s bound, which IsmController accepts; a
    1000-segment document (tens of kilobytes in the string parameter) is held and tracked."""
    rng = np.random.default_rng(1000)
    tight = json.dumps({"poses": [[0, 0, 0], [6, 3, 90], [0, 6, 180]], "radius": "R_low"})
    assert parse_path(tight, R_low=R_LOW).min_radius == R_LOW
    segments = []
    for i in range(1000):
        segments.append({"line": float(rng.uniform(0.05, 0.3))} if i % 2 else
                        {"arc": [float(rng.uniform(2.0, 6.0)), float(rng.choice([-1, 1]) * rng.uniform(2, 8))]})
    long_doc = json.dumps({"start": [1, 2, 30], "segments": segments})
    assert len(long_doc) > 20000
    for doc in (tight, long_doc):
        path = parse_path(doc, R_low=R_LOW)
        with Fmu(fmu_path(fmu_dir, "IsmController", version)) as fmu:
            fmu.setup()
            fmu.set(path=doc)
            fmu.exit_init()
            assert fmu.get("path") == doc
            assert fmu.get("path_length") == pytest.approx(path.length, rel=1e-12)
            x, y, th, _ = path.evaluate(path.length / 2)
            fmu.set(x=x, y=y, theta=th)
            assert fmu.get("s") == pytest.approx(path.length / 2, rel=1e-9)
            fmu.do_step(0.0, 1e-3)


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_a_changed_path_parameter_rebuilds_the_path_and_reset_restores_the_default(fmu_dir, version):
    with Fmu(fmu_path(fmu_dir, "FosmController", version)) as fmu:
        fmu.setup()
        assert fmu.get("path_length") == pytest.approx(4 * math.pi + 4)  # paper, set up now
        fmu.set(path="straight")
        assert fmu.get("path_length") == 20.0
        fmu.set(path=FIGURE_EIGHT)
        assert fmu.get("path_length") == pytest.approx(8 + 6 * math.pi)
        fmu._slave.reset()  # back to Instantiated with the start values; the path is freed
        fmu._slave.enterInitializationMode()
        assert fmu.get("path") == "paper"
        assert fmu.get("path_length") == pytest.approx(4 * math.pi + 4)


def _many_segment_circuit(n_per_arc: int) -> str:
    """A closed stadium circuit whose two 180 deg arcs (radius 2.5) are each written as
    n_per_arc arcs and whose straights are written as 20 lines each: several hundred segments
    on a path of about 36 m."""
    arcs = [{"arc": [2.5, 180.0 / n_per_arc]}] * n_per_arc
    lines = [{"line": 10.0 / 20}] * 20
    return json.dumps({"start": [0, 0, 0], "closed": True, "segments": lines + arcs + lines + arcs})


def _closed_loop_paths():
    rng = np.random.default_rng(20)
    docs = []
    for i in range(18):
        form = ("segments", "waypoints", "poses")[i % 3]
        closed = i % 6 >= 3
        docs.append(random_path_document(rng, R_LOW, form=form, closed=closed, n_segments=10))
    docs.append(_many_segment_circuit(200))  # 440 segments
    docs.append(json.dumps({"waypoints": [[0, 0], [6, 0], [6, 5], [0, 5]], "radius": "R_low",
                            "closed": True}))  # the tightest closed circuit, run over 2 laps
    return docs


CLOSED_LOOP_PATHS = _closed_loop_paths()


@pytest.mark.parametrize("index", range(len(CLOSED_LOOP_PATHS)))
def test_closed_loop_converges_and_stays_in_S_on_random_admissible_paths(fmu_dir, index):
    """From the paper's four initial errors at s = 0 (h = 2e-3, no disturbance): S is never
    left, the error settles (0.02 m, 2 deg) within the first half of the run, and on closed
    paths the lap count changes by one each time s wraps (two laps on the last path)."""
    doc = CLOSED_LOOP_PATHS[index]
    path = parse_path(doc, R_low=R_LOW)
    assert path.min_radius >= R_LOW - 1e-12
    laps_wanted = 2 if index == len(CLOSED_LOOP_PATHS) - 1 else 1
    t_end = (laps_wanted + 0.2) * path.length / 0.8 if path.closed else 3 * path.length / 0.8
    controller = fmu_path(fmu_dir, "IsmController", 2)
    plant = fmu_path(fmu_dir, "DubinsPlant", 2)
    for error in PAPER_INITIAL_ERRORS:
        result = run_closed_loop(controller, plant, h=2e-3, t_end=t_end,
                                 controller_params=controller_parameters(path_name=doc),
                                 plant_params=plant_parameters(initial_pose(*error, path=doc),
                                                               disturbance="none"))
        assert result["controller.in_S"].all(), error
        t, y_t, th_t = result.time, result["controller.y_tilde"], result["controller.theta_tilde"]
        t_settle = settling_time(t, y_t, th_t)
        assert t_settle < 0.5 * t[-1], error
        late = t > t_settle
        assert np.max(np.abs(y_t[late])) <= 0.02 and np.max(np.abs(th_t[late])) <= math.radians(2)
        laps, s = result["controller.laps"], result["controller.s"]
        if path.closed:
            assert result.meta["stopped_by"] == "t_end" and not result["controller.path_done"].any()
            # +1 where s wraps forward, -1 where it wraps back (just behind s = 0 at the start)
            ds = np.diff(s)
            counted = np.concatenate([[0], np.cumsum((ds < -path.length / 2).astype(int)
                                                     - (ds > path.length / 2).astype(int))])
            assert np.array_equal(laps, counted), error
            # a start just behind s = 0 (s near the length) crosses the start once more
            assert laps[-1] == laps_wanted + (s[0] > path.length / 2), error
        else:
            assert result.meta["stopped_by"] == "path_done" and not laps.any()


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("model", CONTROLLERS)
def test_projection_is_finite_at_the_corners_of_the_input_range(fmu_dir, model, version):
    """Poses at the corners of the declared input range (|x|, |y| <= 1e7 m; beyond it the
    framework refuses the value, tests/fmus/test_bad_input.py): the global and windowed searches give
    finite outputs equal to the Python tracker's, and the next ordinary pose is projected as
    usual."""
    path = parse_path(FIGURE_EIGHT)
    tracker = PathTracker(path)
    with Fmu(fmu_path(fmu_dir, model, version)) as fmu:
        fmu.setup()
        fmu.set(path=FIGURE_EIGHT)
        fmu.exit_init()
        for k, (x, y) in enumerate([(1e7, -1e7), (-1e7, 1e7), (0.3, 0.1), (1e7, 1e7)]):
            fmu.set(x=x, y=y, theta=0.5)
            got = fmu.get(["s", "y_tilde", "theta_tilde", "laps", "path_length"])
            pr = tracker.project(x, y)
            y_tilde, theta_tilde, s, _ = tracker.errors_at(pr, x, y, 0.5)
            assert all(math.isfinite(v) for v in got.values()), got
            assert (got["s"], got["y_tilde"], got["theta_tilde"]) == (s, y_tilde, theta_tilde)
            assert got["laps"] == tracker.laps_for(pr)
            fmu.do_step(k * 0.01, 0.01)
            tracker.commit(pr)
