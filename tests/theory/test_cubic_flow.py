"""beltvib.theory.cubic_flow: the compiled slow-flow residual against its definition, evaluated term by term, its
Jacobian and speed derivative against central differences, the same bytes compiled for this CPU and for a generic
x86-64, and its checks."""

import numpy as np
import pytest

from beltvib.theory.cubic_flow import CubicFlow

from cpu_targets import digests_by_target


def _structure(m, G, seed):
    rng = np.random.default_rng(seed)
    lin = 1.0 + rng.random(m)
    monomials = rng.integers(0, 2 * m, size=(G, 3))
    target = rng.integers(0, m, size=G)
    return rng, lin, monomials, target


def _definition(x, sigma, fk, c, lin, monomials, target):
    """F_j = lin_j sigma B_j + sum_g c_g Z_a Z_b Z_c [target_g = j] + f_k [j = 0], one term at a time."""
    m = lin.size
    B = x[:m] + 1j * x[m:]
    Z = np.concatenate([B, B.conj()])
    F = lin * sigma * B
    for g, (a, b, cc) in enumerate(monomials):
        F[target[g]] += c[g] * Z[a] * Z[b] * Z[cc]
    F[0] += fk
    return np.concatenate([F.real, F.imag])


@pytest.mark.parametrize("m,G", [(1, 2), (2, 6), (4, 37), (8, 261)])
def test_residual_jacobian_and_speed_derivative(m, G):
    rng, lin, monomials, target = _structure(m, G, m)
    flow = CubicFlow(lin, monomials, target)
    x = 0.3 * rng.standard_normal(2 * m)
    c = rng.standard_normal(G) + 1j * rng.standard_normal(G)
    dc = rng.standard_normal(G) + 1j * rng.standard_normal(G)
    sigma, fk, dsig, dfk = 0.7, 0.2 - 0.1j, -1.3, 0.05j
    R, J, Rg = flow.evaluate(x, sigma, fk, c, dsig, dfk, dc)
    scale = np.max(np.abs(R))
    np.testing.assert_allclose(R, _definition(x, sigma, fk, c, lin, monomials, target), rtol=0, atol=1e-13 * scale)
    np.testing.assert_array_equal(flow.evaluate(x, sigma, fk, c, jacobian=False), R)
    h = 1e-6
    for i in range(2 * m):
        e = np.zeros(2 * m)
        e[i] = h
        fd = (flow.evaluate(x + e, sigma, fk, c, jacobian=False) - flow.evaluate(x - e, sigma, fk, c,
                                                                               jacobian=False)) / (2 * h)
        np.testing.assert_allclose(J[:, i], fd, rtol=0, atol=1e-7 * max(scale, 1.0))
    # d/dgamma with sigma, f_k, c moving at the given rates
    fd_g = (_definition(x, sigma + h * dsig, fk + h * dfk, c + h * dc, lin, monomials, target)
            - _definition(x, sigma - h * dsig, fk - h * dfk, c - h * dc, lin, monomials, target)) / (2 * h)
    np.testing.assert_allclose(Rg, fd_g, rtol=0, atol=1e-7 * max(scale, 1.0))


_BITS = """
import hashlib, numpy as np
from beltvib.model.parameters import BeltParameters
from beltvib.theory import multimode as mm
digest = hashlib.sha256()
for M in (1, 3):
    flow = mm.SlowFlow(BeltParameters(Ee=800.0, Ev=25.0), 1, M, "full", "derived")
    rng = np.random.default_rng(M)
    for x, g in zip(0.004 * rng.standard_normal((16, 2 * flow.m)), rng.uniform(0.2, 0.3, 16)):
        for v in flow.residual(x, float(g)):
            digest.update(v.tobytes())
print(digest.hexdigest())
"""


def test_bits_do_not_depend_on_the_cpu_target(tmp_path):
    """The first-order flow's R, dR/dx and dR/dgamma (M = 1, 3) with the same bytes compiled for this CPU and for a
    generic x86-64 (SSE2): no fast-math, no fused multiply-add, sums in a fixed order."""
    digests = digests_by_target(_BITS, tmp_path)
    assert digests["host"] == digests["generic"]


def test_inputs_are_checked():
    _, lin, monomials, target = _structure(2, 6, 0)
    with pytest.raises(ValueError, match="lin"):
        CubicFlow([np.nan, 1.0], monomials, target)
    with pytest.raises(ValueError, match="monomials"):
        CubicFlow(lin, monomials[:, :2], target)
    with pytest.raises(ValueError, match="monomials"):
        CubicFlow(lin, np.full((6, 3), 4), target)
    with pytest.raises(ValueError, match="target"):
        CubicFlow(lin, monomials, np.full(6, 2))
    flow = CubicFlow(lin, monomials, target)
    c = np.ones(6, complex)
    with pytest.raises(ValueError, match="x has shape"):
        flow.evaluate(np.zeros(3), 0.0, 0.0, c)
    with pytest.raises(ValueError, match="c has shape"):
        flow.evaluate(np.zeros(4), 0.0, 0.0, c[:5])
