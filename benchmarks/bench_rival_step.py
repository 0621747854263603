#!/usr/bin/env python3
"""CPU time per controller step of every controller of ``ism-cosim benchmark``, as a ratio to
the IsmController's (docs/rivals.md, "CPU time").

    python build_fmu.py && python benchmarks/bench_rival_step.py [--reps 7] [--steps 200000] [--out cpu.csv]

Each controller FMU runs alone in the plain C loop of benchmarks/controller_loop.c (set the
pose, read omega and s, fmi2DoStep), on the paper path with the poses of
bench_controller_path.py, with its default parameters; the controllers alternate over the
rounds (the first is dropped as warm-up) and the median per controller is its time. ``--out``
writes the table (controller, model, ns_per_step, cpu_ratio) that ``ism-cosim benchmark
--cpu-time`` puts into its table. This is a benchmark, not a test: nothing here asserts a
wall-clock time.
"""
from __future__ import annotations

import argparse
import csv
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from fmpy import extract, read_model_description  # noqa: E402

from bench_controller_path import build_loop, poses_along  # noqa: E402
from cosim.studies.benchmark.spec import CONTROLLERS  # noqa: E402
from ism_controller.paths import BUILTIN_DOCUMENTS, parse_path  # noqa: E402


def main(argv=None) -> int:
    from cosim.engine.locate import fmu_root

    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--fmu-dir", type=Path, default=fmu_root(),
                        help="FMU root (default: the package's, where build_fmu.py writes)")
    parser.add_argument("--reps", type=int, default=7)
    parser.add_argument("--steps", type=int, default=200_000)
    parser.add_argument("--out", type=Path, default=None, help="write the table to this CSV file")
    args = parser.parse_args(argv)
    if args.out is not None and args.out.exists():
        raise SystemExit(f"{args.out} exists; remove it or choose another --out")
    doc = BUILTIN_DOCUMENTS["paper"]
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        exe = build_loop(work)
        (work / "path.json").write_text(doc)
        poses_along(parse_path(doc), args.steps, np.random.default_rng(1)).astype(
            np.float64).tofile(work / "poses.bin")
        commands = {}
        for key, model in CONTROLLERS.items():
            fmu = args.fmu_dir / "fmi2" / f"{model}.fmu"
            if not fmu.is_file():
                raise SystemExit(f"{fmu} not found; build the FMUs with `python build_fmu.py`")
            md = read_model_description(str(fmu))
            unzip = Path(extract(str(fmu), unzipdir=str(work / model)))
            lib = unzip / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
            vr = {v.name: v.valueReference for v in md.modelVariables}
            commands[key] = [str(exe), str(lib), md.guid, str(work / "path.json"),
                             str(work / "poses.bin"), str(args.steps),
                             *(str(vr[n]) for n in ("x", "y", "theta", "path", "omega", "s"))]
        times = {key: [] for key in commands}
        for rep in range(args.reps + 1):
            for key, cmd in commands.items():
                out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.split()
                if rep > 0:
                    times[key].append(float(out[0]))
    medians = {key: statistics.median(t) for key, t in times.items()}
    rows = [{"controller": key, "model": CONTROLLERS[key], "ns_per_step": medians[key],
             "cpu_ratio": medians[key] / medians["ism"]} for key in commands]
    print(f"each controller alone in a C loop on the paper path, {args.steps} steps, median of "
          f"{args.reps} interleaved rounds")
    for r in rows:
        print(f"  {r['controller']:14s} {r['ns_per_step']:8.1f} ns/step   {r['cpu_ratio']:.2f} x iSM")
    if args.out is not None:
        with open(args.out, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
