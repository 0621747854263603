#!/usr/bin/env python3
"""Random FMI call sequences against the FMUs' binaries, straight through ctypes.

    python tests/fuzz_fmi.py --fmu-dir cosim/data/fmu                   # every FMU, both versions
    python tests/fuzz_fmi.py --fmu-dir cosim/data/fmu --batches 1000    # a longer run
    python tests/fuzz_fmi.py --fmu-dir cosim/data/fmu --sanitize        # also ASan/UBSan rebuilds
    python tests/fuzz_fmi.py --fmu cosim/data/fmu/fmi2/DubinsPlant.fmu --seed 1234 --batches 1
    (cosim/data/fmu is where `python build_fmu.py` writes; any `--out` folder of it works too)

Each batch is one child process (this script with ``--child``) that runs ``--calls`` random
FMI calls on one binary: calls in every state and in the wrong state, invalid value references,
NaN/inf/huge values, empty, non-ASCII, invalid UTF-8 and very long strings, unknown names,
wrong times and zero/negative/huge steps, FMU states got, set, freed and serialised, and
images deserialised whole, flipped, cut, extended, random or forged (payload changed, checksum
recomputed), with the valid call sequence favoured so that Step Mode is reached. The child
fails (exit status 1, with the seed) when

- a Real read with status OK is not finite, or a Boolean is neither 0 nor 1;
- a set call that returned an error changed a value (sets are all or nothing);
- a call on an instance returned an error without a log message saying why.

A crash of the child (a signal, an ASan/UBSan report) or a hang (``--timeout`` per batch) fails
the batch too; the seed reproduces it (``--seed S --batches 1``). With ``--sanitize`` each FMU
is rebuilt from its own sources/ (as buildDescription.xml lists them) with
``-fsanitize=address,undefined`` and fuzzed with the sanitizer runtime preloaded and leak
detection on; a leak is reported when its allocation stack passes through the FMU's sources.

The fuzzer is written against ctypes rather than fmpy's FMU classes because it must pass what
those classes never do (NULL arrays, nValues != nValueReferences, unknown interface types).
"""
from __future__ import annotations

import argparse
import ctypes
import math
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from ctypes import (CFUNCTYPE, POINTER, Structure, byref, c_bool, c_char_p, c_double, c_int,
                    c_int32, c_size_t, c_uint32, c_void_p)
from pathlib import Path

#: The compiler flags of every sanitized build here (also tests/paths/test_path_c.py's harness).
SANITIZE_FLAGS = ("-fsanitize=address,undefined", "-fno-sanitize-recover=undefined",
                  "-fno-omit-frame-pointer")
KNOWN_STRINGS = (b"paper", b"straight", b"circle", b"none", b"constant", b"sine", b"random",
                 b"telegraph")
DBL_MAX = sys.float_info.max


class Finding(AssertionError):
    """A property the FMU must keep was broken (not a crash: those kill the child)."""


# ---- loading an FMU ---------------------------------------------------------------------------

def unzip(fmu: Path, into: Path) -> Path:
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(into)
    return into


def binary_of(unzipped: Path, version: int, model: str) -> Path:
    platform = "linux64" if version == 2 else "x86_64-linux"
    return unzipped / "binaries" / platform / f"{model}.so"


def read_variables(unzipped: Path):
    """(version, model name, instantiation token, variables) from modelDescription.xml."""
    from fmpy import read_model_description

    md = read_model_description(str(unzipped))
    version = int(md.fmiVersion[0])
    return version, md.coSimulation.modelIdentifier, md.guid, md.modelVariables


def sanitized_binary(unzipped: Path, out: Path) -> Path:
    """Rebuild the FMU's binary from its own sources/ with ASan and UBSan (UB aborts)."""
    from fmpy import read_model_description

    md = read_model_description(str(unzipped))
    files = md.buildConfigurations[0].sourceFileSets[0].sourceFiles
    src = unzipped / "sources"
    cmd = [os.environ.get("CC", "cc"), "-std=c99", "-g", "-O1", "-shared", "-fPIC",
           *SANITIZE_FLAGS, f"-I{src}", "-o", str(out),
           *(str(src / f) for f in files), "-lm"]
    subprocess.run(cmd, check=True, capture_output=True)
    return out


def asan_runtime() -> str | None:
    """Path of the compiler's ASan runtime (to preload into the Python child), or None."""
    try:
        path = subprocess.run([os.environ.get("CC", "cc"), "-print-file-name=libasan.so"],
                              capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None
    return path if os.path.isabs(path) and os.path.exists(path) else None


# ---- ctypes bindings --------------------------------------------------------------------------

FMI2_LOGGER = CFUNCTYPE(None, c_void_p, c_char_p, c_int, c_char_p, c_char_p, c_char_p)
FMI2_ALLOC = CFUNCTYPE(c_void_p, c_size_t, c_size_t)
FMI2_FREE = CFUNCTYPE(None, c_void_p)
FMI2_STEP_FINISHED = CFUNCTYPE(None, c_void_p, c_int)
FMI3_LOG = CFUNCTYPE(None, c_void_p, c_int, c_char_p, c_char_p)
FMI3_INTERMEDIATE = CFUNCTYPE(None, c_void_p, c_double, c_bool, c_bool, c_bool, c_bool,
                              POINTER(c_bool), POINTER(c_double))


class Fmi2Callbacks(Structure):
    _fields_ = [("logger", FMI2_LOGGER), ("allocateMemory", FMI2_ALLOC),
                ("freeMemory", FMI2_FREE), ("stepFinished", FMI2_STEP_FINISHED),
                ("componentEnvironment", c_void_p)]


def bind(lib: ctypes.CDLL, version: int) -> None:
    """Declare the prototypes of the FMI functions the fuzzer calls."""
    def proto(name, restype, *argtypes):
        f = getattr(lib, name)
        f.restype, f.argtypes = restype, list(argtypes)

    C = c_void_p
    if version == 2:
        proto("fmi2Instantiate", C, c_char_p, c_int, c_char_p, c_char_p, POINTER(Fmi2Callbacks),
              c_int, c_int)
        proto("fmi2FreeInstance", None, C)
        proto("fmi2SetupExperiment", c_int, C, c_int, c_double, c_double, c_int, c_double)
        for n in ("fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate",
                  "fmi2Reset", "fmi2CancelStep"):
            proto(n, c_int, C)
        proto("fmi2DoStep", c_int, C, c_double, c_double, c_int)
        proto("fmi2SetDebugLogging", c_int, C, c_int, c_size_t, POINTER(c_char_p))
        proto("fmi2GetStatus", c_int, C, c_int, POINTER(c_int))
        _state_protos(proto, "fmi2", "FMUstate", "DeSerialize")
        for t, ct in (("Real", c_double), ("Integer", c_int), ("Boolean", c_int), ("String", c_char_p)):
            proto(f"fmi2Get{t}", c_int, C, POINTER(c_uint32), c_size_t, POINTER(ct))
            proto(f"fmi2Set{t}", c_int, C, POINTER(c_uint32), c_size_t, POINTER(ct))
        proto("fmi2GetVersion", c_char_p)
        proto("fmi2GetTypesPlatform", c_char_p)
    else:
        proto("fmi3InstantiateCoSimulation", C, c_char_p, c_char_p, c_char_p, c_bool, c_bool, c_bool,
              c_bool, POINTER(c_uint32), c_size_t, C, FMI3_LOG, FMI3_INTERMEDIATE)
        proto("fmi3InstantiateModelExchange", C, c_char_p, c_char_p, c_char_p, c_bool, c_bool, C,
              FMI3_LOG)
        proto("fmi3FreeInstance", None, C)
        proto("fmi3EnterInitializationMode", c_int, C, c_bool, c_double, c_double, c_bool, c_double)
        for n in ("fmi3ExitInitializationMode", "fmi3Terminate", "fmi3Reset", "fmi3EnterStepMode",
                  "fmi3EnterEventMode"):
            proto(n, c_int, C)
        proto("fmi3DoStep", c_int, C, c_double, c_double, c_bool, POINTER(c_bool), POINTER(c_bool),
              POINTER(c_bool), POINTER(c_double))
        proto("fmi3SetDebugLogging", c_int, C, c_bool, c_size_t, POINTER(c_char_p))
        _state_protos(proto, "fmi3", "FMUState", "Deserialize")
        for t, ct in (("Float64", c_double), ("Int32", c_int32), ("Boolean", c_bool),
                      ("String", c_char_p)):
            proto(f"fmi3Get{t}", c_int, C, POINTER(c_uint32), c_size_t, POINTER(ct), c_size_t)
            proto(f"fmi3Set{t}", c_int, C, POINTER(c_uint32), c_size_t, POINTER(ct), c_size_t)
        for t in ("Float32", "Int8", "UInt8", "Int16", "UInt16", "UInt32", "Int64", "UInt64"):
            proto(f"fmi3Get{t}", c_int, C, POINTER(c_uint32), c_size_t, C, c_size_t)
            proto(f"fmi3Set{t}", c_int, C, POINTER(c_uint32), c_size_t, C, c_size_t)
        proto("fmi3GetVersion", c_char_p)


def _state_protos(proto, prefix: str, state: str, deserialize: str) -> None:
    """The FMU state functions, named alike in both versions but for two spellings."""
    C = c_void_p
    proto(f"{prefix}Get{state}", c_int, C, POINTER(c_void_p))
    proto(f"{prefix}Set{state}", c_int, C, c_void_p)
    proto(f"{prefix}Free{state}", c_int, C, POINTER(c_void_p))
    proto(f"{prefix}Serialized{state}Size", c_int, C, c_void_p, POINTER(c_size_t))
    proto(f"{prefix}Serialize{state}", c_int, C, c_void_p, ctypes.c_char_p, c_size_t)
    proto(f"{prefix}{deserialize}{state}", c_int, C, ctypes.c_char_p, c_size_t, POINTER(c_void_p))


def fnv1a(data: bytes) -> int:
    """The checksum of an FMU state image (fmu_core.c), to forge images that pass it."""
    h = 14695981039346656037
    for b in data:
        h = ((h ^ b) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    return h


# ---- the fuzzer -------------------------------------------------------------------------------

def _type_name(v) -> str:
    return {"Float64": "Real", "Int32": "Integer"}.get(v.type, v.type)


class Fuzzer:
    """One binary, one random call sequence; `run` raises Finding on a broken property."""

    def __init__(self, so: Path, unzipped: Path, seed: int, mode: int = os.RTLD_LOCAL):
        self.version, self.model, self.token, variables = read_variables(unzipped)
        self.lib = ctypes.CDLL(str(so), mode=mode)
        bind(self.lib, self.version)
        self.rng = random.Random(seed)
        self.seed = seed
        self.vars = {v.valueReference: v for v in variables}
        self.by_type = {}
        for v in variables:
            self.by_type.setdefault(_type_name(v), []).append(v)
        self.nvr = max(self.vars) + 1
        self.inst = None
        self.silent = False  # the instance was given no logger: errors cannot explain themselves
        self.errors_logged = 0
        self.calls = 0
        self.states: list[c_void_p] = []  # FMU states of the current instance, freed with it
        self.images: list[bytes] = []  # serialised states, valid across instances
        self.resource = (unzipped / "resources").as_uri().encode()
        if self.version == 2:
            self.callbacks = Fmi2Callbacks(FMI2_LOGGER(self._log2), FMI2_ALLOC(0), FMI2_FREE(0),
                                           FMI2_STEP_FINISHED(0), None)
        else:
            self.log3 = FMI3_LOG(self._log3)
            self.no_intermediate = FMI3_INTERMEDIATE(0)

    # Log callbacks: count error messages (every failing call must explain itself).
    def _log2(self, env, name, status, category, fmt, message):
        if status >= 3 and message:
            self.errors_logged += 1

    def _log3(self, env, status, category, message):
        if status >= 3 and message:
            self.errors_logged += 1

    # -- value pools
    def real_value(self, v=None) -> float:
        r = self.rng
        pool = [math.nan, math.inf, -math.inf, DBL_MAX, -DBL_MAX, 1e300, -1e300, 1e200, -1e200,
                5e-324, -0.0, 0.0, 1e7, -1e7, 1e7 * (1 + 1e-15), 1e-300, 1.0, -1.0]
        if v is not None and r.random() < 0.6:
            lo = getattr(v, "min", None)
            hi = getattr(v, "max", None)
            lo = float(lo) if lo not in (None, "") else -10.0
            hi = float(hi) if hi not in (None, "") else 10.0
            choice = r.random()
            if choice < 0.5:
                return r.uniform(lo, hi)
            if choice < 0.7 and v.start not in (None, "") and _type_name(v) == "Real":
                return float(v.start)
            return r.choice([lo, hi, math.nextafter(lo, -math.inf), math.nextafter(hi, math.inf),
                             lo + (hi - lo) * 1e-12])
        return r.choice(pool) if r.random() < 0.7 else r.uniform(-10, 10)

    def int_value(self, v=None) -> int:
        r = self.rng
        if v is not None and r.random() < 0.6:
            lo = int(float(v.min)) if v.min not in (None, "") else -10
            hi = int(float(v.max)) if v.max not in (None, "") else 10
            return r.choice([lo, hi, r.randint(lo, min(hi, lo + 1000)), r.randint(lo, hi)])
        return r.choice([0, 1, -1, 2**31 - 1, -2**31, r.randint(-2**31, 2**31 - 1)])

    def string_value(self):
        r = self.rng
        return r.choice([None, b"", r.choice(KNOWN_STRINGS), r.choice(KNOWN_STRINGS),
                         "påth ∂θ".encode(), b"\xff\xfe\x80", b"x" * r.choice([255, 256, 100000]),
                         b"paper\x00junk", b"gusty", b" paper"])

    def vr_list(self, type_name: str) -> list[int]:
        r = self.rng
        n = r.choice([0, 1, 1, 1, 2, 3, 5])
        own = [v.valueReference for v in self.by_type.get(type_name, [])]
        out = []
        for _ in range(n):
            p = r.random()
            if own and p < 0.75:
                out.append(r.choice(own))
            elif p < 0.85:
                out.append(r.randrange(self.nvr))
            else:
                out.append(r.choice([self.nvr, 2**32 - 1, 2**31, 10**6]))
        return out

    def time_now(self) -> float:
        """The FMU's time, read through value reference 0 (its independent variable)."""
        buf = (c_double * 1)()
        vr = (c_uint32 * 1)(0)
        if self.version == 2:
            st = self.lib.fmi2GetReal(self.inst, vr, 1, buf)
        else:
            st = self.lib.fmi3GetFloat64(self.inst, vr, 1, buf, 1)
        return buf[0] if st == 0 else 0.0

    # -- calls
    def call(self, fn, *args, on_instance=True):
        """Call an FMI function; an error status on an instance must come with a log message."""
        before = self.errors_logged
        status = fn(*args)
        self.calls += 1
        if on_instance and args and args[0] is not None and not self.silent and isinstance(status, int) \
                and status >= 3 and self.errors_logged == before:
            raise Finding(f"{fn.__name__} returned status {status} without an error message")
        return status

    def instantiate(self):
        r = self.rng
        token = self.token.encode() if r.random() < 0.9 else r.choice([b"{bad}", b"", None])
        name = r.choice([b"fuzz", b"", "ünïcode".encode(), b"n" * 1000, None])
        if self.version == 2:
            kind = 1 if r.random() < 0.95 else 0  # fmi2CoSimulation, sometimes ModelExchange
            cb = byref(self.callbacks) if r.random() < 0.97 else None
            inst = self.lib.fmi2Instantiate(name, kind, token, self.resource, cb, 0, r.random() < 0.5)
            silent = False
        else:
            silent = False
            if r.random() < 0.05:
                inst = self.lib.fmi3InstantiateModelExchange(name, token, None, False, False, None,
                                                             self.log3)
            else:
                log = self.log3 if r.random() < 0.97 else FMI3_LOG(0)
                silent = not log
                inst = self.lib.fmi3InstantiateCoSimulation(
                    name, token, self.resource, False, r.random() < 0.5, r.random() < 0.1,
                    r.random() < 0.1, None, 0, None, log, self.no_intermediate)
        self.calls += 1
        if inst:
            if self.inst is not None:
                self.free()
            self.inst, self.silent = inst, silent

    def free(self):
        if self.inst is not None:
            while self.states:
                self._state_fn("Free")(self.inst, byref(self.states.pop()))
            (self.lib.fmi2FreeInstance if self.version == 2 else self.lib.fmi3FreeInstance)(self.inst)
            self.calls += 1
            self.inst = None

    def start_time(self) -> float:
        return self.rng.choice([0.0, 0.0, 0.0, 1.5, -3.0, 1e8, 1e9, -1e9, 1e9 + 1, 1e300, math.nan,
                                math.inf, -math.inf])

    def op_experiment(self, c):
        r = self.rng
        start, stop = self.start_time(), r.choice([10.0, 1e9, 2e9, -1.0, math.nan])
        if self.version == 2:
            self.call(self.lib.fmi2SetupExperiment, c, r.random() < 0.5, 1e-6, start,
                      r.random() < 0.3, stop)
        else:
            self.call(self.lib.fmi3EnterInitializationMode, c, r.random() < 0.5, 1e-6, start,
                      r.random() < 0.3, stop)

    def op_simple(self, c):
        names = (["fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate",
                  "fmi2Reset", "fmi2CancelStep"] if self.version == 2 else
                 ["fmi3ExitInitializationMode", "fmi3Terminate", "fmi3Reset", "fmi3EnterStepMode",
                  "fmi3EnterEventMode"])
        weights = [4, 4, 1, 1, 1]
        self.call(getattr(self.lib, self.rng.choices(names, weights)[0]), c)

    def op_step(self, c):
        r = self.rng
        t = self.time_now() if (c and r.random() < 0.8) else r.choice(
            [0.0, -1.0, 1e300, math.nan, math.inf, 1e9])
        if r.random() < 0.05:
            t = math.nextafter(t, math.inf) * (1 + 1e-6)
        if r.random() < 0.7:
            h = r.choice([1e-3, 1e-2, 0.05, 0.2, 1.0, 10 ** r.uniform(-6, 0.5)])
        else:
            h = r.choice([0.0, -1e-3, math.nan, math.inf, -math.inf, 1e6, 1e9, 1e300, DBL_MAX,
                          1e-300, 5e-324])
        if self.version == 2:
            self.call(self.lib.fmi2DoStep, c, t, h, r.random() < 0.5)
        else:
            flags = [c_bool(), c_bool(), c_bool()]
            last = c_double()
            ptrs = [byref(f) if r.random() < 0.9 else None for f in flags]
            self.call(self.lib.fmi3DoStep, c, t, h, r.random() < 0.5, *ptrs,
                      byref(last) if r.random() < 0.9 else None)

    def _arrays(self, vrs, ctype):
        vr_arr = (c_uint32 * max(1, len(vrs)))(*vrs)
        val_arr = (ctype * max(1, len(vrs)))()
        if vrs and self.rng.random() < 0.03:
            return None, val_arr  # a NULL value-reference array with n > 0
        return vr_arr, val_arr

    def _n_values(self, n: int) -> int:
        return n if self.rng.random() < 0.93 else self.rng.choice([0, n + 1, max(0, n - 1)])

    def op_get(self, c):
        r = self.rng
        tname = r.choice(["Real", "Real", "Real", "Integer", "Boolean", "String"])
        ctype = {"Real": c_double, "Integer": c_int32, "Boolean": c_int if self.version == 2 else c_bool,
                 "String": c_char_p}[tname]
        vrs = self.vr_list(tname)
        if tname == "Real" and r.random() < 0.3:  # all outputs at once: the common importer call
            vrs = [v.valueReference for v in self.by_type.get("Real", []) if v.causality == "output"]
        vr_arr, val_arr = self._arrays(vrs, ctype)
        fname = {2: {"Real": "fmi2GetReal", "Integer": "fmi2GetInteger", "Boolean": "fmi2GetBoolean",
                     "String": "fmi2GetString"},
                 3: {"Real": "fmi3GetFloat64", "Integer": "fmi3GetInt32", "Boolean": "fmi3GetBoolean",
                     "String": "fmi3GetString"}}[self.version][tname]
        fn = getattr(self.lib, fname)
        if self.version == 2:
            status = self.call(fn, c, vr_arr, len(vrs), val_arr)
        else:
            status = self.call(fn, c, vr_arr, len(vrs), val_arr, self._n_values(len(vrs)))
        if status == 0:
            for i, vr in enumerate(vrs):
                x = val_arr[i]
                if tname == "Real" and not math.isfinite(x):
                    raise Finding(f"{fname} returned OK with {self._name(vr)} = {x}")
                if tname == "Boolean" and x not in (0, 1, True, False):
                    raise Finding(f"{fname} returned OK with {self._name(vr)} = {x!r}")
                if tname == "String" and x is None:
                    raise Finding(f"{fname} returned OK with a NULL string for {self._name(vr)}")
        return status

    def _name(self, vr):
        v = self.vars.get(vr)
        return v.name if v else f"vr {vr}"

    def _snapshot(self, c, vrs, tname):
        """Current values of the settable variables in vrs (None where they cannot be read)."""
        if c is None:
            return None
        ctype = {"Real": c_double, "Integer": c_int32, "Boolean": c_int if self.version == 2 else c_bool,
                 "String": c_char_p}[tname]
        out = []
        for vr in vrs:
            v = self.vars.get(vr)
            if v is None or _type_name(v) != tname or v.causality not in ("parameter", "input"):
                out.append(None)
                continue
            arr, val = (c_uint32 * 1)(vr), (ctype * 1)()
            fname = {2: {"Real": "fmi2GetReal", "Integer": "fmi2GetInteger",
                         "Boolean": "fmi2GetBoolean", "String": "fmi2GetString"},
                     3: {"Real": "fmi3GetFloat64", "Integer": "fmi3GetInt32",
                         "Boolean": "fmi3GetBoolean", "String": "fmi3GetString"}}[self.version][tname]
            fn = getattr(self.lib, fname)
            st = fn(c, arr, 1, val) if self.version == 2 else fn(c, arr, 1, val, 1)
            out.append(repr(val[0]) if st == 0 else None)
        return out

    def op_set(self, c):
        r = self.rng
        tname = r.choice(["Real", "Real", "Real", "Integer", "Boolean", "String", "String"])
        vrs = self.vr_list(tname)
        if tname == "Real":
            ctype = c_double
            values = [self.real_value(self.vars.get(vr)) for vr in vrs]
        elif tname == "Integer":
            ctype = c_int32
            values = [self.int_value(self.vars.get(vr)) for vr in vrs]
        elif tname == "Boolean":
            ctype = c_int if self.version == 2 else c_bool
            values = [r.choice([0, 1, 2, -1]) if self.version == 2 else r.random() < 0.5 for _ in vrs]
        else:
            ctype = c_char_p
            values = [self.string_value() for _ in vrs]
        vr_arr, _ = self._arrays(vrs, ctype)
        val_arr = (ctype * max(1, len(vrs)))(*values)
        fname = {2: {"Real": "fmi2SetReal", "Integer": "fmi2SetInteger", "Boolean": "fmi2SetBoolean",
                     "String": "fmi2SetString"},
                 3: {"Real": "fmi3SetFloat64", "Integer": "fmi3SetInt32", "Boolean": "fmi3SetBoolean",
                     "String": "fmi3SetString"}}[self.version][tname]
        before = self._snapshot(c, vrs, tname) if len(vrs) > 1 else None
        fn = getattr(self.lib, fname)
        if self.version == 2:
            status = self.call(fn, c, vr_arr, len(vrs), val_arr)
        else:
            status = self.call(fn, c, vr_arr, len(vrs), val_arr, self._n_values(len(vrs)))
        if status >= 3 and before is not None:
            after = self._snapshot(c, vrs, tname)
            for vr, b, a in zip(vrs, before, after):
                if b is not None and a is not None and a != b:
                    raise Finding(f"{fname} failed but changed {self._name(vr)} from {b} to {a}")

    def op_other(self, c):
        r = self.rng
        if self.version == 2:
            which = r.randrange(3)
            if which == 0:
                cats = (c_char_p * 2)(b"logAll", b"nonsense")
                self.call(self.lib.fmi2SetDebugLogging, c, r.random() < 0.5, r.choice([0, 2]), cats)
            elif which == 1:
                self.call(self.lib.fmi2GetStatus, c, 0, byref(c_int()))
            else:
                self.lib.fmi2GetVersion(), self.lib.fmi2GetTypesPlatform()
        else:
            which = r.randrange(3)
            if which == 0:
                cats = (c_char_p * 2)(b"logAll", b"nonsense")
                self.call(self.lib.fmi3SetDebugLogging, c, r.random() < 0.5, r.choice([0, 2]), cats)
            elif which == 1:
                t = r.choice(["Float32", "Int8", "UInt8", "Int16", "UInt16", "UInt32", "Int64", "UInt64"])
                buf = (ctypes.c_uint64 * 4)()
                vrs = self.vr_list("Real")
                vr_arr = (c_uint32 * max(1, len(vrs)))(*vrs)
                fn = getattr(self.lib, f"fmi3{r.choice(['Get', 'Set'])}{t}")
                self.call(fn, c, vr_arr, len(vrs), ctypes.cast(buf, c_void_p), len(vrs))
            else:
                self.lib.fmi3GetVersion()

    def _state_fn(self, what: str):
        state = "FMUstate" if self.version == 2 else "FMUState"
        if what == "Deserialize":
            what = "DeSerialize" if self.version == 2 else "Deserialize"
        if what == "Size":
            return getattr(self.lib, f"fmi{self.version}Serialized{state}Size")
        return getattr(self.lib, f"fmi{self.version}{what}{state}")

    def _bad_image(self) -> bytes:
        """A serialised state, often damaged: bits flipped, cut, extended, replaced by noise,
        or with its payload changed and the checksum recomputed (so the values are checked)."""
        r = self.rng
        image = r.choice(self.images) if self.images else bytes(r.randrange(256) for _ in range(64))
        kind = r.randrange(7)
        data = bytearray(image)
        if kind == 1 and data:
            for _ in range(r.randint(1, 4)):
                data[r.randrange(len(data))] ^= 1 << r.randrange(8)
        elif kind == 2:
            del data[r.randrange(len(data) + 1):]
        elif kind == 3:
            data += bytes(r.randrange(256) for _ in range(r.randint(1, 16)))
        elif kind == 4:
            data = bytearray(r.randrange(256) for _ in range(r.randrange(len(data) + 16)))
        elif kind >= 5 and len(data) > 8:
            body = data[:-8]
            for _ in range(r.randint(1, 3)):
                i = r.randrange(12, len(body)) if len(body) > 12 else 0
                body[i] = r.choice([0, 1, 2, 0x7F, 0x80, 0xFF, r.randrange(256)])
            data = body + fnv1a(bytes(body)).to_bytes(8, "little")
        return bytes(data)

    def op_state(self, c):
        """The FMU state functions: get (new or reused), set, free, serialise (exact and wrong
        buffer sizes), deserialise good and damaged images and set the result."""
        r = self.rng
        which = r.randrange(5)
        if which == 0:
            reuse = self.states and r.random() < 0.3
            handle = self.states.pop(r.randrange(len(self.states))) if reuse else c_void_p()
            self.call(self._state_fn("Get"), c, byref(handle))
            if handle.value:
                self.states.append(handle)
        elif which == 1:
            handle = r.choice(self.states) if self.states and r.random() < 0.9 else c_void_p()
            self.call(self._state_fn("Set"), c, handle)
        elif which == 2 and self.states:
            handle = self.states.pop(r.randrange(len(self.states)))
            self.call(self._state_fn("Free"), c, byref(handle))
            if handle.value:  # not freed (no instance): still ours
                self.states.append(handle)
        elif which == 3 and self.states:
            handle = r.choice(self.states)
            size = c_size_t()
            if self.call(self._state_fn("Size"), c, handle, byref(size)) == 0:
                n = size.value if r.random() < 0.9 else r.choice([0, max(0, size.value - 1)])
                buf = ctypes.create_string_buffer(max(1, n))
                if self.call(self._state_fn("Serialize"), c, handle, buf, n) == 0:
                    self.images.append(buf.raw[:n])
                    del self.images[:-8]
        elif which == 4:
            image = self._bad_image() if r.random() < 0.7 or not self.images else r.choice(self.images)
            handle = c_void_p()
            self.call(self._state_fn("Deserialize"), c, image, len(image), byref(handle))
            if handle.value:
                self.states.append(handle)
                if r.random() < 0.8:
                    self.call(self._state_fn("Set"), c, handle)

    def valid_setup(self, c):
        """The well-formed start of a simulation, with random in-range parameters, so that the
        sequence reaches Step Mode often; the rest of the ops then hit every state."""
        for v in self.by_type.get("Real", []):
            if v.causality in ("parameter", "input") and self.rng.random() < 0.3:
                vr = (c_uint32 * 1)(v.valueReference)
                val = (c_double * 1)(self.real_value(v))
                fn = self.lib.fmi2SetReal if self.version == 2 else self.lib.fmi3SetFloat64
                args = (c, vr, 1, val) if self.version == 2 else (c, vr, 1, val, 1)
                self.call(fn, *args)
        if self.version == 2:
            self.call(self.lib.fmi2SetupExperiment, c, 0, 0.0, 0.0, 0, 0.0)
            self.call(self.lib.fmi2EnterInitializationMode, c)
            self.call(self.lib.fmi2ExitInitializationMode, c)
        else:
            self.call(self.lib.fmi3EnterInitializationMode, c, False, 0.0, 0.0, False, 0.0)
            self.call(self.lib.fmi3ExitInitializationMode, c)

    def run(self, n_calls: int) -> int:
        r = self.rng
        ops = [(self.op_get, 30), (self.op_set, 30), (self.op_step, 15), (self.op_simple, 8),
               (self.op_experiment, 5), (self.op_other, 3), (self.op_state, 6), (None, 2)]
        funcs, weights = zip(*ops)
        self.instantiate()
        while self.calls < n_calls:
            if self.inst is None or r.random() < 0.02:
                self.instantiate()
                if self.inst is not None and r.random() < 0.6:
                    self.valid_setup(self.inst)
                continue
            op = r.choices(funcs, weights)[0]
            c = self.inst if r.random() < 0.98 else None
            if op is None:
                self.free() if r.random() < 0.5 else self.instantiate()
            else:
                op(c)
        self.free()
        return self.calls


def child(args) -> int:
    unzipped, so = Path(args.unzipped), Path(args.so)
    total = 0
    for seed in range(args.seed, args.seed + args.seeds):
        print(f"seed {seed}", flush=True)
        try:
            total += Fuzzer(so, unzipped, seed).run(args.calls)
        except Finding as e:
            print(f"FINDING seed {seed}: {e}", flush=True)
            return 1
    print(f"calls {total}", flush=True)
    return 0


# ---- the parent: batches in child processes ---------------------------------------------------

class Target:
    """One binary to fuzz: an unzipped FMU and the .so to load (its own, or a sanitized one)."""

    def __init__(self, label: str, fmu: Path, unzipped: Path, so: Path, sanitized: bool):
        self.label, self.fmu, self.unzipped, self.so = label, fmu, unzipped, so
        self.sanitized = sanitized


def prepare_targets(fmus: list[Path], work: Path, sanitize: bool) -> list[Target]:
    targets = []
    for fmu in fmus:
        version = 2 if "fmi2" in fmu.parts[-2] else 3
        model = fmu.stem
        unzipped = unzip(fmu, work / f"fmi{version}" / model)
        version = read_variables(unzipped)[0]
        targets.append(Target(f"fmi{version}/{model}", fmu, unzipped,
                              binary_of(unzipped, version, model), False))
        if sanitize:
            so = sanitized_binary(unzipped, work / f"fmi{version}-{model}-asan.so")
            targets.append(Target(f"fmi{version}/{model} (ASan+UBSan)", fmu, unzipped, so, True))
    return targets


def _leaks_in_fmu(report: str, target: Target) -> list[str]:
    """The LeakSanitizer blocks whose allocation stack passes through the FMU's code."""
    blocks = re.split(r"\n(?=(?:Direct|Indirect) leak of )", report)
    marks = (str(target.unzipped / "sources"), target.so.name)
    return [b.strip() for b in blocks if re.match(r"\s*(Direct|Indirect) leak of", b)
            and any(m in b for m in marks)]


def run_batch(target: Target, seed: int, seeds: int, calls: int, timeout: float) -> tuple[int, str | None]:
    """Run one child; returns (calls made, None) or (0, failure description with the seed)."""
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", "--unzipped",
           str(target.unzipped), "--so", str(target.so), "--seed", str(seed), "--seeds", str(seeds),
           "--calls", str(calls)]
    env = dict(os.environ)
    if target.sanitized:
        env["LD_PRELOAD"] = asan_runtime() or ""
        # Python itself leaks at exit by LSan's count: leaks do not set the exit status here;
        # the report is searched for the FMU's own allocations instead.
        env["ASAN_OPTIONS"] = "detect_leaks=1:abort_on_error=0:exitcode=86:malloc_context_size=20"
        env["LSAN_OPTIONS"] = "exitcode=0"
        env["UBSAN_OPTIONS"] = "print_stacktrace=1:halt_on_error=1:exitcode=87"
    repro = (f"python tests/fuzz_fmi.py --fmu {target.fmu}{' --sanitize' if target.sanitized else ''}"
             f" --seed {seed} --batches 1 --seeds-per-batch {seeds} --calls {calls}")
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    except subprocess.TimeoutExpired as e:
        out = e.stdout.decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
        started = re.findall(r"seed (\d+)", out)
        return 0, (f"{target.label}: HANG (no answer within {timeout:g} s) at seed "
                   f"{started[-1] if started else seed}; reproduce: {repro}")
    started = re.findall(r"^seed (\d+)", proc.stdout, re.M)
    where = started[-1] if started else seed
    if proc.returncode != 0:
        finding = re.search(r"FINDING .*", proc.stdout)
        detail = finding.group(0) if finding else proc.stderr[-3000:]
        return 0, (f"{target.label}: exit status {proc.returncode} at seed {where}: {detail}\n"
                   f"reproduce: {repro}")
    if target.sanitized:
        leaks = _leaks_in_fmu(proc.stderr, target)
        if leaks:
            return 0, f"{target.label}: memory leak at seeds {seed}..{seed + seeds - 1}:\n{leaks[0]}"
    made = re.search(r"^calls (\d+)", proc.stdout, re.M)
    return (int(made.group(1)) if made else 0), None


def fuzz(targets: list[Target], batches: int, seeds_per_batch: int, calls: int, seed: int,
         timeout: float, jobs: int, progress=print) -> tuple[int, list[str]]:
    """Run `batches` batches per target, `jobs` children at a time; (total calls, failures)."""
    from concurrent.futures import ThreadPoolExecutor

    work = [(t, seed + b * seeds_per_batch) for t in targets for b in range(batches)]
    total, failures, done = 0, [], 0
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        futures = [pool.submit(run_batch, t, s, seeds_per_batch, calls, timeout) for t, s in work]
        for f in futures:
            made, failure = f.result()
            total += made
            done += 1
            if failure:
                failures.append(failure)
            if progress and (done % max(1, len(work) // 10) == 0 or done == len(work)):
                progress(f"fuzz: {done}/{len(work)} batches, {total} calls, "
                         f"{len(failures)} failures, {time.perf_counter() - t0:.1f} s", flush=True)
    return total, failures


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--fmu-dir", type=Path, help="root with fmi2/*.fmu and fmi3/*.fmu")
    parser.add_argument("--fmu", type=Path, action="append", help="one FMU (repeatable)")
    parser.add_argument("--batches", type=int, default=4, help="child processes per FMU (default 4)")
    parser.add_argument("--seeds-per-batch", type=int, default=3,
                        help="call sequences per child (default 3)")
    parser.add_argument("--calls", type=int, default=1500, help="FMI calls per sequence (default 1500)")
    parser.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    parser.add_argument("--timeout", type=float, default=120.0, help="seconds per batch before it "
                        "counts as a hang (default 120)")
    parser.add_argument("--jobs", type=int, default=2, help="children at a time (default 2)")
    parser.add_argument("--sanitize", action="store_true",
                        help="also fuzz ASan/UBSan rebuilds from the FMUs' own sources")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--unzipped", help=argparse.SUPPRESS)
    parser.add_argument("--so", help=argparse.SUPPRESS)
    parser.add_argument("--seeds", type=int, default=1, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        return child(args)
    fmus = list(args.fmu or [])
    if args.fmu_dir:
        fmus += sorted(args.fmu_dir.glob("fmi[23]/*.fmu"))
    if not fmus:
        parser.error("give --fmu-dir or --fmu")
    if args.sanitize and asan_runtime() is None:
        parser.error("--sanitize: the C compiler has no ASan runtime (libasan.so)")
    started = time.perf_counter()
    work = Path(tempfile.mkdtemp(prefix="fuzz_fmi_"))
    try:
        targets = prepare_targets(fmus, work, args.sanitize)
        total, failures = fuzz(targets, args.batches, args.seeds_per_batch, args.calls, args.seed,
                               args.timeout, args.jobs)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    for f in failures:
        print("FAILED:", f)
    print(f"{total} FMI calls on {len(targets)} binaries, {len(failures)} failures, "
          f"{time.perf_counter() - started:.0f} s")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
