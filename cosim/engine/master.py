"""Fixed-step master algorithm for the controller + plant closed loop (docs/design.md, "Master").

The communication step ``h`` is the controller's sampling period: the controller output is
held by the plant over ``[t_k, t_k+1)``.  Time is ``t_k = t0 + k*h`` from an integer counter,
never accumulated, so that FMI 2.0 and FMI 3.0 runs (and runs with different ``record_every``)
see bit-identical communication points.

Connections: :mod:`cosim.engine.wiring` (the plant's pose to the controller, the controller's
commands to the plant).

Orderings:

- ``"gauss-seidel"``: at ``t_k`` the controller reads the plant outputs at ``t_k`` and its
  (direct-feedthrough) output is applied over ``[t_k, t_k+1)`` -- no delay.  This is the paper's
  sampled controller.
- ``"jacobi"``: both FMUs step from the values exchanged at ``t_k``, so the controller output
  applied over ``[t_k, t_k+1)`` was computed from the plant at ``t_k-1`` -- one step of delay.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import native
from .fmus import Fmu
from .wiring import CONTROLLER_TO_PLANT, PLANT_TO_CONTROLLER

__all__ = ["CosimResult", "run_closed_loop", "ORDERINGS", "ENGINES"]

ORDERINGS = ("gauss-seidel", "jacobi")
# Who runs the stepping loop: "python" is the loop below (the reference), "native" the same loop
# in C (cosim/engine/native, bit-identical), "auto" native where it can run, else Python with a message.
ENGINES = ("auto", "native", "python")

# Stop test on the integer counter: k >= n_end with n_end = ceil((t_end - t0)/h - _EPS).
# The tolerance keeps e.g. t_end = 0.3, h = 0.1 at 3 steps, not 4, despite 0.3/0.1 = 2.9999...
_STEP_COUNT_EPS = 1e-9

# Refuse runs whose preallocated records would not fit comfortably in memory.
_MAX_RECORD_BYTES = 2e9


@dataclass
class CosimResult:
    """Recorded samples of one closed-loop run.

    ``arrays`` maps ``"time"``, ``"controller.<output>"`` and ``"plant.<output>"`` to 1-D numpy
    arrays of equal length (Booleans as ``bool``, Integers as ``int64``).  ``step`` holds the
    integer communication-step index k of every sample (``time == t0 + step*h`` exactly).
    ``meta`` holds h, ordering, t0, t_end, parameters, FMI versions, the number of steps taken
    and ``stopped_by`` (``"path_done"``, ``"t_end"`` or ``"fmu_terminated"``).
    """

    arrays: dict[str, np.ndarray]
    step: np.ndarray
    meta: dict = field(default_factory=dict)

    @property
    def time(self) -> np.ndarray:
        return self.arrays["time"]

    def __getitem__(self, key: str) -> np.ndarray:
        try:
            return self.arrays[key]
        except KeyError:
            raise KeyError(f"no recorded signal {key!r}; signals: {', '.join(self.arrays)}") from None

    def __contains__(self, key: str) -> bool:
        return key in self.arrays

    def __len__(self) -> int:
        return len(self.arrays["time"])

    def keys(self):
        return self.arrays.keys()

    def to_dataframe(self):
        """All recorded signals as a pandas DataFrame (one column per signal, ``time`` first)."""
        import pandas as pd

        return pd.DataFrame(self.arrays)


def _check_interface(fmu: Fmu, role: str, inputs, outputs) -> None:
    missing = [f"input {n!r}" for n in inputs if n not in fmu.input_names]
    missing += [f"output {n!r}" for n in outputs if n not in fmu.output_names]
    if missing:
        raise ValueError(
            f"{fmu.path} cannot be used as the {role}: it lacks {', '.join(missing)} "
            f"(inputs: {', '.join(fmu.input_names) or 'none'}; "
            f"outputs: {', '.join(fmu.output_names) or 'none'})"
        )


def _recordable(fmu: Fmu) -> tuple[str, ...]:
    # String outputs (none in this project) cannot go into a numeric array.
    return tuple(n for n in fmu.output_names if fmu.kind(n) != "str")


_DTYPES = {"real": np.float64, "int": np.int64, "bool": np.bool_}


def run_closed_loop(
    controller_fmu: str | Path,
    plant_fmu: str | Path,
    h: float,
    t_end: float,
    ordering: str = "gauss-seidel",
    controller_params: Mapping[str, object] | None = None,
    plant_params: Mapping[str, object] | None = None,
    stop_on_path_done: bool = True,
    record_every: int = 1,
    t0: float = 0.0,
    progress: Callable[[float, float], None] | None = None,
    engine: str = "auto",
) -> CosimResult:
    """Co-simulate controller and plant FMUs at communication step ``h`` (docs/design.md, "Master").

    Initialisation (both FMUs in initialization mode, so the controller output at ``t0`` is
    consistent with the plant's initial state): set the parameters, read the plant outputs at
    ``t0``, set them as controller inputs, read the controller outputs, set the plant inputs
    ``omega <- controller.omega``, ``v <- controller.v_cmd``, exit initialization on both.

    Step k (``t_k = t0 + k*h``):

    - Gauss-Seidel: read plant(t_k) -> set controller inputs -> read controller (feedthrough)
      -> record -> set plant inputs -> doStep both from ``t_k``.
    - Jacobi: read plant(t_k) and controller (from the inputs set at step k-1, i.e. the plant at
      ``t_k-1``; at k = 0 the initial plant outputs) -> record -> controller inputs <- plant(t_k),
      plant inputs <- the controller outputs just read -> doStep both.

    The run stops at the first sample whose ``controller.path_done`` is true (if
    ``stop_on_path_done``) or whose time reaches ``t_end``; that sample is recorded.  Every
    ``record_every``-th step is recorded, plus the final one.  Metrics that count switches need
    ``record_every=1`` (docs/design.md, "Metrics").

    Parameters are set by name and type-checked (:meth:`Fmu.set_values`); the FMUs validate
    their values and report violations (e.g. of eq. (13)) as an :class:`~cosim.engine.fmus.FmuError`
    carrying their log.  ``progress(t_k, t_end)`` is called about 100 times per run.  The FMUs
    are always terminated and freed, also on error.

    ``engine`` chooses who runs the stepping loop (initialisation and termination are always
    fmpy's): ``"python"`` the loop in this module, ``"native"`` the same FMI calls in C
    (:mod:`cosim.engine.native`, bit-identical results, built by ``python build_fmu.py``; raises if it
    cannot run), ``"auto"`` native where possible, else Python with a one-time warning saying
    why.  ``meta["engine"]`` tells which ran, ``meta["stepping_seconds"]`` the loop's wall time.

    Parameters
    ----------
    controller_fmu, plant_fmu : str or Path
        The controller FMU (IsmController or a baseline) and the DubinsPlant FMU, FMI 2.0 or 3.0.
    h : float
        Communication step [s].
    t_end : float
        Time at which the run stops if ``path_done`` has not stopped it before [s].
    ordering : {"gauss-seidel", "jacobi"}
        Gauss-Seidel (no delay, the paper's sampled controller) or Jacobi (one step of delay).
    controller_params, plant_params : mapping of str to value, optional
        Parameter values by variable name (for example :func:`cosim.experiments.scenarios.controller_parameters`
        and :func:`cosim.experiments.scenarios.plant_parameters`).
    stop_on_path_done : bool
        Stop at the first sample whose ``controller.path_done`` is true.
    record_every : int
        Record every ``record_every``-th step (and the final one).
    t0 : float
        Start time [s].
    progress : callable, optional
        ``progress(t_k, t_end)``, called about 100 times per run.
    engine : {"auto", "native", "python"}
        Who runs the stepping loop.

    Returns
    -------
    CosimResult
        The recorded samples and the run's ``meta``.

    Raises
    ------
    cosim.engine.fmus.FmuError
        When an FMU refuses a value or a call; it carries the FMU's log.
    """
    if ordering not in ORDERINGS:
        raise ValueError(f"unknown ordering {ordering!r}; choose one of {', '.join(ORDERINGS)}")
    h = float(h)
    t0 = float(t0)
    t_end = float(t_end)
    if not (math.isfinite(h) and h > 0):
        raise ValueError(f"communication step h must be a finite number > 0, got {h!r}")
    if not (math.isfinite(t0) and math.isfinite(t_end)):
        raise ValueError(f"t0 and t_end must be finite, got t0={t0!r}, t_end={t_end!r}")
    if not t_end > t0:
        raise ValueError(f"t_end must be greater than t0, got t0={t0!r}, t_end={t_end!r}")
    if isinstance(record_every, bool) or int(record_every) != record_every or record_every < 1:
        raise ValueError(f"record_every must be an integer >= 1, got {record_every!r}")
    record_every = int(record_every)
    if engine not in ENGINES:
        raise ValueError(f"unknown engine {engine!r}; choose one of {', '.join(ENGINES)}")
    controller_params = dict(controller_params or {})
    plant_params = dict(plant_params or {})
    n_end = max(1, math.ceil((t_end - t0) / h - _STEP_COUNT_EPS))

    controller = plant = None
    try:
        controller = Fmu(controller_fmu, "controller")
        plant = Fmu(plant_fmu, "plant")
        _check_interface(controller, "controller", [d for _, d in PLANT_TO_CONTROLLER],
                         [s for s, _ in CONTROLLER_TO_PLANT]
                         + (["path_done"] if stop_on_path_done else []))
        _check_interface(plant, "plant", [d for _, d in CONTROLLER_TO_PLANT],
                         [s for s, _ in PLANT_TO_CONTROLLER])
        settings = LoopSettings(h=h, t0=t0, t_end=t_end, n_end=n_end, ordering=ordering,
                                stop_on_path_done=stop_on_path_done, record_every=record_every,
                                engine=engine, progress=progress)
        return _run(controller, plant, settings, controller_params, plant_params)
    finally:
        # Close in reverse order of creation; a failure closing one must not leak the other.
        try:
            if plant is not None:
                plant.close()
        finally:
            if controller is not None:
                controller.close()


def _use_native(engine, controller, plant, c_names, p_names) -> bool:
    if engine == "python":
        return False
    reason = native.why_not(controller, plant, c_names, p_names,
                            [d for _, d in PLANT_TO_CONTROLLER], [d for _, d in CONTROLLER_TO_PLANT])
    if reason is None:
        return True
    if engine == "native":
        raise native.NativeUnavailable(f"engine='native' cannot run: {reason}")
    native.note_fallback(reason)
    return False


@dataclass(frozen=True)
class LoopSettings:
    """What one run of the stepping loop needs besides the FMUs (checked by run_closed_loop)."""

    h: float
    t0: float
    t_end: float
    n_end: int                 # the run stops at step k = n_end at the latest
    ordering: str
    stop_on_path_done: bool
    record_every: int
    engine: str
    progress: Callable[[float, float], None] | None = None

    @property
    def gauss_seidel(self) -> bool:
        return self.ordering == "gauss-seidel"

    @property
    def n_rows(self) -> int:
        """Rows to preallocate: every record_every-th step, plus the final sample."""
        return self.n_end // self.record_every + 2

    @property
    def progress_every(self) -> int:
        return max(1, self.n_end // 100)


@dataclass
class _Wiring:
    """The connections of the loop as reader/writer objects and index vectors into the readers."""

    c_names: tuple[str, ...]
    p_names: tuple[str, ...]
    c_read: object
    p_read: object
    c_write: object
    p_write: object
    p_src: np.ndarray          # positions in p_names of the signals the controller reads
    c_src: np.ndarray          # positions in c_names of the signals the plant reads
    i_done: int                # position of path_done in c_names, -1 if not watched

    @classmethod
    def connect(cls, controller: Fmu, plant: Fmu, stop_on_path_done: bool) -> _Wiring:
        c_names = _recordable(controller)
        p_names = _recordable(plant)
        return cls(
            c_names=c_names, p_names=p_names,
            c_read=controller.reader(c_names), p_read=plant.reader(p_names),
            c_write=controller.writer([d for _, d in PLANT_TO_CONTROLLER]),
            p_write=plant.writer([d for _, d in CONTROLLER_TO_PLANT]),
            p_src=np.array([p_names.index(s) for s, _ in PLANT_TO_CONTROLLER]),
            c_src=np.array([c_names.index(s) for s, _ in CONTROLLER_TO_PLANT]),
            i_done=c_names.index("path_done") if stop_on_path_done else -1)


@dataclass
class _Records:
    """Preallocated sample rows; ``row`` of them are filled."""

    steps: np.ndarray
    c_rec: np.ndarray
    p_rec: np.ndarray
    row: int = 0

    @classmethod
    def allocate(cls, settings: LoopSettings, wiring: _Wiring) -> _Records:
        n_rows = settings.n_rows
        n_bytes = n_rows * (len(wiring.c_names) + len(wiring.p_names) + 1) * 8
        if n_bytes > _MAX_RECORD_BYTES:
            raise ValueError(
                f"recording {n_rows} samples would need {n_bytes / 1e9:.1f} GB; "
                f"raise record_every (now {settings.record_every}; ism-cosim run --record-every N) "
                "or h (--h), or lower t_end (--t-end)"
            )
        return cls(steps=np.empty(n_rows, dtype=np.int64),
                   c_rec=np.empty((n_rows, len(wiring.c_names))),
                   p_rec=np.empty((n_rows, len(wiring.p_names))))


def _initialise(controller: Fmu, plant: Fmu, wiring: _Wiring, t0: float,
                controller_params: dict, plant_params: dict) -> None:
    """Both FMUs in Initialization Mode, parameters set, the loop closed once at t0, so that the
    controller output at t0 is consistent with the plant's initial state (docs/design.md,
    "Master: connections and initialisation")."""
    controller.setup(t0)
    plant.setup(t0)
    controller.set_values(controller_params)
    plant.set_values(plant_params)
    wiring.c_write.write(wiring.p_read.read()[wiring.p_src])
    wiring.p_write.write(wiring.c_read.read()[wiring.c_src])
    plant.exit_init()
    controller.exit_init()


def _step_python(controller: Fmu, plant: Fmu, wiring: _Wiring, settings: LoopSettings,
                 rec: _Records) -> tuple[int, str]:
    """The reference stepping loop (cosim.engine.native runs the same FMI calls in C); returns the
    last step k and why the run stopped."""
    h, t0, n_end = settings.h, settings.t0, settings.n_end
    gauss_seidel = settings.gauss_seidel
    stop_on_path_done, i_done = settings.stop_on_path_done, wiring.i_done
    record_every, progress, progress_every = (settings.record_every, settings.progress,
                                              settings.progress_every)
    p_read, c_read, c_write, p_write = wiring.p_read, wiring.c_read, wiring.c_write, wiring.p_write
    p_src, c_src = wiring.p_src, wiring.c_src
    steps, c_rec, p_rec = rec.steps, rec.c_rec, rec.p_rec
    c_do_step = controller.do_step
    p_do_step = plant.do_step
    row = rec.row
    fmu_terminated = False
    k = 0
    while True:
        t = t0 + k * h
        p_out = p_read.read()                 # plant outputs at t_k (states: no feedthrough)
        if gauss_seidel:
            c_write.write(p_out[p_src])
            c_out = c_read.read()             # controller outputs from plant(t_k)
        else:
            c_out = c_read.read()             # controller outputs from plant(t_k-1)
        done = stop_on_path_done and c_out[i_done] != 0.0
        last = done or k >= n_end or fmu_terminated
        if last or k % record_every == 0:
            steps[row] = k
            c_rec[row] = c_out
            p_rec[row] = p_out
            row += 1
        if last:
            rec.row = row
            return k, ("path_done" if done else ("fmu_terminated" if fmu_terminated else "t_end"))
        if not gauss_seidel:
            c_write.write(p_out[p_src])       # used by the controller at the next step
        p_write.write(c_out[c_src])           # held by the plant over [t_k, t_k+1)
        fmu_terminated = c_do_step(t, h) | p_do_step(t, h)
        k += 1
        if progress is not None and k % progress_every == 0:
            progress(t0 + k * h, settings.t_end)


def _step_native(controller: Fmu, plant: Fmu, wiring: _Wiring, settings: LoopSettings,
                 rec: _Records) -> tuple[int, str]:
    row, k, stopped_by = native.run_steps(
        controller, plant, c_names=wiring.c_names, p_names=wiring.p_names,
        c_inputs=wiring.c_write.names, c_inputs_src=wiring.p_src, p_inputs=wiring.p_write.names,
        p_inputs_src=wiring.c_src, done_col=wiring.i_done, h=settings.h, t0=settings.t0,
        t_end=settings.t_end, n_end=settings.n_end, gauss_seidel=settings.gauss_seidel,
        record_every=settings.record_every, steps=rec.steps, c_rec=rec.c_rec, p_rec=rec.p_rec,
        progress=settings.progress, progress_every=settings.progress_every)
    rec.row = row
    return k, stopped_by


def _collect(controller: Fmu, plant: Fmu, wiring: _Wiring, settings: LoopSettings,
             rec: _Records, k: int, stopped_by: str, use_native: bool, stepping_seconds: float,
             controller_params: dict, plant_params: dict) -> CosimResult:
    row = rec.row
    steps = rec.steps[:row]
    arrays: dict[str, np.ndarray] = {"time": settings.t0 + steps * settings.h}
    for prefix, fmu, names, values in (("controller", controller, wiring.c_names, rec.c_rec),
                                       ("plant", plant, wiring.p_names, rec.p_rec)):
        for j, n in enumerate(names):
            arrays[f"{prefix}.{n}"] = values[:row, j].astype(_DTYPES[fmu.kind(n)])
    meta = {
        "h": settings.h,
        "t0": settings.t0,
        "t_end": settings.t_end,
        "ordering": settings.ordering,
        "record_every": settings.record_every,
        "steps": k,
        "t_final": settings.t0 + k * settings.h,
        "stopped_by": stopped_by,
        "engine": "native" if use_native else "python",
        "stepping_seconds": stepping_seconds,
        "stop_on_path_done": settings.stop_on_path_done,
        "controller_params": dict(controller_params),
        "plant_params": dict(plant_params),
        "controller_fmu": str(controller.path),
        "plant_fmu": str(plant.path),
        "controller_fmi_version": controller.fmi_version,
        "plant_fmi_version": plant.fmi_version,
        "controller_log": [str(m) for m in controller.log],
        "plant_log": [str(m) for m in plant.log],
    }
    return CosimResult(arrays=arrays, step=steps, meta=meta)


def _run(controller: Fmu, plant: Fmu, settings: LoopSettings, controller_params: dict,
         plant_params: dict) -> CosimResult:
    wiring = _Wiring.connect(controller, plant, settings.stop_on_path_done)
    rec = _Records.allocate(settings, wiring)
    use_native = _use_native(settings.engine, controller, plant, wiring.c_names, wiring.p_names)
    _initialise(controller, plant, wiring, settings.t0, controller_params, plant_params)
    started = time.perf_counter()
    step = _step_native if use_native else _step_python
    k, stopped_by = step(controller, plant, wiring, settings, rec)
    stepping_seconds = time.perf_counter() - started
    if settings.progress is not None:
        settings.progress(settings.t0 + k * settings.h, settings.t_end)
    controller.terminate()
    plant.terminate()
    return _collect(controller, plant, wiring, settings, rec, k, stopped_by, use_native,
                    stepping_seconds, controller_params, plant_params)
