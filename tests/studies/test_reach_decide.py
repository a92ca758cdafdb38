"""The reach's undecided verdicts refined where their resolution lies (the reference's levels or the truncation M),
the answers' wording and the non-resonant share's words: constructed inputs, and cheap real curves where the
numbers must equal those of the rule they replace."""
import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from beltvib.studies import goal, reach, reference


# ---------------------------------------------------------------------------------------------- answer_text
def test_answer_text_is_a_bracket_only_where_the_next_scale_up_was_computed_and_failed():
    assert reach.answer_text(0.25, [(0.0625, "met"), (0.25, "met"), (1.0, "not met")]) == "s in [0.25, 1)"
    # nothing larger computed: a lower bound, whatever was computed below
    assert reach.answer_text(0.25, [(0.25, "met"), (0.0625, "met")]) == "s ≥ 0.25 (nothing larger computed)"
    # the next one up undecided: a lower bound that says why
    assert reach.answer_text(0.0625, [(0.0625, "met"), (0.25, "undecided"), (1.0, "not met")]) == \
        "s ≥ 0.0625 (undecided at s = 0.25)"
    # the bracket's upper end is the next computed scale, not the largest
    assert reach.answer_text(0.015625, [(1.0, "not met"), (0.0625, "not met"), (0.015625, "met")]) == \
        "s in [0.015625, 0.0625)"


@pytest.mark.parametrize("best, words, name", [
    (0.0, [(0.0, "met")], "best"),
    (0.25, [(0.25, "not met")], "words"),
    (0.25, [(0.0625, "met")], "words"),
    (0.25, [0.25], "words"),
])
def test_answer_text_validates(best, words, name):
    with pytest.raises(ValueError, match=f"^{name} = "):
        reach.answer_text(best, words)


# ---------------------------------------------------------------------------------------------- share_words
def test_share_words_say_vanishes_only_where_every_fit_falls():
    word, how = reach.share_words([0.65, 0.85, 0.70], 0.15)
    assert word == "vanishes"
    assert how == "as fast as order 1's error (exponent within 0.15 of 2/3) in 2 of 3 fits, faster in 1"
    assert reach.share_words([0.05, -0.1], 0.15)[0] == "does not vanish"        # flat within the tolerance
    word, how = reach.share_words([0.05, 0.7], 0.15)
    assert word == "vanishes at some detunings, not at others" and how.endswith("in 1 of 2 fits, slower in 1")
    assert reach.share_words([], 0.15) == ("not fitted", "")


@pytest.mark.parametrize("slopes, tol, name", [([np.nan], 0.15, "slopes"), ([0.6], 0.0, "tol"), ([0.6], 1.5, "tol")])
def test_share_words_validate(slopes, tol, name):
    with pytest.raises(ValueError, match=f"^{name} = "):
        reach.share_words(slopes, tol)


# ---------------------------------------------------------------------------------------------- decide
class _Curve(SimpleNamespace):
    """A constructed theory curve: its levels in M, last change, peak error and folds against any reference."""


def _ref(peak_change, n=0, peak=0.01):
    return reference.HBReference(summary={"peak": peak, "lower": 0.22, "upper": 0.23}, levels=((8, 5), (12 + 4 * n, 7)),
                             last_change={"peak": peak_change, "lower": 0.0, "upper": 0.0}, converged=True,
                             n_folds=2, local=(False, False))


@pytest.fixture
def constructed(monkeypatch):
    """goal.differences and goal.summary read the constructed curves: the peak error is the curve's own minus the
    reference's shift; next_in_M returns the curve's successor."""
    def differences(curve, ref):
        return {"peak": curve.err - (ref["peak"] - 0.01) / 0.01, "lower": 0.0, "upper": 0.0, "n_folds": 2}

    monkeypatch.setattr(goal, "differences", differences)
    monkeypatch.setattr(goal, "summary", lambda curve: {"peak": 1.0, "lower": 0.22, "upper": 0.23})
    calls = []

    def next_in_M(curve, run, M):
        calls.append(("M", M))
        return curve.next

    monkeypatch.setattr(reach, "next_in_M", next_in_M)
    return calls


def _refiner(calls, refs):
    def refine(ref):
        calls.append(("HB", ref.levels[-1]))
        return refs.pop(0) if refs else None
    return refine


def test_decide_refines_the_reference_where_its_part_of_the_resolution_is_the_larger(constructed):
    # peak error -0.95 %: margin 5e-4 within HB's 4e-4 + M's 3e-4; HB's part is the larger: one finer level, whose
    # change 1e-4 decides it ("met": 5e-4 > 1e-4 + 3e-4)
    curve = _Curve(levels=(5, 6), last_change={"peak": 3e-4, "lower": 0.0, "upper": 0.0}, err=-0.0095, next=None)
    c, h, d, v, n_M, n_R = reach.decide(curve, lambda M: None, _ref(4e-4), range(1, 11),
                                        refine=_refiner(constructed, [_ref(1e-4, 1)]))
    assert v.word == "met" and (n_M, n_R) == (0, 1) and constructed == [("HB", (12, 7))]
    assert h.levels[-1] == (16, 7) and c is curve


def test_decide_refines_M_where_the_truncations_part_is_the_larger(constructed):
    finer = _Curve(levels=(6, 7), last_change={"peak": 1e-4, "lower": 0.0, "upper": 0.0}, err=-0.0095, next=None)
    curve = _Curve(levels=(5, 6), last_change={"peak": 4e-4, "lower": 0.0, "upper": 0.0}, err=-0.0095, next=finer)
    c, h, d, v, n_M, n_R = reach.decide(curve, lambda M: None, _ref(3e-4), range(1, 11),
                                        refine=_refiner(constructed, [_ref(1e-4, 1)]))
    assert v.word == "met" and (n_M, n_R) == (1, 0) and constructed == [("M", 7)] and c is finer


def test_decide_never_refines_M_while_the_reference_alone_leaves_the_verdict_open(constructed):
    # HB's 6e-4 alone exceeds the margin 5e-4: refining M cannot decide; without a finer reference it stays open
    curve = _Curve(levels=(5, 6), last_change={"peak": 9e-4, "lower": 0.0, "upper": 0.0}, err=-0.0095, next=None)
    c, h, d, v, n_M, n_R = reach.decide(curve, lambda M: None, _ref(6e-4), range(1, 11),
                                        refine=_refiner(constructed, []))
    assert v.word == "undecided" and (n_M, n_R) == (0, 0) and constructed == [("HB", (12, 7))]


def test_decide_stops_at_its_caps_and_says_undecided(constructed):
    # every refinement as wide as before: M at most `extra`, the reference at most `hb_extra` further levels
    wide = {"peak": 3e-4, "lower": 0.0, "upper": 0.0}
    chain = _Curve(levels=(7, 8), last_change=wide, err=-0.0095, next=None)
    chain = _Curve(levels=(6, 7), last_change=wide, err=-0.0095, next=chain)
    curve = _Curve(levels=(5, 6), last_change=wide, err=-0.0095, next=chain)
    refs = [_ref(3e-4, k) for k in (1, 2, 3)]
    c, h, d, v, n_M, n_R = reach.decide(curve, lambda M: None, _ref(3e-4), range(1, 11),
                                        refine=_refiner(constructed, refs), extra=2, hb_extra=2)
    assert v.word == "undecided" and (n_M, n_R) == (2, 2)
    assert [k for k, _ in constructed] == ["HB", "HB", "M", "M"]       # the larger part first (ties: HB)
    # no levels of M left: the reference only
    constructed.clear()
    c, h, d, v, n_M, n_R = reach.decide(curve, lambda M: None, _ref(3e-4), range(1, 7),
                                        refine=_refiner(constructed, [_ref(3e-4, 1), _ref(3e-4, 2)]))
    assert (n_M, n_R) == (0, 2) and v.word == "undecided"


def test_decide_leaves_a_reference_not_converged_alone(constructed):
    h = dataclasses.replace(_ref(1e-4), converged=False)
    curve = _Curve(levels=(5, 6), last_change={"peak": 1e-4, "lower": 0.0, "upper": 0.0}, err=-0.0095, next=None)
    c, h2, d, v, n_M, n_R = reach.decide(curve, lambda M: None, h, range(1, 11), refine=_refiner(constructed, []))
    assert v.word == "undecided" and (n_M, n_R) == (0, 0) and constructed == [] and h2 is h


@pytest.mark.parametrize("kw, name", [({"extra": -1}, "extra"), ({"hb_extra": 1.5}, "hb_extra"),
                                      ({"run": None}, "run"), ({"refine": 3}, "refine")])
def test_decide_validates(kw, name):
    args = dict(curve=None, run=lambda M: None, reference=_ref(1e-4), levels=(1, 2), refine=None)
    args.update(kw)
    with pytest.raises(ValueError, match=f"^{name} = "):
        reach.decide(**args)


# ---------------------------------------------------------------------------------------------- real numbers
@pytest.fixture(scope="module")
def cheap():
    p = reach.scaled_params(400.0, 50.0, "derived", 0.0625)
    return p, (0.2113, 0.2368)


def test_next_in_M_gives_the_rules_numbers_without_recomputing_the_finest_level(cheap):
    from beltvib.theory import multimode
    p, span = cheap
    calls = []

    def run(M):
        calls.append(M)
        return multimode.continuation(p, span, M=M, n_gamma=21)

    c12 = multimode.continuation(p, span, M=(1, 2), n_gamma=21)
    new = reach.next_in_M(c12, run, 3)
    rule = multimode.continuation(p, span, M=(2, 3), n_gamma=21)
    assert calls == [3]
    assert new.levels == rule.levels == (2, 3) and new.levels_agree == rule.levels_agree
    assert new.last_change == rule.last_change                     # the same numbers, bit for bit
    assert goal.summary(new) == goal.summary(rule)
    with pytest.raises(ValueError, match="^M = "):
        reach.next_in_M(c12, run, 2)
    with pytest.raises(ValueError, match="^run = "):
        reach.next_in_M(c12, None, 3)


def test_refine_reference_continues_the_converged_pair_as_hb_reference_would(cheap):
    # the reference over two levels, refined by a third, reads what hb_reference over the three levels reads
    p, span = cheap
    tight = 1e-9                                      # no pair agrees: every level given is computed
    two = reference.hb_reference(p, span, levels=((8, 5), (12, 7)), rtol=tight)
    three = reference.hb_reference(p, span, levels=((8, 5), (12, 7), (16, 9)), rtol=tight)
    r = reference.refine_reference(p, span, two, (16, 9))
    assert r.levels == three.levels and r.local == three.local
    assert np.array_equal(r.half_widths, three.half_widths, equal_nan=True)
    assert r.summary == three.summary and r.last_change == three.last_change      # bit for bit
    assert r.resolution() == three.resolution() and r.n_folds == three.n_folds
    assert r.converged == two.converged
    # refined again: from the new pair
    r4 = reference.refine_reference(p, span, r, (20, 11))
    assert r4.levels[-1] == (20, 11) and r4.last_change["peak"] < r.last_change["peak"]
    for level in ((12, 7), (8, 9), (16, 8)):
        with pytest.raises(ValueError, match="^level = "):
            reference.refine_reference(p, span, two, level)
    with pytest.raises(ValueError, match="^reference = "):
        reference.refine_reference(p, span, _ref(1e-4), (16, 9))


def test_known_resolution_is_infinite_for_a_reference_not_converged():
    r = _ref(4e-4)
    assert r.known_resolution() == r.resolution() and r.known_resolution()["peak"] == 4e-4
    loose = dataclasses.replace(r, converged=False)
    assert loose.known_resolution() == {q: float("inf") for q in goal.QUANTITIES}
