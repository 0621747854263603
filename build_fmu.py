#!/usr/bin/env python3
"""Build every FMU of the project, for FMI 2.0 and FMI 3.0 co-simulation.

    python build_fmu.py                 # all models -> cosim/data/fmu/fmi2/<Model>.fmu, .../fmi3/<Model>.fmu
    python build_fmu.py --out DIR       # another output root: DIR/fmi2/<Model>.fmu, DIR/fmi3/<Model>.fmu
    python build_fmu.py --model IsmController --fmi-version 3
    python build_fmu.py --platforms x86_64-linux aarch64-linux   # only these binaries
    python build_fmu.py --tables        # regenerate the manual's variable tables

It also compiles the master's native stepping loop (cosim/engine/native/stepper.c) into
<out>/../native/ (default cosim/data/native/; ``--native-dir`` elsewhere).  If that fails, it
says why and the master falls back to its Python loop (``--require-native``: fail instead).

By default everything goes into the package folder cosim/data/, where an installed package
carries the FMUs and the library it ships (cosim/engine/locate.py): after ``pip install -e .`` and
``python build_fmu.py``, ``ism-cosim`` finds them from any folder, as in a package installed
from a wheel (whose build runs this script, hatch_build.py).  Staging and CMake files go to
build/fmu-work/ (``--work``), outside the package.

Each FMU holds its binaries and its C sources with sources/buildDescription.xml, so ``fmpy
compile`` rebuilds it on yet another platform. The binaries: Linux x86-64 (compiled through
fmpy.build), Windows x86-64 and, in FMI 3.0 FMUs, Linux aarch64 (FMI 2.0 has no folder for it),
cross-compiled with Debian's MinGW-w64 and aarch64 GCC, all with warnings as errors and the
same flags (fmu_build/platforms.py). By default every platform whose compiler is installed is
built, and the others are named with the reason they were left out. The steps live in the
``fmu_build`` package.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from cosim.engine import locate
from cosim.engine.variables import TableError
from fmu_build import package, platforms


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=locate.SHIPPED_FMUS,
                        help="output root (default: the package folder cosim/data/fmu)")
    parser.add_argument("--work", type=Path, default=package.ROOT / "build" / "fmu-work",
                        help="staging and CMake directory (default: build/fmu-work)")
    parser.add_argument("--model", action="append", choices=package.model_names(),
                        help="build only this model (repeatable)")
    parser.add_argument("--fmi-version", type=int, action="append", choices=package.FMI_VERSIONS,
                        help="build only this FMI version (repeatable)")
    parser.add_argument("--platforms", nargs="+", choices=list(platforms.BY_NAME),
                        help="build binaries for these platforms only (default: every platform "
                             "whose compiler is installed)")
    parser.add_argument("--native-dir", type=Path, default=None,
                        help="where to put the native stepper library (default: <out>/../native)")
    parser.add_argument("--require-native", action="store_true",
                        help="fail (exit status 1) if the native stepper cannot be built")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                        help="FMUs compiled at once (default: the number of cores)")
    parser.add_argument("--verbose", action="store_true", help="show the CMake output")
    parser.add_argument("--tables", action="store_true",
                        help="only rewrite the variable tables of the manual (docs/manual/fmus.md) "
                             "from the variable tables")
    args = parser.parse_args(argv)
    try:
        return _run(args)
    except (package.UnknownModelError, TableError, platforms.CrossBuildError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2


def _run(args: argparse.Namespace) -> int:
    if args.tables:
        from fmu_build import manual_tables

        models = [package.load(name) for name in package.model_names()]
        page = package.ROOT / manual_tables.PAGE
        changed = manual_tables.write_page(page, models)
        print(f"{manual_tables.PAGE} updated" if changed else f"{manual_tables.PAGE} already up to date")
        return 0
    out = args.out.resolve()
    work = args.work.resolve()
    targets, left_out = platforms.select(args.platforms)
    print(f"platforms: {', '.join(p.name for p in targets)}", flush=True)
    for line in left_out:
        print(f"left out {line}", flush=True)
    pairs = [(name, version) for name in args.model or package.model_names()
             for version in args.fmi_version or package.FMI_VERSIONS]

    def build(pair):
        t0 = time.perf_counter()
        path = package.build(*pair, out, work, quiet=not args.verbose, targets=targets)
        return path, time.perf_counter() - t0

    # each (model, version) stages and compiles in its own work folder, the compilers being
    # subprocesses: a pool of one thread per core keeps them all busy
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        for path, seconds in pool.map(build, pairs):
            print(f"built {path} ({seconds:.1f} s)", flush=True)
    built = _build_native((args.native_dir or out.parent / "native").resolve())
    return 0 if built or not args.require_native else 1


def _build_native(native_dir: Path) -> bool:
    """Compile the native stepper; a failure is reported, and fatal only with --require-native
    (otherwise the master falls back to its Python loop, saying why)."""
    from fmu_build import native

    t0 = time.perf_counter()
    try:
        path = native.build(native_dir)
    except native.NativeBuildError as e:
        print(f"warning: native stepper not built, run_closed_loop will use its Python loop: {e}",
              file=sys.stderr, flush=True)
        return False
    print(f"built {path} ({time.perf_counter() - t0:.1f} s)", flush=True)
    return True


if __name__ == "__main__":
    sys.exit(main())
