"""The accuracy-goal read-out (beltvib.studies.goal) on constructed curves and differences; each verdict flipped by
moving its number across its limit or its margin across the resolution."""
import warnings

import numpy as np
import pytest

from beltvib.numerics import readout
from beltvib.studies import goal
from curves import duffing_branch, loop_curve, second_highest_fold

RES0 = {"peak": 0.0, "lower": 0.0, "upper": 0.0}


def test_summary_and_differences_of_a_clean_resonance():
    g, a, s = duffing_branch()
    ref = goal.summary([(g, a, s)])
    pair = readout.fold_pair([(g, a, s)])
    assert ref == {"peak": readout.peak([(g, a, s)]).value, "lower": pair.lower, "upper": pair.upper}
    # the same curve with its amplitude 2 % higher and shifted by 0.001 in gamma
    d = goal.differences([(g + 0.001, 1.02 * a, s)], ref)
    assert d["peak"] == pytest.approx(0.02, rel=1e-9) and d["n_folds"] == 2
    assert d["lower"] == pytest.approx(0.001, abs=1e-6) and d["upper"] == pytest.approx(0.001, abs=1e-6)
    assert d["stable_peak"] == pytest.approx(d["peak"], abs=1e-3)


def test_differences_no_upper_fold_no_peak():
    g, a, s = duffing_branch()
    ref = goal.summary([(g, a, s)])
    up = np.argmax(a)
    # the curve cut before its upper fold (its upper branch leaves the span rising): no upper fold, so no peak
    d = goal.differences([(g[:up - 5], a[:up - 5], s[:up - 5])], ref)
    assert np.isnan(d["upper"]) and np.isnan(d["peak"]) and np.isnan(d["stable_peak"])


def test_differences_read_the_primary_folds_of_a_loop_curve():
    """A loop on the middle branch: the lower fold is the primary one (a wrong read-out, the second-highest fold,
    would give the loop's), the stable peak below the one over all branches."""
    branches = loop_curve()
    pair = readout.fold_pair(branches)
    ref = {"peak": 1.0, "lower": pair.lower, "upper": pair.upper}
    d = goal.differences(branches, ref)
    assert d["n_folds"] == 4 and d["lower"] == 0.0 and d["upper"] == 0.0
    assert second_highest_fold(branches)[0] != pytest.approx(pair.lower, abs=1e-4)


@pytest.mark.parametrize("q, inside, outside", [("peak", 0.0099, 0.0101), ("lower", -0.00199, -0.00201),
                                                ("upper", 0.00199, 0.00201)])
def test_goal_verdict_flips_across_each_limit(q, inside, outside):
    d = {"peak": 0.001, "lower": 0.0, "upper": 0.0}
    assert goal.goal_verdict({**d, q: inside}, RES0).word == "met"
    v = goal.goal_verdict({**d, q: outside}, RES0)
    assert v.word == "not met" and not v.met and v.decided


def test_goal_verdict_undecided_within_the_resolution():
    d = {"peak": 0.0095, "lower": 0.0, "upper": 0.0}
    assert goal.goal_verdict(d, {"peak": 1e-4, "lower": 0.0, "upper": 0.0}).word == "met"
    v = goal.goal_verdict(d, {"peak": 1e-3, "lower": 0.0, "upper": 0.0})
    assert v.met and not v.decided and v.word == "undecided"
    # not met: decided by one quantity beyond its limit by more than the resolution, even if another is undecided
    d2 = {"peak": 0.0095, "lower": 0.0, "upper": 0.003}
    assert goal.goal_verdict(d2, {"peak": 1e-3, "lower": 0.0, "upper": 1e-4}).word == "not met"
    assert goal.goal_verdict(d2, {"peak": 1e-3, "lower": 0.0, "upper": 2e-3}).word == "undecided"


def test_goal_verdict_missing_quantity_or_spurious_folds_not_met():
    d = {"peak": 0.0, "lower": 0.0, "upper": 0.0}
    assert goal.goal_verdict(d, RES0).word == "met"
    assert goal.goal_verdict(d, RES0, clean=False).word == "not met"
    assert goal.goal_verdict({**d, "peak": float("nan")}, {q: np.inf for q in d}).word == "not met"


def test_goal_verdict_custom_limits():
    d = {"peak": 0.015, "lower": 0.0, "upper": 0.0}
    assert goal.goal_verdict(d, RES0).word == "not met"
    assert goal.goal_verdict(d, RES0, limits={"peak": 0.02, "lower": 0.002, "upper": 0.002}).word == "met"


@pytest.mark.parametrize("kw, name", [({"diffs": {"peak": 0.0}}, "diffs"),
                                      ({"resolution": {"peak": -1.0, "lower": 0.0, "upper": 0.0}}, "resolution"),
                                      ({"limits": {"peak": 0.0, "lower": 0.002, "upper": 0.002}}, "limits"),
                                      ({"clean": 1}, "clean")])
def test_goal_verdict_rejects(kw, name):
    args = dict(diffs={"peak": 0.0, "lower": 0.0, "upper": 0.0}, resolution=RES0)
    args.update(kw)
    with pytest.raises(ValueError, match=name):
        goal.goal_verdict(**args)


def test_differences_rejects_a_bad_reference():
    g, a, s = duffing_branch()
    with pytest.raises(ValueError, match="reference"):
        goal.differences([(g, a, s)], {"peak": 0.0, "lower": 0.25, "upper": 0.3})
    with pytest.raises(ValueError, match="reference"):
        goal.differences([(g, a, s)], {"peak": 1.0})


# ---------------------------------------------------------------------------------------------- local levels
@pytest.fixture(scope="module")
def stiff_levels():
    """Harmonic balance of a stiff belt (E_e = 1000, E_v = 25) over its resonance at three cheap levels."""
    from beltvib import BeltParameters
    from beltvib.solvers.harmonic_balance import continuation

    p = BeltParameters(Ee=1000.0, Ev=25.0)
    span = (0.219, 0.2718)
    curves = {lv: continuation(p, span, n_modes=lv[0], harmonics=lv[1], stability="none")
              for lv in ((6, 5), (8, 5), (10, 7), (8, 7), (8, 9))}
    return p, span, curves


def test_local_level_reads_what_the_whole_curve_reads(stiff_levels):
    """The finer level on windows seeded from the coarser one: its folds those of the whole curve to round-off, its
    peak to the read-out's own resolution (other points near the maximum), from far fewer points; the windows hold
    the features and their curve says how it was computed."""
    p, span, cv = stiff_levels
    lv = goal.local_level(p, span, cv[(8, 5)], goal.summary(cv[(8, 5)]), 10, 7, stability="none")
    whole = goal.summary(cv[(10, 7)])
    assert lv.local and len(lv.windows) == 2
    assert lv.summary["lower"] == pytest.approx(whole["lower"], abs=1e-10)
    assert lv.summary["upper"] == pytest.approx(whole["upper"], abs=1e-10)
    assert lv.summary["peak"] == pytest.approx(whole["peak"], rel=1e-5)
    assert lv.curve.converged and lv.curve.gamma.size < 0.5 * cv[(10, 7)].gamma.size
    assert (lv.curve.n_modes, lv.curve.harmonics) == (10, 7) and lv.curve.gamma_span == span
    assert "seeded from the level (N, H) = (8, 5)" in lv.curve.notes[0]
    for (a, b), q in zip(lv.windows, ("lower", "upper")):
        assert a < whole[q] < b


def test_local_levels_chained(stiff_levels):
    """Each level seeded from the local one before (H 5 -> 7 -> 9 at N = 8: the upper fold moves up by 1e-3, then
    down by 1e-3), every read-out that of the whole curve."""
    p, span, cv = stiff_levels
    prev = cv[(8, 5)], goal.summary(cv[(8, 5)])
    for lv in ((8, 7), (8, 9)):
        nxt = goal.local_level(p, span, *prev, *lv, stability="none")
        whole = goal.summary(cv[lv])
        assert nxt.local
        assert nxt.summary["lower"] == pytest.approx(whole["lower"], abs=1e-10)
        assert nxt.summary["upper"] == pytest.approx(whole["upper"], abs=1e-10)
        assert nxt.summary["peak"] == pytest.approx(whole["peak"], rel=1e-5)
        prev = nxt.curve, nxt.summary


def test_local_level_falls_back_to_the_whole_span(stiff_levels):
    """A coarse level too far from the finer one (the upper fold moves by 0.006 from (6, 5) to (8, 5)): the windows,
    doubled too, do not hold the fold, and the whole span is computed."""
    p, span, cv = stiff_levels
    with warnings.catch_warnings():
        warnings.simplefilter("error")          # the failed windows warn nothing
        lv = goal.local_level(p, span, cv[(6, 5)], goal.summary(cv[(6, 5)]), 8, 5, stability="none")
    assert not lv.local and lv.windows == (span,)
    assert lv.summary == goal.summary(cv[(8, 5)])
    np.testing.assert_array_equal(lv.curve.gamma, cv[(8, 5)].gamma)


def test_local_read_rejects_a_feature_near_a_window_edge(stiff_levels):
    """A fold or peak within a quarter of the half width of its window's edge may be the window's doing (the branch
    cut there): the read-out refuses it, and local_level widens the windows or computes the whole span."""
    p, span, cv = stiff_levels
    hw = goal.LOCAL_HALF_WIDTH
    lv = goal.local_level(p, span, cv[(8, 5)], goal.summary(cv[(8, 5)]), 10, 7, stability="none")
    curves = [lv.curve]
    lo, up = lv.summary["lower"], lv.summary["upper"]
    whole = ((lo - hw, up + hw), {"lower": (lo, 0), "upper": (up, 0), "peak": (up, 0)})
    assert goal.local_read(curves, [whole], hw) == lv.summary
    for cut in ((lo - 0.1 * hw, up + hw), (lo - hw, up + 0.1 * hw)):
        assert goal.local_read(curves, [(cut, whole[1])], hw) is None


def test_local_level_without_a_fold_pair_computes_the_whole_span(stiff_levels):
    p, span, cv = stiff_levels
    coarse = goal.summary(cv[(6, 5)])
    lv = goal.local_level(p, span, cv[(6, 5)], dict(coarse, upper=float("nan")), 8, 5, stability="none")
    assert not lv.local and lv.summary == goal.summary(cv[(8, 5)])


@pytest.mark.parametrize("kw, name", [(dict(half_width=0.0), "half_width"), (dict(half_width=0.2), "half_width"),
                                      (dict(half_width="a"), "half_width"),
                                      (dict(coarse_summary={"peak": 1.0}), "coarse_summary"),
                                      (dict(coarse=[1, 2]), "coarse")])
def test_local_level_rejects(stiff_levels, kw, name):
    p, span, cv = stiff_levels
    args = dict(coarse=cv[(8, 5)], coarse_summary=goal.summary(cv[(8, 5)]), n_modes=10, harmonics=7)
    args.update(kw)
    with pytest.raises(ValueError, match=name):
        goal.local_level(p, span, **args)


def test_peak_and_folds_is_goal_summary_and_the_multimode_rule():
    """readout.peak_and_folds, the one read-out of goal.summary and of multimode.continuation's M rule."""
    g, a, s = duffing_branch()
    pf = readout.peak_and_folds([(g, a, s)])
    pair = readout.fold_pair([(g, a, s)])
    assert pf == goal.summary([(g, a, s)]) == {"peak": readout.peak([(g, a, s)]).value, "lower": pair.lower,
                                               "upper": pair.upper}
    assert all(type(v) is float for v in pf.values())
    up = np.argmax(a)          # the upper branch cut before it ends: no upper fold
    assert np.isnan(readout.peak_and_folds([(g[:up], a[:up], s[:up])])["upper"])
    with pytest.raises(ValueError):
        readout.peak_and_folds("not a curve")
