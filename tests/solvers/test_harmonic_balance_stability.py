"""Stability where it can change (harmonic_balance.continuation(stability_points="changes"), the default)
against the multipliers of every point ("every", the path before, issue #23 item 9): the flags identical on
curves with folds, several stability changes, an undamped belt and Hill's method; the bisection and the
near-unit rule on constructed sequences (each fails without its rule); the options validated."""
import warnings

import numpy as np
import pytest

from beltvib import BeltParameters
from beltvib.numerics import continuation as cont
from beltvib.solvers import harmonic_balance as hb

PARAMS = BeltParameters(Ee=400.0, Ev=25.0)

CURVES = [
    ("folds", PARAMS, (0.15, 0.35), dict(n_modes=4, harmonics=3)),
    ("stiff, 4 changes", BeltParameters(Ee=1000.0, Ev=25.0), (0.1, 0.4), dict(n_modes=4, harmonics=3)),
    ("printed forcing", BeltParameters(Ee=400.0, Ev=50.0, forcing_convention="printed"), (0.15, 0.35),
     dict(n_modes=4, harmonics=5)),
    ("undamped", BeltParameters(Ee=400.0, Ev=0.0), (0.15, 0.4), dict(n_modes=4, harmonics=3)),
    ("full basis", PARAMS, (0.2, 0.27), dict(n_modes=3, harmonics=3, basis="full")),
    ("hill", PARAMS, (0.2, 0.27), dict(n_modes=3, harmonics=3, stability="hill")),
]


def _both(params, span, kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", hb.ContinuationWarning)
        every = hb.continuation(params, span, stability_points="every", **kw)
        changes = hb.continuation(params, span, **kw)
    return every, changes


@pytest.mark.parametrize("name,params,span,kw", CURVES, ids=[c[0] for c in CURVES])
def test_flags_are_those_of_every_point(name, params, span, kw):
    """The same flags at every point, max |mu| where computed to a few ulps (other sets of orbits batched),
    every other array identical; fewer points computed on a damped belt, all of them on an undamped one."""
    every, changes = _both(params, span, kw)
    assert every.stability_points == "every" and changes.stability_points == "changes"
    np.testing.assert_array_equal(changes.stable, every.stable)
    done = ~np.isnan(changes.floquet_max)
    assert np.all(np.isfinite(every.floquet_max))
    assert np.max(np.abs(changes.floquet_max[done] - every.floquet_max[done])) < 1e-12
    for f in ("gamma", "midspan_amplitude", "residual", "tangent_gamma", "coefficients", "is_fold"):
        np.testing.assert_array_equal(getattr(changes, f), getattr(every, f))
    if params.Ev == 0:
        assert done.all()
    else:
        assert done.sum() < done.size
        assert done[every.is_fold].all()
    if name == "stiff, 4 changes":
        flips = np.flatnonzero(every.stable[1:] != every.stable[:-1])
        assert flips.size >= 4 and done[flips].all() and done[flips + 1].all()


def test_csv_says_where_floquet_max_was_computed(tmp_path):
    every, changes = _both(PARAMS, (0.2, 0.27), dict(n_modes=3, harmonics=3))
    changes.to_csv(tmp_path / "c.csv")
    every.to_csv(tmp_path / "e.csv")
    head = (tmp_path / "c.csv").read_text().splitlines()
    n = int(np.sum(~np.isnan(changes.floquet_max)))
    assert any(f"floquet_max computed at {n} of {changes.gamma.size} points" in line for line in head)
    assert not any("floquet_max computed" in line for line in (tmp_path / "e.csv").read_text().splitlines())
    # an undamped belt computes every point: the CSV of "every", byte for byte
    u_every, u_changes = _both(BeltParameters(Ee=400.0, Ev=0.0), (0.2, 0.27), dict(n_modes=3, harmonics=3))
    u_every.to_csv(tmp_path / "ue.csv")
    u_changes.to_csv(tmp_path / "uc.csv")
    assert (tmp_path / "ue.csv").read_bytes() == (tmp_path / "uc.csv").read_bytes()


def _sequence(fmax_true, branch=None, fold=None, sig=None):
    n = fmax_true.size
    sig = [(0, 1)] * n if sig is None else sig
    branch = np.zeros(n, int) if branch is None else branch
    fold = np.zeros(n, bool) if fold is None else fold
    calls = []

    def fmax_of(idx):
        calls.append(np.array(idx))
        return fmax_true[idx], [sig[i] for i in idx]

    f, st = hb.sampled_stability(fmax_of, branch, fold, np.ones(n), np.ones(n), 1.0 + 1e-6)
    return f, st, np.concatenate(calls)


def test_bisection_places_a_change_between_neighbours():
    """A change at point 13 of 40 with no indicator (no fold, no det change) and far from the unit circle at the
    checked points: the bisection finds it exactly (the flags without it would put the change at 16)."""
    fm = np.where(np.arange(40) < 13, 0.9, 1.1)
    f, st, called = _sequence(fm)
    np.testing.assert_array_equal(st, fm <= 1 + 1e-6)
    assert {12, 13} <= set(called.tolist()) and len(set(called.tolist())) < 15


def test_near_unit_point_checks_its_gap_and_branches_start_over():
    """A stable interval of one point (7) between unstable points close to the unit circle is found because
    the checked point 8 is near it; a second branch starts with its own first point."""
    fm = np.full(30, 1.0 + 5e-4)
    fm[7] = 0.9999
    fm[20:] = 0.5
    branch = np.r_[np.zeros(20, int), np.ones(10, int)]
    f, st, called = _sequence(fm, branch)
    np.testing.assert_array_equal(st, fm <= 1 + 1e-6)
    assert 20 in called and 29 in called
    far = np.full(30, 1.2)
    far[3] = 0.5                     # one stable point between unstable ones far from the circle: not seen
    assert not _sequence(far)[1][3]  # the limit of the rule (the every-K safeguard bounds such an interval)


def test_a_one_point_excursion_next_to_a_drop_is_checked():
    """A point above the circle between checked points below it with one signature (a collision of two multiplier
    pairs for one point, the partner's drop at the next point): the ends' change of max |mu| (0.012) exceeds their
    distance to the threshold (0.0024), so the middle is checked (the rule of STABILITY_STEP; missed before it)."""
    fm = np.full(17, 0.95)
    fm[6:9] = [0.9976, 1.0095, 0.9856]            # the values of the book-level curve of the next test
    f, st, called = _sequence(fm)
    np.testing.assert_array_equal(st, fm <= 1 + 1e-6)
    assert 7 in called and len(set(called.tolist())) < fm.size


def test_one_point_collision_of_a_damped_curve():
    """Ee = 800, Ev = 25, printed forcing, N = 8, H = 5: max |mu| = 1.0095 at one point (gamma = 0.3135) between
    0.9976 and 0.9856 with equal collision signatures; "changes" flagged it stable before the STABILITY_STEP rule."""
    every, changes = _both(BeltParameters(Ee=800.0, Ev=25.0, forcing_convention="printed"), (0.1, 0.4),
                           dict(n_modes=8, harmonics=5))
    k = np.flatnonzero((every.floquet_max > 1.005) & (np.abs(every.gamma - 0.3135) < 1e-3))
    assert k.size == 1 and every.floquet_max[k[0] - 1] < 1.0 and every.floquet_max[k[0] + 1] < 1.0
    assert not changes.stable[k[0]]
    np.testing.assert_array_equal(changes.stable, every.stable)


@pytest.mark.parametrize("kwargs,name", [(dict(stability_points="some"), "stability_points"),
                                         (dict(stability_points=8), "stability_points"),
                                         (dict(stability_points="every", basis="even"), "basis")])
def test_stability_points_is_validated(kwargs, name):
    with pytest.raises(ValueError, match=name):
        hb.continuation(PARAMS, (0.2, 0.27), n_modes=3, harmonics=1, **kwargs)


def test_follow_records_the_sign_of_det_and_validates_record_det():
    """det dR/dx of R = x^3 - x - g changes sign at both folds (x = +-1/sqrt(3)); not recorded: NaN."""
    def residual(x, g):
        return np.array([x[0] ** 3 - x[0] - g]), np.array([[3 * x[0] ** 2 - 1]]), np.array([-1.0])

    path = cont.follow(residual, [-1.5], -1.875, (-2.0, 2.0), record_det=True,
                       options=cont.ContinuationOptions(ds_max=0.05, g_scale=1.0))
    expect = np.sign(3 * path.x[:, 0] ** 2 - 1)
    ok = ~path.is_fold
    np.testing.assert_array_equal(path.det_sign[ok], expect[ok])
    assert path.is_fold.sum() == 2 and set(path.det_sign[ok]) == {-1.0, 1.0}
    generic = cont.ContinuationOptions(ds_max=0.1, g_scale=1.0)
    assert np.all(np.isnan(cont.follow(residual, [-1.5], -1.875, (-2.0, 2.0), options=generic).det_sign))
    with pytest.raises(ValueError, match="record_det"):
        cont.follow(residual, [-1.5], -1.875, (-2.0, 2.0), record_det=1, options=generic)
