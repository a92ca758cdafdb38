"""The psi_k coordinate of a harmonic-balance orbit (beltvib.studies.projection) and of a profile
(beltvib.theory.bvp)."""
import numpy as np
import pytest

from beltvib import BeltParameters, mode_shape, omega, response
from beltvib.theory.bvp import modal_coordinate, profile_coordinate
from beltvib.model.excitation import excitation_frequency, forcing_shape
from beltvib.solvers.galerkin import sine_basis
from beltvib.solvers.harmonic_balance import continuation, periodic_state
from beltvib.model.modes import gauss_legendre
from beltvib.studies.projection import modal_amplitude, modal_coordinates


def _psi1_series(gamma, n_modes):
    """Sine-series coefficients b_j of psi_1 (eq. 24) and the harmonic-balance layout with a = b at h = 1."""
    xq, wq = gauss_legendre(400)
    b = (sine_basis(n_modes, xq) * wq[:, None]).T @ mode_shape(1, gamma, xq)
    X = np.zeros((5, n_modes))
    X[1], X[2] = 2.0 * b.real, -2.0 * b.imag          # q = (X_c - i X_s)/2 e^{i theta} + cc = b e^{i theta} + cc
    return X


def test_a_pure_mode_has_coordinate_one_on_itself_and_zero_elsewhere():
    g = 0.2
    r1 = g / float(omega(1, g))                         # Omega = omega_1: the state is the eigenvector phi_1
    X = _psi1_series(g, 96)
    assert modal_coordinates(X, g, r1, n=1) == pytest.approx(1.0, abs=1e-6)
    for n in (-1, 2, -2, 3):
        assert abs(modal_coordinates(X, g, r1, n=n)) < 1e-6
    # the conjugate layout (X_s with the wrong sign) is conj(psi_1), another state: its coordinate is not 1
    Xc = X.copy()
    Xc[2] *= -1
    assert abs(modal_coordinates(Xc, g, r1, n=1) - 1.0) > 0.1
    # the other harmonic of the layout is empty
    assert abs(modal_coordinates(X, g, r1, n=1, h=2)) == 0.0
    w1 = float(omega(1, g))
    assert profile_coordinate(lambda x: mode_shape(1, g, x), w1, g, 1) == pytest.approx(1.0, abs=1e-12)
    assert abs(profile_coordinate(lambda x: mode_shape(1, g, x), w1, g, -1)) < 1e-12


@pytest.mark.parametrize("conv", ["derived", "printed"])
def test_linear_belt_matches_the_single_mode_amplitude_and_the_exact_coordinate(conv):
    """For a linear belt first-order multiple scales keeps the exact psi_1 coordinate (bvp.modal_coordinate):
    the harmonic-balance orbit's coordinate agrees with both, modulus and phase."""
    p = BeltParameters(Ee=0.0, Ev=0.0, forcing_convention=conv)
    for g in (0.12, 0.3):
        st = periodic_state(p, g, n_modes=48, harmonics=1)
        c = modal_coordinates(st.coefficients, g, p.r1, n=1)
        W = float(excitation_frequency(g, p.r1))
        exact = modal_coordinate(lambda x: forcing_shape(x, g, p.e1, p.r1, conv), W, g, 1)
        assert abs(c - exact) < 1e-4 * abs(exact)
        alpha = float(np.nanmax(response(p, [g]).amplitude[0]))
        assert 2.0 * abs(c) == pytest.approx(alpha, rel=1e-4)


def test_modal_amplitude_of_a_curve_is_vectorised_and_below_the_midspan_of_the_nonlinear_orbit():
    p = BeltParameters(Ee=400.0, Ev=25.0)
    c = continuation(p, (0.2, 0.26), n_modes=4, harmonics=3)
    a = modal_amplitude(c)
    assert a.shape == c.gamma.shape
    one = [2.0 * abs(modal_coordinates(c.coefficients[i], c.gamma[i], p.r1)) for i in (0, c.gamma.size // 2)]
    assert np.allclose(one, a[[0, c.gamma.size // 2]], rtol=1e-12)
    # midspan = sqrt(2) alpha for a pure psi_1 state; the orbit's other content makes them differ, but not by much
    assert np.all(np.abs(c.midspan_amplitude / (np.sqrt(2.0) * a) - 1.0) < 0.3)


@pytest.mark.parametrize("kwargs, name", [
    (dict(coefficients=np.zeros((4, 3)), gamma=0.2, r1=0.07), "coefficients"),
    (dict(coefficients=np.zeros((3, 3)), gamma=[0.2, 0.3], r1=0.07), "gamma"),
    (dict(coefficients=np.zeros((3, 3)), gamma=0.2, r1=-1.0), "r1"),
    (dict(coefficients=np.zeros((3, 3)), gamma=0.2, r1=0.07, n=0), "n"),
    (dict(coefficients=np.zeros((3, 3)), gamma=0.2, r1=0.07, h=2), "h"),
])
def test_modal_coordinates_rejects_bad_input(kwargs, name):
    with pytest.raises(ValueError, match=name):
        modal_coordinates(**kwargs)


def test_modal_amplitude_and_profile_coordinate_reject_bad_input():
    with pytest.raises(ValueError, match="curve"):
        modal_amplitude(object())
    with pytest.raises(ValueError, match="w"):
        profile_coordinate(np.zeros(3), 1.0, 0.2, 1)
    with pytest.raises(ValueError, match="w"):
        profile_coordinate(lambda x: np.zeros(2), 1.0, 0.2, 1)


def test_within_splits_branches_that_leave_the_interval_and_moves_the_peak_with_the_end():
    from beltvib.studies.projection import within
    from beltvib.numerics.readout import peak
    g = np.array([0.1, 0.2, 0.3, 0.4, 0.35, 0.25, 0.15])          # one branch out to 0.4 and back
    a = np.array([1.0, 2.0, 3.0, 9.0, 4.0, 5.0, 6.0])
    c = within([(g, a, np.ones(g.size, bool))], 0.1, 0.32)
    assert c.span == (0.1, 0.32)
    assert set(c.gamma) == {0.1, 0.2, 0.3, 0.25, 0.15}
    assert c.n_branches == 2                                       # the point 0.4 and 0.35 cut it in two
    p = peak(c)
    assert p.value >= 6.0 and p.gamma < 0.32                       # not the 9.0 at 0.4, which is outside
    assert peak([(g, a, np.ones(g.size, bool))]).value == 9.0
    with pytest.raises(ValueError, match="lo/hi"):
        within(c, 0.3, 0.2)


def test_modal_branches_carry_alpha_and_the_curves_stability():
    from beltvib.studies.projection import modal_branches
    c = continuation(BeltParameters(Ee=400.0, Ev=25.0), (0.2, 0.26), n_modes=4, harmonics=3)
    b = modal_branches(c)
    assert np.array_equal(b.amplitude, modal_amplitude(c))
    assert np.array_equal(b.stable, c.stable) and np.array_equal(b.gamma, c.gamma)


def test_within_can_infer_the_stability_of_the_cut_branches():
    """An S-shaped resonance beside a small loop: inferred on the cut branches the S has its two folds' pair."""
    from beltvib.studies.projection import within
    from beltvib.numerics.readout import fold_pair
    # a loop near 0.15 (two folds), then the S of a hardening resonance: lower fold 0.24, upper fold 0.26
    g = np.concatenate([np.linspace(0.1, 0.15, 6), np.linspace(0.15, 0.149, 3)[1:], np.linspace(0.149, 0.26, 12)[1:],
                        np.linspace(0.26, 0.24, 5)[1:], np.linspace(0.24, 0.4, 9)[1:]])
    a = np.concatenate([np.linspace(0.1, 0.2, 6), [0.21, 0.22], np.linspace(0.22, 1.0, 12)[1:],
                        np.linspace(1.0, 0.3, 5)[1:], np.linspace(0.3, 0.1, 9)[1:]])
    cut = within([(g, a)], 0.2, 0.4, stable="infer")
    fp = fold_pair(cut)
    assert fp.lower == pytest.approx(0.24, abs=0.006) and fp.upper == pytest.approx(0.26, abs=0.006)   # parabola fits
    assert fp.n_folds == 2                                         # the loop is outside
    assert cut.span == (0.2, 0.4)
    with pytest.raises(ValueError, match="stable"):
        within([(g, a)], 0.2, 0.4, stable="yes")
