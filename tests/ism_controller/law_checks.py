"""What the tests of the control laws' FMUs against their Python references share: the
comparison of every output and the random poses they are compared on."""
from __future__ import annotations

import math

import numpy as np
import pytest


def assert_outputs_match(got: dict, want: dict, where) -> None:
    """The reference covers every output and agrees to rounding: the C and the Python evaluate
    the same operations in the same order, only the libm's last bits may differ."""
    assert set(got) == set(want), (sorted(got), sorted(want))
    for name, value in want.items():
        if isinstance(value, (bool, np.bool_)):
            assert got[name] == bool(value), (name, where)
        else:
            assert got[name] == pytest.approx(value, rel=1e-12, abs=1e-12), (name, where)


def random_poses(path, rng, n, spread=1.5):
    """Poses near the path (|offset| < spread, any heading), a few beyond its ends."""
    poses = []
    for si, oi in zip(rng.uniform(-1.0, path.length + 1.0, n), rng.uniform(-spread, spread, n)):
        x, y, heading, _ = path.evaluate(min(max(si, 0.0), path.length))
        poses.append((x - oi * math.sin(heading), y + oi * math.cos(heading),
                      heading + rng.uniform(-math.pi, math.pi)))
    return poses
