"""Tests of the direct simulation (beltvib.solvers.simulate): linear limit, power balance, convergence, sweeps."""
import io

import numpy as np
import pytest

from beltvib import BeltParameters
from beltvib.model.excitation import forcing_shape
from beltvib.solvers.galerkin import GalerkinModel
from beltvib.solvers.simulate import n_steps_for, period_map, steady_state, sweep
from beltvib.model.problem import BeltProblem
from beltvib.solvers.simulate import ShootingOptions

FIG4 = BeltParameters(Ee=400.0, Ev=25.0)


def _exact_linear(params, gamma, c, xi):
    """Closed-form w(xi) of (-Omega^2 + i c Omega) w + 2 i Omega gamma w' + (gamma^2 - 1) w'' = f_0, w(0)=w(1)=0."""
    big_omega = gamma / params.r1
    a0 = forcing_shape(0.0, gamma, params.e1, params.r1, params.forcing_convention)
    b0 = forcing_shape(1.0, gamma, params.e1, params.r1, params.forcing_convention) - a0
    kappa = -big_omega**2 + 1j * c * big_omega
    p1 = b0 / kappa
    p0 = (a0 - 2j * big_omega * gamma * p1) / kappa
    lam = np.roots([gamma**2 - 1, 2j * big_omega * gamma, kappa])
    c1, c2 = np.linalg.solve([[1, 1], [np.exp(lam[0]), np.exp(lam[1])]], [-p0, -(p0 + p1)])
    return p0 + p1 * xi + c1 * np.exp(lam[0] * xi) + c2 * np.exp(lam[1] * xi)


def test_linear_limit_against_the_boundary_value_problem():
    """Ee = Ev = 0 plus damping c v_tau: the shooting steady state equals the exact forced response."""
    p = BeltParameters(Ee=0.0)
    gamma, c = 0.3, 0.05
    st = steady_state(BeltProblem(p, linear_damping=c), gamma, n_modes=16)
    assert st.converged
    w = _exact_linear(p, gamma, c, np.array([0.5]))[0]
    # v = w e^{i Omega tau} + cc: midspan amplitude 2|w|; the N = 16 sine series is accurate to ~1e-3
    assert st.midspan_amplitude == pytest.approx(2 * abs(w), rel=3e-3)
    # and the time history equals the algebraic linear response of the same Galerkin model (RK4 error only)
    m = st.model
    q_exact = 2 * np.real(np.outer(np.exp(1j * m.Omega * st.tau), m.linear_response()))
    assert np.max(np.abs(st.q - q_exact)) < 1e-7 * np.max(np.abs(q_exact))
    # damped linear system: every Floquet multiplier inside the unit circle
    assert st.stable and st.floquet_max < 1


@pytest.mark.parametrize("model, viscous",
                         [("full", "derived"), ("quasi-static", "derived"), ("quasi-static", "paper")])
def test_power_balance_at_a_steady_state(model, viscous):
    """Mean power of the force = mean dissipation by the Kelvin term (gyroscopic and elastic forces do no net work)."""
    st = steady_state(BeltProblem(FIG4, model=model, viscous=viscous), 0.22, n_modes=6)
    assert st.converged
    p_in, p_out = st.power_balance
    assert p_in > 0
    assert p_in == pytest.approx(p_out, rel=1e-4)
    # and the dissipation is not trivially equal: without Ev the model would not dissipate at this state
    m0 = GalerkinModel(BeltParameters(Ee=FIG4.Ee), 0.22, n_modes=6, model=model, viscous=viscous)
    assert np.allclose(m0.dissipation(st.q, st.qdot), 0.0)


def test_convergence_in_modes_and_time_step():
    gamma = 0.2
    a = {n: steady_state(FIG4, gamma, n_modes=n).midspan_amplitude for n in (4, 8, 16)}
    assert abs(a[8] - a[16]) < abs(a[4] - a[16])
    assert abs(a[8] - a[16]) < 1e-2 * a[16]
    fine = steady_state(FIG4, gamma, n_modes=8, options=ShootingOptions(h_omega=0.25)).midspan_amplitude
    assert fine == pytest.approx(a[8], rel=1e-5)


def test_period_map_is_periodic_at_the_solution():
    st = steady_state(FIG4, 0.21, n_modes=4)
    y_end, _, _ = period_map(st.model, st.y0, st.n_steps, monodromy=False, n_periods=3)
    assert np.allclose(y_end, st.y0, rtol=0, atol=1e-8 * np.max(np.abs(st.y0)))
    assert st.window_change < 1e-6


def test_window_check_compares_the_next_periods_with_the_sampled_one():
    """window_change is the change of the midspan amplitude over the n_check periods AFTER the sampled one (it was the
    sampled period compared with itself: always 0, so no state ever failed the check).  A state 1 % off the orbit
    drifts from period to period: the check must see it (computed here by integrating those periods) and fail it.
    The off state is analysed as it is: a Newton tolerance above its residual (9e-3 > ~3e-3) takes no step."""
    st = steady_state(FIG4, 0.235, n_modes=4)
    m, n = st.model, st.model.n_modes
    off = 1.01 * st.y0
    amps = []
    for periods in (1, 2, 3):
        _, _, s = period_map(m, off, st.n_steps, monodromy=False, store=True, n_periods=periods)
        fine = np.fft.irfft(np.fft.rfft(s[:, :n], axis=0), n=1024, axis=0) * (1024 / st.n_steps)
        amps.append(float(np.max(np.abs(m.midspan(fine)))))
    for n_check in (1, 2):
        got = steady_state(FIG4, 0.235, n_modes=4, y0=off,
                           options=ShootingOptions(rtol=9e-3, n_check=n_check, ss_tol=1e-6, prefer_stable=False))
        assert np.array_equal(got.y0, off) and got.n_steps == st.n_steps and got.newton_iterations == 1
        want = max(abs(a - amps[0]) / amps[0] for a in amps[1:1 + n_check])
        assert got.midspan_amplitude == pytest.approx(amps[0], rel=1e-12)
        assert want > 1e-5 and got.window_change == pytest.approx(want, rel=1e-9)
        assert not got.converged
    assert st.converged and st.window_change < 1e-6      # on the orbit: the next period repeats the sampled one


def test_sweep_refinement_solves_each_speed_from_each_start_once(monkeypatch):
    """Where solves fail the sweep halves its step, and its recursion asks again for solves it already did (the same
    speed from the same state: a pure function).  Each is computed once; the result lists what the recursion asks.
    A solve is a model of its own (the speed) whose first period map starts from the start state."""
    from beltvib.solvers import simulate

    models, calls = [], []
    real = simulate.period_map

    def failing_above(model, y0, n_steps, *args, **kw):     # every period map above gamma = 0.2055 diverges (NaN)
        if not any(m is model for m in models):
            models.append(model)
            calls.append((model.gamma, np.asarray(y0).tobytes()))
        out = real(model, y0, n_steps, *args, **kw)
        if model.gamma > 0.2055:
            out = tuple(None if a is None else np.full_like(a, np.nan) for a in out)
        return out

    monkeypatch.setattr(simulate, "period_map", failing_above)
    res = sweep(FIG4, [0.2, 0.21], n_modes=4, progress=False, refine=2)
    assert len(calls) == len(set(calls)), "a solve was repeated"
    # refine = 2 from 0.2 (converged) to 0.21: 0.21 fails; from 0.2 the half 0.205 converges; from there 0.21 fails
    # again, so its halves: 0.2075 fails and 0.21 once more from the state at 0.205 (asked twice, solved once)
    assert np.allclose(res.gamma, [0.2, 0.205, 0.2075, 0.21])
    assert res.converged.tolist() == [True, True, False, False]
    assert len(calls) == 5


def test_sweep_contract_and_deterministic_csv(tmp_path):
    res = sweep(FIG4, [0.16, 0.15], direction="up", n_modes=4, progress=False)
    assert np.array_equal(res.gamma, [0.15, 0.16])
    for name in ("midspan_amplitude", "max_amplitude", "converged"):
        assert getattr(res, name).shape == (2,)
    assert res.converged.dtype == bool and res.converged.all()
    assert np.all(res.max_amplitude >= res.midspan_amplitude * (1 - 1e-9))
    down = sweep(FIG4, [0.15, 0.16], direction="down", n_modes=4, progress=False)
    assert np.array_equal(down.gamma, [0.16, 0.15])
    assert np.allclose(down.midspan_amplitude[::-1], res.midspan_amplitude, rtol=1e-6)  # single-valued here
    path = tmp_path / "a.csv"
    res.to_csv(path)
    again = sweep(FIG4, [0.15, 0.16], direction="up", n_modes=4, progress=False)
    buf = io.StringIO()
    again.to_csv(buf)
    assert path.read_text() == buf.getvalue()
    lines = buf.getvalue().splitlines()
    assert lines[0].startswith("# beltvib sweep") and lines[1].startswith("gamma,midspan_amplitude,max_amplitude")


def test_sweep_shows_the_jump_hysteresis():
    """Up and down sweeps through the fold region end on different branches; the step is halved at the
    jumps (N = 4: the jumps lie near 0.2445 going up and 0.233 coming down, first-order folds 0.253, 0.234)."""
    g = np.round(np.arange(0.22, 0.2601, 0.005), 4)
    up = sweep(FIG4, g, direction="up", n_modes=4, progress=False, refine=3)
    down = sweep(FIG4, g, direction="down", n_modes=4, progress=False, refine=3)
    assert up.converged.all() and down.converged.all()
    assert up.stable.all() and down.stable.all()
    a_up = dict(zip(np.round(up.gamma, 6), up.midspan_amplitude))
    a_down = dict(zip(np.round(down.gamma, 6), down.midspan_amplitude))
    assert a_up[0.24] > 3 * a_down[0.24]          # upper branch going up, lower branch coming down
    assert a_up[0.26] == pytest.approx(a_down[0.26], rel=1e-6)
    assert a_up[0.22] == pytest.approx(a_down[0.22], rel=1e-6)
    for res in (up, down):
        assert set(g) <= set(np.round(res.gamma, 6))          # every requested speed is visited
        assert np.all(np.diff(res.gamma) > 0) if res is up else np.all(np.diff(res.gamma) < 0)
        jumps = res.jumps(2.0)
        assert len(jumps) == 1                                 # one jump each way, located to step / 8
        g_before, g_after, a_before, a_after = jumps[0]
        assert abs(g_after - g_before) <= 0.005 / 8 + 1e-12
        assert (a_after < a_before) == (res is up)             # down going up, up coming down
    with pytest.raises(ValueError, match="ratio"):
        up.jumps(0.5)


def test_n_steps_resolves_the_top_mode():
    m = GalerkinModel(FIG4, 0.22, n_modes=16)
    n = n_steps_for(m, 0.5)
    assert n % 4 == 0 and m.period / n * 16 * np.pi <= 0.5


@pytest.mark.parametrize("kwargs, match", [
    (dict(direction="sideways"), "direction"), (dict(gamma=[0.2, 1.2]), "gamma"), (dict(gamma=[0.0]), "gamma"),
    (dict(gamma=[]), "gamma"), (dict(problem=None), "problem"), (dict(n_modes=0), "n_modes"),
    (dict(options=dict(h_omega=0.5)), "options"), (dict(refine=-1), "refine"),
    (dict(refine=1.5), "refine"), (dict(jump_ratio=1.0), "jump_ratio"),
])
def test_sweep_input_validation(kwargs, match):
    args = dict(problem=FIG4, gamma=[0.2], n_modes=2, progress=False)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        sweep(**args)


def test_steady_state_input_validation():
    with pytest.raises(ValueError, match="y0"):
        steady_state(FIG4, 0.2, n_modes=2, y0=np.zeros(3))
    with pytest.raises(ValueError, match="max_rounds"):
        steady_state(FIG4, 0.2, n_modes=2, options=ShootingOptions(max_rounds=-1))
    with pytest.raises(ValueError, match="gamma"):
        steady_state(FIG4, 1.5, n_modes=2)


@pytest.mark.parametrize("options, name", [(dict(max_iter=0), "max_iter = 0"),
                                           (dict(max_iter=1e20), "max_iter = 1e+20"),
                                           (dict(n_transient=0), "n_transient = 0"),
                                           (dict(max_rounds=-1), "max_rounds = -1"),
                                           (dict(ss_tol=0.0), "ss_tol = 0.0")])
def test_sweep_validates_steady_state_options(options, name):
    """max_iter = 0 through sweep() used to run with no Newton step and report 'not converged'."""
    from beltvib.solvers.simulate import sweep

    with pytest.raises(ValueError, match=name.replace("+", r"\+")):
        sweep(BeltParameters(Ee=400.0, Ev=25.0), [0.2], n_modes=2, options=ShootingOptions(**options))


@pytest.mark.parametrize("kwargs, match", [(dict(h_omega=3.0), "h_omega"), (dict(rtol=-1.0), "rtol"),
                                           (dict(rtol=0.1), "rtol"), (dict(prefer_stable=1), "prefer_stable"),
                                           (dict(floquet_tol=0.0), "floquet_tol")])
def test_shooting_options_validate(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ShootingOptions(**kwargs)
    assert ShootingOptions().replace(h_omega=1.0).h_omega == 1.0
