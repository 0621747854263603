"""Load and talk to one co-simulation FMU through fmpy (docs/design.md, "Master" and "Importers").

:class:`Fmu` is the only place in the project that touches fmpy's low-level FMI API. It

- reads the model description, extracts the archive and instantiates ``FMU2Slave`` or
  ``FMU3Slave`` according to ``fmiVersion`` (both FMI versions are built from the same C
  sources, docs/design.md, "FMU framework: FMI 2 and FMI 3");
- collects the FMU's log messages in :attr:`Fmu.log` and puts them into every
  :class:`FmuError`, so that a user sees the FMU's own explanation (for example
  ``eq. (13) p range ...``) instead of a bare "status 3";
- sets and gets variables by name, typed by the declared type of the variable;
- offers :meth:`Fmu.reader` / :meth:`Fmu.writer`: preallocated ctypes buffers and cached value
  references for the master's hot loop (one ctypes call per variable type and step).
"""

from __future__ import annotations

import ctypes
import itertools
import math
import shutil
import tempfile
import weakref
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2Boolean,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Integer,
    fmi2Real,
    fmi2ValueReference,
)
from fmpy.fmi3 import (
    FMU3Slave,
    fmi3Boolean,
    fmi3Float64,
    fmi3Int32,
    fmi3ValueReference,
)

__all__ = ["Fmu", "FmuError", "UnknownVariableError", "LogMessage", "VariableReader", "VariableWriter"]

_STATUS_LABELS = ("OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING")

# Declared type -> kind used for value conversion in set().
_KIND_OF_TYPE = {
    # FMI 2.0
    "Real": "real",
    "Integer": "int",
    "Enumeration": "int",
    "Boolean": "bool",
    "String": "str",
    # FMI 3.0
    "Float64": "real",
    "Float32": "real",
    "Int8": "int",
    "UInt8": "int",
    "Int16": "int",
    "UInt16": "int",
    "Int32": "int",
    "UInt32": "int",
    "Int64": "int",
    "UInt64": "int",
}

# Name of fmpy's high-level get/set method suffix per FMI version and declared type.
_FMI2_ACCESSOR = {"Real": "Real", "Integer": "Integer", "Enumeration": "Integer",
                  "Boolean": "Boolean", "String": "String"}
_FMI3_ACCESSOR = {"Enumeration": "Int64"}  # every other FMI3 type name is its own suffix

# Types with a preallocated fast path: (ctype, low-level fmpy function name, takes nValues).
_FAST = {
    2: {"Real": (fmi2Real, "fmi2GetReal", "fmi2SetReal", False),
        "Integer": (fmi2Integer, "fmi2GetInteger", "fmi2SetInteger", False),
        "Boolean": (fmi2Boolean, "fmi2GetBoolean", "fmi2SetBoolean", False)},
    3: {"Float64": (fmi3Float64, "fmi3GetFloat64", "fmi3SetFloat64", True),
        "Int32": (fmi3Int32, "fmi3GetInt32", "fmi3SetInt32", True),
        "Boolean": (fmi3Boolean, "fmi3GetBoolean", "fmi3SetBoolean", True)},
}
_VR_CTYPE = {2: fmi2ValueReference, 3: fmi3ValueReference}

# How many of the most recent log messages an exception quotes.
_LOG_LINES_IN_ERRORS = 20


@dataclass(frozen=True)
class LogMessage:
    """One message the FMU sent to the logger callback."""

    status: str
    category: str
    message: str

    def __str__(self) -> str:
        cat = f" {self.category}" if self.category else ""
        return f"[{self.status}{cat}] {self.message}"


class UnknownVariableError(KeyError):
    """A variable name the FMU does not have (or cannot set); the message lists valid names."""

    def __str__(self) -> str:  # KeyError would show the repr of the message
        return str(self.args[0]) if self.args else ""


class FmuError(RuntimeError):
    """An FMI call failed (or the FMU was used wrongly); carries the FMU's log messages."""

    def __init__(self, message: str, *, instance: str = "", function: str | None = None,
                 status: int | None = None, log: Sequence[LogMessage] = ()):
        self.instance = instance
        self.function = function
        self.status = status
        self.log = list(log)
        text = message
        if self.log:
            shown = self.log[-_LOG_LINES_IN_ERRORS:]
            text += "\nFMU log messages" + (
                f" (last {len(shown)} of {len(self.log)})" if len(shown) < len(self.log) else ""
            ) + ":\n" + "\n".join(f"  {m}" for m in shown)
        super().__init__(text)


def _decode(b) -> str:
    if b is None:
        return ""
    if isinstance(b, bytes):
        return b.decode("utf-8", errors="replace")
    return str(b)


def status_label(status: int) -> str:
    """The FMI status name of a status code (fmi2Status and fmi3Status share the numbering)."""
    return _STATUS_LABELS[status] if 0 <= status < len(_STATUS_LABELS) else f"status {status}"


# --- FMI 2.0 logging -----------------------------------------------------------------------
# fmpy's FMI 2.0 logger proxy (fmpy/logging) formats the variadic message in C and forwards it
# to ONE process-wide Python callback (a static pointer in the proxy library).  A callback per
# instance would therefore silently route every FMU's messages to the last one created, so we
# register a single dispatcher and tell instances apart by the componentEnvironment pointer,
# which the FMU passes back unchanged.
_FMI2_LOG_TARGETS: weakref.WeakValueDictionary[int, Fmu] = weakref.WeakValueDictionary()
_FMI2_ENV_COUNTER = itertools.count(1)


def _fmi2_dispatch(env, instance_name, status, category, message):  # called from C
    fmu = _FMI2_LOG_TARGETS.get(env or 0)
    if fmu is not None:
        fmu._append_log(status, category, message)


_FMI2_LOGGER = fmi2CallbackLoggerTYPE(_fmi2_dispatch)
_FMI2_CALLOC = fmi2CallbackAllocateMemoryTYPE(calloc)
_FMI2_FREE = fmi2CallbackFreeMemoryTYPE(free)


class Fmu:
    """One instantiated co-simulation FMU (FMI 2.0 or 3.0) driven through fmpy.

    Life cycle (FMI 2.0 section 4.2.4 / FMI 3.0 section 4.2):
    ``Fmu(path)`` (instantiated) -> :meth:`setup` (initialization mode) -> :meth:`set` parameters
    and inputs, :meth:`get` -> :meth:`exit_init` (step mode) -> :meth:`do_step` ... ->
    :meth:`terminate` -> :meth:`free`.  The class is a context manager whose exit terminates
    (if needed) and frees the instance and deletes the extracted files, also after errors.
    """

    def __init__(self, path: str | Path, instance_name: str | None = None, *,
                 logging_on: bool = False):
        self.path = Path(path)
        if not self.path.is_file():
            raise FileNotFoundError(f"FMU not found: {self.path}")
        md = read_model_description(str(self.path))
        if md.coSimulation is None:
            raise FmuError(f"{self.path} does not support co-simulation")
        self.model_description = md
        self.fmi_version: str = md.fmiVersion
        self.fmi_major = int(md.fmiVersion.split(".")[0])
        if self.fmi_major not in (2, 3):
            raise FmuError(f"{self.path}: FMI {md.fmiVersion} is not supported (only 2.0 and 3.0)")
        self.model_identifier: str = md.coSimulation.modelIdentifier
        self.model_name: str = md.modelName
        self.instance_name = instance_name or self.model_identifier
        self.variables = {v.name: v for v in md.modelVariables}
        self.log: list[LogMessage] = []
        self._state = "instantiating"
        self._slave = None
        self._unzip_dir: str | None = None
        self._env_key = 0
        try:
            self._unzip_dir = extract(str(self.path), unzipdir=tempfile.mkdtemp(prefix="cosim_fmu_"))
            self._instantiate(logging_on)
        except BaseException:
            self._cleanup_files()
            raise
        self._state = "instantiated"

    # --- creation -------------------------------------------------------------------------
    def _instantiate(self, logging_on: bool) -> None:
        md = self.model_description
        common = dict(guid=md.guid, unzipDirectory=self._unzip_dir,
                      modelIdentifier=self.model_identifier, instanceName=self.instance_name)
        if self.fmi_major == 2:
            from fmpy.logging import addLoggerProxy

            self._env_key = next(_FMI2_ENV_COUNTER)
            _FMI2_LOG_TARGETS[self._env_key] = self
            callbacks = fmi2CallbackFunctions()
            callbacks.logger = _FMI2_LOGGER
            callbacks.allocateMemory = _FMI2_CALLOC
            callbacks.freeMemory = _FMI2_FREE
            callbacks.componentEnvironment = self._env_key
            addLoggerProxy(ctypes.byref(callbacks))
            self._callbacks = callbacks  # the FMU keeps a pointer to it: keep it alive
            slave = self._instantiate_slave(FMU2Slave(**common), "fmi2Instantiate",
                                            callbacks=callbacks, loggingOn=logging_on)
        else:
            def log_message(env, status, category, message):  # called from C
                self._append_log(status, category, message)

            self._log_closure = log_message  # kept alive with the instance
            slave = self._instantiate_slave(FMU3Slave(**common), "fmi3InstantiateCoSimulation",
                                            loggingOn=logging_on, logMessage=log_message)
            # Preallocated out-arguments of fmi3DoStep (fmpy's doStep allocates four per call).
            self._ds_out = (fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Float64())
            self._ds_refs = tuple(ctypes.byref(o) for o in self._ds_out)
        self._slave = slave

    def _instantiate_slave(self, slave, function: str, **kwargs):
        """Instantiate ``slave``; on failure unload its library (no instance holds it) and raise
        an FmuError naming ``function``, with the log so far."""
        try:
            slave.instantiate(**kwargs)
        except Exception as e:
            slave.freeLibrary()
            raise self._error(f"{function} failed: {e}") from e
        return slave

    def _append_log(self, status, category, message) -> None:
        self.log.append(LogMessage(status_label(int(status)), _decode(category), _decode(message)))

    def _error(self, message: str, exc: FMICallException | None = None) -> FmuError:
        return FmuError(
            f"{self.instance_name} ({self.model_identifier}, FMI {self.fmi_version}): {message}",
            instance=self.instance_name,
            function=getattr(exc, "function", None),
            status=getattr(exc, "status", None),
            log=self.log,
        )

    def _call(self, what: str, fn, *args):
        """Call an fmpy method, turning fmpy's bare status exception into an FmuError with log."""
        try:
            return fn(*args)
        except FMICallException as e:
            raise self._error(f"{what} failed with status {status_label(e.status)}", e) from e

    # --- introspection --------------------------------------------------------------------
    def _names(self, *causalities: str) -> tuple[str, ...]:
        return tuple(v.name for v in self.model_description.modelVariables
                     if v.causality in causalities)

    @property
    def output_names(self) -> tuple[str, ...]:
        """Names of the variables with causality ``output``, in model-description order."""
        return self._names("output")

    @property
    def input_names(self) -> tuple[str, ...]:
        return self._names("input")

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return self._names("parameter")

    @property
    def settable_names(self) -> tuple[str, ...]:
        """Parameters and inputs: the variables :meth:`set` accepts."""
        return self._names("parameter", "input")

    def variable(self, name: str):
        """The fmpy ``ScalarVariable`` called ``name``; KeyError lists the valid names."""
        try:
            return self.variables[name]
        except KeyError:
            raise UnknownVariableError(
                f"{self.instance_name} ({self.model_identifier}) has no variable {name!r}; "
                f"variables: {', '.join(sorted(self.variables))}"
            ) from None

    def kind(self, name: str) -> str:
        """'real', 'int', 'bool' or 'str' for the declared type of ``name``."""
        return _KIND_OF_TYPE[self.variable(name).type]

    @property
    def state(self) -> str:
        return self._state

    # --- life cycle -----------------------------------------------------------------------
    def _require(self, *states: str, action: str) -> None:
        if self._state not in states:
            raise FmuError(
                f"{self.instance_name}: cannot {action} in state {self._state!r} "
                f"(allowed in: {', '.join(states)})"
            )

    def setup(self, start_time: float = 0.0, stop_time: float | None = None,
              tolerance: float | None = None) -> None:
        """Enter initialization mode (FMI 2.0: fmi2SetupExperiment + fmi2EnterInitializationMode;
        FMI 3.0: fmi3EnterInitializationMode), with the experiment's start time."""
        self._require("instantiated", action="set up the experiment")
        s = self._slave
        if self.fmi_major == 2:
            self._call("fmi2SetupExperiment", s.setupExperiment, tolerance, float(start_time), stop_time)
            self._call("fmi2EnterInitializationMode", s.enterInitializationMode)
        else:
            self._call("fmi3EnterInitializationMode", s.enterInitializationMode,
                       tolerance, float(start_time), stop_time)
        self._state = "initialization"

    def exit_init(self) -> None:
        """Leave initialization mode; the FMUs check their parameters here (eq. (10)-(19))."""
        self._require("initialization", action="exit initialization mode")
        name = f"fmi{self.fmi_major}ExitInitializationMode"
        self._state = "error"  # until the call succeeds
        self._call(name, self._slave.exitInitializationMode)
        self._state = "step"

    def do_step(self, t: float, h: float) -> bool:
        """One communication step from ``t`` of length ``h``.

        Returns True if the FMU asked to end the simulation (FMI 3.0 ``terminateSimulation``;
        always False for FMI 2.0, where a failing step raises instead).
        """
        if self.fmi_major == 2:
            try:
                self._slave.fmi2DoStep(self._slave.component, t, h, 1)
            except FMICallException as e:
                self._state = "error"
                raise self._error(f"fmi2DoStep(t={t!r}, h={h!r}) failed with status "
                                  f"{status_label(e.status)}", e) from e
            return False
        try:
            self._slave.fmi3DoStep(self._slave.component, t, h, True, *self._ds_refs)
        except FMICallException as e:
            self._state = "error"
            raise self._error(f"fmi3DoStep(t={t!r}, h={h!r}) failed with status "
                              f"{status_label(e.status)}", e) from e
        return bool(self._ds_out[1].value)

    def terminate(self) -> None:
        if self._state in ("instantiated", "terminated", "freed"):
            return
        self._require("initialization", "step", "error", action="terminate")
        try:
            self._call(f"fmi{self.fmi_major}Terminate", self._slave.terminate)
        finally:
            self._state = "terminated"

    def free(self) -> None:
        """Free the instance, unload the library and delete the extracted files (idempotent)."""
        if self._state == "freed":
            return
        try:
            if self._slave is not None:
                self._slave.freeInstance()
        finally:
            self._slave = None
            self._state = "freed"
            if self._env_key:
                _FMI2_LOG_TARGETS.pop(self._env_key, None)
            self._cleanup_files()

    def close(self) -> None:
        """terminate() if needed, then free(); errors while terminating do not prevent freeing."""
        try:
            if self._state in ("initialization", "step", "error"):
                self.terminate()
        except FmuError:
            pass  # an FMU in an error state may refuse fmiTerminate; freeing is still allowed
        finally:
            self.free()

    def _cleanup_files(self) -> None:
        if self._unzip_dir is not None:
            shutil.rmtree(self._unzip_dir, ignore_errors=True)
            self._unzip_dir = None

    def __enter__(self) -> Fmu:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):  # last resort; normal code uses close() or the context manager
        try:
            if getattr(self, "_state", "freed") != "freed":
                self.close()
        except Exception:
            pass

    def __repr__(self) -> str:
        return (f"Fmu({str(self.path)!r}, instance={self.instance_name!r}, "
                f"FMI {self.fmi_version}, state={self._state!r})")

    # --- values by name (not for the hot loop) ---------------------------------------------
    def _accessor(self, type_name: str) -> str:
        if self.fmi_major == 2:
            return _FMI2_ACCESSOR[type_name]
        return _FMI3_ACCESSOR.get(type_name, type_name)

    def _convert(self, name: str, value):
        """Convert a Python value to what the declared type of ``name`` needs (clear TypeError)."""
        kind = self.kind(name)
        where = f"{self.instance_name}.{name} ({self.variable(name).type})"
        if kind == "str":
            if not isinstance(value, str):
                raise TypeError(f"{where} needs a str, got {value!r}")
            return value
        if isinstance(value, (str, bytes)):
            raise TypeError(f"{where} needs a number, got {value!r}")
        if kind == "real":
            try:
                return float(value)
            except (TypeError, ValueError):
                raise TypeError(f"{where} needs a real number, got {value!r}") from None
        if kind == "int":
            try:
                f = float(value)
            except (TypeError, ValueError):
                raise TypeError(f"{where} needs an integer, got {value!r}") from None
            if not (math.isfinite(f) and f.is_integer()):
                raise TypeError(f"{where} needs an integer, got {value!r}")
            return int(f)
        # bool: accept Python/numpy booleans and the integers 0 and 1 only
        if isinstance(value, (bool, np.bool_)) or value in (0, 1):
            return bool(value)
        raise TypeError(f"{where} needs a bool, got {value!r}")

    def set_values(self, values: Mapping[str, object]) -> None:
        """Set parameters / inputs by name, each converted to its declared type.

        Names are checked first, so nothing is set if one of them is unknown.
        """
        settable = set(self.settable_names)
        groups: dict[str, tuple[list[int], list]] = {}
        for name, value in values.items():
            if name not in settable:
                what = ("unknown variable" if name not in self.variables
                        else f"{self.variables[name].causality} variable (not settable)")
                raise UnknownVariableError(
                    f"{self.instance_name} ({self.model_identifier}): cannot set {name!r}: {what}; "
                    f"settable variables: {', '.join(self.settable_names)}"
                )
            var = self.variables[name]
            vrs, vals = groups.setdefault(var.type, ([], []))
            vrs.append(var.valueReference)
            vals.append(self._convert(name, value))
        for type_name, (vrs, vals) in groups.items():
            acc = self._accessor(type_name)
            names = [n for n in values if self.variables[n].type == type_name]
            self._call(f"set{acc}({', '.join(f'{n}={values[n]!r}' for n in names)})",
                       getattr(self._slave, "set" + acc), vrs, vals)

    def set(self, **values) -> None:
        """Keyword form of :meth:`set_values`: ``fmu.set(p=0.182, path="paper")``."""
        self.set_values(values)

    def get(self, names: str | Iterable[str]):
        """Values of one variable (``get("x")`` -> value) or several (``get([...])`` -> dict)."""
        single = isinstance(names, str)
        name_list = [names] if single else list(names)
        groups: dict[str, list[str]] = {}
        for n in name_list:
            groups.setdefault(self.variable(n).type, []).append(n)
        out = {}
        for type_name, ns in groups.items():
            acc = self._accessor(type_name)
            vals = self._call(f"get{acc}({', '.join(ns)})", getattr(self._slave, "get" + acc),
                              [self.variables[n].valueReference for n in ns])
            kind = _KIND_OF_TYPE[type_name]
            for n, v in zip(ns, vals):
                if kind == "bool":
                    v = bool(v)
                elif kind == "str":
                    v = _decode(v)
                out[n] = v
        return out[names] if single else {n: out[n] for n in name_list}

    # --- hot loop -------------------------------------------------------------------------
    def reader(self, names: Sequence[str]) -> VariableReader:
        """A reader of ``names`` into one reused float64 vector (see :class:`VariableReader`)."""
        return VariableReader(self, names)

    def writer(self, names: Sequence[str]) -> VariableWriter:
        """A writer of ``names`` from a float vector (see :class:`VariableWriter`)."""
        return VariableWriter(self, names)

    def _fast_blocks(self, names: Sequence[str], getter: bool):
        """Group ``names`` by type into preallocated (function, args, numpy view, index) blocks."""
        if self._slave is None:
            raise FmuError(f"{self.instance_name}: the FMU has been freed")
        table = _FAST[self.fmi_major]
        by_type: dict[str, list[int]] = {}
        for i, n in enumerate(names):
            t = self.variable(n).type
            if t not in table:
                raise TypeError(
                    f"{self.instance_name}.{n}: type {t} has no fast path "
                    f"(supported: {', '.join(table)})"
                )
            by_type.setdefault(t, []).append(i)
        blocks = []
        vr_ctype = _VR_CTYPE[self.fmi_major]
        for t, idx in by_type.items():
            ctype, get_name, set_name, takes_n = table[t]
            n = len(idx)
            vr = (vr_ctype * n)(*(self.variables[names[i]].valueReference for i in idx))
            buf = (ctype * n)()
            view = np.ctypeslib.as_array(buf)
            fn = getattr(self._slave, get_name if getter else set_name)
            args = (self._slave.component, vr, n, buf) + ((n,) if takes_n else ())
            # A slice is cheaper than fancy indexing when the block is contiguous.
            index = slice(idx[0], idx[-1] + 1) if idx == list(range(idx[0], idx[-1] + 1)) \
                else np.asarray(idx)
            blocks.append((fn, args, view, index))  # args keep vr and buf alive
        return blocks


class VariableReader:
    """Reads a fixed list of numeric variables with one FMI call per type (hot loop).

    Value references and value buffers are allocated once; :meth:`read` returns the same
    float64 vector every time (Booleans as 0.0 / 1.0), overwritten in place.
    """

    def __init__(self, fmu: Fmu, names: Sequence[str]):
        self.fmu = fmu
        self.names = tuple(names)
        self.values = np.zeros(len(self.names))
        self._blocks = fmu._fast_blocks(self.names, getter=True)

    def read(self) -> np.ndarray:
        values = self.values
        try:
            for fn, args, view, index in self._blocks:
                fn(*args)
                values[index] = view
        except FMICallException as e:
            raise self.fmu._error(f"reading {', '.join(self.names)} failed with status "
                                  f"{status_label(e.status)}", e) from e
        return values

    def index(self, name: str) -> int:
        return self.names.index(name)


class VariableWriter:
    """Writes a fixed list of numeric inputs with one FMI call per type (hot loop)."""

    def __init__(self, fmu: Fmu, names: Sequence[str]):
        self.fmu = fmu
        self.names = tuple(names)
        self._blocks = fmu._fast_blocks(self.names, getter=False)

    def write(self, values) -> None:
        """Set the inputs to ``values`` (a float vector in the order of :attr:`names`)."""
        try:
            for fn, args, view, index in self._blocks:
                view[:] = values[index]
                fn(*args)
        except FMICallException as e:
            raise self.fmu._error(
                f"setting {', '.join(f'{n}={v!r}' for n, v in zip(self.names, values))} "
                f"failed with status {status_label(e.status)}", e) from e
