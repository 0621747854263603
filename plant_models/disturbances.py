"""Bounded, seeded disturbance profiles d1(t), d2(t) for the plant of eq. (1).

The paper does not publish its disturbance signals, so several are offered; all
satisfy |d_i(t)| <= |d_i_bar| (the bound of eq. 1) and are reproducible from an
integer seed.  The DubinsPlant FMU generates the same signals in C (fmu_src/lib/disturbances.c), so the
random-number generator (splitmix64), the per-channel stream seeding
(state = 2 seed + i) and the order of draws follow docs/design.md, "Disturbances" exactly.

Channel 0 is d1 (speed disturbance), channel 1 is d2 (turn-rate disturbance).
Time t is absolute simulation time; every profile is defined for any t, and the
cost of one value is bounded independently of t and of the parameters.
"""

from __future__ import annotations

import bisect
import math
import operator

TWO_PI = 2.0 * math.pi
MASK64 = (1 << 64) - 1

KINDS = ("none", "constant", "sine", "random", "telegraph", "antiphase_sine", "antiphase_square",
         "input")

# The adversarial profiles of the boundary-layer bound (docs/boundary-layer-bound.md): d2 has
# the shape of -d1, both at d1's frequency, so that the speed rises while the turn rate falls.
ANTIPHASE_KINDS = ("antiphase_sine", "antiphase_square")

# The profiles that are constant between their discontinuities.
PIECEWISE_KINDS = ("none", "constant", "telegraph", "antiphase_square", "input")

# Number of sinusoidal terms of the smooth random profile.
RANDOM_TERMS = 8
# Grid points between the anchors of the co-simulation plant's incremental random profile
# (DISTURBANCE_ANCHOR_EVERY in disturbances.h).
GRID_ANCHOR_EVERY = 64

# Switch instants per window of the telegraph profile (M; TELEGRAPH_SWITCHES in disturbances.h).
TELEGRAPH_SWITCHES = 8


def _mix64(z: int) -> int:
    """The splitmix64 finaliser (a bijective 64-bit mix): the output of SplitMix64 and the key of
    a telegraph window."""
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK64
    return z ^ (z >> 31)


class SplitMix64:
    """splitmix64 (Steele, Lea & Flood 2014) in uint64 arithmetic."""

    GOLDEN = 0x9E3779B97F4A7C15

    def __init__(self, state: int = 0):
        self.state = int(state) & MASK64

    def next(self) -> int:
        self.state = (self.state + self.GOLDEN) & MASK64
        return _mix64(self.state)

    def uniform(self) -> float:
        """Uniform double in [0, 1) from the top 53 bits (exact in binary64)."""
        return (self.next() >> 11) * 2.0 ** -53


def _settled_index(t: float, w: float) -> int:
    """Index k of the interval [k w, (k+1) w) holding t, settled against the bounds as computed
    (floor(t / w) may be off by one at a bound after rounding), as ``settled_index`` in
    fmu_src/lib/disturbances.c: the telegraph's windows and the square wave's half periods."""
    k = int(math.floor(t / w))
    if t < float(k) * w:
        k -= 1
    elif t >= float(k + 1) * w:
        k += 1
    return k


def _stream(seed: int, channel: int) -> SplitMix64:
    return SplitMix64((seed * 2 + channel) & MASK64)


class _Channel:
    """One disturbance signal; subclasses define value(t)."""

    switches: tuple[float, ...] = ()

    def value(self, t: float) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

    def discontinuities(self, t0: float, t1: float) -> list[float]:
        return []


class _Constant(_Channel):
    def __init__(self, d: float):
        self.d = float(d)

    def value(self, t: float) -> float:
        return self.d


class _Sine(_Channel):
    def __init__(self, amp: float, f: float):
        self.amp = amp
        self.f = f

    def value(self, t: float) -> float:
        return self.amp * math.sin(TWO_PI * self.f * t)


class _Square(_Channel):
    """Square wave amp * (+1 on [k T, (k + 1/2) T), -1 on [(k + 1/2) T, (k+1) T)), T = 1/f,
    right-continuous; half period k as the telegraph's windows (``_settled_index``)."""

    def __init__(self, amp: float, f: float):
        self.amp = amp
        self.half = 0.5 / f

    def index(self, t: float) -> int:
        return _settled_index(t, self.half)

    def value(self, t: float) -> float:
        return self.amp * (-1.0 if self.index(t) & 1 else 1.0)

    def discontinuities(self, t0: float, t1: float) -> list[float]:
        if not t1 > t0:
            return []
        out = []
        for k in range(self.index(t0) + 1, self.index(t1) + 1):
            x = float(k) * self.half
            if t0 < x < t1:
                out.append(x)
        return out


def clamp_input(d_in: float, bound: float) -> float:
    """The ``input`` profile's value: the importer's d_in limited to |d| <= |d_bar| (eq. 1),
    as ``disturbance_clamp_input`` in C."""
    b = abs(bound)
    return b if d_in > b else (-b if d_in < -b else d_in)


class _Input(_Channel):
    """The importer's value (:meth:`Disturbance.set_input`), limited to the bound."""

    def __init__(self, bound: float):
        self.bound = bound
        self.d_in = 0.0

    def value(self, t: float) -> float:
        return clamp_input(self.d_in, self.bound)


class _Random(_Channel):
    """Smooth random profile: normalised sum of RANDOM_TERMS sinusoids with random
    amplitude in [0.5, 1.5), frequency in f [0.25, 1.75) and phase, so its value
    never exceeds the bound however the phases line up."""

    def __init__(self, amp: float, f: float, rng: SplitMix64):
        self.amp = amp
        self.terms = []
        for _ in range(RANDOM_TERMS):
            # Draw order a, fk, ph per term is part of the C/Python contract.
            a = 0.5 + rng.uniform()
            fk = f * (0.25 + 1.5 * rng.uniform())
            ph = TWO_PI * rng.uniform()
            self.terms.append((a, fk, ph))
        self.a_sum = 0.0
        for a, _, _ in self.terms:
            self.a_sum = self.a_sum + a

    def value(self, t: float) -> float:
        num = 0.0
        for a, fk, ph in self.terms:
            num = num + a * math.sin(TWO_PI * fk * t + ph)
        return self.amp * num / self.a_sum


class _Telegraph(_Channel):
    """Random telegraph (bang-bang) signal +-amp with mean switching rate f, right-continuous at
    the switch instants, whose state at any t costs TELEGRAPH_SWITCHES + 1 draws however large
    t or f (a counter-based stream, as fmu_src/lib/disturbances.c):

    time is cut into windows [k W, (k+1) W) with W = (M + 1/2)/f, M = TELEGRAPH_SWITCHES.
    Window k seeds splitmix64 with state mix64(mix64(2 seed + channel) + k); its first draw gives
    the start sign (+1 if < 1/2), the next M draws u give switch instants k W + u W, where the
    sign flips.  A fresh start sign makes the sign jump at a window boundary with probability
    1/2, so the mean rate is (M + 1/2)/W = f; inside a window the instants are those of a
    Poisson process conditioned on M points.  An instant that rounds onto the window end counts
    as the next window's start.
    """

    def __init__(self, amp: float, f: float, rng: SplitMix64):
        self.amp = amp
        self.f = f
        self.W = (TELEGRAPH_SWITCHES + 0.5) / f
        self.key = _mix64(rng.state)
        self._k = None  # the last window evaluated, as in the C (a cache, not state)

    def window_of(self, t: float) -> int:
        """Index k of the window [k W, (k+1) W) holding t."""
        return _settled_index(t, self.W)

    def window(self, k: int) -> tuple[float, float, float, list[float]]:
        """(start, end, start sign, sorted switch instants < end) of window k."""
        if self._k != k:
            g = SplitMix64(_mix64((self.key + k) & MASK64))
            start, end = float(k) * self.W, float(k + 1) * self.W
            sign = 1.0 if g.uniform() < 0.5 else -1.0
            # Python's sort and the C insertion sort order equal values alike (they are equal).
            sw = sorted(start + g.uniform() * self.W for _ in range(TELEGRAPH_SWITCHES))
            self._k, self._w = k, (start, end, sign, [x for x in sw if x < end])
        return self._w

    def sign(self, t: float) -> float:
        _, _, sign, sw = self.window(self.window_of(t))
        n = bisect.bisect_right(sw, t)  # switches at or before t
        return sign * (-1.0 if n % 2 else 1.0)

    def value(self, t: float) -> float:
        return self.amp * self.sign(t)

    def discontinuities(self, t0: float, t1: float) -> list[float]:
        """The instants in (t0, t1) where the sign actually jumps: switch instants, and window
        boundaries where the next start sign differs from the sign at the window's end."""
        out: list[float] = []
        if not t1 > t0:
            return out
        for k in range(self.window_of(t0), self.window_of(t1) + 1):
            _, end, sign, sw = self.window(k)
            out += [x for x in sw if t0 < x < t1]
            end_sign = sign * (-1.0 if len(sw) % 2 else 1.0)
            if t0 < end < t1 and self.window(k + 1)[2] != end_sign:
                out.append(end)
        return out


class Disturbance:
    """A pair (d1(t), d2(t)); build with :func:`make_disturbance`."""

    def __init__(self, kind: str, d1_bar: float, d2_bar: float, d1_freq: float,
                 d2_freq: float, seed: int, channels: tuple[_Channel, _Channel]):
        self.kind = kind
        self.d1_bar = d1_bar
        self.d2_bar = d2_bar
        self.d1_freq = d1_freq
        self.d2_freq = d2_freq
        self.seed = seed
        self._channels = channels

    @property
    def piecewise_constant(self) -> bool:
        """True when d is constant between discontinuities (an integrator may then
        hold it over each piece)."""
        return self.kind in PIECEWISE_KINDS

    def value(self, t: float) -> tuple[float, float]:
        """(d1(t), d2(t))."""
        t = float(t)
        return (self._channels[0].value(t), self._channels[1].value(t))

    def set_input(self, d1_in: float, d2_in: float) -> bool:
        """The ``input`` profile: hold the importer's (d1_in, d2_in), as the plant's inputs of
        those names; returns whether either is limited to its bound (the plant's ``d_clamped``)."""
        if self.kind != "input":
            raise ValueError(f"set_input needs the 'input' profile, not {self.kind!r}")
        ch0, ch1 = self._channels
        ch0.d_in, ch1.d_in = float(d1_in), float(d2_in)
        return ch0.value(0.0) != ch0.d_in or ch1.value(0.0) != ch1.d_in

    def grid_bound(self, t: float, max_step: float) -> tuple[float, float]:
        """How far the co-simulation plant's (d1, d2) at t may be from :meth:`value`: for the
        random profile on the plant's grid j max_step/2 (docs/design.md, "Disturbances: the
        random profile on the RK4 grid"; ``disturbance_grid_bound`` in C, with t on the grid),
        0 for the other profiles, whose C is the direct formula."""
        if self.kind != "random":
            return (0.0, 0.0)
        u, anchors = 2.0**-53, GRID_ANCHOR_EVERY
        out = []
        for ch in self._channels:
            omega_max = max(TWO_PI * fk for _, fk, _ in ch.terms)
            phase = omega_max * 8.0 * u * (abs(t) + anchors * 0.5 * max_step) + 12.0 * math.pi * u
            out.append(abs(ch.amp) * ((6.0 * anchors + 64.0) * u + phase))
        return (out[0], out[1])

    def discontinuities(self, t0: float, t1: float) -> list[float]:
        """Sorted switch instants of either channel in the open interval (t0, t1)
        (telegraph and antiphase_square; [] for the other kinds)."""
        pts = self._channels[0].discontinuities(t0, t1) + self._channels[1].discontinuities(t0, t1)
        return sorted(set(pts))

    def __repr__(self) -> str:
        return (f"Disturbance(kind={self.kind!r}, d1_bar={self.d1_bar!r}, d2_bar={self.d2_bar!r}, "
                f"d1_freq={self.d1_freq!r}, d2_freq={self.d2_freq!r}, seed={self.seed!r})")


def make_disturbance(kind: str, d1_bar: float, d2_bar: float, d1_freq: float = 0.5,
                     d2_freq: float = 0.7, seed: int = 0) -> Disturbance:
    """Build a disturbance profile.

    kind: one of KINDS.  ``constant`` uses d1_bar, d2_bar as signed values (the
    worst constant case is d1 = +d1_bar, d2 = -d2_bar); the other kinds use
    |d_i_bar| as amplitude.  Frequencies are in Hz; ``seed`` is an integer >= 0.
    ``antiphase_sine`` is d1 = |d1_bar| sin(2 pi f1 t), d2 = -|d2_bar| sin(2 pi f1 t);
    ``antiphase_square`` the same with a square wave of frequency f1 (d2_freq unused);
    ``input`` holds the values of :meth:`Disturbance.set_input`, limited to the bounds.

    Parameters
    ----------
    kind : str
        One of :data:`KINDS`.
    d1_bar, d2_bar : float
        Bounds (signed values for ``constant``).
    d1_freq, d2_freq : float
        Frequencies [Hz].
    seed : int
        Seed, >= 0.

    Returns
    -------
    Disturbance
        The profile.
    """
    if kind not in KINDS:
        raise ValueError(f"unknown disturbance kind {kind!r}; valid kinds: {', '.join(KINDS)}")
    try:
        # operator.index accepts int and numpy integers but not floats like 1.5.
        seed = operator.index(seed)
    except TypeError:
        raise ValueError(f"seed {seed!r} must be an integer >= 0") from None
    if seed < 0:
        raise ValueError(f"seed {seed} must be >= 0")
    for name, d in (("d1_bar", d1_bar), ("d2_bar", d2_bar)):
        if not abs(d) < 1.0:
            raise ValueError(f"{name} = {d!r}: eq. (1) requires |d_i| <= d_i_bar < 1")
    for name, f in (("d1_freq", d1_freq), ("d2_freq", d2_freq)):
        if not (f >= 0.0 and math.isfinite(f)):
            raise ValueError(f"{name} = {f!r} must be a finite frequency >= 0 (Hz)")
        if kind in ("telegraph", "antiphase_square") and not f > 0.0:
            raise ValueError(f"{name} = {f!r}: the {kind} profile needs a switching rate > 0 (Hz)")

    d_bars = (float(d1_bar), float(d2_bar))
    freqs = (float(d1_freq), float(d2_freq))
    channels = []
    for i in range(2):
        amp = abs(d_bars[i])
        # C: polarity * fabs(bound), exact in either order
        polarity = 1.0 if i == 0 else -1.0
        if kind == "none":
            ch: _Channel = _Constant(0.0)
        elif kind == "constant":
            ch = _Constant(d_bars[i])
        elif kind == "sine":
            ch = _Sine(amp, freqs[i])
        elif kind == "random":
            ch = _Random(amp, freqs[i], _stream(seed, i))
        elif kind == "antiphase_sine":
            ch = _Sine(polarity * amp, freqs[0])
        elif kind == "antiphase_square":
            ch = _Square(polarity * amp, freqs[0])
        elif kind == "input":
            ch = _Input(d_bars[i])
        else:
            ch = _Telegraph(amp, freqs[i], _stream(seed, i))
        channels.append(ch)
    return Disturbance(kind, d_bars[0], d_bars[1], freqs[0], freqs[1], seed, tuple(channels))
