"""``ism-cosim export``: the SSP archive and the container FMU, each run in importers this
project did not write (libcosim, ecos, fmpy) against the master in the ordering that importer
uses."""
from __future__ import annotations

import math
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from lxml import etree

from conftest import ROOT, fmu_path, importer
from cosim.cli import main
from cosim.importers.export import CONTAINER_FILE, PLANT_FILE, SSP_FILE
from cosim.importers.export.container import container_interface
from cosim.importers.export.ssp import NS, SspValidationError, parameter_set_path, validate_ssp
from cosim.engine.master import run_closed_loop
from cosim.engine.variables import load_table
from cosim.engine.wiring import CONTROLLER_TO_PLANT, PLANT_TO_CONTROLLER
from cosim.importers.export.system import CONTROLLER, PLANT, SHARED_PARAMETERS, closed_loop_system
from cosim.experiments.scenarios import (PAPER_INITIAL_ERRORS, controller_parameters, initial_pose,
                             plant_parameters)

H = 1e-3
N_STEPS = 3000
#: the scenario exported by the fixture (options of ism-cosim export)
SCENARIO = dict(y_tilde0=0.5, theta_tilde0_deg=-30.0, disturbance="telegraph", seed=7)


def _need_toolbox():
    importer("fmu_manipulation_toolbox", "fmu-manipulation-toolbox")


def _need_ecos():
    importer("ecospy", "ecospy")  # its library needs libtbb (tests/install-system-packages.sh)


@pytest.fixture(scope="module")
def exports(fmu_dir, tmp_path_factory):
    """FMI version -> output directory of `ism-cosim export` for SCENARIO."""
    _need_toolbox()
    outs = {}
    for version in (2, 3):
        out = outs[version] = tmp_path_factory.mktemp(f"export{version}")
        argv = ["export", "--fmu-dir", str(fmu_dir), "--out", str(out), "--fmi-version",
                str(version), "--h", str(H), "--y-tilde0", str(SCENARIO["y_tilde0"]),
                "--theta-tilde0-deg", str(SCENARIO["theta_tilde0_deg"]),
                "--disturbance", SCENARIO["disturbance"], "--seed", str(SCENARIO["seed"])]
        assert main(argv) == 0
    return outs


@pytest.fixture(params=[2, 3], ids=["fmi2", "fmi3"])
def exported(request, exports):
    """(FMI version, output directory) of the export, for each FMI version."""
    return request.param, exports[request.param]


def _scenario_params(y_tilde0, theta_tilde0):
    pose = initial_pose(y_tilde0, theta_tilde0)
    return (controller_parameters(), plant_parameters(pose, disturbance=SCENARIO["disturbance"],
                                                      seed=SCENARIO["seed"]))


DEFAULT_PARAMS = _scenario_params(SCENARIO["y_tilde0"], math.radians(SCENARIO["theta_tilde0_deg"]))


def _master(fmu_dir, version, ordering, params=DEFAULT_PARAMS, n=N_STEPS):
    cparams, pparams = params
    return run_closed_loop(fmu_path(fmu_dir, "IsmController", version),
                           fmu_path(fmu_dir, "DubinsPlant", version), h=H, t_end=n * H,
                           ordering=ordering, controller_params=cparams, plant_params=pparams,
                           stop_on_path_done=False)


def _ssd(ssp):
    with zipfile.ZipFile(ssp) as zf:
        return etree.fromstring(zf.read("SystemStructure.ssd")), zf.namelist()


# --- the archive itself ------------------------------------------------------------------------
def test_ssp_archive_is_valid_ssp_and_holds_the_loop(exported):
    version, out = exported
    ssp = out / SSP_FILE
    checked = validate_ssp(ssp)
    assert len(checked) == 1 + 5 * 2  # the .ssd, and 5 parameter sets x 2 components
    from fmpy.ssp.ssd import read_ssd

    read_ssd(str(ssp), validate=True)  # fmpy's reader validates too
    root, names = _ssd(ssp)
    assert {"resources/IsmController.fmu", "resources/DubinsPlant.fmu"} <= set(names)
    from fmpy import read_model_description

    plant = read_model_description(str(out / PLANT_FILE))  # the plant alone, both interfaces
    assert plant.fmiVersion.startswith(str(version)) and plant.modelExchange and plant.coSimulation
    comps = {c.get("name"): c for c in root.findall("ssd:System/ssd:Elements/ssd:Component", NS)}
    assert set(comps) == {CONTROLLER, PLANT}
    for name, model in ((CONTROLLER, "IsmController"), (PLANT, "DubinsPlant")):
        connectors = [(k.get("name"), k.get("kind"), etree.QName(k[0]).localname)
                      for k in comps[name].findall("ssd:Connectors/ssd:Connector", NS)]
        assert connectors == [(v.name, v.causality, v.type) for v in load_table(model).variables]
        bindings = [b.get("source") for b in
                    comps[name].findall("ssd:ParameterBindings/ssd:ParameterBinding", NS)]
        assert bindings[0] == parameter_set_path("default", name)  # the default first
        assert len(bindings) == 5
        hint = comps[name].find("ssd:Annotations/ssc:Annotation/osp:StepSizeHint", NS)
        assert float(hint.get("value")) == H
    connections = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"),
                    c.get("endConnector"))
                   for c in root.findall("ssd:System/ssd:Connections/ssd:Connection", NS)}
    assert connections == ({(PLANT, s, CONTROLLER, d) for s, d in PLANT_TO_CONTROLLER}
                           | {(CONTROLLER, s, PLANT, d) for s, d in CONTROLLER_TO_PLANT})
    algorithm = root.find("ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation/osp:Algorithm/"
                          "osp:FixedStepAlgorithm", NS)
    assert float(algorithm.get("baseStepSize")) == H
    assert float(root.find("ssd:DefaultExperiment", NS).get("stopTime")) > 20.0  # path travel


def _ssv_values(ssp, set_name, component):
    with zipfile.ZipFile(ssp) as zf:
        root = etree.fromstring(zf.read(parameter_set_path(set_name, component)))
    assert root.get("name") == set_name
    values = {}
    for p in root.findall("ssv:Parameters/ssv:Parameter", NS):
        (typed,) = list(p)
        kind, text = etree.QName(typed).localname, typed.get("value")
        values[p.get("name")] = {"Real": float, "Integer": int, "String": str,
                                 "Boolean": lambda t: t == "true"}[kind](text)
    return values


def test_parameter_sets_are_the_scenarios(exported):
    """The default set is the exported scenario, fig1a-d the paper's four initial errors, each
    exactly what the master sets (values read back bit for bit)."""
    _, out = exported
    expected = {"default": DEFAULT_PARAMS}
    for letter, error in zip("abcd", PAPER_INITIAL_ERRORS):
        expected[f"fig1{letter}"] = _scenario_params(*error)
    for name, (cparams, pparams) in expected.items():
        assert _ssv_values(out / SSP_FILE, name, CONTROLLER) == cparams
        assert _ssv_values(out / SSP_FILE, name, PLANT) == pparams


def test_invalid_archives_are_refused(exported, tmp_path):
    _, out = exported
    broken = tmp_path / "broken.ssp"
    with zipfile.ZipFile(out / SSP_FILE) as src, zipfile.ZipFile(broken, "w") as dst:
        for item in src.namelist():
            data = src.read(item)
            if item == "SystemStructure.ssd":  # a connector without its required kind
                data = data.replace(b' kind="output"', b"", 1)
            dst.writestr(item, data)
    with pytest.raises(SspValidationError, match="kind"):
        validate_ssp(broken)


def test_exports_fail_clearly_without_fmus(tmp_path, capsys):
    assert main(["export", "--fmu-dir", str(tmp_path / "none"), "--out", str(tmp_path)]) == 2
    assert "python build_fmu.py" in capsys.readouterr().err


# --- libcosim ----------------------------------------------------------------------------------
@pytest.mark.libcosim
def test_libcosim_runs_the_archive_as_the_jacobi_master(exports, fmu_dir):
    """libcosim (FMI 1.0 and 2.0 only) loads the archive alone: the step from
    osp:FixedStepAlgorithm, the default parameter set from the first bindings; its trajectory
    is the Jacobi master's."""
    version, out = 2, exports[2]
    importer("libcosimpy", "libcosimpy")
    from cosim.importers.libcosim import run_libcosim_ssp

    lc = run_libcosim_ssp(out / SSP_FILE, N_STEPS)
    ours = _master(fmu_dir, version, "jacobi")
    np.testing.assert_allclose(lc["time"], ours.time[1:], rtol=0, atol=1e-12)
    compared = [k for k in lc if k != "time"]
    assert {"plant.x", "plant.y", "plant.theta", "controller.omega", "controller.y_tilde"} <= set(compared)
    for name in compared:
        np.testing.assert_allclose(lc[name], ours[name][1:], rtol=0, atol=1e-9, err_msg=name)
    # the parameter set was applied: the run starts from the exported pose, not the defaults
    assert abs(lc["plant.y"][0] - DEFAULT_PARAMS[1]["y0"]) < 0.01
    gs = _master(fmu_dir, version, "gauss-seidel")
    assert np.max(np.abs(lc["plant.theta"] - gs["plant.theta"][1:])) > 1e-4


# --- ecos --------------------------------------------------------------------------------------
def _assert_ecos_is_jacobi(record, ours, version):
    """ecos's states are the Jacobi master's samples k+1; outputs with direct feedthrough from a
    connected input it re-reads after delivering the new inputs, which the master records at
    k+2 (the plant's d1_in, d2_in are left unconnected: d1, d2 are read once)."""
    models = {"controller": load_table("IsmController"), "plant": load_table("DubinsPlant")}
    connected = {"controller": {dst for _, dst in PLANT_TO_CONTROLLER},
                 "plant": {dst for _, dst in CONTROLLER_TO_PLANT}}
    n = len(record["time"])
    np.testing.assert_allclose(record["time"], ours.time[1:n + 1], rtol=0, atol=1e-12)
    compared = [k for k in record if k != "time"]
    assert {"plant.x", "plant.y", "plant.theta", "controller.omega", "plant.omega_applied"} <= set(compared)
    for name in compared:
        prefix, var = name.split(".", 1)
        if connected[prefix] & set(models[prefix].by_name(var).depends):
            np.testing.assert_allclose(record[name][:-1], ours[name][2:n + 1], rtol=0, atol=1e-9,
                                       err_msg=f"{name} (FMI {version})")
        else:
            np.testing.assert_allclose(record[name], ours[name][1:n + 1], rtol=0, atol=1e-9,
                                       err_msg=f"{name} (FMI {version})")


@pytest.mark.ecos
def test_ecos_runs_the_archive_as_the_jacobi_master(exported, fmu_dir):
    _need_ecos()
    from cosim.importers.ecos import run_ecos_ssp

    version, out = exported
    record = run_ecos_ssp(out / SSP_FILE, N_STEPS, parameter_set="default")
    _assert_ecos_is_jacobi(record, _master(fmu_dir, version, "jacobi", n=N_STEPS + 1), version)
    fig1b = run_ecos_ssp(out / SSP_FILE, 10, parameter_set="fig1b")
    assert abs(fig1b["plant.y"][0] - plant_parameters(initial_pose(*PAPER_INITIAL_ERRORS[1]))["y0"]) < 0.01


@pytest.mark.ecos
@pytest.mark.parametrize("version", [2, 3])
def test_ecos_runs_the_loose_fmus_as_the_jacobi_master(fmu_dir, version):
    _need_ecos()
    from cosim.importers.ecos import run_ecos

    cparams, pparams = DEFAULT_PARAMS
    record = run_ecos(fmu_path(fmu_dir, "IsmController", version),
                      fmu_path(fmu_dir, "DubinsPlant", version), H, N_STEPS, cparams, pparams)
    _assert_ecos_is_jacobi(record, _master(fmu_dir, version, "jacobi", n=N_STEPS + 1), version)


# --- fmpy's SSP reader ---------------------------------------------------------------------------
def test_fmpy_simulate_ssp_ignores_the_parameter_sets(exported, fmu_dir):
    """What fmpy.ssp.simulate_ssp does with the archive (docs/manual/other-tools.md): it applies
    no ParameterBinding, so the FMUs run with their defaults; its connectors start at 0.0 and
    every row, labelled with the time at the start of a step, holds the values at its end.  For
    the defaults (plant at the origin, no disturbance) that is exactly the Jacobi master with
    the FMUs' default parameters.  It cannot set String parameters, nor run FMI 3.0 FMUs."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet

    version, out = exported
    if version == 3:
        with pytest.raises(Exception, match="IsmController"):  # it loads FMI 2.0 binaries only
            simulate_ssp(str(out / SSP_FILE), stop_time=10 * H, step_size=H)
        return
    n = 1000
    rows = simulate_ssp(str(out / SSP_FILE), stop_time=n * H, step_size=H)
    defaults = run_closed_loop(fmu_path(fmu_dir, "IsmController", 2),
                               fmu_path(fmu_dir, "DubinsPlant", 2), h=H, t_end=n * H,
                               ordering="jacobi", stop_on_path_done=False)
    assert rows["Plant.y"][0] == 0.0 != DEFAULT_PARAMS[1]["y0"]  # the default set was not applied
    for name in ("x", "y", "theta"):
        np.testing.assert_allclose(rows[f"Plant.{name}"][:n], defaults[f"plant.{name}"][:n],
                                   rtol=0, atol=1e-12, err_msg=name)
    for name in ("omega", "y_tilde", "sigma"):
        np.testing.assert_allclose(rows[f"Controller.{name}"][1:n], defaults[f"controller.{name}"][1:n],
                                   rtol=0, atol=1e-12, err_msg=name)
    # a parameter set with a String value (disturbance, path) is refused
    strings = ParameterSet(parameters=[Parameter(name="Plant.disturbance", type="String",
                                                       value="telegraph")])
    with pytest.raises(Exception, match="String"):
        simulate_ssp(str(out / SSP_FILE), stop_time=10 * H, step_size=H, parameter_set=strings)


# --- the container FMU -------------------------------------------------------------------------
REQUIRED_PARAMETERS = {"x0", "y0", "theta0", "disturbance", "seed", "R", "v", "q", "phi", "p",
                       "d1_bar", "d2_bar", "y_R_d", "path"}
REQUIRED_OUTPUTS = {"x", "y", "theta", "omega", "y_tilde", "theta_tilde", "in_S", "path_done"}


def test_container_exposes_the_loop_and_passes_the_checkers(exported):
    version, out = exported
    container = out / CONTAINER_FILE
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(container)) == []
    check = subprocess.run([sys.executable, "-m", "fmu_manipulation_toolbox.cli.fmutool",
                            "-input", str(container), "-check"], capture_output=True, text=True)
    assert check.returncode == 0, check.stdout + check.stderr
    assert "ERROR" not in check.stdout + check.stderr
    md = read_model_description(str(container))
    assert md.fmiVersion.startswith(str(version)) and md.coSimulation is not None
    by_causality = {}
    for v in md.modelVariables:
        by_causality.setdefault(v.causality, set()).add(v.name)
    assert REQUIRED_PARAMETERS <= by_causality["parameter"]
    assert REQUIRED_OUTPUTS <= by_causality["output"]
    # the loop is closed inside; the plant's disturbance inputs are the importer's
    assert by_causality["input"] == {"d1_in", "d2_in"}


def test_container_interface_is_generated_from_the_tables(fmu_dir):
    system = closed_loop_system(fmu_dir, 2)
    inputs, outputs = container_interface(system)
    ctrl, plant = load_table("IsmController"), load_table("DubinsPlant")
    fed = {target for targets in inputs.values() for target in targets}
    assert fed == ({(CONTROLLER, v.name) for v in ctrl.variables if v.causality == "parameter"}
                   | {(PLANT, v.name) for v in plant.variables if v.causality == "parameter"}
                   | {(PLANT, "d1_in"), (PLANT, "d2_in")})  # the inputs no connection drives
    for name, plant_name in SHARED_PARAMETERS.items():
        assert inputs[name] == [(CONTROLLER, name), (PLANT, plant_name)]
        # one value for both is what every scenario sets
        start = {v.name: v.start for v in ctrl.variables} | {
            f"plant.{v.name}": v.start for v in plant.variables}
        assert controller_parameters().get(name, start[name]) == \
            plant_parameters((0, 0, 0)).get(plant_name, start[f"plant.{plant_name}"])
    assert set(outputs.values()) == (
        {(CONTROLLER, v.name) for v in ctrl.variables if v.causality == "output"}
        | {(PLANT, v.name) for v in plant.variables if v.causality == "output"})


def test_container_in_fmpy_equals_the_gauss_seidel_master(exported, fmu_dir):
    """fmpy's simulate_fmu on ClosedLoop.fmu, with the initial pose and the disturbance set
    through the container's parameters, is the Gauss-Seidel master's run."""
    from fmpy import simulate_fmu

    version, out = exported
    error = PAPER_INITIAL_ERRORS[3]
    cparams, pparams = _scenario_params(*error)
    start = {k: pparams[k] for k in ("x0", "y0", "theta0", "disturbance", "seed")}
    names = sorted(REQUIRED_OUTPUTS | {"sigma", "d1", "omega_applied"})
    rows = simulate_fmu(str(out / CONTAINER_FILE), start_time=0.0, stop_time=N_STEPS * H,
                        step_size=H, output_interval=H, start_values=start, output=names)
    ours = _master(fmu_dir, version, "gauss-seidel", params=(cparams, pparams))
    assert len(rows) == len(ours) == N_STEPS + 1
    np.testing.assert_allclose(rows["time"], ours.time, rtol=0, atol=1e-12)
    for name in names:
        key = f"plant.{name}" if f"plant.{name}" in ours else f"controller.{name}"
        np.testing.assert_allclose(rows[name].astype(float), ours[key].astype(float), rtol=0,
                                   atol=1e-9, err_msg=name)
    assert np.ptp(rows["d1"]) > 0.1  # the telegraph disturbance ran, not the default "none"


def test_fmi2_container_carries_the_exported_scenario(exported, fmu_dir):
    """Without any start value from the importer, the FMI 2.0 container runs the exported
    scenario (its start values); the FMI 3.0 one keeps the tables' defaults (next test)."""
    from fmpy import read_model_description, simulate_fmu

    from cosim.importers.export.container import CARRIES_SCENARIO

    version, out = exported
    starts = {v.name: v.start for v in read_model_description(str(out / CONTAINER_FILE)).modelVariables}
    plant = load_table("DubinsPlant")
    if version not in CARRIES_SCENARIO:
        for name in ("y0", "theta0", "disturbance", "seed"):
            assert str(starts[name]).lower() == str(plant.by_name(name).start).lower(), name
        return
    assert starts["disturbance"] == SCENARIO["disturbance"] and int(starts["seed"]) == SCENARIO["seed"]
    names = ["x", "y", "theta", "omega", "sigma", "d1"]
    rows = simulate_fmu(str(out / CONTAINER_FILE), start_time=0.0, stop_time=N_STEPS * H,
                        step_size=H, output_interval=H, output=names)
    ours = _master(fmu_dir, version, "gauss-seidel")
    assert len(rows) == len(ours) == N_STEPS + 1
    for name in names:
        key = f"plant.{name}" if f"plant.{name}" in ours else f"controller.{name}"
        # atol as in the test above: the container adds up its internal step for its clock
        np.testing.assert_allclose(rows[name], ours[key], rtol=0, atol=1e-9, err_msg=name)
    assert np.ptp(rows["d1"]) > 0.1  # the exported telegraph disturbance ran


def test_fmi3_container_start_values_override_the_importer(fmu_dir, tmp_path):
    """Why the FMI 3.0 container does not carry the scenario: the toolbox re-applies its start
    values when the container enters initialization mode, over the importer's (FMI 2.0 keeps
    the importer's).  Should a toolbox release stop doing so, this test fails: then add 3 to
    cosim.importers.export.container.CARRIES_SCENARIO."""
    _need_toolbox()
    from fmpy import simulate_fmu

    from cosim.importers.export.container import build_container

    seen = {}
    for version in (2, 3):
        system = closed_loop_system(fmu_dir, version, disturbance="telegraph", seed=11)
        fmu = build_container(system, tmp_path / f"c{version}.fmu", start_values=True)
        rows = simulate_fmu(str(fmu), stop_time=2 * H, step_size=H, output_interval=H,
                            start_values={"seed": 9}, output=["seed"])
        seen[version] = int(rows["seed"][-1])
    assert seen == {2: 9, 3: 11}


def test_an_inadmissible_design_is_refused_before_anything_is_written(fmu_dir, tmp_path):
    """The controller FMU would refuse q < p in the importer; export says so first, and with
    allow_q_below_p the default parameter set carries the flag the FMU needs."""
    from dataclasses import replace

    from cosim.importers.export import export
    from cosim.importers.export.system import CONTROLLER, closed_loop_system
    from ism_controller.design import DesignParameters

    below = DesignParameters(p=0.5, q=0.3)
    with pytest.raises(ValueError, match=r"(?s)inadmissible.*Theorem 1, corrected: q = 0.3 < p = 0.5"):
        export(tmp_path / "out", fmu_dir, container=False, path_name="straight", design=below)
    assert not (tmp_path / "out").exists()
    system = closed_loop_system(fmu_dir, path_name="straight",
                                design=replace(below, allow_q_below_p=True))
    assert all(s.values[CONTROLLER]["allow_q_below_p"] is True for s in system.parameter_sets)
    with pytest.raises(ValueError, match="eq. \\(10\\) minimum path radius"):
        closed_loop_system(fmu_dir, design=replace(below, allow_q_below_p=True))  # R_low 2.4 > 2


def test_container_runs_the_scenarios_experiment_under_the_components_licence(exported, fmu_dir):
    from fmpy import read_model_description

    version, out = exported
    md = read_model_description(str(out / CONTAINER_FILE))
    system = closed_loop_system(fmu_dir, version, h=H, path_name="paper")
    assert system.t_end > 1.0  # 3 L/v of the paper path, not the toolbox's stopTime 1.0
    experiment = md.defaultExperiment
    assert (float(experiment.startTime), float(experiment.stopTime), float(experiment.stepSize)) == (
        0.0, system.t_end, H)
    plant = read_model_description(str(fmu_path(fmu_dir, "DubinsPlant", version)))
    assert (md.license, md.copyright) == (plant.license, plant.copyright)
    assert md.license == "BSD-2-Clause"


def test_an_importer_drives_the_disturbance_through_the_fmi2_containers_inputs(exports):
    from fmpy import simulate_fmu

    n = 200
    t = np.arange(n + 1) * H
    signal = np.array(list(zip(t, np.full_like(t, 0.05), np.full_like(t, -0.02))),
                      dtype=[("time", float), ("d1_in", float), ("d2_in", float)])
    rows = simulate_fmu(str(exports[2] / CONTAINER_FILE), stop_time=n * H, step_size=H,
                        output_interval=H, start_values={"disturbance": "input"}, input=signal,
                        output=["d1", "d2", "d_clamped"])
    # applied as given (inside the bounds d1_bar = d2_bar = 0.1), from the first step on
    assert np.all(rows["d1"][1:] == 0.05) and np.all(rows["d2"][1:] == -0.02)
    assert not rows["d_clamped"].any()


def test_export_is_quiet_and_the_solver_line_is_the_toolboxs(fmu_dir, tmp_path, capfd):
    """No "Input ... is not connected" warning from the build; the "[ERROR] Solver configure...."
    line fmpy prints is the toolbox's container binary's, as the manual explains."""
    from pathlib import Path

    _need_toolbox()
    import fmu_manipulation_toolbox

    assert main(["export", "--fmu-dir", str(fmu_dir), "--out", str(tmp_path / "e")]) == 0
    said = capfd.readouterr()
    assert "not connected" not in said.out + said.err
    line = "Solver configure...."
    binaries = Path(fmu_manipulation_toolbox.__file__).parent / "resources"
    assert any(line.encode() in f.read_bytes() for f in binaries.rglob("container.*"))
    manual = " ".join((ROOT / "docs" / "manual" / "other-tools.md").read_text().split())
    assert f"`[ERROR] {line}`" in manual and "fmu-manipulation-toolbox 2.0" in manual
