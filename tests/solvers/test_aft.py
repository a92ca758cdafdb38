"""The compiled AFT assembly of the harmonic balance (beltvib.solvers.aft): its restoring force against the Galerkin
model's (the definition), the residual and both Jacobians against the same assembly from the model's numpy force,
its bits independent of the CPU target, the curves of benchmarks/hb_stability.py unchanged but for round-off, and
its input checks."""
import warnings

import numpy as np
import pytest

from beltvib import BeltParameters
from beltvib.solvers import aft
from beltvib.solvers import harmonic_balance as hb
from beltvib.solvers.galerkin import GalerkinModel

from cpu_targets import digests_by_target

CASES = [(400.0, 25.0, 4), (400.0, 0.0, 6), (1000.0, 50.0, 16), (0.0, 25.0, 3)]


@pytest.mark.parametrize("Ee,Ev,N", CASES)
def test_restoring_is_the_model_restoring_force(Ee, Ev, N):
    """r, dr/dq and dr/dq' of the compiled force against restoring_force / restoring_jacobians (the same sums of the
    trapezoidal rule: measured <= 3e-16 of the largest entry)."""
    m = GalerkinModel(BeltParameters(Ee=Ee, Ev=Ev), 0.23, n_modes=N)
    rng = np.random.default_rng(N)
    q, qd = 0.05 * rng.standard_normal((2, 9, N))
    r, jq, jqd = aft.restoring(m.force_arrays(), q, qd, jacobian=True)
    ref_jq, ref_jqd = m.restoring_jacobians(q, qd)
    for got, ref in ((r, m.restoring_force(q, qd)), (jq, ref_jq), (jqd, ref_jqd)):
        scale = max(float(np.max(np.abs(ref))), 1e-300)
        assert got.shape == ref.shape and np.max(np.abs(got - ref)) <= 1e-14 * scale
    np.testing.assert_array_equal(aft.restoring(m.force_arrays(), q, qd), r)
    assert np.max(np.abs(r)) > 0 and (Ev == 0.0) == (np.max(np.abs(jqd)) == 0.0)


def test_force_arrays_only_where_compiled():
    p = BeltParameters(Ee=400.0, Ev=25.0)
    assert isinstance(GalerkinModel(p, 0.2, 4).force_arrays(), aft.ForceArrays)
    for kw in (dict(model="quasi-static"), dict(slope="total")):
        assert GalerkinModel(p, 0.2, 4, **kw).force_arrays() is None
    assert GalerkinModel(BeltParameters(Ee=400.0, Ev=25.0, kelvin="material"), 0.2, 4).force_arrays() is None


@pytest.mark.parametrize("basis", ["odd", "full"])
@pytest.mark.parametrize("N,H,Ev", [(4, 3, 25.0), (8, 5, 0.0), (6, 9, 50.0)])
def test_residual_and_jacobians_are_the_model_assembly(monkeypatch, basis, N, H, Ev):
    """The compiled residual (the Fourier sums of the sample Jacobians instead of one projection per block) against
    the assembly from the model's numpy force (restoring_samples, one projection of the sample Jacobians), at an
    orbit with all harmonics of the basis and under the forcing homotopy: measured <= 1.5e-15 of the largest entry
    of each."""
    params = BeltParameters(Ee=400.0, Ev=Ev)
    bal = hb.HarmonicBalanceSystem(GalerkinModel(params, 0.2, n_modes=N), H, 4 * H + 2, basis)
    monkeypatch.setattr(GalerkinModel, "force_arrays", lambda self: None)
    ref_bal = hb.HarmonicBalanceSystem(GalerkinModel(params, 0.2, n_modes=N), H, 4 * H + 2, basis)
    rng = np.random.default_rng(H)
    x = 0.02 * rng.standard_normal(bal.size) / np.repeat(1.0 + np.arange(bal.nc), N)
    for g, scale in ((0.23, 1.0), (0.31, 0.25)):
        bal.force_scale = ref_bal.force_scale = scale
        got, ref = bal.residual(x, g), ref_bal.residual(x, g)
        for a, b in zip(got, ref):
            assert a.shape == b.shape and np.max(np.abs(a - b)) <= 1e-14 * float(np.max(np.abs(b)))
        np.testing.assert_array_equal(bal.residual(x + 0.0, g + 0.0, jacobian=False), got[0])


def test_speed_quadratic_is_the_numpy_expression_bit_for_bit():
    rng = np.random.default_rng(5)
    q0, q1, q2 = rng.standard_normal((3, 257))
    for g in (0.1, 0.2357, 0.999, float(rng.random())):
        v, dv, vmax = aft.speed_quadratic(q0, q1, q2, g, (40, 200))
        assert np.array_equal(v, q0 + g * q1 + (g * g) * q2) and np.array_equal(dv, q1 + (2.0 * g) * q2)
        assert vmax == np.max(np.abs(v[40:200])) and aft.speed_quadratic(q0, q1, q2, g)[2] == 0.0


_BITS = """
import hashlib, numpy as np
from beltvib import BeltParameters
from beltvib.solvers import aft
from beltvib.solvers.galerkin import GalerkinModel
from beltvib.solvers.harmonic_balance import HarmonicBalanceSystem
digest = hashlib.sha256()
for N, H, basis in ((8, 3, "odd"), (16, 9, "odd"), (5, 3, "full")):
    m = GalerkinModel(BeltParameters(Ee=400.0, Ev=25.0), 0.23, N)
    bal = HarmonicBalanceSystem(m, H, 4 * H + 2, basis)
    x = 1e-2 * np.cos(np.arange(bal.size) * 0.7)
    for part in bal.residual(x, 0.23):
        digest.update(part.tobytes())
    q = 1e-2 * np.sin(np.arange(7 * N).reshape(7, N))
    for part in aft.restoring(m.force_arrays(), q, 0.3 * q[::-1], jacobian=True):
        digest.update(part.tobytes())
print(digest.hexdigest())
"""


def test_bits_do_not_depend_on_the_cpu_target(tmp_path):
    """The same bytes compiled for this CPU (AVX2 or AVX-512 vectors) and for a generic x86-64 (SSE2): no fast-math,
    no fused multiply-add, sums in a fixed order."""
    digests = digests_by_target(_BITS, tmp_path)
    assert digests["host"] == digests["generic"]


@pytest.mark.parametrize("N,H", [(8, 3), (16, 9)])
def test_benchmark_curves_move_by_round_off_only(monkeypatch, N, H):
    """The curves of benchmarks/hb_stability.py (Fig. 4, Ee = 400, Ev = 25) with the compiled AFT against the same
    continuation from the model's numpy force: the same points, folds and stability flags, floquet_max computed at
    the same points, values within round-off (measured: 1e-14 relative)."""
    p = BeltParameters(Ee=400.0, Ev=25.0)
    curves = []
    for compiled in (True, False):
        if not compiled:
            monkeypatch.setattr(GalerkinModel, "force_arrays", lambda self: None)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", hb.ContinuationWarning)
            curves.append(hb.continuation(p, (0.1, 0.4), n_modes=N, harmonics=H))
    a, b = curves
    assert a.converged and b.converged and a.gamma.size == b.gamma.size and a.folds.size == b.folds.size == 2
    np.testing.assert_array_equal(a.stable, b.stable)
    np.testing.assert_array_equal(a.branch, b.branch)
    np.testing.assert_array_equal(a.is_fold, b.is_fold)
    np.testing.assert_array_equal(np.isnan(a.floquet_max), np.isnan(b.floquet_max))
    assert np.any(a.stable) and not np.all(a.stable)
    for f in ("gamma", "midspan_amplitude", "max_amplitude", "folds", "fold_amplitude"):
        np.testing.assert_allclose(getattr(a, f), getattr(b, f), rtol=1e-11, atol=0)
    done = ~np.isnan(a.floquet_max)
    np.testing.assert_allclose(a.floquet_max[done], b.floquet_max[done], rtol=1e-10, atol=0)


def test_inputs_are_checked():
    m = GalerkinModel(BeltParameters(Ee=400.0, Ev=25.0), 0.2, 4)
    q = np.zeros((3, 4))
    with pytest.raises(ValueError, match="arrays"):
        aft.restoring("arrays", q, q)
    with pytest.raises(ValueError, match="q has shape"):
        aft.restoring(m.force_arrays(), q[:, :3], q)
    with pytest.raises(ValueError, match="qdot has shape"):
        aft.restoring(m.force_arrays(), q, q[:2])
    bal = hb.HarmonicBalanceSystem(m, 3, 14, "odd")
    harmonics, parts = np.repeat(bal.hs, 2), np.tile([1, 2], bal.hs.size)
    with pytest.raises(ValueError, match="arrays"):
        aft.BalancePlan(None, bal.theta, harmonics, parts, bal.E, bal.dE, np.ones(bal.nc))
    with pytest.raises(ValueError, match="weight has shape"):
        aft.BalancePlan(m.force_arrays(), bal.theta, harmonics, parts, bal.E, bal.dE, np.ones(3))
