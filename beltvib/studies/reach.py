"""The reach of the consistent multiple-scales theory: how small the forcing must be for it to meet the goal.

Ordering.  With the forcing f scaled by s (the eccentricity e_1 times s), multiple scales orders the response as
amplitude ~ f^(1/3) and detuning ~ f^(2/3): the slow flow (37') F = (j/k) sigma s_j B_j + C(B) + f_k is homogeneous
under B -> s^(1/3) B, sigma -> s^(2/3) sigma, f -> s f (the viscous cubic scales as the elastic one).  At a fixed
*scaled* fractional detuning delta = (Omega - omega_k) / (omega_k s^(2/3)) the theory's state is then one point of
a fixed scaled problem, and what the first order leaves out is O(eps) relative, eps ~ |B|^2 ~ s^(2/3): its error
falls like s^(2/3), that of the second order like s^(4/3) (:func:`fit_slope` measures the exponents).

Point solves.  Where the response is single-valued (below the resonance, or above the upper fold) each point is one
Newton solve per theory (:func:`beltvib.theory.multimode.steady_states`) and one harmonic-balance Newton solve
(:func:`beltvib.solvers.harmonic_balance.periodic_state`) started from the theory's state
(:func:`beltvib.theory.multimode.sine_coefficients`), refined in (N, H) by the converged-reference rule of
:func:`beltvib.numerics.readout.converged_reference` (:func:`point_comparison`).

Two error sources.  The midspan amplitude w of harmonic balance holds the resonant content (the projections B_j
of harmonic j / k on psi_j, what (37') solves for) and the non-resonant rest, O(f) in w, which the first order leaves
out; its share of w is O(eps) and does not vanish at a fixed forcing.  :func:`point_comparison` reads both: the
theory's modal amplitude alpha_k = 2 |B_k| against harmonic balance's (:func:`beltvib.theory.multimode.modal_content`),
the non-resonant share, and the paper's first order with its correction v_1 added
(:func:`beltvib.theory.correction.first_order_correction`, single mode).

Reach.  :func:`largest_meeting` is the largest computed forcing scale from which down every computed scale meets the
goal; :func:`crossing_scale` the power-law estimate of the scale at which an error reaches a limit.
"""
from __future__ import annotations

import numbers
import warnings
from dataclasses import dataclass

import numpy as np

from ..model.modes import omega
from ..model.parameters import BeltParameters, check_mode_number, check_params
from ..numerics import readout

__all__ = ["ORDER_SLOPES", "scaled_speed", "fit_slope", "SlopeFit", "PointComparison",
           "point_comparison", "largest_meeting", "crossing_scale"]

#: the exponents of the error against the forcing scale that multiple scales predicts, per order
ORDER_SLOPES = {1: 2.0 / 3.0, 2: 4.0 / 3.0}


def _real(name, value, allowed):
    if isinstance(value, (bool, np.bool_, str)) or np.ndim(value) != 0:
        raise ValueError(f"{name} = {value!r} is not allowed; allowed: {allowed}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} is not allowed; allowed: {allowed}") from None
    if not np.isfinite(v):
        raise ValueError(f"{name} = {value!r} is not allowed; allowed: {allowed}")
    return v


def _scale(name, value):
    v = _real(name, value, "a forcing scale 0 < scale <= 10")
    if not 0.0 < v <= 10.0:
        raise ValueError(f"{name} = {value!r} is not allowed; allowed: a forcing scale 0 < scale <= 10")
    return v


def scaled_speed(delta, scale, r1, k: int = 1) -> float:
    """The speed at which the fractional detuning (Omega - omega_k) / omega_k equals delta scale^(2/3).

    Parameters
    ----------
    delta : float
        Scaled fractional detuning, -0.5 <= delta <= 0.9 (the speed stays below omega_{k+1}'s resonance at scale 1).
    scale : float
        Forcing scale s (e_1 times s), 0 < s <= 10; the detuning scales like s^(2/3).
    r1 : float
        Pulley radius / span, > 0 (Omega = gamma / r1, eq. 6).
    k : int
        The resonant mode.

    Returns
    -------
    float
        gamma with gamma / r1 = (1 + delta s^(2/3)) k pi (1 - gamma^2) (eqs. 6, 23), 0 < gamma < 1.
    """
    d = _real("delta", delta, "-0.5 <= delta <= 0.9")
    if not -0.5 <= d <= 0.9:
        raise ValueError(f"delta = {delta!r} is not allowed; allowed: -0.5 <= delta <= 0.9")
    s = _scale("scale", scale)
    r = _real("r1", r1, "r1 > 0")
    if r <= 0:
        raise ValueError(f"r1 = {r1!r} is not allowed; allowed: r1 > 0")
    k = check_mode_number(k)
    c = (1.0 + d * s ** (2.0 / 3.0)) * k * np.pi * r        # gamma = c (1 - gamma^2): the positive root
    if c <= 0:
        raise ValueError(f"delta = {delta!r} with scale = {scale!r} is not allowed; allowed: 1 + delta scale^(2/3) > 0")
    g = (-1.0 + np.sqrt(1.0 + 4.0 * c * c)) / (2.0 * c)
    assert abs(g / r - (1.0 + d * s ** (2.0 / 3.0)) * float(omega(k, g))) < 1e-9 * max(1.0, g / r)
    return float(g)


@dataclass(frozen=True)
class SlopeFit:
    """A power law |error| = amplitude scale^slope fitted by least squares in log-log.

    slope : the exponent; amplitude : the error at scale 1; n : points used; residual : largest |log10| misfit
    """

    slope: float
    amplitude: float
    n: int
    residual: float

    def __call__(self, scale):
        return self.amplitude * np.asarray(scale, float) ** self.slope


def fit_slope(scales, errors, use=None) -> SlopeFit:
    """Fit |error| = a scale^p by least squares on (log scale, log |error|).

    Parameters
    ----------
    scales : array_like (n,)
        Forcing scales > 0, at least two distinct among the points used.
    errors : array_like (n,)
        Errors (signed; their magnitude is fitted), finite and != 0 where used.
    use : array_like of bool (n,), optional
        The points to fit (e.g. those the reference resolves); default all.

    Returns
    -------
    SlopeFit
    """
    s = np.asarray(scales, dtype=float) if np.ndim(scales) == 1 else None
    e = np.asarray(errors, dtype=float) if np.ndim(errors) == 1 else None
    if s is None or s.size < 2:
        raise ValueError(f"scales = {scales!r} is not allowed; allowed: a 1-d sequence of at least two scales > 0")
    if e is None or e.shape != s.shape:
        raise ValueError(f"errors = {errors!r} is not allowed; allowed: a 1-d sequence of {s.size} errors (one per "
                         "scale)")
    mask = np.ones(s.size, bool) if use is None else np.asarray(use)
    if mask.shape != s.shape or mask.dtype != bool:
        raise ValueError(f"use = {use!r} is not allowed; allowed: None or {s.size} booleans")
    if not np.all(np.isfinite(s) & (s > 0)):
        raise ValueError(f"scales = {scales!r} is not allowed; allowed: finite scales > 0")
    if not np.all(np.isfinite(e[mask]) & (e[mask] != 0)):
        raise ValueError(f"errors = {errors!r} is not allowed; allowed: finite errors != 0 at the points used")
    if np.unique(s[mask]).size < 2:
        raise ValueError(f"use = {use!r} is not allowed; allowed: at least two distinct scales among the points used")
    x, y = np.log(s[mask]), np.log(np.abs(e[mask]))
    p, c = np.polyfit(x, y, 1)
    return SlopeFit(slope=float(p), amplitude=float(np.exp(c)), n=int(mask.sum()),
                    residual=float(np.max(np.abs(y - (p * x + c))) / np.log(10.0)))


@dataclass(frozen=True)
class PointComparison:
    """The theories against converged harmonic balance at one speed (a single-valued response).

    Attributes
    ----------
    gamma : the speed
    M : the truncation of the multi-mode theory (w converged at this point to ``M_rtol``, relative)
    M_levels, M_change : the truncations computed and the relative change of w between the last two
    hb_levels, hb_change : the (N, H) levels of harmonic balance computed and the relative change of its w between the
        last two (the reference's resolution); hb_converged : the last two agreed
    hb_w : midspan amplitude max_tau |w(1/2, tau)| of harmonic balance
    hb_alpha : 2 |B_k| of harmonic balance (its resonant content in mode k, :func:`multimode.modal_content`)
    hb_resonant_w : midspan amplitude of harmonic balance's resonant content alone
    w1, w2 : midspan amplitudes of order 1 and order 2 (v_0 + v_1 at order 2)
    alpha1 : 2 |B_k| of order 1
    w_sm, w_sm_v1 : single-mode first order (the paper's v_0; of its roots the one closest to order 1's alpha_k) and
        with the correction v_1 added
    n_states : steady states of order 1 at this speed (1: single-valued)
    """

    gamma: float
    M: int
    M_levels: tuple
    M_change: float
    hb_levels: tuple
    hb_change: float
    hb_converged: bool
    hb_w: float
    hb_alpha: float
    hb_resonant_w: float
    w1: float
    w2: float
    alpha1: float
    w_sm: float
    w_sm_v1: float
    n_states: int

    def errors(self) -> dict:
        """Relative errors against harmonic balance: "order1", "order2" (w), "alpha1" (alpha_k), "order1_resonant"
        (order-1 w against HB's resonant w), "nonresonant" (HB's non-resonant share of w), "sm", "sm_v1" (w)."""
        return {"order1": self.w1 / self.hb_w - 1, "order2": self.w2 / self.hb_w - 1,
                "alpha1": self.alpha1 / self.hb_alpha - 1, "order1_resonant": self.w1 / self.hb_resonant_w - 1,
                "nonresonant": 1 - self.hb_resonant_w / self.hb_w, "sm": self.w_sm / self.hb_w - 1,
                "sm_v1": self.w_sm_v1 / self.hb_w - 1}


def point_comparison(params: BeltParameters, gamma, hb_levels=((24, 9), (32, 11), (48, 11), (64, 13)),
                     hb_rtol: float = 1e-4, M_levels=(1, 2, 3, 4, 5, 6, 7), M_rtol: float = 1e-4,
                     model: str = "full") -> PointComparison:
    """Order 1, order 2, the single-mode first order with and without v_1 against harmonic balance at one speed.

    The multi-mode truncation M is refined over ``M_levels`` until the order-1 midspan amplitude changes by less
    than ``M_rtol`` (relative); order 2 uses that M.  Harmonic balance is one Newton solve per level from the
    order-1 state, refined over ``hb_levels`` until its midspan amplitude changes by less than ``hb_rtol``
    (:func:`beltvib.numerics.readout.converged_reference`); the last change is the reference's resolution.

    Parameters
    ----------
    params : BeltParameters
    gamma : float
        A speed where the response is single-valued (order 1 has one steady state there; else ValueError).
    hb_levels : sequence of (N, H)
        At least two levels, H odd >= 3.
    hb_rtol, M_rtol : float
        Relative tolerances, 0 < tol < 0.1.
    M_levels : sequence of int
        At least two truncations, increasing.
    model : {"full", "quasi-static"}

    Returns
    -------
    PointComparison
    """
    from ..solvers.harmonic_balance import ContinuationWarning, periodic_state
    from ..theory import multimode
    from ..theory.correction import first_order_correction
    from ..theory.response import response

    check_params(params)
    g = _real("gamma", gamma, "0 < gamma < 1")
    if not 0.0 < g < 1.0:
        raise ValueError(f"gamma = {gamma!r} is not allowed; allowed: 0 < gamma < 1")
    for name, tol in (("hb_rtol", hb_rtol), ("M_rtol", M_rtol)):
        t = _real(name, tol, "0 < tol < 0.1")
        if not 0.0 < t < 0.1:
            raise ValueError(f"{name} = {tol!r} is not allowed; allowed: 0 < {name} < 0.1")
    hb_levels = tuple(tuple(lv) for lv in hb_levels)
    if len(hb_levels) < 2 or any(len(lv) != 2 for lv in hb_levels):
        raise ValueError(f"hb_levels = {hb_levels!r} is not allowed; allowed: at least two (N, H) pairs")
    for N, H in hb_levels:
        check_mode_number(N, "hb_levels N")
        if check_mode_number(H, "hb_levels H") < 3 or H % 2 == 0:
            raise ValueError(f"hb_levels H = {H!r} is not allowed; allowed: an odd H >= 3")
    M_levels = tuple(M_levels)
    if len(M_levels) < 2 or any(isinstance(m, bool) or not isinstance(m, numbers.Integral) for m in M_levels) \
            or list(M_levels) != sorted(set(M_levels)):
        raise ValueError(f"M_levels = {M_levels!r} is not allowed; allowed: at least two increasing integers >= 0")

    def order1(M):
        return multimode.steady_states(params, g, M=int(M), model=model)

    def one_state(s):
        if s.B.shape[0] != 1:
            raise ValueError(f"gamma = {gamma!r} is not allowed; allowed: a speed with one steady state (order 1 has "
                             f"{s.B.shape[0]} here: choose a detuning below the resonance or above the upper fold)")
        return {"w": float(s.midspan_amplitude[0])}

    mref = readout.converged_reference(order1, M_levels, one_state, {"w": float(M_rtol)})
    s1 = mref.value
    M = int(mref.level)
    s2 = multimode.steady_states(params, g, M=M, model=model, order=2)
    if s2.B.shape[0] != 1:
        raise ValueError(f"gamma = {gamma!r} is not allowed; allowed: a speed with one steady state (order 2 has "
                         f"{s2.B.shape[0]} here)")

    def hb(level):
        N, H = level
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ContinuationWarning)
            st = periodic_state(params, g, n_modes=N, harmonics=H, model=model,
                                x0=multimode.sine_coefficients(s1.modes, s1.B[0], g, N, H,
                                                                  n_quadrature=48 + 2 * N + 4 * max(s1.modes)))
        return st

    href = readout.converged_reference(hb, hb_levels, lambda st: {"w": float(st.midspan_amplitude)
                                                                   if st.converged else np.nan},
                                       {"w": float(hb_rtol)})
    st = href.value
    mc = multimode.modal_content(st, M=min(M, (int(href.level[1]) - 1) // 2))
    sm = response(params, [g], model=model)
    roots = sm.amplitude[0]
    j = int(np.nanargmin(np.abs(roots - 2.0 * float(s1.amplitudes[0, 0]))))   # the root on order 1's branch
    a_sm, th_sm = float(sm.amplitude[0, j]), float(sm.phase[0, j])
    corr = first_order_correction(params, g, a_sm, th_sm, model=model, xi=np.array([0.5]))
    return PointComparison(gamma=g, M=M, M_levels=tuple(mref.levels), M_change=float(mref.last_change["w"]),
                           hb_levels=tuple(href.levels), hb_change=float(href.last_change["w"]),
                           hb_converged=bool(href.converged and st.converged), hb_w=float(st.midspan_amplitude),
                           hb_alpha=2.0 * abs(complex(mc.B[0])), hb_resonant_w=float(mc.midspan_resonant),
                           w1=float(s1.midspan_amplitude[0]), w2=float(s2.midspan_amplitude[0]),
                           alpha1=2.0 * float(s1.amplitudes[0, 0]), w_sm=float(corr.envelope(order=0)[0]),
                           w_sm_v1=float(corr.envelope(order=1)[0]), n_states=int(s1.B.shape[0]))


def largest_meeting(scales, met) -> float:
    """The largest computed forcing scale from which down every computed scale meets the goal (NaN: none does).

    Parameters
    ----------
    scales : array_like (n,)
        Distinct forcing scales > 0 (any order).
    met : array_like of bool (n,)
        Whether the goal is met at each.

    Returns
    -------
    float
    """
    s = np.asarray(scales, dtype=float) if np.ndim(scales) == 1 else None
    if s is None or s.size < 1 or not np.all(np.isfinite(s) & (s > 0)) or np.unique(s).size != s.size:
        raise ValueError(f"scales = {scales!r} is not allowed; allowed: a 1-d sequence of distinct scales > 0")
    m = np.asarray(met)
    if m.shape != s.shape or m.dtype != bool:
        raise ValueError(f"met = {met!r} is not allowed; allowed: {s.size} booleans (one per scale)")
    order = np.argsort(s)
    best = float("nan")
    for i in order:
        if not m[i]:
            break
        best = float(s[i])
    return best


def crossing_scale(scale, error, limit, slope) -> float:
    """The forcing scale at which |error| = limit if |error| scales like scale^slope from the given point.

    Parameters
    ----------
    scale : float
        Forcing scale of the point, > 0.
    error : float
        Its error (signed; the magnitude is used), finite and != 0.
    limit : float
        The goal, > 0.
    slope : float
        The exponent, > 0.

    Returns
    -------
    float
        scale (limit / |error|)^(1 / slope).
    """
    s = _scale("scale", scale)
    e = _real("error", error, "a finite error != 0")
    if e == 0:
        raise ValueError(f"error = {error!r} is not allowed; allowed: a finite error != 0")
    lim = _real("limit", limit, "limit > 0")
    if lim <= 0:
        raise ValueError(f"limit = {limit!r} is not allowed; allowed: limit > 0")
    p = _real("slope", slope, "slope > 0")
    if p <= 0:
        raise ValueError(f"slope = {slope!r} is not allowed; allowed: slope > 0")
    return float(s * (lim / abs(e)) ** (1.0 / p))
