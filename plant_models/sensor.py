"""Reference of the pose sensor of the plants, fmu_src/lib/sensor.c: a sensor delay of the pose
sampled at the communication points and seeded Gaussian noise on each reading, bit for bit
(the same counter-based splitmix64 stream and Box-Muller transform, on the same libm)."""

from __future__ import annotations

import math

from plant_models.actuator import DelayLine, switch_tolerance

__all__ = ["sensor_normal", "PoseSensor"]

_MASK = (1 << 64) - 1


def _mix64(z: int) -> int:
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
    return z ^ (z >> 31)


def sensor_normal(seed: int, channel: int, k: int) -> float:
    """The standard normal deviate number k of channel c (0: x, 1: y, 2: theta) of the stream
    ``seed``."""
    key = _mix64((seed * 0x9E3779B97F4A7C15 + channel) & _MASK)
    a = _mix64(key ^ _mix64((2 * k) & _MASK))
    b = _mix64(key ^ _mix64((2 * k + 1) & _MASK))
    u1 = ((a >> 11) + 1.0) * 2.0**-53
    u2 = (b >> 11) * 2.0**-53
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(6.283185307179586 * u2)


class PoseSensor:
    """The reading of the pose at each communication point: the pose sampled ``delay`` before
    (the start pose until then), plus noise of standard deviations ``sigma`` (x, y, theta)."""

    def __init__(self, delay: float, sigma: tuple[float, float, float], seed: int,
                 initial: tuple[float, float, float]):
        self.delay, self.sigma, self.seed = float(delay), tuple(sigma), int(seed)
        self.lines = [DelayLine(self.delay, v) for v in initial]
        self.readings = 0

    def read(self, t: float, pose) -> list[float]:
        """The reading at the communication point t, where the pose is ``pose``."""
        out = []
        for i, (line, p) in enumerate(zip(self.lines, pose)):
            if self.delay > 0.0:
                s = t + switch_tolerance(t, self.delay)
                value = p if t + self.delay <= s else line.value(s)
            else:
                value = p
            if self.sigma[i] > 0.0:
                value += self.sigma[i] * sensor_normal(self.seed, i, self.readings)
            out.append(value)
        return out

    def step(self, t: float, pose) -> None:
        """Samples the pose at the start t of a step; the next reading draws the next noise."""
        if self.delay > 0.0:
            for line, p in zip(self.lines, pose):
                if line.entries and line.entries[-1][0] == t:
                    line.entries[-1] = (t, float(p))
                else:
                    line.entries.append((t, float(p)))
        self.readings += 1
