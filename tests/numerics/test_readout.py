"""The read-out layer (beltvib.numerics.readout) on constructed curves: each test also shows a wrong read-out
failing."""
import numpy as np
import pytest

from beltvib.numerics import readout

from curves import SPAN, duffing_branch, loop_curve, lowest_highest_fold, second_highest_fold


def true_folds(g):
    d = np.diff(g)
    t = np.flatnonzero(d[:-1] * d[1:] < 0) + 1
    return g[t]


def test_clean_resonance_fold_pair_and_jumps():
    g, a, s = duffing_branch()
    fg = true_folds(g)
    assert fg.size == 2
    pair = readout.fold_pair([(g, a, s)])
    assert pair.n_folds == 2
    assert pair.upper == pytest.approx(fg[0], abs=2e-4) and pair.lower == pytest.approx(fg[1], abs=2e-4)
    assert readout.jump_speeds([(g, a, s)]) == pytest.approx((pair.lower, pair.upper), abs=1e-4)
    # without stability it is inferred (alternating at the folds): the same pair
    assert tuple(readout.fold_pair([(g, a)])) == pytest.approx(tuple(pair))


def test_loop_lower_fold_is_not_the_second_highest():
    br = loop_curve()
    pair = readout.fold_pair(br)
    assert pair.n_folds == 4
    assert pair.lower == pytest.approx(0.2394, abs=1e-3) and pair.upper == pytest.approx(0.295, abs=1e-3)
    old_lower, old_upper = second_highest_fold(br)
    assert old_upper == pytest.approx(pair.upper, abs=1e-3)
    assert abs(old_lower - pair.lower) > 0.01            # the old rule takes the loop fold at 0.251
    assert readout.fold_pair(br, stable="infer").lower == pytest.approx(pair.lower)


def test_superharmonic_folds_are_passed_by():
    g, a, s = duffing_branch()
    # a small super-harmonic S at gamma 0.15 on the rising branch: two more folds, below the primary lower fold
    i = int(np.searchsorted(g[:g.size // 2], 0.15))
    s_g = 0.15 + np.r_[np.linspace(0, 4e-4, 8), np.linspace(4e-4, -2e-4, 12)[1:], np.linspace(-2e-4, 6e-4, 12)[1:]]
    # a hardening S: the amplitude rises to its maximum just before the S's upper fold, falls through that fold and
    # along the middle branch, and rises again after the lower fold
    bump = np.r_[[0, .02, .04, .06, .075, .08, .079, .077], np.linspace(0.077, 0.02, 12)[1:],
                 np.linspace(0.02, 0.10, 12)[1:]]
    s_a = a[i] * (1 + bump)
    keep_lo, keep_hi = g < 0.15, g > 0.1506
    keep_hi[:i] = False
    gg = np.r_[g[:i][keep_lo[:i]], s_g, g[i:][keep_hi[i:]]]
    aa = np.r_[a[:i][keep_lo[:i]], s_a, a[i:][keep_hi[i:]] * (1 + 0.10)]
    br = [(gg, aa)]                                   # no stability given: inferred
    pair = readout.fold_pair(br)
    assert pair.n_folds == 4
    ref = readout.fold_pair([(g, a, s)])
    assert pair.upper == pytest.approx(ref.upper, abs=2e-4) and pair.lower == pytest.approx(ref.lower, abs=2e-4)
    assert abs(lowest_highest_fold(br)[0] - pair.lower) > 0.05      # the lowest fold is the super-harmonic one


def test_maximum_at_the_end_of_the_span():
    # the upper branch rises out of the span (printed forcing, E_e = 1000): a separate branch holds the lower fold
    top = (np.linspace(0.1, 0.4, 100), np.linspace(0.0002, 0.0268, 100), np.ones(100, bool))
    u = np.linspace(-1, 1, 121)                       # a smooth fold at gamma 0.254, u = 0.0125 off the grid
    g2 = 0.254 + 0.146 * ((u - 0.0125) / 0.9875) ** 2
    u, g2 = u[g2 <= 0.4], g2[g2 <= 0.4]
    a2 = 0.0058 * np.exp(-1.5 * u)
    st2 = u >= 0.0125
    br = [top, (g2, a2, st2)]
    pk = readout.peak(br)
    assert pk.at_end and pk.gamma == pytest.approx(0.4)
    pair = readout.fold_pair(br)
    assert np.isnan(pair.upper) and pair.lower == pytest.approx(0.254, abs=1e-6)
    # the old rule finds no fold on the peak's branch at all
    assert np.isnan(second_highest_fold(br)[0])
    assert readout.peak(br, end_tol=0.0).at_end


def test_peak_between_grid_points():
    g = np.linspace(0.2, 0.3, 21)                       # step 0.005; the maximum at 0.2513, between points
    a = 0.02 - 3.0 * (g - 0.2513) ** 2
    pk = readout.peak([(g, a, np.ones(g.size, bool))])
    assert pk.gamma == pytest.approx(0.2513, abs=1e-9) and pk.value == pytest.approx(0.02, rel=1e-12)
    i = int(np.argmax(a))
    assert abs(g[i] - 0.2513) > 1e-3 and abs(a[i] / 0.02 - 1) > 1e-5   # the grid point is not the peak
    assert not pk.at_end


def test_peak_next_to_a_fold_in_arclength():
    g, a, s = duffing_branch(n=60)
    pk = readout.peak([(g, a, s)])
    fine = duffing_branch(n=6000)
    exact = readout.peak([fine]).value
    assert abs(pk.value / exact - 1) < abs(np.max(a) / exact - 1) or abs(np.max(a) / exact - 1) < 1e-6
    assert pk.value >= np.max(a)


def test_peak_over_stable_states():
    # an unstable loop rises above the stable branch (order 2, 400/25): the two peaks differ
    g = np.r_[np.linspace(0.1, 0.25, 50), np.linspace(0.25, 0.24, 20)[1:], np.linspace(0.24, 0.4, 50)[1:]]
    a = np.r_[np.linspace(0.001, 0.010, 50), 0.010 + 0.004 * np.sin(np.linspace(0, np.pi, 20)[1:]),
              np.linspace(0.010, 0.001, 50)[1:]]
    st = np.ones(g.size, bool)
    st[50:69] = False
    br = [(g, a, st)]
    assert readout.peak(br).value == pytest.approx(np.max(a), rel=1e-3)
    assert readout.peak(br, stable_only=True).value == pytest.approx(0.010, rel=1e-6)
    assert readout.peak(br, stable_only=True).value < 0.8 * readout.peak(br).value


def test_relative_change_and_converged_reference():
    assert readout.relative_change(1.001, 1.0) == pytest.approx(1e-3)
    assert readout.relative_change(np.nan, np.nan) == 0.0 and readout.relative_change(1.0, np.nan) == np.inf
    calls = []

    def compute(level):
        calls.append(level)
        return {"peak": 1.0 + 0.5 ** level, "fold": 0.25 + 1e-3 * 0.5 ** level}

    r = readout.converged_reference(compute, range(1, 20), lambda x: x, {"peak": 1e-3, "fold": 1e-5},
                                    absolute=("fold",))
    assert r.converged and r.last_change["peak"] < 1e-3 and r.last_change["fold"] < 1e-5
    # stops at the first pair that agrees: the previous pair did not
    assert r.changes[-2]["peak"] >= 1e-3 or r.changes[-2]["fold"] >= 1e-5
    assert calls == list(r.levels) and r.level == r.levels[-1]
    # an absolute criterion on the amplitude would be met earlier on small amplitudes: relative is stricter
    r_abs = readout.converged_reference(lambda lv: 1e-2 * compute(lv)["peak"], range(1, 20),
                                        lambda x: {"peak": x}, {"peak": 1e-4}, absolute=("peak",))
    r_rel = readout.converged_reference(lambda lv: 1e-2 * compute(lv)["peak"], range(1, 20),
                                        lambda x: {"peak": x}, {"peak": 1e-4})
    assert len(r_rel.levels) > len(r_abs.levels)
    nc = readout.converged_reference(compute, (1, 2, 3), lambda x: x, {"peak": 1e-9})
    assert not nc.converged and nc.levels == (1, 2, 3)
    with pytest.raises(ValueError, match="levels"):
        readout.converged_reference(compute, (1,), lambda x: x, {"peak": 1e-3})
    with pytest.raises(ValueError, match="tolerances"):
        readout.converged_reference(compute, (1, 2), lambda x: x, {"peak": -1})


@pytest.mark.parametrize("words, inside, partial, outside", [
    ("agreement", "agrees", "agrees partly", "differs"),
    ("reproduction", "reproduced", "partly", "differs"),
    ("goal", "met", "partly met", "not met"),
    ("capture", "captured", "partly captured", "missed"),
    ("convergence", "converged", "partly converged", "not converged"),
    ("premise", "holds", "holds partly", "fails"),
])
def test_verdict_flips_across_its_tolerance(words, inside, partial, outside):
    tol, part = 0.01, 0.05
    for rel in (True, False):
        ref = 2.0 if rel else 0.3
        d = tol * (ref if rel else 1.0)
        dp = part * (ref if rel else 1.0)
        assert readout.verdict(ref + 0.99 * d, ref, tol, relative=rel, words=words) == inside
        assert readout.verdict(ref - 1.01 * d, ref, tol, relative=rel, words=words) == outside
        assert readout.verdict(ref + 1.01 * d, ref, tol, relative=rel, partial=part, words=words) == partial
        assert readout.verdict(ref + 0.99 * dp, ref, tol, relative=rel, partial=part, words=words) == partial
        assert readout.verdict(ref + 1.01 * dp, ref, tol, relative=rel, partial=part, words=words) == outside
    assert readout.verdict(np.nan, 1.0, tol, words=words) == outside


def test_verdict_resolution_and_decided():
    assert readout.verdict(2e-4, 0.0, 1e-4, relative=False, words="resolution") == "resolved"
    assert readout.verdict(0.9e-4, 0.0, 1e-4, relative=False, words="resolution") == "not resolved"
    assert readout.decided(0.0105, 0.01, 1e-4) and not readout.decided(0.01005, 0.01, 1e-4)
    assert readout.decided(np.nan, 0.01, 1e-4)


@pytest.mark.parametrize("kw, name", [
    (dict(value="1", reference=1.0, tolerance=0.1), "value"),
    (dict(value=1.0, reference=1.0, tolerance=0.0), "tolerance"),
    (dict(value=1.0, reference=1.0, tolerance=0.1, partial=0.05), "partial"),
    (dict(value=1.0, reference=1.0, tolerance=0.1, words="maybe"), "words"),
    (dict(value=1.0, reference=0.0, tolerance=0.1), "reference"),
])
def test_verdict_rejects(kw, name):
    with pytest.raises(ValueError, match=name):
        readout.verdict(**kw)


def test_inputs_are_checked():
    with pytest.raises(ValueError, match="curve"):
        readout.fold_pair(3.0)
    with pytest.raises(ValueError, match="curve"):
        readout.peak([(np.array([0.1, 0.2]), np.array([1.0]))])
    with pytest.raises(ValueError, match="stable_only"):
        readout.peak([(np.array([0.1, 0.2]), np.array([1.0, 2.0]))], stable_only="yes")
    with pytest.raises(ValueError, match="stable"):
        readout.as_branches([(np.array([0.1, 0.2]), np.array([1.0, 2.0]))], stable="maybe")


def test_multimode_loop_curve_e1000():
    """The M = 1 curve at E_e = 1000, E_v = 25 (derived): four folds, the loop's between the primary pair."""
    import warnings

    from beltvib import BeltParameters
    from beltvib.theory import multimode

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        c = multimode.continuation(BeltParameters(Ee=1000.0, Ev=25.0), (0.1, 0.4), M=1)
    pair = readout.fold_pair(c)
    assert pair.n_folds == 4 == c.folds.size
    assert (pair.lower, pair.upper) == pytest.approx((c.folds.min(), c.folds.max()), abs=1e-12)
    old_lower = c.folds[np.argsort(-c.fold_amplitude)[1]]     # the maps' old rule
    assert old_lower - pair.lower > 0.005
    assert tuple(readout.fold_pair(c, stable="infer")) == pytest.approx(tuple(pair), abs=1e-12)
    assert readout.jump_speeds(c) == pytest.approx(tuple(pair), abs=1e-12)


def test_an_instability_interval_without_another_state_is_crossed():
    """A short unstable stretch of the lower branch with no other state there (a truncated model's parametric
    instability): the sweep down stays by the branch and still reaches the lower fold (else no lower fold)."""
    g, a, s = duffing_branch()
    s = s.copy()
    d = np.diff(g)
    low = np.flatnonzero(d[:-1] * d[1:] < 0)[1] + 1    # the lower fold: the lower branch follows it
    k = low + int(np.flatnonzero(g[low:] > 0.37)[0])    # a point of the lower branch near the top of the span
    s[k - 2:k + 1] = False
    pair = readout.fold_pair([(g, a, s)])
    ref = readout.fold_pair([duffing_branch()])
    assert pair.lower == pytest.approx(ref.lower) and pair.upper == pytest.approx(ref.upper)


def test_a_thin_superharmonic_s_does_not_decide_the_inferred_stability():
    """Without stability, a thin S at the branch's start whose sides differ by round-off in amplitude must not set the
    stability of the whole branch (the folds vote, weighted by their amplitude separation)."""
    g, a, _ = duffing_branch()
    i = int(np.searchsorted(g[:g.size // 2], 0.15))
    s_g = 0.15 + np.r_[np.linspace(0, 2e-7, 4), np.linspace(2e-7, -1e-7, 5)[1:], np.linspace(-1e-7, 3e-7, 5)[1:]]
    s_a = a[i] * (1 + 1e-9 * np.arange(s_g.size))            # monotone: the S's own "vote" is the wrong one
    keep = g[:i] < 0.15
    gg = np.r_[g[:i][keep], s_g, g[i:][g[i:] > 0.1500004]]
    aa = np.r_[a[:i][keep], s_a, a[i:][g[i:] > 0.1500004]]
    pair = readout.fold_pair([(gg, aa)])
    ref = readout.fold_pair([duffing_branch()])
    assert pair.n_folds == 4
    assert pair.lower == pytest.approx(ref.lower, abs=1e-9) and pair.upper == pytest.approx(ref.upper, abs=1e-9)


def test_no_stable_state_inside_the_hysteresis():
    """A theory with no stable state between its folds (the order-2 curves at the printed forcing): the sweep up ends
    at the fold of its branch, the sweep down at the lower fold, with nothing to jump to; the pair is still read (the
    folds that end the two stable branches), not NaN."""
    g, a, s = duffing_branch()
    d = np.diff(g)
    t = np.flatnonzero(d[:-1] * d[1:] < 0) + 1            # the upper and the lower fold
    s = s.copy()
    i = np.arange(g.size)
    s[(i < t[0]) & (g > g[t[1]] - 5e-3)] = False           # the upper branch unstable over the hysteresis ...
    s[(i > t[1]) & (g < g[t[0]] + 5e-3)] = False           # ... and the lower one: no stable state inside it
    pair = readout.fold_pair([(g, a, s)])
    ref = readout.fold_pair([duffing_branch()])
    assert pair.upper == pytest.approx(ref.upper) and pair.lower == pytest.approx(ref.lower)


def test_largest_at_reads_every_crossing_of_every_branch():
    # one branch that turns back (an S in gamma) and a second, lower one
    g1, a1 = np.array([0.1, 0.2, 0.3, 0.25, 0.2, 0.15]), np.array([1.0, 2.0, 3.0, 3.5, 4.0, 4.5])
    g2, a2 = np.array([0.1, 0.3]), np.array([0.1, 0.3])
    assert readout.largest_at([(g1, a1), (g2, a2)], 0.2) == 4.0
    assert abs(readout.largest_at([(g1, a1), (g2, a2)], 0.125) - 1.25) < 1e-12
    assert abs(readout.largest_at([(g1, a1), (g2, a2)], 0.175) - 4.25) < 1e-12   # the returning leg, interpolated
    assert np.isnan(readout.largest_at([(g2, a2)], 0.35))
    with pytest.raises(ValueError, match="gamma"):
        readout.largest_at([(g2, a2)], float("inf"))


def test_share_and_worst_verdicts_flip_at_their_limits():
    assert readout.share_verdict(12, 12) == "met"
    assert readout.share_verdict(11, 12) == "partly met"
    assert readout.share_verdict(0, 12) == "not met"
    assert readout.share_verdict(1, 1, words="agreement") == "agrees"
    assert readout.worst_verdict("agrees", "agrees") == "agrees"
    assert readout.worst_verdict("agrees", "differs", "agrees partly") == "differs"
    assert readout.worst_verdict("met", "partly met", words="goal") == "partly met"
    for bad in (lambda: readout.share_verdict(3, 2), lambda: readout.share_verdict(0, 0),
                lambda: readout.share_verdict(True, 2), lambda: readout.worst_verdict("met"),
                lambda: readout.worst_verdict()):
        with pytest.raises(ValueError):
            bad()


def test_captured_counts_reference_speeds_with_a_theory_speed_nearby():
    assert readout.captured([0.2834, 0.3418], [0.2830], 0.002) == 1
    assert readout.captured([0.2834, 0.3418], [0.2830, 0.3400], 0.002) == 2
    assert readout.captured([0.2834, 0.3418], [0.2860, 0.3440], 0.002) == 0     # each just beyond the tolerance
    assert readout.captured([0.2834], [], 0.002) == 0
    assert readout.captured([], [0.3], 0.002) == 0
    assert readout.captured_mask([0.2834, 0.3418], [0.3400], 0.002).tolist() == [False, True]
    # the word the count earns flips with it
    assert readout.share_verdict(readout.captured([0.28], [0.2815], 0.002), 1, words="capture") == "captured"
    assert readout.share_verdict(readout.captured([0.28], [0.2825], 0.002), 1, words="capture") == "missed"
    for bad in (0.0, -1.0, np.inf, "0.1", True):
        with pytest.raises(ValueError, match="tolerance"):
            readout.captured([0.3], [0.3], bad)
    with pytest.raises(ValueError, match="theory"):
        readout.captured([0.3], [np.nan], 0.002)


def test_response_folds_located_whatever_the_grid():
    """The single-mode folds are located between the grid speeds (ResponseCurve.at): two grids of different steps
    and offsets give the same fold speeds to 1e-9 (the grid speeds differ by up to a step, 1e-3 here), the roots
    at a located fold nearly merged; with locate=False the fold is the grid speed on the three-root side."""
    from beltvib import BeltParameters
    from beltvib.numerics.readout import response_folds
    from beltvib.theory.response import response

    p = BeltParameters(Ee=400.0, Ev=25.0)
    coarse, fine = response(p, np.linspace(0.1, 0.4, 301)), response(p, np.linspace(0.1003, 0.3997, 2995))
    a, b = ([f.gamma for f in response_folds(c)] for c in (coarse, fine))
    assert len(a) == len(b) == 2 and np.allclose(a, b, rtol=0, atol=1e-9)
    grid = [f.gamma for f in response_folds(coarse, locate=False)]
    assert all(g in coarse.gamma for g in grid) and max(abs(x - y) for x, y in zip(a, grid)) > 1e-5
    for f in response_folds(fine):                         # the vanishing pair has (nearly) merged at the fold
        assert abs(f.from_value - f.middle_value) < 1e-3 * f.from_value
    with pytest.raises(ValueError, match="^locate = "):
        response_folds(coarse, locate="yes")


class _Parabola:
    """A constructed curve of one stable root, alpha = 1 - (gamma - 0.23456789)^2, that can be evaluated anywhere."""

    def __init__(self, gamma):
        self.gamma = np.asarray(gamma, float)
        self.amplitude = np.full((self.gamma.size, 3), np.nan)
        self.amplitude[:, 0] = 1.0 - (self.gamma - 0.23456789) ** 2
        self.stable = np.isfinite(self.amplitude)

    def at(self, gamma):
        return _Parabola(gamma)


def test_response_peak_located_between_the_grid_speeds():
    """The largest stable value is located at its speed (to 1e-9 here, the grid step 3e-3) and at least the grid's
    largest; locate=False and a curve that cannot be evaluated elsewhere give the grid's; a maximum at an end of the
    grid is not moved; a curve without a stable state is refused."""
    from beltvib.numerics.readout import response_peak

    c = _Parabola(np.linspace(0.1, 0.4, 101))
    value, gamma = response_peak(c)
    assert abs(gamma - 0.23456789) < 1e-9 and value == pytest.approx(1.0, abs=1e-15)
    grid_value, grid_gamma = response_peak(c, locate=False)
    assert grid_gamma in c.gamma and abs(grid_gamma - 0.23456789) > 1e-4 and grid_value < value
    frozen = _Parabola(c.gamma)
    frozen.at = None
    assert response_peak(frozen) == (grid_value, grid_gamma)
    assert response_peak(c, "midspan")[0] == pytest.approx(np.sqrt(2.0) * value, rel=1e-14)
    edge = _Parabola(np.linspace(0.3, 0.4, 11))
    assert response_peak(edge) == (edge.amplitude[0, 0], 0.3)
    none = _Parabola(c.gamma)
    none.stable = np.zeros_like(none.stable)
    with pytest.raises(ValueError, match="stable"):
        response_peak(none)
    with pytest.raises(ValueError, match="^locate = "):
        response_peak(c, locate=1)


def test_judged_decides_only_beyond_the_spread():
    # Fig. 4 by the PDE (printed, E_v = 25): a reduction 23.4 points from the paper's, tolerance 1.5 points
    assert readout.judged(63.7, 40.3, 1.5, 8.7) == "differs"
    assert readout.judged(63.7, 40.3, 1.5, 22.0) == "undecided"                 # the spread now covers the margin
    assert readout.judged(63.7, 40.3, 1.5, float("inf")) == "undecided"         # a reference never refined
    # up to gamma_max = 0.3 (printed): within the tolerance, but not beyond the spread
    assert readout.judged(41.1, 40.3, 1.5, 8.9) == "undecided"
    assert readout.judged(41.1, 40.3, 1.5, 0.5) == "reproduced"
    assert readout.judged(44.0, 40.3, 1.5, 0.5) == "differs"
    with pytest.raises(ValueError, match="spread"):
        readout.judged(41.1, 40.3, 1.5, -1.0)
    with pytest.raises(ValueError, match="tolerance"):
        readout.judged(41.1, 40.3, 0.0, float("inf"))


def test_change_rule_for_missing_quantities():
    # the changes between two levels' read-outs (the HB convergence loops): a quantity found at neither level has not
    # changed, one found at one level only has changed without bound
    for change in (readout.relative_change, readout.absolute_change):
        assert change(float("nan"), float("nan")) == 0.0
        assert change(1.0, float("nan")) == float("inf") and change(float("nan"), 1.0) == float("inf")
    assert readout.relative_change(2.0, 1.0) == pytest.approx(1.0)
    assert readout.absolute_change(0.25, 0.2) == pytest.approx(0.05)
    assert readout.relative_change(0.25, 0.2) == pytest.approx(0.25)      # relative to the second (the old) value
    assert readout.changes({"peak": 2.0, "lower": 0.25}, {"peak": 1.0, "lower": 0.2}, absolute=("lower",)) == \
        pytest.approx({"peak": 1.0, "lower": 0.05})
