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
"""
from __future__ import annotations

import csv
from dataclasses import dataclass

import numpy as np

from .coefficients import MODELS, VISCOUS_PROJECTIONS, coefficients, forcing
from .excitation import excitation_frequency
from .parameters import BeltParameters, check_choice, check_gamma, check_mode_number

__all__ = ["ResponseCurve", "response", "cubic_coefficients", "solve_cubic", "slow_flow",
           "slow_flow_jacobian", "steady_phase", "SlowFlowCoefficients", "slow_flow_coefficients"]

_CSV_FORMAT = "%.12e"


@dataclass(frozen=True)
class SlowFlowCoefficients:
    """Everything the slow flow (42)-(43) needs at each speed: s, mu, f_k, E_e m_2k, E_v m_2k^v."""

    gamma: np.ndarray
    omega: np.ndarray
    Omega: np.ndarray
    mu: np.ndarray        # detuning, eq. (36) with eps = 1
    s: np.ndarray         # 2 omega_k m_k + g_k
    f: np.ndarray         # f_k, eq. (32)
    ee_m2k: np.ndarray    # E_e m_2k
    ev_m2k: np.ndarray    # E_v m_2k^v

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
    """The coefficients of (42)-(43) for ``params`` at speeds ``gamma`` (closed forms)."""
    if not isinstance(params, BeltParameters):
        raise ValueError(f"params = {params!r} is not allowed; allowed: a BeltParameters instance")
    gamma = check_gamma(gamma)
    k = check_mode_number(k)
    check_choice("model", model, MODELS)
    check_choice("viscous", viscous, VISCOUS_PROJECTIONS)
    co = coefficients(k, gamma, model=model, viscous=viscous)
    big_omega = excitation_frequency(gamma, params.r1)
    f = forcing(k, gamma, params.e1, params.r1, convention=params.forcing_convention)
    return SlowFlowCoefficients(gamma=gamma, omega=co.omega, Omega=big_omega, mu=big_omega - co.omega,
                                s=co.s, f=f, ee_m2k=params.Ee * co.m2k, ev_m2k=params.Ev * co.m2k_viscous)


def cubic_coefficients(sf: SlowFlowCoefficients):
    """(c3, c2, c1, c0) of eq. (44) from eqs. (48)-(51)."""
    c3 = ((3.0 * sf.ee_m2k) ** 2 + (2.0 * sf.omega * sf.ev_m2k) ** 2) / 64.0
    c2 = 3.0 * sf.ee_m2k * sf.s * sf.mu / 8.0
    c1 = 0.25 * sf.s**2 * sf.mu**2
    c0 = -(sf.f.real**2 + sf.f.imag**2)
    return c3, c2, c1, c0


def _depressed_real_roots(p, q):
    """Real roots of t^3 + p t + q = 0, batched; returns (roots (n, 3) with NaN, count (n,))."""
    n = p.shape[0]
    roots = np.full((n, 3), np.nan)
    disc = -(4.0 * p**3 + 27.0 * q**2)          # discriminant of the depressed cubic
    three = disc >= 0.0
    # three real roots: trigonometric form (p <= 0 here)
    if np.any(three):
        pt, qt = p[three], q[three]
        r = np.sqrt(np.maximum(-pt / 3.0, 0.0))
        with np.errstate(divide="ignore", invalid="ignore"):
            arg = np.where(r > 0, -qt / (2.0 * np.where(r > 0, r, 1.0) ** 3), 0.0)
        phi = np.arccos(np.clip(arg, -1.0, 1.0)) / 3.0
        j = np.arange(3)
        roots[three] = 2.0 * r[:, None] * np.cos(phi[:, None] - 2.0 * np.pi * j[None, :] / 3.0)
    one = ~three
    if np.any(one):
        po, qo = p[one], q[one]
        t = np.empty_like(po)
        neg, pos, zero = po < 0, po > 0, po == 0
        # p < 0, one real root: hyperbolic cosine form
        r = np.sqrt(-po[neg] / 3.0)
        t[neg] = -2.0 * np.sign(qo[neg]) * r * np.cosh(np.arccosh(np.abs(qo[neg]) / (2.0 * r**3)) / 3.0)
        # p > 0: hyperbolic sine form
        r = np.sqrt(po[pos] / 3.0)
        t[pos] = -2.0 * r * np.sinh(np.arcsinh(qo[pos] / (2.0 * r**3)) / 3.0)
        t[zero] = np.cbrt(-qo[zero])
        roots[one, 0] = t
    count = np.where(three, 3, 1)
    return roots, count


def solve_cubic(c3, c2, c1, c0, newton_steps: int = 2):
    """Non-negative real roots x of c3 x^3 + c2 x^2 + c1 x + c0 = 0 for arrays of coefficients.

    Closed form (trigonometric / hyperbolic) in scaled variables, the number of real roots from the
    sign of the discriminant, then ``newton_steps`` guarded Newton steps on the original cubic.
    Handles c3 = 0 (linear or quadratic) and c0 = 0 (the trivial root x = 0).
    Returns an (n, 3) array, ascending per row, NaN where there are fewer non-negative roots.
    """
    c3, c2, c1, c0 = (np.atleast_1d(np.asarray(c, dtype=float)) for c in (c3, c2, c1, c0))
    c3, c2, c1, c0 = np.broadcast_arrays(c3, c2, c1, c0)
    shape = c3.shape
    c3, c2, c1, c0 = (c.ravel() for c in (c3, c2, c1, c0))
    n = c3.size
    out = np.full((n, 3), np.nan)

    cubic = c3 != 0
    if np.any(cubic):
        a2, a1, a0 = c2[cubic] / c3[cubic], c1[cubic] / c3[cubic], c0[cubic] / c3[cubic]
        scale = np.maximum.reduce([np.abs(a0) ** (1.0 / 3.0), np.sqrt(np.abs(a1)), np.abs(a2)])
        scale = np.where(scale > 0, scale, 1.0)
        b2, b1, b0 = a2 / scale, a1 / scale**2, a0 / scale**3
        p = b1 - b2**2 / 3.0
        q = 2.0 * b2**3 / 27.0 - b2 * b1 / 3.0 + b0
        t, _ = _depressed_real_roots(p, q)
        y = t - b2[:, None] / 3.0
        for _ in range(newton_steps):
            fy = ((y + b2[:, None]) * y + b1[:, None]) * y + b0[:, None]
            dfy = (3.0 * y + 2.0 * b2[:, None]) * y + b1[:, None]
            with np.errstate(divide="ignore", invalid="ignore"):
                step = np.where(dfy != 0, fy / dfy, 0.0)
            y_new = y - step
            f_new = ((y_new + b2[:, None]) * y_new + b1[:, None]) * y_new + b0[:, None]
            y = np.where(np.abs(f_new) < np.abs(fy), y_new, y)
        # c0 == 0: x = 0 is a root exactly (the Newton step can only blur it)
        trivial = b0 == 0
        if np.any(trivial):
            yt = y[trivial]
            yt[np.argmin(np.where(np.isnan(yt), np.inf, np.abs(yt)), axis=1)[:, None] == np.arange(3)] = 0.0
            y[trivial] = yt
        x = y * scale[:, None]
        x = np.where(x >= 0, x, np.nan)
        out[cubic] = x

    linear = ~cubic
    if np.any(linear):
        # c3 = 0: for this problem c2 = 0 too (both vanish with E_e m_2k); solve c1 x + c0 = 0
        with np.errstate(divide="ignore", invalid="ignore"):
            x_lin = np.where(c1[linear] != 0, -c0[linear] / c1[linear], np.nan)
        quad = c2[linear] != 0
        if np.any(quad):
            a, b, c = c2[linear][quad], c1[linear][quad], c0[linear][quad]
            disc = b * b - 4 * a * c
            with np.errstate(invalid="ignore"):
                sq = np.sqrt(disc)
            r = np.stack([(-b - sq) / (2 * a), (-b + sq) / (2 * a), np.full_like(a, np.nan)], axis=1)
            r = np.where(r >= 0, r, np.nan)
            block = np.full((linear.sum(), 3), np.nan)
            block[quad] = r
            block[~quad, 0] = np.where(x_lin[~quad] >= 0, x_lin[~quad], np.nan)
            out[linear] = block
        else:
            col = np.full((linear.sum(), 3), np.nan)
            col[:, 0] = np.where(x_lin >= 0, x_lin, np.nan)
            out[linear] = col

    out.sort(axis=1)  # NaN sorts last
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
class ResponseCurve:
    """Steady-state response of mode k over a range of speeds (eqs. 44-45, derived phase).

    Attributes
    ----------
    gamma : (n,) transport speeds
    amplitude : (n, 3) alpha_k, ascending per row, NaN where (44) has fewer positive roots
    phase : (n, 3) theta_k (rad) of each root
    stable : (n, 3) bool, slow-flow stability of each root (False where NaN)
    params, k, model, viscous : what produced it
    """

    gamma: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray
    stable: np.ndarray
    params: BeltParameters
    k: int
    model: str
    viscous: str

    @property
    def n_roots(self):
        """Number of steady states at each speed."""
        return np.sum(~np.isnan(self.amplitude), axis=1)

    def to_csv(self, path_or_file):
        """Write gamma, alpha_1..3, theta_1..3, stable_1..3 with a fixed float format ('-' for stdout)."""
        header = ["gamma"] + [f"alpha_{j}" for j in (1, 2, 3)] + [f"theta_{j}" for j in (1, 2, 3)] + \
                 [f"stable_{j}" for j in (1, 2, 3)]

        def fmt(v):
            return "nan" if np.isnan(v) else _CSV_FORMAT % v

        def write(fh):
            p = self.params
            fh.write(f"# beltvib response: k={self.k} model={self.model} viscous={self.viscous} Ee={p.Ee!r} "
                     f"Ev={p.Ev!r} e1={p.e1!r} r1={p.r1!r} forcing_convention={p.forcing_convention}\n")
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(header)
            for i in range(self.gamma.size):
                w.writerow([fmt(self.gamma[i])] + [fmt(v) for v in self.amplitude[i]] +
                           [fmt(v) for v in self.phase[i]] + [str(int(b)) for b in self.stable[i]])

        if hasattr(path_or_file, "write"):
            write(path_or_file)
        else:
            with open(path_or_file, "w", newline="") as fh:
                write(fh)

    @staticmethod
    def read_csv(path):
        """Read a CSV written by :meth:`to_csv` back into arrays (gamma, amplitude, phase, stable)."""
        data = np.genfromtxt(path, delimiter=",", comments="#", names=True)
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
        Quasi-static model only: which projection of the viscous term (see :mod:`beltvib.coefficients`).

    Returns
    -------
    ResponseCurve

    Examples
    --------
    >>> from beltvib import BeltParameters, response
    >>> curve = response(BeltParameters(Ee=400, Ev=25), [0.2, 0.25])
    >>> curve.amplitude.shape
    (2, 3)
    """
    gamma = np.atleast_1d(check_gamma(gamma)).ravel()
    sf = slow_flow_coefficients(params, gamma, k=k, model=model, viscous=viscous)
    c3, c2, c1, c0 = cubic_coefficients(sf)
    x = solve_cubic(c3, c2, c1, c0)
    alpha = np.sqrt(x)
    phase = steady_phase(sf, alpha)
    trace, det = slow_flow_jacobian(sf, alpha)
    stable = (det > 0) & (trace <= 0) & ~np.isnan(alpha)
    phase = np.where(np.isnan(alpha), np.nan, phase)
    return ResponseCurve(gamma=gamma, amplitude=alpha, phase=phase, stable=stable, params=params, k=k,
                         model=model, viscous=viscous)
