"""Native stepping path of the master: the loop of :func:`cosim.engine.master.run_closed_loop` in C.

fmpy still loads, instantiates, initialises and terminates the FMUs (:class:`cosim.engine.fmus.Fmu`);
only the communication steps run in ``stepper.c``, which calls the FMUs' own FMI functions
through the addresses fmpy resolved and records into the master's preallocated numpy arrays.
It performs the same FMI calls in the same order as the Python loop in ``cosim/engine/master.py`` (the
readable reference), so the results are bit-identical (``tests/cosim/test_native_stepper.py``).

The shared library is compiled (``fmu_build/native.py``) when the package is built, or in a
checkout by ``python build_fmu.py``, and ships in the package; :mod:`cosim.engine.locate` finds it
(the environment variable ``ISM_COSIM_NATIVE_LIB`` points to another copy; the tests use a
freshly built one).  A library built from other sources than the ``stepper.c``
beside this file is refused, so a stale build never runs.
"""

from __future__ import annotations

import ctypes
import hashlib
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from ..locate import ENV_LIBRARY, NATIVE_BUILD_HINT, library_filename
from ..locate import native_library as library_path

__all__ = ["SOURCE", "ENV_LIBRARY", "library_filename", "library_path",
           "source_digest", "unavailable_reason", "why_not", "note_fallback", "run_steps",
           "NativeUnavailable"]

SOURCE = Path(__file__).resolve().parent / "stepper.c"
ABI = 2                      # ISM_STEPPER_ABI in stepper.c
MAX_VARS = 64                # ISM_MAX_VARS in stepper.c

# ism_state.stopped / error_call codes of stepper.c
_STOPPED = {1: "path_done", 2: "t_end", 3: "fmu_terminated"}
_STOPPED_ERROR = 4
_CALLS = {1: "get_real", 2: "get_boolean", 3: "set_real", 4: "do_step", 5: "get_integer"}

# Declared types the native loop handles: outputs read as reals, Booleans or integers, inputs
# set as reals.
_REAL_TYPES = {2: "Real", 3: "Float64"}
_INTEGER_TYPES = {2: "Integer", 3: "Int32"}


class NativeUnavailable(RuntimeError):
    """The native stepping path cannot run here; the message says why and what to do."""


def source_digest() -> str:
    """Digest of stepper.c, compiled into the library to recognise stale builds."""
    return hashlib.sha256(SOURCE.read_bytes()).hexdigest()[:16]


# --- ctypes mirror of the structs in stepper.c -----------------------------------------------
_u32p = ctypes.POINTER(ctypes.c_uint32)


class _Fmu(ctypes.Structure):
    _fields_ = [("fmi_major", ctypes.c_int32), ("instance", ctypes.c_void_p),
                ("get_real", ctypes.c_void_p), ("get_boolean", ctypes.c_void_p),
                ("set_real", ctypes.c_void_p), ("do_step", ctypes.c_void_p),
                ("n_outputs", ctypes.c_uint32),
                ("n_real", ctypes.c_uint32), ("real_vr", _u32p), ("real_col", _u32p),
                ("n_boolean", ctypes.c_uint32), ("boolean_vr", _u32p), ("boolean_col", _u32p),
                ("get_integer", ctypes.c_void_p),
                ("n_integer", ctypes.c_uint32), ("integer_vr", _u32p), ("integer_col", _u32p),
                ("n_inputs", ctypes.c_uint32), ("input_vr", _u32p), ("input_src_col", _u32p)]


class _Loop(ctypes.Structure):
    _fields_ = [("h", ctypes.c_double), ("t0", ctypes.c_double), ("n_end", ctypes.c_int64),
                ("gauss_seidel", ctypes.c_int32), ("done_col", ctypes.c_int32),
                ("record_every", ctypes.c_int64), ("n_rows", ctypes.c_int64),
                ("steps", ctypes.POINTER(ctypes.c_int64)),
                ("controller_rec", ctypes.POINTER(ctypes.c_double)),
                ("plant_rec", ctypes.POINTER(ctypes.c_double))]


class _State(ctypes.Structure):
    _fields_ = [("k", ctypes.c_int64), ("row", ctypes.c_int64),
                ("fmu_terminated", ctypes.c_int32), ("stopped", ctypes.c_int32),
                ("error_fmu", ctypes.c_int32), ("error_call", ctypes.c_int32),
                ("error_status", ctypes.c_int32), ("error_time", ctypes.c_double)]


# --- loading ---------------------------------------------------------------------------------
_loaded: dict[Path, ctypes.CDLL | NativeUnavailable] = {}


def _load() -> ctypes.CDLL:
    path = library_path()
    cached = _loaded.get(path)
    if cached is None:
        try:
            cached = _open(path)
        except NativeUnavailable as e:
            cached = e
        _loaded[path] = cached
    if isinstance(cached, NativeUnavailable):
        raise cached
    return cached


def _open(path: Path) -> ctypes.CDLL:
    if not path.is_file():
        raise NativeUnavailable(f"the native stepper library {path} does not exist; {NATIVE_BUILD_HINT}")
    try:
        lib = ctypes.CDLL(str(path))
        lib.ism_stepper_abi.restype = ctypes.c_int
        lib.ism_stepper_source_digest.restype = ctypes.c_char_p
        lib.ism_stepper_sizeof.restype = ctypes.c_size_t
        lib.ism_stepper_sizeof.argtypes = [ctypes.c_int]
        lib.ism_run_steps.restype = ctypes.c_int
        lib.ism_run_steps.argtypes = [ctypes.POINTER(_Fmu), ctypes.POINTER(_Fmu),
                                      ctypes.POINTER(_Loop), ctypes.POINTER(_State), ctypes.c_int64]
    except (OSError, AttributeError) as e:
        raise NativeUnavailable(f"cannot load the native stepper library {path}: {e}; "
                                f"{NATIVE_BUILD_HINT}") from None
    digest = lib.ism_stepper_source_digest().decode()
    if SOURCE.is_file() and digest != source_digest():
        raise NativeUnavailable(f"the native stepper library {path} was built from other sources "
                                f"than {SOURCE} (stale build); {NATIVE_BUILD_HINT}")
    sizes = tuple(lib.ism_stepper_sizeof(i) for i in range(3))
    expected = (ctypes.sizeof(_Fmu), ctypes.sizeof(_Loop), ctypes.sizeof(_State))
    if lib.ism_stepper_abi() != ABI or sizes != expected:
        raise NativeUnavailable(f"the native stepper library {path} does not match this version of "
                                f"cosim.engine.native (ABI/struct sizes differ); "
                                f"{NATIVE_BUILD_HINT}")
    return lib


def unavailable_reason() -> str | None:
    """Why the native library cannot be used (None if it can)."""
    try:
        _load()
    except NativeUnavailable as e:
        return str(e)
    return None


def why_not(controller, plant, c_names: Sequence[str], p_names: Sequence[str],
            c_inputs: Sequence[str], p_inputs: Sequence[str]) -> str | None:
    """Why these two FMUs cannot run on the native path (None if they can)."""
    reason = unavailable_reason()
    if reason:
        return reason
    for fmu, outputs, inputs in ((controller, c_names, c_inputs), (plant, p_names, p_inputs)):
        real = _REAL_TYPES[fmu.fmi_major]
        for n in outputs:
            if fmu.variable(n).type not in (real, "Boolean", _INTEGER_TYPES[fmu.fmi_major]):
                return (f"{fmu.instance_name}.{n} is of type {fmu.variable(n).type}; the native "
                        f"loop records only {real}, Boolean and {_INTEGER_TYPES[fmu.fmi_major]} "
                        f"outputs")
        for n in inputs:
            if fmu.variable(n).type != real:
                return (f"{fmu.instance_name}.{n} is of type {fmu.variable(n).type}; the native "
                        f"loop sets only {real} inputs")
        if max(len(outputs), len(inputs)) > MAX_VARS:
            return f"{fmu.instance_name} has more than {MAX_VARS} recorded outputs or inputs"
    return None


_noted: set[str] = set()


def note_fallback(reason: str) -> None:
    """Say once per process (per reason) that the Python master runs instead, and why."""
    if reason not in _noted:
        _noted.add(reason)
        warnings.warn(f"run_closed_loop: using the Python master, the native stepping path is "
                      f"unavailable: {reason}", RuntimeWarning, stacklevel=3)


# --- running ---------------------------------------------------------------------------------
def _u32(values) -> np.ndarray:
    return np.ascontiguousarray(values, dtype=np.uint32)


def _ptr(a: np.ndarray, ctype):
    return a.ctypes.data_as(ctypes.POINTER(ctype))


def _fmu_struct(fmu, outputs: Sequence[str], inputs: Sequence[str], input_src_col, keep: list):
    """The ism_fmu of one Fmu; ``keep`` holds the arrays the struct points into."""
    slave = fmu._slave
    if slave is None:
        raise NativeUnavailable(f"{fmu.instance_name}: the FMU has been freed")
    v = fmu.fmi_major
    real = _REAL_TYPES[v]
    names = ("fmi2GetReal", "fmi2GetBoolean", "fmi2SetReal", "fmi2DoStep", "fmi2GetInteger") \
        if v == 2 else ("fmi3GetFloat64", "fmi3GetBoolean", "fmi3SetFloat64", "fmi3DoStep",
                        "fmi3GetInt32")
    # The raw addresses of the FMU's functions, as fmpy resolved them from its shared library.
    fns = [ctypes.cast(getattr(slave.dll, n), ctypes.c_void_p).value for n in names]
    real_col = [i for i, n in enumerate(outputs) if fmu.variable(n).type == real]
    bool_col = [i for i, n in enumerate(outputs) if fmu.variable(n).type == "Boolean"]
    int_col = [i for i, n in enumerate(outputs) if fmu.variable(n).type == _INTEGER_TYPES[v]]
    arrays = [_u32([fmu.variable(outputs[i]).valueReference for i in real_col]), _u32(real_col),
              _u32([fmu.variable(outputs[i]).valueReference for i in bool_col]), _u32(bool_col),
              _u32([fmu.variable(n).valueReference for n in inputs]), _u32(input_src_col),
              _u32([fmu.variable(outputs[i]).valueReference for i in int_col]), _u32(int_col)]
    keep.extend(arrays)
    p = [_ptr(a, ctypes.c_uint32) for a in arrays]
    return _Fmu(fmi_major=v, instance=slave.component, get_real=fns[0], get_boolean=fns[1],
                set_real=fns[2], do_step=fns[3], n_outputs=len(outputs),
                n_real=len(real_col), real_vr=p[0], real_col=p[1],
                n_boolean=len(bool_col), boolean_vr=p[2], boolean_col=p[3],
                get_integer=fns[4], n_integer=len(int_col), integer_vr=p[6], integer_col=p[7],
                n_inputs=len(inputs), input_vr=p[4], input_src_col=p[5])


def run_steps(controller, plant, *, c_names: Sequence[str], p_names: Sequence[str],
              c_inputs: Sequence[str], c_inputs_src: Sequence[int],
              p_inputs: Sequence[str], p_inputs_src: Sequence[int], done_col: int,
              h: float, t0: float, t_end: float, n_end: int, gauss_seidel: bool,
              record_every: int, steps: np.ndarray, c_rec: np.ndarray, p_rec: np.ndarray,
              progress: Callable[[float, float], None] | None, progress_every: int):
    """Run the master's stepping loop in C; returns ``(rows, k, stopped_by)``.

    ``c_inputs_src[i]`` is the column of the plant's record row that feeds controller input
    ``c_inputs[i]`` (and vice versa); ``done_col`` the controller column of ``path_done`` (-1:
    no stop on it).  The loop runs in chunks of ``progress_every`` steps; between chunks Python
    calls ``progress`` exactly where the Python loop would, and can handle Ctrl-C.
    An FMI error raises the same :class:`~cosim.engine.fmus.FmuError` as the Python loop.
    """
    lib = _load()
    for a, dtype in ((steps, np.int64), (c_rec, np.float64), (p_rec, np.float64)):
        if a.dtype != dtype or not a.flags.c_contiguous or not a.flags.writeable:
            raise ValueError("records must be writeable C-contiguous int64 / float64 arrays")
    if c_rec.shape != (len(steps), len(c_names)) or p_rec.shape != (len(steps), len(p_names)):
        raise ValueError("record shapes do not match the recorded names")
    keep: list = []
    c = _fmu_struct(controller, c_names, c_inputs, c_inputs_src, keep)
    p = _fmu_struct(plant, p_names, p_inputs, p_inputs_src, keep)
    loop = _Loop(h=h, t0=t0, n_end=n_end, gauss_seidel=int(gauss_seidel), done_col=done_col,
                 record_every=record_every, n_rows=len(steps),
                 steps=_ptr(steps, ctypes.c_int64), controller_rec=_ptr(c_rec, ctypes.c_double),
                 plant_rec=_ptr(p_rec, ctypes.c_double))
    state = _State()
    refs = (ctypes.byref(c), ctypes.byref(p), ctypes.byref(loop), ctypes.byref(state))
    while True:
        rc = lib.ism_run_steps(*refs, state.k + progress_every)
        if rc == 0:
            if progress is not None:
                progress(t0 + state.k * h, t_end)
            continue
        if rc == 1:
            return state.row, state.k, _STOPPED[state.stopped]
        if rc == -1 and state.stopped == _STOPPED_ERROR:
            raise _fmi_error(controller if state.error_fmu == 0 else plant, state,
                             c_names if state.error_fmu == 0 else p_names,
                             c_inputs if state.error_fmu == 0 else p_inputs, h)
        raise RuntimeError(f"native stepper refused its arguments (code {rc}); this is a bug")


def _fmi_error(fmu, state: _State, outputs, inputs, h):
    """The FmuError the Python loop raises for the same failing call (cosim/engine/fmus.py)."""
    from fmpy.fmi1 import FMICallException

    status = state.error_status
    from ..fmus import status_label

    label = status_label(status)
    call = _CALLS.get(state.error_call, "?")
    v = fmu.fmi_major
    t = state.error_time
    if call == "do_step":
        fn = f"fmi{v}DoStep"
        what = f"{fn}(t={t!r}, h={h!r})"
        fmu._state = "error"
    elif call == "set_real":
        fn = "fmi2SetReal" if v == 2 else "fmi3SetFloat64"
        what = f"setting {', '.join(inputs)} (at t={t!r})"
    else:
        fn = {("get_real", 2): "fmi2GetReal", ("get_real", 3): "fmi3GetFloat64",
              ("get_boolean", 2): "fmi2GetBoolean", ("get_boolean", 3): "fmi3GetBoolean",
              ("get_integer", 2): "fmi2GetInteger", ("get_integer", 3): "fmi3GetInt32"}[(call, v)]
        what = f"reading {', '.join(outputs)} (at t={t!r})"
    return fmu._error(f"{what} failed with status {label}", FMICallException(fn, status))
