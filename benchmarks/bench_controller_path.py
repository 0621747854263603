#!/usr/bin/env python3
"""Cost per step of the IsmController FMU on a 1000-segment path against the paper path.

    python build_fmu.py && python benchmarks/bench_controller_path.py [--reps 7] [--steps 200000]

The controller runs alone in a plain C loop (benchmarks/controller_loop.c, compiled here): per
step the loop sets the vehicle pose, reads omega and s, and calls fmi2DoStep, which commits the
nearest point; so the time is the controller's, with the windowed projection of
docs/design.md, "Paths: projection". The poses follow each path at 0.8 m/s (h = 1e-3 s) with a
slowly varying lateral offset (up to 0.4 m) and heading error (up to 0.3 rad); on the paper
path (16.6 m) they go back and forth along it. The 1000-segment path is a random admissible
document (ism_controller.paths.random_path_document: lines and arcs of one to three R_low, every
radius >= R_low). The paths alternate over the rounds (the first round is dropped as warm-up);
the ratio of the median costs is the result.
This is a benchmark, not a test: nothing here asserts a wall-clock time.
"""
from __future__ import annotations

import argparse
import math
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import fmpy  # noqa: E402
from fmpy import extract, read_model_description  # noqa: E402

from ism_controller.design import R_low  # noqa: E402
from ism_controller.paths import BUILTIN_DOCUMENTS, parse_path, random_path_document  # noqa: E402

H, SPEED = 1e-3, 0.8


def poses_along(path, n: int, rng) -> np.ndarray:
    """n poses moving along the path at SPEED (back and forth if it is shorter than the run)."""
    k = np.arange(n)
    travel = SPEED * H * k
    s = np.abs((travel + path.length) % (2 * path.length) - path.length)  # triangle wave
    phase = rng.uniform(0, 2 * math.pi, 2)
    offset = 0.4 * np.sin(0.3 * travel + phase[0])
    turn = 0.3 * np.sin(0.5 * travel + phase[1])
    out = np.empty((n, 3))
    for i in range(n):
        x, y, th, _ = path.evaluate(float(s[i]))
        out[i] = (x - offset[i] * math.sin(th), y + offset[i] * math.cos(th), th + turn[i])
    return out


def build_loop(work: Path) -> Path:
    exe = work / "controller_loop"
    headers = Path(fmpy.__file__).parent / "c-code"
    cmd = ["gcc", "-O2", "-std=c99", "-D_POSIX_C_SOURCE=200809L", f"-I{headers}",
           str(ROOT / "benchmarks" / "controller_loop.c"), "-ldl", "-o", str(exe)]
    subprocess.run(cmd, check=True)
    return exe


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    from cosim.engine.locate import fmu_root

    parser.add_argument("--fmu-dir", type=Path, default=fmu_root(),
                        help="FMU root (default: the package's, where build_fmu.py writes)")
    parser.add_argument("--reps", type=int, default=7)
    parser.add_argument("--steps", type=int, default=200_000)
    args = parser.parse_args(argv)
    fmu = args.fmu_dir / "fmi2" / "IsmController.fmu"
    if not fmu.is_file():
        raise SystemExit(f"{fmu} not found; build the FMUs with `python build_fmu.py`")
    rng = np.random.default_rng(1)
    r_low = R_low(0.8, 0.182, 1.0)
    long_doc = random_path_document(rng, r_low, form="segments", n_segments=1000)
    cases = {"paper (3 segments)": BUILTIN_DOCUMENTS["paper"],
             f"random ({len(parse_path(long_doc).segments)} segments)": long_doc}
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        exe = build_loop(work)
        md = read_model_description(str(fmu))
        unzip = Path(extract(str(fmu), unzipdir=str(work / "fmu")))
        lib = unzip / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
        vr = {v.name: v.valueReference for v in md.modelVariables}
        files = {}
        for i, (name, doc) in enumerate(cases.items()):
            path = parse_path(doc)
            (work / f"path{i}.json").write_text(doc)
            poses_along(path, args.steps, rng).astype(np.float64).tofile(work / f"poses{i}.bin")
            files[name] = (work / f"path{i}.json", work / f"poses{i}.bin", path)
        times = {name: [] for name in cases}
        for rep in range(args.reps + 1):
            for name, (path_file, poses_file, _) in files.items():
                out = subprocess.run(
                    [str(exe), str(lib), md.guid, str(path_file), str(poses_file), str(args.steps),
                     *(str(vr[n]) for n in ("x", "y", "theta", "path", "omega", "s"))],
                    check=True, capture_output=True, text=True).stdout.split()
                if rep > 0:
                    times[name].append(float(out[0]))
    print(f"IsmController alone in a C loop, {args.steps} steps of h = {H} s, median of "
          f"{args.reps} interleaved rounds")
    medians = {name: statistics.median(t) for name, t in times.items()}
    for name, (_, _, path) in files.items():
        print(f"  {name:28s} length {path.length:9.1f} m   {medians[name]:8.1f} ns/step")
    paper, long_name = list(medians)
    ratio = medians[long_name] / medians[paper]
    print(f"ratio {long_name} / {paper}: {ratio:.2f} (target <= 1.5: "
          f"{'met' if ratio <= 1.5 else 'NOT met'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
