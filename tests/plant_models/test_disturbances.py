"""Seeded bounded disturbance profiles d1(t), d2(t) (eq. 1 bounds)."""

import math

import numpy as np
import pytest

from plant_models.disturbances import (KINDS, TELEGRAPH_SWITCHES, SplitMix64, _mix64,
                                       make_disturbance)

TS = np.linspace(0.0, 60.0, 3001)


def test_splitmix64_known_outputs():
    g = SplitMix64(0)
    assert g.next() == 0xE220A8397B1DCDAF
    assert g.state == 0x9E3779B97F4A7C15
    # Standard splitmix64 reference sequence for state 0.
    assert g.next() == 0x6E789E6AA1B965F4
    assert g.next() == 0x06C45D188009454F
    u = SplitMix64(0).uniform()
    assert u == (0xE220A8397B1DCDAF >> 11) * 2.0 ** -53
    assert 0.0 <= u < 1.0


def test_splitmix64_wraps_mod_2_64():
    g = SplitMix64((1 << 64) - 1)
    z = g.next()
    assert 0 <= z < (1 << 64)
    assert g.state == (0x9E3779B97F4A7C15 - 1)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("d1_bar,d2_bar", [(0.1, 0.1), (0.3, -0.2), (0.0, 0.9)])
def test_bounds(kind, d1_bar, d2_bar):
    d = make_disturbance(kind, d1_bar, d2_bar, d1_freq=0.9, d2_freq=1.3, seed=7)
    if kind == "input":
        d.set_input(3.0, -3.0)  # beyond either bound: the profile limits it
    vals = np.array([d.value(t) for t in TS])
    assert np.all(np.abs(vals[:, 0]) <= abs(d1_bar))
    assert np.all(np.abs(vals[:, 1]) <= abs(d2_bar))
    if kind != "none" and d1_bar != 0:
        # The profiles actually use their range (not stuck at zero).
        assert np.abs(vals[:, 0]).max() > 0.5 * abs(d1_bar)


def test_shapes_of_each_kind():
    t = 0.3
    assert make_disturbance("none", 0.1, 0.2).value(t) == (0.0, 0.0)
    # constant keeps the sign: worst case d1 = +d1_bar, d2 = -d2_bar
    assert make_disturbance("constant", 0.1, -0.2).value(t) == (0.1, -0.2)
    d = make_disturbance("sine", 0.1, -0.2, d1_freq=0.5, d2_freq=0.7)
    assert d.value(t) == pytest.approx((0.1 * math.sin(2 * math.pi * 0.5 * t),
                                        0.2 * math.sin(2 * math.pi * 0.7 * t)), abs=1e-15)
    tel = np.array([make_disturbance("telegraph", 0.1, 0.2, seed=3).value(s) for s in TS])
    assert set(np.round(np.abs(tel[:, 0]), 15)) == {0.1}
    assert set(np.round(np.abs(tel[:, 1]), 15)) == {0.2}


def test_random_profile_follows_draw_order():
    seed, f1, f2 = 5, 0.5, 0.7
    d = make_disturbance("random", 0.1, 0.2, d1_freq=f1, d2_freq=f2, seed=seed)
    for ch, (amp, f) in enumerate([(0.1, f1), (0.2, f2)]):
        g = SplitMix64(seed * 2 + ch)
        terms = []
        for _ in range(8):
            a = 0.5 + g.uniform()
            fk = f * (0.25 + 1.5 * g.uniform())
            ph = 2 * math.pi * g.uniform()
            terms.append((a, fk, ph))
        for t in (0.0, 1.7, 13.25):
            ref = amp * sum(a * math.sin(2 * math.pi * fk * t + ph) for a, fk, ph in terms) \
                / sum(a for a, _, _ in terms)
            assert d.value(t)[ch] == pytest.approx(ref, abs=1e-15)


def test_telegraph_follows_draw_order():
    """Window k of channel c draws from splitmix64 seeded with mix64(mix64(2 seed + c) + k): the
    start sign, then M = 8 switch instants k W + u W, W = (M + 1/2)/f (fmu_src/lib/disturbances.c)."""
    seed, f1 = 11, 0.5
    W = (TELEGRAPH_SWITCHES + 0.5) / f1
    d = make_disturbance("telegraph", 0.1, 0.1, d1_freq=f1, seed=seed)
    key = _mix64(seed * 2 + 0)
    for k in (0, 1, 7, -3, 10**9):
        g = SplitMix64(_mix64((key + k) & ((1 << 64) - 1)))
        s0 = 1.0 if g.uniform() < 0.5 else -1.0
        T = sorted(k * W + g.uniform() * W for _ in range(TELEGRAPH_SWITCHES))
        if T[0] > k * W:
            assert d.value(k * W)[0] == 0.1 * s0
        for j, Tj in enumerate(T):
            assert d.value(Tj)[0] == 0.1 * s0 * (-1.0) ** (j + 1)  # right-continuous flips
        inside = [x for x in d.discontinuities(k * W, (k + 1) * W) if x < (k + 1) * W]
        assert set(T) <= set(inside)


def test_telegraph_mean_rate_and_balance():
    """The mean switching rate is f and the two signs are equally likely (long-run averages over
    4000 expected switches per channel; the bounds are 5 standard deviations wide)."""
    d = make_disturbance("telegraph", 0.1, 0.2, d1_freq=2.0, d2_freq=0.5, seed=3)
    T = 2000.0
    ch0 = d._channels[0]
    n = len(ch0.discontinuities(0.0, T))
    assert abs(n - 2.0 * T) < 5 * math.sqrt(2.0 * T)
    ts = np.linspace(0.0, T, 400001)
    mean = np.mean([ch0.sign(t) for t in ts])
    assert abs(mean) < 0.05


def test_telegraph_cost_is_independent_of_time_and_rate(monkeypatch):
    """The state at any t is computed from its own window, TELEGRAPH_SWITCHES
    + 1 draws, not by walking every switch since t = 0 (which hung at t = 1e8 or f = 1e300)."""
    calls = []
    real_next = SplitMix64.next

    def counting_next(self):
        calls.append(1)
        return real_next(self)

    monkeypatch.setattr(SplitMix64, "next", counting_next)
    for f, t in ((0.5, 1e9), (1e3, 1e9), (1e3, 1e9 - 1e-3), (1e-9, 12.0)):
        d = make_disturbance("telegraph", 0.1, 0.1, d1_freq=f, d2_freq=f, seed=5)
        calls.clear()
        d.value(t)
        assert len(calls) <= 2 * (TELEGRAPH_SWITCHES + 1)


def test_telegraph_right_continuous_at_switches():
    d = make_disturbance("telegraph", 0.1, 0.2, d1_freq=0.8, d2_freq=1.1, seed=2)
    sw = d.discontinuities(0.0, 30.0)
    assert len(sw) > 10
    assert sw == sorted(sw) and all(0.0 < x < 30.0 for x in sw)
    for Tj in sw:
        before = d.value(Tj - 1e-9)
        at = d.value(Tj)
        after = d.value(Tj + 1e-9)
        assert at == after                 # right-continuous
        assert at != before                # exactly one channel flipped
        flipped = [a != b for a, b in zip(at, before)]
        assert sum(flipped) == 1
        i = flipped.index(True)
        assert at[i] == -before[i]
    # Open interval: an endpoint that is a switch instant is excluded.
    assert sw[3] not in d.discontinuities(sw[3], 30.0)
    assert sw[3] not in d.discontinuities(0.0, sw[3])
    assert d.discontinuities(sw[3] - 1e-12, sw[3] + 1e-12) == [sw[3]]


def test_telegraph_lookahead_does_not_change_stream():
    a = make_disturbance("telegraph", 0.1, 0.1, seed=4)
    b = make_disturbance("telegraph", 0.1, 0.1, seed=4)
    far = b.value(500.0)
    near = [a.value(t) for t in TS]
    assert near == [b.value(t) for t in TS]
    assert a.value(500.0) == far


@pytest.mark.parametrize("kind", ["random", "telegraph"])
def test_reproducible_and_seed_dependent(kind):
    a = [make_disturbance(kind, 0.1, 0.1, seed=1).value(t) for t in TS]
    b = [make_disturbance(kind, 0.1, 0.1, seed=1).value(t) for t in TS]
    c = [make_disturbance(kind, 0.1, 0.1, seed=2).value(t) for t in TS]
    assert a == b
    assert a != c
    # the two channels are independent streams, not copies
    assert [x[0] / 0.1 for x in a] != [x[1] / 0.1 for x in a]


def test_antiphase_profiles_run_d2_against_d1_at_d1_freq():
    """d2 = -(|d2_bar|/|d1_bar|) d1 at every t, whatever d2_freq: the turn rate falls while the
    speed rises, the pumping of the boundary layer docs/boundary-layer-bound.md describes."""
    for kind in ("antiphase_sine", "antiphase_square"):
        d = make_disturbance(kind, 0.1, -0.2, d1_freq=0.9115, d2_freq=5.0)
        for t in TS:
            d1, d2 = d.value(t)
            assert d2 == -2.0 * d1 or (d1 == 0.0 and d2 == 0.0) or d2 == pytest.approx(-2.0 * d1, rel=1e-15)
    sine = make_disturbance("antiphase_sine", 0.1, 0.1, d1_freq=0.5)
    assert sine.value(0.5) == (0.1 * math.sin(2 * math.pi * 0.5 * 0.5), -0.1 * math.sin(2 * math.pi * 0.5 * 0.5))


def test_antiphase_square_switches_every_half_period():
    f = 0.8
    d = make_disturbance("antiphase_square", 0.1, 0.1, d1_freq=f)
    sw = d.discontinuities(0.0, 10.0)
    assert sw == [k * 0.5 / f for k in range(1, 16)]
    assert d.value(0.0) == (0.1, -0.1)
    for k, x in enumerate(sw, start=1):
        assert d.value(x) == ((-0.1, 0.1) if k % 2 else (0.1, -0.1))  # right-continuous
        assert d.value(x - 1e-9) == ((0.1, -0.1) if k % 2 else (-0.1, 0.1))
    assert d.piecewise_constant


def test_input_profile_limits_to_the_bounds_and_says_so():
    d = make_disturbance("input", 0.1, -0.2)
    assert d.value(3.0) == (0.0, 0.0)
    assert d.set_input(0.05, -0.15) is False
    assert d.value(3.0) == (0.05, -0.15)
    assert d.set_input(0.5, 0.1) is True
    assert d.value(3.0) == (0.1, 0.1)
    assert d.set_input(-0.05, -7.0) is True
    assert d.value(3.0) == (-0.05, -0.2)
    with pytest.raises(ValueError, match="input"):
        make_disturbance("sine", 0.1, 0.1).set_input(0.0, 0.0)


def test_discontinuities_empty_for_continuous_kinds():
    for kind in ("none", "constant", "sine", "random", "antiphase_sine", "input"):
        assert make_disturbance(kind, 0.1, 0.1).discontinuities(0.0, 100.0) == []


def test_bad_input_messages():
    with pytest.raises(ValueError) as exc:
        make_disturbance("gust", 0.1, 0.1)
    for k in KINDS:
        assert k in str(exc.value)
    with pytest.raises(ValueError, match="seed"):
        make_disturbance("random", 0.1, 0.1, seed=-1)
    with pytest.raises(ValueError, match="seed"):
        make_disturbance("random", 0.1, 0.1, seed=1.5)
    with pytest.raises(ValueError, match="d1_bar"):
        make_disturbance("sine", 1.0, 0.1)
    with pytest.raises(ValueError, match="d2_bar"):
        make_disturbance("sine", 0.1, -1.2)
    with pytest.raises(ValueError, match="d1_freq"):
        make_disturbance("sine", 0.1, 0.1, d1_freq=-1.0)
    assert make_disturbance("random", 0.1, 0.1, seed=np.int64(3)).seed == 3
