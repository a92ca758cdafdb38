"""The first-order multi-mode slow flow (37') at one speed, compiled with Numba: its residual, Jacobian and speed
derivative, the inner loop of every first-order multi-mode continuation (:mod:`beltvib.theory.multimode`).

At one speed the flow is F_j(B) = (j / k) s_j sigma B_j + sum_g c_g Z_a Z_b Z_c + f_k delta_j0 over the multisets g
of the equation j (Z = (B, conj B)); :func:`cubic_residual` evaluates it, as R = (Re F, Im F) in x = (Re B, Im B), with
dR/dx and dR/dgamma from the speed derivatives (sigma', f_k', c').  The coefficients themselves (their Chebyshev
tables in gamma) stay in :class:`beltvib.theory.multimode` and are passed in.

Reproducible arithmetic: compiled without fast-math (no reassociation, no fused multiply-add), every sum over the
multisets in their order, so the result does not depend on the CPU's vector width.
"""
from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["CubicFlow", "complex_factors", "real_parts"]


@njit(cache=True, fastmath=False, nogil=True)
def _cubic(x, sigma, fk, c, dsig, dfk, dc, lin, i0, i1, i2, tgt, jacobian, R, J, Rg):
    m = lin.shape[0]
    G = tgt.shape[0]
    Z = np.empty(2 * m, dtype=np.complex128)
    complex_factors(x, Z)
    F = np.zeros(m, dtype=np.complex128)
    dF = np.zeros(m, dtype=np.complex128)
    dZ = np.zeros((m, 2 * m), dtype=np.complex128)
    for g in range(G):
        z0, z1, z2 = Z[i0[g]], Z[i1[g]], Z[i2[g]]
        z01 = z0 * z1
        mono = z01 * z2
        t = tgt[g]
        F[t] += c[g] * mono
        if jacobian:
            dF[t] += dc[g] * mono
            dZ[t, i0[g]] += c[g] * z1 * z2
            dZ[t, i1[g]] += c[g] * z0 * z2
            dZ[t, i2[g]] += c[g] * z01
    for j in range(m):
        F[j] = lin[j] * sigma * Z[j] + F[j]
        if jacobian:
            dF[j] = lin[j] * dsig * Z[j] + dF[j]
            dZ[j, j] += lin[j] * sigma
    F[0] += fk
    if jacobian:
        dF[0] += dfk
    real_parts(F, dF, dZ, jacobian, R, J, Rg)


@njit(cache=True, fastmath=False, nogil=True)
def complex_factors(x, Z):
    """Z[:2m] = (B, conj B) from the real state x = (Re B, Im B) (2m,); further entries of Z are left as they are."""
    m = x.shape[0] // 2
    for j in range(m):
        Z[j] = complex(x[j], x[m + j])
        Z[m + j] = complex(x[j], -x[m + j])


@njit(cache=True, fastmath=False, nogil=True)
def real_parts(F, dF, dZ, jacobian, R, J, Rg):
    """A complex flow F_j(B, conj B) (m,) in the real coordinates x = (Re B, Im B): R = (Re F, Im F) and, with
    ``jacobian``, dR/dgamma from dF (m,) and dR/dx (2m, 2m) from dZ[j, i] = dF_j / dZ_i, Z = (B, conj B, ...)
    (columns past 2m ignored)."""
    m = F.shape[0]
    for j in range(m):
        R[j] = F[j].real
        R[m + j] = F[j].imag
    if jacobian:
        for j in range(m):
            Rg[j] = dF[j].real
            Rg[m + j] = dF[j].imag
            for i in range(m):
                p, q = dZ[j, i], dZ[j, m + i]       # dF_j / dB_i, dF_j / d conj B_i
                s = p + q
                d = p - q
                J[j, i] = s.real                    # d Re F_j / d Re B_i
                J[m + j, i] = s.imag                # d Im F_j / d Re B_i
                J[j, m + i] = -d.imag               # d Re F_j / d Im B_i: Re(1j (p - q))
                J[m + j, m + i] = d.real            # d Im F_j / d Im B_i: Im(1j (p - q))


class CubicFlow:
    """The structure of one slow flow (its modes' detuning weights and multisets), checked once; :meth:`evaluate`
    gives R = (Re F, Im F), and optionally dR/dx and dR/dgamma, at a state and the speed's coefficients.

    Parameters
    ----------
    lin : (m,) array_like
        (j / k) s_j, the detuning's weight per equation (finite).
    monomials : (G, 3) array_like of int
        Indices into Z = (B, conj B) of each multiset's three factors, in 0..2m - 1.
    target : (G,) array_like of int
        The equation (index into the modes, 0..m - 1) of each multiset.
    """

    def __init__(self, lin, monomials, target):
        lin = np.ascontiguousarray(lin, dtype=float)
        if lin.ndim != 1 or lin.size == 0 or not np.all(np.isfinite(lin)):
            raise ValueError(f"lin = {lin!r} is not allowed; allowed: a finite, non-empty vector")
        m = lin.size
        monomials = np.asarray(monomials)
        target = np.ascontiguousarray(target, dtype=np.int64)
        G = target.shape[0] if target.ndim == 1 else -1
        if G < 0 or monomials.shape != (G, 3) or (G and (monomials.min() < 0 or monomials.max() >= 2 * m)):
            raise ValueError(f"monomials has shape {monomials.shape}; allowed: ({G}, 3) indices in 0..{2 * m - 1}")
        if G and (target.min() < 0 or target.max() >= m):
            raise ValueError(f"target = {target!r} is not allowed; allowed: indices in 0..{m - 1}")
        self.m, self.n_monomials = m, G
        self._lin, self._target = lin, target
        self._i = tuple(np.ascontiguousarray(monomials[:, r], dtype=np.int64) for r in range(3))

    def evaluate(self, x, sigma, fk, c, dsig=0.0, dfk=0.0, dc=None, jacobian: bool = True):
        """R at x = (Re B, Im B), shape (2m,), for the coefficients (sigma, f_k, c) at one speed; with ``jacobian``
        also dR/dx (2m, 2m) and dR/dgamma (2m,) from their speed derivatives (sigma', f_k', c').

        ``c`` and ``dc`` are complex arrays of shape (G,) (the flow's own tables: their shapes are checked, not their
        values, so that one call costs microseconds).
        """
        x = np.ascontiguousarray(x, dtype=float)
        m = self.m
        if x.shape != (2 * m,):
            raise ValueError(f"x has shape {x.shape}; allowed: ({2 * m},)")
        c = np.ascontiguousarray(c, dtype=np.complex128)
        dc = c if dc is None else np.ascontiguousarray(dc, dtype=np.complex128)
        if c.shape != (self.n_monomials,) or dc.shape != c.shape:
            raise ValueError(f"c has shape {c.shape} (dc {dc.shape}); allowed: ({self.n_monomials},)")
        R = np.empty(2 * m)
        J = np.empty((2 * m, 2 * m) if jacobian else (0, 0))
        Rg = np.empty(2 * m if jacobian else 0)
        i0, i1, i2 = self._i
        _cubic(x, float(sigma), complex(fk), c, float(dsig), complex(dfk), dc, self._lin, i0, i1, i2, self._target,
               bool(jacobian), R, J, Rg)
        return (R, J, Rg) if jacobian else R
