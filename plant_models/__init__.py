"""Reference plant models: the uncertain Dubins vehicle of eq. (1) with
actuator limits, its actuator dynamics (delay and lag on the turn rate), and the seeded
bounded disturbance profiles d1(t), d2(t)."""

from .disturbances import KINDS, Disturbance, SplitMix64, make_disturbance
from .dubins import rhs, saturate, step_reference

__all__ = ["KINDS", "Disturbance", "SplitMix64", "make_disturbance", "rhs", "saturate",
           "step_reference"]
