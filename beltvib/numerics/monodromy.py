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
    rule entry by entry, the same floating-point operations)."""
    h_omega = check_h_omega(h_omega)
    period = check_positive("period", period)
    rate = check_positive("rate", rate)
    multiple = check_mode_number(multiple, name="multiple")
    if np.ndim(period) == 0 and np.ndim(rate) == 0:
        return _steps(float(period), float(rate), h_omega, multiple)
    n = np.ceil(np.multiply(period, rate) / h_omega)
    return np.maximum(32, multiple * np.ceil(n / multiple).astype(int))


def _steps(period, rate, h_omega, multiple):
    n = int(np.ceil(period * rate / h_omega))
    return max(32, multiple * int(np.ceil(n / multiple)))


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
    formula, with A Y = [Y_bottom; b Y] (half the products, no full A formed, in place)."""
    s, m = b1.shape[0], b1.shape[-2]
    n2 = 2 * m
    h = np.broadcast_to(np.asarray(h, dtype=float).reshape(-1, 1, 1), (s, 1, 1))

    def diagonal(y):                                   # writable view of the diagonals of a contiguous stack
        return y.reshape(s, n2 * n2)[:, ::n2 + 1]

    p = np.zeros((s, n2, n2))                          # P_1 = A_1
    p[:, :m, m:] = np.eye(m)
    p[:, m:] = b1
    acc = p.copy()                                     # P_1 + 2 P_2 + 2 P_3 + P_4
    y = np.multiply(p, 0.5 * h)                        # I + h/2 P_1
    diagonal(y)[...] += 1.0
    for b, c, w in ((b2, 0.5, 2), (b3, 1.0, 2), (b4, None, 1)):
        p[:, :m] = y[:, m:]                            # P_k = A_k Y
        np.matmul(b, y, out=p[:, m:])
        for _ in range(w):
            acc += p
        if c is not None:                              # Y = I + c h P_k
            np.multiply(p, c * h, out=y)
            diagonal(y)[...] += 1.0
    acc *= h / 6.0
    diagonal(acc)[...] += 1.0
    return acc


def ordered_product(steps):
    """S_n ... S_2 S_1 of step matrices (n, m, m) in time order, by a binary tree of batched products."""
    while steps.shape[0] > 1:
        if steps.shape[0] % 2:
            last = steps[-1:]
            steps = np.concatenate([steps[1:-1:2] @ steps[0:-1:2], last], axis=0)
        else:
            steps = steps[1::2] @ steps[0::2]
    return steps[0]

