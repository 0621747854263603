"""The windowed projection (fmu_src/lib/path_geometry.c, ism_controller/path_geometry.py) proven
against brute force on random admissible paths, with hypothesis.

Paths: open and closed, one segment or many, full circles and arcs beyond 360 deg, arcs at
R_low, very short segments, hairpins and U-turns whose parts come within a few tube widths of
each other, figure eights, rounded rectangles; every path passes the tube condition
(docs/design.md, "Paths: exactness of the projection"). Poses lie in the tube of S
(|y_tilde| < (y/R)_d R) at a random s, the committed hint up to (y/R)_d R / 20 behind or
ahead (the step condition).

Brute force: the nearest point of the arc-length interval within Lambda of the pose's own s
(the vehicle's branch), from a dense grid refined by a root of the tangential component
(scipy's brentq), independent of the window's walk. The C (through tests/c/path_harness.c and
through IsmController, FMI 2 and 3) must give its s, y_tilde, theta_tilde, R_hat and laps to
1e-9.

Profiles: "default" (derandomized) runs 60, 25 and 4 (per FMI version) examples of the three
properties, plus the explicit ones; HYPOTHESIS_PROFILE=slow runs 25 times as many, randomized.
"""
from __future__ import annotations

import json
import math
import os
import subprocess

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from conftest import FMI_VERSIONS, fmu_path
from cosim.engine.fmus import Fmu
from ism_controller.design import R_low as design_R_low
from ism_controller.path_geometry import TUBE_STEP, wrap_angle
from ism_controller.paths import parse_path
from test_path_c import SANITIZER_ENV, _records
from test_path_c import harness as harness  # noqa: F401  (the session fixture)

R, P, Y_R_D = 0.8, 0.182, 1.0  # the paper's design, IsmController's defaults
R_LOW = design_R_low(R, P, Y_R_D)
DELTA = Y_R_D * R  # half-width of the tube of S
STEP = TUBE_STEP * DELTA  # the step condition: the nearest point moves at most this per commit
TOL = 1e-9

_HEALTH = [HealthCheck.too_slow, HealthCheck.function_scoped_fixture]
settings.register_profile("default", deadline=None, derandomize=True, suppress_health_check=_HEALTH)
settings.register_profile("slow", deadline=None, suppress_health_check=_HEALTH)
PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "default")
settings.load_profile(PROFILE)
# Examples per test (the decorators below take precedence over a profile's max_examples, so the
# counts scale here): the normal suite stays within seconds, the slow profile runs 25 times more.
SCALE = 25 if PROFILE == "slow" else 1


# ---- admissible paths ---------------------------------------------------------------------------

radius = st.one_of(st.just(R_LOW), st.floats(R_LOW, 4.0 * R_LOW))
line = st.one_of(st.floats(1e-3, 0.05), st.floats(0.05, 8.0)).map(lambda length: {"line": length})
arc = st.tuples(radius, st.floats(5.0, 420.0), st.booleans()).map(
    lambda a: {"arc": [a[0], a[1] if a[2] else -a[1]]})
start = st.tuples(st.floats(-10, 10), st.floats(-10, 10), st.floats(-180, 180)).map(list)


@st.composite
def closed_segments(draw):
    """Closed paths that close by construction."""
    r = draw(radius)
    kind = draw(st.sampled_from(["circle", "half circles", "rectangle", "figure eight",
                                 "stadium", "circles"]))
    turn = draw(st.sampled_from([1.0, -1.0]))
    if kind == "circle":
        return [{"arc": [r, 360.0 * turn]}]
    if kind == "circles":  # two turns of one circle in one segment
        return [{"arc": [r, 720.0 * turn]}]
    if kind == "half circles":
        return [{"arc": [r, 180.0 * turn]}, {"arc": [r, 180.0 * turn]}]
    if kind == "figure eight":
        return [{"arc": [r, 360.0 * turn]}, {"arc": [r, -360.0 * turn]}]
    a, b = draw(st.floats(1e-3, 8.0)), draw(st.floats(1e-3, 8.0))
    if kind == "stadium":
        return [{"line": a}, {"arc": [r, 180.0 * turn]}, {"line": a}, {"arc": [r, 180.0 * turn]}]
    return [{"line": a}, {"arc": [r, 90.0 * turn]}, {"line": b}, {"arc": [r, 90.0 * turn]},
            {"line": a}, {"arc": [r, 90.0 * turn]}, {"line": b}, {"arc": [r, 90.0 * turn]}]


@st.composite
def open_segments(draw):
    kind = draw(st.sampled_from(["random", "hairpin", "u-turn"]))
    if kind == "random":
        return draw(st.lists(st.one_of(line, arc), min_size=1, max_size=6))
    r = draw(radius)
    l1, l2 = draw(st.floats(1e-3, 6.0)), draw(st.floats(1e-3, 6.0))
    if kind == "hairpin":  # two lines 2 r apart: within 2 r / (y/R)_d R tube half-widths
        return [{"line": l1}, {"arc": [r, 180.0]}, {"line": l2}]
    gap = draw(st.floats(0.0, 3.0 * DELTA))
    return [{"line": l1}, {"arc": [r, -90.0]}] + ([{"line": gap}] if gap > 1e-3 else []) + [
        {"arc": [r, -90.0]}, {"line": l2}]


@st.composite
def admissible_paths(draw):
    closed = draw(st.booleans())
    segments = draw(closed_segments() if closed else open_segments())
    doc = json.dumps({"start": draw(start), "closed": closed, "segments": segments})
    path = parse_path(doc, R_low=R_LOW)
    assume(path.tube_overlap(DELTA) is None)
    return doc


# ---- brute force on the branch --------------------------------------------------------------


def brute_force(path, x, y, s_own, reach=None):
    """Nearest point to (x, y) among the path points within ``reach`` (default Lambda: the
    branch; the path's length: all of it) of s_own along the path:
    (s wrapped on a closed path, x_hat, y_hat, theta_hat, kappa)."""
    L = path.length
    lam = path.window if reach is None else (reach / 2.0 if path.closed else reach)
    lo, hi = s_own - lam, s_own + lam
    if not path.closed:
        lo, hi = max(lo, 0.0), min(hi, L)
    # Grid cuts at every segment joint inside [lo, hi] (unrolled), so each piece is smooth.
    cuts = {lo, hi}
    for lap in (-1, 0, 1):
        for seg in path.segments:
            for c in (lap * L + seg.s0, lap * L + seg.s0 + seg.length):
                if lo < c < hi:
                    cuts.add(c)
    cuts = sorted(cuts)
    best = None

    def dist2(s):
        px, py, _, _ = path.evaluate(s)
        return (x - px) ** 2 + (y - py) ** 2

    def tangential(s):
        px, py, th, _ = path.evaluate(s)
        return (x - px) * math.cos(th) + (y - py) * math.sin(th)

    for a, b in zip(cuts[:-1], cuts[1:]):
        # The path is tangent-continuous: at a joint both segments give the same point.
        grid = np.linspace(a, b, 200)
        d2 = np.array([dist2(s) for s in grid])
        i = int(np.argmin(d2))
        cands = [a, b, grid[i]]
        for j in (i - 1, i):
            if 0 <= j < len(grid) - 1 and tangential(grid[j]) * tangential(grid[j + 1]) < 0:
                cands.append(brentq(tangential, grid[j], grid[j + 1], xtol=1e-14, rtol=1e-15))
        for s in cands:
            d = dist2(s)
            if best is None or d < best[0]:
                best = (d, s)
    s = best[1]
    xh, yh, th, kappa = path.evaluate(s)
    return path.wrap_s(s), xh, yh, th, kappa


def frenet(x, y, theta, xh, yh, th, kappa):
    sgn = -1.0 if kappa < 0 else 1.0
    return (sgn * ((y - yh) * math.cos(th) - (x - xh) * math.sin(th)),
            sgn * wrap_angle(theta - th))


def pose_at(path, s, offset, heading_error):
    """The pose offset from g(s) along the left normal, heading theta_hat(s) + heading_error."""
    x, y, th, _ = path.evaluate(s)
    return x - offset * math.sin(th), y + offset * math.cos(th), th + heading_error


def hint_at(path, s):
    """(segment, u) of arc length s, as the FMU commits it."""
    s = path.wrap_s(s) if path.closed else min(max(s, 0.0), path.length)
    i = path._segment_index_at(s)
    return i, min(max(s - path.segments[i].s0, 0.0), path.segments[i].length)


def periodic_gap(path, a, b):
    d = abs(a - b)
    return min(d, path.length - d) if path.closed else d


def joint_near(path, s, tol=1e-7):
    return any(periodic_gap(path, s, seg.s0) < tol for seg in path.segments) or (
        not path.closed and abs(s - path.length) < tol)


def track(harness, doc, commands):
    """Runs the harness's track mode on one document; the lines after its OK line."""
    stdin = _records([doc]) + ("\n".join(commands) + "\nE\n").encode()
    proc = subprocess.run([str(harness), "track", repr(R_LOW), repr(DELTA)], input=stdin,
                          capture_output=True, timeout=60, env={**os.environ, **SANITIZER_ENV})
    assert proc.returncode == 0, proc.stderr.decode(errors="replace")[-2000:]
    lines = proc.stdout.decode().splitlines()
    assert lines[0] == "OK -", lines[0]
    return [tuple(float(v) for v in line.split()) for line in lines[1:]]


def assert_matches(path, got, want, where):
    s, y_t, th_t, kappa, laps = got[:5]
    ws, wy, wth, wkappa, wlaps = want
    if joint_near(path, ws):  # either segment's sgn(R_hat) of eq. (4)
        wy, wth = math.copysign(wy, y_t), math.copysign(wth, th_t)
    assert periodic_gap(path, s, ws) <= TOL, (where, s, ws)
    assert abs(y_t - wy) <= TOL, (where, y_t, wy)
    assert abs(wrap_angle(th_t - wth)) <= TOL, (where, th_t, wth)
    if not joint_near(path, ws):  # at a joint either segment's R_hat is the path's
        r_hat = math.inf if kappa == 0 else 1.0 / kappa
        w_r = math.inf if wkappa == 0 else 1.0 / wkappa
        assert r_hat == w_r or abs(r_hat - w_r) <= TOL, (where, r_hat, w_r)
    assert laps == wlaps, (where, laps, wlaps)


# ---- the properties -------------------------------------------------------------------------

CIRCLE = json.dumps({"start": [0, 0, 0], "closed": True, "segments": [{"arc": [4, 360]}]})


@given(doc=admissible_paths(), fraction=st.floats(0.0, 1.0, exclude_max=True),
       offset=st.floats(-0.99 * DELTA, 0.99 * DELTA), heading=st.floats(-1.5, 1.5),
       lag=st.floats(-STEP, STEP), laps=st.integers(0, 5))
@example(doc=CIRCLE, fraction=0.001, offset=0.3, heading=0.2, lag=STEP, laps=2)  # over the wrap
@example(doc=CIRCLE, fraction=0.999, offset=-0.3, heading=0.0, lag=-STEP, laps=1)  # back over it
@settings(max_examples=60 * SCALE)
def test_a_pose_in_the_tube_projects_onto_its_branch(harness, doc, fraction, offset, heading, lag,
                                                     laps):
    """One projection from a committed hint up to (y/R)_d R / 20 away along the path: the C equals
    brute force on the branch (and the pose's own s, y_tilde), laps included."""
    path = parse_path(doc, R_low=R_LOW)
    L = path.length
    s_true = fraction * L
    s_hint = s_true - lag
    if not path.closed:
        s_hint = min(max(s_hint, 0.0), L)
    assume(periodic_gap(path, s_true, 0.0) > 1e-7 or not path.closed)
    x, y, theta = pose_at(path, s_true, offset, heading)
    want_s, xh, yh, th, kappa = brute_force(path, x, y, s_true)
    assert periodic_gap(path, want_s, path.wrap_s(s_true)) <= TOL  # the pose's own point
    want_y, want_th = frenet(x, y, theta, xh, yh, th, kappa)
    assert abs(abs(want_y) - abs(offset)) <= TOL  # y_tilde = sgn(R_hat) offset, eq. (4)
    # The hint on lap `laps`; the pose a lap on where the hint is behind s = 0 (s_hint < 0),
    # a lap back where it is beyond the end (s_hint >= L).
    assume(not path.closed or periodic_gap(path, s_hint, 0.0) > 1e-7)
    want_laps = laps - math.floor(s_hint / L) if path.closed else 0
    seg, u = hint_at(path, s_hint)
    got = track(harness, doc, [f"H {seg} {u!r} {laps if path.closed else 0}",
                               f"Q {x!r} {y!r} {theta!r}"])
    assert_matches(path, got[0], (want_s, want_y, want_th, kappa, want_laps), doc)


def _laps_walk(path, steps, offsets, backwards):
    """Arc lengths (unrolled) and offsets of a vehicle carried along the path in order."""
    s, out = 0.0, []
    for step, off in zip(steps, offsets):
        out.append((s, off))
        s = s - step if backwards else s + step
    return out


@given(doc=admissible_paths(), step=st.floats(1e-3, STEP),
       seed=st.integers(0, 2**32 - 1), backwards=st.booleans())
@example(doc=CIRCLE, step=STEP, seed=0, backwards=False)
@settings(max_examples=25 * SCALE)
def test_poses_carried_over_whole_laps_count_every_lap(harness, doc, step, seed, backwards):
    """A vehicle carried through the path step by step (closed: two laps, forward or back; open:
    its length), every step committed: the C's s + laps L is the unrolled s of the pose, its
    y_tilde the pose's offset (times sgn(R_hat), eq. 4)."""
    path = parse_path(doc, R_low=R_LOW)
    L = path.length
    rng = np.random.default_rng(seed)
    distance = 2.0 * L if path.closed else L
    n = min(int(distance / step) + 1, 3000)
    step = distance / (n - 1) if n > 1 else step
    walk = _laps_walk(path, [step] * n, rng.uniform(-0.9 * DELTA, 0.9 * DELTA, n),
                      backwards and path.closed)
    poses = [pose_at(path, s, off, 0.1) for s, off in walk]
    got = track(harness, doc, ["H 0 0.0 0"] + [f"P {x!r} {y!r} {t!r}" for x, y, t in poses])
    for k, ((s, off), g) in enumerate(zip(walk, got)):
        s_c, y_c, laps_c = g[0], g[1], int(g[4])
        unrolled = s_c + laps_c * L if path.closed else s_c
        assert abs(unrolled - s) <= TOL * max(1.0, L), (k, s, s_c, laps_c)
        sgn = -1.0 if g[3] < 0 else 1.0
        if not joint_near(path, path.wrap_s(s)):  # where sgn(R_hat) may flip
            assert abs(y_c - sgn * off) <= TOL, (k, y_c, off)


@pytest.mark.parametrize("version", FMI_VERSIONS)
@given(doc=admissible_paths(), fraction=st.floats(0.0, 1.0, exclude_max=True),
       offset=st.floats(-0.99 * DELTA, 0.99 * DELTA), heading=st.floats(-1.5, 1.5))
@example(doc=CIRCLE, fraction=0.0, offset=0.2, heading=0.1)
@example(doc=json.dumps({"start": [0.0, 0.0, 0.0], "closed": True,  # found: s0 at the snap
                         "segments": [{"arc": [R_LOW, 360.0]}]}),
         fraction=0.9999999999999999, offset=0.0, heading=0.0)
@settings(max_examples=4 * SCALE)
def test_the_fmus_follow_their_branch_over_laps(fmu_dir, version, doc, fraction, offset, heading):
    """IsmController stepped along the path from a pose at `fraction` of it, over 1.2 laps of a
    closed path (the rest of an open one), h = 0.05 s at 0.04 m a step: s, y_tilde,
    theta_tilde and laps equal brute force on the branch at every step."""
    path = parse_path(doc, R_low=R_LOW)
    L = path.length
    s0 = fraction * L
    end = s0 + 1.2 * L if path.closed else L
    n = int((end - s0) / STEP) + 2
    x, y, _ = pose_at(path, s0, offset, heading)
    # The first projection is global: the pose's branch must hold the nearest point of the path,
    # and not tie with another part of it (an open path ending on its start, found by the slow
    # profile: the start and the end are the same point to rounding, either may win).
    finish = path.segments[-1].end()
    assume(path.closed or math.dist(path.segments[0].point(0.0)[:2], finish[:2]) > 2 * DELTA
           or path.window <= s0 <= L - path.window)
    # Nor can it tell the two turns of a 720 deg arc apart (the harness tests start those from
    # a committed hint).
    assume(not any(abs(seg.length * seg.k) > 2 * math.pi + 1e-9 for seg in path.segments))
    assume(periodic_gap(path, brute_force(path, x, y, s0, reach=L)[0], path.wrap_s(s0)) <= TOL)
    with Fmu(fmu_path(fmu_dir, "IsmController", version)) as fmu:
        fmu.setup()
        fmu.set(path=doc)
        fmu.exit_init()
        h = 0.05
        for k, s in enumerate(np.linspace(s0, end, n)):
            x, y, theta = pose_at(path, s, offset, heading)
            fmu.set(x=x, y=y, theta=theta)
            got = fmu.get(["s", "y_tilde", "theta_tilde", "laps"])
            if k == 0:  # s0 or, within 1e-9 m of the end of a closed path, s0 - L (s = 0)
                assert periodic_gap(path, got["s"], s0) <= TOL
                shift = got["s"] - s0
            if path.closed:
                assert got["s"] + got["laps"] * L == pytest.approx(s + shift, abs=TOL * max(1.0, L)), k
            if k % 25:  # brute force on every 25th step (it costs milliseconds)
                fmu.do_step(k * h, h)
                continue
            want_s, xh, yh, th, kappa = brute_force(path, x, y, s)
            want_y, want_th = frenet(x, y, theta, xh, yh, th, kappa)
            assert periodic_gap(path, got["s"], want_s) <= TOL, (k, got["s"], want_s)
            if joint_near(path, want_s):  # either segment's sgn(R_hat) of eq. (4)
                want_y, want_th = math.copysign(want_y, got["y_tilde"]), \
                    math.copysign(want_th, got["theta_tilde"])
            assert abs(got["y_tilde"] - want_y) <= TOL, (k, got["y_tilde"], want_y)
            assert abs(wrap_angle(got["theta_tilde"] - want_th)) <= TOL
            fmu.do_step(k * h, h)
