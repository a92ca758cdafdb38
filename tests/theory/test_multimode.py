"""The multi-mode amplitude equations (28') over R = {k, 3k, ...}: M = 0 against response(), the tensor against
closed forms, correction.resonant_projection and a time-sampled N(v_0), residuals at fixed points, harmonic balance."""
import io

import numpy as np
import pytest

from beltvib import BeltParameters, response
from beltvib.theory import multimode as mm
from beltvib.theory.coefficients import coefficients, forcing
from beltvib.theory.correction import resonant_projection
from beltvib.theory.response import cubic_coefficients, slow_flow_coefficients
from beltvib.model.modes import gauss_legendre, mode_shape, omega

from multimode_checks import assert_M0_matches_response

CASES = [(m, v, c) for m in ("full", "quasi-static") for v in ("derived", "paper") for c in ("derived", "printed")]


@pytest.mark.parametrize("model,viscous,convention", CASES)
@pytest.mark.parametrize("Ev", [0.0, 25.0])
def test_M0_reproduces_response(model, viscous, convention, Ev):
    params = BeltParameters(Ee=400.0 if model == "full" else 1000.0, Ev=Ev, forcing_convention=convention)
    assert_M0_matches_response(params, np.linspace(0.12, 0.36, 13), model, viscous, phase=True)


@pytest.mark.parametrize("model", ["full", "quasi-static"])
@pytest.mark.parametrize("viscous", ["derived", "paper"])
def test_diagonal_entries_are_the_single_mode_coefficients(model, viscous):
    g = np.linspace(0.0, 0.9, 10)
    T = mm.tensor(g, k=1, M=2, model=model, viscous=viscous)
    for j in T.modes:
        co = coefficients(j, g, model=model, viscous=viscous)
        el, vi = T.entry(j, (j, j, -j))
        ref_v = 2j * co.omega * co.m2k_viscous
        np.testing.assert_allclose(el, 3.0 * co.m2k, rtol=1e-12)            # eqs. (35), (58)
        np.testing.assert_allclose(vi, ref_v, rtol=1e-12, atol=1e-13 * np.max(np.abs(ref_v)))


def test_3to1_entry_closed_form_and_correction():
    """<f_1, psi_3k>: closed form -(3/4)(k pi)^4 (1 + 6 g^2 + g^4)(E_e + 2 i omega_k E_v), and correction.py's
    quadrature."""
    params = BeltParameters(Ee=400.0, Ev=25.0)
    for k in (1, 2):
        g = np.linspace(0.05, 0.8, 6)
        T = mm.tensor(g, k=k, M=1)
        el, vi = T.entry(3 * k, (k, k, k))
        closed = -0.75 * (k * np.pi) ** 4 * (1 + 6 * g**2 + g**4)
        np.testing.assert_allclose(el, closed, rtol=1e-12)
        np.testing.assert_allclose(vi, 2j * omega(k, g) * closed, rtol=1e-12)
        for gi, e, v in zip(g, el, vi):
            ref = resonant_projection(params, float(gi), k)
            assert abs(params.Ee * e + params.Ev * v - ref) <= 1e-10 * abs(ref)
        # the reverse coupling conj(A_k)^2 A_3k in the k equation: <N, psi_k> of the same integral (conjugated)
        el_r, vi_r = T.entry(k, (3 * k, -k, -k))
        np.testing.assert_allclose(el_r, 3.0 * np.conj(closed), rtol=1e-12)


def _sampled_projection(k, M, model, viscous, g, Ee, Ev, B, n_t=64, n_xi=200):
    """<N(v_0) at e^{i omega_j tau}, psi_j> from N(v_0) sampled in time (PDE expression, no tensor algebra)."""
    modes = mm.resonant_set(k, M)
    xi, w = gauss_legendre(n_xi)
    w1 = float(omega(1, g))
    tau = 2 * np.pi / w1 * np.arange(n_t) / n_t
    vx = np.zeros((n_t, n_xi))
    vxt = np.zeros((n_t, n_xi))
    vxx = np.zeros((n_t, n_xi))
    for j, b in zip(modes, B):
        e = np.exp(1j * j * w1 * tau)[:, None]
        p, q = mode_shape(j, g, xi, 1), mode_shape(j, g, xi, 2)
        vx += 2 * (b * p * e).real
        vxt += 2 * (1j * j * w1 * b * p * e).real
        vxx += 2 * (b * q * e).real
    if model == "full":
        # N = d/dxi(sigma v_xi), sigma v_xi = E_e v_xi^3 / 2 + E_v v_xi^2 v_xi,tau; <d/dxi X, psi> = -int X conj(psi')
        X = 0.5 * Ee * vx**3 + Ev * vx**2 * vxt
        Xh = np.fft.fft(X, axis=0) / n_t
        return np.array([-np.sum(Xh[j] * np.conj(mode_shape(j, g, xi, 1)) * w) for j in modes])
    eps = 0.5 * np.sum(vx**2 * w, axis=1)[:, None]
    if viscous == "derived":
        N = (Ee * eps + Ev * np.sum(vx * vxt * w, axis=1)[:, None]) * vxx
    else:  # N = E_e eps v_xixi + (2/3) E_v d/dtau(eps v_xixi), derivative by FFT
        P = eps * vxx
        Ph = np.fft.fft(P, axis=0)
        freq = np.fft.fftfreq(n_t, d=1.0 / n_t) * w1
        N = Ee * P + (2.0 / 3.0) * Ev * np.fft.ifft(1j * freq[:, None] * Ph, axis=0).real
    Nh = np.fft.fft(N, axis=0) / n_t
    return np.array([np.sum(Nh[j] * np.conj(mode_shape(j, g, xi)) * w) for j in modes])


@pytest.mark.parametrize("model,viscous", [("full", "derived"), ("quasi-static", "derived"), ("quasi-static", "paper")])
@pytest.mark.parametrize("M", [1, 2])
def test_tensor_against_time_sampled_nonlinearity(model, viscous, M):
    rng = np.random.default_rng(7 + M)
    k, g, Ee, Ev = 1, 0.23, 400.0, 25.0
    B = 0.01 * (rng.normal(size=M + 1) + 1j * rng.normal(size=M + 1))
    params = BeltParameters(Ee=Ee, Ev=Ev, e1=0.0)
    got = mm.slow_flow_residual(params, g, B, k=k, M=M, model=model, viscous=viscous)
    # subtract the linear part (j/k) sigma s_j B_j (f_k = 0 with e1 = 0)
    modes = np.array(mm.resonant_set(k, M))
    sigma = g / params.r1 - k * np.pi * (1 - g**2)
    cubic = got - modes / k * sigma * 2 * np.pi * modes * B
    ref = _sampled_projection(k, M, model, viscous, g, Ee, Ev, B)
    np.testing.assert_allclose(cubic, ref, rtol=1e-9, atol=1e-12 * np.max(np.abs(ref)))


def test_tensor_converged_in_quadrature_nodes():
    g = np.array([0.1, 0.3, 0.6])
    for model in ("full", "quasi-static"):
        a = mm.tensor(g, k=1, M=3, model=model)
        b = mm.tensor(g, k=1, M=3, model=model, n_quadrature=2 * a.n_quadrature)
        scale = np.max(np.abs(b.elastic))
        assert np.max(np.abs(a.elastic - b.elastic)) <= 1e-12 * scale
        assert np.max(np.abs(a.viscous - b.viscous)) <= 1e-12 * np.max(np.abs(b.viscous))
        c = mm.tensor(g, k=1, M=3, model=model, n_quadrature=12)   # under-resolved: must differ
        assert np.max(np.abs(c.elastic - b.elastic)) > 1e-6 * scale


@pytest.mark.parametrize("model,viscous", [("full", "derived"), ("quasi-static", "derived"), ("quasi-static", "paper")])
def test_curve_fixed_points_and_folds(model, viscous):
    params = BeltParameters(Ee=400.0 if model == "full" else 1000.0, Ev=25.0)
    c = mm.continuation(params, (0.15, 0.35), M=2, model=model, viscous=viscous, n_gamma=101)
    assert c.converged and c.gamma.size > 50 and c.folds.size >= 2
    for i in range(0, c.gamma.size, 7):
        F = mm.slow_flow_residual(params, c.gamma[i], c.B[i], M=2, model=model, viscous=viscous)
        f = abs(complex(forcing(1, c.gamma[i], params.e1, params.r1)))
        assert np.max(np.abs(F)) <= 1e-9 * f
    # at a located fold the Jacobian dF/dx is singular; elsewhere it is not
    flow = mm.SlowFlow(params, 1, 2, model, viscous)
    for i in np.flatnonzero(c.is_fold):
        x = np.r_[c.B[i].real, c.B[i].imag]
        sv = np.linalg.svd(flow.residual(x, c.gamma[i])[1], compute_uv=False)
        assert sv[-1] <= 1e-6 * sv[0]
    if model == "full":   # one S-shaped curve: unstable exactly between its two folds
        assert c.folds.size == 2
        lo, hi = np.sort(c.folds)
        inside = (c.gamma > lo + 1e-3) & (c.gamma < hi - 1e-3)
        outside = (c.gamma < lo - 1e-3) | (c.gamma > hi + 1e-3)
        assert not np.all(c.stable[inside]) and np.all(c.stable[outside])


def _central_jacobian(residual, x, g, h_rel=1e-6, hg=1e-6):
    """Central differences of residual(x, g) -> R in x (relative step) and in gamma: the independent route."""
    h = h_rel * np.max(np.abs(x))
    Jfd = np.stack([(residual(x + h * e, g) - residual(x - h * e, g)) / (2 * h) for e in np.eye(x.size)], axis=1)
    return Jfd, (residual(x, g + hg) - residual(x, g - hg)) / (2 * hg)


@pytest.mark.parametrize("model,viscous,kelvin", [("full", "derived", "partial"),
                                                  ("quasi-static", "derived", "partial"),
                                                  ("quasi-static", "paper", "partial"), ("full", "derived", "material"),
                                                  ("quasi-static", "paper", "material")])
@pytest.mark.parametrize("M", [0, 1, 2, 3])
def test_jacobian_against_finite_differences(model, viscous, kelvin, M):
    """The Wirtinger-assembled Jacobian of (37') and its exact dF/dgamma against central differences at random states
    and speeds (relative error < 1e-6)."""
    params = BeltParameters(Ee=400.0, Ev=25.0, kelvin=kelvin)
    flow = mm.SlowFlow(params, 1, M, model, viscous)
    rng = np.random.default_rng(10 * M + len(model) + len(viscous) + len(kelvin))
    for _ in range(2):
        x, g = 0.005 * rng.normal(size=2 * (M + 1)), float(rng.uniform(0.12, 0.38))
        R, J, Rg = flow.residual(x, g)
        Jfd, Rg_fd = _central_jacobian(lambda y, gg: flow.residual(y, gg, False), x, g)
        assert np.max(np.abs(J - Jfd)) <= 1e-6 * np.max(np.abs(J))
        assert np.max(np.abs(Rg - Rg_fd)) <= 1e-6 * np.max(np.abs(Rg))


def test_M0_curve_matches_response_folds():
    params = BeltParameters(Ee=400.0, Ev=25.0)
    c = mm.continuation(params, M=0, n_gamma=201)
    # every point solves the cubic (44) with x = alpha^2 = 4 |B_k|^2 (folds included, where roots merge)
    c3, c2, c1, c0 = cubic_coefficients(slow_flow_coefficients(params, c.gamma))
    x = 4.0 * c.mode_amplitudes[:, 0] ** 2
    size = np.abs(c3) * x**3 + np.abs(c2) * x**2 + np.abs(c1) * x + np.abs(c0)
    assert np.all(np.abs(((c3 * x + c2) * x + c1) * x + c0) <= 1e-9 * size)
    # folds of (44): where two roots merge; the response on a fine grid brackets them
    g = np.linspace(0.1, 0.4, 30001)
    n = np.sum(~np.isnan(response(params, g).amplitude), axis=1)
    edges = g[np.flatnonzero(np.diff(n) != 0)]
    assert c.folds.size == 2
    for f in c.folds:
        assert np.min(np.abs(edges - f)) < 2e-5


def test_undamped_backbone_found():
    params = BeltParameters(Ee=400.0, Ev=0.0)
    c = mm.continuation(params, M=1, n_gamma=101)
    assert c.converged
    # at the top of the span the large (backbone) state exists and is neutrally stable
    top = c.gamma > 0.399
    assert np.max(c.midspan_amplitude[top]) > 0.02 and np.any(c.stable[top] & (c.midspan_amplitude[top] > 0.02))


def test_converges_to_harmonic_balance_as_forcing_shrinks(hb_from_multimode):
    """At Omega = omega_1 (sigma = 0) the resonant amplitude scales like f^(1/3) and the non-resonant modes like f:
    the relative difference must shrink with the forcing, for the total and for the third harmonic (mode 3k),
    which the single-mode theory lacks.  N = 24 sine modes because the Galerkin frequency of mode 3 is off by
    1.6e-3 at N = 6 (1.7e-5 at N = 24), which would dominate at small forcing."""
    r1 = 0.0733
    g = (-1 / r1 + np.sqrt(1 / r1**2 + 4 * np.pi**2)) / (2 * np.pi)
    N, H = 24, 3
    err, err3 = [], []
    for scale in (1.0, 0.1, 0.01):
        p = BeltParameters(Ee=400.0, Ev=25.0, e1=0.00083 * scale, r1=r1)
        s = mm.steady_states(p, g, M=1)
        assert len(s.B) == 1 and s.converged[0]
        hb = hb_from_multimode(p, g, s.modes, s.B[0], N, H)
        err.append(abs(s.midspan_amplitude[0] / hb.midspan_amplitude - 1))
        h3 = 2 * abs(mode_shape(3, g, 0.5) * s.B[0][1])
        err3.append(abs(h3 / hb.midspan_harmonics[2] - 1))
    assert err[0] > err[1] > err[2] and err[2] < 1e-3
    assert err3[0] > err3[1] > err3[2] and err3[2] < 1e-2


def test_csv_deterministic():
    params = BeltParameters(Ee=400.0, Ev=25.0)
    out = []
    for _ in range(2):
        buf = io.StringIO()
        mm.continuation(params, (0.2, 0.3), M=1, n_gamma=41).to_csv(buf)
        out.append(buf.getvalue())
    assert out[0] == out[1] and out[0].startswith("# beltvib multimode: k=1 M=1")


@pytest.mark.parametrize("kw,name", [
    (dict(M=-1), "M"), (dict(M=1.5), "M"), (dict(M="1"), "M"), (dict(M=True), "M"), (dict(M=16), "M"),
    (dict(k=11, M=1), "M"), (dict(k=40, M=0), "k"), (dict(gamma_span=(0.2, 1.0)), "gamma_span"),
    (dict(gamma_span=(-0.1, 0.3)), "gamma_span"), (dict(gamma_span=(0.3, 0.2)), "gamma_span"),
    (dict(model="beam"), "model"), (dict(viscous="both"), "viscous"), (dict(n_gamma=1), "n_gamma"),
])
def test_bad_input(kw, name):
    with pytest.raises(ValueError, match=rf"^{name} = .*allowed"):
        mm.continuation(BeltParameters(Ee=400.0, Ev=25.0), **kw)


def test_bad_input_steady_states():
    p = BeltParameters(Ee=400.0, Ev=25.0)
    with pytest.raises(ValueError, match="^gamma = .*allowed"):
        mm.steady_states(p, 1.2)
    with pytest.raises(ValueError, match="^M = .*allowed"):
        mm.steady_states(p, 0.2, M=-2)
    with pytest.raises(ValueError, match="^params = .*allowed"):
        mm.steady_states({"Ee": 400}, 0.2)


def _distance_to_branch(path, x0, g0):
    """Smallest max |x - x0| over the points of a branch (gamma, x) interpolated linearly to g0 (inf if none)."""
    g, X = path
    d = np.inf
    for i in np.flatnonzero((g[:-1] - g0) * (g[1:] - g0) <= 0):
        w = 0.0 if g[i + 1] == g[i] else (g0 - g[i]) / (g[i + 1] - g[i])
        d = min(d, float(np.max(np.abs(X[i] + w * (X[i + 1] - X[i]) - x0))))
    return d


def test_branches_are_distinct_and_complete():
    """Quasi-static, E_e = 1000: a lower branch across the span and an upper one that enters and leaves at the top
    of the span (its lower fold inside); no branch is traced twice, and M = 0 agrees with the roots of (44)."""
    params = BeltParameters(Ee=1000.0, Ev=25.0)
    for M in (0, 1):
        c = mm.continuation(params, (0.15, 0.35), M=M, model="quasi-static", n_gamma=101)
        assert c.converged and c.n_branches == 2
        paths = [(c.gamma[c.branch == b], np.c_[c.B[c.branch == b].real, c.B[c.branch == b].imag]) for b in range(2)]
        for b in range(2):
            idx = np.flatnonzero(c.branch == b)
            for i in idx[5::40]:       # far (5 % of |x|) from the other branch interpolated to its speed
                x = np.r_[c.B[i].real, c.B[i].imag]
                assert _distance_to_branch(paths[1 - b], x, float(c.gamma[i])) > 0.05 * np.max(np.abs(x))
        if M == 0:   # every root of (44) at these speeds is on one of the branches
            for g in (0.2, 0.3, 0.34):
                n_roots = np.sum(~np.isnan(response(params, [g], model="quasi-static").amplitude))
                n_found = sum(np.sum((pg[:-1] - g) * (pg[1:] - g) <= 0) for pg, _ in paths)
                assert n_found == n_roots


def test_modal_content_recovers_the_resonant_amplitudes_and_the_rest(hb_from_multimode):
    """A state built from known B_j (projected on N sine modes) is read back (to the sine truncation of psi_j); a
    harmonic made of a non-resonant shape only has B = 0 and all of it in the remainder; and a converged
    harmonic-balance state at small forcing matches the multi-mode fixed point."""
    import dataclasses

    r1 = 0.0733
    g = (-1 / r1 + np.sqrt(1 / r1**2 + 4 * np.pi**2)) / (2 * np.pi)
    p = BeltParameters(Ee=400.0, Ev=25.0, e1=0.00083 * 0.01, r1=r1)
    s = mm.steady_states(p, g, M=1)
    N, H = 24, 3
    hb, X = hb_from_multimode(p, g, s.modes, s.B[0], N, H, n_quadrature=96, seed=True)
    built = mm.modal_content(dataclasses.replace(hb, coefficients=X), M=1)
    np.testing.assert_allclose(built.B, s.B[0], rtol=2e-4)
    assert np.all(built.nonresonant < 2e-2)
    np.testing.assert_allclose(built.midspan_resonant, s.midspan_amplitude[0], rtol=5e-4)
    got = mm.modal_content(hb, M=1)
    np.testing.assert_allclose(abs(got.B[0]), abs(s.B[0][0]), rtol=1e-3)
    np.testing.assert_allclose(abs(got.B[1]), abs(s.B[0][1]), rtol=1e-2)   # the third harmonic, as in the test above
    assert abs(got.midspan_resonant / got.midspan_total - 1) < 5e-3
    X2 = np.zeros_like(X)
    X2[1, 1] = 1e-3           # the first harmonic in the shape sin(2 pi xi) alone
    c2 = mm.modal_content(dataclasses.replace(hb, coefficients=X2), M=1)
    xi, w = gauss_legendre(96)
    psi = mode_shape(1, g, xi)
    expect = 0.5e-3 * np.sum(np.sqrt(2) * np.sin(2 * np.pi * xi) * np.conj(psi) * w)
    np.testing.assert_allclose(c2.B[0], expect, rtol=1e-10)
    assert c2.B[1] == 0 and c2.nonresonant[0] > 0.5
    with pytest.raises(ValueError, match="M = 2"):
        mm.modal_content(hb, M=2)
    with pytest.raises(ValueError, match="state"):
        mm.modal_content(X, M=1)


def test_segments_cover_every_point_with_one_stability_each():
    c = mm.continuation(BeltParameters(Ee=400.0, Ev=25.0), (0.2, 0.3), M=1, n_gamma=101)
    segs = c.segments()
    assert len(segs) >= 3 and {st for _, _, st in segs} == {True, False}   # stable, unstable middle, stable
    n_shared = len(segs) - c.n_branches                                        # runs share their end points
    assert sum(g.size for g, _, _ in segs) == c.gamma.size + n_shared
    for g, v, st in segs:
        i = np.flatnonzero(np.isin(c.gamma, g[1:-1]) if g.size > 2 else np.isin(c.gamma, g[:1]))
        assert np.all(c.stable[i] == st)


def test_continuation_without_M_is_converged_in_M():
    from beltvib.numerics import readout

    p = BeltParameters(Ee=400.0, Ev=25.0)
    c = mm.continuation(p, (0.2, 0.3), n_gamma=101)
    assert c.levels[0] == 1 and c.M == c.levels[-1] >= 3 and c.levels_agree
    assert max(c.last_change.values()) < mm.M_RTOL
    one = mm.continuation(p, (0.2, 0.3), M=1, n_gamma=101)            # the old default
    assert abs(readout.peak(one).value / readout.peak(c).value - 1) > 10 * mm.M_RTOL
    assert one.levels == () and one.levels_agree is None
    assert c.M == mm.continuation(p, (0.2, 0.3), M=c.M, n_gamma=101).M


def test_continuation_over_given_M_levels_stops_where_they_agree_or_says_they_ran_out():
    p = BeltParameters(Ee=400.0, Ev=25.0)
    full = mm.continuation(p, (0.2, 0.3), n_gamma=101)               # converged over M = 1, 2, ...
    same = mm.continuation(p, (0.2, 0.3), M=range(1, full.M + 3), n_gamma=101)
    assert same.levels == full.levels and same.levels_agree and same.last_change == full.last_change
    assert np.array_equal(same.midspan_amplitude, full.midspan_amplitude)
    short = mm.continuation(p, (0.2, 0.3), M=(1, 2), n_gamma=101)     # M = 1 -> 2 moves the peak by percents
    assert short.levels == (1, 2) and short.levels_agree is False and short.M == 2
    assert max(short.last_change.values()) >= mm.M_RTOL
    plain = mm.continuation(p, (0.2, 0.3), M=2, n_gamma=101)
    assert np.array_equal(short.midspan_amplitude, plain.midspan_amplitude)     # the finer level is returned


@pytest.mark.parametrize("M", [(1,), (2, 1), (1, 1), (1, 2.0), (True, 2), (1, 16), (-1, 1)])
def test_continuation_rejects_bad_M_levels(M):
    with pytest.raises(ValueError) as e:
        mm.continuation(BeltParameters(Ee=400.0, Ev=25.0), (0.2, 0.3), M=M, n_gamma=11)
    assert str(e.value).startswith("M = ") and "allowed" in str(e.value)


def test_check_M_levels_gives_the_levels_continuation_refines_over():
    assert mm.check_M_levels(range(1, 5)) == (1, 2, 3, 4)
    assert mm.check_M_levels(None) == tuple(range(1, (mm.MAX_MODE - 1) // 2 + 1))
    assert mm.check_M_levels(None, k=3)[-1] == (mm.MAX_MODE // 3 - 1) // 2
    for bad in ((1,), (2, 1), "12", (1, 2.0)):
        with pytest.raises(ValueError, match="allowed"):
            mm.check_M_levels(bad)
