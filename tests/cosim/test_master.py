"""Master algorithm (docs/design.md, "Master") and the Fmu wrapper, against the built FMUs.

The FMUs come from the session fixture ``fmu_dir`` in conftest.py (built once from the current
sources).  Runs are short (t_end of a few seconds, h >= 1e-2) to keep the suite fast.
"""

import math
import tempfile

import numpy as np
import pytest

from cosim.engine.fmus import Fmu, FmuError, UnknownVariableError
from cosim.engine.master import run_closed_loop
from cosim.experiments.scenarios import (
    PAPER_INITIAL_ERRORS,
    controller_parameters,
    initial_pose,
    plant_parameters,
    run_scenario,
)

CONTROLLER_OUTPUTS = ("omega", "v_cmd", "sigma", "y_tilde", "theta_tilde", "s", "in_S", "path_done",
                      "path_length", "laps")
PLANT_OUTPUTS = ("x", "y", "theta", "d1", "d2", "omega_applied", "v_applied", "d_clamped",
                 "omega_lag", "x_meas", "y_meas", "theta_meas")


def fmus(root, version):
    return (root / f"fmi{version}" / "IsmController.fmu", root / f"fmi{version}" / "DubinsPlant.fmu")


def params(y0=-0.5, th0=math.radians(30.0), disturbance="random", seed=0):
    pose = initial_pose(y0, th0)
    return controller_parameters(), plant_parameters(pose, disturbance=disturbance, seed=seed)


def run(fmu_dir, version=2, h=0.01, t_end=2.0, **kw):
    cp, pp = params()
    kw.setdefault("controller_params", cp)
    kw.setdefault("plant_params", pp)
    return run_closed_loop(*fmus(fmu_dir, version), h=h, t_end=t_end, **kw)


# --- time grid, stopping, recording ----------------------------------------------------------
@pytest.mark.parametrize("t0", [0.0, 0.25])
def test_time_grid_is_t0_plus_k_h_from_an_integer_counter(fmu_dir, t0):
    h = 0.01
    res = run(fmu_dir, h=h, t0=t0, t_end=t0 + 0.5)
    k = np.arange(51)
    assert np.array_equal(res.step, k)
    assert np.array_equal(res.time, t0 + k * h)  # bitwise: never accumulated
    assert res.meta["steps"] == 50 and res.meta["stopped_by"] == "t_end"
    assert res.meta["t_final"] == res.time[-1]


def test_stop_at_t_end_counts_steps_without_rounding_drift(fmu_dir):
    # 0.3 / 0.1 = 2.9999999999999996: still 3 steps, final sample at t = 3*0.1
    assert run(fmu_dir, h=0.1, t_end=0.3).meta["steps"] == 3
    # a t_end between grid points ends at the first grid point at or after it
    res = run(fmu_dir, h=0.01, t_end=0.505)
    assert res.meta["steps"] == 51 and res.time[-1] == 51 * 0.01


def test_record_every_keeps_every_nth_step_and_the_final_one(fmu_dir):
    full = run(fmu_dir, h=0.01, t_end=1.0)
    sparse = run(fmu_dir, h=0.01, t_end=1.0, record_every=7)
    expected_steps = np.r_[np.arange(0, 100, 7), 100]
    assert np.array_equal(sparse.step, expected_steps)
    for key in full.keys():
        assert np.array_equal(sparse[key], full[key][expected_steps]), key


def test_path_done_stops_the_run_and_that_sample_is_recorded(fmu_dir):
    res = run(fmu_dir, h=0.05, t_end=60.0)
    done = res["controller.path_done"]
    assert res.meta["stopped_by"] == "path_done"
    assert done[-1] and not done[:-1].any()
    assert res["controller.s"][-1] >= 4 * math.pi + 4 - 1e-9
    assert res.time[-1] < 30.0  # the path takes about 21 s at 0.8 m/s
    # without the stop the run goes on to t_end, past the path end
    res2 = run(fmu_dir, h=0.05, t_end=res.time[-1] + 1.0, stop_on_path_done=False)
    assert res2.meta["stopped_by"] == "t_end"
    assert res2["controller.path_done"][-1] and len(res2) == len(res) + 20


# --- orderings --------------------------------------------------------------------------------
def controller_law(fmu_path, cp, x, y, theta):
    """Controller outputs for given inputs, from a separate instance of the same FMU (the
    outputs are direct feedthrough, so no step is needed)."""
    out = {n: [] for n in CONTROLLER_OUTPUTS}
    with Fmu(fmu_path, "probe") as probe:
        probe.setup(0.0)
        probe.set_values(cp)
        probe.exit_init()
        for xi, yi, ti in zip(x, y, theta):
            probe.set(x=xi, y=yi, theta=ti)
            for n, v in probe.get(CONTROLLER_OUTPUTS).items():
                out[n].append(v)
    return {n: np.array(v) for n, v in out.items()}


def test_gauss_seidel_has_no_delay_and_jacobi_one_step(fmu_dir):
    h, t_end = 0.02, 2.0
    ctrl_path = fmus(fmu_dir, 2)[0]
    cp, _ = params()
    gs = run(fmu_dir, h=h, t_end=t_end, ordering="gauss-seidel")
    ja = run(fmu_dir, h=h, t_end=t_end, ordering="jacobi")
    assert gs.meta["ordering"] == "gauss-seidel" and ja.meta["ordering"] == "jacobi"

    def law(res):
        return controller_law(ctrl_path, cp, res["plant.x"], res["plant.y"], res["plant.theta"])

    gs_law, ja_law = law(gs), law(ja)
    # Gauss-Seidel: the controller output at t_k is the law of the plant at t_k.
    for n in ("omega", "sigma", "y_tilde", "theta_tilde"):
        assert np.array_equal(gs[f"controller.{n}"], gs_law[n]), n
    # Jacobi: the controller output at t_k is the law of the plant at t_k-1 (t_0 at k = 0).
    for n in ("omega", "sigma", "y_tilde", "theta_tilde"):
        assert np.array_equal(ja[f"controller.{n}"][1:], ja_law[n][:-1]), n
        assert ja[f"controller.{n}"][0] == ja_law[n][0]
    # ... and not the law of the plant at t_k (so the check above can fail)
    assert not np.array_equal(ja["controller.sigma"][1:], ja_law["sigma"][1:])
    # In both orderings the plant holds over [t_k-1, t_k) the command read at t_k-1, so its
    # applied input at t_k is the (saturated) controller omega of step k-1.
    for res in (gs, ja):
        v_a = res["plant.v_applied"][1:]
        cmd = np.clip(res["controller.omega"][:-1], -v_a / 0.8, v_a / 0.8)
        assert np.array_equal(res["plant.omega_applied"][1:], cmd)
    # Same start, different trajectories: one step of delay changes the closed loop.
    assert gs["plant.x"][1] == ja["plant.x"][1]
    assert np.max(np.abs(gs["plant.y"] - ja["plant.y"])) > 1e-6


def test_initialisation_makes_the_first_sample_consistent(fmu_dir):
    y0, th0 = PAPER_INITIAL_ERRORS[1]
    c, p = fmus(fmu_dir, 2)
    res = run_scenario(c, p, y0, th0, h=0.01, t_end=0.1)
    x0, yy0, theta0 = initial_pose(y0, th0)
    assert (res["plant.x"][0], res["plant.y"][0], res["plant.theta"][0]) == (x0, yy0, theta0)
    assert res["controller.y_tilde"][0] == pytest.approx(y0, abs=1e-12)
    assert res["controller.theta_tilde"][0] == pytest.approx(th0, abs=1e-12)
    # the plant's input during initialisation is the controller's output at t0
    assert res["plant.omega_applied"][0] == res["controller.omega"][0] != 0.0
    assert res.meta["y_tilde0"] == y0


def test_fmi2_and_fmi3_give_the_same_trajectories(fmu_dir):
    r2 = run(fmu_dir, 2, h=0.01, t_end=3.0)
    r3 = run(fmu_dir, 3, h=0.01, t_end=3.0)
    assert (r2.meta["controller_fmi_version"], r3.meta["plant_fmi_version"]) == ("2.0", "3.0")
    assert list(r2.keys()) == list(r3.keys())
    for key in r2.keys():
        a, b = r2[key], r3[key]
        if a.dtype == bool:
            assert np.array_equal(a, b), key
        else:
            assert np.max(np.abs(a - b)) <= 1e-12, key
    assert np.ptp(r2["plant.d1"]) > 0  # the random disturbance was active


def test_dataframe_columns_and_types(fmu_dir):
    res = run(fmu_dir, h=0.05, t_end=0.5)
    df = res.to_dataframe()
    assert list(df.columns) == (["time"] + [f"controller.{n}" for n in CONTROLLER_OUTPUTS]
                                + [f"plant.{n}" for n in PLANT_OUTPUTS])
    assert len(df) == 11
    assert df["controller.in_S"].dtype == bool and df["controller.path_done"].dtype == bool
    assert df["plant.x"].dtype == np.float64 and df["controller.laps"].dtype == np.int64
    assert np.array_equal(df["time"].to_numpy(), res.time)
    with pytest.raises(KeyError, match="plant.x"):
        res["plant.z"]


# --- validation and errors ---------------------------------------------------------------------
@pytest.mark.parametrize("kw, match", [
    (dict(h=0.0), "h must be"),
    (dict(h=-1e-3), "h must be"),
    (dict(h=math.nan), "h must be"),
    (dict(t_end=0.0), "t_end must be greater"),
    (dict(ordering="sequential"), "gauss-seidel, jacobi"),
    (dict(record_every=0), "record_every"),
])
def test_bad_arguments_give_clear_value_errors(fmu_dir, kw, match):
    args = dict(h=0.01, t_end=1.0)
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        run_closed_loop(*fmus(fmu_dir, 2), **args)


def test_swapped_fmus_are_rejected(fmu_dir):
    c, p = fmus(fmu_dir, 2)
    with pytest.raises(ValueError, match="cannot be used as the controller"):
        run_closed_loop(p, c, h=0.01, t_end=1.0)


@pytest.mark.parametrize("version", [2, 3])
def test_fmu_errors_carry_the_fmu_log_and_the_fmus_are_freed(fmu_dir, version, tmp_path,
                                                              monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # where Fmu extracts
    cp, pp = params()
    with pytest.raises(FmuError, match=r"eq\. \(13\) p range") as info:
        run_closed_loop(*fmus(fmu_dir, version), h=0.01, t_end=1.0,
                        controller_params={**cp, "p": 0.1}, plant_params=pp)
    assert info.value.instance == "controller"
    # a plant error is reported by the plant, with the plant's own message
    with pytest.raises(FmuError, match="Unknown disturbance") as info:
        run_closed_loop(*fmus(fmu_dir, version), h=0.01, t_end=1.0,
                        controller_params=cp, plant_params={**pp, "disturbance": "gusty"})
    assert info.value.instance == "plant"
    assert list(tmp_path.iterdir()) == []  # extracted FMUs deleted after the errors


@pytest.mark.parametrize("version", [2, 3])
def test_each_fmu_keeps_its_own_log_messages(fmu_dir, version):
    # fmpy's FMI 2.0 logger proxy has one process-wide callback; the plant is created first so
    # that a per-instance callback would route its messages to the controller.
    c, p = fmus(fmu_dir, version)
    with Fmu(p, "plant") as plant, Fmu(c, "controller") as ctrl:
        plant.setup(0.0)
        ctrl.setup(0.0)
        with pytest.raises(FmuError, match="x0 = nan") as info:
            plant.set(x0=math.nan)
        assert info.value.instance == "plant"
        with pytest.raises(FmuError, match="R = inf"):
            ctrl.set(R=math.inf)
        assert [m for m in plant.log if "x0 = nan" in str(m)] and \
            not [m for m in plant.log if "R = inf" in str(m)]
        assert [m for m in ctrl.log if "R = inf" in str(m)] and \
            not [m for m in ctrl.log if "x0 = nan" in str(m)]


# --- the Fmu wrapper ---------------------------------------------------------------------------
@pytest.mark.parametrize("version", [2, 3])
def test_fmu_wrapper_types_names_and_life_cycle(fmu_dir, version):
    c, p = fmus(fmu_dir, version)
    with Fmu(p, "plant") as plant:
        assert plant.fmi_version == f"{version}.0"
        assert plant.output_names == PLANT_OUTPUTS
        with pytest.raises(UnknownVariableError, match="settable variables: .*max_step"):
            plant.set(x_0=1.0)
        with pytest.raises(UnknownVariableError, match="not settable"):
            plant.set(x=1.0)
        with pytest.raises(TypeError, match="integer"):
            plant.set(seed=1.5)
        with pytest.raises(TypeError, match="str"):
            plant.set(disturbance=3)
        with pytest.raises(TypeError, match="number"):
            plant.set(x0="1")
        plant.setup(0.0)
        plant.set(x0=1.5, y0=-2.0, theta0=0.25, seed=3.0, disturbance="sine")
        assert plant.get(["x", "y", "theta"]) == {"x": 1.5, "y": -2.0, "theta": 0.25}
        assert plant.get("seed") == 3 and plant.get("disturbance") == "sine"
        plant.set(omega=0.0, v=0.8)
        plant.exit_init()
        assert plant.do_step(0.0, 0.5) is False
        # omega = 0: straight line with speed (1 + d1) v, d1 = 0.1 sin(2 pi 0.5 t) (defaults)
        travelled = 0.8 * (0.5 + 0.1 / math.pi)
        assert plant.get("x") == pytest.approx(1.5 + travelled * math.cos(0.25), abs=1e-9)
        assert plant.get("theta") == 0.25
        with pytest.raises(FmuError, match="cannot set up"):
            plant.setup(0.0)
    assert plant.state == "freed"
    with Fmu(c) as ctrl:
        ctrl.setup(0.0)
        with pytest.raises(FmuError, match="not a finite number"):
            ctrl.set(R=math.inf)
        assert any("R = inf" in str(m) for m in ctrl.log)
        assert isinstance(ctrl.get("in_S"), bool)
