"""beltvib.theory.polynomial_flow: the compiled residual of a tabulated polynomial flow against its definition,
evaluated term by term (R, the Jacobian from the monomials' derivatives, dR/dgamma from the derivative's series), the
Chebyshev basis against cos(k arccos u), the batch against single points, the same bytes compiled for this CPU and for
a generic x86-64, and its checks."""

import numpy as np
import pytest

from beltvib.theory.polynomial_flow import PolynomialFlow, chebyshev_basis

from cpu_targets import digests_by_target


def _structure(m, G, n, seed):
    rng = np.random.default_rng(seed)
    monomials = rng.integers(0, 2 * m + 1, size=(G, 5))            # 2m: the padding factor 1
    target = rng.integers(0, m, size=G)
    coef = (rng.standard_normal((n, G)) + 1j * rng.standard_normal((n, G))) / (1.0 + np.arange(n))[:, None] ** 2
    dcoef = (rng.standard_normal((n, G)) + 1j * rng.standard_normal((n, G))) / (1.0 + np.arange(n))[:, None] ** 2
    return rng, monomials, target, coef, dcoef


def _definition(x, g, domain, monomials, target, coef, dcoef, weight):
    """(R, dR/dx, dR/dgamma) one term at a time: c = sum_k T_k(u) coef_k with T_k = cos(k arccos u), F_j = sum of
    c Z_a ... Z_e over the monomials of j, dF/dZ_s = sum of c times the other four factors over each factor s."""
    m = x.size // 2
    a, b = domain
    u = min(max((2.0 * g - a - b) / (b - a), -1.0), 1.0)
    T = np.cos(np.arange(coef.shape[0]) * np.arccos(u))
    c, dc = weight * (T @ coef), weight * (T @ dcoef)
    B = x[:m] + 1j * x[m:]
    Z = np.concatenate([B, B.conj(), [1.0]])
    F = np.zeros(m, complex)
    dF = np.zeros(m, complex)
    dZ = np.zeros((m, 2 * m + 1), complex)
    for mu, idx in enumerate(monomials):
        F[target[mu]] += c[mu] * np.prod(Z[idx])
        dF[target[mu]] += dc[mu] * np.prod(Z[idx])
        for r in range(5):
            dZ[target[mu], idx[r]] += c[mu] * np.prod(Z[np.delete(idx, r)])
    P, Q = dZ[:, :m] + dZ[:, m:2 * m], 1j * (dZ[:, :m] - dZ[:, m:2 * m])     # d/d Re B_i, d/d Im B_i
    J = np.block([[P.real, Q.real], [P.imag, Q.imag]])
    return np.r_[F.real, F.imag], J, np.r_[dF.real, dF.imag], abs(c[0])


@pytest.mark.parametrize("m,G,n", [(1, 4, 1), (2, 28, 16), (3, 93, 32), (4, 150, 64)])
def test_residual_jacobian_and_speed_derivative_against_the_definition(m, G, n):
    rng, monomials, target, coef, dcoef = _structure(m, G, n, m + G)
    domain = (0.21, 0.33)
    flow = PolynomialFlow(m, monomials, target, coef, dcoef, domain)
    weight = np.where(rng.random(G) < 0.5, 1.0, 0.37)
    for g in (0.2100001, 0.25, 0.3299, 0.4):                                # the last clipped onto b
        x = 0.6 * rng.standard_normal(2 * m)
        for w in (None, weight):
            got = flow.evaluate(x, g, w)
            ref = _definition(x, g, domain, monomials, target, coef, dcoef, 1.0 if w is None else w)
            for u, v in zip(got[:3], ref[:3]):
                np.testing.assert_allclose(u, v, rtol=0, atol=1e-13 * max(np.max(np.abs(v)), 1e-300))
            assert abs(got[3] / ref[3] - 1) < 1e-13
            R, J, Rg, size = flow.evaluate(x, g, w, jacobian=False)
            np.testing.assert_array_equal(R, got[0])
            assert J is None and Rg is None and size == got[3]


def test_batch_is_the_single_points():
    rng, monomials, target, coef, dcoef = _structure(3, 60, 16, 7)
    flow = PolynomialFlow(3, monomials, target, coef, dcoef, (0.2, 0.3), scale_index=5)
    X, gam = rng.standard_normal((9, 6)), rng.uniform(0.2, 0.3, 9)
    w = rng.random(60)
    many = flow.evaluate_many(X, gam, w)
    for i in range(gam.size):
        for u, v in zip(many, flow.evaluate(X[i], gam[i], w)):
            np.testing.assert_array_equal(u[i], v)


def test_chebyshev_basis_is_cos_k_arccos():
    """Within rounding of either form (k^2 eps at the ends, 1e-12 for k < 64; measured 1.2e-13)."""
    u = np.linspace(-1.0, 1.0, 41)
    domain = (0.2, 0.3)
    gam = 0.25 + 0.05 * u
    T = chebyshev_basis(gam, domain, 64)
    assert T.shape == (41, 64)
    np.testing.assert_allclose(T, np.cos(np.outer(np.arccos(u), np.arange(64))), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(chebyshev_basis(0.31, domain, 5), np.ones(5))       # clipped onto u = 1
    np.testing.assert_array_equal(chebyshev_basis(float(gam[3]), domain, 64), T[3])


_BITS = """
import hashlib, numpy as np
from beltvib.model.parameters import BeltParameters
from beltvib.theory import multimode as mm
digest = hashlib.sha256()
tab = mm.TabulatedSecondOrderFlow(mm.SecondOrderFlow(BeltParameters(Ee=800.0, Ev=25.0), 1, 2, "full", "derived"),
                                  (0.21, 0.33))
rng = np.random.default_rng(3)
X = 0.004 * rng.standard_normal((16, 6))
gam = rng.uniform(0.21, 0.33, 16)
for x, g in zip(X, gam):
    for v in tab.residual(x, float(g)):
        digest.update(v.tobytes())
for v in tab._poly.evaluate_many(X, gam):
    digest.update(np.asarray(v).tobytes())
digest.update(tab.midspan(X, gam).tobytes())
print(digest.hexdigest())
"""


def test_bits_do_not_depend_on_the_cpu_target(tmp_path):
    """The same bytes (the tabulated order-2 flow, M = 2: R, dR/dx, dR/dgamma, the batch, the midspan amplitude)
    compiled for this CPU and for a generic x86-64 (SSE2): no fast-math, no fused multiply-add, sums in a fixed order,
    no library cosine."""
    digests = digests_by_target(_BITS, tmp_path)
    assert digests["host"] == digests["generic"]


def test_inputs_are_checked():
    _, monomials, target, coef, dcoef = _structure(2, 6, 4, 0)
    dom = (0.2, 0.3)
    with pytest.raises(ValueError, match="m = 0"):
        PolynomialFlow(0, monomials, target, coef, dcoef, dom)
    with pytest.raises(ValueError, match="monomials"):
        PolynomialFlow(2, monomials[:, :3], target, coef, dcoef, dom)
    with pytest.raises(ValueError, match="monomials"):
        PolynomialFlow(2, np.full((6, 5), 5), target, coef, dcoef, dom)
    with pytest.raises(ValueError, match="target"):
        PolynomialFlow(2, monomials, np.full(6, 2), coef, dcoef, dom)
    with pytest.raises(ValueError, match="coef has shape"):
        PolynomialFlow(2, monomials, target, coef[:, :5], dcoef, dom)
    with pytest.raises(ValueError, match="finite"):
        PolynomialFlow(2, monomials, target, coef * np.nan, dcoef, dom)
    with pytest.raises(ValueError, match="domain"):
        PolynomialFlow(2, monomials, target, coef, dcoef, (0.3, 0.2))
    with pytest.raises(ValueError, match="scale_index = 6"):
        PolynomialFlow(2, monomials, target, coef, dcoef, dom, scale_index=6)
    flow = PolynomialFlow(2, monomials, target, coef, dcoef, dom)
    with pytest.raises(ValueError, match="x has shape"):
        flow.evaluate(np.zeros(3), 0.25)
    with pytest.raises(ValueError, match="weight has shape"):
        flow.evaluate(np.zeros(4), 0.25, np.ones(5))
    with pytest.raises(ValueError, match="g = nan"):
        flow.evaluate(np.zeros(4), np.nan)
    with pytest.raises(ValueError, match="X has shape"):
        flow.evaluate_many(np.zeros((2, 4)), np.zeros(3))
    with pytest.raises(ValueError, match="gam = "):
        flow.evaluate_many(np.zeros((2, 4)), np.array([0.25, np.inf]))
    with pytest.raises(ValueError, match="domain"):
        chebyshev_basis(0.25, (0.2, np.inf), 4)
    with pytest.raises(ValueError, match="n = 0"):
        chebyshev_basis(0.25, dom, 0)
