"""Tests of the fast harmonic balance (issue #14 item 3): the odd-harmonic basis against the full basis (the
implementation before it), the half-period AFT and monodromy, the batched Floquet multipliers against the
per-point ones and against an independent monodromy (simulate.period_map), the structured RK4 step matrices,
the even-harmonic check and the inputs.  Each comparison is tight enough to fail on a wrong basis, phase,
sign or step count (the tolerances are stated next to the measured agreement)."""
import warnings

import numpy as np
import pytest

from beltvib import BeltParameters
from beltvib.solvers import harmonic_balance as hb
from beltvib.solvers import simulate
from beltvib.solvers.galerkin import GalerkinModel
from beltvib.numerics.monodromy import ordered_product, rk4_step_matrices, rk4_step_matrices_second_order
from beltvib.model.problem import BeltProblem

PARAMS = BeltParameters(Ee=400.0, Ev=25.0)


def _pair(params=PARAMS, n_modes=4, harmonics=5, model="full", viscous="derived", slope="w", n_time=None):
    m = GalerkinModel(params, 0.2, n_modes=n_modes, model=model, viscous=viscous, slope=slope)
    nt = 4 * harmonics + 2 if n_time is None else n_time
    return hb.HarmonicBalanceSystem(m, harmonics, nt, "full"), hb.HarmonicBalanceSystem(m, harmonics, nt, "odd")


def _odd_harmonic(full):
    """Rows of the full layout [X_0, X_1c, X_1s, ..., X_Hc, X_Hs] (harmonic (r + 1) // 2 on row r) of odd harmonics."""
    return ((np.arange(full.nc) + 1) // 2) % 2 == 1


def _odd_rows(full):
    """Flat indices (row r, mode j -> r N + j) of the full basis's unknowns on the odd harmonics."""
    return np.concatenate([np.arange(r * full.N, (r + 1) * full.N) for r in np.flatnonzero(_odd_harmonic(full))])


def _odd_state(full, seed=2, size=0.01):
    """Random coefficients with the odd harmonics only, in the full layout."""
    X = np.zeros((full.nc, full.N))
    odd = _odd_harmonic(full)
    X[odd] = size * np.random.default_rng(seed).standard_normal((int(odd.sum()), full.N))
    return X


# --------------------------------------------------------------------------------------- the odd basis
@pytest.mark.parametrize("kw", [dict(), dict(model="quasi-static"), dict(model="quasi-static", viscous="paper"),
                                dict(slope="total"), dict(params=BeltParameters(Ee=400.0, Ev=25.0, kelvin="material")),
                                dict(n_time=25), dict(harmonics=4)])
def test_odd_residual_is_the_full_residual_on_odd_rows(kw):
    """R, dR/dX and dR/dgamma of the odd basis are the rows/columns of the full basis at the odd harmonics
    (measured ~2e-15 relative), and the full residual of an odd state has no even-harmonic rows (the
    symmetry that makes the odd subspace invariant; ~1e-14 relative)."""
    full, odd = _pair(**kw)
    X = _odd_state(full)
    Rf, Jf, gf = full.residual(X.ravel(), 0.23)
    Ro, Jo, go = odd.residual(odd.from_full(X), 0.23)
    idx = _odd_rows(full)
    assert np.max(np.abs(Rf[idx] - Ro)) < 1e-12 * np.max(np.abs(Rf))
    assert np.max(np.abs(Jf[np.ix_(idx, idx)] - Jo)) < 1e-12 * np.max(np.abs(Jf))
    assert np.max(np.abs(gf[idx] - go)) < 1e-12 * np.max(np.abs(gf))
    even = np.setdiff1d(np.arange(full.size), idx)
    assert np.max(np.abs(Rf[even])) < 1e-11 * np.max(np.abs(Rf))
    # the coupling of odd and even perturbations vanishes too (J block-diagonal in the parity)
    assert np.max(np.abs(Jf[np.ix_(even, idx)])) < 1e-11 * np.max(np.abs(Jf))


def test_odd_basis_layout_round_trip_and_force_on_the_first_harmonic():
    full, odd = _pair(harmonics=5)
    X = _odd_state(full)
    np.testing.assert_array_equal(odd.to_full(odd.from_full(X)), X)
    assert list(odd.hs) == [1, 3, 5] and odd.nc == 6 and odd.size == 6 * full.N
    F = odd.force(0.23).reshape(odd.nc, odd.N)
    assert np.all(F[2:] == 0) and np.any(F[0] != 0)
    np.testing.assert_array_equal(odd.to_full(odd.force(0.23)), full.force(0.23).reshape(full.nc, full.N))


def test_half_period_aft_has_no_aliasing_and_too_few_samples_alias():
    """The odd basis samples half a period (n_time / 2 phases): exact with n_time = 4H + 2 (the same residual
    as 64 samples, ~1e-15), wrong with n_time = 4H (aliasing of the 3H harmonics of the cubic)."""
    m = GalerkinModel(PARAMS, 0.2, n_modes=4)
    exact = hb.HarmonicBalanceSystem(m, 3, 14, "odd")
    fine = hb.HarmonicBalanceSystem(m, 3, 64, "odd")
    coarse = hb.HarmonicBalanceSystem(m, 3, 12, "odd")
    assert exact.half and exact.theta.size == 7
    x = 0.02 * np.random.default_rng(5).standard_normal(exact.size)
    r_f = fine.residual(x, 0.25, False)
    assert np.max(np.abs(exact.residual(x, 0.25, False) - r_f)) < 1e-12 * np.max(np.abs(r_f))
    assert np.max(np.abs(coarse.residual(x, 0.25, False) - r_f)) > 1e-6 * np.max(np.abs(r_f))


CURVES = [
    ("damped", PARAMS, dict(n_modes=4, harmonics=3)),
    ("undamped", BeltParameters(Ee=400.0, Ev=0.0), dict(n_modes=4, harmonics=3)),
    ("quasi-static", BeltProblem(PARAMS, model="quasi-static"), dict(n_modes=4, harmonics=3)),
    ("material", BeltParameters(Ee=400.0, Ev=25.0, kelvin="material"), dict(n_modes=3, harmonics=5)),
    ("total slope", BeltProblem(PARAMS, slope="total"), dict(n_modes=3, harmonics=3)),
]


@pytest.mark.parametrize("name,params,kw", CURVES, ids=[c[0] for c in CURVES])
def test_odd_curve_is_the_full_curve(name, params, kw):
    """The whole continuation in the odd basis against the full basis: the same points (the step control sees
    the same scaled problem), folds, amplitudes, Floquet maxima and stability flags, to round-off (measured:
    gamma ~1e-15, amplitudes ~1e-14, floquet_max ~1e-12; the undamped curve, with its near-neutral
    multipliers and folds refined to |t_gamma| < 1e-7, to ~5e-10 in gamma).  A missing harmonic or a wrong
    phase moves the curve by 1e-3 or more."""
    span = (0.15, 0.4) if name == "undamped" else (0.2, 0.27)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", hb.ContinuationWarning)
        # the multipliers of every point (the default computes them where stability can change: test_hb_stability)
        full = hb.continuation(params, span, basis="full", stability_points="every", **kw)
        odd = hb.continuation(params, span, stability_points="every", **kw)
    assert odd.basis == "odd" and full.basis == "full"
    assert odd.gamma.size == full.gamma.size and odd.n_branches == full.n_branches
    assert np.max(np.abs(odd.gamma - full.gamma)) < 1e-8
    assert odd.folds.size == full.folds.size and np.max(np.abs(odd.folds - full.folds), initial=0.0) < 1e-8
    assert np.max(np.abs(odd.midspan_amplitude / full.midspan_amplitude - 1)) < 1e-7
    assert np.max(np.abs(odd.max_amplitude / full.max_amplitude - 1)) < 1e-7
    assert np.max(np.abs(odd.midspan_harmonics - full.midspan_harmonics)) < 1e-7 * np.max(full.midspan_harmonics)
    assert np.max(np.abs(odd.floquet_max - full.floquet_max)) < 1e-6
    np.testing.assert_array_equal(odd.stable, full.stable)
    # the coefficients in the full layout: even harmonics exactly zero, odd ones those of the full basis
    assert odd.coefficients.shape == full.coefficients.shape
    assert np.all(odd.coefficients[:, 0::2][:, ::2] == 0)            # X_0, X_2c, X_4c ... rows 0, 4, 8
    assert np.max(np.abs(odd.coefficients - full.coefficients)) < 1e-7 * np.max(np.abs(full.coefficients))
    assert np.max(np.abs(full.coefficients[:, [0, 3, 4]])) < 1e-12 * np.max(np.abs(full.coefficients))


def test_periodic_state_odd_and_full_agree_and_drop_even_guesses():
    full = hb.periodic_state(PARAMS, 0.235, n_modes=4, harmonics=5, basis="full")
    odd = hb.periodic_state(PARAMS, 0.235, n_modes=4, harmonics=5)
    assert odd.converged and full.converged
    assert np.max(np.abs(odd.coefficients - full.coefficients)) < 1e-12 * np.max(np.abs(full.coefficients))
    assert odd.midspan_amplitude == pytest.approx(full.midspan_amplitude, rel=1e-12)
    assert odd.floquet_max == pytest.approx(full.floquet_max, abs=1e-10)
    x0 = full.coefficients.copy()
    x0[0] += 1e-3                                                   # an even (constant) part: dropped
    again = hb.periodic_state(PARAMS, 0.235, n_modes=4, harmonics=5, x0=x0)
    assert again.iterations <= 1 and np.all(again.coefficients[[0, 3, 4, 7, 8]] == 0)


def test_hill_in_the_odd_basis_is_hill_in_the_full_basis():
    full, odd = _pair(harmonics=5)
    st = hb.periodic_state(PARAMS, 0.235, n_modes=4, harmonics=5)
    lf = full.hill_exponents(st.coefficients.ravel(), 0.235)
    lo = odd.hill_exponents(odd.from_full(st.coefficients), 0.235)
    np.testing.assert_allclose(np.sort_complex(lo), np.sort_complex(lf), rtol=0, atol=1e-10 * np.max(np.abs(lf)))


# --------------------------------------------------------------------------------------- Floquet multipliers
def test_rk4_second_order_step_matrices_are_the_general_ones():
    rng = np.random.default_rng(0)
    for N, s in ((1, 3), (4, 7), (6, 5)):
        b = [rng.standard_normal((s, N, 2 * N)) for _ in range(3)]
        A = []
        for bb in b:
            a = np.zeros((s, 2 * N, 2 * N))
            a[:, :N, N:] = np.eye(N)
            a[:, N:] = bb
            A.append(a)
        for h in (0.01, 0.1 * rng.random(s)):
            hh = h if np.ndim(h) == 0 else h[:, None, None]
            ref = rk4_step_matrices(A[0], A[1], A[1], A[2], hh)
            got = rk4_step_matrices_second_order(b[0], b[1], b[1], b[2], h)
            assert np.max(np.abs(got - ref)) < 1e-14 * np.max(np.abs(ref))
    # a wrong stage (b1 for b4) is seen
    bad = rk4_step_matrices_second_order(b[0], b[1], b[1], b[0], 0.1)
    assert np.max(np.abs(bad - rk4_step_matrices(A[0], A[1], A[1], A[2], 0.1))) > 1e-6


def test_half_period_monodromy_is_the_full_period_one():
    """Odd basis: A(theta + pi) = A(theta); with an even step count Phi_T = Phi_{T/2}^2, with an odd one the full
    period from half the phases.  Both against the full basis (which integrates the whole period from all
    phases), at speeds whose step counts are even and odd."""
    full, odd = _pair(n_modes=4, harmonics=5)
    seen = set()
    for g in np.linspace(0.2, 0.27, 9):
        with warnings.catch_warnings():                  # a Newton failure is fine: the same x in both bases
            warnings.simplefilter("ignore", hb.ContinuationWarning)
            st = hb.periodic_state(PARAMS, float(g), n_modes=4, harmonics=5)
        steps, half = odd.step_matrices(odd.from_full(st.coefficients), float(g), 0.5)
        seen.add(half)
        mf = full.monodromy(st.coefficients.ravel(), float(g), 0.5)
        mo = odd.monodromy(odd.from_full(st.coefficients), float(g), 0.5)
        assert np.max(np.abs(mo - mf)) < 1e-10 * np.max(np.abs(mf))
        mu_f = np.sort_complex(np.linalg.eigvals(mf))
        mu_o = np.sort_complex(odd.floquet_multipliers(odd.from_full(st.coefficients), float(g), 0.5))
        assert np.max(np.abs(mu_o - mu_f)) < 1e-9
    assert seen == {True, False}                     # both branches of the step count were exercised


@pytest.mark.parametrize("basis,params,slope", [("odd", PARAMS, "w"), ("full", PARAMS, "w"),
                                                ("odd", BeltParameters(Ee=400.0, Ev=25.0, kelvin="material"), "w"),
                                                ("odd", PARAMS, "total")])
def test_batched_multipliers_equal_per_point_multipliers(basis, params, slope):
    """floquet_multipliers_many (all points in a few batched calls, small chunks to cross their boundaries)
    against floquet_multipliers point by point (measured ~1e-14)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", hb.ContinuationWarning)
        cv = hb.continuation(BeltProblem(params, slope=slope), (0.2, 0.27), n_modes=4, harmonics=3, basis=basis,
                             stability="none")
    assert np.all(np.isnan(cv.floquet_max)) and not cv.stable.any()
    bal = hb.HarmonicBalanceSystem(GalerkinModel(params, 0.2, n_modes=4, slope=slope), 3, 14, basis)
    xs = np.stack([bal.from_full(c) for c in cv.coefficients])
    many = bal.floquet_multipliers_many(xs, cv.gamma, 0.5, budget=3000)
    one = np.stack([bal.floquet_multipliers(x, g, 0.5) for x, g in zip(xs, cv.gamma)])
    assert np.max(np.abs(np.sort_complex(many) - np.sort_complex(one))) < 1e-11


def test_curve_multipliers_against_an_independent_monodromy():
    """The curve's floquet_max (batched, half-period products) against simulate.period_map (orbit and
    variational equation integrated together by the DNS stepper from the HB state) on the stable upper and
    the unstable middle branch; H = 9 so that the orbit is that of the ODE (see test_harmonic_balance)."""
    curve = hb.continuation(PARAMS, (0.2, 0.26), n_modes=4, harmonics=9, stability_points="every")
    f = np.flatnonzero(curve.is_fold)
    upper = int(np.argmax(curve.stable & (curve.gamma > 0.236)))
    for idx, stable in ((upper, True), ((f[0] + f[1]) // 2, False)):
        g = float(curve.gamma[idx])
        m = GalerkinModel(PARAMS, g, n_modes=4)
        st = hb.periodic_state(PARAMS, g, n_modes=4, harmonics=9, x0=curve.coefficients[idx])
        _, phi, _ = simulate.period_map(m, st.y0, simulate.n_steps_for(m, 0.25), monodromy=True)
        mu_dns = np.max(np.abs(np.linalg.eigvals(phi)))
        assert bool(curve.stable[idx]) == stable == bool(mu_dns <= 1 + 1e-6)
        assert curve.floquet_max[idx] == pytest.approx(mu_dns, abs=1e-3)


# --------------------------------------------------------------------------------------- even check, inputs
def test_even_check_finds_the_symmetric_orbit_isolated():
    cv = hb.continuation(PARAMS, (0.2, 0.27), n_modes=3, harmonics=3, check_even=True)
    assert 0.0 <= cv.even_harmonics < 1e-9
    assert np.isnan(hb.continuation(PARAMS, (0.2, 0.27), n_modes=3, harmonics=3).even_harmonics)


def test_even_check_reports_failure_not_round_off():
    """The check reports what a full-basis Newton leaves in the even harmonics; a Newton that does not converge
    (an unreachable tolerance) is reported as inf, never as round-off."""
    bal = hb.HarmonicBalanceSystem(GalerkinModel(PARAMS, 0.2, n_modes=3), 3, 14, "odd")
    st = hb.periodic_state(PARAMS, 0.235, n_modes=3, harmonics=3)
    assert hb.even_harmonic_content(bal, [bal.from_full(st.coefficients)], [0.235], 1e-10) < 1e-9
    assert hb.even_harmonic_content(bal, [bal.from_full(st.coefficients)], [0.235], 1e-30) == float("inf")


@pytest.mark.parametrize("kwargs,name", [(dict(basis="even"), "basis"), (dict(check_even=1), "check_even"),
                                         (dict(stability="none", basis=3), "basis")])
def test_new_options_are_validated(kwargs, name):
    with pytest.raises(ValueError, match=name):
        hb.continuation(PARAMS, (0.2, 0.27), n_modes=3, harmonics=1, **kwargs)


def test_periodic_state_validates_basis_and_stability():
    with pytest.raises(ValueError, match="basis"):
        hb.periodic_state(PARAMS, 0.2, basis="odd-only")
    with pytest.raises(ValueError, match="stability"):
        hb.periodic_state(PARAMS, 0.2, stability="monodromy")


def test_continuation_without_levels_is_converged(tmp_path):
    """Without (N, H) the curve is converged by the stated relative criterion: the levels are refined until two
    agree, recorded on the result; the old default (8, 3) misses that curve's peak by more than the criterion."""
    from beltvib.numerics import readout

    span = (0.2, 0.27)
    c = hb.continuation(PARAMS, span, stability="none")
    assert c.levels[0] == hb.LEVELS[0] and (c.n_modes, c.harmonics) == c.levels[-1] and len(c.levels) >= 2
    assert c.levels_agree and set(c.last_change) == {"peak", "lower", "upper"}
    assert max(c.last_change.values()) < hb.LEVEL_RTOL
    old = hb.continuation(PARAMS, span, n_modes=8, harmonics=3, stability="none")
    assert abs(readout.peak(old).value / readout.peak(c).value - 1) > hb.LEVEL_RTOL
    # explicit levels: that one curve, nothing recorded, the CSV as before
    ex = hb.continuation(PARAMS, span, n_modes=c.n_modes, harmonics=c.harmonics, stability="none")
    np.testing.assert_array_equal(ex.gamma, c.gamma)
    assert ex.levels == () and ex.levels_agree is None and ex.last_change == {}
    ex.to_csv(tmp_path / "ex.csv")
    c.to_csv(tmp_path / "c.csv")
    assert "refined until two agree" not in (tmp_path / "ex.csv").read_text()
    assert "refined until two agree" in (tmp_path / "c.csv").read_text()
    # one of the two given: only the other is refined
    h = hb.continuation(PARAMS, span, n_modes=4, stability="none")
    assert all(n == 4 for n, _ in h.levels) and h.levels_agree
    with pytest.raises(ValueError, match="stability"):
        hb.continuation(PARAMS, span, stability="lyapunov")


def test_seed_states_follow_the_branch_of_the_given_state_only():
    """A state of a coarser curve seeds one branch at a finer level: the undamped backbone at its end of the span,
    which the default seeds (linear response at the span ends) do not reach from inside the span, and nothing else."""
    continuation = hb.continuation
    from beltvib.studies.analysis import hb_states_at
    p = BeltParameters(Ee=400.0, Ev=0.0)
    coarse = continuation(p, (0.1, 0.4), n_modes=4, harmonics=3, stability="none")
    top = max(hb_states_at(coarse, 0.3), key=lambda s: s.midspan_amplitude)
    seeded = continuation(p, (0.3, 0.4), n_modes=6, harmonics=3, stability="none",
                          seed_states=[(0.3, top.coefficients)])
    assert seeded.converged and seeded.n_branches == 1
    default = continuation(p, (0.3, 0.4), n_modes=6, harmonics=3, stability="none")
    # the seeded branch is the backbone: far above every state the default seeds find at the end of the span
    end = seeded.midspan_amplitude[np.isclose(seeded.gamma, 0.4)].max()
    assert end > 2.0 * default.midspan_amplitude.max()
    # at the coarse level the seeded branch is the coarse curve's backbone (the same states)
    again = continuation(p, (0.3, 0.4), n_modes=4, harmonics=3, stability="none", seed_states=[(0.3, top.coefficients)])
    ref = max(s.midspan_amplitude for s in hb_states_at(coarse, 0.4))
    assert again.midspan_amplitude.max() == pytest.approx(ref, rel=1e-6)
    with pytest.raises(ValueError, match="seed_states"):
        continuation(p, (0.3, 0.4), n_modes=4, harmonics=3, seed_states=[(0.2, top.coefficients)])
    with pytest.raises(ValueError, match="seed_states"):
        continuation(p, (0.3, 0.4), n_modes=4, harmonics=3, seed_states=[])
    with pytest.raises(ValueError, match="seed_states"):           # no refinement from one seed: levels explicit
        continuation(p, (0.3, 0.4), stability="none", seed_states=[(0.3, top.coefficients)])


# --------------------------------------------------------------------------------------- the Newton step's caches
def test_force_norm_follows_the_speed_and_the_forcing_scale():
    """max |F| is cached per (speed, forcing scale): the homotopy of the seeds changes the scale at one speed."""
    for bal in _pair():
        n = bal.force_norm(0.23)
        assert n == max(float(np.max(np.abs(bal.force(0.23)))), 1e-300)
        bal.force_scale = 0.25
        try:
            assert bal.force_norm(0.23) == pytest.approx(0.25 * n, rel=1e-15)
        finally:
            bal.force_scale = 1.0
        assert bal.force_norm(0.23) == n
        assert bal.force_norm(0.29) == pytest.approx(n * (0.29 / 0.23) ** 2, rel=1e-12)   # f grows with gamma^2


def test_residual_memo_is_by_value():
    """The memoised (R, J, Rg) is returned for an equal x (a copy) and recomputed for an x one ulp away."""
    full, odd = _pair()
    for bal in (full, odd):
        x = bal.from_full(_odd_state(full))
        R, J, Rg = bal.residual(x, 0.23)
        assert bal.residual(x.copy(), 0.23)[1] is J
        y = x.copy()
        y[3] = np.nextafter(y[3], np.inf)
        assert bal.residual(y, 0.23)[1] is not J
        np.testing.assert_array_equal(bal.residual(x, 0.23, jacobian=False), R)


def test_odd_jacobian_blocks_of_L_at_their_place():
    """dR/dX of the odd basis is the projected sample Jacobian plus L(gamma) on its harmonic blocks: against L formed
    densely by the block formulas (kron(I, K) + Omega kron(D, C) + Omega^2 kron(D^2, M)) from the operators."""
    full, odd = _pair(harmonics=5)
    x = odd.from_full(_odd_state(full))
    g = 0.23
    _, J, _ = odd.residual(x, g)
    q, qd = odd.samples(x, g)
    _, jq, jqd = odd.nonlinear(q, qd, g)
    o = odd.model.operators(g)
    L = np.kron(np.eye(odd.nc), o.K) + o.Omega * np.kron(odd.Dth, o.C) + o.Omega ** 2 * np.kron(odd.Dth @ odd.Dth, o.M)
    # sum_m P_cm (jq_m E_md + Omega jqd_m dE_md) at the (c, j), (d, n) place
    proj = np.einsum("cm,mjn,md->cjdn", odd.P, jq, odd.E) + o.Omega * np.einsum("cm,mjn,md->cjdn", odd.P, jqd, odd.dE)
    ref = proj.reshape(odd.size, odd.size) + L
    assert np.max(np.abs(J - ref)) < 1e-13 * np.max(np.abs(ref))


def test_speed_quadratics_against_the_operators():
    """The odd basis forms L, F, Omega and their gamma-derivatives from quadratics in gamma, the full basis from the
    operators at each speed: the forcing and its derivative, R, dR/dX and dR/dgamma (which carry L, dL/dgamma, Omega
    and dOmega/dgamma) agree on the odd rows across the speed range (measured ~1e-15 relative)."""
    full, odd = _pair(harmonics=5)
    idx = _odd_rows(full)
    X = _odd_state(full)
    for g in (0.11, 0.23, 0.39):
        for derivative in (False, True):
            ref = full.force(g, derivative)[idx]
            assert np.max(np.abs(odd.force(g, derivative) - ref)) <= 1e-13 * np.max(np.abs(ref))
        Rf, Jf, gf = full.residual(X.ravel(), g)
        Ro, Jo, go = odd.residual(odd.from_full(X), g)
        for a, b in ((Ro, Rf[idx]), (Jo, Jf[np.ix_(idx, idx)]), (go, gf[idx])):
            assert np.max(np.abs(a - b)) <= 1e-13 * np.max(np.abs(b))
