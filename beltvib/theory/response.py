"""Steady-state amplitude and phase (eqs. 42-51) with slow-flow stability, batched over speeds.

With x = alpha_k^2, the fixed points of the slow flow (42)-(43) solve the cubic (44)

    c3 x^3 + c2 x^2 + c1 x + c0 = 0,
    c3 = ((3 E_e m_2k)^2 + (2 omega_k E_v m_2k^v)^2) / 64,  c2 = 3 E_e m_2k s mu / 8,
    c1 = s^2 mu^2 / 4,  c0 = -|f_k|^2,                       s = 2 omega_k m_k + g_k,

and, writing D = 3 E_e m_2k / (4 s), C = omega_k E_v m_2k^v / (2 s), the phase follows from

    exp(i theta_k) = -(s alpha / 2) (mu + D alpha^2 + i C alpha^2) / f_k     (derived; (45) as printed differs).

The Jacobian of (42)-(43) at a fixed point has trace 2 omega_k E_v m_2k^v alpha^2 / s and
determinant G'(x) = (mu + D x)(mu + 3 D x) + 3 C^2 x^2; a branch is stable when det > 0 and
trace <= 0 (trace = 0, a centre, for E_v = 0: neutrally stable, as the paper calls it).

Under the material Kelvin law the coefficient of A^2 conj(A) in (37) gains 2 gamma E_v m_2k^g; the slow flow keeps
the form (42)-(43) with effective real coefficients (:class:`SlowFlowCoefficients`), so all of the above holds.

Main entry points
-----------------
:func:`response` -> :class:`ResponseCurve`
    every steady state (amplitude alpha_k, phase theta_k, stability) at each speed of an array.
:func:`slow_flow_coefficients`, :func:`cubic_coefficients`, :func:`solve_cubic`
    the pieces: the slow flow's coefficients, the cubic (44), its real roots.
"""
from __future__ import annotations

import os
import warnings
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from .coefficients import coefficients, coefficients_unchecked, forcing, forcing_unchecked
from ..model.excitation import excitation_frequency
from ..model.parameters import (MODELS, VISCOUS_CHOICES, BeltParameters, check_choice, check_finite, check_gamma,
                                check_mode_number, check_params)
from ..io.tables import write_csv
from ..numerics.branch import BranchResult
from ..numerics.readout import response_branches, response_folds

__all__ = ["ResponseCurve", "ResponseWarning", "response", "cubic_coefficients", "solve_cubic", "slow_flow",
           "slow_flow_jacobian", "steady_phase", "SlowFlowCoefficients", "slow_flow_coefficients"]

_CSV_FORMAT = "%.12e"
_BLOCK = 1 << 14  # speeds per block in response()
_WORKERS = min(4, os.cpu_count() or 1)
#: A linear undamped amplitude 2 |f_k| / (s |mu|) is reported only where the detuning mu = Omega - omega_k
#: is resolved: |mu| > _RESOLVED * eps * (Omega + omega_k), i.e. its rounding error below ~1e-3 of mu.
_RESOLVED = 2.0**10


class ResponseWarning(RuntimeWarning):
    """Some speeds of a :func:`response` have no finite steady state (their amplitudes are NaN)."""


@dataclass(frozen=True)
class SlowFlowCoefficients:
    """Everything the slow flow (42)-(43) needs at each speed: s, mu, f_k, Re(kappa) / 3, Im(kappa) / (2 omega_k).

    kappa = 3 E_e m_2k + 2 i omega_k E_v m_2k^v is the coefficient of A^2 conj(A) in (37); (42)-(51) depend on it
    only through Re(kappa) and Im(kappa), so they hold for any real pair.  Under the material Kelvin law kappa gains
    2 gamma E_v m_2k^g (:mod:`beltvib.theory.coefficients`) and

        ee_m2k = Re(kappa) / 3 = E_e m_2k + (2/3) gamma E_v Re(m_2k^g),
        ev_m2k = Im(kappa) / (2 omega_k) = E_v m_2k^v + gamma E_v Im(m_2k^g) / omega_k;

    for the paper's law ee_m2k = E_e m_2k and ev_m2k = E_v m_2k^v exactly.
    """

    gamma: np.ndarray
    omega: np.ndarray
    Omega: np.ndarray
    mu: np.ndarray        # detuning, eq. (36) with eps = 1
    s: np.ndarray         # 2 omega_k m_k + g_k
    f: np.ndarray         # f_k, eq. (32)
    ee_m2k: np.ndarray    # E_e m_2k (material law: Re(kappa) / 3)
    ev_m2k: np.ndarray    # E_v m_2k^v (material law: Im(kappa) / (2 omega_k))

    @property
    def kappa(self):
        """The complex coefficient of A^2 conj(A) in (37): 3 ee_m2k + 2 i omega_k ev_m2k."""
        return 3.0 * self.ee_m2k + 2j * self.omega * self.ev_m2k

    @property
    def D(self):
        """D_k of eq. (47) (per unit alpha^2)."""
        return 3.0 * self.ee_m2k / (4.0 * self.s)

    @property
    def C(self):
        """C_k of eq. (46) (per unit alpha^2), with the viscous projection m_2k^v."""
        return self.omega * self.ev_m2k / (2.0 * self.s)


def slow_flow_coefficients(params: BeltParameters, gamma, k: int = 1, model: str = "full",
                           viscous: str = "derived") -> SlowFlowCoefficients:
    """The coefficients of (42)-(43) for ``params`` at speeds ``gamma`` (closed forms).

    Parameters
    ----------
    params : BeltParameters
    gamma : float or array_like
        Transport speeds, 0 <= gamma < 1.
    k : int
        The resonant mode.
    model, viscous : str
        As in :func:`response`.

    Returns
    -------
    SlowFlowCoefficients

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    check_params(params)
    gamma = check_gamma(gamma)
    k = check_mode_number(k)
    check_choice("model", model, MODELS)
    check_choice("viscous", viscous, VISCOUS_CHOICES)
    return _slow_flow_coefficients(params, gamma, k, model, viscous)


def _slow_flow_coefficients(params, gamma, k, model, viscous) -> SlowFlowCoefficients:
    """Unchecked :func:`slow_flow_coefficients` (inputs validated at the public entry points)."""
    co = coefficients_unchecked(k, gamma, model, viscous)
    big_omega = gamma / params.r1                     # eq. (6)
    f = forcing_unchecked(k, gamma, params.e1, params.r1, params.forcing_convention)
    ee_m2k, ev_m2k = params.Ee * co.m2k, params.Ev * co.m2k_viscous
    if params.kelvin == "material":   # kappa += 2 gamma E_v m_2k^g (SlowFlowCoefficients)
        extra = 2.0 * gamma * params.Ev * co.m2k_gamma
        ee_m2k = ee_m2k + np.real(extra) / 3.0
        ev_m2k = ev_m2k + np.imag(extra) / (2.0 * co.omega)
    return SlowFlowCoefficients(gamma=gamma, omega=co.omega, Omega=big_omega, mu=big_omega - co.omega,
                                s=co.s, f=f, ee_m2k=ee_m2k, ev_m2k=ev_m2k)


def cubic_coefficients(sf: SlowFlowCoefficients):
    """(c3, c2, c1, c0) of eq. (44) from eqs. (48)-(51).

    Parameters
    ----------
    sf : SlowFlowCoefficients
        From :func:`slow_flow_coefficients`.

    Returns
    -------
    tuple of numpy.ndarray
        c3, c2, c1, c0, each of the shape of ``sf.gamma``.
    """
    c3 = ((3.0 * sf.ee_m2k) ** 2 + (2.0 * sf.omega * sf.ev_m2k) ** 2) / 64.0
    c2 = 3.0 * sf.ee_m2k * sf.s * sf.mu / 8.0
    c1 = 0.25 * sf.s**2 * sf.mu**2
    c0 = -(sf.f.real**2 + sf.f.imag**2)
    return c3, c2, c1, c0


def _depressed_real_roots(p, q):
    """Real roots of t^3 + p t + q = 0, batched: three 1-D arrays (ascending; NaN where absent)
    and the number of real roots from the sign of the discriminant."""
    three = -(4.0 * p**3 + 27.0 * q**2) >= 0.0   # discriminant of the depressed cubic
    t_lo = np.empty_like(p)
    t_mid = np.full_like(p, np.nan)
    t_hi = np.full_like(p, np.nan)
    i3 = np.flatnonzero(three)
    i1 = np.flatnonzero(~three)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        if i3.size:  # three real roots (then p <= 0): largest by the trigonometric form, the others by deflation
            p3, q3 = p[i3], q[i3]
            r = np.sqrt(np.maximum(-p3 / 3.0, 0.0))
            r3 = np.where(r > 0, r * r * r, 1.0)
            hi = 2.0 * r * np.cos(np.arccos(np.clip(-q3 / (2.0 * r3), -1.0, 1.0)) / 3.0)
            root = np.sqrt(np.maximum(-3.0 * hi * hi - 4.0 * p3, 0.0))
            t_lo[i3] = 0.5 * (-hi - root)
            t_mid[i3] = 0.5 * (-hi + root)
            t_hi[i3] = hi
        if i1.size:  # one real root: Cardano in the cancellation-free form t = u - p / (3 u)
            p1, q1 = p[i1], q[i1]
            u = np.cbrt(-0.5 * q1 - np.copysign(np.sqrt(np.maximum(0.25 * q1 * q1 + p1**3 / 27.0, 0.0)), q1))
            t_lo[i1] = np.where(u != 0, u - p1 / (3.0 * np.where(u != 0, u, 1.0)), 0.0)
    return (t_lo, t_mid, t_hi), np.where(three, 3, 1)


def _monic_roots(b2, b1, b0, newton_steps):
    """Real roots y of y^3 + b2 y^2 + b1 y + b0 = 0 (scaled, well conditioned), Newton-polished; (n, 3)."""
    p = b1 - b2 * b2 / 3.0
    q = (2.0 * b2 * b2 / 27.0 - b1 / 3.0) * b2 + b0
    ts, _ = _depressed_real_roots(p, q)
    shift = b2 / 3.0
    ys = np.stack([t - shift for t in ts], axis=1)
    out = np.empty((b2.size, 3))
    with np.errstate(divide="ignore", invalid="ignore"):
        for j in range(3):                  # three roots, not a loop over points
            y = ys[:, j]
            fy = ((y + b2) * y + b1) * y + b0
            for _ in range(newton_steps):
                y_new = y - fy / ((3.0 * y + 2.0 * b2) * y + b1)
                f_new = ((y_new + b2) * y_new + b1) * y_new + b0
                better = np.abs(f_new) < np.abs(fy)  # guarded: never worse (double roots at folds)
                y = np.where(better, y_new, y)
                fy = np.where(better, f_new, fy)
            out[:, j] = y
    return out


#: a root below this fraction of the cubic's scale is recomputed from the product of the roots
_SMALL_ROOT = 1e-3


def _refine_small_root(x, c3, c2, c1, c0, scale):
    """Recompute in place, without cancellation, the root of smallest magnitude of c3 x^3 + c2 x^2 + c1 x + c0.

    The closed form gives each root to an absolute error of about eps times the cubic's scale, so a root
    1e-30 of the scale (a small forcing: x ~ |f_k|^2 / c1) comes out as rounding noise or 0.  From the
    product of the roots (Vieta), with the original coefficients (c0 / c3 may underflow where c0 does
    not): with three real roots x_s = -c0 / (c3 x_a x_b), the other two being well conditioned; with one
    real root r and a complex pair of product |z|^2, c3 |z|^2 = c1 + r (c2 + c3 r), so the fixed point
    r = -c0 / (c1 + r (c2 + c3 r)), which converges at once when r is the small root.  Only roots below
    ``_SMALL_ROOT`` times the scale are touched, and only where the residual does not grow.
    """
    real = ~np.isnan(x)
    mag = np.where(real, np.abs(x), np.inf)
    j = np.argmin(mag, axis=1)
    rows = np.arange(x.shape[0])
    x_s = x[rows, j]
    small = np.isfinite(mag[rows, j]) & (mag[rows, j] < _SMALL_ROOT * scale) & (c0 != 0)
    if not np.any(small):
        return
    three = real.all(axis=1)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore", under="ignore"):
        others = np.where(np.arange(3)[None, :] == j[:, None], 1.0, np.where(real, x, 1.0)).prod(axis=1)
        r = x_s
        for _ in range(3):
            r = -c0 / (c1 + r * (c2 + c3 * r))
        new = np.where(three, -c0 / (c3 * others), r)
        pair = c1 + new * (c2 + c3 * new)      # one real root: it must be the smallest, r^2 < |z|^2
        residual_new = np.abs(((c3 * new + c2) * new + c1) * new + c0)
        residual_old = np.abs(((c3 * x_s + c2) * x_s + c1) * x_s + c0)
    use = (small & np.isfinite(new) & (np.abs(new) < _SMALL_ROOT * scale)
           & (three | (pair > c3 * new * new)) & (residual_new <= residual_old))
    x[rows[use], j[use]] = new[use]


def solve_cubic(c3, c2, c1, c0, newton_steps: int = 2):
    """Non-negative real roots x of c3 x^3 + c2 x^2 + c1 x + c0 = 0 for arrays of coefficients.

    Closed form (trigonometric for three real roots, Cardano otherwise) in scaled variables, the
    number of real roots from the sign of the discriminant, then ``newton_steps`` guarded Newton
    steps.  Handles c3 = 0 (linear or quadratic) and c0 = 0 (the trivial root x = 0 is exact).  No Python
    loop over the entries.

    Parameters
    ----------
    c3, c2, c1, c0 : array_like
        Real coefficients, broadcast together.
    newton_steps : int
        Guarded Newton steps after the closed form.

    Returns
    -------
    numpy.ndarray, shape ``broadcast(c).shape + (3,)``
        The roots in ascending order, NaN where there are fewer than three non-negative roots.
    """
    if isinstance(newton_steps, (bool, np.bool_)) or not isinstance(newton_steps, (int, np.integer)) \
            or not 0 <= newton_steps <= 100:
        raise ValueError(f"newton_steps = {newton_steps!r} is not allowed; allowed: an integer "
                         "0 <= newton_steps <= 100")
    c3, c2, c1, c0 = (check_finite(name, c) for name, c in (("c3", c3), ("c2", c2), ("c1", c1), ("c0", c0)))
    c3, c2, c1, c0 = np.broadcast_arrays(*(np.atleast_1d(c) for c in (c3, c2, c1, c0)))
    shape = c3.shape
    c3, c2, c1, c0 = (c.ravel() for c in (c3, c2, c1, c0))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        # a cubic whose leading coefficient underflows against the others is solved as the lower-degree equation
        cubic = (c3 != 0) & np.isfinite(c2 / c3) & np.isfinite(c1 / c3) & np.isfinite(c0 / c3)
    all_cubic = bool(np.all(cubic))
    out = np.full((c3.size, 3), np.nan)

    idx = slice(None) if all_cubic else cubic
    if all_cubic or np.any(cubic):
        a2, a1, a0 = c2[idx] / c3[idx], c1[idx] / c3[idx], c0[idx] / c3[idx]
        scale = np.maximum(np.maximum(np.cbrt(np.abs(a0)), np.sqrt(np.abs(a1))), np.abs(a2))
        scale = np.where(scale > 0, scale, 1.0)
        inv = 1.0 / scale
        y = _monic_roots(a2 * inv, a1 * inv**2, a0 * inv**3, newton_steps)
        trivial = c0[idx] == 0
        if np.any(trivial):  # x = 0 is a root exactly: put it in place of the closest computed root
            yt = y[trivial]
            closest = np.argmin(np.where(np.isnan(yt), np.inf, np.abs(yt)), axis=1)
            yt[np.arange(yt.shape[0]), closest] = 0.0
            y[trivial] = yt
        x = y * scale[:, None]
        _refine_small_root(x, c3[idx], c2[idx], c1[idx], c0[idx], scale)
        out[idx] = np.where(x >= 0, x, np.nan)

    if not all_cubic:
        lin = ~cubic
        a, b, c = c2[lin], c1[lin], c0[lin]
        with np.errstate(divide="ignore", invalid="ignore"):
            sq = np.sqrt(b * b - 4.0 * a * c)
            # quadratic a x^2 + b x + c (a != 0) or linear b x + c
            r0 = np.where(a != 0, (-b - sq) / (2.0 * np.where(a != 0, a, 1.0)), -c / b)
            r1 = np.where(a != 0, (-b + sq) / (2.0 * np.where(a != 0, a, 1.0)), np.nan)
        block = np.stack([r0, r1, np.full_like(r0, np.nan)], axis=1)
        block[~np.isfinite(block)] = np.nan
        out[lin] = np.where(block >= 0, block, np.nan)

    out.sort(axis=1)  # ascending, NaN last
    return out.reshape(shape + (3,))


def steady_phase(sf: SlowFlowCoefficients, alpha):
    """theta_k at the fixed points: exp(i theta) = -(mu + D alpha^2 + i C alpha^2) conj(f_k) / |f_k| (derived)."""
    alpha = np.asarray(alpha, dtype=float)
    expand = (slice(None),) + (None,) * (alpha.ndim - sf.mu.ndim)
    mu, D, C, f = (np.asarray(v)[expand] for v in (sf.mu, sf.D, sf.C, sf.f))
    x = alpha**2
    return np.angle(-(mu + D * x + 1j * C * x) * np.conj(f))


def slow_flow(sf: SlowFlowCoefficients, alpha, theta):
    """Right-hand sides (alpha', theta') of the autonomous slow flow (42)-(43)."""
    expand = (slice(None),) + (None,) * (np.ndim(alpha) - sf.mu.ndim)
    mu, s, f, ee, ev, om = (np.asarray(v)[expand] for v in (sf.mu, sf.s, sf.f, sf.ee_m2k, sf.ev_m2k, sf.omega))
    re_f, im_f = f.real, f.imag
    # (43): -(1/2) alpha' s + alpha^3 omega E_v m_2k / 4 = -Re f sin(theta) - Im f cos(theta)
    alpha_dot = (2.0 / s) * (alpha**3 * om * ev / 4.0 + re_f * np.sin(theta) + im_f * np.cos(theta))
    # (42): (1/2) alpha (mu - theta') s + 3 alpha^3 E_e m_2k / 8 = -Re f cos(theta) + Im f sin(theta)
    with np.errstate(divide="ignore", invalid="ignore"):
        theta_dot = mu + (2.0 / (s * alpha)) * (3.0 * alpha**3 * ee / 8.0 + re_f * np.cos(theta) - im_f * np.sin(theta))
    return alpha_dot, theta_dot


def slow_flow_jacobian(sf: SlowFlowCoefficients, alpha):
    """Trace and determinant of the Jacobian of (42)-(43) at fixed points of amplitude ``alpha``."""
    alpha = np.asarray(alpha, dtype=float)
    expand = (slice(None),) + (None,) * (alpha.ndim - sf.mu.ndim)
    mu, D, C = (np.asarray(v)[expand] for v in (sf.mu, sf.D, sf.C))
    x = alpha**2
    trace = 4.0 * C * x
    det = (mu + D * x) * (mu + 3.0 * D * x) + 3.0 * C**2 * x**2
    return trace, det


@dataclass(frozen=True)
class ResponseCurve(BranchResult):
    """Steady-state response of mode k over a range of speeds (eqs. 44-45, derived phase).

    A :class:`~beltvib.numerics.branch.BranchResult` in the modal amplitude: ``amplitudes`` is ``amplitude`` (n, 3)
    (alpha_k, one column per root, NaN where absent) and ``stability`` ``stable``; ``folds`` are the speeds where the
    number of roots changes between 1 and 3 (:func:`beltvib.numerics.readout.response_folds`); ``levels`` is ()
    (a closed form, no refinement).

    Attributes
    ----------
    gamma : (n,) transport speeds
    amplitude : (n, 3) alpha_k, ascending per row, NaN where (44) has fewer positive roots
    phase : (n, 3) theta_k (rad) of each root
    stable : (n, 3) bool, slow-flow stability of each root (False where NaN)
    params, k, model, viscous : what produced it
    converged : (property) a steady state was found at every speed
    """

    gamma: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray
    stable: np.ndarray
    params: BeltParameters
    k: int
    model: str
    viscous: str

    amplitude_quantity = "alpha_k"
    _amplitude_field = "amplitude"
    levels = ()

    def at(self, gamma):
        """The same response (parameters, k, model, viscous) at the speeds ``gamma``, a :class:`ResponseCurve`; None
        for a curve that :func:`response` does not make (the discretized model's). The fold read-out
        (:func:`beltvib.numerics.readout.response_folds`) locates the folds between the grid speeds with it."""
        if self.viscous not in VISCOUS_CHOICES:
            return None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ResponseWarning)
            return response(self.params, gamma, k=self.k, model=self.model, viscous=self.viscous)

    @property
    def folds(self) -> np.ndarray:
        """(m,) the fold speeds in increasing order (:func:`beltvib.numerics.readout.response_folds`)."""
        return np.array([f.gamma for f in response_folds(self)], dtype=float)

    def _readout_points(self):
        """The roots linked into branches (:func:`beltvib.numerics.readout.response_branches`)."""
        return [(b.gamma, b.value, b.stable) for b in response_branches(self)]

    def _fold_speeds(self):
        """(lower, upper): the lowest and the highest fold, NaN with fewer than two."""
        f = np.sort(self.folds)
        return (float(f[0]), float(f[-1])) if f.size >= 2 else (float("nan"), float("nan"))

    @property
    def n_roots(self):
        """Number of steady states at each speed."""
        return np.sum(~np.isnan(self.amplitude), axis=1)

    @property
    def converged(self):
        """True when the cubic (44) gave at least one finite steady state at every speed (the package's one
        name for a result's success flag)."""
        return bool(np.all(self.n_roots > 0) and np.all(np.isfinite(self.amplitude[~np.isnan(self.amplitude)])))

    def to_csv(self, path_or_file):
        """Write gamma, alpha_1..3, theta_1..3, stable_1..3 with a fixed float format
        (:func:`beltvib.io.tables.write_csv`)."""
        p = self.params
        cols = {"gamma": self.gamma}
        cols.update({f"alpha_{j + 1}": self.amplitude[:, j] for j in range(3)})
        cols.update({f"theta_{j + 1}": self.phase[:, j] for j in range(3)})
        cols.update({f"stable_{j + 1}": self.stable[:, j] for j in range(3)})
        write_csv(path_or_file, cols, float_format=_CSV_FORMAT,
                  comments=[f"beltvib response: k={self.k} model={self.model} viscous={self.viscous} Ee={p.Ee!r} "
                            f"Ev={p.Ev!r} e1={p.e1!r} r1={p.r1!r} forcing_convention={p.forcing_convention}"
                            + ("" if p.kelvin == "partial" else f" kelvin={p.kelvin}")])

    @staticmethod
    def read_csv(path):
        """Read a CSV written by :meth:`to_csv` back into arrays (gamma, amplitude, phase, stable)."""
        with open(path) as fh:
            lines = [line for line in fh if not line.startswith("#")]
        data = np.genfromtxt(lines, delimiter=",", names=True)
        amp = np.stack([data[f"alpha_{j}"] for j in (1, 2, 3)], axis=1)
        phase = np.stack([data[f"theta_{j}"] for j in (1, 2, 3)], axis=1)
        stable = np.stack([data[f"stable_{j}"] for j in (1, 2, 3)], axis=1).astype(bool)
        return data["gamma"], amp, phase, stable


def response(params: BeltParameters, gamma, k: int = 1, model: str = "full", viscous: str = "derived") -> ResponseCurve:
    """Steady-state response of mode ``k`` at the speeds ``gamma`` (multiple scales, eps = 1).

    Parameters
    ----------
    params : BeltParameters
    gamma : array_like
        Transport speeds, 0 <= gamma < 1.
    k : int
        The resonant mode (Omega close to omega_k).
    model : {"full", "quasi-static"}
    viscous : {"derived", "paper"}
        Quasi-static model only: which projection of the viscous term (see :mod:`beltvib.theory.coefficients`).

    Returns
    -------
    ResponseCurve

    Raises and warns
    ----------------
    No number is returned quietly wrong.  Where the *inputs* put the cubic (44) outside double
    precision (its coefficients overflow: E_e or E_v so large that (3 E_e m_2k)^2 overflows, r1 so
    small that Omega = gamma / r1 makes the detuning and e1 Omega^2 overflow, e1 huge) the problem
    cannot be posed in floating point: ``ValueError`` naming the parameter and why.  Where only some
    *speeds* have no finite steady state (the undamped linear resonance E_e = E_v = 0 at mu = 0, to
    within the rounding of Omega - omega_k; or |f_k|^2 underflowing at absurdly small e1 Omega^2) the
    amplitudes there are NaN (stable False) and one :class:`ResponseWarning` (a ``RuntimeWarning``)
    lists those speeds; every other speed is returned as usual.

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).

    Examples
    --------
    >>> from beltvib import BeltParameters, response
    >>> curve = response(BeltParameters(Ee=400, Ev=25), [0.2, 0.25])
    >>> curve.amplitude.shape
    (2, 3)
    """
    gamma = np.atleast_1d(check_gamma(gamma)).ravel()
    check_params(params)
    k = check_mode_number(k)
    check_choice("model", model, MODELS)
    check_choice("viscous", viscous, VISCOUS_CHOICES)
    n = gamma.size
    alpha, phase, stable = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3), dtype=bool)
    flagged = np.zeros(n, dtype=np.int8)   # 1: infinite undamped resonance, 2: |f_k|^2 underflows

    def block(start):
        sl = slice(start, min(start + _BLOCK, n))
        alpha[sl], phase[sl], stable[sl], flagged[sl] = _response_block(params, gamma[sl], k, model, viscous)

    starts = range(0, n, _BLOCK)
    if n > 2 * _BLOCK and _WORKERS > 1:
        # numpy releases the GIL in its loops: blocks that fit in cache, spread over the cores.
        # Elementwise work only, so the result does not depend on the blocking (deterministic).
        with ThreadPoolExecutor(max_workers=_WORKERS) as pool:
            list(pool.map(block, starts))
    else:
        for start in starts:
            block(start)
    reasons = {1: "the undamped linear resonance (E_e = E_v = 0 and mu = Omega - omega_k = 0 to within its "
                  "rounding) has an infinite amplitude",
               2: "|f_k|^2 ~ (e1 Omega^2)^2 or alpha^2 underflows below the smallest normal double (e1 Omega^2 "
                  "below ~1e-154), so the amplitude is lost"}
    for code, why in reasons.items():
        bad = gamma[flagged == code]
        if bad.size:
            listed = ", ".join(repr(float(g)) for g in bad[:5]) + (f", ... ({bad.size} speeds)" if bad.size > 5 else "")
            warnings.warn(f"response: no finite steady state at gamma = {listed} (k = {k}): {why}; the amplitudes "
                          "there are NaN", ResponseWarning, stacklevel=2)
    return ResponseCurve(gamma=gamma, amplitude=alpha, phase=phase, stable=stable, params=params, k=k,
                         model=model, viscous=viscous)


def _unrepresentable(params, sf, cubic, k):
    """ValueError naming the input that makes the cubic (44) overflow double precision, or None."""
    c3, c2, c1, c0 = cubic
    ok = (np.isfinite(sf.mu) & np.isfinite(sf.f.real) & np.isfinite(sf.f.imag) & np.isfinite(c3)
          & np.isfinite(c2) & np.isfinite(c1) & np.isfinite(c0))
    if ok.all():
        return None
    i = int(np.flatnonzero(~ok)[0])
    g = float(sf.gamma[i])
    where = f"at gamma = {g!r}, k = {k}"
    if not (np.isfinite(sf.mu[i]) and np.isfinite(c1[i])) or (not np.isfinite(c0[i]) and params.e1 < 1.0):
        name, value, why = "r1", params.r1, (f"Omega = gamma / r1 = {float(sf.Omega[i]):.3g} {where}: the detuning "
                                             "and the forcing e1 Omega^2 overflow")
    elif not (np.isfinite(c0[i]) and np.isfinite(sf.f[i])):
        name, value, why = "e1", params.e1, f"|f_k|^2 ~ (e1 Omega^2)^2 overflows {where}"
    elif abs(3.0 * sf.ee_m2k[i]) >= abs(2.0 * sf.omega[i] * sf.ev_m2k[i]):
        name, value, why = "Ee", params.Ee, f"(3 Ee m_2k)^2 = c3 of eq. (44) overflows {where}"
    else:
        name, value, why = "Ev", params.Ev, f"(2 omega_k Ev m_2k^v)^2 in c3 of eq. (44) overflows {where}"
    return ValueError(f"{name} = {value!r} is not allowed; allowed: a value for which the cubic (44) is "
                      f"representable in double precision (here {why})")


def _response_block(params, gamma, k, model, viscous):
    """Amplitude, phase, stability and the mask of speeds without a finite steady state, at the speeds of
    one block (inputs already validated); raises ValueError if the cubic (44) overflows."""
    with np.errstate(over="ignore", invalid="ignore"):
        sf = _slow_flow_coefficients(params, gamma, k, model, viscous)
        cubic = cubic_coefficients(sf)
    error = _unrepresentable(params, sf, cubic, k)
    if error is not None:
        raise error
    x = solve_cubic(*cubic)
    alpha = np.sqrt(x)
    c3, _, _, c0 = cubic
    forced = (sf.f.real != 0) | (sf.f.imag != 0)
    # infinite amplitude: no cubic term (E_e = E_v = 0) and a detuning lost in the rounding of Omega - omega_k
    unresolved = np.abs(sf.mu) <= _RESOLVED * np.finfo(float).eps * (np.abs(sf.Omega) + np.abs(sf.omega))
    infinite = forced & (c3 == 0) & unresolved
    # |f_k|^2 (or a root alpha^2) below the normal range although f_k != 0: a subnormal keeps too few digits,
    # and an underflow to 0 would report the trivial root x = 0 instead
    tiny = np.finfo(float).tiny
    with np.errstate(invalid="ignore"):
        underflow = forced & ((np.abs(c0) < tiny) | np.any(x < tiny, axis=1))
    alpha[infinite | underflow] = np.nan
    missing = np.isnan(alpha)
    phase = np.where(missing, np.nan, steady_phase(sf, alpha))
    trace, det = slow_flow_jacobian(sf, alpha)
    return alpha, phase, (det > 0) & (trace <= 0) & ~missing, infinite + 2 * underflow
