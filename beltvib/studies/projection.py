"""The single-mode theory's amplitude read off a harmonic-balance orbit: its coordinate on the complex mode psi_k.

First-order multiple scales writes the response at the forcing frequency as v_0 = (alpha_k / 2)
e^{i(Omega tau - theta)} psi_k + cc (eqs. 38, 64): alpha_k is a *modal* amplitude, not the belt's displacement.
A harmonic-balance orbit of the Galerkin model (:mod:`beltvib.solvers.harmonic_balance`, sine modes phi_j of
:mod:`beltvib.solvers.galerkin`) has at the harmonic h Omega the complex profile

    w_h(xi) = sum_j a_j phi_j(xi),   a_j = (X_{hc,j} - i X_{hs,j}) / 2   (q_j = a_j e^{i h theta} + cc),

and its coordinate on psi_n in the state-space expansion of the linear operator (eq. 16) is
c_n = (W omega_n <w_h, psi_n> + <w_h, K psi_n>) / (omega_n s_n), W = h Omega
(:func:`beltvib.theory.bvp.profile_coordinate`, one formula with :func:`beltvib.theory.bvp.modal_coordinate`).
2 |c_k| at h = 1 is the like-for-like counterpart of the single-mode alpha_k: the part of the orbit that the
single-mode theory describes, without the other modes (psi_{-k}, psi_{3k}, ...) and the other harmonics it leaves
out.
"""
from __future__ import annotations

import numpy as np

from ..theory.bvp import check_signed_mode, nodal_coordinate
from ..model.excitation import excitation_frequency
from ..solvers.galerkin import sine_basis
from ..model.modes import gauss_legendre
from ..model.parameters import check_finite, check_gamma, check_mode_number, check_positive

__all__ = ["modal_coordinates", "modal_amplitude", "modal_branches", "within"]


def modal_coordinates(coefficients, gamma, r1, n: int = 1, h: int = 1):
    """Complex coordinates c_n of psi_n in the harmonic h Omega of harmonic-balance states.

    Parameters
    ----------
    coefficients : array_like, shape (m, 2H + 1, N) or (2H + 1, N)
        Fourier coefficients [X_0, X_1c, X_1s, ..., X_Hc, X_Hs] of the sine-mode coordinates q(theta), theta =
        Omega tau (the layout of :class:`beltvib.solvers.harmonic_balance.HarmonicBalanceCurve` and ``PeriodicState``).
    gamma : float or array_like, shape (m,)
        Transport speed of each state, 0 < gamma < 1.
    r1 : float
        Pulley radius / span, Omega = gamma / r1 (eq. 6), > 0.
    n : int
        Signed mode index: psi_n of eq. (24) for n >= 1, its conjugate (the backward wave) for n <= -1.
    h : int
        Harmonic, 1 <= h <= H.

    Returns
    -------
    ndarray of complex, shape (m,) (a scalar for one state)
        c_n; the single-mode amplitude alpha_n of eq. (38) corresponds to 2 |c_n| at h = 1.
    """
    X = check_finite("coefficients", coefficients, "finite Fourier coefficients of shape (m, 2H + 1, N)")
    single = X.ndim == 2
    X = X[None] if single else X
    if X.ndim != 3 or X.shape[1] < 3 or X.shape[1] % 2 == 0 or X.shape[2] < 1:
        raise ValueError(f"coefficients has shape {np.shape(coefficients)}; allowed: (m, 2H + 1, N) or (2H + 1, N) "
                         "with H >= 1, N >= 1")
    H, N = (X.shape[1] - 1) // 2, X.shape[2]
    g = np.atleast_1d(check_gamma(gamma, "gamma")).astype(float)
    if g.ndim != 1 or g.size != X.shape[0] or np.any(g <= 0):
        raise ValueError(f"gamma = {gamma!r} is not allowed; allowed: one speed 0 < gamma < 1 per state "
                         f"({X.shape[0]})")
    r1 = float(check_positive("r1", r1))
    n = check_signed_mode(n)
    h = check_mode_number(h, "h", maximum=H)
    a = 0.5 * (X[:, 2 * h - 1, :] - 1j * X[:, 2 * h, :])                  # (m, N): q_j = a_j e^{i h theta} + cc
    # the profile sum_j a_j phi_j times psi_n conj: wavenumbers up to (N + |n| (1 + gamma)) pi
    xq, wq = gauss_legendre(int(np.pi * (N + 2 * abs(n))) + 48)
    w = a @ sine_basis(N, xq).T                                           # (m, n_quadrature)
    c = nodal_coordinate(w, h * excitation_frequency(g, r1), g, n, xq, wq)
    return complex(c[0]) if single else np.asarray(c, dtype=complex)


def modal_amplitude(curve, k: int = 1):
    """alpha_k read off every point of a harmonic-balance curve: 2 |c_k| of the first harmonic.

    The counterpart of the single-mode amplitude alpha_k (eq. 38) of :func:`beltvib.response`: the coordinate of
    psi_k in the orbit's response at the forcing frequency (:func:`modal_coordinates`, h = 1).

    Parameters
    ----------
    curve : HarmonicBalanceCurve
        From :func:`beltvib.solvers.harmonic_balance.continuation` (its ``coefficients``, ``gamma`` and ``params.r1``).
    k : int
        Mode number, >= 1.

    Returns
    -------
    ndarray, shape (n_points,)
    """
    for attr in ("coefficients", "gamma", "params"):
        if not hasattr(curve, attr):
            raise ValueError(f"curve = {type(curve).__name__} is not allowed; allowed: a HarmonicBalanceCurve "
                             f"(it has no attribute {attr!r})")
    k = check_mode_number(k)
    if curve.gamma.size == 0:
        return np.zeros(0)
    return 2.0 * np.abs(modal_coordinates(curve.coefficients, curve.gamma, curve.params.r1, n=k, h=1))


def modal_branches(curve, k: int = 1, stable=None):
    """The branches of a harmonic-balance curve read in alpha_k (:func:`modal_amplitude`) instead of the midspan
    amplitude, for the read-outs of :mod:`beltvib.numerics.readout` (peak, folds, sweeps) on the single-mode theory's
    quantity.

    Parameters
    ----------
    curve : HarmonicBalanceCurve
    k : int
        Mode number, >= 1.
    stable : None, "infer" or array of bool
        As :func:`beltvib.numerics.readout.as_branches` (None: the curve's Floquet verdict).

    Returns
    -------
    beltvib.numerics.readout.Branches
    """
    from dataclasses import replace

    from ..numerics.readout import as_branches

    alpha = modal_amplitude(curve, k)
    return replace(as_branches(curve, stable=stable), amplitude=alpha)


def within(branches, lo: float, hi: float, stable: str = "keep"):
    """The points of ``branches`` (:class:`beltvib.numerics.readout.Branches`, or anything
    :func:`beltvib.numerics.readout.as_branches` takes) with lo <= gamma <= hi, as Branches whose span is (lo, hi):
    a branch that leaves the interval and comes back is split in two, so that a read-out never joins points across
    the gap.  The peak of a curve over a shorter speed range (the end of the paper's range moved) is
    ``readout.peak(within(curve, lo, hi))``.

    Parameters
    ----------
    branches : Branches or a curve
    lo, hi : float
        The speed interval, 0 <= lo < hi < 1.
    stable : {"keep", "infer"}
        Keep the stability of the points, or infer it again from the folds of the cut branches (the saddle-node
        rule of :func:`beltvib.numerics.readout.as_branches`): a curve without Floquet stability whose other folds (a
        super-harmonic loop outside the interval) would mislead the inference on the whole curve.

    Returns
    -------
    beltvib.numerics.readout.Branches
    """
    from dataclasses import replace

    from ..numerics.readout import Branches, as_branches

    if stable not in ("keep", "infer"):
        raise ValueError(f"stable = {stable!r} is not allowed; allowed: 'keep' or 'infer'")
    c = as_branches(branches)
    lo, hi = (float(v) for v in check_gamma([lo, hi], "lo/hi"))
    if not lo < hi:
        raise ValueError(f"lo/hi = {(lo, hi)!r} is not allowed; allowed: lo < hi")
    keep = (c.gamma >= lo) & (c.gamma <= hi)
    new = np.zeros(c.gamma.size, int)
    b_new = -1
    for b in range(c.n_branches):
        idx = c.indices(b)
        prev = False
        for i in idx:
            if keep[i] and not prev:
                b_new += 1
            new[i] = b_new
            prev = keep[i]
    out = Branches(gamma=c.gamma[keep], amplitude=c.amplitude[keep], stable=c.stable[keep], branch=new[keep],
                   is_fold=c.is_fold[keep], span=(lo, hi), stability_inferred=c.stability_inferred)
    if stable == "infer" and out.gamma.size:
        parts = [(out.gamma[out.indices(b)], out.amplitude[out.indices(b)]) for b in range(out.n_branches)]
        out = replace(as_branches(parts), span=(lo, hi))
    return out
