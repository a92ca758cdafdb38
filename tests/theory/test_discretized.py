"""beltvib.theory.discretized, the discretize-first route: checked against multiple scales and against itself."""
from __future__ import annotations

import numpy as np
import pytest

from beltvib import BeltParameters, response
from beltvib.theory.discretized import discretized_response, modal_system

GAMMA = np.linspace(0.1, 0.4, 21)


@pytest.mark.parametrize("model", ["quasi-static", "full"])
def test_first_order_detuning_reproduces_multiple_scales(model):
    # independent routes: numerical projection + averaging + root finding vs the closed-form cubic (44)
    p = BeltParameters(Ee=400.0)
    d = discretized_response(p, GAMMA, model=model, detuning="expanded")
    m = response(p, GAMMA, model=model)
    np.testing.assert_array_equal(d.n_roots, m.n_roots)
    np.testing.assert_allclose(d.amplitude, m.amplitude, rtol=1e-10, equal_nan=True)
    np.testing.assert_array_equal(d.stable, m.stable)
    ok = np.isfinite(m.phase)
    np.testing.assert_allclose(np.exp(1j * d.phase[ok]), np.exp(1j * m.phase[ok]), atol=1e-9)
    assert (d.n_roots == 3).any() and (d.n_roots == 1).any()   # the comparison covers both regimes


def test_numerical_viscous_stress_supports_the_derived_projection():
    p = BeltParameters(Ee=400.0, Ev=25.0)
    d = discretized_response(p, GAMMA, model="quasi-static", detuning="expanded")
    derived = response(p, GAMMA, model="quasi-static", viscous="derived")
    paper = response(p, GAMMA, model="quasi-static", viscous="paper")
    np.testing.assert_allclose(d.amplitude, derived.amplitude, rtol=1e-10, equal_nan=True)
    same = d.n_roots == paper.n_roots
    assert (~same).any() or np.nanmax(np.abs(d.amplitude[same] / paper.amplitude[same] - 1)) > 1e-3


def test_full_model_with_damping_matches_multiple_scales():
    p = BeltParameters(Ee=800.0, Ev=50.0, forcing_convention="printed")
    d = discretized_response(p, GAMMA, model="full", detuning="expanded")
    m = response(p, GAMMA, model="full")
    np.testing.assert_allclose(d.amplitude, m.amplitude, rtol=1e-10, equal_nan=True)
    np.testing.assert_array_equal(d.stable, m.stable)


def test_nonlinearity_is_phase_invariant_and_cubic():
    p = BeltParameters(Ee=400.0, Ev=25.0)
    a = 0.003 + 0.001j
    for model in ("quasi-static", "full"):
        base = modal_system(p, 0.22, model=model).nonlinearity(a)
        rot = modal_system(p, 0.22, model=model).nonlinearity(a * np.exp(0.7j))
        assert abs(rot - np.exp(0.7j) * base) < 1e-12 * abs(base)
        assert abs(modal_system(p, 0.22, model=model).nonlinearity(2 * a) - 8 * base) < 1e-12 * abs(base)


def test_fast_phase_averaging_is_alias_free():
    p = BeltParameters(Ee=400.0, Ev=25.0)
    a = 0.004 - 0.002j
    ref = modal_system(p, 0.3, n_theta=64).nonlinearity(a)
    for n in (5, 8, 16):
        assert abs(modal_system(p, 0.3, n_theta=n).nonlinearity(a) - ref) < 1e-12 * abs(ref)


def test_exact_detuning_linear_limit():
    # E_e = 0: the single-mode steady state solves Lambda(Omega) a = f_k, with
    # Lambda(Omega) = -(Omega - omega_k)(Omega + omega_k + g_k), g_k = 2 k pi gamma^2 (eq. 34), by hand
    p = BeltParameters(Ee=0.0)
    g = np.array([0.12, 0.3, 0.37])
    d = discretized_response(p, g, detuning="exact")
    assert np.all(d.n_roots == 1)
    for gi, alpha in zip(g, d.amplitude[:, 0]):
        s = modal_system(p, gi, detuning="exact")
        big, w = gi / p.r1, np.pi * (1 - gi**2)
        lam = -(big - w) * (big + w + 2 * np.pi * gi**2)
        assert s.Lambda == pytest.approx(lam, rel=1e-12)
        assert alpha == pytest.approx(2 * abs(s.f) / abs(lam), rel=1e-10)
        assert abs(s.residual(alpha / 2 * np.exp(-1j * d.phase[list(g).index(gi), 0]))) < 1e-10 * abs(s.f)


def test_exact_and_expanded_agree_at_resonance_only():
    p = BeltParameters(Ee=400.0)
    g = np.array([0.1, 0.2192, 0.4])
    ex = discretized_response(p, g, detuning="exact")
    fo = discretized_response(p, g, detuning="expanded")
    r = np.abs(ex.amplitude[:, 0] / fo.amplitude[:, 0] - 1)
    assert r[1] < 1e-3 and r[0] > 0.1


@pytest.mark.parametrize("kwargs, name", [
    (dict(params={"Ee": 400}), "params"),
    (dict(gamma=[0.2, 1.2]), "gamma"),
    (dict(gamma=[0.0]), "gamma"),
    (dict(model="linear"), "model"),
    (dict(detuning="second"), "detuning"),
    (dict(n_theta=4), "n_theta"),
    (dict(n_xi=0), "n_xi"),
    (dict(n_r=5), "n_r"),
    (dict(k=0), "k"),
])
def test_invalid_input_names_the_parameter(kwargs, name):
    args = dict(params=BeltParameters(Ee=400.0), gamma=[0.2])
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        discretized_response(args.pop("params"), args.pop("gamma"), **args)


def test_modal_system_rejects_arrays_of_speeds():
    with pytest.raises(ValueError, match="gamma"):
        modal_system(BeltParameters(Ee=400.0), [0.2, 0.3])
