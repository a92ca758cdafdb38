"""The Galerkin option ``slope="total"``: the Kelvin stress from the belt's slope V_xi = w_xi + s(tau) (issue 10
item 4).

Independent routes: the weak-form integral evaluated by Gauss-Legendre on the strong-form slope (not the
model's trapezoidal nodes), the chord from the end motion behind eq. (5) (V - w = s xi, read off the forcing
by re-deriving it from the chord), finite-difference Jacobians, and the DNS with the option on.
"""
import numpy as np
import pytest

from beltvib import BeltParameters
from beltvib.model.excitation import forcing_shape
from beltvib.solvers.galerkin import GalerkinModel, sine_basis
from beltvib.model.modes import gauss_legendre
from beltvib.solvers.simulate import steady_state, sweep
from beltvib.model.problem import BeltProblem
from beltvib.solvers.simulate import ShootingOptions

RNG = np.random.default_rng(7)


def _model(conv="derived", model="full", Ev=25.0, n=6, slope="total"):
    p = BeltParameters(Ee=400.0, Ev=Ev, e1=0.02, r1=0.0733, forcing_convention=conv)
    return GalerkinModel(p, 0.23, n_modes=n, model=model, slope=slope)


@pytest.mark.parametrize("conv", ["derived", "printed"])
def test_chord_is_the_end_motion_behind_the_forcing(conv):
    """The force of (5) is -(s'' xi + 2 gamma s') for the chord s(tau) xi: check it at several times."""
    m = _model(conv)
    tau = np.linspace(0.0, m.period, 7)
    s, sd = m.chord(tau)
    h = 1e-4 * m.period
    sdd = (m.chord(tau + h)[0] - 2 * s + m.chord(tau - h)[0]) / h**2
    assert np.allclose(sd, (m.chord(tau + h)[0] - m.chord(tau - h)[0]) / (2 * h), rtol=1e-6, atol=1e-12)
    for xi in (0.0, 0.3, 1.0):
        f0 = forcing_shape(xi, m.gamma, m.params.e1, m.params.r1, conv)
        force = 2.0 * np.real(f0 * np.exp(1j * m.Omega * tau))
        assert np.allclose(force, -(sdd * xi + 2.0 * m.gamma * sd), rtol=1e-5, atol=1e-9 * m.params.e1)
    amp = np.max(np.abs(m.chord(np.linspace(0.0, m.period, 4001))[0]))
    assert amp == pytest.approx(m.params.e1 * (1.0 if conv == "derived" else 2.0), rel=1e-3)


@pytest.mark.parametrize("model", ["full", "quasi-static"])
def test_restoring_force_is_the_weak_form_of_the_total_slope(model):
    m = _model(model=model)
    q = 3e-3 * RNG.standard_normal((3, m.n_modes))
    qd = 3e-2 * RNG.standard_normal((3, m.n_modes))
    tau = np.array([0.1, 0.7, 1.9]) * m.period
    s, sd = m.chord(tau)
    xg, wg = gauss_legendre(80)
    dphi = sine_basis(m.n_modes, xg, 1)
    V = q @ dphi.T + s[:, None]                      # V_xi
    Vd = qd @ dphi.T + sd[:, None]                   # V_xi,tau
    ee, ev = m.params.Ee, m.params.Ev
    if model == "full":
        sigma = 0.5 * ee * V**2 + ev * V * Vd        # eqs. (8), (12) with the belt's slope
        expected = (wg * sigma * V) @ dphi           # int sigma V_xi phi_j'
    else:
        eps = 0.5 * (wg * V**2).sum(axis=1)
        eps_d = (wg * V * Vd).sum(axis=1)
        phi2 = sine_basis(m.n_modes, xg, 2)
        w_xx = q @ phi2.T                            # V_xixi = w_xixi (the chord is straight)
        expected = -((ee * eps + ev * eps_d)[:, None] * (wg * w_xx)) @ sine_basis(m.n_modes, xg)
    got = m.restoring_force(q, qd, tau=tau)
    assert np.allclose(got, expected, rtol=1e-10, atol=1e-14 * np.max(np.abs(expected)))
    # the chord matters: the paper's N(w) differs by far more than the tolerance
    w_only = _model(model=model, slope="w").restoring_force(q, qd)
    assert np.max(np.abs(w_only - got)) > 1e-3 * np.max(np.abs(got))
    # rhs uses the same force at its time
    y = np.concatenate([q[1], qd[1]])
    acc = m.rhs(tau[1], y)[m.n_modes:]
    lin = m.external_force(tau[1]) - qd[1] @ (m.gyroscopic + m.damping).T - m.stiffness @ q[1]
    assert np.allclose(acc, lin - got[1], rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("model", ["full", "quasi-static"])
def test_total_slope_jacobians_match_finite_differences(model):
    m = _model(model=model)
    q = 3e-3 * RNG.standard_normal(m.n_modes)
    qd = 3e-2 * RNG.standard_normal(m.n_modes)
    tau = 0.37 * m.period
    jq, jqd = m.restoring_jacobians(q, qd, tau=tau)
    h = 1e-7
    for j in range(m.n_modes):
        e = np.zeros(m.n_modes)
        e[j] = h
        fq = (m.restoring_force(q + e, qd, tau=tau) - m.restoring_force(q - e, qd, tau=tau)) / (2 * h)
        fqd = (m.restoring_force(q, qd + e, tau=tau) - m.restoring_force(q, qd - e, tau=tau)) / (2 * h)
        assert np.allclose(jq[:, j], fq, rtol=1e-6, atol=1e-9 * np.max(np.abs(jq)))
        assert np.allclose(jqd[:, j], fqd, rtol=1e-6, atol=1e-9 * np.max(np.abs(jqd)))


def test_total_slope_input_validation():
    m = _model()
    q = np.zeros(m.n_modes)
    with pytest.raises(ValueError, match="tau = None"):
        m.restoring_force(q, q)
    with pytest.raises(ValueError, match="tau has shape"):
        m.restoring_force(np.zeros((3, m.n_modes)), np.zeros((3, m.n_modes)), tau=[0.0, 1.0])
    with pytest.raises(ValueError, match="slope"):
        _model(slope="V")
    with pytest.raises(ValueError, match="slope = 'total' is not allowed"):
        GalerkinModel(BeltParameters(Ee=400.0, Ev=25.0), 0.2, n_modes=4, model="quasi-static", viscous="paper",
                      slope="total")
    with pytest.raises(ValueError, match="slope"):
        steady_state(BeltProblem(BeltParameters(Ee=400.0, Ev=25.0), slope="both"), 0.2, n_modes=4)
    # slope "w" ignores tau (the paper's N(w) does not depend on the phase)
    w = _model(slope="w")
    qq = 1e-3 * np.ones(w.n_modes)
    assert np.array_equal(w.restoring_force(qq, qq, tau=0.3), w.restoring_force(qq, qq))


def test_dns_with_total_slope_is_a_steady_state_of_its_own_model():
    """The shooting solution with slope "total" is periodic under plain integration of the same rhs
    (scipy's RK45, an independent integrator), and the belt displacement V adds the chord s/2 at midspan."""
    from scipy.integrate import solve_ivp
    p = BeltParameters(Ee=400.0, Ev=25.0, e1=0.00083, r1=0.0733, forcing_convention="printed")
    st = steady_state(BeltProblem(p, slope="total"), 0.2, n_modes=4, options=ShootingOptions(h_omega=0.1))
    assert st.converged and st.model.slope == "total"
    sol = solve_ivp(st.model.rhs, (0.0, st.model.period), st.y0, rtol=1e-11, atol=1e-15)
    # RK4 error at h_omega = 0.1 is ~5e-8 relative (4e-5 at 0.5, fourth order); a wrong chord phase is ~1e-3
    assert np.allclose(sol.y[:, -1], st.y0, rtol=0, atol=5e-7 * np.max(np.abs(st.y0)))
    st_w = steady_state(p, 0.2, n_modes=4, options=ShootingOptions(h_omega=0.1))
    assert abs(st.midspan_amplitude - st_w.midspan_amplitude) > 1e-6 * st_w.midspan_amplitude
    v = st.belt_midspan
    assert np.allclose(v, st.model.midspan(st.q) + 0.5 * st.model.chord(st.tau)[0])
    assert st.belt_midspan_amplitude >= np.max(np.abs(v)) * (1 - 1e-12)


def test_sweep_passes_the_slope_and_reports_the_belt_amplitude():
    p = BeltParameters(Ee=400.0, Ev=25.0)
    a = sweep(BeltProblem(p, slope="total"), [0.1, 0.11], n_modes=4, refine=0, options=ShootingOptions(h_omega=1.0))
    b = sweep(p, [0.1, 0.11], n_modes=4, refine=0, options=ShootingOptions(h_omega=1.0))
    assert a.slope == "total" and b.slope == "w"
    assert not np.allclose(a.midspan_amplitude, b.midspan_amplitude, rtol=1e-7, atol=0)
    # off resonance the chord dominates the belt's displacement (issue 10 item 4): |V(1/2)| > 3 |w(1/2)| at gamma = 0.1
    assert a.belt_midspan_amplitude[0] > 4.0 * a.midspan_amplitude[0]
    assert np.all(a.belt_midspan_amplitude > 3.0 * a.midspan_amplitude)


@pytest.mark.parametrize("conv", ["derived", "printed"])
def test_harmonic_balance_with_total_slope_agrees_with_dns(conv):
    """HB (H = 5) and shooting with slope "total" agree near the resonance, and both differ from slope "w"."""
    from beltvib.solvers.harmonic_balance import periodic_state
    p = BeltParameters(Ee=400.0, Ev=25.0, e1=0.00083, r1=0.0733, forcing_convention=conv)
    g = 0.21
    dns = steady_state(BeltProblem(p, slope="total"), g, n_modes=4, options=ShootingOptions(h_omega=0.25))
    dns_w = steady_state(p, g, n_modes=4, options=ShootingOptions(h_omega=0.25))
    hb = periodic_state(BeltProblem(p, slope="total"), g, n_modes=4, harmonics=5)
    hb_w = periodic_state(p, g, n_modes=4, harmonics=5)
    assert hb.midspan_amplitude == pytest.approx(dns.midspan_amplitude, rel=2e-5)
    assert hb_w.midspan_amplitude == pytest.approx(dns_w.midspan_amplitude, rel=2e-5)
    assert abs(hb.midspan_amplitude - hb_w.midspan_amplitude) > 1e-4 * hb_w.midspan_amplitude


def test_harmonic_balance_total_slope_gamma_derivative_matches_finite_differences():
    from beltvib.solvers.harmonic_balance import HarmonicBalanceSystem
    p = BeltParameters(Ee=400.0, Ev=25.0, e1=0.002, r1=0.0733)
    m = GalerkinModel(p, 0.2, 3, slope="total")
    bal = HarmonicBalanceSystem(m, 3, 14)
    x = 1e-3 * RNG.standard_normal(bal.size)
    _, _, rg = bal.residual(x, 0.21)
    h = 1e-6
    fd = (bal.residual(x, 0.21 + h, jacobian=False) - bal.residual(x, 0.21 - h, jacobian=False)) / (2 * h)
    assert np.allclose(rg, fd, rtol=1e-6, atol=1e-8 * np.max(np.abs(rg)))


def test_harmonic_balance_total_slope_stability_hill_matches_monodromy():
    """With the chord the orbit has even harmonics (no symmetric split): Hill's exponents and the RK4 monodromy
    matrix along the orbit (the chord at the RK4 stage phases) give the same largest multiplier."""
    from beltvib.solvers.harmonic_balance import periodic_state
    p = BeltParameters(Ee=400.0, Ev=25.0, e1=0.00083, r1=0.0733, forcing_convention="printed")
    # H = 9: the Hill truncation error is ~1e-8 here (4e-4 at H = 5, the same for slope "w")
    a = periodic_state(BeltProblem(p, slope="total"), 0.22, n_modes=4, harmonics=9, stability="hill")
    b = periodic_state(BeltProblem(p, slope="total"), 0.22, n_modes=4, harmonics=9, stability="floquet", h_omega=0.1)
    w = periodic_state(p, 0.22, n_modes=4, harmonics=9, stability="hill")
    assert a.converged and b.converged
    assert a.floquet_max == pytest.approx(b.floquet_max, abs=1e-7)
    assert abs(a.floquet_max - w.floquet_max) > 1e-5          # the chord changes the multipliers
    assert a.stable == b.stable
