"""A slow flow polynomial in (B, conj B) with coefficients tabulated in gamma, compiled with Numba: its residual,
Jacobian and speed derivative at one state or many, the inner loop of every second-order multi-mode continuation
(:class:`beltvib.theory.multimode.TabulatedSecondOrderFlow`).

At one speed the flow is F_j(B) = sum_mu c_mu(gamma) Z_a Z_b Z_c Z_d Z_e over the monomials mu of the equation j,
Z = (B, conj B, 1) (a factor 1 pads a monomial of degree below 5); each c_mu(gamma) is a Chebyshev series on the
table's speed interval, its derivative another one (:func:`chebyshev_basis` evaluates T_k there).
:meth:`PolynomialFlow.evaluate` gives R = (Re F, Im F) at x = (Re B, Im B), with dR/dx and dR/dgamma.  The tables
themselves (and what the monomials mean) stay in :mod:`beltvib.theory.multimode` and are passed in.

Reproducible arithmetic: compiled without fast-math (no reassociation, no fused multiply-add); T_k by the three-term
recurrence (no library cosine), every sum over the Chebyshev orders and over the monomials in their order, so the
result does not depend on the CPU's vector width or on the BLAS library.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .cubic_flow import complex_factors, real_parts

__all__ = ["PolynomialFlow", "chebyshev_basis"]

_DEGREE = 5     # factors per monomial


@njit(cache=True, fastmath=False, nogil=True)
def _basis(g, a, b, T):
    """T_k(u), k = 0..n-1, into T, at u = (2 g - a - b) / (b - a) clipped to [-1, 1], by T_(k+1) = 2 u T_k - T_(k-1)."""
    u = min(max((2.0 * g - a - b) / (b - a), -1.0), 1.0)
    n = T.shape[0]
    T[0] = 1.0
    if n > 1:
        T[1] = u
    for k in range(2, n):
        T[k] = 2.0 * u * T[k - 1] - T[k - 2]


@njit(cache=True, fastmath=False, nogil=True)
def _point(x, g, a, b, tab, w, idx, eq, scale_index, jacobian, T, row, R, J, Rg):
    """R (and J, Rg) at one state x and speed g; returns |c| of the monomial ``scale_index``."""
    m = x.shape[0] // 2
    m2 = 2 * m
    nm = eq.shape[0]
    _basis(g, a, b, T)
    ncol = 4 * nm if jacobian else 2 * nm           # (Re c, Im c) per monomial, then (Re dc, Im dc)
    for j in range(ncol):
        row[j] = 0.0
    for k in range(T.shape[0]):                     # the Chebyshev series, orders in turn
        t = T[k]
        for j in range(ncol):
            row[j] += t * tab[k, j]
    Z = np.empty(m2 + 1, dtype=np.complex128)
    complex_factors(x, Z)
    Z[m2] = 1.0
    F = np.zeros(m, dtype=np.complex128)
    dF = np.zeros(m, dtype=np.complex128)
    dZ = np.zeros((m, m2 + 1), dtype=np.complex128)
    for mu in range(nm):
        c = complex(row[2 * mu] * w[mu], row[2 * mu + 1] * w[mu])
        z0, z1, z2, z3, z4 = Z[idx[mu, 0]], Z[idx[mu, 1]], Z[idx[mu, 2]], Z[idx[mu, 3]], Z[idx[mu, 4]]
        a1 = c * z0                                 # prefix products c z_0 ... z_(r-1)
        a2 = a1 * z1
        a3 = a2 * z2
        a4 = a3 * z3
        e = eq[mu]
        F[e] += a4 * z4
        if jacobian:
            s2 = z3 * z4                            # suffix products z_(r+1) ... z_4
            s1 = z2 * s2
            s0 = z1 * s1
            dc = complex(row[2 * (nm + mu)] * w[mu], row[2 * (nm + mu) + 1] * w[mu])
            dF[e] += dc * z0 * s0
            dZ[e, idx[mu, 0]] += c * s0             # column m2 (the padding 1) collects what has no derivative
            dZ[e, idx[mu, 1]] += a1 * s1
            dZ[e, idx[mu, 2]] += a2 * s2
            dZ[e, idx[mu, 3]] += a3 * z4
            dZ[e, idx[mu, 4]] += a4
    real_parts(F, dF, dZ, jacobian, R, J, Rg)
    s = scale_index
    return abs(complex(row[2 * s] * w[s], row[2 * s + 1] * w[s]))


@njit(cache=True, fastmath=False, nogil=True)
def _one(x, g, a, b, tab, w, idx, eq, scale_index, jacobian, R, J, Rg):
    T = np.empty(tab.shape[0])
    row = np.empty(tab.shape[1])
    return _point(x, g, a, b, tab, w, idx, eq, scale_index, jacobian, T, row, R, J, Rg)


@njit(cache=True, fastmath=False, nogil=True)
def _many(X, gam, a, b, tab, w, idx, eq, scale_index, R, J, Rg, size):
    T = np.empty(tab.shape[0])
    row = np.empty(tab.shape[1])
    for i in range(gam.shape[0]):
        size[i] = _point(X[i], gam[i], a, b, tab, w, idx, eq, scale_index, True, T, row, R[i], J[i], Rg[i])


@njit(cache=True, fastmath=False, nogil=True)
def _bases(gam, a, b, T):
    for i in range(gam.shape[0]):
        _basis(gam[i], a, b, T[i])


def chebyshev_basis(gamma, domain, n):
    """T_k(u), k = 0..n-1, at u = (2 gamma - a - b) / (b - a) clipped to [-1, 1], domain = (a, b): (n,) for a float
    gamma, (len(gamma), n) for an array; by the three-term recurrence (the basis of :class:`PolynomialFlow`)."""
    a, b = (float(v) for v in domain)
    if not (np.isfinite(a) and np.isfinite(b) and a < b):
        raise ValueError(f"domain = {domain!r} is not allowed; allowed: finite a < b")
    n = int(n)
    if n < 1:
        raise ValueError(f"n = {n!r} is not allowed; allowed: an integer >= 1")
    g = np.asarray(gamma, dtype=float)
    T = np.empty(g.shape + (n,))
    _bases(np.ascontiguousarray(g.reshape(-1)), a, b, T.reshape(-1, n))
    return T


class PolynomialFlow:
    """The structure and the tables of one polynomial slow flow, checked once; :meth:`evaluate` gives R = (Re F,
    Im F), and optionally dR/dx and dR/dgamma, at a state and a speed of the table's interval.

    Parameters
    ----------
    m : int
        Equations (and modes): the state is x = (Re B, Im B) of size 2m.
    monomials : (n_mono, 5) array_like of int
        Indices into Z = (B, conj B, 1) of each monomial's five factors, in 0..2m (2m: the padding 1).
    target : (n_mono,) array_like of int
        The equation (0..m - 1) of each monomial.
    coef, dcoef : (n, n_mono) array_like of complex
        Chebyshev coefficients in gamma of each monomial's coefficient c_mu and of its derivative dc_mu / dgamma.
    domain : (float, float)
        The speed interval (a, b) of the series, a < b.
    scale_index : int
        The monomial whose |c| :meth:`evaluate` also returns (the forcing f_k: the residual's natural size).
    """

    def __init__(self, m, monomials, target, coef, dcoef, domain, scale_index=0):
        m = int(m)
        if m < 1:
            raise ValueError(f"m = {m!r} is not allowed; allowed: an integer >= 1")
        monomials = np.asarray(monomials)
        target = np.ascontiguousarray(target, dtype=np.int64)
        G = target.shape[0] if target.ndim == 1 else -1
        if G < 1 or monomials.shape != (G, _DEGREE) or monomials.min() < 0 or monomials.max() > 2 * m:
            raise ValueError(f"monomials has shape {monomials.shape}; allowed: ({max(G, 1)}, {_DEGREE}) indices in "
                             f"0..{2 * m}")
        if target.min() < 0 or target.max() >= m:
            raise ValueError(f"target = {target!r} is not allowed; allowed: indices in 0..{m - 1}")
        coef = np.asarray(coef, dtype=np.complex128)
        dcoef = np.asarray(dcoef, dtype=np.complex128)
        if coef.ndim != 2 or coef.shape[1] != G or coef.shape[0] < 1 or dcoef.shape != coef.shape:
            raise ValueError(f"coef has shape {coef.shape} (dcoef {dcoef.shape}); allowed: (n >= 1, {G}) both")
        if not (np.all(np.isfinite(coef)) and np.all(np.isfinite(dcoef))):
            raise ValueError("coef, dcoef are not allowed; allowed: finite Chebyshev coefficients")
        a, b = (float(v) for v in domain)
        if not (np.isfinite(a) and np.isfinite(b) and a < b):
            raise ValueError(f"domain = {domain!r} is not allowed; allowed: finite a < b")
        scale_index = int(scale_index)
        if not 0 <= scale_index < G:
            raise ValueError(f"scale_index = {scale_index!r} is not allowed; allowed: 0..{G - 1}")
        self.m, self.n_monomials, self.n_orders, self.domain = m, G, coef.shape[0], (a, b)
        self._idx = np.ascontiguousarray(monomials, dtype=np.int64)
        self._target, self._scale = target, scale_index
        # (Re c, Im c) of every monomial, then (Re dc, Im dc): one real row per Chebyshev order
        self._tab = np.ascontiguousarray(np.concatenate([coef, dcoef], axis=1)).view(np.float64)
        self._ones = np.ones(G)

    def _weight(self, weight):
        if weight is None:
            return self._ones
        w = np.ascontiguousarray(weight, dtype=float)
        if w.shape != (self.n_monomials,):
            raise ValueError(f"weight has shape {w.shape}; allowed: ({self.n_monomials},)")
        return w

    def evaluate(self, x, g, weight=None, jacobian: bool = True):
        """(R, dR/dx, dR/dgamma, |c_scale|) at x = (Re B, Im B), shape (2m,), and the speed g (a float; clipped to
        the domain); without ``jacobian`` (R, None, None, |c_scale|).  ``weight`` (n_mono,): a factor on each
        monomial's coefficient (default 1)."""
        x = np.ascontiguousarray(x, dtype=float)
        m2 = 2 * self.m
        if x.shape != (m2,):
            raise ValueError(f"x has shape {x.shape}; allowed: ({m2},)")
        g = float(g)
        if not math.isfinite(g):
            raise ValueError(f"g = {g!r} is not allowed; allowed: a finite speed (clipped to the domain)")
        R = np.empty(m2)
        J = np.empty((m2, m2) if jacobian else (0, 0))
        Rg = np.empty(m2 if jacobian else 0)
        a, b = self.domain
        size = _one(x, g, a, b, self._tab, self._weight(weight), self._idx, self._target, self._scale,
                    bool(jacobian), R, J, Rg)
        return (R, J, Rg, size) if jacobian else (R, None, None, size)

    def evaluate_many(self, X, gam, weight=None):
        """(R (n, 2m), dR/dx (n, 2m, 2m), dR/dgamma (n, 2m), |c_scale| (n,)) at the states X (n, 2m) and speeds gam
        (n,), each point as :meth:`evaluate` computes it."""
        X = np.ascontiguousarray(X, dtype=float)
        gam = np.ascontiguousarray(gam, dtype=float)
        m2 = 2 * self.m
        if X.ndim != 2 or X.shape[1] != m2 or gam.shape != (X.shape[0],):
            raise ValueError(f"X has shape {X.shape}, gam {gam.shape}; allowed: (n, {m2}) and (n,)")
        if not np.all(np.isfinite(gam)):
            raise ValueError(f"gam = {gam!r} is not allowed; allowed: finite speeds (clipped to the domain)")
        n = gam.size
        R, J, Rg, size = np.empty((n, m2)), np.empty((n, m2, m2)), np.empty((n, m2)), np.empty(n)
        a, b = self.domain
        _many(X, gam, a, b, self._tab, self._weight(weight), self._idx, self._target, self._scale, R, J, Rg, size)
        return R, J, Rg, size
