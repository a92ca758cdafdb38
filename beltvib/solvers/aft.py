"""The compiled alternating frequency-time (AFT) assembly of the harmonic balance: the Galerkin model's restoring force
and its Jacobians at the AFT samples of an orbit, their Fourier projections and the linear part, i.e. the residual
R = L x + P r(E x, Omega dE x) - F with dR/dx and dR/dgamma, in one call compiled with Numba (:func:`balance`; the
projection of the sample Jacobians from their Fourier sums, :class:`BalancePlan`).

The restoring force is the full model's with the paper's Kelvin law and the stress from the slope of w (eqs. 8, 11,
12): at the trapezoidal nodes xi_l, u = v_xi and u_tau, sigma = E_e u^2 / 2 + E_v u u_tau, and

    r_j = sum_l (sigma u)_l W_lj,   dr_j/dq_n = sum_l (3/2 E_e u^2 + 2 E_v u u_tau)_l O_l,jn,
    dr_j/dq'_n = sum_l (E_v u^2)_l O_l,jn,

with W_lj = w_l phi_j'(xi_l) and O_l,jn = W_lj phi_n'(xi_l): the same terms, grouped the same way, as
:meth:`beltvib.solvers.galerkin.GalerkinModel.restoring_force` and
:meth:`~beltvib.solvers.galerkin.GalerkinModel.restoring_jacobians` (the definition, against which
:func:`restoring` is tested).  :class:`ForceArrays` holds the model's arrays
(:meth:`beltvib.solvers.galerkin.GalerkinModel.force_arrays`); the other models and laws (quasi-static, material
law, total slope) keep the model's numpy force.

Reproducible arithmetic, as in :mod:`beltvib.solvers.stages`: no fast-math (no reassociation, no fused multiply-add)
and every sum in a fixed order over explicit loops (no BLAS call), so the bits do not depend on the CPU's vector width
(``NUMBA_CPU_NAME=generic`` gives the same bytes).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

__all__ = ["ForceArrays", "BalancePlan", "restoring", "balance", "speed_quadratic"]


class ForceArrays(NamedTuple):
    """The arrays of the compiled restoring force (float64, C-contiguous).

    Attributes
    ----------
    dt : (N, n_q) array
        phi_j'(xi_l) at the trapezoidal nodes (u = q @ dt).
    w : (n_q, N) array
        W_lj = w_l phi_j'(xi_l), the weighted slopes of the stress integral.
    outer : (n_q, N * N) array
        O_l,jn = W_lj phi_n'(xi_l), flattened in (j, n).
    ee, ev : float
        E_e and E_v.
    """
    dt: np.ndarray
    w: np.ndarray
    outer: np.ndarray
    ee: float
    ev: float


@njit(cache=True, fastmath=False, nogil=True)
def _nodes(dt, ee, ev, q, qd, su, a, b):
    """One sample (q, qd) (N,): sigma v_xi, d(sigma v_xi)/du and d(sigma v_xi)/du_tau at the nodes into su, a, b
    (n_q,), the Kelvin stress sigma = E_e u^2 / 2 + E_v u u_tau of u = v_xi (eqs. 8, 12)."""
    n, nq = dt.shape
    for l in range(nq):
        su[l] = 0.0
        a[l] = 0.0
    for j in range(n):                           # u = v_xi and u_tau = v_xi,tau at the nodes (into su and a)
        qj, qdj = q[j], qd[j]
        for l in range(nq):
            su[l] += qj * dt[j, l]
            a[l] += qdj * dt[j, l]
    for l in range(nq):
        u, ud = su[l], a[l]
        u2 = u * u
        evuud = ev * u * ud
        su[l] = (0.5 * ee * u2 + evuud) * u      # sigma v_xi
        a[l] = 1.5 * ee * u2 + 2.0 * evuud       # d(sigma u)/du
        b[l] = ev * u2                           # d(sigma u)/du_tau


@njit(cache=True, fastmath=False, nogil=True)
def _weigh(v, w, out):
    """out_j = sum_l v_l W_lj (the stress integral, l ascending)."""
    nq, n = w.shape
    for j in range(n):
        out[j] = 0.0
    for l in range(nq):
        s = v[l]
        for j in range(n):
            out[j] += s * w[l, j]


@njit(cache=True, fastmath=False, nogil=True)
def _restoring(dt, w, outer, ee, ev, q, qd, jac, r, jq, jqd, su, a, b):
    """r (S, N) and, with ``jac``, dr/dq and dr/dq' (S, N * N) at the samples (q, qd) (S, N); ``su``, ``a``, ``b``
    (n_q,) are work arrays."""
    nn = outer.shape[1]
    for m in range(q.shape[0]):
        _nodes(dt, ee, ev, q[m], qd[m], su, a, b)
        _weigh(su, w, r[m])
        if jac:
            for k in range(nn):
                jq[m, k] = 0.0
                jqd[m, k] = 0.0
            for l in range(dt.shape[1]):
                al, bl = a[l], b[l]
                for k in range(nn):
                    jq[m, k] += al * outer[l, k]
                    jqd[m, k] += bl * outer[l, k]


def _work(arrays, n_samples, jac):
    n, nq = arrays.dt.shape
    k = n_samples if jac else 0
    return (np.empty((n_samples, n)), np.empty((k, n * n)), np.empty((k, n * n)), np.empty(nq), np.empty(nq),
            np.empty(nq))


def restoring(arrays: ForceArrays, q, qdot, jacobian: bool = False):
    """The compiled restoring force at samples: r (S, N), or (r, dr/dq, dr/dq') with the Jacobians (S, N, N).

    Parameters
    ----------
    arrays : ForceArrays
        The model's arrays (:meth:`beltvib.solvers.galerkin.GalerkinModel.force_arrays`).
    q, qdot : array_like, shape (S, N)
        Modal coordinates and velocities of S samples.
    jacobian : bool
        Also return the Jacobians.

    Returns
    -------
    ndarray (S, N), or a tuple of it and two (S, N, N) arrays
    """
    if not isinstance(arrays, ForceArrays):
        raise ValueError(f"arrays = {type(arrays).__name__} is not allowed; allowed: a ForceArrays")
    n = arrays.dt.shape[0]
    q = np.ascontiguousarray(q, dtype=float)
    qdot = np.ascontiguousarray(qdot, dtype=float)
    for name, v in (("q", q), ("qdot", qdot)):
        if v.ndim != 2 or v.shape[1] != n or v.shape != q.shape:
            raise ValueError(f"{name} has shape {v.shape}; allowed: (n_samples, {n}), q and qdot alike")
    r, jq, jqd, su, a, b = _work(arrays, q.shape[0], jacobian)
    _restoring(*arrays, q, qdot, bool(jacobian), r, jq, jqd, su, a, b)
    if not jacobian:
        return r
    return r, jq.reshape(-1, n, n), jqd.reshape(-1, n, n)


@njit(cache=True, fastmath=False, nogil=True)
def _balance(dt, w, outer, ee, ev, upper, pk, E, dE, P, F, ei, ec, di, dc, x, L, dL, fv, dfv, om, dom, jac, R, J, Rg,
             q, qd, dq, r, su, a, b, ah, bh, ja, jb, fa, fb):
    """The residual R (nc N,), dR/dx (nc N, nc N) and dR/dgamma (nc N,) into R, J, Rg (:func:`balance`)."""
    ns, nc = E.shape
    n, nq = dt.shape
    nf = F.shape[0]
    nb, bs = L.shape[0], L.shape[1]
    for m in range(ns):                          # the orbit at the samples: q = E X, q' = Omega dE X
        for k in range(n):
            s, sd = 0.0, 0.0
            for c in range(nc):
                s += E[m, c] * x[c * n + k]
                sd += dE[m, c] * x[c * n + k]
            q[m, k] = s
            dq[m, k] = sd
            qd[m, k] = om * sd
    for m in range(ns):                          # r, and the stress derivatives at the nodes for the Jacobians
        _nodes(dt, ee, ev, q[m], qd[m], su, a[m], b[m])
        _weigh(su, w, r[m])
    _linear(L, x, R)                             # R = L x + P r - F
    _add_projection(P, r, fv, R)
    if not jac:
        return
    for i in range(nf):                          # their Fourier sums over the samples, sum_m f_i(theta_m) (.)_m
        for l in range(nq):
            ah[i, l] = 0.0
            bh[i, l] = 0.0
        for m in range(ns):
            fm = F[i, m]
            for l in range(nq):
                ah[i, l] += fm * a[m, l]
                bh[i, l] += fm * b[m, l]
    nu = upper.shape[1]                          # the Jacobians are symmetric in (j, k): upper triangles, packed
    for i in range(nf):                          # sum_m f_i(theta_m) dr/dq_m and dr/dq'_m
        for p in range(nu):
            ja[i, p] = 0.0
            jb[i, p] = 0.0
        for l in range(nq):
            al, bl = ah[i, l], bh[i, l]
            for p in range(nu):
                ja[i, p] += al * upper[l, p]
                jb[i, p] += bl * upper[l, p]
    for i in range(nf):                          # the full (j, k) of each, rows contiguous for the blocks
        for j in range(n):
            for k in range(n):
                p = pk[j, k]
                fa[i, j * n + k] = ja[i, p]
                fb[i, j * n + k] = jb[i, p]
    for c in range(nc):                          # block (c, d): P_cm E_md and P_cm dE_md as sums of f(theta_m)
        for d in range(nc):
            e0, e1, d0, d1 = ei[c, d, 0], ei[c, d, 1], di[c, d, 0], di[c, d, 1]
            a0, a1, b0, b1 = ec[c, d, 0], ec[c, d, 1], dc[c, d, 0], dc[c, d, 1]
            for j in range(n):
                for k in range(n):
                    jk = j * n + k
                    J[c * n + j, d * n + k] = ((a0 * fa[e0, jk] + a1 * fa[e1, jk])
                                               + om * (b0 * fb[d0, jk] + b1 * fb[d1, jk]))
    for i in range(nb):                          # + L, block-diagonal
        for j in range(bs):
            for k in range(bs):
                J[i * bs + j, i * bs + k] += L[i, j, k]
    for m in range(ns):                          # dr/dgamma at fixed x: dr/dq' dq'/dgamma, dq'/dgamma = dOmega dE X
        for l in range(nq):
            su[l] = 0.0
        for j in range(n):
            dj = dom * dq[m, j]
            for l in range(nq):
                su[l] += dj * dt[j, l]
        for l in range(nq):
            su[l] = b[m, l] * su[l]
        _weigh(su, w, r[m])
    _linear(dL, x, Rg)                           # Rg = dL x + P dr/dgamma - dF
    _add_projection(P, r, dfv, Rg)


@njit(cache=True, fastmath=False, nogil=True)
def _linear(L, x, out):
    """out = L x for the block-diagonal L (nb, bs, bs) (one block: a dense L)."""
    nb, bs = L.shape[0], L.shape[1]
    for i in range(nb):
        for j in range(bs):
            s = 0.0
            for k in range(bs):
                s += L[i, j, k] * x[i * bs + k]
            out[i * bs + j] = s


@njit(cache=True, fastmath=False, nogil=True)
def _add_projection(P, r, f, out):
    """out = (out + P r) - f, P (nc, ns), r (ns, N), flattened in (c, N)."""
    nc, ns = P.shape
    n = r.shape[1]
    for c in range(nc):
        for k in range(n):
            s = 0.0
            for m in range(ns):
                s += P[c, m] * r[m, k]
            out[c * n + k] = (out[c * n + k] + s) - f[c * n + k]


def _terms(hc, pc, hd, pd):
    """e_c e_d as a sum of f = cos(k theta), sin(k theta), k >= 0: {(k, kind): coefficient} (kind 1 cos, 2 sin;
    a constant is cos(0 theta))."""
    out = {}

    def add(k, kind, coef):
        if kind == 2 and k == 0:
            return
        if kind == 2 and k < 0:
            k, coef = -k, -coef
        key = (abs(k), kind)
        out[key] = out.get(key, 0.0) + coef
    if pc != 2 and pd != 2:                      # cos a cos b = (cos(a - b) + cos(a + b)) / 2
        add(hc - hd, 1, 0.5), add(hc + hd, 1, 0.5)
    elif pc != 2:                                # cos a sin b = (sin(a + b) - sin(a - b)) / 2
        add(hc + hd, 2, 0.5), add(hc - hd, 2, -0.5)
    elif pd != 2:                                # sin a cos b = (sin(a + b) + sin(a - b)) / 2
        add(hc + hd, 2, 0.5), add(hc - hd, 2, 0.5)
    else:                                        # sin a sin b = (cos(a - b) - cos(a + b)) / 2
        add(hc - hd, 1, 0.5), add(hc + hd, 1, -0.5)
    return {k: v for k, v in out.items() if v != 0.0}


class BalancePlan:
    """The AFT matrices of one harmonic-balance level and the work arrays of :func:`balance` (built once per
    :class:`~beltvib.solvers.harmonic_balance.HarmonicBalanceSystem`).

    The projection of the sample Jacobians, sum_m P_cm (dr/dq_m E_md + Omega dr/dq'_m dE_md), is formed from the
    products of the basis functions written as sums of cos(k theta), sin(k theta) (at most two terms each): the
    sums sum_m f(theta_m) dr/dq_m are formed once per f (k = 0 .. 2H) instead of once per block (c, d), and as
    upper triangles (dr/dq and dr/dq' are symmetric in (j, n): O_l,jn = w_l phi_j'(xi_l) phi_n'(xi_l)).

    Parameters
    ----------
    arrays : ForceArrays
        The model's restoring force.
    theta : (ns,) array
        The AFT phases.
    harmonics, parts : (nc,) int arrays
        The harmonic h of each coefficient and its kind (0 constant, 1 cos(h theta), 2 sin(h theta)).
    E, dE : (ns, nc) arrays
        The basis functions at the phases and their theta-derivative.
    weight : (nc,) array
        The weights p_c of the Fourier projection P_cm = p_c E_mc.
    """

    def __init__(self, arrays, theta, harmonics, parts, E, dE, weight):
        if not isinstance(arrays, ForceArrays):
            raise ValueError(f"arrays = {type(arrays).__name__} is not allowed; allowed: a ForceArrays")
        ns, nc = np.shape(E)
        n, nq = arrays.dt.shape
        for name, v, shape in (("theta", theta, (ns,)), ("harmonics", harmonics, (nc,)), ("parts", parts, (nc,)),
                               ("dE", dE, (ns, nc)), ("weight", weight, (nc,))):
            if np.shape(v) != shape:
                raise ValueError(f"{name} has shape {np.shape(v)}; allowed: {shape} (E has shape {(ns, nc)})")
        blocks, deriv = {}, {}
        for c in range(nc):
            for d in range(nc):
                hc, hd = int(harmonics[c]), int(harmonics[d])
                blocks[c, d] = {k: weight[c] * v for k, v in _terms(hc, parts[c], hd, parts[d]).items()}
                if parts[d] == 0:                # d/dtheta: cos(h theta)' = -h sin(h theta), sin' = h cos
                    deriv[c, d] = {}
                else:
                    pd, fd = (2, -float(hd)) if parts[d] == 1 else (1, float(hd))
                    deriv[c, d] = {k: weight[c] * fd * v for k, v in _terms(hc, parts[c], hd, pd).items()}
        keys = sorted({k for t in (blocks, deriv) for v in t.values() for k in v})
        index = {k: i for i, k in enumerate(keys)}
        F = np.array([np.cos(k * theta) if kind == 1 else np.sin(k * theta) for k, kind in keys])
        width = 2                                # at most two terms per product (zero-padded)
        tabs = []
        for t in (blocks, deriv):
            f = np.zeros((nc, nc, width), dtype=np.int64)
            co = np.zeros((nc, nc, width))
            for (c, d), v in t.items():
                for i, (k, cv) in enumerate(sorted(v.items())):
                    f[c, d, i], co[c, d, i] = index[k], cv
            tabs += [f, co]
        self.arrays = arrays
        j, k = np.triu_indices(n)                # O_l,jk for j <= k, row by row, and the index of (j, k) there
        upper = arrays.outer[:, j * n + k]
        packed = np.zeros((n, n), dtype=np.int64)
        packed[j, k] = packed[k, j] = np.arange(j.size)
        P = weight[:, None] * E.T
        self.mats = tuple(np.ascontiguousarray(v) for v in (upper, packed, E, dE, P, F, *tabs))
        nf = len(keys)
        self.work = (np.empty((ns, n)), np.empty((ns, n)), np.empty((ns, n)), np.empty((ns, n)), np.empty(nq),
                     np.empty((ns, nq)), np.empty((ns, nq)), np.empty((nf, nq)), np.empty((nf, nq)),
                     np.empty((nf, j.size)), np.empty((nf, j.size)), np.empty((nf, n * n)), np.empty((nf, n * n)))
        self.shape = (nc, n)


def balance(plan: BalancePlan, x, L, dL, f, df, om: float, dom: float, jacobian: bool = True):
    """The harmonic-balance residual R = L x + P r(E x, Omega dE x) - F of the orbit x, and with ``jacobian`` dR/dx
    and dR/dgamma (unchecked: the inner loop of the continuation).

    Parameters
    ----------
    plan : BalancePlan
        The AFT matrices of the level.
    x : (nc N,) array
        The coefficients.
    L, dL : (nb, bs, bs) arrays
        L(gamma) and dL/dgamma, block-diagonal with nb blocks of size bs, nb bs = nc N (one block: dense).
    f, df : (nc N,) arrays
        The forcing F and dF/dgamma.
    om, dom : float
        The forcing frequency Omega and dOmega/dgamma.
    jacobian : bool
        Also dR/dx and dR/dgamma.

    Returns
    -------
    (R, dR/dx, dR/dgamma), the last two None without ``jacobian``
    """
    size = plan.shape[0] * plan.shape[1]
    R = np.empty(size)
    J = np.empty((size, size) if jacobian else (0, 0))
    Rg = np.empty(size if jacobian else 0)
    _balance(*plan.arrays, *plan.mats, x, L, dL, f, df, float(om), float(dom), bool(jacobian), R, J, Rg, *plan.work)
    return (R, J, Rg) if jacobian else (R, None, None)


def speed_quadratic(q0, q1, q2, gamma: float, span=(0, 0)):
    """Q(gamma) = q0 + gamma q1 + gamma^2 q2 and Q'(gamma) = q1 + 2 gamma q2, entry by entry, of 1-d float arrays
    (unchecked: the harmonic balance's speed dependence at every Newton step), in one compiled pass with the
    operations of the numpy expressions ``(q0 + gamma * q1) + (gamma * gamma) * q2`` and ``q1 + (2 gamma) * q2`` in
    their order (no fused multiply-add): the same bits; and max |Q| over the entries ``span[0]:span[1]`` (the
    forcing's, for the residual measure).

    Returns
    -------
    (Q, Q', max |Q[span[0]:span[1]]|) : two new arrays of the shape of q0 and a float (0.0 for an empty span)
    """
    v, dv = np.empty(q0.size), np.empty(q0.size)
    vmax = _quadratic(q0, q1, q2, float(gamma), int(span[0]), int(span[1]), v, dv)
    return v, dv, vmax


@njit(cache=True, fastmath=False, nogil=True)
def _quadratic(q0, q1, q2, g, a, b, v, dv):
    gg, g2 = g * g, 2.0 * g
    vmax = 0.0
    for i in range(q0.size):
        v[i] = (q0[i] + g * q1[i]) + gg * q2[i]
        dv[i] = q1[i] + g2 * q2[i]
        if a <= i < b and abs(v[i]) > vmax:
            vmax = abs(v[i])
    return vmax
