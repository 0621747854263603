#!/usr/bin/env python3
"""Cost per step of the Python reference projection: windowed (PathTracker, what the FMUs do
in Step Mode) against the global search, on the paper path and on a long random path.

    python benchmarks/bench_path_projection.py [--segments 1000] [--reps 5]

A vehicle drives along each path 0.2 m to its left in steps of 0.02 m; each step projects the
pose (and, for the tracker, commits it).  Prints the median cost per step over the repetitions
and the ratios: the windowed cost should not grow with the number of segments, the global one
grows linearly.  This is the Python reference; the FMUs' C cost is measured by the C side.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from ism_controller.paths import PathTracker, named_path, parse_path, random_path_document  # noqa: E402


def _poses(path, step=0.02, offset=0.2, limit=4000):
    s = np.arange(0.0, path.length, step)[:limit]
    out = []
    for v in s:
        x, y, th, _ = path.evaluate(v)
        out.append((x - offset * math.sin(th), y + offset * math.cos(th)))
    return out


def _windowed(path, poses):
    t = PathTracker(path)
    start = time.perf_counter()
    for x, y in poses:
        t.commit(t.project(x, y))
    return (time.perf_counter() - start) / len(poses)


def _global(path, poses):
    start = time.perf_counter()
    for x, y in poses:
        path.project(x, y)
    return (time.perf_counter() - start) / len(poses)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--segments", type=int, default=1000)
    ap.add_argument("--reps", type=int, default=5)
    args = ap.parse_args(argv)
    paths = {"paper (3 segments)": named_path("paper"),
             f"random ({args.segments} segments)": parse_path(
                 random_path_document(np.random.default_rng(0), 1.2, n_segments=args.segments))}
    rows = {}
    for name, path in paths.items():
        poses = _poses(path)
        w = statistics.median(_windowed(path, poses) for _ in range(args.reps))
        g = statistics.median(_global(path, poses[:400]) for _ in range(args.reps))
        rows[name] = (w, g)
        print(f"{name:>24}: windowed {w * 1e6:8.1f} us/step, global {g * 1e6:9.1f} us/step, "
              f"global/windowed {g / w:6.1f}x")
    (w0, g0), (w1, g1) = rows.values()
    print(f"long path / paper path: windowed {w1 / w0:.2f}x, global {g1 / g0:.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
