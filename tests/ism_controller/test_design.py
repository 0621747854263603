"""Theorems 1-2 design conditions (eq. 10, 13, 18, 19) and Remark 1."""

import math

import numpy as np
import pytest

from ism_controller import design as D
from ism_controller.design import (
    DesignParameters,
    R_low,
    check_design,
    disturbances_admissible,
    format_design,
    largest_invariant_set,
    p_min,
    q_range,
)
from ism_controller.invariant_set import in_S


def conditions(report):
    return [v.condition for v in report.violations]


def test_paper_numbers():
    # Sec. 4: d1_bar = d2_bar = 0.1 gives p_min = 0.1818, q in [0.1818, 0.8182].
    assert p_min(0.1, 0.1) == pytest.approx(0.1818, abs=5e-5)
    assert p_min(0.1, 0.1) == pytest.approx(1 - 0.9 / 1.1, rel=1e-15)
    lo, hi = q_range(0.1, 0.1)
    assert lo == pytest.approx(0.1818, abs=5e-5)
    assert hi == pytest.approx(0.8182, abs=5e-5)
    assert R_low(0.8, 0.182) == pytest.approx(1.156, abs=5e-4)
    assert R_low(0.8, 0.182) == pytest.approx(2 * 0.8 / 0.818 - 0.8, rel=1e-14)


def test_paper_design_is_valid_on_paper_path():
    rep = check_design(DesignParameters(), path_min_radius=2.0)
    assert rep.ok and rep.violations == []
    assert rep.admissible
    assert rep.p_min == pytest.approx(0.181818, abs=1e-6)
    assert rep.R_low == pytest.approx(1.15599, abs=1e-5)
    rep.raise_if_invalid()  # must not raise


def test_no_disturbance_reduces_to_balluchi():
    # Without disturbances p = 0 is allowed and R_low = R (Balluchi 1996).
    assert p_min(0.0, 0.0) == 0.0
    assert q_range(0.0, 0.0) == (0.0, 1.0)
    assert R_low(0.8, 0.0) == pytest.approx(0.8)
    assert check_design(DesignParameters(d1_bar=0, d2_bar=0, p=0, q=0), 0.8).ok


def test_bad_p_named():
    rep = check_design(DesignParameters(p=0.1), path_min_radius=2.0)
    assert not rep.ok
    assert conditions(rep) == [D.COND_P]
    assert "eq. (13)" in rep.violations[0].condition
    assert "0.181818" in rep.violations[0].message  # names the admissible range
    assert "p" in rep.violations[0].message
    rep = check_design(DesignParameters(p=1.0))
    assert D.COND_P in conditions(rep)
    assert rep.R_low == math.inf


@pytest.mark.parametrize("q", [0.1, 0.9])
def test_bad_q_named(q):
    rep = check_design(DesignParameters(q=q), path_min_radius=2.0)
    # q = 0.1 is below p = 0.182 too: every failed condition is listed
    assert conditions(rep) == [D.COND_Q] + ([D.COND_Q_AT_LEAST_P] if q < 0.182 else [])
    assert "eq. (18)" in rep.violations[0].condition
    assert "0.818182" in rep.violations[0].message


@pytest.mark.parametrize("d1,d2", [(1.0, 0.1), (-0.1, 0.1), (0.1, 1.5)])
def test_bad_dbar_named(d1, d2):
    rep = check_design(DesignParameters(d1_bar=d1, d2_bar=d2))
    assert not rep.ok
    assert D.COND_DBAR in conditions(rep)
    assert "[0, 1)" in " ".join(v.message for v in rep.violations)
    assert math.isnan(rep.p_min) and not rep.admissible
    with pytest.raises(ValueError, match=r"\[0, 1\)"):
        p_min(d1, d2)
    with pytest.raises(ValueError):
        q_range(d1, d2)
    with pytest.raises(ValueError):
        disturbances_admissible(d1, d2)


def test_bad_radius_named():
    rep = check_design(DesignParameters(), path_min_radius=1.0)
    assert conditions(rep) == [D.COND_RADIUS]
    assert "eq. (10)" in rep.violations[0].condition
    assert "1.1559" in rep.violations[0].message
    # Without a path radius, eq. (10) cannot fail.
    assert check_design(DesignParameters()).ok


def test_inadmissible_disturbances_eq19():
    # (1 - 0.3) = 0.7 < 0.5 * 1.5 = 0.75
    assert not disturbances_admissible(0.5, 0.3)
    lo, hi = q_range(0.5, 0.3)
    assert lo > hi  # no q satisfies eq. (18)
    rep = check_design(DesignParameters(d1_bar=0.5, d2_bar=0.3, p=0.6, q=0.5))
    assert D.COND_ADMISSIBLE in conditions(rep)
    assert D.COND_Q in conditions(rep)
    # Exactly on the eq. (19) boundary is admissible: 1 - 0.4 = 0.5 (1 + 0.2).
    assert disturbances_admissible(0.2, 0.4)


def test_tolerance_in_favour_of_user():
    pm = p_min(0.1, 0.1)
    assert check_design(DesignParameters(p=pm, q=pm)).ok
    assert check_design(DesignParameters(p=pm - 1e-13)).ok
    assert not check_design(DesignParameters(p=pm - 1e-9)).ok
    hi = q_range(0.1, 0.1)[1]
    assert check_design(DesignParameters(q=hi + 1e-13)).ok
    assert not check_design(DesignParameters(q=hi + 1e-9)).ok
    rl = R_low(0.8, 0.182)
    assert check_design(DesignParameters(), path_min_radius=rl).ok
    assert not check_design(DesignParameters(), path_min_radius=rl - 1e-9).ok


def test_other_parameter_violations():
    assert D.COND_Y_R_D in conditions(check_design(DesignParameters(y_R_d=1.5)))
    assert D.COND_Y_R_D in conditions(check_design(DesignParameters(y_R_d=0.0)))
    assert D.COND_R_V in conditions(check_design(DesignParameters(R=0.0)))
    assert D.COND_PHI in conditions(check_design(DesignParameters(), phi=-0.1))
    assert check_design(DesignParameters(), phi=0.05).ok


def test_raise_if_invalid_lists_all_messages():
    rep = check_design(DesignParameters(p=0.05, q=0.95), path_min_radius=0.5)
    assert len(rep.violations) == 3
    with pytest.raises(ValueError) as exc:
        rep.raise_if_invalid()
    text = str(exc.value)
    for v in rep.violations:
        assert v.message in text


def test_R_low_grows_with_disturbance():
    # Text after Theorem 1: R_low >= R and increases with the disturbance bounds.
    vals = [R_low(0.8, p_min(d, d)) for d in (0.0, 0.05, 0.1, 0.2, 0.3)]
    assert vals[0] == pytest.approx(0.8)
    assert all(b > a for a, b in zip(vals, vals[1:]))
    with pytest.raises(ValueError):
        R_low(0.8, 1.0)


def test_remark1_largest_invariant_set():
    p, yrd = largest_invariant_set(0.1, 0.1)
    assert p == p_min(0.1, 0.1) and yrd == 1.0
    # Remark 1: a larger p or a smaller (y/R)_d only shrinks S.
    yy, tt = np.meshgrid(np.linspace(-0.8, 0.8, 161), np.linspace(-np.pi / 2, np.pi / 2, 161))
    S_max = in_S(yy, tt, 0.8, p, yrd)
    for p2, y2 in [(0.3, 1.0), (0.5, 1.0), (p, 0.7), (0.4, 0.6)]:
        S2 = in_S(yy, tt, 0.8, p2, y2)
        assert np.all(S_max[S2])            # subset
        assert S2.sum() < S_max.sum()       # strictly smaller


def test_format_design_reports_numbers_and_failures():
    text = format_design(DesignParameters(), path_min_radius=2.0)
    for token in ("0.1818", "0.8182", "1.1560", "eq. (13)", "eq. (18)", "eq. (19)",
                  "eq. (10)", "Remark 1", "OK"):
        assert token in text
    bad = format_design(DesignParameters(q=0.95), path_min_radius=2.0)
    assert "INVALID" in bad and "VIOLATED" in bad


def test_q_below_p_is_refused_unless_the_paper_conditions_alone_are_asked_for():
    """The corrected Theorem 1 needs q >= p; allow_q_below_p admits the paper's eq. (13) and
    (18) alone and says in a note that S is then not invariant."""
    below = check_design(DesignParameters(p=0.5, q=0.3), path_min_radius=4.0)
    assert conditions(below) == [D.COND_Q_AT_LEAST_P]
    assert below.violations[0].message == D.theorem1_corrected_message(DesignParameters(p=0.5, q=0.3))
    assert below.violations[0].message.startswith("q = 0.3 < p = 0.5; the invariance proof needs")
    assert 'docs/design.md, "Theorem 1: the missing condition q >= p"' in below.violations[0].message
    allowed = check_design(DesignParameters(p=0.5, q=0.3, allow_q_below_p=True), path_min_radius=4.0)
    assert allowed.ok and any("allow_q_below_p: q = 0.3 < p = 0.5" in n for n in allowed.notes)
    above = check_design(DesignParameters(p=0.3, q=0.5), path_min_radius=4.0)
    assert above.ok and not any("< p" in n for n in above.notes)
    assert above.q_range_corrected == (0.3, pytest.approx(0.9 / 1.1, rel=1e-15))
    assert D.theorem1_corrected_message(DesignParameters(p=0.3, q=0.3 - 1e-13)) is None  # slack
    assert D.theorem1_corrected_message(DesignParameters(p=0.3, q=0.3 - 1e-9)) is not None


def test_p_above_q_max_leaves_no_q_and_says_so():
    d = DesignParameters(p=0.9, q=0.5)
    rep = check_design(d)
    lo, hi = rep.q_range_corrected
    assert lo == 0.9 and lo > hi  # the corrected range is empty
    assert conditions(rep) == [D.COND_Q_AT_LEAST_P]
    assert "no q is left: p is above q_max = 0.818182 of eq. (18), choose p <= 0.818182" in \
        rep.violations[0].message
    assert "no q is left" not in D.theorem1_corrected_message(DesignParameters(p=0.5, q=0.3))
    assert "VIOLATED" in format_design(d) and "Theorem 1, corrected (q >= p)" in format_design(d)


@pytest.mark.parametrize("vehicle", [(0.8, 0.8, 0.1, 0.1), (1.5, 2.0, 0.2, 0.05), (0.3, 1.2, 0.0, 0.0),
                                     (1.0, 1.0, 0.3, 0.35)])
def test_suggested_design_passes_every_check(vehicle):
    R, v, d1, d2 = vehicle
    s = D.suggest_design(R, v, d1, d2)
    d = s.design
    assert (d.R, d.v, d.d1_bar, d.d2_bar, d.y_R_d) == (R, v, d1, d2, 1.0)
    assert d.p == p_min(d1, d2) and d.q >= d.p and not d.allow_q_below_p
    assert s.R_low == R_low(R, d.p, 1.0)
    assert check_design(d, path_min_radius=s.R_low).ok          # eq. (10) at the limit too
    assert not check_design(d, path_min_radius=s.R_low * (1 - 1e-9)).ok
    lo, hi = check_design(d).q_range_corrected
    # q = (1 + p)/2 within the corrected range: the smaller end of sigma on Boundary 4 is as
    # large as the range allows
    assert lo <= d.q <= hi and d.q == min(max(0.5 * (1 + d.p), lo), hi)
    said = s.reasons[1]
    assert said.startswith("q = (1 + p)/2" if d.q == 0.5 * (1 + d.p) else "q = q_max")


def test_suggested_design_for_the_paper_vehicle_is_the_papers_choice_of_q():
    s = D.suggest_design(0.8, 0.8, 0.1, 0.1)
    assert s.design.p == pytest.approx(0.1818, abs=5e-5)
    assert s.design.q == pytest.approx(0.59, abs=1e-3)  # the paper's q = 0.59


def test_suggest_refuses_what_admits_no_design():
    with pytest.raises(ValueError, match=r"eq. \(19\)"):
        D.suggest_design(0.8, 0.8, 0.5, 0.3)
    with pytest.raises(ValueError, match="must both be finite and > 0"):
        D.suggest_design(0.0, 0.8, 0.1, 0.1)
