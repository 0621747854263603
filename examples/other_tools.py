"""Run an ``ism-cosim export`` in the importers installed here and print how far each is from
this project's master (in the ordering that importer uses).

    python build_fmu.py && python -m cosim export --out results/export
    python examples/other_tools.py results/export [FMU_DIR]   (default: the shipped FMUs)

FMI 2.0 exports (the default) run in libcosim, ecos and fmpy; FMI 3.0 exports in ecos and fmpy.
"""
from __future__ import annotations

import sys
import zipfile
from pathlib import Path

import numpy as np
from fmpy import read_model_description, simulate_fmu

from cosim.importers.ecos import run_ecos_ssp, ssp_step_size
from cosim.importers.export.ssp import parameter_set_path
from cosim.engine.master import run_closed_loop
from cosim.engine.locate import fmu_files
from cosim.experiments.scenarios import MODELS

N_STEPS = 3000


def _parameters(ssp: Path, component: str) -> dict:
    """The default parameter set of one component, read back from the archive."""
    from lxml import etree

    ns = {"ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
    with zipfile.ZipFile(ssp) as zf:
        root = etree.fromstring(zf.read(parameter_set_path("default", component)))
    values = {}
    for p in root.findall("ssv:Parameters/ssv:Parameter", ns):
        (typed,) = list(p)
        kind = etree.QName(typed).localname
        values[p.get("name")] = {"Real": float, "Integer": int, "String": str}[kind](typed.get("value"))
    return values


def _feedthrough(fmu: Path) -> set[str]:
    md = read_model_description(str(fmu))
    return {u.variable.name for u in md.outputs if u.dependencies}


def main(out: Path, fmu_dir: Path | None) -> None:
    ssp, container = out / "ClosedLoop.ssp", out / "ClosedLoop.fmu"
    with zipfile.ZipFile(ssp) as zf, zipfile.ZipFile(zf.open("resources/DubinsPlant.fmu")) as fmu:
        version = 3 if b'fmiVersion="3.0"' in fmu.read("modelDescription.xml") else 2
    h = ssp_step_size(ssp)
    controller, plant = fmu_files(MODELS, version, fmu_dir)
    cparams, pparams = _parameters(ssp, "Controller"), _parameters(ssp, "Plant")
    ours = {o: run_closed_loop(controller, plant, h=h, t_end=(N_STEPS + 1) * h, ordering=o,
                               controller_params=cparams, plant_params=pparams,
                               stop_on_path_done=False)
            for o in ("jacobi", "gauss-seidel")}
    ahead = _feedthrough(controller) | _feedthrough(plant)

    def gap(record, reference, shift_feedthrough=False):
        n = len(record["time"])
        worst = 0.0
        for key, values in record.items():
            if key == "time":
                continue
            ref = reference[key]
            if shift_feedthrough and key.split(".", 1)[1] in ahead:
                worst = max(worst, float(np.max(np.abs(values[:-1] - ref[2:n + 1]))))
            else:
                worst = max(worst, float(np.max(np.abs(values - ref[1:n + 1]))))
        return worst

    print(f"FMI {version}, h = {h:g} s, {N_STEPS} steps, the archive's default parameter set")
    print(f"{'importer':<40} {'ordering':<13} max |difference|")
    if version == 2:
        from cosim.importers.libcosim import run_libcosim_ssp

        lc = run_libcosim_ssp(ssp, N_STEPS)
        print(f"{'libcosim, ClosedLoop.ssp':<40} {'jacobi':<13} {gap(lc, ours['jacobi']):.2e}")
    ec = run_ecos_ssp(ssp, N_STEPS)
    print(f"{'ecos, ClosedLoop.ssp':<40} {'jacobi':<13} "
          f"{gap(ec, ours['jacobi'], shift_feedthrough=True):.2e}")
    if container.is_file():
        names = ["x", "y", "theta", "omega", "y_tilde", "theta_tilde", "sigma"]
        start = {k: pparams[k] for k in ("x0", "y0", "theta0", "disturbance", "seed")}
        rows = simulate_fmu(str(container), stop_time=N_STEPS * h, step_size=h, output_interval=h,
                            start_values=start, output=names)
        gs = ours["gauss-seidel"]
        worst = max(float(np.max(np.abs(rows[n] - gs[f"plant.{n}" if f"plant.{n}" in gs
                                                    else f"controller.{n}"][:len(rows)])))
                    for n in names)
        print(f"{'fmpy simulate_fmu, ClosedLoop.fmu':<40} {'gauss-seidel':<13} {worst:.2e}")
    plant_fmu = out / "DubinsPlant.fmu"
    if plant_fmu.is_file():  # the plant alone: CVode on Model Exchange, held inputs, 10 s
        start = {**{k: pparams[k] for k in ("x0", "y0", "theta0", "disturbance", "seed")},
                 "omega": 0.7, "v": 0.9}
        runs = [simulate_fmu(str(plant_fmu), fmi_type=kind, stop_time=10.0, output_interval=0.1,
                             relative_tolerance=1e-12, record_events=False, step_size=1e-3,
                             start_values=start, output=["x", "y", "theta"])
                for kind in ("ModelExchange", "CoSimulation")]
        worst = max(float(np.max(np.abs(runs[0][n] - runs[1][n]))) for n in ("x", "y", "theta"))
        print(f"{'fmpy CVode, DubinsPlant.fmu (ME)':<40} {'vs its CS':<13} {worst:.2e}")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(Path(sys.argv[1]), Path(sys.argv[2]) if len(sys.argv) > 2 else None)
