"""Whatever an importer calls, in any order and with any value (tests/fuzz_fmi.py), every FMU of
both versions answers without a crash, a hang or a non-finite output read with status OK, on the
binaries as built and on ASan/UBSan rebuilds from the FMUs' own sources.
"""
from __future__ import annotations

import pytest

import fuzz_fmi
from conftest import FMI_VERSIONS, REBUILT_MODELS, fmu_path, missing


@pytest.mark.slow
@pytest.mark.sanitizer
def test_fuzz_every_fmu_of_both_versions_also_with_sanitizers(fmu_dir, tmp_path):
    """Random FMI call sequences (tests/fuzz_fmi.py) on the binaries and on ASan/UBSan
    rebuilds from the FMUs' own sources; a crash, hang, leak, non-finite OK output, half-applied
    set or unexplained error fails with the seed that reproduces it. About a minute; longer runs:
    python tests/fuzz_fmi.py --fmu-dir <dir> --sanitize --batches 1000."""
    # the rivals of docs/rivals.md share one framework and layout: one of them stands for all
    # here, as in the rebuild tests (REBUILT_MODELS), since each model adds an ASan rebuild
    fmus = [fmu_path(fmu_dir, m, v) for m in REBUILT_MODELS for v in FMI_VERSIONS]
    sanitize = fuzz_fmi.asan_runtime() is not None
    targets = fuzz_fmi.prepare_targets(fmus, tmp_path, sanitize=sanitize)
    plain = [t for t in targets if not t.sanitized]
    sanitized = [t for t in targets if t.sanitized]
    calls, failures = fuzz_fmi.fuzz(plain, batches=2, seeds_per_batch=3, calls=1500, seed=0,
                                    timeout=120, jobs=2, progress=None)
    if sanitized:
        more, failed = fuzz_fmi.fuzz(sanitized, batches=1, seeds_per_batch=2, calls=1500, seed=100,
                                     timeout=300, jobs=2, progress=None)
        calls, failures = calls + more, failures + failed
    assert failures == []
    print(f"fuzz: {calls} FMI calls on {len(targets)} binaries")
    assert calls >= len(plain) * 2 * 3 * 1500
    if not sanitize:
        missing("no ASan runtime (libasan): the sanitized half of the fuzz test did not run")
