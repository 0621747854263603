"""Shortest Dubins paths of turning radius r between two poses (Dubins 1957).

This plans *reference paths* (the poses form of the path document); the uncertain Dubins
vehicle that tracks them is :mod:`plant_models.dubins`.  The six candidate words and their
closed-form piece lengths (Shkel and Lumelsky 2001) are written out in docs/design.md,
"Paths: Dubins", in the operation order the C planner (fmu_src/lib/dubins.c) uses too, so the
two give the same segments to rounding.  Written by hand because the reference must follow that
operation order and tie rule exactly, which no maintained Python package guarantees.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Optional, Sequence, Tuple

__all__ = ["WORDS", "DubinsWord", "mod2pi", "dubins_words", "plan_dubins", "dubins_segments"]

TWO_PI = 2.0 * math.pi
WORDS = ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL")


def mod2pi(a: float) -> float:
    """a - 2 pi floor(a / (2 pi)) in [0, 2 pi); a result >= 2 pi - 1e-10 is 0, so that a word
    that should have a zero-length piece does not make a full loop."""
    m = a - TWO_PI * math.floor(a / TWO_PI)
    return 0.0 if m >= TWO_PI - 1e-10 else m


class DubinsWord(NamedTuple):
    """One of the six words: ``pieces`` = normalised (t, p, q) or None when infeasible;
    ``length`` = r (t + p + q) (inf when infeasible)."""

    word: str
    feasible: bool
    pieces: Optional[Tuple[float, float, float]]
    length: float


def _normalised(start: Sequence[float], goal: Sequence[float], r: float):
    dx = goal[0] - start[0]
    dy = goal[1] - start[1]
    d = math.hypot(dx, dy) / r
    phi = math.atan2(dy, dx)
    alpha = mod2pi(start[2] - phi)
    beta = mod2pi(goal[2] - phi)
    return d, alpha, beta


def _pieces(word: str, d: float, alpha: float, beta: float):
    sa, sb = math.sin(alpha), math.sin(beta)
    ca, cb = math.cos(alpha), math.cos(beta)
    c_ab = math.cos(alpha - beta)
    if word == "LSL":
        p_sq = 2.0 + d * d - 2.0 * c_ab + 2.0 * d * (sa - sb)
        if p_sq < 0.0:
            return None
        tmp = math.atan2(cb - ca, d + sa - sb)
        return (mod2pi(tmp - alpha), math.sqrt(p_sq), mod2pi(beta - tmp))
    if word == "RSR":
        p_sq = 2.0 + d * d - 2.0 * c_ab + 2.0 * d * (sb - sa)
        if p_sq < 0.0:
            return None
        tmp = math.atan2(ca - cb, d - sa + sb)
        return (mod2pi(alpha - tmp), math.sqrt(p_sq), mod2pi(tmp - beta))
    if word == "LSR":
        p_sq = -2.0 + d * d + 2.0 * c_ab + 2.0 * d * (sa + sb)
        if p_sq < 0.0:
            return None
        p = math.sqrt(p_sq)
        tmp = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        return (mod2pi(tmp - alpha), p, mod2pi(tmp - beta))
    if word == "RSL":
        p_sq = -2.0 + d * d + 2.0 * c_ab - 2.0 * d * (sa + sb)
        if p_sq < 0.0:
            return None
        p = math.sqrt(p_sq)
        tmp = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        return (mod2pi(alpha - tmp), p, mod2pi(beta - tmp))
    if word == "RLR":
        c = (6.0 - d * d + 2.0 * c_ab + 2.0 * d * (sa - sb)) / 8.0
        if abs(c) > 1.0:
            return None
        tmp = math.atan2(ca - cb, d - sa + sb)
        p = mod2pi(TWO_PI - math.acos(c))
        t = mod2pi(alpha - tmp + p / 2.0)
        return (t, p, mod2pi(alpha - beta - t + p))
    if word == "LRL":
        c = (6.0 - d * d + 2.0 * c_ab + 2.0 * d * (sb - sa)) / 8.0
        if abs(c) > 1.0:
            return None
        tmp = math.atan2(ca - cb, d + sa - sb)
        p = mod2pi(TWO_PI - math.acos(c))
        t = mod2pi(-alpha - tmp + p / 2.0)
        return (t, p, mod2pi(beta - alpha - t + p))
    raise ValueError(f"unknown Dubins word {word!r}; words: {', '.join(WORDS)}")


def dubins_words(start: Sequence[float], goal: Sequence[float], r: float) -> list:
    """All six words from ``start`` = (x, y, theta) to ``goal`` with turning radius r, in the
    order LSL, RSR, LSR, RSL, RLR, LRL, each a :class:`DubinsWord`."""
    if not r > 0.0:
        raise ValueError(f"turning radius must be > 0, got {r!r}")
    d, alpha, beta = _normalised(start, goal, r)
    out = []
    for w in WORDS:
        pc = _pieces(w, d, alpha, beta)
        if pc is None:
            out.append(DubinsWord(w, False, None, math.inf))
        else:
            out.append(DubinsWord(w, True, pc, r * (pc[0] + pc[1] + pc[2])))
    return out


def plan_dubins(start: Sequence[float], goal: Sequence[float], r: float) -> DubinsWord:
    """The shortest word (the strictly smallest t + p + q; a tie goes to the earlier word)."""
    best = None
    best_total = math.inf
    for w in dubins_words(start, goal, r):
        if w.feasible:
            total = w.pieces[0] + w.pieces[1] + w.pieces[2]
            if total < best_total:
                best, best_total = w, total
    if best is None:  # not reachable: LSL or RSR is always feasible for finite input
        raise ValueError(f"no Dubins path from {tuple(start)} to {tuple(goal)}")
    return best


def dubins_segments(word: DubinsWord, r: float) -> list:
    """The word's pieces as (kappa, length) pairs: L -> +1/r, R -> -1/r, S -> 0, each of length
    r * piece; pieces of length <= 0 are left out."""
    out = []
    for letter, piece in zip(word.word, word.pieces):
        length = r * piece
        if length <= 0.0:
            continue
        kappa = 1.0 / r if letter == "L" else (-1.0 / r if letter == "R" else 0.0)
        out.append((kappa, length))
    return out
