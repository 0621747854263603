"""Run the closed loop in ecos (``ecospy``), from the loose FMUs or from an SSP archive.

ecos is a third importer (after fmpy and libcosim) whose trajectory must match this project's
master in the ordering ecos uses.  Its fixed-step algorithm steps every model from the values
exchanged at the end of the previous step: the Jacobi ordering of :mod:`cosim.engine.master`, so the
plant's trajectory equals the Jacobi master's.  After each step ecos delivers the exchanged
values and reads every model's outputs once more; the controller's outputs (direct
feedthrough of x, y, theta) it reports at t_k+1 are therefore those for the plant at t_k+1,
the Jacobi master's sample k+2.  ecos applies a parameter set only when :meth:`init` names
one; it advances time by adding h (not t0 + k h), so times agree to rounding.

ecos needs the system library libtbb (Debian: ``apt-get install libtbb12``).
"""
from __future__ import annotations

import zipfile
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from fmpy import read_model_description
from lxml import etree

from ..engine.wiring import CONNECTIONS
from .export.ssp import NS, SSD_NAME

__all__ = ["run_ecos", "run_ecos_ssp", "ssp_step_size"]


def _import_ecos():
    try:
        from ecospy import EcosSimulation, EcosSimulationStructure
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise RuntimeError("the ecos runs need the ecospy package: pip install ecospy") from exc
    except OSError as exc:  # pragma: no cover - ecospy's library needs libtbb
        raise RuntimeError(f"ecospy cannot load its library ({exc}); install libtbb "
                           "(Debian: apt-get install libtbb12)") from exc
    return EcosSimulation, EcosSimulationStructure


def _record(sim, outputs: Mapping[str, list[str]], n_steps: int) -> dict[str, np.ndarray]:
    """Step ``n_steps`` times, reading the listed real outputs ("<model>::<name>") after each."""
    record = {f"{m.lower()}.{n}": np.empty(n_steps) for m, names in outputs.items() for n in names}
    time = np.empty(n_steps)
    for k in range(n_steps):
        time[k] = sim.step(1)
        for model, names in outputs.items():
            for name in names:
                record[f"{model.lower()}.{name}"][k] = sim.get_real(f"{model}::{name}")
    record["time"] = time
    return record


def _real_outputs(fmu: Path) -> list[str]:
    md = read_model_description(str(fmu))
    return [v.name for v in md.modelVariables
            if v.causality == "output" and v.type in ("Real", "Float64")]


def run_ecos(controller_fmu: str | Path, plant_fmu: str | Path, h: float, n_steps: int,
             controller_params: Mapping[str, object] | None = None,
             plant_params: Mapping[str, object] | None = None) -> dict[str, np.ndarray]:
    """Connect the loose FMUs (FMI 2.0 or 3.0) in ecos, step ``n_steps`` times at ``h`` and
    return the real outputs after each step, keyed "controller.<name>", "plant.<name>", "time"."""
    EcosSimulation, EcosSimulationStructure = _import_ecos()
    if n_steps < 1:
        raise ValueError("n_steps must be at least 1")
    paths = {"controller": Path(controller_fmu), "plant": Path(plant_fmu)}
    params = {"controller": dict(controller_params or {}), "plant": dict(plant_params or {})}
    structure = EcosSimulationStructure()
    try:
        for name, path in paths.items():
            structure.add_model(name, str(path.resolve()))
        for (src, out), (dst, inp) in CONNECTIONS:
            structure.make_real_connection(f"{src}::{out}", f"{dst}::{inp}")
        values = {f"{name}::{key}": value for name, ps in params.items() for key, value in ps.items()}
        if values:
            structure.add_parameter_set("scenario", values)
        sim = EcosSimulation(step_size=float(h), structure=structure)
    finally:
        structure.free()
    try:
        if not sim.init(parameter_set="scenario" if values else None):
            raise RuntimeError("ecos could not initialise the closed loop")
        return _record(sim, {name: _real_outputs(p) for name, p in paths.items()}, n_steps)
    finally:
        sim.terminate()
        sim.free()




def _ssd(ssp_path: Path):
    with zipfile.ZipFile(ssp_path) as zf:
        return etree.fromstring(zf.read(SSD_NAME))


def ssp_step_size(ssp_path: str | Path) -> float:
    """The communication step an SSP archive declares (libcosim's ``osp:FixedStepAlgorithm``)."""
    found = _ssd(Path(ssp_path)).find(
        "ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation/osp:Algorithm/osp:FixedStepAlgorithm",
        NS)
    if found is None:
        raise ValueError(f"{ssp_path} declares no osp:FixedStepAlgorithm step")
    return float(found.get("baseStepSize"))


def run_ecos_ssp(ssp_path: str | Path, n_steps: int, parameter_set: str | None = "default",
                 h: float | None = None) -> dict[str, np.ndarray]:
    """Run an SSP archive in ecos with its parameter set ``parameter_set`` (None: none) at the
    step the archive declares (or ``h``); real outputs keyed "<component in lower case>.<name>"
    (as :func:`run_ecos`), read from the archive's connectors."""
    EcosSimulation, _ = _import_ecos()
    if n_steps < 1:
        raise ValueError("n_steps must be at least 1")
    ssp_path = Path(ssp_path)
    if not ssp_path.is_file():
        raise FileNotFoundError(f"SSP archive not found: {ssp_path}")
    outputs = {c.get("name"): [k.get("name") for k in c.findall("ssd:Connectors/ssd:Connector", NS)
                               if k.get("kind") == "output" and k.find("ssc:Real", NS) is not None]
               for c in _ssd(ssp_path).findall("ssd:System/ssd:Elements/ssd:Component", NS)}
    sim = EcosSimulation(step_size=ssp_step_size(ssp_path) if h is None else float(h),
                         ssp_path=str(ssp_path))
    try:
        if not sim.init(parameter_set=parameter_set):
            raise RuntimeError(f"ecos could not initialise {ssp_path} "
                               f"(parameter set {parameter_set!r})")
        return _record(sim, outputs, n_steps)
    finally:
        sim.terminate()
        sim.free()
