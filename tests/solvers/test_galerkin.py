"""Tests of the Galerkin model (beltvib.solvers.galerkin): matrices, forces and Jacobians by independent routes."""
import numpy as np
import pytest

from beltvib.model.problem import BeltProblem
from beltvib import BeltParameters, coefficients, mode_shape
from beltvib.model.excitation import forcing_shape
from beltvib.solvers.galerkin import GalerkinModel, gyroscopic_matrix, sine_basis
from beltvib.model.modes import gauss_legendre

PARAMS = BeltParameters(Ee=400.0, Ev=25.0)
CASES = [("full", "derived"), ("quasi-static", "derived"), ("quasi-static", "paper")]


def gyroscopic_matrix_quadrature(gamma, n_modes, n_quadrature=200):
    """Gauss-Legendre twin of :func:`gyroscopic_matrix`: G_jn = 2 gamma int phi_j phi_n' dxi."""
    xi, w = gauss_legendre(n_quadrature)
    phi = sine_basis(n_modes, xi)
    dphi = sine_basis(n_modes, xi, derivative=1)
    return 2.0 * gamma * np.einsum("m,mj,mn->jn", w, phi, dphi)


def forcing_vector_closed_form(params, gamma, n_modes):
    """Closed-form twin of ``GalerkinModel.forcing``: f_j = <f_0, phi_j> with f_0 = a + b xi (eq. 5).

    int_0^1 phi_j = sqrt(2) (1 - (-1)^j) / (j pi),  int_0^1 xi phi_j = sqrt(2) (-1)^(j+1) / (j pi).
    """
    a = forcing_shape(0.0, gamma, params.e1, params.r1, params.forcing_convention)
    b = forcing_shape(1.0, gamma, params.e1, params.r1, params.forcing_convention) - a
    j = np.arange(1, n_modes + 1)
    i0 = np.sqrt(2.0) * (1.0 - (-1.0) ** j) / (j * np.pi)
    i1 = np.sqrt(2.0) * (-1.0) ** (j + 1) / (j * np.pi)
    return a * i0 + b * i1


def _random_state(n, scale=0.01, seed=0, samples=5):
    rng = np.random.default_rng(seed)
    decay = 1.0 / np.arange(1, n + 1) ** 2
    return scale * rng.standard_normal((samples, n)) * decay, scale * rng.standard_normal((samples, n)) * decay


@pytest.mark.parametrize("gamma", [0.0, 0.22, 0.6])
def test_gyroscopic_closed_form_matches_quadrature_and_is_skew(gamma):
    g = gyroscopic_matrix(gamma, 12)
    gq = gyroscopic_matrix_quadrature(gamma, 12, n_quadrature=300)
    assert np.max(np.abs(g - gq)) < 1e-10 * max(1.0, np.max(np.abs(g)))
    assert np.array_equal(g, -g.T)
    if gamma > 0:
        assert g[0, 1] == pytest.approx(8 * gamma * 2 / (1 - 4))  # j=1, n=2: 8 gamma j n / (j^2 - n^2)


def test_matrices_and_forcing():
    m = GalerkinModel(PARAMS, 0.22, n_modes=10)
    assert np.array_equal(m.mass, np.eye(10))
    # stiffness: omega_j^2 / (1 - gamma^2) ... K_jj = (1 - gamma^2)(j pi)^2
    assert np.allclose(np.diag(m.stiffness), (1 - 0.22**2) * (np.pi * np.arange(1, 11)) ** 2)
    assert np.allclose(m.forcing, forcing_vector_closed_form(PARAMS, 0.22, 10), rtol=1e-12, atol=0)
    assert m.Omega == pytest.approx(0.22 / PARAMS.r1)
    # the printed convention is eq. (5) literally: P = 1 instead of -i/2
    printed = GalerkinModel(BeltParameters(Ee=400.0, forcing_convention="printed"), 0.22, n_modes=10)
    assert np.allclose(printed.forcing, m.forcing * (1.0 / -0.5j))


def test_external_force_is_the_real_derived_force():
    """F(tau) projected equals the projection of e1 Omega^2 (xi sin(Omega tau) - 2 r1 cos(Omega tau))."""
    m = GalerkinModel(PARAMS, 0.3, n_modes=6)
    xg, wg = gauss_legendre(64)
    tau = np.array([0.0, 0.37, 1.9])
    om, e1, r1 = m.Omega, PARAMS.e1, PARAMS.r1
    real_force = e1 * om**2 * (np.outer(np.sin(om * tau), xg) - 2 * r1 * np.cos(om * tau)[:, None])
    expected = (real_force * wg) @ sine_basis(6, xg)
    assert np.allclose(m.external_force(tau), expected, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("model, viscous", CASES)
def test_restoring_force_matches_strong_form_by_gauss_legendre(model, viscous):
    """r_j = -int N(v) phi_j with N from the expanded operator (15, corrected) / the averaged stress."""
    n = 8
    m = GalerkinModel(PARAMS, 0.25, n_modes=n, model=model, viscous=viscous)
    q, qd = _random_state(n)
    xg, wg = gauss_legendre(160)
    phi = sine_basis(n, xg)
    vx, vxx = q @ sine_basis(n, xg, 1).T, q @ sine_basis(n, xg, 2).T
    vxt, vxxt = qd @ sine_basis(n, xg, 1).T, qd @ sine_basis(n, xg, 2).T
    ee, ev = PARAMS.Ee, PARAMS.Ev
    if model == "full":
        # N = 3/2 Ee vx^2 vxx + Ev vx vxt vxx + Ev vx d/dt(vx vxx)   (eq. 15 with Ev in the 2nd term)
        nv = 1.5 * ee * vx**2 * vxx + ev * vx * vxt * vxx + ev * vx * (vxt * vxx + vx * vxxt)
    else:
        s = (vx**2) @ wg              # int v_x^2
        sdot = (2 * vx * vxt) @ wg
        if viscous == "derived":
            nv = (0.5 * ee * s + 0.5 * ev * sdot)[:, None] * vxx
        else:                         # Ee eps vxx + (Ev/3) d/dt (2 eps vxx), eps = s/2
            nv = 0.5 * ee * s[:, None] * vxx + ev / 3.0 * (sdot[:, None] * vxx + s[:, None] * vxxt)
    expected = -(nv * wg) @ phi
    got = m.restoring_force(q, qd)
    assert np.allclose(got, expected, rtol=1e-9, atol=1e-12 * np.max(np.abs(expected)))


@pytest.mark.parametrize("model, viscous", CASES)
def test_jacobians_match_finite_differences(model, viscous):
    n = 6
    m = GalerkinModel(PARAMS, 0.2, n_modes=n, model=model, viscous=viscous)
    q, qd = _random_state(n, samples=3, seed=1)
    jq, jqd = m.restoring_jacobians(q, qd)
    h = 1e-7
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        fd_q = (m.restoring_force(q + e, qd) - m.restoring_force(q - e, qd)) / (2 * h)
        fd_qd = (m.restoring_force(q, qd + e) - m.restoring_force(q, qd - e)) / (2 * h)
        scale = np.max(np.abs(jq)) + 1e-30
        assert np.allclose(jq[:, :, i], fd_q, atol=1e-6 * scale)
        assert np.allclose(jqd[:, :, i], fd_qd, atol=1e-6 * (np.max(np.abs(jqd)) + 1e-30))
    # r is linear in qdot: r(q, qd) = r(q, 0) + C_nl(q) qd
    c = m.damping_matrix(q)
    assert np.allclose(m.restoring_force(q, qd), m.restoring_force(q, 0 * qd) + np.einsum("sjn,sn->sj", c, qd))


@pytest.mark.parametrize("model, viscous", CASES)
def test_nonlinear_damping_is_symmetric_and_dissipative(model, viscous):
    m = GalerkinModel(PARAMS, 0.3, n_modes=7, model=model, viscous=viscous)
    q, qd = _random_state(7, samples=20, seed=2)
    c = m.damping_matrix(q)
    assert np.allclose(c, np.swapaxes(c, 1, 2))
    assert np.all(np.linalg.eigvalsh(c) > -1e-12 * np.max(np.abs(c)))
    assert np.all(m.dissipation(q, qd) >= 0)
    # with Ev = 0 nothing dissipates
    m0 = GalerkinModel(BeltParameters(Ee=400.0), 0.3, n_modes=7, model=model, viscous=viscous)
    assert np.allclose(m0.dissipation(q, qd), 0.0)


@pytest.mark.parametrize("model, viscous", CASES)
def test_single_mode_projection_reproduces_the_solvability_coefficients(model, viscous):
    """<N(psi_k A e^{i w t} + cc), psi_k> at e^{i w t} = (3 Ee m_2k + 2 i w Ev m_2k^v) A^2 conj(A) (eq. 28).

    This ties the Galerkin force to beltvib.theory.coefficients (closed forms) through a Fourier
    transform in time: a check of both, and of the two quasi-static viscous projections.
    """
    n, gamma, k, amp = 40, 0.22, 1, 0.01
    m = GalerkinModel(PARAMS, gamma, n_modes=n, model=model, viscous=viscous)
    xg, wg = gauss_legendre(300)
    c = (wg * mode_shape(k, gamma, xg)) @ sine_basis(n, xg)          # psi_k = sum c_j phi_j
    w = k * np.pi * (1 - gamma**2)
    ns = 32
    t = np.arange(ns) * 2 * np.pi / w / ns
    e = amp * np.exp(1j * w * t)
    r = m.restoring_force(2 * np.real(np.outer(e, c)), 2 * np.real(np.outer(1j * w * e, c)))
    got = -((np.exp(-1j * w * t) @ r) / ns) @ np.conj(c)
    co = coefficients(k, gamma, model=model, viscous=viscous)
    expected = (3 * PARAMS.Ee * co.m2k + 2j * w * PARAMS.Ev * co.m2k_viscous) * amp**3
    assert abs(got - expected) < 1e-5 * abs(expected)
    # the two quasi-static projections really differ (so the comparison above discriminates)
    if model == "quasi-static":
        other = coefficients(k, gamma, model=model, viscous="paper" if viscous == "derived" else "derived")
        assert abs(other.m2k_viscous - co.m2k_viscous) > 0.1 * abs(co.m2k_viscous)


def test_quadrature_is_exact_from_2n_plus_1():
    q, qd = _random_state(5, seed=3)
    a = GalerkinModel(PARAMS, 0.3, n_modes=5, n_quadrature=11).restoring_force(q, qd)
    b = GalerkinModel(PARAMS, 0.3, n_modes=5, n_quadrature=97).restoring_force(q, qd)
    assert np.allclose(a, b, rtol=1e-12, atol=1e-18)


def test_linear_response_matches_the_exact_boundary_value_problem():
    """Ee = Ev = 0, damping c v_tau: Galerkin q = Q e^{i Omega tau} + cc against the closed-form solution of
    (-Omega^2 + i c Omega) w + 2 i Omega gamma w' + (gamma^2 - 1) w'' = f_0, w(0) = w(1) = 0."""
    p = BeltParameters(Ee=0.0)
    gamma, c = 0.3, 0.05
    big_omega = gamma / p.r1
    xi = np.linspace(0, 1, 11)
    # exact: particular (f_0 is linear in xi) + homogeneous exponentials
    a0 = forcing_shape(0.0, gamma, p.e1, p.r1)
    b0 = forcing_shape(1.0, gamma, p.e1, p.r1) - a0
    kappa = -big_omega**2 + 1j * c * big_omega
    p1 = b0 / kappa
    p0 = (a0 - 2j * big_omega * gamma * p1) / kappa
    lam = np.roots([gamma**2 - 1, 2j * big_omega * gamma, kappa])
    mat = np.array([[1, 1], [np.exp(lam[0]), np.exp(lam[1])]])
    c1, c2 = np.linalg.solve(mat, [-p0, -(p0 + p1)])
    exact = p0 + p1 * xi + c1 * np.exp(lam[0] * xi) + c2 * np.exp(lam[1] * xi)
    errors = []
    for n in (8, 32):
        m = GalerkinModel(p, gamma, n_modes=n, linear_damping=c)
        w = sine_basis(n, xi) @ m.linear_response()
        errors.append(np.max(np.abs(w - exact)) / np.max(np.abs(exact)))
    assert errors[1] < 2e-3
    assert errors[1] < errors[0] / 4      # converges (sine series of a response whose f_0(1) != 0)


def test_outputs():
    m = GalerkinModel(PARAMS, 0.22, n_modes=4)
    q = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.5, 0.0]])
    assert np.allclose(m.midspan(q), [np.sqrt(2), -0.5 * np.sqrt(2)])
    assert np.allclose(m.spatial_max(q), [np.sqrt(2), 0.5 * np.sqrt(2)])
    assert m.displacement(q, [0.0, 1.0]).shape == (2, 2)
    y = np.zeros(8)
    assert np.allclose(m.rhs(0.0, y)[4:], m.external_force(0.0))
    yy = np.stack([y, y], axis=1)
    assert m.rhs(0.3, yy).shape == (8, 2)


@pytest.mark.parametrize("kwargs, match", [
    (dict(gamma=1.0), "gamma"), (dict(gamma=-0.1), "gamma"), (dict(gamma=0.0), "gamma"),
    (dict(gamma=[0.2, 0.3]), "gamma"), (dict(n_modes=0), "n_modes"), (dict(n_modes=2.5), "n_modes"),
    (dict(n_modes=1000), "n_modes"), (dict(model="exact"), "model"), (dict(viscous="mine"), "viscous"),
    (dict(linear_damping=-1.0), "linear_damping"), (dict(n_quadrature=5), "n_quadrature"),
    (dict(params="belt"), "params"),
])
def test_input_validation(kwargs, match):
    args = dict(params=PARAMS, gamma=0.2, n_modes=4)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        GalerkinModel(**args)


def test_sample_validation():
    m = GalerkinModel(PARAMS, 0.2, n_modes=4)
    with pytest.raises(ValueError, match="q"):
        m.restoring_force(np.zeros((2, 3)), np.zeros((2, 3)))
    with pytest.raises(ValueError, match="qdot"):
        m.restoring_force(np.zeros((2, 4)), np.zeros((3, 4)))
    with pytest.raises(ValueError, match="q"):
        m.midspan([np.nan, 0, 0, 0])


@pytest.mark.parametrize("gamma", [0.05, 0.2371, 0.6])
def test_operators_derivatives_match_finite_differences(gamma):
    """d/dgamma of M, C, K, f, Omega from GalerkinModel.operators against central differences of
    fresh models (each built at its own speed)."""
    p = BeltParameters(Ee=400.0, Ev=25.0, forcing_convention="printed")
    ops = GalerkinModel(p, 0.3, n_modes=5, linear_damping=0.01).operators(gamma)
    e = 1e-6
    lo, hi = (GalerkinModel(p, gamma + s, n_modes=5, linear_damping=0.01) for s in (-e, e))
    fd = lambda a, b: (b - a) / (2 * e)  # noqa: E731
    np.testing.assert_allclose(ops.dC, fd(lo.gyroscopic, hi.gyroscopic), atol=1e-6)
    np.testing.assert_allclose(ops.dK, fd(lo.stiffness, hi.stiffness), atol=1e-5)
    np.testing.assert_allclose(ops.df, fd(lo.forcing, hi.forcing), rtol=1e-7)
    assert ops.dOmega == pytest.approx(fd(lo.Omega, hi.Omega), rel=1e-8)
    assert np.all(ops.dM == 0) and np.all(ops.M == np.eye(5))
    np.testing.assert_allclose(ops.C, GalerkinModel(p, gamma, n_modes=5, linear_damping=0.01).gyroscopic
                               + 0.01 * np.eye(5), rtol=1e-13, atol=1e-15)


def test_operators_reject_bad_speed():
    m = GalerkinModel(BeltParameters(Ee=1.0), 0.2, n_modes=2)
    for bad in (0.0, 1.0, -0.1, [0.2, 0.3]):
        with pytest.raises(ValueError, match="gamma"):
            m.operators(bad)


def test_model_of_a_problem_is_the_model_of_its_fields():
    p = BeltParameters(Ee=400.0, Ev=25.0)
    a = GalerkinModel(p, 0.23, n_modes=5, model="quasi-static", viscous="paper", linear_damping=0.01)
    b = GalerkinModel.from_problem(BeltProblem(p, model="quasi-static", viscous="paper", linear_damping=0.01), 0.23, 5)
    for name in ("mass", "gyroscopic", "stiffness", "damping", "forcing"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    q = 0.01 * np.random.default_rng(0).standard_normal((3, 5))
    assert np.array_equal(a.restoring_force(q, q), b.restoring_force(q, q))
    assert GalerkinModel.from_problem(p, 0.23, 5).model == "full"          # bare parameters: the full model
    with pytest.raises(ValueError, match="n_modes"):
        GalerkinModel.from_problem(p, 0.23, n_modes=0)
    with pytest.raises(ValueError, match="problem"):
        GalerkinModel.from_problem("belt", 0.23, 5)


@pytest.mark.parametrize("case", [dict(Ev=25.0), dict(Ev=0.0), dict(Ev=25.0, slope="total"),
                                  dict(Ev=25.0, model="quasi-static"),
                                  dict(Ev=25.0, model="quasi-static", viscous="paper"),
                                  dict(Ev=25.0, kelvin="material"), dict(Ee=0.0, Ev=25.0)])
def test_stage_function_is_the_restoring_force_regrouped(case):
    """The fused stage function of the DNS (one product per stage) against the model's restoring force and its
    linear operators: the same q'' = F - (G + D) qdot - K q - r(q, qdot) at every half step."""
    case = dict(case)
    kelvin = case.pop("kelvin", "partial")
    params = BeltParameters(Ee=case.pop("Ee", 400.0), Ev=case.pop("Ev"), kelvin=kelvin)
    model = GalerkinModel(params, 0.25, n_modes=6, **case)
    n = model.n_modes
    tau = np.linspace(0.0, model.period, 9)
    force = model.external_force(tau)
    chord = None if model.slope == "w" else np.stack(model.chord(tau), axis=1)[:, :, None]
    k = model.stage_function(force, chord)
    rng = np.random.default_rng(3)
    for i in range(tau.size):
        y = 0.05 * rng.standard_normal(2 * n)
        q, qd = y[:n], y[n:]
        r = model.restoring_force(q, qd, tau=tau[i] if model.slope == "total" else None)
        acc = force[i] - model.stiffness @ q - (model.gyroscopic + model.damping) @ qd - r
        np.testing.assert_allclose(k(i, y), np.concatenate([qd, acc]), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("model,kelvin,slope", [("full", "partial", "w"), ("full", "partial", "total"),
                                                ("quasi-static", "partial", "w"), ("full", "material", "w"),
                                                ("quasi-static", "material", "w"), ("full", "partial", "w0")])
def test_restoring_samples_is_restoring_force(model, kelvin, slope):
    """The unchecked restoring_samples (the solvers' inner loops) against the checked restoring_force,
    restoring_jacobians and restoring_dgamma: the same numbers (one implementation), the Jacobians also against
    central differences; chord_at against chord; midspan_basis and grid_basis against midspan and spatial_max.
    "w0": E_v = 0 (the elastic branch of the fused Jacobians)."""
    p = BeltParameters(Ee=400.0, Ev=0.0 if slope == "w0" else 25.0, kelvin=kelvin)
    m = GalerkinModel(p, 0.3, n_modes=5, model=model, slope="w" if slope == "w0" else slope)
    rng = np.random.default_rng(3)
    q, qd = 0.01 * rng.standard_normal((4, 5)), 0.05 * rng.standard_normal((4, 5))
    tau = np.linspace(0.0, 1.0, 4)
    chord = m.chord_at(m.Omega * tau) if m.slope == "total" else None
    if chord is not None:
        np.testing.assert_array_equal(np.stack(chord), np.stack(m.chord(tau)))
    t = tau if m.slope == "total" else None
    r, jq, jqd = m.restoring_samples(q, qd, 0.35, chord, jacobian=True)
    np.testing.assert_array_equal(m.restoring_samples(q, qd, 0.35, chord), m.restoring_force(q, qd, 0.35, tau=t))
    np.testing.assert_allclose(r, m.restoring_force(q, qd, 0.35, tau=t), rtol=1e-14, atol=1e-18)
    ref_q, ref_qd = m.restoring_jacobians(q, qd, 0.35, tau=t)
    np.testing.assert_array_equal(jq, ref_q)
    np.testing.assert_array_equal(jqd, ref_qd)
    h = 1e-6
    for k in range(5):
        e = np.zeros(5)
        e[k] = h
        fd_q = (m.restoring_samples(q + e, qd, 0.35, chord) - m.restoring_samples(q - e, qd, 0.35, chord)) / (2 * h)
        fd_qd = (m.restoring_samples(q, qd + e, 0.35, chord) - m.restoring_samples(q, qd - e, 0.35, chord)) / (2 * h)
        scale = max(np.abs(jq).max(), np.abs(jqd).max(), 1e-12)
        assert np.abs(fd_q - jq[:, :, k]).max() < 1e-6 * scale
        assert np.abs(fd_qd - jqd[:, :, k]).max() < 1e-6 * scale
    rg = m.restoring_dgamma_samples(q)
    if kelvin == "partial":
        assert rg is None and not np.any(m.restoring_dgamma(q, qd))
    else:
        np.testing.assert_array_equal(rg, m.restoring_dgamma(q, qd))
    np.testing.assert_array_equal(q @ m.midspan_basis, m.midspan(q))
    np.testing.assert_array_equal(np.max(np.abs(q @ m.grid_basis.T), axis=1), m.spatial_max(q))
