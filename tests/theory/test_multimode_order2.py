"""The second-order multi-mode theory (issue #9, ``order=2``): its first-order part against the tensor of (28'),
v_1 against the package's boundary-value modal sum fed by the PDE's N(v_0), residuals at the returned fixed
points, the reduction to order 1 as the forcing shrinks, and the rate of agreement with harmonic balance."""
import io

import numpy as np
import pytest

from beltvib import BeltParameters
from beltvib.theory import multimode as mm
from beltvib.theory.bvp import modal_response
from beltvib.model.excitation import forcing_shape
from beltvib.model.modes import mode_shape, omega

R1 = 0.0733
G_RES = (-1 / R1 + np.sqrt(1 / R1**2 + 4 * np.pi**2)) / (2 * np.pi)   # Omega = omega_1 (sigma = 0)


@pytest.mark.parametrize("model,viscous,kelvin", [("full", "derived", "partial"),
                                                  ("quasi-static", "derived", "partial"),
                                                  ("quasi-static", "paper", "partial"), ("full", "derived", "material"),
                                                  ("quasi-static", "derived", "material"),
                                                  ("quasi-static", "paper", "material")])
@pytest.mark.parametrize("M", [0, 2])
def test_first_order_part_is_the_tensor_of_28(model, viscous, kelvin, M):
    """The time-domain evaluation with the Kelvin rates at omega_j and without v_1 is (37') of the cubic tensor."""
    rng = np.random.default_rng(3 + M)
    p = BeltParameters(Ee=400.0, Ev=25.0, kelvin=kelvin)
    flow = mm.SecondOrderFlow(p, 1, M, model, viscous)
    B = 0.005 * (rng.normal(size=M + 1) + 1j * rng.normal(size=M + 1))
    g = 0.23
    ref = flow.first.complex_residual(B, g)
    got, _ = flow.evaluate(B[None], g, rate_frequency=float(omega(1, g)), second=False)
    np.testing.assert_allclose(got[0], ref, rtol=0, atol=1e-12 * np.max(np.abs(ref)))
    # with the actual rates (order 2) the viscous part changes, the elastic part does not
    got_omega, _ = flow.evaluate(B[None], g, second=False)
    assert np.max(np.abs(got_omega[0] - ref)) > 1e-6 * np.max(np.abs(ref))
    pe = BeltParameters(Ee=400.0, Ev=0.0, kelvin=kelvin)
    fe = mm.SecondOrderFlow(pe, 1, M, model, viscous)
    a, _ = fe.evaluate(B[None], g, second=False)
    np.testing.assert_allclose(a[0], fe.first.complex_residual(B, g), rtol=0, atol=1e-12 * np.max(np.abs(a)))


def _benchmark(name):
    """The script benchmarks/<name>.py as a module (the baselines it keeps, which a test checks)."""
    import importlib.util
    import pathlib

    path = pathlib.Path(__file__).resolve().parents[2] / "benchmarks" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"benchmark_{name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _central(flow, x, g, h_rel=1e-6, hg=1e-6):
    """Central differences of the residual (no Jacobian) in x and gamma: the independent route for the exact
    Jacobian."""
    res = lambda y, gg: flow.residual(y, gg, False)   # noqa: E731
    h = h_rel * np.max(np.abs(x))
    Jfd = np.stack([(res(x + h * e, g) - res(x - h * e, g)) / (2 * h) for e in np.eye(x.size)], axis=1)
    return Jfd, (res(x, g + hg) - res(x, g - hg)) / (2 * hg)


@pytest.mark.parametrize("model,viscous,kelvin", [("full", "derived", "partial"),
                                                  ("quasi-static", "derived", "partial"),
                                                  ("quasi-static", "paper", "partial"), ("full", "derived", "material"),
                                                  ("quasi-static", "derived", "material"),
                                                  ("quasi-static", "paper", "material")])
@pytest.mark.parametrize("M", [0, 1, 2, 3])
def test_exact_jacobian_against_central_differences(model, viscous, kelvin, M):
    """dF/d(Re B, Im B) and dF/dgamma of (37'') from the tangent pass against central differences of F at random states
    and speeds (relative error < 1e-6), for both models, both viscous projections and both Kelvin laws."""
    rng = np.random.default_rng(100 + 7 * M + len(model) + 3 * len(viscous) + len(kelvin))
    p = BeltParameters(Ee=float(rng.choice([400.0, 800.0])), Ev=25.0, kelvin=kelvin)
    flow = mm.SecondOrderFlow(p, 1, M, model, viscous, n_modes=None if M < 3 else 33)
    for _ in range(2):
        B = 0.004 * (rng.normal(size=M + 1) + 1j * rng.normal(size=M + 1)) / (1 + np.arange(M + 1))
        x, g = np.r_[B.real, B.imag], float(rng.uniform(0.15, 0.35))
        R, J, Rg = flow.residual(x, g)
        Jfd, Rg_fd = _central(flow, x, g)
        assert np.max(np.abs(J - Jfd)) <= 1e-6 * np.max(np.abs(J)), np.max(np.abs(J - Jfd)) / np.max(np.abs(J))
        assert np.max(np.abs(Rg - Rg_fd)) <= 1e-6 * np.max(np.abs(Rg))
        # the second-order terms are in the Jacobian: it differs from the first-order one at the same state
        J1 = flow.first.residual(x, g)[1]
        assert np.max(np.abs(J - J1)) > 1e-6 * np.max(np.abs(J))


def test_jacobian_from_wirtinger_derivatives():
    """J assembled from dF/dB and dF/dconj(B) (module docstring) is the Jacobian the continuation gets; dF/dconj(B) is
    not zero (F is not holomorphic); with the feedback halved (blend) and v_1 truncated (v1_harmonics) the tangent pass
    still matches central differences; the finite-difference baseline of benchmarks/multimode.py agrees to its
    truncation error."""
    p = BeltParameters(Ee=400.0, Ev=25.0)
    rng = np.random.default_rng(5)
    B = np.array([0.004 - 0.003j, 0.0004 + 0.0002j, -0.0001j])
    x, g = np.r_[B.real, B.imag], 0.231
    flow = mm.SecondOrderFlow(p, 1, 2, "full", "derived")
    a, b = flow.wirtinger(B, g)
    J = flow.residual(x, g)[1]
    m = 3
    Jw = np.block([[(a + b).real, (b - a).imag], [(a + b).imag, (a - b).real]])
    np.testing.assert_allclose(Jw, J, rtol=0, atol=1e-13 * np.max(np.abs(J)))
    assert np.max(np.abs(b)) > 0.01 * np.max(np.abs(a))
    # directional derivative along a random complex direction: dF = a dB + b conj(dB)
    dB = rng.normal(size=m) + 1j * rng.normal(size=m)
    t = 1e-6 * np.max(np.abs(B)) / np.max(np.abs(dB))
    fd = (flow.complex_residual(B + t * dB, g) - flow.complex_residual(B - t * dB, g)) / (2 * t)
    assert np.max(np.abs(a @ dB + b @ np.conj(dB) - fd)) <= 1e-6 * np.max(np.abs(fd))
    for kw in (dict(v1_harmonics=5), dict()):
        f2 = mm.SecondOrderFlow(p, 1, 2, "full", "derived", **kw)
        f2.blend = 0.5
        R, J2, Rg2 = f2.residual(x, g)
        Jfd, Rg_fd = _central(f2, x, g)
        assert np.max(np.abs(J2 - Jfd)) <= 1e-6 * np.max(np.abs(J2))
        assert np.max(np.abs(Rg2 - Rg_fd)) <= 1e-6 * np.max(np.abs(Rg2))
    bench = _benchmark("multimode")             # the baseline of benchmarks/multimode.py
    R_fd, J_fd, Rg_fd = bench.fd_residual(flow, x, g)
    np.testing.assert_allclose(R_fd, flow.residual(x, g)[0], rtol=0, atol=1e-15 * np.max(np.abs(R_fd)))
    assert np.max(np.abs(J_fd - J)) <= 1e-6 * np.max(np.abs(J))
    assert np.max(np.abs(Rg_fd - flow.residual(x, g)[2])) <= 1e-3 * np.max(np.abs(Rg_fd))
    with bench.fd_jacobian():                   # the flow's Jacobian within the block is the baseline's
        np.testing.assert_array_equal(mm.SecondOrderFlow(p, 1, 2, "full", "derived").residual(x, g)[1], J_fd)
    assert np.array_equal(mm.SecondOrderFlow(p, 1, 2, "full", "derived").residual(x, g)[1], J)


def _pde_nonlinearity(params, g, modes, B, Wr, n_t=64):
    """N(v_0) harmonics as callables g_h(xi) from the PDE form (15) sampled in time (full model, partial Kelvin law):
    N = (3/2) E_e v_xi^2 v_xixi + E_v (2 v_xi v_xixi v_xi,tau + v_xi^2 v_xixi,tau) (no flux, no tensor)."""
    th = 2 * np.pi * np.arange(n_t) / n_t

    def at(x, h):
        x = np.asarray(x, float)
        vx = np.zeros((n_t,) + x.shape)
        vxx, vxt, vxxt = (np.zeros_like(vx) for _ in range(3))
        for j, b in zip(modes, B):
            e = np.exp(1j * j * th).reshape((n_t,) + (1,) * x.ndim)
            p1, q1 = mode_shape(j, g, x, 1), mode_shape(j, g, x, 2)
            vx += 2 * (b * p1 * e).real
            vxx += 2 * (b * q1 * e).real
            vxt += 2 * (1j * j * Wr * b * p1 * e).real
            vxxt += 2 * (1j * j * Wr * b * q1 * e).real
        N = 1.5 * params.Ee * vx**2 * vxx + params.Ev * (2 * vx * vxx * vxt + vx**2 * vxxt)
        Nh = np.tensordot(np.exp(-1j * h * th), N, axes=(0, 0)) / n_t
        if h == 1:
            Nh = Nh + forcing_shape(x, g, params.e1, params.r1, params.forcing_convention)
        return Nh

    return at


def test_v1_is_the_modal_sum_of_bvp_fed_by_the_pde():
    """v_1 at xi = 1/2 per harmonic against beltvib.theory.bvp.modal_response (the callable route) of the PDE's
    N(v_0) + f_0, at the fast frequency h omega_1, the resonant mode h excluded."""
    p = BeltParameters(Ee=400.0, Ev=25.0)
    g, M, N = 0.235, 1, 36
    flow = mm.SecondOrderFlow(p, 1, M, "full", "derived", n_modes=N)
    B = np.array([0.004 - 0.002j, 0.0003 + 0.0001j])
    _, c = flow.evaluate(B[None], g)
    gh = _pde_nonlinearity(p, g, flow.modes, B, flow.ops(g).Omega)
    w1 = float(omega(1, g))
    for i, h in enumerate(flow.h1):
        ref = modal_response(lambda x, h=h: gh(x, h), h * w1, g, np.array([0.5]), n_modes=N, exclude=(h,))[0]
        if h in flow.modes:
            ref = ref + mode_shape(int(h), g, 0.5) * B[list(flow.modes).index(h)]
        assert abs(c[0, i] - ref) <= 1e-9 * np.max(np.abs(c)), (h, c[0, i], ref)


def test_order2_fixed_points_have_zero_residual():
    """A continuation through both folds (forcing 0.3 e1, where the curve is short), checked point by point with the
    public residual; the order-1 residual of the same states is not zero."""
    model, viscous = "full", "derived"
    p = BeltParameters(Ee=400.0, Ev=25.0, e1=0.3 * 0.00083)
    c = mm.continuation(p, (0.222, 0.2325), M=1, model=model, viscous=viscous, n_gamma=4, n_seeds=2, order=2)
    assert c.converged and c.order == 2 and c.folds.size == 2
    assert np.all(c.residual < 1e-9)
    for i in np.linspace(0, c.gamma.size - 1, 6).astype(int):
        F = mm.slow_flow_residual(p, c.gamma[i], c.B[i], M=1, model=model, viscous=viscous, order=2)
        fk = abs(mm.SlowFlow(p, 1, 1, model, viscous).coeffs(float(c.gamma[i]))[1])
        assert np.max(np.abs(F)) <= 1e-9 * fk
        # the order-1 residual of the same state is not zero: the second-order terms are there
        F1 = mm.slow_flow_residual(p, c.gamma[i], c.B[i], M=1, model=model, viscous=viscous)
        assert np.max(np.abs(F1)) > 1e-6 * fk
    buf = io.StringIO()
    c.to_csv(buf)
    assert "order=2 n_modes=32" in buf.getvalue().splitlines()[0]
    # the folds are where the slow-flow stability changes (det J = 0)
    for f in c.folds:
        near = np.abs(c.gamma - f) < 2e-3
        assert np.any(c.stable[near]) and np.any(~c.stable[near])


@pytest.mark.parametrize("model,viscous,Ee", [("quasi-static", "paper", 1000.0), ("quasi-static", "derived", 1000.0),
                                              ("full", "derived", 800.0)])
def test_order2_steady_states_have_zero_residual(model, viscous, Ee):
    p = BeltParameters(Ee=Ee, Ev=25.0)
    s = mm.steady_states(p, 0.236, M=1, model=model, viscous=viscous, order=2)
    assert s.converged.all() and s.B.shape[0] >= 1
    for B in s.B:
        F = mm.slow_flow_residual(p, 0.236, B, M=1, model=model, viscous=viscous, order=2)
        assert np.max(np.abs(F)) <= 1e-9 * abs(mm.SlowFlow(p, 1, 1, model, viscous).coeffs(0.236)[1])


def test_order2_reduces_to_order1_as_the_forcing_shrinks():
    """At sigma = 0 the amplitudes scale like f^(1/3) and the second-order terms like |B|^2 ~ f^(2/3) relative:
    the relative difference of the midspan amplitudes must shrink by 10^(2/3) = 4.6 per decade of forcing."""
    d = []
    for scale in (1.0, 0.1, 0.01):
        p = BeltParameters(Ee=400.0, Ev=25.0, e1=0.00083 * scale, r1=R1)
        a1 = mm.steady_states(p, G_RES, M=1).midspan_amplitude
        a2 = mm.steady_states(p, G_RES, M=1, order=2).midspan_amplitude
        assert a1.size == a2.size == 1
        d.append(abs(a2[0] / a1[0] - 1))
    r = np.array(d[:-1]) / np.array(d[1:])
    assert d[0] > 1e-3 and np.all((r > 3.8) & (r < 5.6)), (d, r)


def test_agreement_with_harmonic_balance_improves_at_the_second_order_rate(hb_from_multimode):
    """The same truncation on both sides (harmonics 1 and 3: M = 1 and v_1 kept on h <= 3; HB with H = 3), at sigma = 0:
    the order-1 error shrinks like f^(2/3), the order-2 error like f^(4/3) (down to the Galerkin floor of N = 48)."""
    N, H, M = 48, 3, 1
    e1, e2 = [], []
    for scale in (1.0, 0.3):
        p = BeltParameters(Ee=400.0, Ev=25.0, e1=0.00083 * scale, r1=R1)
        s1 = mm.steady_states(p, G_RES, M=M)
        s2 = mm.steady_states(p, G_RES, M=M, order=2, v1_harmonics=H)
        assert s2.B.shape[0] == 1 and s2.converged.all()
        a2 = s2.midspan_amplitude[0]
        hb = hb_from_multimode(p, G_RES, s1.modes, s1.B[0], N, H).midspan_amplitude
        e1.append(abs(s1.midspan_amplitude[0] / hb - 1))
        e2.append(abs(a2 / hb - 1))
    assert e1[0] > 5e-3 and e2[0] < e1[0] / 5 and e2[1] < e1[1] / 5, (e1, e2)
    rate1, rate2 = np.log(e1[0] / e1[1]) / np.log(1 / 0.3), np.log(e2[0] / e2[1]) / np.log(1 / 0.3)
    assert 0.5 < rate1 < 0.85 and rate2 > 1.05, (rate1, rate2)


@pytest.mark.parametrize("kw,name", [
    (dict(order=3), "order"), (dict(order=0), "order"), (dict(order=1.5), "order"), (dict(order="2"), "order"),
    (dict(order=True), "order"), (dict(order=None), "order"),
    (dict(order=1, n_modes=40), "n_modes"), (dict(order=2, n_modes=8), "n_modes"),
    (dict(order=2, n_modes=1000), "n_modes"),
    (dict(order=2, n_modes=2.5), "n_modes"),
])
def test_bad_order_options(kw, name):
    p = BeltParameters(Ee=400.0, Ev=25.0)
    with pytest.raises(ValueError, match=rf"^{name} = .*allowed"):
        mm.continuation(p, (0.2, 0.3), M=1, **kw)
    with pytest.raises(ValueError, match=rf"^{name} = .*allowed"):
        mm.steady_states(p, 0.23, M=1, **kw)
    with pytest.raises(ValueError, match=rf"^{name} = .*allowed"):
        mm.slow_flow_residual(p, 0.23, np.zeros(2), M=1, **kw)


@pytest.mark.parametrize("args,needle", [(["--order", "3"], "order = 3"), (["--order", "0"], "order = 0"),
                                         (["--order", "2", "--v1-modes", "4"], "n_modes = 4"),
                                         (["--v1-modes", "40"], "n_modes = 40")])
def test_cli_bad_order_one_line_exit_2(args, needle):
    from beltvib.cli import main
    import contextlib
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = main(["multimode", "--Ee", "400", "--span", "0.2", "0.3", *args])
    lines = err.getvalue().strip().splitlines()
    assert code == 2 and len(lines) == 1 and needle in lines[0] and "allowed" in lines[0], err.getvalue()


def test_cli_order2_matches_the_api(tmp_path):
    from beltvib.cli import main
    out = tmp_path / "m2.csv"
    assert main(["multimode", "--Ee", "400", "--Ev", "25", "--span", "0.15", "0.17", "--n-gamma", "11", "--M", "1",
                 "--order", "2", "--csv", str(out)]) == 0
    ref = mm.continuation(BeltParameters(Ee=400, Ev=25), (0.15, 0.17), M=1, n_gamma=11, order=2)
    text = out.read_text()
    assert "order=2" in text.splitlines()[0]
    rows = [line for line in text.splitlines() if not line.startswith("#")]
    data = np.genfromtxt(rows, delimiter=",", names=True)
    np.testing.assert_allclose(data["midspan_amplitude"], ref.midspan_amplitude, rtol=1e-11)


def test_v1_harmonics_is_the_truncated_flow_of_the_rate_test():
    """steady_states(..., v1_harmonics=H) keeps v_1 on h <= H: with H = 3 (M = 1) its state is a zero of the truncated
    flow (SecondOrderFlow(v1_harmonics=3), the flow of the rate test above), with that flow's midspan amplitude, and
    not a zero of the untruncated flow, whose steady state it differs from."""
    p = BeltParameters(Ee=400.0, Ev=25.0, e1=0.00083, r1=R1)
    s3 = mm.steady_states(p, G_RES, M=1, order=2, v1_harmonics=3)
    s9 = mm.steady_states(p, G_RES, M=1, order=2)
    flow = mm.SecondOrderFlow(p, 1, 1, "full", "derived", v1_harmonics=3)
    untruncated = mm.SecondOrderFlow(p, 1, 1, "full", "derived")
    assert s3.B.shape[0] == 1
    x = np.r_[s3.B[0].real, s3.B[0].imag]
    fk = abs(flow.coeffs(G_RES)[1])
    assert np.max(np.abs(flow.residual(x, G_RES, False))) <= 1e-9 * fk
    assert np.max(np.abs(untruncated.residual(x, G_RES, False))) > 1e-6 * fk
    assert np.isclose(s3.midspan_amplitude[0], flow.midspan(x[None], np.array([G_RES]))[0], rtol=1e-10)
    assert abs(s3.midspan_amplitude[0] / s9.midspan_amplitude[0] - 1) > 1e-6
    assert np.all(s3.residual < 1e-9)


@pytest.mark.parametrize("kw", [dict(order=1, v1_harmonics=3), dict(order=2, v1_harmonics=2),
                                dict(order=2, v1_harmonics=1), dict(order=2, v1_harmonics=11),
                                dict(order=2, v1_harmonics=3.0), dict(order=2, v1_harmonics=True)])
def test_bad_v1_harmonics(kw):
    with pytest.raises(ValueError, match=r"^v1_harmonics = .*allowed"):
        mm.steady_states(BeltParameters(Ee=400.0, Ev=25.0), 0.23, M=1, **kw)


# Our own earlier numbers (the evaluation before the speed work of issue 23 item 9, commit 2bc6bd1), not the paper's:
# the rewritten evaluation must reproduce them to 1e-12 relative.
_GOLDEN_TANGENT = {
    ("full", "derived", "partial", "derived"): (
        [-0.005059554969304353 - 0.00017949925517154433j, -0.0033264714445712367 - 0.0030959333675470626j],
        [-2.3735109736853732 - 0.3754413629100654j, -6.891513247520801 - 16.83211769961854j],
        [0.36314156556741706 - 0.2976138309687499j, 0.42691849983035174 + 0.163585918273933j]),
    ("quasi-static", "paper", "material", "printed"): (
        [0.0004027309537865347 - 0.0019558540641755073j, 0.0003413870127274289 - 0.0017752549528318876j],
        [-1.972079164734227 + 0.17555586949344887j, 0.9750440659639998 - 6.452583260973687j],
        [0.3925893149186837 - 0.3126111353304852j, 0.42442942630306674 + 0.16055915497868573j]),
}


@pytest.mark.parametrize("case", sorted(_GOLDEN_TANGENT))
def test_order2_tangent_pinned_to_the_earlier_evaluation(case):
    """F, the sum of the tangent rows and dF/dgamma at one state (M = 1) equal the earlier code's to 1e-12."""
    model, viscous, kelvin, convention = case
    flow = mm.SecondOrderFlow(BeltParameters(Ee=400.0, Ev=25.0, kelvin=kelvin, forcing_convention=convention), 1, 1,
                               model, viscous)
    dirs = np.concatenate([np.eye(flow.m), 1j * np.eye(flow.m)])          # d Re B_i, d Im B_i
    F, dF = flow.tangent(np.array([0.004 - 0.003j, 0.0005 + 0.0002j]), 0.23, dirs, dgamma=True)
    for got, ref in zip((F, dF.sum(axis=0), dF[-1]), _GOLDEN_TANGENT[case]):
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12 * np.max(np.abs(ref)))


def test_order2_curve_pinned_to_the_earlier_evaluation():
    """A small order-2 curve (M = 0) keeps the earlier code's folds, peak and stable count (1e-12 relative)."""
    c = mm.continuation(BeltParameters(Ee=400.0, Ev=25.0), (0.2, 0.26), M=0, n_gamma=4, order=2)
    np.testing.assert_allclose(c.folds, [0.24207070233223257, 0.2291857827094051, 0.24430415771352954,
                                         0.2327008244167047], rtol=1e-12)
    np.testing.assert_allclose(np.max(c.midspan_amplitude), 0.024769376588253646, rtol=1e-12)
    assert int(c.stable.sum()) == 48 and c.gamma.size == 252


# ---------------------------------------------------------------------------------------------- the table in gamma
_VARIANTS = [("full", "derived", "partial"), ("quasi-static", "derived", "partial"),
             ("quasi-static", "paper", "partial"), ("full", "derived", "material"),
             ("quasi-static", "derived", "material"), ("quasi-static", "paper", "material")]


@pytest.mark.parametrize("model,viscous,kelvin", _VARIANTS)
@pytest.mark.parametrize("M", [0, 1, 2])
def test_polynomial_form_is_the_time_domain_evaluation(model, viscous, kelvin, M):
    """At one speed the second-order flow is a polynomial in (B, conj B) of degrees 0 (f_k), 1, 2 (the forced v_1),
    3 and 5: tabulated on a speed interval of width 2e-3 around that speed (where the Chebyshev interpolation is exact
    to rounding) it reproduces F and the midspan amplitude of :meth:`SecondOrderFlow.evaluate` at random states
    (rounding, 1e-12; measured ~5e-15); without the feedback terms (blend 0) it is the first-order part, which it must
    then miss."""
    rng = np.random.default_rng(11 + M + 3 * len(model + viscous + kelvin))
    p = BeltParameters(Ee=400.0, Ev=25.0, kelvin=kelvin)
    flow = mm.SecondOrderFlow(p, 1, M, model, viscous)
    g = float(rng.uniform(0.15, 0.35))
    tab = mm.TabulatedSecondOrderFlow(flow, (g - 1e-3, g + 1e-3))
    assert tab.n_nodes > 0
    gs = np.array([g])
    for _ in range(2):
        B = 0.004 * (rng.normal(size=M + 1) + 1j * rng.normal(size=M + 1)) / (1 + np.arange(M + 1))
        x = np.r_[B.real, B.imag]
        Fe, _ = flow.evaluate(B[None], g)
        Fe = np.r_[Fe[0].real, Fe[0].imag]
        np.testing.assert_allclose(tab.residual(x, g, False), Fe, rtol=0, atol=1e-12 * np.max(np.abs(Fe)))
        np.testing.assert_allclose(tab.midspan(x[None], gs), flow.midspan(x[None], gs), rtol=1e-12, atol=0)
        tab.blend = 0.0
        try:
            assert np.max(np.abs(tab.residual(x, g, False) - Fe)) > 1e-6 * np.max(np.abs(Fe))
        finally:
            tab.blend = 1.0


def _table_error(tab, exact, rng, n=6):
    """Largest relative differences (F, dF/dx, dF/dgamma, midspan amplitude) between the tabulated flow and the exact
    one at random states and off-node speeds inside the table's domain."""
    a, b = tab.domain
    err = np.zeros(4)
    m = exact.m
    for _ in range(n):
        g = float(rng.uniform(a, b))
        B = 0.004 * (rng.normal(size=m) + 1j * rng.normal(size=m)) / (1 + np.arange(m))
        x = np.r_[B.real, B.imag]
        got, ref = tab.residual(x, g), exact.residual(x, g)
        err[:3] = np.maximum(err[:3], [np.max(np.abs(u - v)) / np.max(np.abs(v)) for u, v in zip(got, ref)])
        mids = tab.midspan(x[None], np.array([g]))[0], exact.midspan(x[None], np.array([g]))[0]
        err[3] = max(err[3], abs(mids[0] / mids[1] - 1))
    return err


@pytest.mark.parametrize("model,viscous,kelvin", _VARIANTS)
def test_tabulated_flow_against_the_exact_one(model, viscous, kelvin):
    """The table (Chebyshev in gamma) gives F, its Jacobians and the midspan amplitude of the exact per-speed
    evaluation off its nodes (1e-10 relative), with the feedback halved (blend) too; outside its domain it is the exact
    evaluation (bit for bit); a table whose feedback is off by 1e-6 fails the same comparison."""
    rng = np.random.default_rng(len(model + viscous + kelvin))
    p = BeltParameters(Ee=800.0, Ev=25.0, kelvin=kelvin, forcing_convention="printed" if model == "full" else "derived")
    exact = mm.SecondOrderFlow(p, 1, 1, model, viscous)
    tab = mm.TabulatedSecondOrderFlow(exact, (0.2, 0.3))
    assert tab.n_nodes in mm.TABLE_NODES and tab.domain == (0.2, 0.3)
    assert np.all(_table_error(tab, exact, rng) < 1e-10)
    tab.blend = exact.blend = 0.5
    assert np.all(_table_error(tab, exact, rng, n=2) < 1e-10)
    tab.blend = exact.blend = 1.0
    x = np.array([0.004, 0.0003, -0.002, 0.0001])
    for g in (0.19, 0.31):
        for got, ref in zip(tab.residual(x, g), exact.residual(x, g)):
            np.testing.assert_array_equal(got, ref)
    # a wrong table fails: its feedback terms off by 1e-6 of their size (blend 1 - 1e-6 against the exact flow's 1)
    tab.blend = 1.0 - 1e-6
    assert _table_error(tab, exact, rng)[0] > 1e-10


def test_table_falls_back_to_the_exact_evaluation():
    """When no node count of the sequence reaches the tolerance, the tabulated flow evaluates exactly everywhere."""
    p = BeltParameters(Ee=400.0, Ev=25.0)
    exact = mm.SecondOrderFlow(p, 1, 1, "full", "derived")
    tab = mm.TabulatedSecondOrderFlow(exact, (0.2, 0.3), node_counts=(3,))
    assert tab.n_nodes == 0 and tab.domain == (np.inf, -np.inf)
    x = np.array([0.004, 0.0003, -0.002, 0.0001])
    for got, ref in zip(tab.residual(x, 0.25), exact.residual(x, 0.25)):
        np.testing.assert_array_equal(got, ref)


@pytest.mark.parametrize("M", [1, 2])
def test_tabulated_curve_against_the_exact_curve(M):
    """A continuation with the table against the exact per-speed evaluation (``tabulate=False``), forcing
    0.3 e_1: the same points and stability, the peak within 1e-6 relative and the folds within 1e-7 (the stated
    tolerances; both far smaller in fact, 1e-11)."""
    p = BeltParameters(Ee=400.0, Ev=25.0, e1=0.3 * 0.00083)
    span, kw = (0.224, 0.2315), dict(M=M, n_gamma=2, n_seeds=2, order=2)
    fast = mm.continuation(p, span, **kw)
    ref = mm.continuation(p, span, tabulate=False, **kw)
    assert fast.converged and ref.converged and fast.folds.size == ref.folds.size >= 2
    assert fast.gamma.size == ref.gamma.size and np.array_equal(fast.stable, ref.stable)
    peak = abs(np.max(fast.midspan_amplitude) / np.max(ref.midspan_amplitude) - 1)
    fold = np.max(np.abs(np.sort(fast.folds) - np.sort(ref.folds)))
    assert peak < 1e-6 and fold < 1e-7
    assert peak < 1e-11 and fold < 1e-11 and np.max(np.abs(fast.midspan_amplitude / ref.midspan_amplitude - 1)) < 1e-10
    assert fast.n_modes == ref.n_modes and np.all(fast.residual < 1e-9)


@pytest.mark.parametrize("value", [1, None, "yes", 0.0])
def test_bad_tabulate(value):
    with pytest.raises(ValueError, match=r"^tabulate = .*allowed: True or False"):
        mm.continuation(BeltParameters(Ee=400.0, Ev=25.0), (0.2, 0.3), M=1, order=2, tabulate=value)


@pytest.mark.parametrize("kelvin", ["partial", "material"])
@pytest.mark.parametrize("M", [2, 4])
def test_local_feedback_is_the_field_by_field_evaluation(kelvin, M):
    """The table's feedback terms of the full model by the linearity of the flux in v_1 (one product per block of
    terms, :func:`multimode._feedback_local`) equal the field-by-field evaluation on the xi grid (``local=False``)
    to rounding (2e-13 of the largest coefficient of each degree; measured ~4e-15), off the table's nodes too."""
    p = BeltParameters(Ee=800.0, Ev=25.0, kelvin=kelvin, forcing_convention="printed")
    flow = mm.SecondOrderFlow(p, 1, M, "full", "derived")
    for g in (0.2137, 0.31):
        fast, slow = mm.table_coefficients(flow, g), mm.table_coefficients(flow, g, local=False)
        for got, ref, degree in ((fast.coef, slow.coef, fast.degree), (fast.mid, slow.mid, fast.mid_degree)):
            for d in np.unique(degree):
                sel = degree == d
                assert np.max(np.abs(got[sel] - ref[sel])) <= 2e-13 * np.max(np.abs(ref[sel]))
        assert np.max(np.abs(fast.coef[fast.feedback])) > 0


@pytest.mark.parametrize("kw, name", [({"flow": None}, "flow"), ({"gamma": 1.2}, "gamma"), ({"local": 1}, "local"),
                                      ({"local": True, "model": "quasi-static"}, "local")])
def test_table_coefficients_validates(kw, name):
    model = kw.pop("model", "full")
    args = dict(flow=mm.SecondOrderFlow(BeltParameters(Ee=400.0, Ev=25.0), 1, 1, model, "derived"), gamma=0.22)
    args.update(kw)
    with pytest.raises(ValueError, match=f"^{name} = "):
        mm.table_coefficients(**args)
