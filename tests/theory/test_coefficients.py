"""Closed forms against quadrature of the inner products (29)-(32) with (26)-(27) and (57)."""
import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from beltvib import coefficients, forcing, mode_shape, omega
from beltvib.model.excitation import forcing_shape
from beltvib.model.modes import gauss_legendre, inner

ks = st.integers(min_value=1, max_value=5)
# speeds over the whole range, and speeds 1 - 10^-p up to the last float below 1 (1 - 1.1e-16),
# where the textbook closed forms cancel catastrophically (issue #13.5)
near_one = st.floats(min_value=1.0, max_value=15.9).map(lambda p: 1.0 - 10.0 ** -p)
gammas = st.one_of(st.floats(min_value=0.0, max_value=0.95, exclude_max=True, allow_nan=False), near_one)
NEAR_ONE = [1 - 1e-6, 1 - 1e-9, 1 - 1e-12, 1 - 1e-16]


@settings(max_examples=60, deadline=None)
@given(k=ks, gamma=gammas, model=st.sampled_from(["full", "quasi-static"]),
       viscous=st.sampled_from(["derived", "paper"]))
def test_closed_form_equals_quadrature(k, gamma, model, viscous):
    a = coefficients(k, gamma, model=model, viscous=viscous)
    b = coefficients(k, gamma, model=model, method="quadrature", viscous=viscous)
    for name in ("m_k", "g_k", "m2k", "m2k_viscous"):
        ca, cb = getattr(a, name), getattr(b, name)
        scale = max(abs(ca), 1.0)
        assert abs(cb.imag) <= 1e-10 * scale, name          # the projections are real
        assert abs(ca - cb.real) <= 1e-10 * scale, name


@settings(max_examples=80, deadline=None)
@given(k=ks, gamma=gammas, e1=st.floats(0, 0.01), r1=st.floats(0.01, 0.5),
       convention=st.sampled_from(["derived", "printed"]))
@example(k=1, gamma=1 - 1e-12, e1=0.00083, r1=0.0733, convention="derived")
@example(k=2, gamma=1 - 1e-16, e1=0.00083, r1=0.0733, convention="printed")
def test_forcing_closed_form_equals_quadrature(k, gamma, e1, r1, convention):
    # the quadrature of the smooth integrand (xi - 2 i r1) sin(k pi xi) e^{-i k pi gamma xi} is accurate to a few
    # eps at every gamma (checked against mpmath below), so it is a valid reference up to gamma -> 1
    a = forcing(k, gamma, e1, r1, convention=convention)
    b = forcing(k, gamma, e1, r1, method="quadrature", convention=convention)
    assert abs(a - b) <= 1e-12 * max(abs(b), e1 * (gamma / r1) ** 2, 1e-300)


def test_vectorized_over_gamma():
    g = np.linspace(0, 0.9, 11)
    co = coefficients(3, g, model="quasi-static")
    assert co.m2k.shape == g.shape and co.s.shape == g.shape
    np.testing.assert_allclose(co.s, 6 * np.pi)                  # s = 2 omega m + g = 2 k pi
    np.testing.assert_allclose([coefficients(3, x, model="quasi-static").m2k for x in g], co.m2k)
    assert forcing(2, g).shape == g.shape


def test_quasi_static_limit_gamma_zero_is_finite_and_continuous():
    a = coefficients(2, 0.0, model="quasi-static")
    b = coefficients(2, 1e-6, model="quasi-static")
    assert np.isfinite(a.m2k) and abs(a.m2k - b.m2k) < 1e-6 * abs(a.m2k)
    # at gamma = 0 the modes are real, so the derived and the paper's viscous projections coincide
    assert coefficients(2, 0.0, "quasi-static", viscous="paper").m2k_viscous == pytest.approx(a.m2k_viscous)


def test_viscous_projection_differs_for_moving_belt():
    d = coefficients(1, 0.3, "quasi-static", viscous="derived").m2k_viscous
    p = coefficients(1, 0.3, "quasi-static", viscous="paper").m2k_viscous
    assert abs(d - p) > 0.05 * abs(p)


def test_modes_orthonormal_and_eigen():
    xi, w = gauss_legendre(128)
    for g in (0.0, 0.3, 0.8):
        gram = np.array([[inner(mode_shape(m, g, xi), mode_shape(n, g, xi), w) for n in range(1, 5)]
                         for m in range(1, 5)])
        np.testing.assert_allclose(np.diag(gram), 1.0, atol=1e-13)
        for k in range(1, 5):
            wk = omega(k, g)
            res = (-wk**2 * mode_shape(k, g, xi) + 2j * wk * g * mode_shape(k, g, xi, 1)
                   + (g**2 - 1) * mode_shape(k, g, xi, 2))
            assert np.max(np.abs(res)) < 1e-10 * wk**2


def test_mode_derivatives_by_finite_differences():
    xi = np.linspace(0.1, 0.9, 9)
    h = 1e-6
    for d in (1, 2):
        fd = (mode_shape(2, 0.4, xi + h, d - 1) - mode_shape(2, 0.4, xi - h, d - 1)) / (2 * h)
        np.testing.assert_allclose(mode_shape(2, 0.4, xi, d), fd, rtol=1e-6, atol=1e-6)


def test_forcing_shape_conventions():
    d = forcing_shape(0.5, 0.2, 0.001, 0.1, "derived")
    p = forcing_shape(0.5, 0.2, 0.001, 0.1, "printed")
    assert d == pytest.approx(-0.5j * p)
    # real force of the derived convention: e1 Omega^2 (xi sin(Omega t) - 2 r1 cos(Omega t))
    e1, r1, g, x, t = 0.001, 0.1, 0.2, 0.5, 0.37
    Om = g / r1
    real = 2 * (forcing_shape(x, g, e1, r1) * np.exp(1j * Om * t)).real
    assert real == pytest.approx(e1 * Om**2 * (x * np.sin(Om * t) - 2 * r1 * np.cos(Om * t)))


def _mp_forcing(k, gamma, e1, r1, convention):
    """f_k of eq. (32) by mpmath quadrature at 40 digits, at the exact binary value of gamma."""
    import mpmath as mp

    with mp.workdps(40):
        g, e, r = mp.mpf(gamma), mp.mpf(e1), mp.mpf(r1)
        P = mp.mpc(0, -0.5) if convention == "derived" else mp.mpc(1, 0)
        om = g / r
        val = mp.quad(lambda x: P * e * om**2 * (x - 2j * r) * mp.sqrt(2) * mp.sin(k * mp.pi * x)
                      * mp.exp(-1j * k * mp.pi * g * x), [0, 0.5, 1])
        return complex(val)


@pytest.mark.parametrize("k", [1, 2, 3, 5])
@pytest.mark.parametrize("gamma", [0.0, 0.3, 0.5, 0.75] + NEAR_ONE)
def test_forcing_closed_form_against_mpmath(k, gamma):
    """Relative error of the closed form f_k: was 6e-6 at 1 - 1e-6, 5e1 at 1 - 1e-9, 1e15 at 1 - 1e-16."""
    for convention in ("derived", "printed"):
        got = complex(forcing(k, gamma, 0.00083, 0.0733, convention=convention))
        ref = _mp_forcing(k, gamma, 0.00083, 0.0733, convention)
        assert abs(got - ref) <= 1e-13 * max(abs(ref), 1e-300), (k, gamma, convention, got, ref)


def _mp_quasi_static(k, gamma):
    """int |psi_k'|^2 and |int psi_k'^2|^2 by mpmath (40 digits): m_2k (58) and the derived m_2k^v."""
    import mpmath as mp

    with mp.workdps(40):
        g = mp.mpf(gamma)
        b = k * mp.pi
        a = b * g

        def p(x):
            return mp.sqrt(2) * mp.exp(1j * a * x) * (1j * a * mp.sin(b * x) + b * mp.cos(b * x))

        nodes = [mp.mpf(j) / (2 * k) for j in range(2 * k + 1)]
        i_abs = mp.quad(lambda x: abs(p(x)) ** 2, nodes)
        i_sq = mp.quad(lambda x: p(x) ** 2, nodes)
        return float(-i_abs**2 / 3 - abs(i_sq) ** 2 / 6), float(-abs(i_sq) ** 2 / 2), float(b * (1 - g**2))


@pytest.mark.parametrize("k", [1, 2, 3])
@pytest.mark.parametrize("gamma", [0.2, 0.5, 0.8] + NEAR_ONE)
def test_closed_forms_near_gamma_one_against_mpmath(k, gamma):
    """m_2k^v (derived, quasi-static) -> 0 as gamma -> 1: sin(k pi gamma) must not be taken from k pi gamma.
    omega_k = k pi (1 - gamma^2) must not be taken from 1 - gamma**2 (cancellation)."""
    m2k, m2kv, om = _mp_quasi_static(k, gamma)
    co = coefficients(k, gamma, model="quasi-static")
    assert abs(co.m2k - m2k) <= 1e-14 * abs(m2k)
    assert abs(co.m2k_viscous - m2kv) <= 1e-13 * abs(m2kv) + 1e-60, (co.m2k_viscous, m2kv)  # 0 at gamma = 1/2, k = 2
    assert abs(omega(k, gamma) - om) <= 1e-14 * om
    full = coefficients(k, gamma)            # polynomials in gamma without cancellation (eqs. 33-35)
    quad = coefficients(k, gamma, method="quadrature")
    for name in ("m_k", "g_k", "m2k"):
        a, b = getattr(full, name), getattr(quad, name).real
        assert abs(a - b) <= 1e-12 * abs(a), name
