#!/usr/bin/env python3
"""Cost per communication step of the closed loop, for every master that runs here.

    python build_fmu.py && python benchmarks/bench_stepping.py [--reps 9] [--skip-study]
    python benchmarks/bench_stepping.py --compare-fmu-dir DIR   # this build's FMUs against DIR's
    python benchmarks/bench_stepping.py --disturbance-cost      # random profile against none

One process runs the paper's closed loop (first initial error y_tilde0 = -0.5 m,
theta_tilde0 = 30 deg; random disturbance, seed 0; h = 1e-3 s; Gauss-Seidel; the same
simulated time, up to the controller's path_done) on

- a plain C program calling the same two FMU binaries in a loop (benchmarks/plain_loop.c,
  compiled here and run as a child process; the practical limit of any master),
- this project's master with the native stepping loop (cosim/engine/native) and with the Python loop,
- fmpy's own ``simulate_fmu`` on the plant alone (output_interval = h, the recorded controller
  commands as input signal; no closed loop, so it is a floor for an fmpy-driven loop),
- libcosim through libcosimpy (FMI 2; ``step(n)`` without per-step Python work, and the
  observer variant of cosim/importers/libcosim.py that reads every step into Python),
- ecos (ecospy, a C++ co-simulation engine; skipped if it is not installed),

and prints the median cost per communication step over the repetitions and the ratios.  The
repetitions are interleaved (one of each master per round, the first round dropped as warm-up)
so that a slow moment of the machine hits every master alike; libcosim and ecos run in child
processes, whose thread pools would otherwise slow the measurements after them.  "Stepping" times only the loop
(FMUs loaded and initialised); "whole run" also loads, instantiates, initialises and frees.
For simulate_fmu, which has no separate loop, "stepping" is the marginal cost
(T(N) - T(N/10)) / (0.9 N).

It then shows that the cost grows linearly with the number of steps (native and Python), the
wall time of a full step-size study on the local process pool against one worker (parallel
efficiency), and checks the targets of the "co-simulation speed" issue.  Times are for
orientation; the ratios, measured in one run, are the result (docs/design.md, "Benchmarks").
This is a benchmark, not a test: nothing here asserts a wall-clock time.
"""
from __future__ import annotations

import argparse
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import fmpy  # noqa: E402
from fmpy import extract, read_model_description  # noqa: E402

from cosim.engine import locate, native  # noqa: E402
from fmu_build.platforms import BY_NAME as PLATFORMS  # noqa: E402
from fmu_build.platforms import Platform  # noqa: E402
from cosim.engine.master import run_closed_loop  # noqa: E402
from cosim.engine.wiring import CONNECTIONS  # noqa: E402
from cosim.experiments.scenarios import (  # noqa: E402
    PAPER_INITIAL_ERRORS,
    controller_parameters,
    default_t_end,
    initial_pose,
    plant_parameters,
)

H = 1e-3
SEED = 0
DISTURBANCE = "random"

PLAIN = "plain C loop (benchmarks/plain_loop.c)"
NATIVE = "this master, native loop (engine='native')"
PYTHON = "this master, Python loop (engine='python')"
SIMULATE_FMU = "fmpy simulate_fmu, plant alone (open loop)"
LIBCOSIM = "libcosim (libcosimpy), step(n)"
LIBCOSIM_OBS = "libcosim, observer read into Python every step"
ECOS = "ecos (ecospy), step(n)"
NOTES = {PLAIN: "records every step", NATIVE: "records every step",
         PYTHON: "records every step",
         SIMULATE_FMU: "stepping = marginal cost; input table, output_interval = h",
         LIBCOSIM: "no per-step Python", LIBCOSIM_OBS: "cosim/importers/libcosim.py",
         ECOS: "C++ engine"}


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def timed(fn, *args, **kw):
    start = time.perf_counter()
    out = fn(*args, **kw)
    return time.perf_counter() - start, out


def median(xs) -> float:
    return statistics.median(xs)


class _quiet_fds:
    """Silence C-level stdout/stderr (ecos prints its FMI loading messages there)."""

    def __enter__(self):
        sys.stdout.flush()
        sys.stderr.flush()
        self.saved = [os.dup(1), os.dup(2)]
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 1)
        os.dup2(null, 2)
        os.close(null)

    def __exit__(self, *exc):
        for fd, saved in zip((1, 2), self.saved):
            os.dup2(saved, fd)
            os.close(saved)


# --- machine ---------------------------------------------------------------------------------
def usable_cores() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()


def machine_description() -> list[str]:
    from importlib.metadata import version

    cpu = platform.processor() or "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        from fmu_build.native import compiler

        cc = subprocess.run([*compiler(), "--version"], capture_output=True, text=True).stdout
        cc = cc.splitlines()[0] if cc else "?"
    except Exception as e:  # noqa: BLE001 - description only
        cc = f"? ({e})"
    versions = [f"fmpy {fmpy.__version__}", f"numpy {np.__version__}"]
    for mod in ("libcosimpy", "ecospy"):
        try:
            versions.append(f"{mod} {version(mod)}")
        except Exception:  # noqa: BLE001
            versions.append(f"{mod} not installed")
    load = ""
    if hasattr(os, "getloadavg"):
        load = "; load average at start {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())
    return [f"CPU: {cpu}; {os.cpu_count()} logical cores ({usable_cores()} usable){load}",
            f"OS: {platform.platform()}",
            f"Python {platform.python_version()} ({platform.python_implementation()}); "
            + ", ".join(versions),
            f"C compiler: {cc}"]


# --- the scenario ----------------------------------------------------------------------------
def scenario_params(y0=-0.5, th0=math.radians(30.0), disturbance=DISTURBANCE):
    return controller_parameters(), plant_parameters(initial_pose(y0, th0),
                                                     disturbance=disturbance, seed=SEED)


HOST = PLATFORMS["x86_64-linux"]


def fmus(fmu_dir: Path, version: int):
    return fmu_dir / f"fmi{version}" / "IsmController.fmu", fmu_dir / f"fmi{version}" / "DubinsPlant.fmu"


def run_master(fmu_dir, version, engine, params, t_end=None, stop=True):
    """(whole-call seconds, result) of one run_closed_loop."""
    cp, pp = params
    c, p = fmus(fmu_dir, version)
    whole, res = timed(run_closed_loop, c, p, h=H, t_end=t_end or default_t_end(),
                       controller_params=cp, plant_params=pp, stop_on_path_done=stop,
                       engine=engine)
    if res.meta["engine"] != engine:
        raise SystemExit(f"asked for engine {engine}, ran {res.meta['engine']}")
    return whole, res


# --- plain C loop ----------------------------------------------------------------------------
def compile_plain_loop(work: Path) -> Path:
    from fmu_build.native import compiler

    exe = work / "plain_loop"
    include = Path(fmpy.__file__).parent / "c-code"
    # No -lm: the FMU binaries declare libm themselves, as a bare C importer needs.
    cmd = [*compiler(), "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{include}",
           "-o", str(exe), str(ROOT / "benchmarks" / "plain_loop.c"), "-ldl"]
    subprocess.run(cmd, check=True)
    return exe


def plain_loop_config(fmu_dir, version, n_end, work: Path, params, h: float = H,
                      platform: Platform = HOST, name_of=str, trace: bool = False) -> Path:
    """The configuration file of plain_loop.c: binaries (of ``platform``, named as ``name_of``
    gives a file's name to the program: wine's drive letter for Windows), value references,
    parameters; ``trace``: print every row."""
    cp, pp = params
    lines = [f"fmi {version}", f"h {h!r}", "t0 0.0", f"n_end {n_end}", "reps 1",
             f"trace {int(trace)}"]
    outputs = {}
    for role, path, values in (("controller", fmus(fmu_dir, version)[0], cp),
                               ("plant", fmus(fmu_dir, version)[1], pp)):
        md = read_model_description(str(path))
        unzip = Path(extract(str(path), unzipdir=str(work / f"{role}{version}")))
        ident = md.coSimulation.modelIdentifier
        lib = unzip / "binaries" / platform.folders[version] / f"{ident}{platform.suffix}"
        resources = unzip / "resources"
        res = resources.as_uri() if version == 2 else str(resources) + "/"
        lines.append(f"fmu {role} {name_of(lib)} {md.guid} {res} {role}")
        variables = {v.name: v for v in md.modelVariables}
        for name, value in values.items():
            v = variables[name]
            kind = {"Real": "r", "Float64": "r", "Integer": "i", "Int32": "i", "Boolean": "b",
                    "String": "s"}[v.type]
            text = repr(float(value)) if kind == "r" else (str(int(value)) if kind in "ib" else value)
            lines.append(f"param {role} {kind} {v.valueReference} {text}")
        outs = [v for v in md.modelVariables if v.causality == "output"]
        real = [v for v in outs if v.type in ("Real", "Float64")]
        boolean = [v for v in outs if v.type == "Boolean"]
        lines.append(f"real {role} {len(real)} " + " ".join(str(v.valueReference) for v in real))
        lines.append(f"bool {role} {len(boolean)} " + " ".join(str(v.valueReference) for v in boolean))
        outputs[role] = ([v.name for v in real], [v.name for v in boolean], variables)
    for dst in ("controller", "plant"):
        items = [f"{outputs[dst][2][d[1]].valueReference} {outputs[s[0]][0].index(s[1])}"
                 for s, d in CONNECTIONS if d[0] == dst]
        lines.append(f"inputs {dst} {len(items)} " + " ".join(items))
    lines.append(f"done {outputs['controller'][1].index('path_done')}")
    config = work / f"plain_loop_fmi{version}_{pp['disturbance']}.cfg"
    config.write_text("\n".join(lines) + "\n")
    return config


def run_plain(exe: Path, config: Path) -> dict:
    proc = subprocess.run([str(exe), str(config)], capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"plain_loop failed ({proc.returncode}):\n{proc.stderr}\nconfig:\n"
                         f"{config.read_text()}")
    f = proc.stdout.split()
    return {"steps": int(f[1]), "loop": float(f[3]), "total": float(f[5]),
            "x": float(f[7]), "y": float(f[9])}


# --- peers -----------------------------------------------------------------------------------
def run_simulate_fmu(fmu_dir, n, signal) -> float:
    """Seconds of fmpy.simulate_fmu on the plant alone (FMI 2) for n communication steps."""
    from fmpy import simulate_fmu

    _, pp = scenario_params()
    return timed(simulate_fmu, str(fmus(fmu_dir, 2)[1]), validate=False, start_time=0.0,
                 stop_time=n * H, output_interval=H,
                 input=signal[signal["time"] <= n * H + 0.5 * H], start_values=pp,
                 fmi_type="CoSimulation")[0]


def libcosim_execution(fmu_dir):
    """A libcosim execution of the closed loop (FMI 2), set up as cosim/importers/libcosim.py."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimSlave import CosimLocalSlave

    cp, pp = scenario_params()
    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_step_size(round(H * 1e9))
    index, variables, slaves = {}, {}, []
    setters = {"Real": execution.real_initial_value, "Integer": execution.integer_initial_value,
               "Boolean": execution.boolean_initial_value, "String": execution.string_initial_value}
    for name, path, params in (("controller", fmus(fmu_dir, 2)[0], cp),
                               ("plant", fmus(fmu_dir, 2)[1], pp)):
        variables[name] = {v.name: v for v in read_model_description(str(path)).modelVariables}
        slave = CosimLocalSlave(fmu_path=str(path.resolve()), instance_name=name)
        if not slave.ptr():  # libcosimpy segfaults on a NULL slave (docs/design.md, "Importers")
            raise RuntimeError(f"libcosim could not load {path}")
        slaves.append(slave)
        index[name] = execution.add_local_slave(slave)
        for key, value in params.items():
            v = variables[name][key]
            setters[v.type](index[name], v.valueReference, value)
    for (src, out), (dst, inp) in CONNECTIONS:
        execution.connect_real_variables(index[src], variables[src][out].valueReference,
                                         index[dst], variables[dst][inp].valueReference)
    return execution, slaves


def run_libcosim(fmu_dir, n) -> tuple[float, float]:
    """(stepping, whole) seconds for n steps: the first step initialises, then step(n - 1)."""
    start = time.perf_counter()
    execution, slaves = libcosim_execution(fmu_dir)
    if not execution.step(1):
        raise RuntimeError("libcosim failed to initialise")
    dt, ok = timed(execution.step, n - 1)
    if not ok:
        raise RuntimeError("libcosim failed")
    del execution, slaves
    return dt * n / (n - 1), time.perf_counter() - start


def run_libcosim_observer(fmu_dir, n) -> float:
    from cosim.importers.libcosim import run_libcosim as runner

    cp, pp = scenario_params()
    c, p = fmus(fmu_dir, 2)
    return timed(runner, c, p, H, n, cp, pp)[0]


def ecos_available() -> str | None:
    """None if ecospy imports (tried in a child process, to keep its libraries out of this
    one), else why not."""
    proc = subprocess.run([sys.executable, "-c", "import ecospy"], capture_output=True, text=True)
    if proc.returncode == 0:
        return None
    lines = proc.stderr.strip().splitlines()
    return lines[-1] if lines else f"exit status {proc.returncode}"


def run_ecos(fmu_dir, version, n) -> tuple[float, float]:
    """(stepping, whole) seconds of ecos (ecospy) for n steps."""
    from ecospy import EcosSimulation, EcosSimulationStructure

    cp, pp = scenario_params()
    start = time.perf_counter()
    with _quiet_fds():
        structure = EcosSimulationStructure()
        c, p = fmus(fmu_dir, version)
        structure.add_model("controller", str(c))
        structure.add_model("plant", str(p))
        for (src, out), (dst, inp) in CONNECTIONS:
            structure.make_real_connection(f"{src}::{out}", f"{dst}::{inp}")
        params = {f"controller::{k}": v for k, v in cp.items()}
        params.update({f"plant::{k}": v for k, v in pp.items()})
        structure.add_parameter_set("init", params)
        sim = EcosSimulation(structure=structure, step_size=H)
        sim.init(parameter_set="init")
        dt, _ = timed(sim.step, n)
        sim.terminate()
        sim.free()
        structure.free()
    return dt, time.perf_counter() - start


PEERS = {"libcosim": lambda d, n: run_libcosim(d, n),
         "libcosim-observer": lambda d, n: (None, run_libcosim_observer(d, n)),
         "ecos2": lambda d, n: run_ecos(d, 2, n), "ecos3": lambda d, n: run_ecos(d, 3, n)}


def run_peer(fmu_dir, peer: str, n: int) -> tuple[float | None, float]:
    """(stepping, whole) seconds of a peer master, measured in a child process.

    libcosim and ecos run threads of their own; after a libcosim run inside this process the
    native loop ran about 1.4x slower for a while on the 2-vCPU machine this was written on.
    A child process takes whatever they leave behind away when it ends."""
    import json

    proc = subprocess.run([sys.executable, __file__, "--fmu-dir", str(fmu_dir), "--child", peer,
                           "--steps", str(n)], capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"measuring {peer} failed:\n{proc.stderr}")
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    return out["stepping"], out["whole"]


def child_main(fmu_dir, peer: str, n: int) -> int:
    import json

    stepping, whole = PEERS[peer](fmu_dir, n)
    print(json.dumps({"stepping": stepping, "whole": whole}))
    return 0


# --- measurement rounds ----------------------------------------------------------------------
def measure(fmu_dir, reps, params, peers: bool):
    """Interleaved rounds of every master on the scenario given by ``params``.

    Returns ({(name, fmi): [(stepping s/step, whole s/step), ...]}, the number of steps,
    whether plain C loop, native and Python master all ended in the same state bit for bit)."""
    _, ref = run_master(fmu_dir, 2, "native", params)
    n = ref.meta["steps"]
    samples = defaultdict(list)
    signal = np.zeros(len(ref), dtype=[("time", float), ("omega", float), ("v", float)])
    signal["time"] = ref.time
    signal["omega"], signal["v"] = ref["controller.omega"], ref["controller.v_cmd"]
    have_libcosim = True
    try:
        import libcosimpy  # noqa: F401
    except ImportError:
        have_libcosim = False
    have_ecos = ecos_available() is None
    with tempfile.TemporaryDirectory(prefix="bench_stepping_") as tmp:
        work = Path(tmp)
        exe = compile_plain_loop(work)
        configs = {v: plain_loop_config(fmu_dir, v, n + 10, work, params) for v in (2, 3)}
        finals = {}
        for v in (2, 3):
            _, res = run_master(fmu_dir, v, "native", params)
            finals[v] = (res.meta["steps"], res["plant.x"][-1], res["plant.y"][-1])
        same = True
        for rnd in range(reps + 1):
            log(f"round {rnd} of {reps} ({pp_name(params)})" + (" (warm-up)" if rnd == 0 else ""))
            got = []
            for v in (2, 3):
                r = run_plain(exe, configs[v])
                same &= (r["steps"], r["x"], r["y"]) == finals[v]
                got.append(((PLAIN, v), r["loop"] / n, r["total"] / n))
                for engine, name in (("native", NATIVE), ("python", PYTHON)):
                    whole, res = run_master(fmu_dir, v, engine, params)
                    same &= (res.meta["steps"], res["plant.x"][-1], res["plant.y"][-1]) == finals[v]
                    got.append(((name, v), res.meta["stepping_seconds"] / n, whole / n))
            if peers:
                full = run_simulate_fmu(fmu_dir, n, signal)
                tenth = run_simulate_fmu(fmu_dir, n // 10, signal)
                got.append(((SIMULATE_FMU, 2), (full - tenth) / (n - n // 10), full / n))
                if have_libcosim:
                    st, wh = run_peer(fmu_dir, "libcosim", n)
                    got.append(((LIBCOSIM, 2), st / n, wh / n))
                    _, wh = run_peer(fmu_dir, "libcosim-observer", n)
                    got.append(((LIBCOSIM_OBS, 2), None, wh / n))
                if have_ecos:
                    for v in (2, 3):
                        st, wh = run_peer(fmu_dir, f"ecos{v}", n)
                        got.append(((ECOS, v), st / n, wh / n))
            if rnd > 0:
                for key, st, wh in got:
                    samples[key].append((st, wh))
    return samples, n, same


def disturbance_cost(fmu_dir: Path, reps: int) -> dict:
    """{(master, FMI version): (median s/step with the random profile, without disturbance,
    their ratio)} for the plain C loop and the native master on the scenario below, in
    interleaved rounds (each round runs both profiles back to back, so that a slow moment of
    the machine hits both), the first round dropped as warm-up."""
    profiles = ("random", "none")
    params = {p: scenario_params(disturbance=p) for p in profiles}
    steps = {p: run_master(fmu_dir, 2, "native", params[p])[1].meta["steps"] for p in profiles}
    samples = defaultdict(list)
    with tempfile.TemporaryDirectory(prefix="bench_stepping_") as tmp:
        work = Path(tmp)
        exe = compile_plain_loop(work)
        configs = {(p, v): plain_loop_config(fmu_dir, v, steps[p] + 10, work, params[p])
                   for p in profiles for v in (2, 3)}
        for rnd in range(reps + 1):
            log(f"disturbance cost, round {rnd} of {reps}" + (" (warm-up)" if rnd == 0 else ""))
            for v in (2, 3):
                for p in profiles:
                    r = run_plain(exe, configs[(p, v)])
                    _, res = run_master(fmu_dir, v, "native", params[p])
                    if rnd > 0:
                        samples[(PLAIN, v, p)].append(r["loop"] / r["steps"])
                        samples[(NATIVE, v, p)].append(res.meta["stepping_seconds"] /
                                                       res.meta["steps"])
    out = {}
    for name in (PLAIN, NATIVE):
        for v in (2, 3):
            with_random = median(samples[(name, v, "random")])
            without = median(samples[(name, v, "none")])
            out[(name, v)] = (with_random, without, with_random / without)
    return out


def print_disturbance_cost(cost: dict, reps: int) -> None:
    print(f"\n## The random profile against no disturbance\n\nThe scenario below with "
          f"disturbance = random and = none, cost per closed-loop step (controller and plant), "
          f"median of {reps} interleaved rounds; target: random / none <= 1.3 in the native "
          f"loop.\n")
    print("| master | FMI | us/step, random | us/step, none | random / none |")
    print("|---|---|---|---|---|")
    for (name, v), (with_random, without, ratio) in cost.items():
        print(f"| {name} | {v} | {us(with_random)} | {us(without)} | {ratio:.2f} |")


def compare_builds(fmu_dir: Path, other: Path, reps: int) -> dict[int, tuple[float, float]]:
    """{FMI version: (median, fastest) ratio of this build's per-step cost to the other's}, on the
    plain C loop (the least master work around the FMUs' doStep), in interleaved rounds; both
    builds must reach the same final state bit for bit."""
    params = scenario_params()
    _, ref = run_master(fmu_dir, 2, "native", params)
    n = ref.meta["steps"]
    times = defaultdict(list)
    with tempfile.TemporaryDirectory(prefix="bench_compare_") as tmp:
        work = Path(tmp)
        exe = compile_plain_loop(work)
        configs = {}
        for key, root in (("this", fmu_dir), ("other", other)):
            (work / key).mkdir()
            configs[key] = {v: plain_loop_config(root, v, n + 10, work / key, params) for v in (2, 3)}
        for rnd in range(reps + 1):
            log(f"comparing builds, round {rnd} of {reps}" + (" (warm-up)" if rnd == 0 else ""))
            for v in (2, 3):
                finals = set()
                for key in ("this", "other"):
                    r = run_plain(exe, configs[key][v])
                    finals.add((r["steps"], r["x"], r["y"]))
                    if rnd > 0:
                        times[(key, v)].append(r["loop"])
                if len(finals) != 1:
                    raise SystemExit(f"FMI {v}: the two builds end in different states: {finals}")
    return {v: (median(times[("this", v)]) / median(times[("other", v)]),
                min(times[("this", v)]) / min(times[("other", v)])) for v in (2, 3)}


def pp_name(params) -> str:
    return f"disturbance {params[1]['disturbance']}"


def summarise(samples) -> dict:
    """{key: (median stepping, min, max, median whole)} in s/step."""
    out = {}
    for key, vals in samples.items():
        st = [s for s, _ in vals if s is not None]
        wh = [w for _, w in vals]
        out[key] = ((median(st), min(st), max(st)) if st else (None, None, None)) + (median(wh),)
    return out


def us(x) -> str:
    return "-" if x is None else f"{x * 1e6:.3g}"


def print_table(summary) -> None:
    print("| master | FMI | us/step, stepping (median) | min - max | us/step, whole run | "
          "stepping / plain C | stepping / native | overhead over plain C [us/step] | note |")
    print("|---|---|---|---|---|---|---|---|---|")
    for (name, v), (st, lo, hi, wh) in summary.items():
        plain = summary[(PLAIN, v)][0]
        nat = summary[(NATIVE, v)][0]
        ratio_c = f"{st / plain:.2f}" if st else "-"
        ratio_n = f"{st / nat:.2f}" if st else f"({wh / nat:.1f}: whole / native stepping)"
        over = f"{(st - plain) * 1e6:.2f}" if st else "-"
        spread = f"{us(lo)} - {us(hi)}" if st else "-"
        print(f"| {name} | {v} | {us(st)} | {spread} | {us(wh)} | {ratio_c} | {ratio_n} | "
              f"{over} | {NOTES[name]} |")


# --- step-size study -------------------------------------------------------------------------
def study_wall_time(fmu_dir, workers: int):
    """Wall time of the full default `ism-cosim study step-size` grid (FMI 2, no plots)."""
    from cosim.studies.step_size.spec import log_spaced
    from cosim.studies.step_size.study import run_step_size_study

    errors = [(y, round(math.degrees(th), 9)) for y, th in PAPER_INITIAL_ERRORS]
    c, p = fmus(fmu_dir, 2)
    with tempfile.TemporaryDirectory(prefix="bench_study_") as out:
        dt, study = timed(run_step_size_study, c, p, h_values=log_spaced(5e-4, 0.2, 10),
                          phis=[0.0, 1e-4, 1e-3, 1e-2], initial_errors=errors, out=out,
                          workers=workers, plots=False, progress=None)
    rows = study.rows.sort_values("run_id").reset_index(drop=True)
    return dt, rows


# --- main ------------------------------------------------------------------------------------
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fmu-dir", type=Path, default=locate.SHIPPED_FMUS,
                        help="root of the FMUs (default: the package folder cosim/data/fmu)")
    parser.add_argument("--reps", type=int, default=9, help="measured rounds (default: 9)")
    parser.add_argument("--skip-study", action="store_true", help="skip the step-size study")
    parser.add_argument("--compare-fmu-dir", type=Path, metavar="DIR",
                        help="only compare the plain C loop's cost per step with the FMUs of "
                             "another build (e.g. another commit's `build_fmu.py --out DIR`)")
    parser.add_argument("--disturbance-cost", action="store_true",
                        help="only compare the cost per step with the random profile and "
                             "without disturbance (plain C loop and native master)")
    parser.add_argument("--child", choices=sorted(PEERS), help=argparse.SUPPRESS)
    parser.add_argument("--steps", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    fmu_dir = args.fmu_dir.resolve()
    if args.child:
        return child_main(fmu_dir, args.child, args.steps)
    reps = max(1, args.reps)
    for v in (2, 3):
        for f in fmus(fmu_dir, v):
            if not f.is_file():
                raise SystemExit(f"{f} not found: run `python build_fmu.py` first (or give --fmu-dir)")
    reason = native.unavailable_reason()
    if reason:
        raise SystemExit(f"the native stepping path is unavailable: {reason}")

    print("## Machine\n")
    for line in machine_description():
        print(f"- {line}")
    if args.compare_fmu_dir:
        other = args.compare_fmu_dir.resolve()
        print(f"\n## This build against {other}\n\nPlain C loop, the scenario below, cost per "
              f"step of this build / of the other, median of {reps} interleaved rounds (fastest "
              f"rounds); the same final state bit for bit.\n")
        for v, (ratio, fastest) in compare_builds(fmu_dir, other, reps).items():
            print(f"- FMI {v}: {ratio:.3f} ({fastest:.3f})")
        return 0
    if args.disturbance_cost:
        cost = disturbance_cost(fmu_dir, reps)
        print_disturbance_cost(cost, reps)
        for v in (2, 3):
            ratio = cost[(NATIVE, v)][2]
            print(f"- FMI {v}: native loop, random / none = {ratio:.2f} (target <= 1.3): "
                  f"{'met' if ratio <= 1.3 else 'NOT met'}")
        return 0

    study = None
    if not args.skip_study:
        workers = usable_cores()
        log("step-size study, 1 worker")
        t1, rows1 = study_wall_time(fmu_dir, 1)
        log(f"step-size study, {workers} workers")
        tp, rowsp = study_wall_time(fmu_dir, workers)
        cols = [c for c in rows1.columns if c not in ("elapsed",)]
        same = rows1[cols].equals(rowsp[cols])
        study = (workers, t1, tp, len(rows1), int(rows1["steps"].sum()), same)

    samples, n, same = measure(fmu_dir, reps, scenario_params(), peers=True)
    summary = summarise(samples)
    print(f"\n## Cost per communication step\n\nScenario: y_tilde0 = -0.5 m, theta_tilde0 = "
          f"30 deg, {DISTURBANCE} disturbance (seed {SEED}), h = {H} s, Gauss-Seidel, {n} steps "
          f"({n * H:.3f} s simulated, up to path_done); median of {reps} interleaved rounds. "
          f"Plain C loop, native and Python master reach the same final state bit for bit: "
          f"{'yes' if same else 'NO'}.\n")
    print_table(summary)
    why = ecos_available()
    if why:
        print(f"\necos (ecospy) skipped: {why} (pip install ecospy; it needs libtbb12)")
    print("\nNot measured: pyfmi and OMSimulator cannot be installed here (their installs "
          "download binaries); cofmpy/cofmupy would replace fmpy 0.3.32 by 0.3.20 and step "
          "through fmpy in Python like engine='python'.")

    # the same loop with cheaper FMUs: what the master itself costs shows more clearly
    samples_none, n_none, same_none = measure(fmu_dir, reps, scenario_params(disturbance="none"),
                                              peers=False)
    summary_none = summarise(samples_none)
    print(f"\nThe same loop without disturbance (disturbance = none: the plant evaluates no "
          f"sinusoids, so the FMUs' own work per step is smaller; {n_none} steps; same final "
          f"state: {'yes' if same_none else 'NO'}):\n")
    print_table(summary_none)

    # --- the paper scenario -----------------------------------------------------------------
    print("\n## The paper scenario (four initial errors, h = 1e-3, FMI 2, random disturbance)\n")
    paper = {}
    for engine in ("native", "python"):
        step_s = whole_s = 0.0
        for y0, th0 in PAPER_INITIAL_ERRORS:
            w, r = run_master(fmu_dir, 2, engine, scenario_params(y0, th0))
            step_s += r.meta["stepping_seconds"]
            whole_s += w
        paper[engine] = (step_s, whole_s)
        print(f"- {engine}: {step_s:.3f} s of stepping, {whole_s:.3f} s in run_closed_loop")

    # --- linear cost --------------------------------------------------------------------------
    counts = (1000, 2000, 5000, 10000, 20000)
    print(f"\n## Cost against the number of steps (FMI 2, runs of {counts[0]}..{counts[-1]} steps "
          f"on the path, median of {reps})\n")
    print("| engine | steps | stepping [s] | whole run [s] | us/step, stepping |")
    print("|---|---|---|---|---|")
    fits = {}
    timings = defaultdict(list)
    for rnd in range(reps):  # interleaved rounds, as above
        log(f"linear cost, round {rnd + 1} of {reps}")
        for engine in ("native", "python"):
            for k in counts:
                w, r = run_master(fmu_dir, 2, engine, scenario_params(), t_end=k * H)
                timings[(engine, k)].append((r.meta["stepping_seconds"], w))
    for engine in ("native", "python"):
        pts = []
        for k in counts:
            st = median(s for s, _ in timings[(engine, k)])
            wh = median(w for _, w in timings[(engine, k)])
            pts.append((k, st, wh))
            print(f"| {engine} | {k} | {st:.4f} | {wh:.4f} | {us(st / k)} |")
        ks, sts, whs = (np.array(c, dtype=float) for c in zip(*pts))
        # weights 1/T: least squares in relative error, so that the short runs count too
        slope, icept = np.polyfit(ks, sts, 1, w=1 / sts)
        w_slope, w_icept = np.polyfit(ks, whs, 1, w=1 / whs)
        resid = np.max(np.abs(sts - (slope * ks + icept)) / sts)
        fits[engine] = (slope, icept, w_slope, w_icept, resid)
    print()
    for engine, (slope, icept, w_slope, w_icept, resid) in fits.items():
        print(f"- {engine}: stepping = {icept * 1e3:.2f} ms + {slope * 1e6:.3g} us x steps "
              f"(largest relative deviation from the line {resid:.1%}); whole run = "
              f"{w_icept * 1e3:.1f} ms + {w_slope * 1e6:.3g} us x steps")

    # --- step-size study ----------------------------------------------------------------------
    if study:
        workers, t1, tp, runs, steps, same_rows = study
        print(f"\n## Full step-size study: local pool ({workers} workers) against one worker\n")
        print(f"cosim.studies.step_size.study.run_step_size_study with the defaults of `ism-cosim study "
              f"step-size` (10 log-spaced h in 5e-4..0.2 s, phi 0, 1e-4, 1e-3, 1e-2, the four "
              f"initial errors, both orderings, random disturbance; FMI 2; no plots): {runs} runs, "
              f"{steps} steps.\n")
        print(f"- 1 worker (in this process): {t1:.2f} s; {workers} worker processes: {tp:.2f} s; "
              f"speed-up {t1 / tp:.2f}, parallel efficiency {t1 / (workers * tp):.0%}; "
              f"identical results tables: {'yes' if same_rows else 'NO'}")

    # --- targets ------------------------------------------------------------------------------
    print("\n## Targets (ratios from this run)\n")
    med = {k: v[0] for k, v in summary.items()}
    med_none = {k: v[0] for k, v in summary_none.items()}
    fastest = {k: v[1] for k, v in summary.items()}
    for v in (2, 3):
        r = med[(NATIVE, v)] / med[(PLAIN, v)]
        r_min = fastest[(NATIVE, v)] / fastest[(PLAIN, v)]
        print(f"- FMI {v}: native / plain C loop = {r:.2f} (fastest rounds: {r_min:.2f}; "
              f"target <= 1.5): {'met' if r <= 1.5 else 'NOT met'}")
    for v in (2, 3):
        s = med[(PYTHON, v)] / med[(NATIVE, v)]
        s_none = med_none[(PYTHON, v)] / med_none[(NATIVE, v)]
        print(f"- FMI {v}: Python / native = {s:.1f} (target >= 20): "
              f"{'met' if s >= 20 else 'NOT met'}; the FMUs' own work bounds it: even the plain C "
              f"loop is only {med[(PYTHON, v)] / med[(PLAIN, v)]:.1f}x faster than Python here "
              f"(without disturbance: Python / native = {s_none:.1f}, "
              f"{'met' if s_none >= 20 else 'NOT met'})")
    for v in (2, 3):
        r = med[(NATIVE, v)] / med_none[(NATIVE, v)]
        print(f"- FMI {v}: native loop, random profile / no disturbance = {r:.2f} per step "
              f"(target <= 1.3): {'met' if r <= 1.3 else 'NOT met'}")
    if (LIBCOSIM, 2) in med:
        r = med[(LIBCOSIM, 2)] / med[(NATIVE, 2)]
        print(f"- FMI 2: libcosim / native = {r:.2f} (target > 1, native faster): "
              f"{'met' if r > 1 else 'NOT met'}")
    st, wh = paper["native"]
    print(f"- paper scenario: {st:.3f} s of stepping ({wh:.3f} s with loading and "
          f"initialisation), target well under 1 s: {'met' if wh < 0.5 else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
