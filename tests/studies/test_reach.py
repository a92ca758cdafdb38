"""beltvib.studies.reach: the slope fit, the reach read-outs, input validation, and one cheap real check."""
import numpy as np
import pytest

from beltvib import BeltParameters
from beltvib.model.modes import omega
from beltvib.studies import reach


# ------------------------------------------------------------------------------------------- constructed data
def test_fit_slope_recovers_constructed_power_laws():
    s = np.array([1.0, 0.3, 0.1, 0.03])
    for p, a in ((2 / 3, 0.04), (4 / 3, 2e-3), (1.0, 1.0)):
        fit = reach.fit_slope(s, -a * s**p)          # signed errors: the magnitude is fitted
        assert fit.slope == pytest.approx(p, abs=1e-12)
        assert fit.amplitude == pytest.approx(a, rel=1e-12)
        assert fit.n == 4 and fit.residual < 1e-12
        assert fit(0.5) == pytest.approx(a * 0.5**p, rel=1e-12)


def test_fit_slope_leaves_out_unused_points():
    s = np.array([1.0, 0.25, 0.0625])
    e = 0.01 * s ** (4 / 3)
    e_bad = e.copy()
    e_bad[-1] = 1e-3                                   # an unresolved floor at the smallest scale
    assert reach.fit_slope(s, e_bad).slope < 1.0       # fitted with it: the wrong exponent ...
    fit = reach.fit_slope(s, e_bad, use=np.array([True, True, False]))
    assert fit.slope == pytest.approx(4 / 3, abs=1e-12) and fit.n == 2   # ... left out: the right one


def test_scaled_speed_detuning():
    r1 = BeltParameters.R1_PAPER
    for d, s in ((-0.1, 1.0), (0.5, 0.25), (0.0, 0.01)):
        g = reach.scaled_speed(d, s, r1)
        assert (g / r1) / float(omega(1, g)) - 1 == pytest.approx(d * s ** (2 / 3), abs=1e-12)
    # the detuning scales with the forcing: s -> s/8 quarters it
    g1, g8 = reach.scaled_speed(0.4, 1.0, r1), reach.scaled_speed(0.4, 0.125, r1)
    w1 = (g1 / r1) / float(omega(1, g1)) - 1
    w8 = (g8 / r1) / float(omega(1, g8)) - 1
    assert w8 / w1 == pytest.approx(0.25, rel=1e-12)


def test_largest_meeting_and_crossing():
    assert reach.largest_meeting([1.0, 0.25, 0.0625], np.array([False, True, True])) == 0.25
    assert reach.largest_meeting([0.0625, 1.0, 0.25], np.array([True, True, True])) == 1.0
    # a scale that fails below one that meets: the reach stops below the failure
    assert reach.largest_meeting([1.0, 0.25, 0.0625], np.array([True, False, True])) == 0.0625
    assert np.isnan(reach.largest_meeting([1.0, 0.25], np.array([False, False])))
    assert np.isnan(reach.largest_meeting([1.0, 0.25], np.array([True, False])))
    # 4 % at s = 1 falling like s^(2/3) reaches 1 % at s = (1/4)^(3/2) = 1/8
    assert reach.crossing_scale(1.0, -0.04, 0.01, 2 / 3) == pytest.approx(0.125, rel=1e-12)


# ------------------------------------------------------------------------------------------- validation
@pytest.mark.parametrize("call, name", [
    (lambda: reach.fit_slope([1.0], [0.1]), "scales"),
    (lambda: reach.fit_slope([1.0, -0.5], [0.1, 0.05]), "scales"),
    (lambda: reach.fit_slope([1.0, 0.5], [0.1]), "errors"),
    (lambda: reach.fit_slope([1.0, 0.5], [0.1, 0.0]), "errors"),
    (lambda: reach.fit_slope([1.0, 0.5], [0.1, np.nan]), "errors"),
    (lambda: reach.fit_slope([1.0, 0.5], [0.1, 0.05], use=[1, 1]), "use"),
    (lambda: reach.fit_slope([1.0, 0.5], [0.1, 0.05], use=np.array([True, False])), "use"),
    (lambda: reach.scaled_speed(1.5, 1.0, 0.0733), "delta"),
    (lambda: reach.scaled_speed(0.1, 0.0, 0.0733), "scale"),
    (lambda: reach.scaled_speed(0.1, 1.0, -1.0), "r1"),
    (lambda: reach.scaled_speed("0.1", 1.0, 0.0733), "delta"),
    (lambda: reach.largest_meeting([1.0, 1.0], np.array([True, True])), "scales"),
    (lambda: reach.largest_meeting([1.0, 0.5], [1, 0]), "met"),
    (lambda: reach.crossing_scale(1.0, 0.0, 0.01, 2 / 3), "error"),
    (lambda: reach.crossing_scale(1.0, 0.1, -0.01, 2 / 3), "limit"),
    (lambda: reach.crossing_scale(1.0, 0.1, 0.01, 0.0), "slope"),
    (lambda: reach.point_comparison(BeltParameters.paper(400.0, 25.0), 0.2, hb_levels=((16, 7),)), "hb_levels"),
    (lambda: reach.point_comparison(BeltParameters.paper(400.0, 25.0), 0.2, hb_levels=((16, 6), (24, 9))),
     "hb_levels H"),
    (lambda: reach.point_comparison(BeltParameters.paper(400.0, 25.0), 0.2, hb_rtol=0.5), "hb_rtol"),
    (lambda: reach.point_comparison(BeltParameters.paper(400.0, 25.0), 0.2, M_levels=(3, 2)), "M_levels"),
    (lambda: reach.point_comparison(BeltParameters.paper(400.0, 25.0), 1.0), "gamma"),
])
def test_validation_names_parameter_value_and_range(call, name):
    with pytest.raises(ValueError) as e:
        call()
    msg = str(e.value)
    assert msg.startswith(name + " ") and "allowed" in msg


def test_point_comparison_rejects_multivalued_speed():
    # between the folds of Fig. 4's E_v = 25 curve (derived forcing) order 1 has three states
    p = BeltParameters.paper(400.0, 25.0)
    with pytest.raises(ValueError, match="gamma = .* one steady state"):
        reach.point_comparison(p, 0.238, hb_levels=((12, 5), (16, 7)), M_levels=(1, 2))


# ------------------------------------------------------------------------------------------- a real check
def test_order1_error_falls_like_two_thirds():
    """Order 1 against converged HB below the resonance (delta = -0.1): from s = 1 to s = 1/4 the error of the
    midspan amplitude falls by 4^(2/3) = 2.52 (accepted: an exponent within 0.1 of 2/3); order 2's falls faster."""
    r1 = BeltParameters.R1_PAPER
    errs1, errs2 = [], []
    for s in (1.0, 0.25):
        p = BeltParameters.paper(400.0, 25.0, e1=BeltParameters.E1_PAPER * s)
        pc = reach.point_comparison(p, reach.scaled_speed(-0.1, s, r1), hb_levels=((24, 9), (32, 11)),
                                    M_levels=(2, 3))
        assert pc.hb_converged and pc.n_states == 1
        errs1.append(pc.errors()["order1"])
        errs2.append(pc.errors()["order2"])
    p1 = reach.fit_slope([1.0, 0.25], errs1).slope
    p2 = reach.fit_slope([1.0, 0.25], errs2).slope
    assert abs(p1 - 2 / 3) < 0.1
    assert p2 > p1 + 0.3


def test_order1_with_v1_not_fed_back():
    """w1_v1 is v_0 + v_1 at order 1's own state: that state solves the order-2 flow with its feedback switched off
    (blend 0, the Kelvin rates at omega_k as in (28')) and not with it on; w1_v1 is the midspan of that flow there,
    and differs from order 1's w and from order 2's (which moves the state)."""
    from beltvib.theory import multimode

    p = BeltParameters.paper(400.0, 25.0)
    g = reach.scaled_speed(-0.1, 1.0, BeltParameters.R1_PAPER)
    pc = reach.point_comparison(p, g, hb_levels=((12, 7), (16, 9)), hb_rtol=1e-2, M_levels=(2, 3), M_rtol=1e-2)
    s1 = multimode.steady_states(p, g, M=pc.M)
    flow = multimode.SecondOrderFlow(p, 1, pc.M, "full", "derived")
    F_on = flow.evaluate(s1.B[:1], g)[0]
    flow.blend = 0.0
    F_off, _ = flow.evaluate(s1.B[:1], g, rate_frequency=omega(1, g))
    assert np.max(np.abs(F_off)) < 1e-10 * np.max(np.abs(F_on)) + 1e-14 and np.max(np.abs(F_on)) > 1e-9
    x = np.concatenate([s1.B[0].real, s1.B[0].imag])[None]
    assert pc.w1_v1 == pytest.approx(float(flow.midspan(x, np.array([g]))[0]), rel=1e-12)
    assert abs(pc.w1_v1 / pc.w1 - 1) > 1e-3 and abs(pc.w1_v1 / pc.w2 - 1) > 1e-5
    assert pc.errors()["order1_v1"] == pytest.approx(pc.w1_v1 / pc.hb_w - 1, rel=1e-14)
