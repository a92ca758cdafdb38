"""Tests of beltvib.solvers.harmonic_balance: HB against DNS, the multiple-scales limit, convergence in H, continuation
through the folds, Floquet stability by two routes, determinism, input validation and the failure path."""
import io
import warnings

import numpy as np
import pytest

from beltvib import BeltParameters, response
from beltvib.solvers import harmonic_balance as hb
from beltvib.solvers import simulate
from beltvib.solvers.galerkin import GalerkinModel
from beltvib.numerics.readout import response_folds as ms_folds
from beltvib.model.problem import BeltProblem
from beltvib.numerics.continuation import ContinuationOptions
from beltvib.solvers.simulate import ShootingOptions

PARAMS = BeltParameters(Ee=400.0, Ev=25.0)


def _balance(params=PARAMS, n_modes=4, harmonics=3, model="full", viscous="derived", span=(0.1, 0.4)):
    m = GalerkinModel(params, span[0], n_modes=n_modes, model=model, viscous=viscous)
    return hb.HarmonicBalanceSystem(m, harmonics, 4 * harmonics + 2)


# --------------------------------------------------------------------------------------- building blocks
@pytest.mark.parametrize("gamma", [0.1, 0.2371, 0.4, 0.55])
def test_speed_operators_reproduce_fresh_models(gamma):
    """GalerkinModel.operators(gamma) of a model built at another speed equals a fresh model at gamma
    (moved here from the test of the former quadratic interpolation _SpeedFamily)."""
    ops = GalerkinModel(PARAMS, 0.1, n_modes=6).operators(gamma)
    m = GalerkinModel(PARAMS, gamma, n_modes=6)
    assert np.allclose(ops.C, m.gyroscopic, rtol=0, atol=1e-12 * np.abs(m.gyroscopic).max())
    assert np.allclose(ops.K, m.stiffness, rtol=1e-12, atol=1e-12)
    assert ops.Omega == pytest.approx(m.Omega, rel=1e-13)
    assert np.allclose(ops.f, m.forcing, rtol=1e-11, atol=0)


@pytest.mark.parametrize("model,viscous", [("full", "derived"), ("quasi-static", "derived"), ("quasi-static", "paper")])
def test_analytic_jacobians_match_finite_differences(model, viscous):
    bal = _balance(n_modes=5, harmonics=3, model=model, viscous=viscous)
    rng = np.random.default_rng(3)
    x = 0.01 * rng.standard_normal(bal.size)
    g = 0.23
    _, J, Rg = bal.residual(x, g)
    e = 1e-7
    eye = np.eye(bal.size)
    J_fd = np.stack([(bal.residual(x + e * eye[i], g, False) - bal.residual(x - e * eye[i], g, False)) / (2 * e)
                     for i in range(bal.size)], axis=1)
    Rg_fd = (bal.residual(x, g + 1e-6, False) - bal.residual(x, g - 1e-6, False)) / 2e-6
    assert np.max(np.abs(J - J_fd)) < 1e-7 * np.max(np.abs(J))
    assert np.max(np.abs(Rg - Rg_fd)) < 1e-6 * np.max(np.abs(Rg))


def test_aft_projection_has_no_aliasing():
    """n_time = 4H + 2 gives the same residual as a much finer time grid (the force is cubic)."""
    m = GalerkinModel(PARAMS, 0.1, n_modes=4)
    coarse, fine = hb.HarmonicBalanceSystem(m, 3, 14), hb.HarmonicBalanceSystem(m, 3, 64)
    x = 0.02 * np.random.default_rng(5).standard_normal(coarse.size)
    r_c, r_f = coarse.residual(x, 0.25, False), fine.residual(x, 0.25, False)
    assert np.max(np.abs(r_c - r_f)) < 1e-12 * np.max(np.abs(r_f))
    aliased = hb.HarmonicBalanceSystem(m, 3, 10).residual(x, 0.25, False)     # too few samples: it does alias
    assert np.max(np.abs(aliased - r_f)) > 1e-6 * np.max(np.abs(r_f))


def test_linear_limit_is_the_galerkin_linear_response():
    p = BeltParameters(Ee=0.0, Ev=0.0)
    st = hb.periodic_state(p, 0.2, n_modes=6, harmonics=3)
    q = GalerkinModel(p, 0.2, n_modes=6).linear_response()     # q = Q e^{i Omega tau} + cc
    X = st.coefficients
    assert np.allclose(X[1], 2 * q.real, rtol=1e-12, atol=1e-18)
    assert np.allclose(X[2], -2 * q.imag, rtol=1e-12, atol=1e-18)
    assert np.all(X[[0, 3, 4, 5, 6]] == 0)


# --------------------------------------------------------------------------------------- against DNS
@pytest.mark.parametrize("gamma", [0.2, 0.235, 0.3])
def test_hb_agrees_with_converged_dns(gamma):
    """Stable points of a small case (N = 4): the orbit state at tau = 0 from HB (H = 7) and from shooting
    (simulate.steady_state, its own cold start) agree; the difference is the RK4 error of the DNS and
    shrinks ~16x per halving of its step.  Tolerance reached: < 5e-7 relative at h_omega = 0.125 (measured
    3e-8 to 2e-7)."""
    st = hb.periodic_state(PARAMS, gamma, n_modes=4, harmonics=7)
    assert st.converged and st.stable
    errs = []
    for h_omega in (0.5, 0.125):
        d = simulate.steady_state(PARAMS, gamma, n_modes=4, options=ShootingOptions(h_omega=h_omega))
        assert d.converged and d.stable
        errs.append(np.max(np.abs(d.y0 - st.y0)) / np.max(np.abs(st.y0)))
        # amplitude: DNS samples 1024 phases (max error ~5e-6), HB refines the maximum analytically
        assert d.midspan_amplitude == pytest.approx(st.midspan_amplitude, rel=2e-5)
        assert d.floquet_max == pytest.approx(st.floquet_max, abs=2e-5)
    assert errs[1] < 5e-7
    assert errs[1] < errs[0] / 50          # RK4, fourth order: 4^4 = 256 for a step 4x smaller


@pytest.mark.parametrize("viscous", ["derived", "paper"])
def test_quasi_static_hb_agrees_with_dns(viscous):
    """The same check for the quasi-static stretch model (both viscous variants), one stable speed."""
    st = hb.periodic_state(BeltProblem(PARAMS, model="quasi-static", viscous=viscous), 0.235, n_modes=4, harmonics=7)
    d = simulate.steady_state(BeltProblem(PARAMS, model="quasi-static", viscous=viscous), 0.235, n_modes=4,
                              options=ShootingOptions(h_omega=0.125))
    assert st.converged and d.converged and st.stable and d.stable
    assert np.max(np.abs(d.y0 - st.y0)) / np.max(np.abs(st.y0)) < 5e-7


def test_floquet_multipliers_two_routes():
    """Monodromy along the HB orbit (batched RK4 on the variational equation) vs simulate.period_map
    (orbit and variational equation integrated together from the HB state), on the upper (stable) and the
    middle (unstable) branch.  H = 9: at large amplitude the H = 3 orbit is not yet converged (3:1 with
    mode 3) and its multipliers differ from the ODE's by ~1e-3 (upper) to ~5e-2 (middle branch)."""
    curve = hb.continuation(PARAMS, (0.2, 0.26), n_modes=4, harmonics=3)
    f = np.flatnonzero(curve.is_fold)
    upper = int(np.argmax(curve.stable & (curve.gamma > 0.236)))
    middle = (f[0] + f[1]) // 2
    for idx, stable in ((upper, True), (middle, False)):
        g = float(curve.gamma[idx])
        x0 = np.zeros((19, 4))
        x0[:7] = curve.coefficients[idx]
        st = hb.periodic_state(PARAMS, g, n_modes=4, harmonics=9, x0=x0)
        m = GalerkinModel(PARAMS, g, n_modes=4)
        _, phi, _ = simulate.period_map(m, st.y0, simulate.n_steps_for(m, 0.25), monodromy=True)
        mu_dns = np.max(np.abs(np.linalg.eigvals(phi)))
        assert st.converged and st.stable == stable
        assert st.floquet_max == pytest.approx(mu_dns, abs=1e-3)
        assert (mu_dns <= 1 + 1e-6) == stable


# --------------------------------------------------------------------------------------- H and multiple scales
def test_convergence_in_harmonics():
    amps = [hb.periodic_state(PARAMS, 0.24, n_modes=4, harmonics=H).midspan_amplitude for H in (1, 3, 5, 7)]
    err = [abs(a - amps[-1]) / amps[-1] for a in amps[:-1]]
    assert err[0] > 1e-4                        # H = 1 misses the third harmonic (3:1 with mode 3)
    assert err[1] < err[0] / 30 and err[2] < err[1] / 10


def _ms_fold_speeds(params, lo, hi):
    r = response(params, np.linspace(lo, hi, 20001))
    return np.sort([f.gamma for f in ms_folds(r, "midspan")]), float(np.nanmax(r.amplitude) * np.sqrt(2.0))


def test_single_harmonic_approaches_multiple_scales_at_small_forcing():
    """H = 1 with N = 8 sine modes vs the single-mode complex-mode multiple scales at e1 / 100: the folds and
    the peak agree closely.  One sine mode is NOT the same model (no gyroscopic coupling: its frequency is
    pi sqrt(1 - gamma^2), not pi (1 - gamma^2)), and misses the folds by far more."""
    p = BeltParameters(Ee=400.0, Ev=25.0, e1=0.00083 / 100)
    ms, ms_peak = _ms_fold_speeds(p, 0.21, 0.23)
    hb8 = hb.continuation(p, (0.21, 0.23), n_modes=8, harmonics=1)
    hb1 = hb.continuation(p, (0.21, 0.235), n_modes=1, harmonics=1)
    f8, f1 = np.sort(hb8.folds), np.sort(hb1.folds)
    assert f8.size == 2 and f1.size == 2 and ms.size == 2
    width = ms[1] - ms[0]
    assert np.max(np.abs(f8 - ms)) < 0.1 * width          # measured: ~3e-5 against a width of ~7e-4
    assert np.max(np.abs(f1 - ms)) > 3 * width
    assert hb8.midspan_amplitude.max() == pytest.approx(ms_peak, rel=5e-3)


# --------------------------------------------------------------------------------------- continuation
def test_continuation_through_the_folds():
    """Folds located three ways, and stability changing there.  H = 5: at H = 1 or 3 the Floquet test on the
    truncated orbit loses stability up to ~7e-4 (H = 1) / ~5e-4 (H = 3) in gamma before the HB fold."""
    curve = hb.continuation(PARAMS, (0.2, 0.26), n_modes=4, harmonics=5)
    assert curve.converged and curve.n_branches == 1
    assert curve.gamma[0] == 0.2 and curve.gamma[-1] == 0.26
    assert curve.folds.size == 2
    hi, lo = curve.folds                                  # upper fold met first, then the lower one
    assert hi > lo
    # a fold is where the tangent's gamma-component changes sign ...
    tg = curve.tangent_gamma
    assert np.count_nonzero(np.sign(tg[:-1]) * np.sign(tg[1:]) < 0) == 2
    # ... where the fixed-speed Jacobian is singular ...
    bal = _balance(n_modes=4, harmonics=5, span=(0.2, 0.26))
    for i in np.flatnonzero(curve.is_fold):
        s_fold = np.linalg.svd(bal.residual(curve.coefficients[i].ravel(), curve.gamma[i])[1], compute_uv=False)
        s_far = np.linalg.svd(bal.residual(curve.coefficients[i - 5].ravel(), curve.gamma[i - 5])[1],
                              compute_uv=False)
        assert s_fold[-1] / s_fold[0] < 1e-3 * s_far[-1] / s_far[0]
    # ... and where stability changes (saddle-node): the middle branch is unstable
    flips = np.flatnonzero(curve.stable[:-1] != curve.stable[1:])
    fold_idx = np.flatnonzero(curve.is_fold)
    assert all(np.min(np.abs(fold_idx - f)) <= 1 for f in flips) and flips.size == 2
    between = slice(fold_idx[0] + 1, fold_idx[1])
    assert not curve.stable[between].any()
    assert np.all(curve.residual < 1e-9)


def test_damped_curve_is_one_branch_from_several_seeds():
    """With damping the primary and the second-mode resonance lie on one curve: the seeds between the
    resonances land on the branch traced from the first seed and are skipped."""
    curve = hb.continuation(PARAMS, (0.1, 0.4), n_modes=4, harmonics=1)
    assert curve.converged and curve.n_seeds >= 3 and curve.n_branches == 1
    assert curve.gamma[0] == 0.1 and curve.gamma[-1] == 0.4 and curve.folds.size == 2


def test_second_mode_resonance_is_followed():
    """The mode-2 resonance (linear speed ~0.39): its flank lies inside [0.1, 0.4], its peak and folds a little
    above; followed on the spatial peak (mode 2 has a node at midspan)."""
    curve = hb.continuation(PARAMS, (0.36, 0.45), n_modes=4, harmonics=1)
    assert curve.converged and curve.folds.size == 2
    assert np.all((curve.folds > 0.39) & (curve.folds < 0.45))
    i = int(np.argmax(curve.max_amplitude))
    assert 0.39 < curve.gamma[i] < 0.45
    assert curve.max_amplitude[i] > 3 * curve.max_amplitude[0]


def test_contract_and_csv_deterministic(tmp_path):
    kw = dict(gamma_span=(0.2, 0.26), n_modes=3, harmonics=1)
    a, b = hb.continuation(PARAMS, **kw), hb.continuation(PARAMS, **kw)
    for name in ("gamma", "midspan_amplitude", "stable", "is_fold"):
        assert getattr(a, name).shape[0] == a.gamma.size, name
    assert a.folds.size == int(np.count_nonzero(a.is_fold)) == 2     # the two folds of the damped resonance
    np.testing.assert_array_equal(a.folds, a.gamma[a.is_fold])
    a.to_csv(tmp_path / "a.csv")
    b.to_csv(tmp_path / "b.csv")
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    buf = io.StringIO()
    a.to_csv(buf)
    lines = buf.getvalue().splitlines()
    assert lines[0].startswith("# beltvib harmonic balance") and "complete=1" in lines[0]
    rows = [ln for ln in lines if not ln.startswith("#")]
    assert rows[0].split(",")[:3] == ["branch", "gamma", "midspan_amplitude"]
    assert len(rows) == a.gamma.size + 1
    segs = a.segments()
    # one branch, stability flips at the two folds: stable, unstable, stable; consecutive runs share their
    # end point, so the points add up to gamma.size + (runs - branches) exactly (a '>=' let an off-by-one pass)
    assert a.n_branches == 1 and [s[2] for s in segs] == [True, False, True]
    assert sum(s[0].size for s in segs) == a.gamma.size + len(segs) - a.n_branches
    for (g0, v0, _), (g1, v1, _) in zip(segs, segs[1:]):
        assert g0[-1] == g1[0] and v0[-1] == v1[0]
    np.testing.assert_array_equal(np.concatenate([segs[0][0]] + [s[0][1:] for s in segs[1:]]), a.gamma)
    start = 0
    for g, v, stable in segs:   # each run is of one stability (its shared last point, a flip, excepted)
        idx = np.arange(start, start + g.size)
        np.testing.assert_array_equal(a.gamma[idx], g)
        assert np.all(a.stable[idx[:-1]] == stable) and (idx[-1] == a.gamma.size - 1 or a.stable[idx[-1]] != stable)
        start += g.size - 1


# --------------------------------------------------------------------------------------- failure and inputs
def test_failure_returns_partial_flagged_result():
    with pytest.warns(hb.ContinuationWarning, match="max_steps = 5"):
        res = hb.continuation(PARAMS, (0.15, 0.3), n_modes=3, harmonics=1, options=ContinuationOptions(max_steps=5))
    assert not res.converged and res.gamma.size > 0 and any("max_steps" in m for m in res.messages)
    buf = io.StringIO()
    res.to_csv(buf)
    assert "complete=0" in buf.getvalue().splitlines()[0] and "# max_steps" in buf.getvalue()
    with pytest.raises(hb.ContinuationError, match="max_steps") as info:
        hb.continuation(PARAMS, (0.15, 0.3), n_modes=3, harmonics=1,
                        options=ContinuationOptions(max_steps=5, on_failure="raise"))
    assert info.value.result is not None and not info.value.result.converged
    # an unreachable tolerance: no seed converges, the (empty) result says so
    with pytest.warns(hb.ContinuationWarning, match="no seed converged"):
        empty = hb.continuation(PARAMS, (0.15, 0.3), n_modes=3, harmonics=1, options=ContinuationOptions(tol=1e-30))
    assert empty.gamma.size == 0 and not empty.converged
    with pytest.warns(hb.ContinuationWarning, match="did not converge"):
        st = hb.periodic_state(PARAMS, 0.24, n_modes=3, harmonics=1, tol=1e-30, max_iter=3)
    assert not st.converged


def test_no_warning_when_complete():
    with warnings.catch_warnings():
        warnings.simplefilter("error", hb.ContinuationWarning)
        assert hb.continuation(PARAMS, (0.2, 0.26), n_modes=3, harmonics=1).converged


@pytest.mark.parametrize("kwargs,name", [
    (dict(problem="belt"), "problem"),
    (dict(options={"tol": 1e-8}), "options"),
    (dict(gamma_span=(0.3, 0.2)), "gamma_span"),
    (dict(gamma_span=(0.0, 0.2)), "gamma_span"),
    (dict(gamma_span=(0.1, 1.2)), "gamma_span"),
    (dict(gamma_span=0.2), "gamma_span"),
    (dict(n_modes=0), "n_modes"),
    (dict(n_modes=2.5), "n_modes"),
    (dict(harmonics=0), "harmonics"),
    (dict(harmonics=100), "harmonics"),
    (dict(model="linear"), "model"),
    (dict(viscous="x"), "viscous"),
    (dict(n_time=8, harmonics=3), "n_time"),
    (dict(tol=0.1), "tol"),
    (dict(tol=-1.0), "tol"),
    (dict(ds=1.0), "ds"),
    (dict(ds_min=-1.0), "ds_min"),
    (dict(max_angle=2.0), "max_angle"),
    (dict(max_steps=0), "max_steps"),
    (dict(h_omega=3.0), "h_omega"),
    (dict(linear_damping=-0.1), "linear_damping"),
    (dict(on_failure="ignore"), "on_failure"),
])
def test_continuation_validates_inputs(kwargs, name):
    """Each input checked where it lives: the problem's fields by BeltProblem, the steps by ContinuationOptions,
    the rest (and ``tol`` < 1e-3, a bound of the harmonic balance) by the solver."""
    problem = {k: kwargs.pop(k) for k in ("model", "viscous", "linear_damping") if k in kwargs}
    options = {k: kwargs.pop(k) for k in ("tol", "ds", "ds_min", "max_angle", "max_steps", "h_omega", "on_failure")
               if k in kwargs}
    with pytest.raises(ValueError, match=name):
        args = dict(problem=BeltProblem(PARAMS, **problem) if problem else PARAMS)
        if options:
            args["options"] = ContinuationOptions(**options)
        args.update(kwargs)
        hb.continuation(**args)


@pytest.mark.parametrize("kwargs,name", [
    (dict(gamma=0.0), "gamma"), (dict(gamma=1.0), "gamma"), (dict(gamma=[0.2, 0.3]), "gamma"),
    (dict(x0=np.zeros((2, 2))), "x0"), (dict(x0=np.full((7, 8), np.nan)), "x0"), (dict(max_iter=0), "max_iter"),
])
def test_periodic_state_validates_inputs(kwargs, name):
    args = dict(problem=PARAMS, gamma=0.2)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        hb.periodic_state(**args)


# --------------------------------------------------------------------------------------- Hill's method
def test_hill_exponents_of_the_linear_system():
    """At the zero orbit the variational equation is the linear one, M z'' + C z' + K z = 0: Hill's
    2N selected exponents must be its eigenvalues, whatever H."""
    p = BeltParameters(Ee=400.0, Ev=25.0)
    m = GalerkinModel(p, 0.2, n_modes=4, linear_damping=0.05)
    for H in (1, 4):
        bal = hb.HarmonicBalanceSystem(m, H, 4 * H + 2)
        g = 0.23
        lam = bal.hill_exponents(np.zeros(bal.size), g)
        o = bal.ops(g)
        n = m.n_modes
        comp = np.block([[np.zeros((n, n)), np.eye(n)], [-o.K, -o.C]])
        ref = np.linalg.eigvals(comp)
        T = 2.0 * np.pi / o.Omega
        mu, mu_ref = np.exp(lam * T), np.exp(ref * T)
        # the same multiset of multipliers
        for z in mu_ref:
            assert np.min(np.abs(mu - z)) < 1e-8 * max(1.0, abs(z))
        # the symmetry criterion picks the unshifted copies (eigenvectors on harmonic 0), even for the
        # modes above H Omega / 2, where the imaginary-part criterion alone would pick shifted duplicates
        for z in ref:
            assert np.min(np.abs(lam - z)) < 1e-8 * max(1.0, abs(z))


def test_hill_against_monodromy_over_a_curve():
    """Hill's method (from the HB Jacobian) against the monodromy matrix (RK4 along each orbit) at every
    point of a curve with stable and unstable branches: the same verdict everywhere but at the located
    folds (an exponent is zero there), and max |mu| to 5e-4 away from them (H = 7: a converged orbit)."""
    kw = dict(n_modes=4, harmonics=7)
    hill = hb.continuation(PARAMS, (0.15, 0.3), stability="hill", stability_points="every", **kw)
    flo = hb.continuation(PARAMS, (0.15, 0.3), stability="floquet", stability_points="every", **kw)
    assert np.array_equal(hill.gamma, flo.gamma)
    assert hill.stable.any() and not hill.stable.all()
    differ = hill.stable != flo.stable
    assert np.all(hill.is_fold[differ])
    near = np.min(np.abs(hill.gamma[:, None] - hill.folds[None]), axis=1) < 2e-3
    assert np.max(np.abs(hill.floquet_max - flo.floquet_max)[~near]) < 5e-4
    # Hill's verdict changes exactly at the folds of the truncation (at any H; here H = 3)
    c3 = hb.continuation(PARAMS, (0.15, 0.3), n_modes=4, harmonics=3, stability="hill")
    flips = np.flatnonzero(c3.stable[1:] != c3.stable[:-1])
    f = np.flatnonzero(c3.is_fold)
    assert all(np.min(np.abs(f - i)) <= 1 for i in flips) and flips.size == f.size


def test_stability_choice_is_validated():
    with pytest.raises(ValueError, match="stability"):
        hb.continuation(PARAMS, stability="lyapunov")
    with pytest.raises(ValueError, match="stability"):
        hb.periodic_state(PARAMS, 0.2, stability="x")


def test_periodic_state_without_stability_is_the_same_state():
    p = BeltParameters(Ee=400.0, Ev=0.0)
    a = hb.periodic_state(p, 0.25, n_modes=6, harmonics=3)
    b = hb.periodic_state(p, 0.25, n_modes=6, harmonics=3, stability="none")
    assert np.array_equal(a.coefficients, b.coefficients) and a.midspan_amplitude == b.midspan_amplitude
    assert np.isfinite(a.floquet_max) and np.isnan(b.floquet_max) and not b.stable
    assert b.floquet_multipliers.shape == a.floquet_multipliers.shape
    with pytest.raises(ValueError, match="stability"):
        hb.periodic_state(p, 0.25, n_modes=6, harmonics=3, stability="never")
