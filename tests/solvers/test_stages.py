"""The compiled RK4 period map (beltvib.solvers.stages) against a plain RK4 loop over the model's stage function, its
bits independent of the CPU target, and its input checks."""

import numpy as np
import pytest

from beltvib.model.parameters import BeltParameters
from beltvib.solvers.galerkin import GalerkinModel
from beltvib.solvers.simulate import n_steps_for, period_map
from beltvib.solvers.stages import FULL, QUASI_STATIC, QUASI_STATIC_PAPER, rk4_period, stage

from cpu_targets import digests_by_target

CASES = [dict(), dict(Ev=0.0), dict(slope="total"), dict(model="quasi-static"),
         dict(model="quasi-static", viscous="paper"), dict(kelvin="material"), dict(model="quasi-static",
                                                                                      slope="total")]
KINDS = [FULL, FULL, FULL, QUASI_STATIC, QUASI_STATIC_PAPER, None, None]


def _model(case, n_modes=6, gamma=0.23):
    case = dict(case)
    params = BeltParameters(Ee=400.0, Ev=case.pop("Ev", 25.0), kelvin=case.pop("kelvin", "partial"))
    return GalerkinModel(params, gamma, n_modes=n_modes, **case)


def _half_steps(model, n_steps):
    h = model.period / n_steps
    tau = 0.5 * h * np.arange(2 * n_steps + 1)
    chord = None if model.slope == "w" else np.stack(model.chord_at(model.Omega * tau), axis=1)[:, :, None]
    return h, model.external_force(tau), chord


def _plain_rk4(k, y, n_steps, h, n_periods):
    """The textbook RK4 loop, the reference route."""
    for _ in range(n_periods):
        for s in range(n_steps):
            i = 2 * s
            k1 = k(i, y)
            k2 = k(i + 1, y + 0.5 * h * k1)
            k3 = k(i + 1, y + 0.5 * h * k2)
            k4 = k(i + 2, y + h * k3)
            y = y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return y


@pytest.mark.parametrize("case,kind", list(zip(CASES, KINDS)))
def test_period_map_is_rk4_over_the_stage_function(case, kind):
    """period_map (compiled loop where the model has stage arrays, Python loop otherwise) against the plain RK4 loop
    over stage_function, which test_galerkin checks against restoring_force: the same end state after two periods."""
    model = _model(case)
    n_steps = n_steps_for(model, 1.0)
    h, force, chord = _half_steps(model, n_steps)
    arrays = model.stage_arrays(force, chord)
    assert (arrays is None if kind is None else arrays.kind == kind)
    y0 = 2e-3 * np.random.default_rng(5).standard_normal(2 * model.n_modes)
    ref = _plain_rk4(model.stage_function(force, chord), y0, n_steps, h, 2)
    y, _, samples = period_map(model, y0, n_steps, monodromy=False, store=True, n_periods=2)
    assert np.all(np.isfinite(ref)) and np.max(np.abs(ref - y0)) > 1e-4       # a real motion, not a blow-up
    np.testing.assert_allclose(y, ref, rtol=1e-11, atol=1e-14 * np.max(np.abs(ref)))
    assert samples.shape == (n_steps, 2 * model.n_modes)


def test_rk4_period_stages_feed_the_monodromy():
    """With monodromy=True the four stage states of every step come back: the first is the step's start, and one step
    of RK4 from it reproduces the next step's start."""
    model = _model({})
    n_steps = 16
    h, force, chord = _half_steps(model, n_steps)
    arrays = model.stage_arrays(force, chord)
    y0 = 0.02 * np.ones(2 * model.n_modes)
    y, samples, stages = rk4_period(arrays, y0, n_steps, h, store=True, monodromy=True)
    np.testing.assert_array_equal(stages[:, 0], samples)
    k = model.stage_function(force, chord)
    np.testing.assert_allclose(stages[1, 0], _plain_rk4(lambda i, v: k(i, v), y0, 1, h, 1), rtol=1e-12)
    np.testing.assert_allclose(stages[0, 1], y0 + 0.5 * h * stage(arrays, 0, y0), rtol=1e-14)


_BITS = """
import hashlib, numpy as np
from beltvib.model.parameters import BeltParameters
from beltvib.solvers.galerkin import GalerkinModel
from beltvib.solvers.simulate import period_map
digest = hashlib.sha256()
for kw in (dict(), dict(model="quasi-static"), dict(model="quasi-static", viscous="paper"), dict(slope="total")):
    m = GalerkinModel(BeltParameters(Ee=400.0, Ev=25.0), 0.23, 16, **kw)
    y0 = 1e-3 * np.cos(np.arange(32.0))
    y, _, s = period_map(m, y0, 120, monodromy=False, store=True, n_periods=2)
    digest.update(y.tobytes()); digest.update(s.tobytes())
print(digest.hexdigest())
"""


def test_bits_do_not_depend_on_the_cpu_target(tmp_path):
    """The same bytes compiled for this CPU (AVX2 or AVX-512 vectors) and for a generic x86-64 (SSE2): no fast-math,
    no fused multiply-add, sums in a fixed order."""
    digests = digests_by_target(_BITS, tmp_path)
    assert digests["host"] == digests["generic"]


def test_inputs_are_checked():
    model = _model({})
    h, force, chord = _half_steps(model, 8)
    arrays = model.stage_arrays(force, chord)
    y0 = np.zeros(2 * model.n_modes)
    with pytest.raises(ValueError, match="arrays"):
        rk4_period("arrays", y0, 8, h)
    with pytest.raises(ValueError, match="n_steps"):
        rk4_period(arrays, y0, 7, h)
    with pytest.raises(ValueError, match="n_steps = 0"):
        rk4_period(arrays, y0, 0, h)
    with pytest.raises(ValueError, match="h = "):
        rk4_period(arrays, y0, 8, -h)
    with pytest.raises(ValueError, match="n_periods"):
        rk4_period(arrays, y0, 8, h, n_periods=2, monodromy=True)
    with pytest.raises(ValueError, match="y0"):
        rk4_period(arrays, y0[:-1], 8, h)
    with pytest.raises(ValueError, match="i = 17"):
        stage(arrays, 17, y0)
    with pytest.raises(ValueError, match="y has shape"):
        stage(arrays, 0, y0[:3])
    with pytest.raises(ValueError, match="force"):
        model.stage_arrays(force[:, :2], chord)
