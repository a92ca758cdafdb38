"""beltvib.numerics.monodromy: the shared RK4 monodromy against closed forms."""

import numpy as np
import pytest
from scipy.linalg import expm

from beltvib.numerics.monodromy import (ordered_product, rk4_step_matrices, rk4_step_matrices_second_order,
                                        steps_per_period)

from cpu_targets import digests_by_target


def monodromy_on_orbit(a_of_phase, period, rate, h_omega):
    """Monodromy of z' = A(tau) z over one period by the shared RK4 steps, A a function of the phase
    theta = 2 pi tau / period: ``a_of_phase(theta (k,)) -> (k, m, m)``."""
    n = steps_per_period(period, rate, h_omega, multiple=1)
    h = period / n
    a = a_of_phase(2.0 * np.pi * np.arange(2 * n + 1) / (2 * n))
    a1, a2, a3 = a[0:-1:2], a[1::2], a[2::2]
    return ordered_product(rk4_step_matrices(a1, a2, a2, a3, h))


def test_step_rule():
    assert steps_per_period(1.0, 10.0, 0.5) == 32                 # floor of 32 steps
    assert steps_per_period(10.0, 10.0, 0.5) == 200               # h * rate = 0.5 exactly
    assert steps_per_period(10.0, 10.1, 0.5) == 204               # next multiple of 4
    assert steps_per_period(10.0, 10.1, 0.5, multiple=1) == 202
    assert type(steps_per_period(10.0, 10.1, 0.5)) is int                # a scalar gives an int
    for kw in (dict(h_omega=3.0), dict(h_omega=0.0), dict(multiple=0)):
        with pytest.raises(ValueError):
            steps_per_period(10.0, 10.0, **kw)


def test_step_rule_on_arrays_is_the_scalar_rule():
    rng = np.random.default_rng(3)
    period, rate = rng.uniform(0.5, 40.0, 50), rng.uniform(0.1, 30.0, 50)
    rate[:3] = (10.0, 10.1, 0.2)                                   # exact h * rate = 0.5, a multiple, the floor of 32
    period[:3] = 10.0
    for multiple in (1, 4):
        got = steps_per_period(period, rate, 0.5, multiple=multiple)
        assert got.dtype.kind == "i"
        assert got.tolist() == [steps_per_period(p, r, 0.5, multiple=multiple) for p, r in zip(period, rate)]
    assert steps_per_period(10.0, np.array([10.0, 10.1]), 0.5).tolist() == [200, 204]     # broadcast
    with pytest.raises(ValueError):
        steps_per_period(period, -rate, 0.5)


def test_step_matrix_is_the_rk4_step():
    rng = np.random.default_rng(1)
    a1, a2, a3, a4 = rng.standard_normal((4, 3, 3))
    z, h = rng.standard_normal(3), 0.1
    k1 = a1 @ z
    k2 = a2 @ (z + 0.5 * h * k1)
    k3 = a3 @ (z + 0.5 * h * k2)
    k4 = a4 @ (z + h * k3)
    np.testing.assert_allclose(rk4_step_matrices(a1, a2, a3, a4, h) @ z, z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4),
                               rtol=1e-14)


def test_ordered_product_is_time_ordered():
    rng = np.random.default_rng(2)
    s = rng.standard_normal((7, 2, 2))
    ref = np.eye(2)
    for m in s:
        ref = m @ ref
    np.testing.assert_allclose(ordered_product(s), ref, rtol=1e-12)


def test_constant_and_periodic_systems():
    """Constant A: exp(A T), RK4 error ~ h^4 (about 16x smaller per halving of the step)."""
    a = np.array([[0.0, 1.0], [-4.0, -0.1]])
    T = 2 * np.pi
    phi = monodromy_on_orbit(lambda th: np.broadcast_to(a, th.shape + (2, 2)), T, 8.0, 0.5)
    err = np.max(np.abs(phi - expm(a * T)))
    assert 1e-11 < err < 1e-4
    phi2 = monodromy_on_orbit(lambda th: np.broadcast_to(a, th.shape + (2, 2)), T, 8.0, 0.25)
    assert np.max(np.abs(phi2 - expm(a * T))) < err / 10            # fourth order: ~16x per halving


@pytest.mark.parametrize("bad", [0.0, -0.5, 2.5, np.nan, [0.5, 0.6], "0.5", True])
def test_check_h_omega_names_the_parameter_and_its_range(bad):
    from beltvib.numerics.monodromy import check_h_omega

    with pytest.raises(ValueError, match="h_omega"):
        check_h_omega(bad)


def test_check_h_omega_is_the_one_rule_of_every_solver():
    from beltvib.numerics.continuation import ContinuationOptions
    from beltvib.numerics.monodromy import check_h_omega
    from beltvib.solvers.simulate import ShootingOptions

    assert check_h_omega(2) == 2.0 and isinstance(check_h_omega(np.float32(0.5)), float)
    for make in (lambda h: ContinuationOptions(h_omega=h), lambda h: ShootingOptions(h_omega=h)):
        make(2.0)
        with pytest.raises(ValueError, match="0 < h_omega <= 2"):
            make(2.000001)


def _numpy_second_order_steps(b1, b2, b3, b4, h):
    """The second-order step formula in numpy operations only (the reference route for the compiled passes): the
    same additions and products in the same order, whole arrays at a time."""
    s, m = b1.shape[0], b1.shape[-2]
    n2 = 2 * m
    h = np.broadcast_to(np.asarray(h, dtype=float).reshape(-1, 1, 1), (s, 1, 1))
    eye = np.eye(n2)
    p = np.zeros((s, n2, n2))
    p[:, :m, m:] = np.eye(m)
    p[:, m:] = b1
    acc = p.copy()
    y = p * (0.5 * h) + eye
    for b, c, w in ((b2, 0.5, 2), (b3, 1.0, 2), (b4, None, 1)):
        p = np.concatenate([y[:, m:], b @ y], axis=1)
        for _ in range(w):
            acc = acc + p
        if c is not None:
            y = p * (c * h) + eye
    return acc * (h / 6.0) + eye


@pytest.mark.parametrize("N,s", [(1, 3), (4, 7), (8, 5)])
def test_second_order_steps_are_the_numpy_formula_bit_for_bit(N, s):
    rng = np.random.default_rng(N)
    b = [rng.standard_normal((s, N, 2 * N)) for _ in range(4)]
    for h in (0.01, 0.1 * rng.random(s)):
        assert np.array_equal(rk4_step_matrices_second_order(*b, h), _numpy_second_order_steps(*b, h))


_BITS = r"""
import hashlib
import numpy as np
from beltvib.numerics.monodromy import rk4_step_matrices_second_order
rng = np.random.default_rng(7)
b = [rng.standard_normal((9, 6, 12)) for _ in range(4)]
print(hashlib.sha256(rk4_step_matrices_second_order(*b, 0.1 * rng.random(9)).tobytes()).hexdigest())
"""


def test_second_order_steps_do_not_depend_on_the_cpu_target(tmp_path):
    """The compiled passes give the same bytes for this CPU and for a generic x86-64 (no fast-math, no FMA)."""
    digests = digests_by_target(_BITS, tmp_path)
    assert digests["host"] == digests["generic"]
