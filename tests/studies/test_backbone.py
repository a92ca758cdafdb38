import numpy as np
import pytest

from beltvib import BeltParameters
from beltvib.model.modes import omega
from beltvib.studies import backbone
from beltvib.theory import multimode

R1 = 0.0733


def test_detuning_speed_inverts_the_fractional_detuning():
    mu = np.array([-0.5, 0.0, 0.02, 0.3, 1.0])
    g = backbone.detuning_speed(mu, R1)
    np.testing.assert_allclose(backbone.fractional_detuning(g, R1), mu, atol=1e-12)
    # mu = 1: the excitation at omega_2 = 2 omega_1 of the string
    assert abs(backbone.detuning_speed(1.0, R1) / R1 - omega(2, backbone.detuning_speed(1.0, R1))) < 1e-10
    assert backbone.detuning_speed(0.0, R1, k=2) > backbone.detuning_speed(0.0, R1)


def test_linearization_error_and_its_goal_detuning():
    assert backbone.linearization_error(0.0) == 0.0
    # first order: (omega - Omega)(omega + Omega) replaced by 2 omega (omega - Omega); a^2 scales with it
    w, mu = 2.0, 0.4
    assert abs(backbone.linearization_error(mu) - (np.sqrt(2 * w / (w + w * (1 + mu))) - 1)) < 1e-14
    m = backbone.largest_goal_detuning(0.02)
    assert abs(backbone.linearization_error(m) + 0.02) < 1e-12
    assert abs(backbone.linearization_error(1.01 * m)) > 0.02 > abs(backbone.linearization_error(0.99 * m))


@pytest.mark.parametrize("call, name", [
    (lambda: backbone.detuning_speed(-1.0, R1), "mu"),
    (lambda: backbone.detuning_speed(0.1, 0.0), "r1"),
    (lambda: backbone.detuning_speed(0.1, R1, k=0), "k"),
    (lambda: backbone.fractional_detuning(1.2, R1), "gamma"),
    (lambda: backbone.largest_goal_detuning(1.5), "goal"),
    (lambda: backbone.linearization_error(float("nan")), "mu"),
    (lambda: backbone.follow_branch(BeltParameters(Ee=400.0, Ev=0.0), [], np.zeros((7, 4)), 4, 3), "gammas"),
    (lambda: backbone.follow_branch(BeltParameters(Ee=400.0, Ev=0.0), [0.3], np.zeros((7, 4)), 4, 3, max_change=1.5),
     "max_change"),
])
def test_bad_input_names_the_parameter(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def test_follow_branch_stays_on_the_backbone_and_stops_at_a_jump():
    p = BeltParameters(Ee=400.0, Ev=0.0)
    g0 = backbone.detuning_speed(0.05, p.r1)
    s = multimode.steady_states(p, g0, M=1)
    i = int(np.argmax(s.midspan_amplitude))
    x0 = multimode.sine_coefficients(s.modes, s.B[i], g0, 6, 3)
    gam = backbone.detuning_speed(np.geomspace(0.05, 0.1, 6), p.r1)
    a = backbone.follow_branch(p, gam, x0, 6, 3)
    assert np.all(np.isfinite(a)) and np.all(np.diff(a) > 0)     # the backbone rises with the detuning
    assert abs(a[0] / s.midspan_amplitude[i] - 1) < 0.05          # and starts on the multi-mode state
    # a change larger than max_change between two speeds ends the branch: NaN from there on
    b = backbone.follow_branch(p, gam, x0, 6, 3, max_change=0.5 * float(np.min(np.diff(a) / a[:-1])))
    assert b[0] == a[0] and np.all(np.isnan(b[1:]))


def test_sine_coefficients_invert_modal_content(hb_from_multimode):
    p = BeltParameters(Ee=400.0, Ev=25.0, e1=0.00083 * 0.01)
    g = 0.2232
    s = multimode.steady_states(p, g, M=1)
    X = multimode.sine_coefficients(s.modes, s.B[0], g, 24, 3)
    from beltvib.solvers.harmonic_balance import PeriodicState  # noqa: F401  (the layout of a state)
    st = hb_from_multimode(p, g, s.modes, s.B[0], 24, 3)
    import dataclasses
    built = multimode.modal_content(dataclasses.replace(st, coefficients=X), M=1)
    np.testing.assert_allclose(built.B, s.B[0], rtol=2e-4)
    # modes beyond H are left out; a wrong mode set is refused
    X1 = multimode.sine_coefficients(s.modes, s.B[0], g, 24, 1)
    assert X1.shape == (3, 24) and np.allclose(X1[1:], X[1:3])
    with pytest.raises(ValueError, match="modes"):
        multimode.sine_coefficients([2], [1.0], g, 8, 3)
    with pytest.raises(ValueError, match="B"):
        multimode.sine_coefficients(s.modes, s.B[0][:1], g, 8, 3)
