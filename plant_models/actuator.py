"""Reference of the vehicle's actuator dynamics, fmu_src/lib/actuator.c: the transport delay of a
command held over each communication step (``delay_omega``) and the first-order lag on the turn
rate (``tau_omega``), in front of the limit of eq. (2) (docs/design.md, "Plant: actuator
dynamics"); :func:`plant_models.dubins.step_reference_actuated` integrates the plant with them;
and the command's quantisation and discrete slew-rate limit in front of them."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["lag_response", "switch_tolerance", "DelayLine", "command_quantise", "command_slew"]


def lag_response(w: float, u: float, tau: float, dt: float) -> float:
    """The lag w' = (u - w)/tau solved exactly over dt for a constant command u."""
    return u + (w - u) * math.exp(-dt / tau)


def switch_tolerance(t: float, delay: float) -> float:
    """Delayed switch instants closer than this to a communication point t are taken as at it
    (the master's t_k + delay and the t_j that should equal it may differ by rounding)."""
    return 16.0 * np.finfo(float).eps * (abs(t) + delay)


class DelayLine:
    """The transport delay of a command held over each communication step: the command u_k
    held from t_k on is in force on [t_k + delay, t_{k+1} + delay); before the first comes
    into force the delayed command is ``initial`` (docs/design.md, "Plant: actuator dynamics").
    The reference of the DubinsPlant's ``delay_omega``, without the C's bounded buffer."""

    def __init__(self, delay: float, initial: float = 0.0):
        if not (math.isfinite(delay) and delay >= 0.0):
            raise ValueError(f"delay = {delay!r} must be finite and >= 0")
        self.delay, self.initial = float(delay), float(initial)
        self.entries: list[tuple[float, float]] = []

    def value(self, s: float) -> float:
        """The delayed command at time s (right-continuous)."""
        out = self.initial
        for t_k, u_k in self.entries:
            if t_k + self.delay > s:
                break
            out = u_k
        return out

    def pieces(self, t: float, h: float, u: float) -> list[tuple[float, float, float]]:
        """Pushes the command u held over [t, t+h) and returns the delayed command on that
        step as pieces (a, b, u): split at the switch instants inside the step, a switch within
        :func:`switch_tolerance` of either end taken as at it, each piece's value read at its
        midpoint."""
        if self.entries and self.entries[-1][0] == t:
            self.entries[-1] = (t, float(u))
        else:
            self.entries.append((t, float(u)))
        if self.delay == 0.0:
            return [(t, t + h, float(u))]
        tol = switch_tolerance(t, self.delay)
        cuts = [t_k + self.delay for t_k, _ in self.entries
                if t + tol < t_k + self.delay < t + h - tol]
        edges = [t] + cuts + [t + h]
        return [(a, b, self.value(0.5 * (a + b))) for a, b in zip(edges[:-1], edges[1:])]


def command_quantise(u: float, q: float) -> float:
    """The command rounded to the nearest multiple of the resolution q, halves away from zero
    (C's round); u itself when q = 0."""
    if q <= 0.0:
        return u
    r = u / q
    whole = math.floor(abs(r))
    if abs(r) - whole >= 0.5:  # exact: the fraction of a double is a double
        whole += 1.0
    return q * math.copysign(whole, r)


def command_slew(prev: float, u: float, rate: float, h: float) -> float:
    """The command held over a step of length h, moved from prev towards u by at most
    rate * h; u itself when rate = 0."""
    if not rate > 0.0:
        return u
    step = rate * h
    return prev + min(max(u - prev, -step), step)
