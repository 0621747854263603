#!/usr/bin/env python3
"""Monte-Carlo runs per second: native against Python stepping, one process against the pool.

    python build_fmu.py && python benchmarks/bench_monte_carlo.py [--n 40] [--study-seed 0]

Samples the first ``--n`` runs of ``ism-cosim study monte-carlo --study-seed S`` (the default
ranges: paper and random paths, every profile, both orderings, boundary layers) and, in one
process, runs each of them with the native stepping loop and with the Python loop, interleaved
(native, Python, native, ...) so that a slow moment of the machine hits both alike; then the
same runs on the local process pool (``--workers``, default the available cores) through the
study's executor, native.  Prints runs/s, steps/s and the ratios.  Everything a run costs is
timed (loading, instantiating and initialising the FMUs, stepping, the metrics, max_exit and the
boundary-layer bound), which is what sizes a study.  This is a benchmark, not a test.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def main(argv=None) -> int:
    from cosim.studies.monte_carlo import spec as mc
    from cosim.studies.executor import default_workers, run_study
    from cosim.studies.spec import fmu_info
    from cosim.studies.store import ResultsStore

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=40)
    ap.add_argument("--study-seed", dest="seed", type=int, default=0)
    ap.add_argument("--fmu-dir", default=None,
                    help="FMU root (default: the package's, where build_fmu.py writes)")
    ap.add_argument("--workers", type=int, default=default_workers())
    args = ap.parse_args(argv)
    from cosim.engine.locate import fmu_files

    c, p = fmu_files(("IsmController", "DubinsPlant"), 2, args.fmu_dir)
    specs = mc.sample_runs(args.n, args.seed, fmu_info(c), fmu_info(p))

    times = {"native": 0.0, "python": 0.0}
    steps = {"native": 0, "python": 0}
    for spec in specs:
        for engine in ("native", "python"):
            t0 = time.perf_counter()
            result = mc.run_spec(spec, c, p, engine=engine)
            times[engine] += time.perf_counter() - t0
            steps[engine] += result.meta["steps"]
    assert steps["native"] == steps["python"]

    with tempfile.TemporaryDirectory() as tmp, \
            ResultsStore(Path(tmp) / "results.csv", mc.COLUMNS) as store:
        t0 = time.perf_counter()
        done = run_study(specs, store, c, p, workers=args.workers, progress=None,
                         worker=mc.execute_monte_carlo_run)
        pool = time.perf_counter() - t0
        engines = set(store.load()["engine"])

    n = len(specs)
    print(f"{n} Monte-Carlo runs (seed {args.seed}), {steps['native']} steps in all, "
          f"{os.cpu_count()} CPUs, Python {sys.version.split()[0]}")
    print(f"{'how':<52} {'runs/s':>8} {'us/step':>8} {'vs Python':>10}")
    rows = [("one process, Python loop (co-simulation only)", n / times["python"],
             1e6 * times["python"] / steps["python"]),
            ("one process, native loop (co-simulation only)", n / times["native"],
             1e6 * times["native"] / steps["native"]),
            (f"pool of {args.workers}, native, whole run (metrics, bound)", done.ran / pool,
             1e6 * pool / steps["native"])]
    base = rows[0][1]
    for how, rate, us in rows:
        print(f"{how:<52} {rate:8.2f} {us:8.2f} {rate / base:10.2f}")
    print(f"pool engine(s): {', '.join(sorted(engines))}; the pool's time includes starting its "
          "worker processes, which weighs on a few runs (a whole study prints its own rate)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
