"""The monodromy matrix of a T-periodic linear system z' = A(tau) z by classical RK4: one step rule, one
step formula, shared by :mod:`beltvib.solvers.simulate` (shooting) and :mod:`beltvib.solvers.harmonic_balance` (Floquet
stability of a Fourier-series orbit).

Step rule.  ``steps_per_period(period, rate, h_omega, multiple)``: the smallest multiple of ``multiple``,
at least 32, with h * rate <= h_omega, h = period / n, where ``rate`` bounds the largest |eigenvalue| of A over the
period (RK4's stability interval on the imaginary axis is |h lambda| < 2 sqrt 2; h_omega = 0.5 keeps the
error of the top mode small).  The caller supplies the rate: the shooting method the highest linear
frequency of the model (it does not know the orbit in advance), the harmonic balance the largest
|eigenvalue| of A sampled along its known orbit.  The shooting method rounds n up to a multiple of 4
(its stored samples are read at quarter periods); the harmonic balance keeps multiple = 1, because
rounding its step count changed the Floquet verdicts of undamped (E_v = 0, Hamiltonian) orbits at
near-neutral points (multipliers at |mu| ~ 1 are ill-conditioned there), and its numbers are kept.

Step formula.  With A_1, A_2, A_3, A_4 the matrices at the four RK4 stages of one step (A_2 = A_3 when
A is evaluated on a known orbit at tau + h/2, different stage states in a simultaneous integration),

    S = I + h/6 (P_1 + 2 P_2 + 2 P_3 + P_4),  P_1 = A_1, P_2 = A_2 (I + h/2 P_1), P_3 = A_3 (I + h/2 P_2),
    P_4 = A_4 (I + h P_3),

which is exactly the RK4 step z -> S z of the variational equation; the monodromy is the time-ordered
product S_n ... S_1, formed by a binary tree when all step matrices are known at once.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..model.parameters import check_mode_number, check_positive

__all__ = ["check_h_omega", "steps_per_period", "rk4_step_matrices", "rk4_step_matrices_second_order",
           "ordered_product"]


def check_h_omega(h_omega) -> float:
    """The RK4 step control h * rate <= h_omega as a float, 0 < h_omega <= 2 (RK4 accuracy); else ValueError."""
    if np.ndim(h_omega) != 0:
        raise ValueError(f"h_omega = {h_omega!r} is not allowed; allowed: a scalar 0 < h_omega <= 2")
    h = float(check_positive("h_omega", h_omega))
    if h > 2.0:
        raise ValueError(f"h_omega = {h_omega!r} is outside the allowed range 0 < h_omega <= 2 (RK4 accuracy)")
    return h


def steps_per_period(period, rate, h_omega: float = 0.5, multiple: int = 4):
    """RK4 steps per period: the smallest multiple of ``multiple``, >= 32, with (period / n) * rate <= h_omega.

    ``period`` and ``rate`` are scalars (an int is returned) or arrays that broadcast (an int array: the same
    rule entry by entry)."""
    h_omega = check_h_omega(h_omega)
    period = check_positive("period", period)
    rate = check_positive("rate", rate)
    multiple = check_mode_number(multiple, name="multiple")
    n = np.ceil(np.multiply(period, rate) / h_omega)
    steps = np.maximum(32, multiple * np.ceil(n / multiple).astype(int))
    return int(steps) if np.ndim(steps) == 0 else steps


def rk4_step_matrices(a1, a2, a3, a4, h):
    """RK4 step matrices S (..., m, m) of z' = A z from A at the four stages (each (..., m, m))."""
    eye = np.eye(a1.shape[-1])
    p1 = a1
    p2 = a2 @ (eye + 0.5 * h * p1)
    p3 = a3 @ (eye + 0.5 * h * p2)
    p4 = a4 @ (eye + h * p3)
    return eye + (h / 6.0) * (p1 + 2.0 * p2 + 2.0 * p3 + p4)


def rk4_step_matrices_second_order(b1, b2, b3, b4, h):
    """:func:`rk4_step_matrices` for A = [[0, I], [B_1, B_2]] (a second-order system z'' = B_1 z + B_2 z'), from
    the stage blocks b = [B_1, B_2] (s, m, 2m) only (s steps; h a scalar or (s,) step sizes): the same step
    formula, with A Y = [Y_bottom; b Y] (half the products, no full A formed).  The products b Y are numpy's
    (BLAS); the element-wise rest of each stage runs in one compiled pass (:func:`_stage_first`,
    :func:`_stage_next`: the same operations in the same order as numpy's, no fused multiply-add, so the same
    bits)."""
    b1, b2, b3, b4 = (np.ascontiguousarray(v, dtype=float) for v in (b1, b2, b3, b4))
    s, m = b1.shape[0], b1.shape[-2]
    n2 = 2 * m
    h = np.ascontiguousarray(np.broadcast_to(np.asarray(h, dtype=float).reshape(-1), (s,)))
    acc = np.empty((s, n2, n2))                        # P_1 + 2 P_2 + 2 P_3 + P_4, then the step matrix
    y = np.empty((s, n2, n2))                          # Y = I + c h P_k
    pb = np.empty((s, m, n2))                          # the bottom block of P_k = A_k Y: b Y
    _stage_first(b1, h, acc, y)
    for b, c, w in ((b2, 0.5, 2), (b3, 1.0, 2), (b4, 0.0, 1)):
        np.matmul(b, y, out=pb)
        _stage_next(pb, h, c, w, acc, y)
    return acc


@njit(cache=True, fastmath=False, nogil=True)
def _stage_first(b1, h, acc, y):
    """acc = P_1 = A_1 = [[0, I], [B_1]], y = I + (h / 2) P_1 (the products P_1 (0.5 h), then + 1 on the diagonal)."""
    s, m, n2 = b1.shape[0], b1.shape[1], b1.shape[2]
    for k in range(s):
        hh = 0.5 * h[k]
        for i in range(2 * m):
            for j in range(n2):
                if i < m:
                    v = 1.0 if j == m + i else 0.0
                else:
                    v = b1[k, i - m, j]
                acc[k, i, j] = v
                y[k, i, j] = v * hh + 1.0 if i == j else v * hh


@njit(cache=True, fastmath=False, nogil=True)
def _stage_next(pb, h, c, w, acc, y):
    """One later stage: P_k = [Y_bottom; pb] (pb = b Y), acc += P_k (``w`` times, one addition each), and
    y = I + (c h) P_k (c > 0), or, after the last stage (c = 0), acc = I + (h / 6) acc."""
    s, m, n2 = pb.shape[0], pb.shape[1], pb.shape[2]
    for k in range(s):
        ch = c * h[k]
        h6 = h[k] / 6.0
        for i in range(2 * m):                         # the top rows first: they read the old Y's bottom rows
            for j in range(n2):
                p = y[k, m + i, j] if i < m else pb[k, i - m, j]
                a = acc[k, i, j] + p
                if w == 2:
                    a = a + p
                if c > 0.0:
                    acc[k, i, j] = a
                    y[k, i, j] = p * ch + 1.0 if i == j else p * ch
                else:
                    a = a * h6
                    acc[k, i, j] = a + 1.0 if i == j else a


def ordered_product(steps):
    """S_n ... S_2 S_1 of step matrices (n, m, m) in time order, by a binary tree of batched products."""
    while steps.shape[0] > 1:
        if steps.shape[0] % 2:
            last = steps[-1:]
            steps = np.concatenate([steps[1:-1:2] @ steps[0:-1:2], last], axis=0)
        else:
            steps = steps[1::2] @ steps[0::2]
    return steps[0]

