"""The compiled right-hand side of the Galerkin model (eq. 10 in the sine basis) and the fixed-step RK4 period map
built on it: the inner loop of every direct numerical simulation (:mod:`beltvib.solvers.simulate`).

The model's stage function y' = (qdot, F(tau_i) - (G + D) qdot - K q - r(q, qdot)) is described by arrays
(:class:`StageArrays`, built by :meth:`beltvib.solvers.galerkin.GalerkinModel.stage_arrays`) and evaluated by one
function compiled with Numba, :func:`stage`; the Python stage function of the model
(:meth:`~beltvib.solvers.galerkin.GalerkinModel.stage_function`) and the RK4 loop :func:`rk4_period` both call it,
so the fused restoring force is written once (and tested against
:meth:`~beltvib.solvers.galerkin.GalerkinModel.restoring_force`).

Reproducible arithmetic: the kernels are compiled without fast-math (no reassociation, no fused multiply-add), and
every sum runs in a fixed order over explicit loops (no BLAS call), so the results do not depend on the CPU's vector
width (AVX2 or AVX-512; ``NUMBA_CPU_NAME=generic`` gives the same bits).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

__all__ = ["FULL", "QUASI_STATIC", "QUASI_STATIC_PAPER", "StageArrays", "stage", "rk4_period"]

#: Kinds of stage function: the full model (paper's Kelvin law, eqs. 8, 12), the quasi-static stretch with the
#: derived viscous term, and with the paper's (eq. 11 as printed, the term (2 E_v / 3) eps (j pi)^2 qdot_j).
FULL, QUASI_STATIC, QUASI_STATIC_PAPER = 0, 1, 2


class StageArrays(NamedTuple):
    """The arrays of one compiled stage function (all float64, C-contiguous).

    Attributes
    ----------
    kind : int
        :data:`FULL`, :data:`QUASI_STATIC` or :data:`QUASI_STATIC_PAPER`.
    b : (2N, m) array
        z = y @ b: FULL, m = 2 n_q + N, (u, c u_tau, K q + (G + D) qdot) with u = v_xi at the n_q quadrature nodes and
        c = 2 E_v / E_e; the quasi-static kinds, m = 2N, (K q + (G + D) qdot, E_e q / 2 + c E_v qdot).
    w : (n_q, N) array
        FULL: the weights E_e / 2 w_l phi_j'(xi_l) of the stress integral; otherwise (0, N).
    cs, cd : (2 n + 1,) arrays
        FULL: the chord slope s and s + c s' at the half steps (zeros for the slope of w alone); otherwise (0,).
    k2 : (N,) array
        The squared wavenumbers (j pi)^2 (quasi-static kinds).
    cv : float
        (2 / 3) E_v (QUASI_STATIC_PAPER), else 0.
    force : (2 n + 1, N) array
        The external force F at the half steps i = 0 .. 2 n of the period.
    """
    kind: int
    b: np.ndarray
    w: np.ndarray
    cs: np.ndarray
    cd: np.ndarray
    k2: np.ndarray
    cv: float
    force: np.ndarray


@njit(cache=True, fastmath=False, nogil=True)
def _stage(kind, b, w, cs, cd, k2, cv, force, i, y, z, t, out):
    """y' at half step i into ``out`` (2N,); ``z`` (m,) and ``t`` (n_q,) are work arrays."""
    two_n, m = b.shape
    n = two_n // 2
    for j in range(m):
        z[j] = 0.0
    for a in range(two_n):
        ya = y[a]
        for j in range(m):
            z[j] += ya * b[a, j]
    for j in range(n):
        out[j] = y[n + j]
    if kind == 0:
        nq = w.shape[0]
        for l in range(nq):
            u = z[l] + cs[i]
            t[l] = (z[nq + l] + z[l] + cd[i]) * u * u
        for j in range(n):
            s = 0.0
            for l in range(nq):
                s += t[l] * w[l, j]
            out[n + j] = force[i, j] - z[2 * nq + j] - s
    else:
        s = 0.0
        for j in range(n):
            s += (k2[j] * y[j]) * z[n + j]
        eps = 0.0
        if kind == 2:
            for j in range(n):
                eps += (k2[j] * y[j]) * y[j]
            eps *= 0.5
        for j in range(n):
            acc = force[i, j] - z[j] - s * (k2[j] * y[j])
            if kind == 2:
                acc -= (cv * eps) * (k2[j] * y[n + j])
            out[n + j] = acc


def _work(arrays):
    nq = arrays.w.shape[0]
    return np.empty(arrays.b.shape[1]), np.empty(max(nq, 1))


def stage(arrays: StageArrays, i: int, y) -> np.ndarray:
    """The stage function y' = (qdot, q'') at half step ``i`` of a period for the state y = (q, qdot), shape (2N,).

    Parameters
    ----------
    arrays : StageArrays
        The model's arrays (:meth:`beltvib.solvers.galerkin.GalerkinModel.stage_arrays`).
    i : int
        Half step, 0 <= i < len(arrays.force).
    y : array_like, shape (2N,)

    Returns
    -------
    ndarray, shape (2N,)
    """
    if not isinstance(arrays, StageArrays):
        raise ValueError(f"arrays = {type(arrays).__name__} is not allowed; allowed: a StageArrays")
    n_half = arrays.force.shape[0]
    if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= i < n_half:
        raise ValueError(f"i = {i!r} is outside the allowed range 0 <= i < {n_half} (an integer)")
    y = np.ascontiguousarray(y, dtype=float)
    if y.shape != (arrays.b.shape[0],):
        raise ValueError(f"y has shape {y.shape}; allowed: ({arrays.b.shape[0]},)")
    z, t = _work(arrays)
    out = np.empty_like(y)
    _stage(*arrays, int(i), y, z, t, out)
    return out


@njit(cache=True, fastmath=False, nogil=True)
def _rk4(kind, b, w, cs, cd, k2, cv, force, y0, n_steps, h, n_periods, store, monodromy, z, t, samples, stages):
    two_n = y0.shape[0]
    hh = 0.5 * h
    h6 = h / 6.0
    y = y0.copy()
    k1 = np.empty(two_n)
    k2s = np.empty(two_n)
    k3 = np.empty(two_n)
    k4 = np.empty(two_n)
    y2 = np.empty(two_n)
    y3 = np.empty(two_n)
    y4 = np.empty(two_n)
    for period in range(n_periods):
        keep = store and period == n_periods - 1
        for s in range(n_steps):
            if keep:
                for a in range(two_n):
                    samples[s, a] = y[a]
            i = 2 * s
            _stage(kind, b, w, cs, cd, k2, cv, force, i, y, z, t, k1)
            for a in range(two_n):
                y2[a] = y[a] + hh * k1[a]
            _stage(kind, b, w, cs, cd, k2, cv, force, i + 1, y2, z, t, k2s)
            for a in range(two_n):
                y3[a] = y[a] + hh * k2s[a]
            _stage(kind, b, w, cs, cd, k2, cv, force, i + 1, y3, z, t, k3)
            for a in range(two_n):
                y4[a] = y[a] + h * k3[a]
            _stage(kind, b, w, cs, cd, k2, cv, force, i + 2, y4, z, t, k4)
            if monodromy:
                for a in range(two_n):
                    stages[s, 0, a] = y[a]
                    stages[s, 1, a] = y2[a]
                    stages[s, 2, a] = y3[a]
                    stages[s, 3, a] = y4[a]
            for a in range(two_n):
                y[a] = y[a] + h6 * (((k1[a] + 2.0 * k2s[a]) + 2.0 * k3[a]) + k4[a])
    return y


def rk4_period(arrays: StageArrays, y0, n_steps: int, h: float, n_periods: int = 1, store: bool = False,
               monodromy: bool = False):
    """Fixed-step RK4 over ``n_periods`` forcing periods from tau = 0 (the loop of
    :func:`beltvib.solvers.simulate.period_map`, compiled).

    Parameters
    ----------
    arrays : StageArrays
        The stage function (its ``force`` has 2 n_steps + 1 rows: the half steps of one period).
    y0 : array_like, shape (2N,)
    n_steps : int
        Steps per period, >= 1.
    h : float
        The step, > 0.
    n_periods : int
        Periods, >= 1.
    store : bool
        Return the states at the steps of the last period, (n_steps, 2N).
    monodromy : bool
        Return the four stage states of every step of the (single) period, (n_steps, 4, 2N), for the monodromy
        matrix.

    Returns
    -------
    y_end : (2N,) ; samples : (n_steps, 2N) or None ; stages : (n_steps, 4, 2N) or None
    """
    if not isinstance(arrays, StageArrays):
        raise ValueError(f"arrays = {type(arrays).__name__} is not allowed; allowed: a StageArrays")
    for name, v in (("n_steps", n_steps), ("n_periods", n_periods)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"{name} = {v!r} is outside the allowed range {name} >= 1 (an integer)")
    if arrays.force.shape[0] != 2 * n_steps + 1:
        raise ValueError(f"n_steps = {n_steps!r} is not allowed; allowed: (rows of arrays.force - 1) / 2 = "
                         f"{(arrays.force.shape[0] - 1) / 2:g}")
    if not (np.isfinite(h) and h > 0):
        raise ValueError(f"h = {h!r} is outside the allowed range h > 0 (finite)")
    if monodromy and n_periods != 1:
        raise ValueError(f"n_periods = {n_periods!r} is not allowed with monodromy=True; allowed: 1")
    y0 = np.ascontiguousarray(y0, dtype=float)
    two_n = arrays.b.shape[0]
    if y0.shape != (two_n,):
        raise ValueError(f"y0 has shape {y0.shape}; allowed: ({two_n},)")
    z, t = _work(arrays)
    samples = np.empty((n_steps if store else 0, two_n))
    stages = np.empty((n_steps if monodromy else 0, 4, two_n))
    y = _rk4(*arrays, y0, int(n_steps), float(h), int(n_periods), bool(store), bool(monodromy), z, t, samples,
             stages)
    return y, (samples if store else None), (stages if monodromy else None)
