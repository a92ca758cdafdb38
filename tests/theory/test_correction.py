"""First-order correction v_1 (eqs. 66-72): modal sums against the direct boundary-value solve.

Independent routes: a manufactured solution, scipy's solve_bvp, the closed-form variation of
parameters (direct_response), the state-space modal sum (modal_response), a time-sampled N(v_0)
for the harmonics f_1, f_2, and quadrature of the state-space inner products.
"""
import io

import numpy as np
import pytest
from scipy.integrate import solve_bvp

from beltvib import BeltParameters, response
from beltvib.theory.coefficients import coefficients
from beltvib.theory.correction import (denominators, direct_response, f1, f2_parts, first_order_correction, h1,
                                h2_parts, modal_response, modal_weight, nonlinear_forcing, resonant_projection,
                                signed_frequency, signed_mode)
from beltvib.model.modes import gauss_legendre, inner, mode_shape, omega

XI = np.linspace(0.0, 1.0, 41)
PARAMS = BeltParameters(Ee=400.0, Ev=25.0)


def _rel(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def _generic(x):
    """A smooth complex forcing that does not vanish at the ends (slowest modal convergence)."""
    return (x - 0.3j) * np.exp(2j * x) + 0.5 * np.cos(3.0 * x)


# --- the direct solve -----------------------------------------------------------------------------

@pytest.mark.parametrize("gamma, W", [(0.0, 2.0), (0.3, 0.0), (0.55, 7.3), (0.22, -4.1)])
def test_direct_solve_reproduces_a_manufactured_solution(gamma, W):
    kappa = 2.5
    u = lambda x: x * (1 - x) * np.exp(1j * kappa * x)  # noqa: E731
    du = lambda x: ((1 - 2 * x) + 1j * kappa * x * (1 - x)) * np.exp(1j * kappa * x)  # noqa: E731
    ddu = lambda x: (-2 + 2j * kappa * (1 - 2 * x) - kappa**2 * x * (1 - x)) * np.exp(1j * kappa * x)  # noqa: E731
    g = lambda x: (gamma**2 - 1) * ddu(x) + 2j * W * gamma * du(x) - W**2 * u(x)  # noqa: E731
    assert np.max(np.abs(direct_response(g, W, gamma, XI) - u(XI))) < 1e-13


def test_direct_solve_agrees_with_solve_bvp():
    gamma, W = 0.4, 5.0

    def fun(x, y):
        w, wp = y[0] + 1j * y[1], y[2] + 1j * y[3]
        wpp = (_generic(x) - 2j * W * gamma * wp + W**2 * w) / (gamma**2 - 1)
        return np.vstack([y[2], y[3], wpp.real, wpp.imag])

    mesh = np.linspace(0, 1, 60)
    sol = solve_bvp(fun, lambda a, b: np.array([a[0], a[1], b[0], b[1]]), mesh, np.zeros((4, mesh.size)),
                    tol=1e-10, max_nodes=20000)
    assert sol.status == 0
    ref = sol.sol(XI)[0] + 1j * sol.sol(XI)[1]
    assert _rel(direct_response(_generic, W, gamma, XI), ref) < 1e-7


def test_direct_solve_at_an_eigenfrequency_needs_orthogonality():
    gamma = 0.3
    with pytest.raises(ValueError, match="psi_2"):
        direct_response(_generic, float(omega(2, gamma)), gamma, XI)


# --- the modal sum --------------------------------------------------------------------------------

@pytest.mark.parametrize("gamma", [0.0, 0.22, 0.6])
@pytest.mark.parametrize("k, factor", [(1, 0.5), (1, 1.5), (2, 2.25), (2, -1.3)])
def test_modal_sum_matches_direct_solve_away_from_the_spectrum(gamma, k, factor):
    W = factor * float(omega(k, gamma))  # between eigenfrequencies (negative: the conjugate branch)
    modal = modal_response(_generic, W, gamma, XI, n_modes=64)
    assert _rel(modal, direct_response(_generic, W, gamma, XI)) < 1e-3


def test_modal_sum_converges_in_the_number_of_modes():
    gamma, W = 0.25, 4.4
    direct = direct_response(_generic, W, gamma, XI)
    errors = [_rel(modal_response(_generic, W, gamma, XI, n_modes=n), direct) for n in (8, 16, 32, 64)]
    assert all(b < a for a, b in zip(errors, errors[1:]))
    assert errors[0] / errors[-1] > 30          # at least ~ N^-1.6 overall (N^-2 expected)
    assert errors[-1] < 1e-4


def test_printed_normalization_does_not_converge_to_the_solution():
    gamma, W = 0.25, 4.4
    direct = direct_response(_generic, W, gamma, XI)
    for n in (16, 64):
        assert _rel(modal_response(_generic, W, gamma, XI, n_modes=n, normalization="printed"), direct) > 1.0


def test_modal_sum_raises_on_a_vanishing_denominator():
    with pytest.raises(ValueError, match="omega_n"):
        modal_response(_generic, float(omega(3, 0.2)), 0.2, XI, n_modes=8)


# --- the state-space eigenvectors -----------------------------------------------------------------

@pytest.mark.parametrize("gamma", [0.0, 0.35, 0.8])
def test_state_space_biorthogonality_and_normalization(gamma):
    xi, w = gauss_legendre(200)
    idx = [1, 2, 3, -1, -2, -3]
    psi = {n: signed_mode(n, gamma, xi) for n in idx}
    ddpsi = {n: signed_mode(n, gamma, xi, derivative=2) for n in idx}
    for m in idx:
        # the eigenvalue problem for signed indices
        om = float(signed_frequency(m, gamma))
        residual = -om**2 * psi[m] + 2j * om * gamma * signed_mode(m, gamma, xi, 1) + (gamma**2 - 1) * ddpsi[m]
        assert np.max(np.abs(residual)) < 1e-9 * om**2
        for n in idx:
            a = (float(signed_frequency(m, gamma)) * float(signed_frequency(n, gamma)) * inner(psi[m], psi[n], w)
                 + (gamma**2 - 1) * inner(ddpsi[m], psi[n], w))   # <A phi_m, phi_n>
            expected = float(signed_frequency(n, gamma) * modal_weight(n, gamma)) if m == n else 0.0
            assert abs(a - expected) < 1e-9 * (m * m + n * n) * 10
    for n in idx:  # s_n = 2 omega_n <psi, psi> - i <G psi, psi> = 2 n pi
        s_quad = 2 * float(signed_frequency(n, gamma)) * inner(psi[n], psi[n], w) \
            - 1j * inner(2 * gamma * signed_mode(n, gamma, xi, 1), psi[n], w)
        assert abs(s_quad - float(modal_weight(n, gamma))) < 1e-10
        assert abs(float(modal_weight(n, gamma)) - 2 * n * np.pi) < 1e-12


@pytest.mark.parametrize("gamma", [0.0, 0.4])
def test_completeness_identities(gamma):
    """sum <g, psi_n> psi_n / s_n = 0 and sum <g, psi_n> psi_n = 2 g / (1 - gamma^2) over n = +-1, +-2, ...

    Both follow from expanding the state vector [g, 0] in the phi_n (A-orthogonality).
    """
    g = lambda x: x * (1 - x) * np.exp(2j * x)  # noqa: E731  (vanishes at the ends: faster decay)
    xi, w = gauss_legendre(400)
    gx = g(xi)
    errors = []
    for n_modes in (30, 60):
        zero = np.zeros(XI.shape, complex)
        full = np.zeros(XI.shape, complex)
        for n in [j for m in range(1, n_modes + 1) for j in (m, -m)]:
            term = inner(gx, signed_mode(n, gamma, xi), w) * signed_mode(n, gamma, XI)
            zero += term / float(modal_weight(n, gamma))
            full += term
        assert np.max(np.abs(zero)) < 1e-4 * np.max(np.abs(g(XI)))
        errors.append(_rel(full, 2 * g(XI) / (1 - gamma**2)))
    assert errors[1] < errors[0] / 1.5 and errors[1] < 5e-3


# --- the denominators of (71)-(72) against the spectrum -------------------------------------------

@pytest.mark.parametrize("gamma", [0.0, 0.13, 0.22, 0.39, 0.7])
@pytest.mark.parametrize("k", [1, 2, 3])
def test_denominators_vanish_exactly_at_n_equal_3k_and_k(gamma, k):
    d = denominators(k, gamma, n_modes=12)
    assert list(d.n[d.singular_h1]) == [3 * k]
    assert list(d.n[d.singular_h2]) == [k]
    regular = ~d.singular_h1
    assert np.min(np.abs(d.printed_h1[regular])) > 0.05
    assert np.min(np.abs(d.corrected_h1[regular])) > 1.0
    # the corrected denominator is the printed one times <A phi_n, phi_n> = omega_n s_n
    np.testing.assert_allclose(d.corrected_h1, d.printed_h1 * d.omega_n * 2 * np.pi * d.n, rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("gamma", [0.0, 0.22, 0.5, 0.9])
@pytest.mark.parametrize("k", [1, 2])
def test_resonant_projection_never_vanishes_in_the_full_model(gamma, k):
    """<f_1, psi_3k> = -(3/4)(k pi)^4 (1 + 6 gamma^2 + gamma^4)(Ee + 2 i omega_k Ev) (derived by hand)."""
    closed = (-0.75 * (k * np.pi) ** 4 * (1 + 6 * gamma**2 + gamma**4)
              * (PARAMS.Ee + 2j * float(omega(k, gamma)) * PARAMS.Ev))
    assert abs(resonant_projection(PARAMS, gamma, k) - closed) < 1e-10 * abs(closed)


def test_resonant_projection_of_the_quasi_static_model():
    """Quasi-static: f_1 ~ psi_k'' int psi_k'^2; orthogonal to psi_3k at gamma = 0 and where sin(k pi gamma) = 0."""
    full = abs(resonant_projection(PARAMS, 0.22, 1))
    assert abs(resonant_projection(PARAMS, 0.22, 1, model="quasi-static")) > 1e-2 * full
    assert abs(resonant_projection(PARAMS, 0.0, 1, model="quasi-static")) < 1e-12 * full
    assert abs(resonant_projection(PARAMS, 0.5, 2, model="quasi-static")) < 1e-12 * full


# --- the forcing f_1, f_2 against a time-sampled N(v_0) -------------------------------------------

def _sampled_harmonics(k, gamma, A, model, n_t=16):
    """Harmonics 1 and 3 of N(v_0) from samples over one period (the Kelvin law written out, no projection)."""
    Ee, Ev = PARAMS.Ee, PARAMS.Ev
    w = float(omega(k, gamma))
    t = np.arange(n_t) * 2 * np.pi / w / n_t
    e = np.exp(1j * w * t)[:, None]

    def field(d):
        z = mode_shape(k, gamma, XI, d)[None, :] * A * e
        return 2 * z.real, 2 * (1j * w * z).real   # v^(d) and its time derivative

    (vx, vxt), (vxx, vxxt) = field(1), field(2)
    if model == "full":   # N = 3/2 Ee vx^2 vxx + Ev vx vxt vxx + Ev vx d/dt(vx vxx)
        n = 1.5 * Ee * vx**2 * vxx + Ev * vx * vxt * vxx + Ev * vx * (vxt * vxx + vx * vxxt)
    else:                 # N = (Ee + Ev d/dt)(1/2 int vx^2) vxx
        xq, wq = gauss_legendre(96)
        zq = mode_shape(k, gamma, xq, 1)[None, :] * A * e
        vq, vqt = 2 * zq.real, 2 * (1j * w * zq).real
        n = (Ee * 0.5 * np.sum(vq**2 * wq, axis=1) + Ev * np.sum(vq * vqt * wq, axis=1))[:, None] * vxx
    c = np.fft.fft(n, axis=0) / n_t
    return c[1], c[3]


@pytest.mark.parametrize("model", ["full", "quasi-static"])
@pytest.mark.parametrize("gamma", [0.1, 0.45])
def test_f1_and_nonlinear_part_of_f2_match_the_sampled_nonlinearity(model, gamma):
    k, A = 1, 0.03 * np.exp(0.7j)
    first, third = _sampled_harmonics(k, gamma, A, model)
    n3, n1 = nonlinear_forcing(k, gamma, XI, PARAMS.Ee, PARAMS.Ev, model=model)
    assert _rel(n3 * A**3, third) < 1e-12
    assert _rel(n1 * A**2 * np.conj(A), first) < 1e-12
    np.testing.assert_array_equal(f1(PARAMS, gamma, XI, k, model), n3)


@pytest.mark.parametrize("model, viscous",
                         [("full", "derived"), ("quasi-static", "derived"), ("quasi-static", "paper")])
def test_f2_parts_satisfy_the_solvability_condition(model, viscous):
    gamma, k = 0.3, 2
    xi, w = gauss_legendre(160)
    ff, fn = f2_parts(PARAMS, gamma, xi, k, model, viscous)
    psi = mode_shape(k, gamma, xi)
    for part in (ff, fn):
        assert abs(inner(part, psi, w)) < 1e-10 * np.sqrt(np.sum(np.abs(part) ** 2 * w))
    # and the projection of the non-linear part is the core's m_2k (one source of truth)
    co = coefficients(k, gamma, model=model, viscous=viscous)
    n1 = nonlinear_forcing(k, gamma, xi, PARAMS.Ee, PARAMS.Ev, model, viscous)[1]
    expected = 3 * PARAMS.Ee * float(co.m2k) + 2j * float(co.omega) * PARAMS.Ev * float(co.m2k_viscous)
    assert abs(inner(n1, psi, w) - expected) < 1e-10 * abs(expected)


# --- h_1, h_2: modal against direct ---------------------------------------------------------------

@pytest.mark.parametrize("gamma, k", [(0.22, 1), (0.39, 2)])
def test_h1_h2_modal_sums_match_the_direct_solve(gamma, k):
    direct = [h1(PARAMS, gamma, XI, k, method="direct"), *h2_parts(PARAMS, gamma, XI, k, method="direct")]
    modal = [h1(PARAMS, gamma, XI, k, n_modes=48), *h2_parts(PARAMS, gamma, XI, k, n_modes=48)]
    for m, d in zip(modal, direct):
        assert _rel(m, d) < 2e-3
    forced_d = h1(PARAMS, gamma, XI, k, method="direct", frequency="forced")
    assert _rel(h1(PARAMS, gamma, XI, k, n_modes=48, frequency="forced"), forced_d) < 2e-3
    printed = h1(PARAMS, gamma, XI, k, n_modes=48, normalization="printed")
    assert _rel(printed, direct[0]) > 1.0


def test_first_order_correction_at_a_fig4_steady_state():
    gamma = 0.25
    curve = response(PARAMS, [gamma])
    j = int(np.nanargmax(curve.amplitude[0]))
    alpha, theta = curve.amplitude[0, j], curve.phase[0, j]
    fo = first_order_correction(PARAMS, gamma, alpha, theta, xi=XI, n_modes=32)
    tau = np.linspace(0, 3, 7)
    v0 = fo.displacement(tau, order=0)
    expected = 2 * (0.5 * alpha * np.exp(1j * (fo.Omega * tau[:, None] - theta)) * mode_shape(1, gamma, XI)).real
    np.testing.assert_allclose(v0, expected, atol=1e-15)
    assert np.max(np.abs(v0)) == pytest.approx(alpha * np.sqrt(2), rel=0.05)
    assert fo.envelope(order=1).shape == XI.shape
    assert np.all(fo.envelope(order=0) <= alpha * np.sqrt(2) * (1 + 1e-12))
    # the correction is small but not zero, and not proportional to psi_k
    ratio = np.max(np.abs(fo.v1_1 + fo.v1_3)) / np.max(np.abs(fo.v0))
    assert 1e-3 < ratio < 0.5
    shape = fo.v1_1 / mode_shape(1, gamma, XI).clip(1e-300)
    assert np.ptp(np.abs(shape[5:-5])) > 1e-3 * np.max(np.abs(shape[5:-5]))
    assert fo.secular_rate > 0
    buf1, buf2 = io.StringIO(), io.StringIO()
    fo.to_csv(buf1)
    fo.to_csv(buf2)
    assert buf1.getvalue() == buf2.getvalue() and buf1.getvalue().count("\n") == XI.size + 2


def test_no_amplitude_no_forcing_no_correction():
    quiet = BeltParameters(Ee=400.0, Ev=25.0, e1=0.0)
    fo = first_order_correction(quiet, 0.2, 0.0, 0.0, xi=XI, n_modes=8)
    assert np.max(np.abs(fo.v1_1)) == 0 and np.max(np.abs(fo.v1_3)) == 0 and np.max(np.abs(fo.v0)) == 0


# --- input validation -----------------------------------------------------------------------------

@pytest.mark.parametrize("call, match", [
    (lambda: signed_frequency(0, 0.2), "n = 0"),
    (lambda: signed_mode(1.5, 0.2, XI), "n = 1.5"),
    (lambda: modal_weight("2", 0.2), "n = '2'"),
    (lambda: modal_response(_generic, 1.0, 1.0, XI), "gamma = 1.0"),
    (lambda: modal_response(_generic, np.nan, 0.2, XI), "W = "),
    (lambda: modal_response(3.0, 1.0, 0.2, XI), "g = 3.0"),
    (lambda: modal_response(_generic, 1.0, 0.2, XI, n_modes=0), "n_modes = 0"),
    (lambda: modal_response(_generic, 1.0, 0.2, XI, normalization="paper"), "normalization = 'paper'"),
    (lambda: modal_response(_generic, 1.0, 0.2, XI, exclude=(0,)), "exclude = 0"),
    (lambda: modal_response(lambda x: x[:3], 1.0, 0.2, XI), "shape"),
    (lambda: modal_response(_generic, 1.0, [0.1, 0.2], XI), "scalar"),
    (lambda: direct_response(_generic, 1.0, 0.2, [0.5, 1.2]), "0 <= xi <= 1"),
    (lambda: direct_response(_generic, 1.0, -0.1, XI), "gamma = -0.1"),
    (lambda: h1(PARAMS, 0.2, XI, k=0), "k = 0"),
    (lambda: h1(PARAMS, 0.2, XI, model="kelvin"), "model = 'kelvin'"),
    (lambda: h1(PARAMS, 0.2, XI, method="fd"), "method = 'fd'"),
    (lambda: h1(PARAMS, 0.2, XI, frequency="slow"), "frequency = 'slow'"),
    (lambda: h2_parts(PARAMS, 0.2, XI, viscous="mine"), "viscous = 'mine'"),
    (lambda: f1({"Ee": 1}, 0.2, XI), "params = "),
    (lambda: nonlinear_forcing(1, 0.2, XI, -1.0, 0.0), "Ee = -1.0"),
    (lambda: first_order_correction(PARAMS, 0.2, -0.1, 0.0), "alpha = -0.1"),
    (lambda: first_order_correction(PARAMS, 0.2, 0.01, np.inf), "theta = "),
    (lambda: denominators(1, 0.2, n_modes=-3), "n_modes = -3"),
    (lambda: resonant_projection(PARAMS, 0.99999, k=0), "k = 0"),
])
def test_invalid_input_raises_value_error_naming_the_parameter(call, match):
    with pytest.raises(ValueError, match=match.replace("(", r"\(").replace(")", r"\)")):
        call()


def test_displacement_order_is_validated():
    fo = first_order_correction(PARAMS, 0.2, 0.01, 0.0, xi=XI, n_modes=4)
    with pytest.raises(ValueError, match="order = 2"):
        fo.displacement([0.0], order=2)


def test_forced_third_harmonic_keeps_the_detuned_3_to_1_term():
    """h_1 at 3 Omega minus h_1 at 3 omega_k is dominated by the psi_3k term -<f_1, psi_3k> psi_3k / (3 mu s_3k)."""
    gamma, k = 0.23, 1
    mu = gamma / PARAMS.r1 - float(omega(k, gamma))
    forced = h1(PARAMS, gamma, XI, k, method="direct", frequency="forced")
    fast = h1(PARAMS, gamma, XI, k, method="direct")
    term = (-resonant_projection(PARAMS, gamma, k) * mode_shape(3 * k, gamma, XI)
            / (3 * mu * float(modal_weight(3, gamma))))
    assert _rel(forced - fast, term) < 0.1          # the rest: O(mu) changes of the other terms (3.7 % here)
    assert np.max(np.abs(term)) > 2 * np.max(np.abs(fast))


@pytest.mark.parametrize("order", [0, 1])
def test_displacement_harmonics_are_at_omega_and_three_omega(order):
    """Pins the frequencies, not only the shapes: sampled over one period 2 pi / Omega, v(xi, tau) has the
    harmonic e^{i Omega tau} with amplitude v0 (+ v1_1) and e^{3 i Omega tau} with v1_3, and nothing else."""
    curve = response(PARAMS, [0.25])
    j = int(np.nanargmax(curve.amplitude[0]))
    fo = first_order_correction(PARAMS, 0.25, curve.amplitude[0, j], curve.phase[0, j], xi=XI, n_modes=16)
    n_t = 16
    tau = np.arange(n_t) * (2 * np.pi / fo.Omega / n_t)
    c = np.fft.fft(fo.displacement(tau, order=order), axis=0) / n_t     # c[h]: harmonic h Omega
    first = fo.v0 + (fo.v1_1 if order else 0)
    third = fo.v1_3 if order else np.zeros_like(fo.v1_3)
    scale = np.max(np.abs(first))
    assert np.max(np.abs(c[1] - first)) < 1e-12 * scale
    assert np.max(np.abs(c[3] - third)) < 1e-12 * scale
    others = [h for h in range(n_t) if h not in (1, 3, n_t - 1, n_t - 3)]   # n_t - h: the complex conjugates
    assert np.max(np.abs(c[others])) < 1e-12 * scale
    if order:
        assert np.max(np.abs(fo.v1_3)) > 1e-6 * scale      # the third harmonic is there to be pinned


def test_correction_verdict_counts_its_two_claims():
    from beltvib.studies.correction import correction_verdict

    assert correction_verdict(0.02, 1e-4, 10, 10) == ("reproduced", "resolved", "holds")
    assert correction_verdict(0.02, 1e-4, 0, 10) == ("partly", "resolved", "fails")
    assert correction_verdict(0.99e-4, 1e-4, 0, 10) == ("differs", "not resolved", "fails")    # below its resolution
    assert correction_verdict(0.99e-4, 1e-4, 10, 10) == ("partly", "not resolved", "holds")
    assert correction_verdict(0.02, 1e-4, 3, 10) == ("partly", "resolved", "holds partly")
    with pytest.raises(ValueError, match="error_first"):
        correction_verdict(0.02, float("nan"), 10, 10)
