"""The material-derivative Kelvin law (issue #11): every model against an independent route.

Coefficients: closed forms against quadrature, the operators against finite differences; the Galerkin
restoring force against a sympy expansion of the material-derivative stress; harmonic balance against
DNS; the multi-mode theory (M = 0) against response(); bad input.  The paper's law is unchanged: the
golden-data tests (test_reproduction) run the default path byte for byte.
"""
import numpy as np
import pytest
import sympy as sp

from beltvib import BeltParameters, response
from beltvib.theory.coefficients import coefficients, material_operators, operators
from beltvib.solvers.galerkin import GalerkinModel
from beltvib.model.modes import gauss_legendre, mode_shape
from beltvib.model.parameters import KELVIN_LAWS
from beltvib.model.problem import BeltProblem
from beltvib.solvers.simulate import ShootingOptions

from multimode_checks import assert_M0_matches_response

PARTIAL = BeltParameters(Ee=400.0, Ev=25.0)
MATERIAL = BeltParameters(Ee=400.0, Ev=25.0, kelvin="material")
GAMMAS = np.array([0.0, 0.05, 0.2, 0.35, 0.6, 0.9, 0.99])


# ------------------------------------------------------------------------------------------ input
def test_kelvin_laws_and_bad_input():
    assert KELVIN_LAWS == ("partial", "material")
    assert BeltParameters(Ee=1.0).kelvin == "partial"
    assert BeltParameters.paper(400.0, 25.0, kelvin="material").kelvin == "material"
    with pytest.raises(ValueError, match=r"kelvin = 'materiel' is not allowed; allowed: one of 'partial', 'material'"):
        BeltParameters(Ee=400.0, kelvin="materiel")
    with pytest.raises(ValueError, match="kelvin"):
        BeltParameters.paper(400.0, kelvin=None)
    with pytest.raises(ValueError, match="kelvin"):
        coefficients(1, 0.2).viscous_factor("Material")


# ------------------------------------------------------------------------------------------ coefficients
@pytest.mark.parametrize("model", ["full", "quasi-static"])
@pytest.mark.parametrize("k", [1, 2, 3])
def test_m2k_gamma_closed_form_matches_quadrature(model, k):
    closed = coefficients(k, GAMMAS, model=model)
    quad = coefficients(k, GAMMAS, model=model, method="quadrature", n_quadrature=160)
    scale = np.max(np.abs(quad.m2k_gamma))
    assert np.max(np.abs(closed.m2k_gamma - quad.m2k_gamma)) < 1e-12 * scale
    # purely imaginary: the material law adds damping, no stiffness, to the single-mode theory
    assert np.max(np.abs(quad.m2k_gamma.real)) < 1e-12 * scale
    assert np.all(closed.m2k_gamma.imag[GAMMAS > 0] < 0)


@pytest.mark.parametrize("model", ["full", "quasi-static"])
def test_material_operators_are_derivatives_and_jumps(model):
    """M_2k^g = d M_2k / dxi (full) by central differences; the quasi-static ones from the end slopes."""
    g, k = 0.3, 2
    xi = np.linspace(0.05, 0.95, 7)
    m1g, m2g = material_operators(k, g, xi, model)
    if model == "full":
        h = 1e-5
        m1p, m2p, _ = operators(k, g, xi + h, model)
        m1m, m2m, _ = operators(k, g, xi - h, model)
        assert np.allclose(m2g, (m2p - m2m) / (2 * h), rtol=1e-7, atol=1e-7 * np.max(np.abs(m2g)))
        assert np.allclose(m1g, (2.0 / 3.0) * (m1p - m1m) / (2 * h), rtol=1e-7, atol=1e-7 * np.max(np.abs(m1g)))
    else:
        p0, p1 = mode_shape(k, g, 0.0, 1), mode_shape(k, g, 1.0, 1)
        q = mode_shape(k, g, xi, 2)
        assert np.allclose(m1g, 0.5 * (p1**2 - p0**2) * q)
        assert np.allclose(m2g, 0.25 * (p1**2 - p0**2) * np.conj(q))   # |p(1)| = |p(0)|


def test_effective_damping_ratio():
    """The ratio of the viscous factors (material / partial) from quadrature against the derived closed forms."""
    g = GAMMAS[1:]
    full = coefficients(1, g, method="quadrature")
    ratio = full.viscous_factor("material") / full.viscous_factor("partial")
    assert np.allclose(ratio.real, (3 + 6 * g**2 + 7 * g**4) / ((1 - g**2) * (3 + 2 * g**2 + 3 * g**4)), rtol=1e-10)
    qs = coefficients(1, g, model="quasi-static", method="quadrature")
    ratio = qs.viscous_factor("material") / qs.viscous_factor("partial")
    assert np.allclose(ratio.real, (1 + g**2) / (1 - g**2), rtol=1e-10)
    assert np.all(np.abs(ratio.imag) < 1e-10 * np.abs(ratio))


def test_response_material_law():
    """Same elastic backbone, more damping: the peak is lower, nothing changes at gamma -> 0 or with E_v = 0."""
    g = np.linspace(0.15, 0.35, 201)
    a_p = np.nanmax(response(PARTIAL, g).amplitude)
    a_m = np.nanmax(response(MATERIAL, g).amplitude)
    assert a_m < 0.97 * a_p
    elastic = response(BeltParameters(Ee=400.0, kelvin="material"), g)
    assert np.array_equal(elastic.amplitude, response(BeltParameters(Ee=400.0), g).amplitude, equal_nan=True)
    from beltvib.theory.response import slow_flow_coefficients
    sf_p = slow_flow_coefficients(PARTIAL, g)
    sf_m = slow_flow_coefficients(MATERIAL, g)
    assert np.array_equal(sf_p.ee_m2k, sf_m.ee_m2k)        # the real part of kappa is unchanged (closed form)
    co = coefficients(1, g)
    assert np.allclose(sf_m.kappa, 3 * 400.0 * co.m2k + 25.0 * co.viscous_factor("material"), rtol=1e-14)


# ------------------------------------------------------------------------------------------ Galerkin vs sympy
def _sympy_force(model, gamma, Ee, Ev, q, qd, n_modes, viscous="derived"):
    """-<N(v), phi_j> for v = sum q_j phi_j (two modes) from the stress of the material Kelvin law, expanded by sympy.

    sigma = Ee eps + Ev (eps_tau + gamma eps_xi), eps = v_xi^2 / 2, N = d/dxi(sigma v_xi) (full) or
    sigma_bar v_xixi with sigma_bar the span average of sigma (quasi-static); the projection by 200-point
    Gauss-Legendre quadrature of the lambdified expression."""
    x, t = sp.symbols("xi tau", real=True)
    phis = [sp.sqrt(2) * sp.sin((j + 1) * sp.pi * x) for j in range(n_modes)]
    v = sum((sp.Float(q[j]) + t * sp.Float(qd[j])) * phis[j] for j in range(n_modes))   # v(xi, tau) near tau = 0
    eps = sp.diff(v, x) ** 2 / 2
    g = sp.Float(gamma)
    if model == "full":
        sigma = Ee * eps + Ev * (sp.diff(eps, t) + g * sp.diff(eps, x))
        N = sp.diff(sigma * sp.diff(v, x), x).subs(t, 0)
    else:
        mean = sp.integrate(sp.expand(eps.subs(t, 0)), (x, 0, 1))
        mean_rate = sp.integrate(sp.expand(sp.diff(eps, t).subs(t, 0)), (x, 0, 1))
        jump = (eps.subs(x, 1) - eps.subs(x, 0)).subs(t, 0)     # span average of eps_xi
        sigma = Ee * mean + Ev * (mean_rate + g * jump)
        N = sigma * sp.diff(v, x, 2).subs(t, 0)
    f = sp.lambdify(x, sp.expand(N), "numpy")
    xg, wg = gauss_legendre(200)
    basis = np.sqrt(2.0) * np.sin(np.pi * np.outer(xg, np.arange(1, n_modes + 1)))
    return -(wg * f(xg)) @ basis


@pytest.mark.parametrize("model", ["full", "quasi-static"])
def test_galerkin_restoring_force_matches_sympy_expansion(model):
    n_modes, gamma = 4, 0.37
    q = np.array([0.012, -0.007, 0.0, 0.0])
    qd = np.array([0.3, 0.5, 0.0, 0.0])
    m = GalerkinModel(MATERIAL, gamma, n_modes=n_modes, model=model)
    ref = _sympy_force(model, gamma, 400.0, 25.0, q[:2], qd[:2], 2)
    ref = np.r_[ref, _sympy_force(model, gamma, 400.0, 25.0, np.r_[q[:2], 0, 0], np.r_[qd[:2], 0, 0], 4)[2:]]
    got = m.restoring_force(q, qd)
    assert np.max(np.abs(got - ref)) < 1e-11 * np.max(np.abs(ref))
    # and the material part is really there: the partial law differs by gamma r_g
    part = GalerkinModel(PARTIAL, gamma, n_modes=n_modes, model=model).restoring_force(q, qd)
    assert np.max(np.abs(got - part)) > 1e-3 * np.max(np.abs(ref))
    assert np.allclose(got - part, gamma * m.restoring_dgamma(q, qd), rtol=1e-12, atol=1e-14 * np.max(np.abs(ref)))


@pytest.mark.parametrize("model", ["full", "quasi-static"])
def test_galerkin_material_jacobians_and_speed(model):
    rng = np.random.default_rng(3)
    n = 5
    q = 0.01 * rng.standard_normal((3, n)) / np.arange(1, n + 1) ** 2
    qd = 0.1 * rng.standard_normal((3, n)) / np.arange(1, n + 1)
    m = GalerkinModel(MATERIAL, 0.3, n_modes=n, model=model)
    jq, jqd = m.restoring_jacobians(q, qd, gamma=0.45)
    h = 1e-7
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        fd = (m.restoring_force(q + e, qd, gamma=0.45) - m.restoring_force(q - e, qd, gamma=0.45)) / (2 * h)
        assert np.allclose(jq[:, :, i], fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(jq)))
        fd = (m.restoring_force(q, qd + e, gamma=0.45) - m.restoring_force(q, qd - e, gamma=0.45)) / (2 * h)
        assert np.allclose(jqd[:, :, i], fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(jqd)))
    # r is linear in gamma with slope restoring_dgamma; a model built at 0.45 agrees with gamma=0.45
    r1, r2 = m.restoring_force(q, qd, gamma=0.45), m.restoring_force(q, qd, gamma=0.2)
    assert np.allclose((r1 - r2) / 0.25, m.restoring_dgamma(q, qd), rtol=1e-9)
    other = GalerkinModel(MATERIAL, 0.45, n_modes=n, model=model)
    assert np.allclose(other.restoring_force(q, qd), r1, rtol=1e-13, atol=1e-16)
    assert np.allclose(other.restoring_jacobians(q, qd)[0], jq, rtol=1e-13, atol=1e-14 * np.max(np.abs(jq)))
    # the paper's law: no speed dependence at all
    p = GalerkinModel(PARTIAL, 0.3, n_modes=n, model=model)
    assert np.array_equal(p.restoring_force(q, qd, gamma=0.45), p.restoring_force(q, qd))
    assert np.all(p.restoring_dgamma(q, qd) == 0)


# ------------------------------------------------------------------------------------------ multi-mode, M = 0
@pytest.mark.parametrize("model,viscous", [("full", "derived"), ("quasi-static", "derived"), ("quasi-static", "paper")])
def test_multimode_M0_reproduces_response_material(model, viscous):
    from beltvib.theory import multimode as mm
    params = BeltParameters(Ee=400.0 if model == "full" else 1000.0, Ev=25.0, kelvin="material")
    assert_M0_matches_response(params, np.linspace(0.12, 0.36, 9), model, viscous)
    # the tensor's self term is the single-mode coefficient with the material part, and differs from the paper's
    g = np.linspace(0.05, 0.9, 7)
    t_m = mm.tensor(g, k=1, M=1, model=model, viscous=viscous, kelvin="material")
    t_p = mm.tensor(g, k=1, M=1, model=model, viscous=viscous)
    co = coefficients(1, g, model=model, viscous=viscous)
    assert np.allclose(t_m.entry(1, (1, 1, -1))[1], co.viscous_factor("material"), rtol=1e-10)
    assert not np.allclose(t_m.viscous, t_p.viscous)
    assert np.array_equal(t_m.elastic, t_p.elastic)


# ------------------------------------------------------------------------------------------ HB against DNS
@pytest.mark.parametrize("model", ["full", "quasi-static"])
def test_hb_agrees_with_dns_material(model):
    """A stable periodic orbit under the material law: harmonic balance (N = 4, H = 7) and shooting DNS agree
    to the RK4 error of the DNS; both differ from the paper's law at the same speed."""
    from beltvib.solvers import harmonic_balance as hb
    from beltvib.solvers import simulate
    gamma = 0.235
    st = hb.periodic_state(BeltProblem(MATERIAL, model=model), gamma, n_modes=4, harmonics=7)
    d = simulate.steady_state(BeltProblem(MATERIAL, model=model), gamma, n_modes=4,
                              options=ShootingOptions(h_omega=0.125))
    assert st.converged and d.converged and st.stable and d.stable
    assert np.max(np.abs(d.y0 - st.y0)) / np.max(np.abs(st.y0)) < 5e-7
    assert d.midspan_amplitude == pytest.approx(st.midspan_amplitude, rel=2e-5)
    p = hb.periodic_state(BeltProblem(PARTIAL, model=model), gamma, n_modes=4, harmonics=7)
    assert np.max(np.abs(p.y0 - st.y0)) / np.max(np.abs(st.y0)) > 1e-4   # 200x the HB-DNS difference
    # the mean power input equals the mean dissipation (which includes the material term)
    p_in, p_out = d.power_balance
    assert p_out == pytest.approx(p_in, rel=1e-5)   # the material term is ~10% of it


def test_hb_continuation_dgamma_material():
    """dR/dgamma of harmonic balance under the material law against a finite difference of R."""
    from beltvib.solvers import harmonic_balance as hb
    m = GalerkinModel(MATERIAL, 0.24, n_modes=3)
    bal = hb.HarmonicBalanceSystem(m, 3, 14)
    rng = np.random.default_rng(1)
    x = 1e-3 * rng.standard_normal(bal.size)
    _, _, Rg = bal.residual(x, 0.24)
    h = 1e-6
    fd = (bal.residual(x, 0.24 + h, jacobian=False) - bal.residual(x, 0.24 - h, jacobian=False)) / (2 * h)
    assert np.allclose(Rg, fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(Rg)))


# ------------------------------------------------------------------------------------------ first-order correction
@pytest.mark.parametrize("model", ["full", "quasi-static"])
@pytest.mark.parametrize("gamma", [0.15, 0.45])
def test_correction_forcing_matches_sampled_material_nonlinearity(model, gamma):
    """The e^{3 i omega T0} and e^{i omega T0} parts of N(v_0) under the material law: sampled in time from a
    sympy expression of psi_k and its derivatives (an independent route) against nonlinear_forcing."""
    from beltvib.theory.correction import f2_parts, nonlinear_forcing
    from beltvib.model.modes import inner, omega
    k, A, Ee, Ev = 1, 0.03 * np.exp(0.7j), 400.0, 25.0
    x = sp.symbols("xi", real=True)
    psi = sp.sqrt(2) * sp.sin(k * sp.pi * x) * sp.exp(sp.I * k * sp.pi * sp.Float(gamma) * x)
    d = [sp.lambdify(x, sp.diff(psi, x, j), "numpy") for j in range(4)]
    xi = np.linspace(0.0, 1.0, 41)
    w = float(omega(k, gamma))
    n_t = 16
    e = np.exp(1j * w * np.arange(n_t) * 2 * np.pi / w / n_t)[:, None]

    def field(j, at=xi):
        z = np.asarray(d[j](at), dtype=complex) * np.ones_like(at) * A * e
        return 2 * z.real, 2 * (1j * w * z).real

    (vx, vxt), (vxx, vxxt), (vxxx, _) = field(1), field(2), field(3)
    if model == "full":   # d/dxi(sigma v_xi), sigma = Ee vx^2/2 + Ev (vx vxt + gamma vx vxx)
        n = (1.5 * Ee * vx**2 * vxx + Ev * vx * vxt * vxx + Ev * vx * (vxt * vxx + vx * vxxt)
             + gamma * Ev * (2 * vx * vxx**2 + vx**2 * vxxx))
    else:
        xq, wq = gauss_legendre(96)
        vq, vqt = field(1, xq)
        ends = field(1, np.array([0.0, 1.0]))[0]
        jump = 0.5 * (ends[:, 1] ** 2 - ends[:, 0] ** 2)
        n = (Ee * 0.5 * np.sum(vq**2 * wq, axis=1) + Ev * np.sum(vq * vqt * wq, axis=1)
             + gamma * Ev * jump)[:, None] * vxx
    c = np.fft.fft(n, axis=0) / n_t
    n3, n1 = nonlinear_forcing(k, gamma, xi, Ee, Ev, model=model, kelvin="material")
    assert np.max(np.abs(n3 * A**3 - c[3])) < 1e-10 * np.max(np.abs(c[3]))
    assert np.max(np.abs(n1 * A**2 * np.conj(A) - c[1])) < 1e-10 * np.max(np.abs(c[1]))
    # f_2 stays orthogonal to psi_k only with the material part of (28)
    xg, wg = gauss_legendre(160)
    ff, fn = f2_parts(BeltParameters(Ee=Ee, Ev=Ev, kelvin="material"), gamma, xg, k, model)
    assert abs(inner(fn, mode_shape(k, gamma, xg), wg)) < 1e-10 * np.sqrt(np.sum(np.abs(fn) ** 2 * wg))


def test_first_order_correction_runs_under_material_law():
    from beltvib.theory.correction import first_order_correction
    g = 0.2
    r = response(MATERIAL, [g])
    a, th = r.amplitude[0, 0], r.phase[0, 0]
    c_m = first_order_correction(MATERIAL, g, a, th)
    c_p = first_order_correction(PARTIAL, g, a, th)
    assert np.all(np.isfinite(c_m.v1_1)) and np.all(np.isfinite(c_m.v1_3))
    assert abs(c_m.secular_projection) > abs(c_p.secular_projection)   # more viscous forcing of psi_3k
    assert not np.allclose(c_m.v1_1, c_p.v1_1)


# ------------------------------------------------------------------------------------------ CLI
def test_cli_kelvin(capsys):
    from beltvib.cli import main
    assert main(["response", "--Ee", "400", "--Ev", "25", "--kelvin", "material", "--gamma", "0.2", "0.3", "3"]) == 0
    out = capsys.readouterr().out
    assert "kelvin=material" in out
    assert main(["response", "--Ee", "400", "--Ev", "25", "--gamma", "0.2", "0.3", "3"]) == 0
    assert "kelvin" not in capsys.readouterr().out          # the paper's law: the CSV bytes as before
    assert main(["response", "--Ee", "400", "--kelvin", "lagrangian"]) == 2
    err = capsys.readouterr().err
    assert "kelvin = 'lagrangian' is not allowed" in err and "'partial', 'material'" in err
