"""The steady state: roots of (44), the slow flow (42)-(43), stability, limits, the paper's qualitative claims."""
import io

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from beltvib import BeltParameters, ResponseCurve, response, solve_cubic
from beltvib.theory.response import cubic_coefficients, slow_flow, slow_flow_coefficients

G = np.linspace(0.1, 0.4, 601)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(Ee=st.one_of(st.just(0.0), st.floats(1e-6, 2000)), Ev=st.one_of(st.just(0.0), st.floats(1e-6, 100)),
       e1=st.floats(1e-5, 0.01), k=st.integers(1, 3),
       model=st.sampled_from(["full", "quasi-static"]), forcing=st.sampled_from(["derived", "printed"]),
       span=st.sampled_from([(0.05, 0.6), (0.30, 0.35)]))
# near-coincident roots (a fold of the weakly damped, weakly hardening belt in 0.30-0.35): failed the
# former fixed tolerance 1e-8 with another hypothesis version (issue #10.8)
@example(Ee=1.0, Ev=1e-5, e1=1e-5, k=1, model="full", forcing="derived", span=(0.30, 0.35))
@example(Ee=1.0, Ev=1e-5, e1=1e-5, k=1, model="quasi-static", forcing="derived", span=(0.30, 0.35))
def test_roots_satisfy_cubic_and_slow_flow(Ee, Ev, e1, k, model, forcing, span):
    params = BeltParameters(Ee=Ee, Ev=Ev, e1=e1, forcing_convention=forcing)
    g = np.linspace(*span, 201)
    curve = response(params, g, k=k, model=model)
    sf = slow_flow_coefficients(params, g, k=k, model=model)
    c3, c2, c1, c0 = (c[:, None] for c in cubic_coefficients(sf))
    x = curve.amplitude**2
    scale = np.abs(c3) * x**3 + np.abs(c2) * x**2 + np.abs(c1) * x + np.abs(c0)
    resid = c3 * x**3 + c2 * x**2 + c1 * x + c0
    ok = ~np.isnan(x)
    assert ok[:, 0].all() or Ee == Ev == 0
    assert np.all(np.abs(resid[ok]) <= 1e-9 * scale[ok])
    a_dot, t_dot = slow_flow(sf, curve.amplitude, curve.phase)
    a = curve.amplitude
    # residuals relative to the size of the terms that cancel in (42) and (43)
    f_term = (np.abs(sf.f) * 2 / sf.s)[:, None]
    ref42 = np.abs(sf.mu)[:, None] * a + np.abs(sf.D)[:, None] * a**3 + f_term
    ref43 = np.abs(sf.C)[:, None] * a**3 + f_term
    # A root x_j of (44) is only as accurate as its condition number allows: relative error ~ eps kappa_j,
    # kappa_j = (sum |c_i| x_j^i) / |x_j p'(x_j)|, and p'(x_j) = c3 prod_{i != j} (x_j - x_i) vanishes as two
    # roots coalesce (a fold): kappa ~ 1 / (relative root separation), capped by the double-root limit
    # sqrt(eps).  The phase from (45) amplifies a root error by gain = 1 + |D x| / |mu + D x + i C x|.
    # Measured: residual / (eps kappa gain) <= 1.2 over both models, k = 1..3, 0.05 <= gamma <= 0.6.
    eps = np.finfo(float).eps
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = scale / np.abs(x * (3 * c3 * x**2 + 2 * c2 * x + c1))
        gain = 1 + np.abs(sf.D[:, None] * x) / np.abs(sf.mu[:, None] + (sf.D + 1j * sf.C)[:, None] * x)
    tol = 1e-11 + 64 * np.minimum(eps * kappa, np.sqrt(eps)) * gain
    assert np.all(np.abs(a_dot[ok]) <= tol[ok] * ref43[ok])
    assert np.all(np.abs(t_dot[ok] * a[ok]) <= tol[ok] * ref42[ok])
    # ascending, NaN last
    for row, valid in zip(curve.amplitude, ok):
        n = valid.sum()
        assert valid[:n].all() and not valid[n:].any() and np.all(np.diff(row[:n]) >= 0)


def test_solver_against_numpy_roots_random():
    rng = np.random.default_rng(12345)
    c = rng.normal(size=(4, 3000)) * np.exp(rng.normal(scale=3, size=(4, 3000)))
    x = solve_cubic(*c)
    for i in range(c.shape[1]):
        r = np.roots(c[:, i])
        real = np.sort(r[np.abs(r.imag) <= 1e-6 * np.maximum(1, np.abs(r))].real)
        real = real[real >= 0]
        got = x[i][~np.isnan(x[i])]
        assert got.size == real.size, (c[:, i], got, real)
        np.testing.assert_allclose(got, real, rtol=1e-6, atol=1e-12 * max(1, np.max(np.abs(real), initial=0)))


def test_solver_near_double_root():
    # (x - 1)^2 (x - 3) perturbed by +-delta: two roots near 1 appear or vanish with the discriminant sign
    for delta, n in [(1e-9, 3), (-1e-9, 1)]:
        c = np.array([1.0, -5.0, 7.0, -3.0 + delta])
        x = solve_cubic(*c)[0]
        assert np.sum(~np.isnan(x)) == n
        got = x[~np.isnan(x)]
        assert np.all(np.abs(np.polyval(c, got)) < 1e-12)


def test_solver_degenerate_cases():
    x = solve_cubic(0.0, 0.0, 4.0, -1.0)[0]          # linear
    assert x[0] == pytest.approx(0.25) and np.isnan(x[1:]).all()
    x = solve_cubic(1.0, -3.0, 2.0, 0.0)[0]          # x (x - 1)(x - 2): trivial root exact
    np.testing.assert_allclose(x, [0.0, 1.0, 2.0], atol=1e-14)
    assert np.isnan(solve_cubic(0.0, 0.0, 0.0, -1.0)[0]).all()  # linear resonance: no finite root


def test_linear_limit():
    params = BeltParameters(Ee=0.0, Ev=0.0)
    g = G[np.abs(G - 0.2186) > 0.01]
    curve = response(params, g)
    sf = slow_flow_coefficients(params, g)
    expected = np.abs(sf.f) / (sf.s * np.abs(sf.mu) / 2)
    np.testing.assert_allclose(curve.amplitude[:, 0], expected, rtol=1e-12)
    assert np.isnan(curve.amplitude[:, 1:]).all() and curve.stable[:, 0].all()


@pytest.mark.parametrize("model", ["full", "quasi-static"])
@pytest.mark.parametrize("Ee", [400.0, 1000.0])
def test_single_valued_below_three_valued_above_critical_speed(model, Ee):
    curve = response(BeltParameters(Ee=Ee), G, model=model)
    n = curve.n_roots
    assert set(np.unique(n)) <= {1, 3}
    first3 = np.argmax(n == 3)
    assert n[0] == 1 and first3 > 0 and np.all(n[first3:] == 3)   # a single fold, then three branches
    assert np.all(n[:first3] == 1)
    mid = curve.stable[n == 3]
    assert mid[:, 0].all() and not mid[:, 1].any() and mid[:, 2].all()  # middle branch unstable


def test_middle_branch_unstable_with_damping_and_jacobian_by_finite_differences():
    params = BeltParameters(Ee=400.0, Ev=25.0)
    curve = response(params, G)
    sf = slow_flow_coefficients(params, G)
    three = curve.n_roots == 3
    assert three.any() and not curve.stable[three, 1].any() and curve.stable[three, 0].all()
    # eigenvalues of a finite-difference Jacobian agree with the analytic stability verdict
    for i in np.flatnonzero(three)[::7]:
        for j in range(3):
            a, t = curve.amplitude[i, j], curve.phase[i, j]
            one = slow_flow_coefficients(params, G[i:i + 1])
            h_a, h_t = 1e-7 * a, 1e-7
            J = np.empty((2, 2))
            for col, (da, dt) in enumerate([(h_a, 0), (0, h_t)]):
                p = np.array(slow_flow(one, np.array([[a + da]]), np.array([[t + dt]]))).ravel()
                m = np.array(slow_flow(one, np.array([[a - da]]), np.array([[t - dt]]))).ravel()
                J[:, col] = (p - m) / (2 * (da + dt))
            stable_fd = np.all(np.linalg.eigvals(J).real < 1e-9 * np.abs(J).max())
            assert stable_fd == curve.stable[i, j]
    assert sf.mu.shape == G.shape


def test_damping_reduces_peak_and_closes_branches():
    peaks = [np.nanmax(response(BeltParameters(Ee=400.0, Ev=ev), G).amplitude) for ev in (0.0, 25.0, 50.0)]
    assert peaks[0] > peaks[1] > peaks[2]
    # damping closes the three-valued region: it ends inside the range for Ev = 50, not for Ev = 0
    assert response(BeltParameters(Ee=400.0), G).n_roots[-1] == 3
    assert response(BeltParameters(Ee=400.0, Ev=50.0), G).n_roots[-1] == 1


def test_higher_Ee_lowers_response():
    a = response(BeltParameters(Ee=400.0), G).amplitude[:, 0]
    b = response(BeltParameters(Ee=1000.0), G).amplitude[:, 0]
    near = (G > 0.2) & (G < 0.23)
    assert np.all(b[near] < a[near])


def test_blocking_does_not_change_results(monkeypatch):
    import importlib

    R = importlib.import_module("beltvib.theory.response")  # the module (the package exports the function)

    g = np.linspace(0.1, 0.4, 70001)
    p = BeltParameters(Ee=400.0, Ev=25.0)
    ref = R.response(p, g)
    monkeypatch.setattr(R, "_BLOCK", 777)
    monkeypatch.setattr(R, "_WORKERS", 2)
    other = R.response(p, g)
    np.testing.assert_array_equal(ref.amplitude, other.amplitude)
    np.testing.assert_array_equal(ref.stable, other.stable)


def test_csv_round_trip_and_determinism(tmp_path):
    curve = response(BeltParameters(Ee=400.0, Ev=25.0), np.linspace(0.1, 0.4, 41))
    path = tmp_path / "r.csv"
    curve.to_csv(path)
    g, amp, phase, stable = ResponseCurve.read_csv(path)
    np.testing.assert_allclose(g, curve.gamma, rtol=1e-11)
    np.testing.assert_allclose(amp, curve.amplitude, rtol=1e-11)
    np.testing.assert_allclose(phase, curve.phase, rtol=1e-11)
    np.testing.assert_array_equal(stable, curve.stable)
    buf = io.StringIO()
    response(BeltParameters(Ee=400.0, Ev=25.0), np.linspace(0.1, 0.4, 41)).to_csv(buf)
    assert buf.getvalue() == path.read_text()


def test_fixed_points_and_stability_from_the_cartesian_complex_amplitude_equation():
    """Independent route: eq. (37) for B = A e^{-i mu T1} in Cartesian form - no polar coordinates, no cubic.

    -i s (B' + i mu B) + nl |B|^2 B + f = 0; all fixed points by root finding from many starts,
    stability from the eigenvalues of a finite-difference Jacobian.
    """
    from scipy.optimize import fsolve

    params = BeltParameters(Ee=400.0, Ev=25.0)
    for g in (0.15, 0.2, 0.24, 0.25, 0.3):
        sf = slow_flow_coefficients(params, np.array([g]))
        s, mu, f = sf.s[0], sf.mu[0], sf.f[0]
        nl = 3 * sf.ee_m2k[0] + 2j * sf.omega[0] * sf.ev_m2k[0]

        def rhs(y):
            B = y[0] + 1j * y[1]
            dB = (nl * abs(B) ** 2 * B + f) / (1j * s) - 1j * mu * B
            return np.array([dB.real, dB.imag])

        curve = response(params, [g])
        amax = np.nanmax(curve.amplitude)
        found = []
        for r in np.linspace(0.05, 1.5, 12) * amax / 2:
            for ph in np.linspace(0, 2 * np.pi, 12, endpoint=False):
                y, info, ier, _ = fsolve(rhs, [r * np.cos(ph), r * np.sin(ph)], full_output=True, xtol=1e-13)
                if ier == 1 and np.max(np.abs(rhs(y))) < 1e-10 * abs(f) / s and \
                        not any(np.hypot(*(y - z)) < 1e-6 * amax for z in found):
                    found.append(y)
        alphas = np.sort([2 * np.hypot(*y) for y in found])
        expected = curve.amplitude[0][~np.isnan(curve.amplitude[0])]
        np.testing.assert_allclose(alphas, expected, rtol=1e-6)
        for y in found:
            h = 1e-7 * amax
            J = np.column_stack([(rhs(y + h * e) - rhs(y - h * e)) / (2 * h) for e in np.eye(2)])
            j = np.nanargmin(np.abs(curve.amplitude[0] - 2 * np.hypot(*y)))
            assert np.all(np.linalg.eigvals(J).real < 0) == curve.stable[0, j]
            # the phase: B = (alpha / 2) e^{-i theta}
            assert abs(np.angle(np.exp(1j * (curve.phase[0, j] + np.arctan2(y[1], y[0]))))) < 1e-6


# --- no silently wrong numbers (issue #13.5) --------------------------------------------------------------

@pytest.mark.parametrize("kwargs, name", [
    (dict(Ee=1e300), "Ee"), (dict(Ee=1e155), "Ee"), (dict(Ee=400.0, Ev=1e300), "Ev"),
    (dict(Ee=1e200, Ev=1e200), "E"), (dict(Ee=400.0, r1=1e-100), "r1"), (dict(Ee=400.0, r1=1e-300), "r1"),
    (dict(Ee=400.0, e1=1e300), "e1"),
])
def test_overflow_is_an_error_naming_the_parameter(kwargs, name):
    """Today: alpha = 0 'stable' at huge E_e, NaN everywhere at tiny r1 - quietly."""
    params = BeltParameters(**kwargs)
    with pytest.raises(ValueError, match=rf"^{name}\w? = .* is not allowed; allowed: .*double precision.*overflow"):
        response(params, np.linspace(0.1, 0.4, 7))


def test_huge_but_representable_hardening_follows_the_cube_root_law():
    # far beyond the fold alpha^3 ~ |f| / |3 Ee m_2k / 8|: alpha scales as Ee^(-1/3) up to the overflow limit
    g = np.array([0.3])
    a1 = response(BeltParameters(Ee=1e120), g).amplitude[0, 0]
    a2 = response(BeltParameters(Ee=1e150), g).amplitude[0, 0]
    assert a2 / a1 == pytest.approx(1e-10, rel=1e-9)


def _undamped_resonance_speed(k=1, r1=0.0733):
    from scipy.optimize import brentq

    from beltvib import omega
    return brentq(lambda g: g / r1 - float(omega(k, g)), 0.05, 0.5, xtol=1e-300, rtol=1e-15)


def test_undamped_linear_resonance_is_nan_with_a_warning_not_a_stable_number():
    """Today: alpha = 1e10 to 1e11 'stable' at the float nearest the linear resonance."""
    from beltvib.theory.response import ResponseWarning

    g0 = _undamped_resonance_speed()
    g = np.array([0.15, np.nextafter(g0, 0), g0, np.nextafter(g0, 1), 0.3])
    with pytest.warns(ResponseWarning, match=r"gamma = 0\.219.*infinite amplitude") as rec:
        curve = response(BeltParameters(Ee=0.0, Ev=0.0), g)
    assert issubclass(rec[0].category, RuntimeWarning)
    assert np.isnan(curve.amplitude[1:4]).all() and not curve.stable[1:4].any()
    assert np.isfinite(curve.amplitude[[0, 4], 0]).all() and curve.stable[[0, 4], 0].all()
    # a resolved detuning still gives the (large, correct) linear amplitude, without a warning
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", ResponseWarning)
        near = response(BeltParameters(Ee=0.0, Ev=0.0), [g0 + 1e-9])
        nonlinear = response(BeltParameters(Ee=400.0), g)   # the hardening belt: finite at mu = 0
    sf = slow_flow_coefficients(BeltParameters(Ee=0.0, Ev=0.0), np.array([g0 + 1e-9]))
    assert near.amplitude[0, 0] == pytest.approx(2 * abs(sf.f[0]) / (sf.s[0] * abs(sf.mu[0])), rel=1e-12)
    assert np.isfinite(nonlinear.amplitude[:, 0]).all()


def test_small_forcing_limit_is_linear_down_to_the_underflow():
    """alpha / e1 -> 2 |f_k / e1| / (s |mu|) (the linear response) as e1 -> 0, to full precision until |f_k|^2
    or alpha^2 leaves the normal range; below that NaN with a warning, never 0.  At 894f39c on an AVX2 CPU
    without AVX-512 the closed form lost the small root: alpha = 0 for e1 from 1e-40 to 1e-150, no warning."""
    import warnings

    from beltvib.theory.response import ResponseWarning

    g = np.array([0.2, 0.3])
    sf1 = slow_flow_coefficients(BeltParameters(Ee=400.0, e1=1.0), g)
    linear = 2.0 * np.abs(sf1.f) / (sf1.s * np.abs(sf1.mu))        # alpha / e1 of the linear response
    previous = np.inf
    for e1 in 10.0 ** -np.arange(3, 152, dtype=float):
        with warnings.catch_warnings():
            warnings.simplefilter("error", ResponseWarning)
            ratio = response(BeltParameters(Ee=400.0, e1=e1), g).amplitude[:, 0] / e1
        gap = np.max(np.abs(ratio / linear - 1.0))
        if e1 <= 1e-10:
            assert gap <= 1e-12, (e1, ratio, linear)
        else:       # the cubic term's share ~ e1^2 shrinks monotonically
            assert gap <= previous, (e1, gap, previous)
        previous = gap
    for e1 in (1e-155, 1e-160, 1e-170, 1e-300):   # |f_k|^2 subnormal or 0: no digits left to trust
        with pytest.warns(ResponseWarning, match="underflows"):
            curve = response(BeltParameters(Ee=400.0, e1=e1), g)
        assert np.isnan(curve.amplitude).all() and not curve.stable.any()


def test_solve_cubic_small_root_from_the_product_of_the_roots():
    """The smallest root of a cubic whose constant term is 1e-80 of the others: the closed form alone gives
    rounding noise (absolute error ~ eps); three real roots and one real root with a complex pair."""
    for c3, c2, c1, c0, small in [(1.0, -3.0, 2.0, -2e-80, 1e-80),     # roots ~1e-80, ~1, ~2
                                  (1.0, 1.0, 1.0, -1e-80, 1e-80)]:     # one real root ~1e-80, a complex pair
        x = solve_cubic(c3, c2, c1, c0)[0]
        assert x[0] == pytest.approx(small, rel=1e-12)
    # c0 / c3 underflows while c0 does not: the small root still from the original coefficients
    x = solve_cubic(1e10, 0.0, 1.0, -1e-300)[0]
    assert x[0] == pytest.approx(1e-300, rel=1e-12)


def test_underflowing_forcing_is_nan_with_a_warning_not_zero():
    """Today: alpha = 0 'stable' where |f_k|^2 underflows (e1 = 1e-300), although f_k != 0."""
    from beltvib.theory.response import ResponseWarning

    with pytest.warns(ResponseWarning, match="underflows"):
        curve = response(BeltParameters(Ee=400.0, e1=1e-300), [0.2, 0.3])
    assert np.isnan(curve.amplitude).all()
    assert response(BeltParameters(Ee=400.0, e1=1e-140), [0.2]).amplitude[0, 0] > 0   # still representable


def test_speed_near_one_gives_the_converged_amplitude():
    """gamma = 1 - 1e-12 (or the last float below 1): f_k was off by 1e7 (1e15), alpha 'stable' = 1495."""
    p = BeltParameters(Ee=400.0, Ev=25.0)
    for g in (1 - 1e-12, 1 - 1e-16):
        sf = slow_flow_coefficients(p, np.array([g]))
        from beltvib import forcing
        ref = forcing(1, g, p.e1, p.r1, method="quadrature")
        assert abs(sf.f[0] - ref) <= 1e-12 * abs(ref)
        a = response(p, [g]).amplitude[0]
        assert np.nanmax(a) < 0.1          # the belt barely moves: far above the resonance


@pytest.mark.parametrize("steps, name", [(-1, "newton_steps = -1"), (True, "newton_steps = True"),
                                         (1.5, "newton_steps = 1.5"), (10**20, "newton_steps = 1"),
                                         ("2", "newton_steps = '2'")])
def test_solve_cubic_validates_newton_steps(steps, name):
    with pytest.raises(ValueError, match=name):
        solve_cubic(1.0, 0.0, 0.0, -1.0, newton_steps=steps)
    with pytest.raises(ValueError, match="c0 = "):
        solve_cubic(1.0, 0.0, 0.0, np.inf)
    assert solve_cubic(1.0, 0.0, 0.0, -8.0, newton_steps=0)[0, 0] == pytest.approx(2.0)


def test_response_validates_the_speeds_once():
    """Validate once (issue #12 item 4): the speed array goes through check_gamma at the entry point only."""
    import importlib
    from unittest import mock

    from beltvib.model import parameters

    mods = [importlib.import_module(m) for m in ("beltvib.theory.response", "beltvib.theory.coefficients",
                                                "beltvib.model.modes", "beltvib.model.excitation")]
    calls = []

    def spy(*args, **kwargs):
        calls.append(1)
        return parameters.check_gamma(*args, **kwargs)

    patches = [mock.patch.object(m, "check_gamma", spy) for m in mods]
    for p in patches:
        p.start()
    try:
        importlib.import_module("beltvib.theory.response").response(BeltParameters(Ee=400.0, Ev=25.0),
                                                                    np.linspace(0.1, 0.4, 31))
    finally:
        for p in patches:
            p.stop()
    assert len(calls) == 1
