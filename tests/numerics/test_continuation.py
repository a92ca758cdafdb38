"""beltvib.numerics.continuation: pseudo-arclength continuation on problems with known answers."""
import numpy as np
import pytest

from beltvib.numerics.continuation import ContinuationOptions, Path, follow, newton

FOLD_G = 2.0 / (3.0 * np.sqrt(3.0))   # x^3 - x + g = 0 folds at x = +-1/sqrt(3), g = -+2/(3 sqrt 3)
FOLD_X = 1.0 / np.sqrt(3.0)
#: steps for these problems of size 1 (the defaults are the harmonic balance's: ds_max 0.3, g_scale 0.1)
GENERIC = ContinuationOptions(ds_max=0.1, g_scale=1.0)


def cubic(x, g):
    return np.array([x[0] ** 3 - x[0] + g]), np.array([[3 * x[0] ** 2 - 1.0]]), np.array([1.0])


def circle(x, g):
    return np.array([x[0] ** 2 + g ** 2 - 1.0]), np.array([[2 * x[0]]]), np.array([2 * g])


def test_s_curve_two_folds_located():
    x0 = newton(cubic, [1.3], -1.0)[0]
    p = follow(cubic, x0, -1.0, (-1.0, 1.0), direction=+1,
               options=GENERIC.replace(fold_tol=1e-10))
    assert isinstance(p, Path) and p.converged and p.messages == () and p.status == "left_span"
    g_f, x_f = p.folds
    assert g_f.size == 2
    np.testing.assert_allclose(g_f, [FOLD_G, -FOLD_G], atol=1e-8)
    np.testing.assert_allclose(x_f[:, 0], [FOLD_X, -FOLD_X], atol=1e-8)
    # every point solves the equation, and the path ends on the far boundary on the lower branch
    assert np.max(np.abs(p.x[:, 0] ** 3 - p.x[:, 0] + p.g)) < 1e-9
    assert p.g[-1] == 1.0 and p.x[-1, 0] < -1.0
    # the g-component of the tangent changes sign exactly at the folds
    assert np.all(p.tangent[p.is_fold, -1] == pytest.approx(0.0, abs=1e-9))


def test_span_respected_and_direction():
    p = follow(cubic, [-1.3247], 1.0, (0.0, 1.0), direction=-1, options=GENERIC)
    assert p.converged
    assert np.all((p.g >= 0.0) & (p.g <= 1.0))
    assert p.g[0] == 1.0 and p.g[-1] == 0.0
    assert not p.is_fold.any()
    p2 = follow(cubic, [-1.3247], 1.0, (0.0, 1.0), direction=+1, options=GENERIC)
    assert p2.g.size == 1 or np.all(p2.g >= 1.0 - 1e-15)


def test_circle_closes_with_two_folds():
    p = follow(circle, [1.0], 0.0, (-2.0, 2.0),
               options=GENERIC.replace(ds=0.05, ds_max=0.2, fold_tol=1e-10))
    assert p.converged and p.status == "closed"
    g_f, x_f = p.folds
    np.testing.assert_allclose(np.sort(g_f), [-1.0, 1.0], atol=1e-8)
    np.testing.assert_allclose(x_f[:, 0], 0.0, atol=1e-4)
    np.testing.assert_allclose(p.x[:, 0] ** 2 + p.g ** 2, 1.0, atol=1e-9)


def test_blockwise_scale_changes_the_steps_not_the_curve():
    def two(x, g):      # x0 = g^2 (large), x1 = 1e-3 g (small)
        R = np.array([x[0] - 100 * g**2, x[1] - 1e-3 * g])
        return R, np.eye(2), np.array([-200 * g, -1e-3])

    a = follow(two, [1.0, 1e-4], 0.1, (0.1, 1.0), options=GENERIC)
    b = follow(two, [1.0, 1e-4], 0.1, (0.1, 1.0), scale=lambda x: np.maximum(np.abs(x), 1e-12), options=GENERIC)
    for p in (a, b):
        assert p.converged and p.g[-1] == 1.0
        np.testing.assert_allclose(p.x[:, 0], 100 * p.g**2, rtol=1e-9)
        np.testing.assert_allclose(p.x[:, 1], 1e-3 * p.g, rtol=1e-9)
    # unit scaling steps along the large unknown (arclength ~ 100); relative scaling takes few steps
    assert b.g.size < a.g.size


def test_failure_reported_not_raised():
    def blows_up(x, g):   # no solution for g > 0.5: the residual turns into NaN there
        bad = np.nan if g > 0.5 else 0.0
        return np.array([x[0] - g + bad]), np.array([[1.0]]), np.array([-1.0])

    p = follow(blows_up, [0.0], 0.0, (0.0, 1.0), options=GENERIC)
    assert not p.converged and p.status == "ds_min"
    assert len(p.messages) == 1 and "ds_min" in p.messages[0]
    assert 0.49 < p.g[-1] <= 0.5

    q = follow(cubic, [1.3247], -1.0, (-1.0, 1.0), options=GENERIC.replace(max_steps=3))
    assert not q.converged and q.status == "max_steps" and "max_steps" in q.messages[0]

    r = follow(lambda x, g: (np.array([x[0] ** 2 + 1.0]), np.array([[2 * x[0]]]), np.array([0.0])), [0.5], 0.0,
               (-1.0, 1.0), options=GENERIC)
    assert not r.converged and r.status == "start" and r.g.size == 0


def test_callback_stops():
    seen = []
    p = follow(cubic, [1.3247], -1.0, (-1.0, 1.0), callback=lambda x, g: seen.append(g) or len(seen) >= 3,
               options=GENERIC)
    assert p.converged and p.status == "callback" and len(seen) == 3 and p.g[-1] == seen[-1]


def test_newton():
    x, ok, its = newton(cubic, [2.0], 0.0)
    assert ok and its > 0 and abs(x[0] - 1.0) < 1e-10
    x, ok, its = newton(lambda x, g: (np.array([x[0] ** 2 + 1.0]), np.array([[2 * x[0]]]), np.array([0.0])),
                        [0.5], 0.0, max_iter=5)
    assert not ok


@pytest.mark.parametrize("kw", [dict(ds=0.5, ds_max=0.1), dict(max_angle=2.0), dict(max_steps=0), dict(tol=-1.0),
                                dict(h_omega=3.0), dict(on_failure="ignore"), dict(locate_folds=1), dict(ds="0.1")])
def test_invalid_options(kw):
    name = "ds" if "ds" in kw else next(iter(kw))
    with pytest.raises(ValueError, match=name):
        ContinuationOptions(**kw)


def test_invalid_follow_arguments():
    with pytest.raises(ValueError, match="direction"):
        follow(cubic, [1.3247], -1.0, (-1.0, 1.0), direction=0)
    with pytest.raises(ValueError, match="options"):
        follow(cubic, [1.3247], -1.0, (-1.0, 1.0), options={"ds": 0.1})


def test_options_are_frozen_and_replace_validates():
    o = ContinuationOptions()
    with pytest.raises(AttributeError):
        o.ds = 0.2
    assert o.replace(ds_max=0.05, ds=0.02).ds_max == 0.05
    with pytest.raises(ValueError, match="ds"):
        o.replace(ds_max=0.001)


def test_invalid_span_and_start():
    with pytest.raises(ValueError, match="g_span"):
        follow(cubic, [1.3], -1.0, (1.0, -1.0), options=GENERIC)
    with pytest.raises(ValueError, match="g0"):
        follow(cubic, [1.3], -2.0, (-1.0, 1.0), options=GENERIC)
    with pytest.raises(ValueError, match="x0"):
        follow(cubic, [np.nan], -1.0, (-1.0, 1.0), options=GENERIC)


def test_newton_iterate_is_newton_without_checks():
    """The public iteration returns the residual too, and is what newton() runs after its checks."""
    from beltvib.numerics.continuation import newton_iterate

    max_abs = lambda R, g: float(np.max(np.abs(R)))   # noqa: E731
    x, ok, its, res = newton_iterate(cubic, np.array([2.0]), 0.0, 1e-10, 30, max_abs)
    assert ok and its > 0 and res < 1e-10 and abs(x[0] - 1.0) < 1e-10
    assert np.array_equal(newton(cubic, [2.0], 0.0)[0], x)
    x, ok, its, res = newton_iterate(lambda x, g: (np.array([x[0] ** 2 + 1.0]), np.array([[2 * x[0]]]),
                                                   np.array([0.0])), np.array([0.5]), 0.0, 1e-10, 5, max_abs)
    assert not ok and res >= 1.0


def test_quadratic_predictor_same_curve_fewer_iterations():
    """predictor="quadratic": the points of the Euler predictor's path to the corrector's tolerance (the same
    arclength steps on a finely sampled curve), the folds the same, in fewer corrector iterations."""
    import beltvib.numerics.continuation as cont

    calls = {"n": 0}

    def counted(x, g):
        calls["n"] += 1
        return cubic(x, g)

    fine = GENERIC.replace(ds=0.01, ds_max=0.01, fold_tol=1e-10)
    out = {}
    for pred in cont.PREDICTORS:
        calls["n"] = 0
        out[pred] = (follow(counted, [1.3247], -1.0, (-1.0, 1.0), options=fine.replace(predictor=pred)), calls["n"])
    (e, n_e), (q, n_q) = out["euler"], out["quadratic"]
    assert e.converged and q.converged and e.g.size == q.g.size
    np.testing.assert_allclose(q.g, e.g, rtol=0, atol=1e-9)
    np.testing.assert_allclose(q.x, e.x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(q.folds[0], e.folds[0], rtol=0, atol=1e-12)
    assert n_q < 0.9 * n_e
    with pytest.raises(ValueError, match="predictor"):
        ContinuationOptions(predictor="secant")
