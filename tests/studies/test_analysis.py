"""beltvib.studies.analysis: resonance speeds in closed form against root finding, Fig. 4 reductions, HB states."""
import numpy as np

from beltvib.model.problem import BeltProblem
import pytest
from scipy.optimize import brentq

from beltvib import BeltParameters, excitation_frequency, omega, response
from beltvib.studies.analysis import (amplitude_reduction, detuning, hb_states_at, largest_stable, resonance_speeds,
                              resonance_speeds_in)

R1 = BeltParameters.R1_PAPER


@pytest.mark.parametrize("h,k", [(1, 1), (2, 1), (3, 1), (1, 2), (3, 5), (7, 12)])
def test_resonance_speed_closed_form_against_brentq(h, k):
    g = brentq(lambda x: float(h * excitation_frequency(x, R1) - omega(k, x)), 1e-12, 1 - 1e-12, xtol=1e-15)
    assert float(resonance_speeds(R1, h, k)) == pytest.approx(g, abs=1e-14)
    g0 = float(resonance_speeds(R1, h, k))
    assert h * g0 / R1 == pytest.approx(float(omega(k, g0)), rel=1e-13)       # h Omega = omega_k


def test_resonance_speeds_broadcast_and_span():
    table = resonance_speeds(R1, np.arange(1, 4)[:, None], np.arange(1, 5))
    assert table.shape == (3, 4)
    assert np.all(np.diff(table, axis=0) < 0) and np.all(np.diff(table, axis=1) > 0)   # higher h: lower speed
    assert table[1, 1] == pytest.approx(table[0, 0], abs=1e-15)    # 2 Omega = omega_2 <=> Omega = omega_1
    inside = resonance_speeds_in(R1, (0.1, 0.4), 8, 3)
    assert inside == sorted(inside) and all(0.1 < g < 0.4 for g in inside)
    expected = set()
    for h in (1, 2, 3):
        for k in range(1, 9):
            root = brentq(lambda x: float(h * excitation_frequency(x, R1) - omega(k, x)), 1e-12, 1 - 1e-12, xtol=1e-15)
            if 0.1 < root < 0.4:
                expected.add(round(root, 10))
    assert inside == sorted(expected)
    for bad in (dict(h=0), dict(k=1.5), dict(h=[1, -2])):
        with pytest.raises(ValueError, match="h|k"):
            resonance_speeds(R1, **{**dict(h=1, k=1), **bad})
    with pytest.raises(ValueError, match="r1"):
        resonance_speeds(0.0, 1, 1)


def test_largest_stable_and_reduction():
    g = np.linspace(0.1, 0.4, 301)
    ref = response(BeltParameters(Ee=400.0), g)
    damped = response(BeltParameters(Ee=400.0, Ev=25.0), g)
    a_grid, at_grid = largest_stable(damped, locate=False)
    stable = np.where(damped.stable, damped.amplitude, -1.0)
    i, j = np.unravel_index(np.argmax(stable), stable.shape)
    assert (a_grid, at_grid) == (stable[i, j], g[i]) and damped.stable[i, j]
    # located between the grid speeds: above the grid's maximum, within its neighbours, a stable state there, and a
    # maximum of the stable states nearby
    a, at = largest_stable(damped)
    assert a > a_grid and g[i - 1] < at < g[i + 1]
    here = response(BeltParameters(Ee=400.0, Ev=25.0), [at - 1e-6, at, at + 1e-6])
    top = np.nanmax(np.where(here.stable, here.amplitude, np.nan), axis=1)
    assert top[1] == pytest.approx(a, rel=1e-14) and top[0] <= a and top[2] <= a
    # the same on another grid, where the grid maxima differ
    other = response(BeltParameters(Ee=400.0, Ev=25.0), np.linspace(0.1, 0.4, 3001))
    assert abs(largest_stable(other, locate=False)[0] / a_grid - 1) > 1e-4
    assert largest_stable(other)[0] == pytest.approx(a, rel=1e-10)
    with pytest.raises(ValueError, match="locate"):
        largest_stable(damped, locate="yes")
    red = amplitude_reduction(damped, ref)
    assert red == pytest.approx(100 * (1 - a / largest_stable(ref)[0]))
    assert 0 < red < 100
    empty = response(BeltParameters(Ee=400.0), [0.1])
    empty = type(empty)(**{**empty.__dict__, "stable": np.zeros_like(empty.stable)})
    assert np.isnan(largest_stable(empty)[0])


def test_detuning():
    c = response(BeltParameters(Ee=400.0, Ev=25.0), [0.15, 0.2191, 0.3])
    mu = detuning(c)
    np.testing.assert_allclose(mu, c.gamma / R1 - np.pi * (1 - c.gamma**2), rtol=1e-13)
    assert mu[0] < 0 < mu[2]


def test_hb_states_at_speeds():
    from beltvib.solvers.harmonic_balance import continuation

    p = BeltParameters(Ee=400.0, Ev=25.0)
    curve = continuation(p, (0.2, 0.26), n_modes=3, harmonics=1)
    lo, hi = sorted(curve.folds)[:2]
    states = hb_states_at(curve, 0.5 * (lo + hi))            # between the folds: three states
    assert len(states) == 3 and all(s.converged for s in states)
    assert sorted(s.stable for s in states) == [False, True, True]
    assert len(hb_states_at(curve, 0.201)) == 1
    amps = sorted(s.midspan_amplitude for s in states)
    assert amps[0] < amps[1] < amps[2]


def test_hb_states_at_passes_slope_damping_basis():
    """The curve's slope, linear_damping and basis reach the Newton at the speed (an explicit value wins): each
    state equals periodic_state at that speed with the same option, and differs from the default's."""
    from beltvib.solvers.harmonic_balance import continuation, periodic_state

    p = BeltParameters(Ee=400.0, Ev=25.0)
    g = 0.21
    cases = [(BeltProblem(p, linear_damping=0.05), {}, ("linear_damping", 0.05)),
             (BeltProblem(p, slope="total"), {}, ("slope", "total")), (p, dict(basis="full"), ("basis", "full"))]
    for problem, opts, (name, value) in cases:
        curve = continuation(problem, (0.2, 0.22), n_modes=3, harmonics=2, **opts)
        assert getattr(curve, name) == value                          # the curve records what produced it
        states = hb_states_at(curve, g)
        assert len(states) == 1 and states[0].converged
        direct = periodic_state(problem, g, n_modes=3, harmonics=2, **opts)
        np.testing.assert_allclose(states[0].coefficients, direct.coefficients, rtol=1e-8, atol=1e-12)
        # the default problem (no damping, slope w, odd basis) has another state: the option took effect
        default = hb_states_at(curve, g, **{"linear_damping": 0.0, "slope": "w", "basis": "odd"})
        assert len(default) == 1
        if name == "basis":     # the full basis balances the even harmonics too: the same orbit, another Newton
            assert states[0].iterations != default[0].iterations or not np.array_equal(
                states[0].coefficients, default[0].coefficients)
        else:
            assert abs(states[0].midspan_amplitude - default[0].midspan_amplitude) > 1e-6 * default[0].midspan_amplitude


def test_hb_states_at_rejects_bad_options():
    from beltvib.solvers.harmonic_balance import continuation

    curve = continuation(BeltParameters(Ee=400.0, Ev=25.0), (0.2, 0.22), n_modes=3, harmonics=1)
    for kw, word in ((dict(slope="V"), "slope"), (dict(linear_damping=-1.0), "linear_damping"),
                     (dict(basis="even"), "basis")):
        with pytest.raises(ValueError, match=word):
            hb_states_at(curve, 0.21, **kw)
