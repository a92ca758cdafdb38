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
out; its share of w is O(eps): it vanishes with the forcing as the first order's own error does, a fraction of that
error rather than negligible beside it (:func:`slope_study` fits both).  :func:`point_comparison` reads both: the
theory's modal amplitude alpha_k = 2 |B_k| against harmonic balance's (:func:`beltvib.theory.multimode.modal_content`),
the non-resonant share, and the paper's first order with its correction v_1 added
(:func:`beltvib.theory.correction.first_order_correction`, single mode).

Reach.  :func:`largest_meeting` is the largest computed forcing scale from which down every computed scale meets the
goal; :func:`crossing_scale` the power-law estimate of the scale at which an error reaches a limit.  The reach table
(:func:`reach_table`, the cases :data:`REACH_CASES`) judges whole curves against
:func:`beltvib.studies.reference.hb_reference` (harmonic balance converged by the package's rule, the finer levels
near the peak and the folds only) and computes the scales
from the smallest up until order 1 fails (:func:`upward_until_failure`): the larger ones cannot change the answer.
"""
from __future__ import annotations

import numbers
import warnings
from dataclasses import dataclass

import numpy as np

from ..model.modes import omega
from ..model.parameters import (BeltParameters, check_conventions, check_mode_number, check_params, check_real,
                                reject)
from ..model.problem import BeltProblem
from ..numerics import readout
from .reference import hb_reference, refine_reference

__all__ = ["ORDER_SLOPES", "scaled_speed", "fit_slope", "SlopeFit", "PointComparison", "scaled_params", "resolved",
           "SlopeSettings", "SlopeStudy", "slope_study", "slope_words", "ReachTable", "reach_table", "REACH_HEADS",
           "REACH_CASES", "point_comparison", "largest_meeting", "crossing_scale", "upward_until_failure",
           "downward_until_met", "law_check", "with_truncation", "DECIDE_EXTRA_LEVELS", "DECIDE_HB_EXTRA",
           "DECIDE_HB_LEVELS", "decide", "next_in_M", "answer_text", "share_words"]

#: the exponents of the error against the forcing scale that multiple scales predicts, per order
ORDER_SLOPES = {1: 2.0 / 3.0, 2: 4.0 / 3.0}


def _scale(name, value):
    v = check_real(name, value, "a forcing scale 0 < scale <= 10")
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
    d = check_real("delta", delta, "-0.5 <= delta <= 0.9")
    if not -0.5 <= d <= 0.9:
        raise ValueError(f"delta = {delta!r} is not allowed; allowed: -0.5 <= delta <= 0.9")
    s = _scale("scale", scale)
    r = check_real("r1", r1, "r1 > 0")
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
    w1_v1 : midspan amplitude of order 1 with its v_1 added and not fed back (v_0 + v_1 at order 1's state:
        :meth:`beltvib.theory.multimode.SecondOrderFlow.midspan`, the same v_1 as order 2's, without its feedback)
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
    w1_v1: float
    alpha1: float
    w_sm: float
    w_sm_v1: float
    n_states: int

    def errors(self) -> dict:
        """Relative errors against harmonic balance: "order1", "order2", "order1_v1" (w), "alpha1" (alpha_k),
        "order1_resonant" (order-1 w against HB's resonant w), "nonresonant" (HB's non-resonant share of w), "sm",
        "sm_v1" (w)."""
        return {"order1": self.w1 / self.hb_w - 1, "order2": self.w2 / self.hb_w - 1,
                "order1_v1": self.w1_v1 / self.hb_w - 1,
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
    g = check_real("gamma", gamma, "0 < gamma < 1")
    if not 0.0 < g < 1.0:
        raise ValueError(f"gamma = {gamma!r} is not allowed; allowed: 0 < gamma < 1")
    for name, tol in (("hb_rtol", hb_rtol), ("M_rtol", M_rtol)):
        t = check_real(name, tol, "0 < tol < 0.1")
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
    # order 1 with its v_1 added and not fed back: v_0 + v_1 at order 1's own state
    x1 = np.concatenate([s1.B[0].real, s1.B[0].imag])[None]
    w1_v1 = float(multimode.SecondOrderFlow(params, 1, M, model, "derived").midspan(x1, np.array([g]))[0])
    if s2.B.shape[0] != 1:
        raise ValueError(f"gamma = {gamma!r} is not allowed; allowed: a speed with one steady state (order 2 has "
                         f"{s2.B.shape[0]} here)")

    def hb(level):
        N, H = level
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ContinuationWarning)
            st = periodic_state(BeltProblem(params, model=model), g, n_modes=N, harmonics=H,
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
                           w1=float(s1.midspan_amplitude[0]), w2=float(s2.midspan_amplitude[0]), w1_v1=w1_v1,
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


def _judge_until(scales, judge, descending):
    """Judge the scales in order (ascending, or descending), stopping at the first verdict that ends the walk: a
    failure going up, a meeting going down; scale -> (met, result) in ascending order of scale."""
    s = np.asarray(scales, dtype=float) if np.ndim(scales) == 1 else None
    if s is None or s.size < 1 or not np.all(np.isfinite(s) & (s > 0)) or np.unique(s).size != s.size:
        raise ValueError(f"scales = {scales!r} is not allowed; allowed: a 1-d sequence of distinct scales > 0")
    if not callable(judge):
        raise ValueError(f"judge = {judge!r} is not allowed; allowed: a callable judge(scale) -> (met, result)")
    out = {}
    for v in sorted((float(x) for x in s), reverse=descending):
        met, result = judge(v)
        if not isinstance(met, (bool, np.bool_)):
            raise ValueError(f"judge({v!r}) returned met = {met!r}; allowed: a bool")
        out[v] = (bool(met), result)
        if bool(met) == descending:
            break
    return dict(sorted(out.items()))


def upward_until_failure(scales, judge) -> dict:
    """Judge forcing scales from the smallest up, stopping after the first that fails.

    :func:`largest_meeting` (the largest scale from which down every computed scale meets the goal) is decided by
    the scales up to the first failure from below: the larger ones cannot change it, so they need not be computed.

    Parameters
    ----------
    scales : sequence of float
        Distinct forcing scales > 0 (any order).
    judge : callable
        ``judge(scale)`` -> (met, result): met a bool, result anything.

    Returns
    -------
    dict
        scale -> (met, result) for the scales judged, in ascending order; the scales above the first failure are
        left out.
    """
    return _judge_until(scales, judge, descending=False)


def downward_until_met(scales, judge) -> dict:
    """Judge forcing scales from the largest down, stopping at the first that meets the goal.

    Where a case fails at the smallest scale of :func:`upward_until_failure`, its largest meeting scale
    (:func:`largest_meeting`) lies below: the first smaller scale that meets is it (every computed scale above it
    fails), so the scales below that one need not be computed.

    Parameters
    ----------
    scales : sequence of float
        Distinct forcing scales > 0 (any order).
    judge : callable
        ``judge(scale)`` -> (met, result): met a bool, result anything.

    Returns
    -------
    dict
        scale -> (met, result) for the scales judged, in ascending order of scale; the scales below the first that
        meets are left out.
    """
    return _judge_until(scales, judge, descending=True)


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
    e = check_real("error", error, "a finite error != 0")
    if e == 0:
        raise ValueError(f"error = {error!r} is not allowed; allowed: a finite error != 0")
    lim = check_real("limit", limit, "limit > 0")
    if lim <= 0:
        raise ValueError(f"limit = {limit!r} is not allowed; allowed: limit > 0")
    p = check_real("slope", slope, "slope > 0")
    if p <= 0:
        raise ValueError(f"slope = {slope!r} is not allowed; allowed: slope > 0")
    return float(s * (lim / abs(e)) ** (1.0 / p))


# ---------------------------------------------------------------------------------------------- the reach page
def scaled_params(Ee, Ev, convention, scale, e1=None, r1=None) -> BeltParameters:
    """The paper's belt (:meth:`BeltParameters.paper`) with its eccentricity e_1 times the forcing scale.

    Parameters
    ----------
    Ee, Ev : float
        Moduli, E_e >= 0, E_v > 0.
    convention : {"derived", "printed"}
    scale : float
        Forcing scale, 0 < scale <= 10.
    e1, r1 : float or None
        None: the paper's.

    Returns
    -------
    BeltParameters
    """
    s = _scale("scale", scale)
    base = BeltParameters.paper(Ee, Ev, e1=e1, r1=r1, forcing_convention=convention)
    return BeltParameters.paper(Ee, Ev, e1=base.e1 * s, r1=base.r1, forcing_convention=convention)


def _check_case(Ee, Ev, convention):
    from ..model.parameters import FORCING_CONVENTIONS, check_choice, check_nonnegative
    check_nonnegative("Ee", Ee), check_choice("forcing_convention", convention, FORCING_CONVENTIONS)
    if not Ev > 0:
        raise ValueError(f"Ev = {Ev!r} is not allowed; allowed: Ev > 0 (peak and folds need damping)")


def _check_scales(name, v):
    if len(v) < 1 or any(not 0 < s <= 10 for s in v):
        raise ValueError(f"{name} = {v!r} is not allowed; allowed: forcing scales 0 < s <= 10")
    return list(v)


def slope_words(slopes, expected, tol, among: str = "detunings"):
    """The verdict on fitted exponents against the expected one, and where they differ, on which side.

    Parameters
    ----------
    slopes : sequence of float
        Fitted exponents (at least one, finite).
    expected : float
        The exponent the order predicts (:data:`ORDER_SLOPES`).
    tol : float
        Absolute tolerance, 0 < tol < 1.
    among : str
        What the fits are taken at, named in the mixed verdict (default "detunings"; e.g. "scales").

    Returns
    -------
    (str, str)
        The word of :func:`beltvib.numerics.readout.verdict` shared by every fit ("agrees at some detunings, differs
        at others" where they disagree), and "none differs", "where it differs, larger: the error falls faster" or
        "where it differs, smaller in some fits: the error falls slower than the order claims".
    """
    v = np.asarray(slopes, dtype=float) if np.ndim(slopes) == 1 else np.array([np.nan])
    if v.size < 1 or not np.all(np.isfinite(v)):
        raise ValueError(f"slopes = {slopes!r} is not allowed; allowed: at least one finite exponent")
    e = check_real("expected", expected, "a finite exponent")
    t = check_real("tol", tol, "0 < tol < 1")
    if not 0 < t < 1:
        raise ValueError(f"tol = {tol!r} is not allowed; allowed: 0 < tol < 1")
    w = {readout.verdict(float(p), e, t, relative=False) for p in v}
    if not isinstance(among, str) or not among.strip():
        raise ValueError(f"among = {among!r} is not allowed; allowed: a non-empty word (what the fits are taken at)")
    word = w.pop() if len(w) == 1 else f"agrees at some {among}, differs at others"
    off = [float(p) for p in v if abs(p - e) > t]
    side = ("none differs" if not off else "where it differs, larger: the error falls faster" if min(off) > e
            else "where it differs, smaller in some fits: the error falls slower than the order claims")
    return word, side


def share_words(slopes, tol):
    """Whether the non-resonant share of HB's w vanishes as the forcing shrinks, from its fitted exponents.

    Parameters
    ----------
    slopes : sequence of float
        The share's fitted exponents against the forcing scale (:func:`fit_slope`), possibly none.
    tol : float
        0 < tol < 1: an exponent within this of 0 does not tell a falling share from a constant one.

    Returns
    -------
    (str, str)
        "vanishes" (every exponent > tol), "does not vanish" (every one < tol) or "vanishes at some detunings, not
        at others"; "not fitted" where no exponent is given.  Second, the exponents against the first order's 2/3
        how many fall as fast as order 1's error (within ``tol`` of :data:`ORDER_SLOPES` [1]), faster, slower; ""
        where none.
    """
    v = np.asarray(slopes, dtype=float) if np.ndim(slopes) == 1 else np.array([np.nan])
    if not np.all(np.isfinite(v)):
        raise ValueError(f"slopes = {slopes!r} is not allowed; allowed: finite exponents")
    t = check_real("tol", tol, "0 < tol < 1")
    if not 0 < t < 1:
        raise ValueError(f"tol = {tol!r} is not allowed; allowed: 0 < tol < 1")
    if v.size == 0:
        return "not fitted", ""
    falls = v > t
    word = ("vanishes" if falls.all() else "does not vanish" if not falls.any()
            else "vanishes at some detunings, not at others")
    e = ORDER_SLOPES[1]
    n_hi, n_lo = int(np.sum(v > e + t)), int(np.sum(v < e - t))
    n_in = v.size - n_hi - n_lo
    return word, ", ".join([f"as fast as order 1's error (exponent within {t:g} of 2/3) in {n_in} of {v.size} fits"]
                           + ([f"faster in {n_hi}"] if n_hi else []) + ([f"slower in {n_lo}"] if n_lo else []))


def resolved(error, point) -> bool:
    """Whether an error of the point is resolved: at least twice the reference's last change (``hb_change``)."""
    return readout.verdict(error, 0.0, 2 * point.hb_change, relative=False, words="resolution") == "resolved"


@dataclass(frozen=True)
class SlopeStudy:
    """The slope study of the reach page (:func:`slope_study`).

    Attributes
    ----------
    points : dict
        (convention, delta, scale) -> :class:`PointComparison`; (convention, cancel_delta, "cancel") at the
        resonance speed and the first scale.
    fits : dict
        (convention, delta, quantity) -> :class:`SlopeFit` or None (fewer than two resolved scales); quantities
        "order1", "order2", "alpha1", "nonresonant".
    rows : list of dict
        One row per point of the slope study (the file reach_points.csv).
    cancel_rows : list of dict
        One row per convention at the resonance speed.
    tables : dict
        Markdown tables of the page by glue key.
    glue : dict
        The page's glued values by key.
    """

    points: dict
    fits: dict
    rows: list
    cancel_rows: list
    tables: dict
    glue: dict
    conventions: tuple
    deltas: tuple
    scales: tuple


@dataclass(frozen=True)
class SlopeSettings:
    """The parameters of the reach page's slope study (:func:`slope_study`), checked on construction (``ValueError``
    naming the parameter, its value and the allowed range).

    Parameters
    ----------
    Ee, Ev : float
        The belt, E_e >= 0, E_v > 0.
    conventions : sequence of str
        Both forcing conventions.
    e1, r1 : float or None
        None: the paper's.
    deltas : sequence of float
        Scaled detunings (:func:`scaled_speed`) where the response is single-valued.
    scales : sequence of float
        At least two forcing scales, decreasing, 0 < s <= 10.
    cancel_delta : float
        The scaled detuning of the cancellation check.
    hb_levels, hb_rtol, M_levels, M_rtol
        As for :func:`point_comparison`.
    slope_tol : float
        0 < slope_tol < 1.
    """
    Ee: float = 400.0
    Ev: float = 25.0
    conventions: tuple = ("derived", "printed")
    e1: float | None = None
    r1: float | None = None
    deltas: tuple = (-0.1, 0.5)
    scales: tuple = (1.0, 0.25, 0.0625)
    cancel_delta: float = 0.0
    hb_levels: tuple = ((24, 9), (32, 11), (48, 11), (64, 13))
    hb_rtol: float = 1e-4
    M_levels: tuple = (2, 3, 4, 5, 6, 7, 8)
    M_rtol: float = 1e-4
    slope_tol: float = 0.15

    def __post_init__(self):
        conventions = check_conventions(self.conventions, "conventions", every=True)
        _check_case(self.Ee, self.Ev, conventions[0])
        scales = _check_scales("scales", self.scales)
        if len(scales) < 2 or scales != sorted(scales, reverse=True):
            raise ValueError(f"scales = {scales!r} is not allowed; allowed: at least two scales, decreasing")
        r1_ = BeltParameters.R1_PAPER if self.r1 is None else self.r1
        for d in list(self.deltas) + [self.cancel_delta]:
            scaled_speed(d, 1.0, r1_)
        if not 0 < self.slope_tol < 1:
            raise ValueError(f"slope_tol = {self.slope_tol!r} is not allowed; allowed: 0 < slope_tol < 1")
        object.__setattr__(self, "conventions", conventions)
        object.__setattr__(self, "scales", scales)


def slope_study(settings: SlopeSettings) -> SlopeStudy:
    """The error of the theories against converged HB at fixed scaled detunings as the forcing shrinks.

    At each scaled fractional detuning delta and forcing scale s (:func:`scaled_speed`) one :func:`point_comparison`;
    the exponents of the errors against s are fitted over the resolved points (:func:`resolved`, :func:`fit_slope`)
    and judged against :data:`ORDER_SLOPES` within ``slope_tol`` (absolute). One more point per convention at
    ``cancel_delta`` and the first scale: the cancellation of the two first-order errors (resonant amplitude and
    non-resonant content) in the midspan amplitude w.

    Parameters
    ----------
    settings : SlopeSettings
        The belt, the detunings, the scales and the references' levels.

    Returns
    -------
    SlopeStudy
    """
    from ..studies.goal import GOAL
    from ..studies.validation import markdown_table

    if not isinstance(settings, SlopeSettings):
        raise reject("settings", repr(type(settings).__name__), "a SlopeSettings")
    st = settings
    Ee, Ev, conventions, e1, r1 = st.Ee, st.Ev, st.conventions, st.e1, st.r1
    deltas, scales, cancel_delta, slope_tol = st.deltas, st.scales, st.cancel_delta, st.slope_tol
    hb_rtol, M_rtol = st.hb_rtol, st.M_rtol
    R1 = scaled_params(Ee, Ev, "derived", 1.0, e1, r1).r1
    kw = dict(hb_levels=st.hb_levels, hb_rtol=hb_rtol, M_levels=st.M_levels, M_rtol=M_rtol)
    points = {}
    for conv in conventions:
        for d in deltas:
            for s in scales:
                points[conv, d, s] = point_comparison(scaled_params(Ee, Ev, conv, s, e1, r1),
                                                      scaled_speed(d, s, R1), **kw)
        points[conv, cancel_delta, "cancel"] = point_comparison(scaled_params(Ee, Ev, conv, scales[0], e1, r1),
                                                                scaled_speed(cancel_delta, scales[0], R1), **kw)
    fits, rows = {}, []
    for conv in conventions:
        for d in deltas:
            ps = [points[conv, d, s] for s in scales]
            for q in ("order1", "order2", "alpha1", "nonresonant"):
                e = np.array([p.errors()[q] for p in ps])
                use = np.array([resolved(x, p) for x, p in zip(e, ps)])
                fits[conv, d, q] = fit_slope(scales, e, use=use) if np.unique(np.array(scales)[use]).size >= 2 \
                    else None
            for s, p in zip(scales, ps):
                er = p.errors()
                rows.append({"forcing": conv, "delta": f"{d:+g}", "s": f"{s:g}", "gamma": f"{p.gamma:.5f}",
                             "M": str(p.M), "HB (N, H)": str(p.hb_levels[-1]), "HB change": f"{p.hb_change:.1e}",
                             "HB w": f"{p.hb_w:.6f}", "order 1 w": f"{er['order1']:+.3%}",
                             "order 2 w": f"{er['order2']:+.4%}", "order 1 + v_1 w": f"{er['order1_v1']:+.3%}",
                             "order 1 alpha_1": f"{er['alpha1']:+.3%}",
                             "non-resonant (HB)": f"{er['nonresonant']:+.3%}", "single mode w": f"{er['sm']:+.3%}",
                             "single + v_1 w": f"{er['sm_v1']:+.3%}"})
    if not all(p.n_states == 1 for p in points.values()):
        raise RuntimeError("slope_study: a point with more than one steady state")
    keys = ["forcing", "delta", "s"]
    tables = {"reach_points_table": markdown_table([{k: r[k] for k in keys + ["gamma", "M", "HB (N, H)", "HB change",
                                                                           "HB w", "order 2 w"]} for r in rows]),
              "reach_points_errors": markdown_table([{k: r[k] for k in keys + [c for c in list(rows[0])[8:]
                                                                            if c != "order 2 w"]} for r in rows])}
    G = {"reach_goal_peak_pct": 100 * GOAL["peak"], "reach_goal_fold": GOAL["lower"], "reach_Ee": Ee, "reach_Ev": Ev,
         "reach_M_rtol": M_rtol, "reach_hb_rtol": hb_rtol,
         "reach_points_hb_converged": ("converged" if all(p.hb_converged for p in points.values())
                                       else "NOT all converged"),
         "reach_points_hb_finest": ", ".join(sorted({str(p.hb_levels[-1]) for p in points.values()})),
         "reach_M_used": ", ".join(str(m) for m in sorted({p.M for p in points.values()}))}
    for q, key in (("order1", "o1"), ("order2", "o2"), ("alpha1", "a1"), ("nonresonant", "nr")):
        v = [f.slope for (c_, d_, q_), f in fits.items() if q_ == q and f is not None]
        G[f"reach_slope_{key}_lo"], G[f"reach_slope_{key}_hi"] = (min(v), max(v)) if v else (float("nan"),) * 2
    for q, key, o in (("order1", "o1", 1), ("order2", "o2", 2)):
        fq = [f.slope for (c_, d_, q_), f in fits.items() if q_ == q and f is not None]
        G[f"reach_slope_{key}_word"], G[f"reach_slope_{key}_off"] = slope_words(fq, ORDER_SLOPES[o], slope_tol)
    G["reach_slope_tol"] = slope_tol
    G["reach_slope_nr_word"], G["reach_slope_nr_off"] = share_words(
        [f.slope for (c_, d_, q_), f in fits.items() if q_ == "nonresonant" and f is not None], slope_tol)
    G["reach_n_unresolved"] = sum(not resolved(p.errors()["order2"], p) for k, p in points.items()
                                  if k[2] != "cancel")
    G["reach_n_points"] = len(deltas) * len(scales) * len(conventions)
    cancel_rows = _cancellation(points, conventions, deltas, scales, cancel_delta, GOAL["peak"], G)
    tables["reach_cancel_table"] = markdown_table([{k: r[k] for k in list(r)[:7]} for r in cancel_rows])
    tables["reach_cancel_others"] = markdown_table([{k: r[k] for k in ["forcing"] + list(r)[7:]}
                                                    for r in cancel_rows])
    return SlopeStudy(points=points, fits=fits, rows=rows, cancel_rows=cancel_rows, tables=tables, glue=G,
                      conventions=tuple(conventions), deltas=tuple(deltas), scales=tuple(scales))


def _cancellation(points, conventions, deltas, scales, cancel_delta, lim, G):
    """The rows and glued values of the cancellation check (:func:`slope_study`); fills G."""
    ratios = [abs(points[c, d, s].errors()["nonresonant"] / points[c, d, s].errors()["order1"])
              for c in conventions for d in deltas for s in scales]
    G["reach_share_ratio_range"] = f"between {min(ratios):.2f} and {max(ratios):.2f}"
    by_scale = {s: [abs(points[c, d, s].errors()["nonresonant"] / points[c, d, s].errors()["order1"])
                    for c in conventions for d in deltas] for s in scales}
    G["reach_share_ratio_by_scale"] = ", ".join(f"{min(v):.2f} to {max(v):.2f} at s = {s:g}"
                                                for s, v in by_scale.items())
    rows, words = [], []
    for conv in conventions:
        p = points[conv, cancel_delta, "cancel"]
        er = p.errors()
        v = {q: readout.verdict(er[q], 0.0, lim, relative=False, words="goal") for q in ("order1", "alpha1",
                                                                                          "nonresonant")}
        cancel = v["order1"] == "met" and (v["alpha1"] != "met" or v["nonresonant"] != "met")
        rows.append({"forcing": conv, "gamma": f"{p.gamma:.5f}", "M": str(p.M), "order 1 w": f"{er['order1']:+.3%}",
                     "order 1 alpha_1": f"{er['alpha1']:+.3%}",
                     "order 1 vs resonant HB": f"{er['order1_resonant']:+.3%}",
                     "non-resonant (HB)": f"{er['nonresonant']:+.3%}", "order 2 w": f"{er['order2']:+.3%}",
                     "single mode w": f"{er['sm']:+.3%}", "single + v_1 w": f"{er['sm_v1']:+.3%}"})
        words.append(f"{conv}: " + ("a cancellation of errors (w within the goal, the resonant content or the "
                                    "non-resonant share beyond it)" if cancel else
                                    "no cancellation (w " + v["order1"] + ", alpha " + v["alpha1"] + ")"))
    G["reach_cancel_words"] = "; ".join(words)
    hidden = []
    for conv in conventions:
        for d in deltas:
            er = points[conv, d, scales[0]].errors()
            if abs(er["order1"]) < abs(er["alpha1"]) and np.sign(er["nonresonant"]) == np.sign(er["alpha1"]):
                hidden.append(100 * (abs(er["alpha1"]) - abs(er["order1"])))
    G["reach_hidden_n"], G["reach_hidden_of"] = len(hidden), len(conventions) * len(deltas)
    G["reach_hidden_max"] = max(hidden) if hidden else float("nan")
    w_err = [100 * abs(points[c, d, scales[0]].errors()["order1"]) for c in conventions for d in deltas]
    G["reach_hidden_w_lo"], G["reach_hidden_w_hi"] = min(w_err), max(w_err)   # |order 1's w error| at those points
    pr = {c: points[c, cancel_delta, "cancel"].errors() for c in conventions}
    G["reach_res_alpha"] = ", ".join(f"{100 * pr[c]['alpha1']:+.2f} % ({c})" for c in conventions)
    G["reach_res_resonant"] = ", ".join(f"{100 * pr[c]['order1_resonant']:+.3f} % ({c})" for c in conventions)
    G["reach_res_share"] = ", ".join(f"{100 * pr[c]['nonresonant']:+.2f} % ({c})" for c in conventions)
    G["reach_res_w"] = ", ".join(f"{100 * pr[c]['order1']:+.2f} % ({c})" for c in conventions)
    G["reach_cancel_delta"] = cancel_delta
    p0, p1 = points["derived", deltas[0], scales[0]].errors(), points["derived", deltas[-1], scales[0]].errors()
    G.update(reach_v1_d0_sm=100 * p0["sm"], reach_v1_d0_smv1=100 * p0["sm_v1"], reach_v1_d0_delta=deltas[0],
             reach_d1_delta=deltas[-1], reach_d1_w=100 * p1["order1"], reach_d1_alpha=100 * p1["alpha1"],
             reach_d1_share=100 * p1["nonresonant"])
    G["reach_v1_res"] = ", ".join(f"{100 * pr[c]['sm']:+.2f} % without, {100 * pr[c]['sm_v1']:+.2f} % with ({c})"
                                  for c in conventions)
    G["reach_o2_res"] = ", ".join(f"{100 * pr[c]['order2']:+.2f} % ({c})" for c in conventions)
    G["reach_o2_d1"] = ", ".join(f"{100 * points[c, deltas[-1], scales[0]].errors()['order2']:+.2f} % ({c})"
                                 for c in conventions)
    # order 1 with its v_1 added, not fed back: at the resonance, at the last detuning, and against order 1 alone
    G["reach_o1v1_res"] = ", ".join(f"{100 * pr[c]['order1_v1']:+.2f} % ({c})" for c in conventions)
    G["reach_o1v1_d1"] = ", ".join(f"{100 * points[c, deltas[-1], scales[0]].errors()['order1_v1']:+.2f} % ({c})"
                                   for c in conventions)
    every = [p.errors() for key, p in points.items() if key[2] != "cancel"]
    G["reach_o1v1_closer"] = (f"{sum(1 for e in every if abs(e['order1_v1']) < abs(e['order1']))} of {len(every)}")
    G["reach_o2_closer"] = (f"{sum(1 for e in every if abs(e['order2']) < abs(e['order1_v1']))} of {len(every)}")
    return rows


REACH_HEADS = ["E_e", "E_v", "forcing", "s", "HB (N, H)", "HB peak w", "HB lower fold", "HB upper fold", "order 1 M",
               "order 1 peak", "order 1 lower fold", "order 1 upper fold", "order 1 goal", "order 1 (M = 1) peak",
               "order 2 M", "order 2 peak", "order 2 lower fold", "order 2 upper fold", "order 2 goal"]


@dataclass(frozen=True)
class ReachTable:
    """The reach table (:func:`reach_table`): ``rows`` (dicts with the keys :data:`REACH_HEADS`, the file
    reach_table.csv), ``best`` ((E_e, E_v, convention) -> (order-1 scale, order-2 scale) of
    :func:`largest_meeting`), ``tables`` (Markdown by glue key) and ``glue``."""

    rows: list
    best: dict
    tables: dict
    glue: dict


def law_check(cases, s0, below, peak1, best, limit, tol) -> dict:
    """The s^(2/3) law carried from the smallest scale of the ladder, tested against the scales the descent computed.

    For each case with scales computed below ``s0`` (:func:`reach_table`, :func:`downward_until_met`): the exponents
    of the order-1 peak error observed between successive computed scales (:func:`fit_slope`, judged by
    :func:`slope_words` against :data:`ORDER_SLOPES` [1] within ``tol``), the computed over the predicted errors,
    and where the law's estimate of the crossing (:func:`crossing_scale` from ``s0``) lies against the computed one:
    "above" (at or above the smallest computed scale that fails: a reach the computation does not confirm),
    "below" (below the largest meeting scale) or "within".

    Parameters
    ----------
    cases : sequence of (E_e, E_v, convention)
    s0 : float
        The smallest scale of the ladder, 0 < s0 <= 10.
    below : dict
        case -> the scales computed below ``s0`` (possibly none).
    peak1 : dict
        (E_e, E_v, convention, s) -> order 1's peak error (relative, signed, != 0) at every computed scale.
    best : dict
        case -> (order-1 largest meeting scale or NaN, anything).
    limit : float
        The goal on the peak, > 0.
    tol : float
        0 < tol < 1.

    Returns
    -------
    dict
        The glued values by key ("reach_law_*").
    """
    s0 = _scale("s0", s0)
    lim = check_real("limit", limit, "limit > 0")
    if lim <= 0:
        raise ValueError(f"limit = {limit!r} is not allowed; allowed: limit > 0")
    t = check_real("tol", tol, "0 < tol < 1")
    if not 0 < t < 1:
        raise ValueError(f"tol = {tol!r} is not allowed; allowed: 0 < tol < 1")
    for nm, d in (("below", below), ("peak1", peak1), ("best", best)):
        if not isinstance(d, dict):
            raise ValueError(f"{nm} = {type(d).__name__} is not allowed; allowed: a dict")
    cases = [tuple(c) for c in cases]
    for c in cases:
        if below.get(c) and (c not in best or any(c + (v,) not in peak1 for v in [s0] + list(below[c]))):
            raise ValueError(f"cases = {c!r} is not allowed; allowed: a case with its best and its peak errors at "
                             f"s0 and every scale below")
    name = lambda c: f"{c[0]:g}/{c[1]:g} ({c[2]})"
    exps, ratios, where, lines = [], [], {"above": [], "within": [], "below": []}, []
    for c in cases:
        down = sorted(below.get(c, ()), reverse=True)
        if not down:
            continue
        e0 = peak1[c + (s0,)]
        chain = [s0] + down
        exps += [fit_slope([a, b], [peak1[c + (a,)], peak1[c + (b,)]]).slope for a, b in zip(chain, chain[1:])]
        ratios += [abs(peak1[c + (v,)]) / (abs(e0) * (v / s0) ** ORDER_SLOPES[1]) for v in down]
        est = crossing_scale(s0, e0, limit, ORDER_SLOPES[1])
        b1 = best[c][0]
        fail = min(v for v in chain if not np.isfinite(b1) or v > b1)   # the smallest computed scale that fails
        # the law: the peak error within the limit below est; computed: met at b1 (if any), not met at fail
        side = "above" if est >= fail else ("below" if np.isfinite(b1) and est < b1 else "within")
        where[side].append(name(c))
        lines.append(f"{name(c)}: law from s = {s0:g} ({100 * e0:+.2f} %) s ≈ {est:.2g}, computed "
                     + ", ".join(f"{100 * peak1[c + (v,)]:+.2f} % at s = {v:g}" for v in down)
                     + (f" (met from s = {b1:g})" if np.isfinite(b1) else " (not met)"))
    nan = float("nan")
    G = {"reach_law_n": len(lines), "reach_law_s0": s0, "reach_law_cases": "; ".join(lines) or "none"}
    G["reach_law_slope_lo"], G["reach_law_slope_hi"] = (min(exps), max(exps)) if exps else (nan, nan)
    G["reach_law_slope_word"], G["reach_law_slope_off"] = (slope_words(exps, ORDER_SLOPES[1], tol, "scales") if exps
                                                           else ("not tested", "none computed"))
    G["reach_law_ratio_lo"], G["reach_law_ratio_hi"] = (min(ratios), max(ratios)) if ratios else (nan, nan)
    for k, v in where.items():
        G[f"reach_law_{k}_n"] = len(v)
    G["reach_law_text"] = (
        f"no case was computed below s = {s0:g}" if not lines else
        f"its estimate of the crossing lies above the computed one (a reach the computation does not confirm) in "
        f"{len(where['above'])} of {len(lines)} cases" + (f" ({', '.join(where['above'])})" if where["above"] else "")
        + f", within the computed bracket in {len(where['within'])}" + (f", below it in {len(where['below'])}"
                                                                         if where["below"] else ""))
    return G


#: the cases of the reach question (#21 item 5): E_e x E_v x both forcings
REACH_CASES = tuple((a, b, c) for a in (400.0, 800.0, 1000.0) for b in (25.0, 50.0) for c in ("derived", "printed"))


#: how many levels of M beyond those at which the rule stopped :func:`decide` computes at most
DECIDE_EXTRA_LEVELS = 2
#: how many levels of harmonic balance beyond the converged pair :func:`decide` computes at most (a cap for the
#: build's cost) ...
DECIDE_HB_EXTRA = 2
#: ... taken from the package's levels and, beyond its last, these
DECIDE_HB_LEVELS = ((44, 23), (48, 25))


def next_in_M(curve, run, M):
    """A curve converged in M refined by one level, the finest computed curve reused.

    The rule of :func:`beltvib.theory.multimode.continuation` over the pair (L, M), L the curve's finest level:
    ``run(M)`` at the next truncation only, the relative changes of the peak and both primary folds
    (:func:`beltvib.numerics.readout.peak_and_folds`) against the curve at L, the two agreeing below
    :data:`~beltvib.theory.multimode.M_RTOL`: the numbers of ``continuation(M=(L, M))`` without recomputing L.

    Parameters
    ----------
    curve : MultimodeCurve
        With ``levels`` set (its finest level L).
    run : callable
        M (an int) -> MultimodeCurve of the same case at that truncation.
    M : int
        The next truncation, M > L.

    Returns
    -------
    MultimodeCurve
        ``run(M)`` with ``levels`` (L, M), ``last_change`` and ``levels_agree`` set.
    """
    import dataclasses

    from ..theory.multimode import M_RTOL

    if not callable(run):
        raise ValueError(f"run = {run!r} is not allowed; allowed: a callable M -> curve")
    if not getattr(curve, "levels", None):
        raise ValueError(f"curve = {type(curve).__name__} is not allowed; allowed: a curve with its levels in M set")
    L = int(curve.levels[-1])
    if isinstance(M, (bool, np.bool_)) or not isinstance(M, numbers.Integral) or M <= L:
        raise ValueError(f"M = {M!r} is not allowed; allowed: an integer > the curve's finest level {L}")
    new = run(int(M))
    ch = readout.changes(readout.peak_and_folds(new), readout.peak_and_folds(curve))
    return dataclasses.replace(new, levels=(L, int(M)), last_change=dict(ch),
                               levels_agree=bool(all(ch[q] < M_RTOL for q in ("peak", "lower", "upper"))))


def _open_quantities(d, wide):
    """The quantities whose goal verdict the resolution ``wide`` leaves open (a finite difference within it)."""
    from . import goal

    return [q for q in goal.QUANTITIES if np.isfinite(float(d[q]))
            and not readout.decided(float(d[q]), float(goal.GOAL[q]), float(wide[q]))]


def _open_parts(d, res, wide):
    """The reference's and the truncation's parts of the resolution over the quantities a verdict leaves open."""
    open_q = _open_quantities(d, wide)
    return (max((float(res[q]) for q in open_q), default=0.0),
            max((float(wide[q]) - float(res[q]) for q in open_q), default=0.0))


def decide(curve, run, reference, levels, refine=None, extra=DECIDE_EXTRA_LEVELS, hb_extra=DECIDE_HB_EXTRA):
    """A theory's goal verdict against a reference, refined in what leaves it open: the reference's levels or M.

    The verdict is :func:`beltvib.studies.goal.goal_verdict` against the reference's resolution widened by the
    curve's last change in M (:func:`with_truncation`).  While it is "undecided", of the quantities whose margin
    lies within that resolution the larger part is refined: the reference by one more level (``refine``, at most
    ``hb_extra`` times; also while the reference's resolution alone leaves it open) or the curve by one more
    level of M (:func:`next_in_M`, at most ``extra`` times, only while the reference's resolution alone would
    decide).  Where neither can be refined the verdict stays "undecided".

    Parameters
    ----------
    curve : MultimodeCurve
        Converged in M over a sequence of levels (``levels`` and ``last_change`` set).
    run : callable
        M (an int) -> MultimodeCurve of the same case at that truncation.
    reference : beltvib.studies.reference.HBReference
        Converged (or not: then its resolution is unknown, inf, and it is not refined).
    levels : sequence of int
        The truncations M allowed, increasing.
    refine : callable, optional
        reference -> the reference one level finer, or None where no level remains; None: never refined.
    extra, hb_extra : int
        At most this many further levels of M and of the reference, >= 0.

    Returns
    -------
    (curve, reference, diffs, verdict, n_M, n_ref)
        The final curve and reference, the differences and verdict on them, the further levels computed.
    """
    from . import goal

    for nm, v in (("extra", extra), ("hb_extra", hb_extra)):
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Integral) or v < 0:
            raise ValueError(f"{nm} = {v!r} is not allowed; allowed: an integer >= 0")
    if not callable(run):
        raise ValueError(f"run = {run!r} is not allowed; allowed: a callable M -> curve")
    if refine is not None and not callable(refine):
        raise ValueError(f"refine = {refine!r} is not allowed; allowed: None or a callable reference -> reference")
    levels = [int(v) for v in levels]
    n_M = n_R = 0
    while True:
        res = reference.known_resolution()
        d = goal.differences(curve, reference.summary)
        clean = d["n_folds"] <= reference.n_folds
        wide = with_truncation(res, curve.last_change, goal.summary(curve))
        v = goal.goal_verdict(d, wide, clean=clean)
        if v.word != "undecided":
            return curve, reference, d, v, n_M, n_R
        ref_open = goal.goal_verdict(d, res, clean=clean).word == "undecided"
        ref_part, M_part = _open_parts(d, res, wide)
        nxt = [m for m in levels if m > int(curve.levels[-1])]
        can_M = n_M < extra and bool(nxt) and not ref_open
        finer = None
        if refine is not None and n_R < hb_extra and reference.converged and (ref_open or ref_part >= M_part
                                                                                 or not can_M):
            finer = refine(reference)
        if finer is not None:
            reference, n_R = finer, n_R + 1
        elif can_M:
            curve, n_M = next_in_M(curve, run, nxt[0]), n_M + 1
        else:
            return curve, reference, d, v, n_M, n_R


def _largest_change(last_change) -> float:
    """The largest of a theory's relative last changes in M (peak and folds; NaN: unknown, inf)."""
    vals = [float(v) for v in (last_change or {}).values()]
    return max((np.inf if np.isnan(v) else v for v in vals), default=np.inf)


def with_truncation(resolution, last_change, summary) -> dict:
    """A verdict's resolution widened by a theory's own last change in its truncation.

    Parameters
    ----------
    resolution : dict
        {"peak", "lower", "upper"} >= 0: the reference's (peak relative, folds in gamma; inf allowed).
    last_change : dict
        {"peak", "lower", "upper"} >= 0: the theory's relative changes between its last two truncations (a missing
        or NaN one: unknown).
    summary : dict
        {"peak", "lower", "upper"}: the theory's own peak and fold speeds (the folds' changes to gamma).

    Returns
    -------
    dict
        {"peak", "lower", "upper"}: resolution plus the change (peak relative, folds |fold| x relative change);
        inf where the change is unknown.
    """
    from . import goal

    out = {}
    for q in goal.QUANTITIES:
        for nm, d in (("resolution", resolution), ("summary", summary)):
            if not isinstance(d, dict) or q not in d:
                raise ValueError(f"{nm} = {d!r} is not allowed; allowed: a dict with the keys {goal.QUANTITIES}")
        r = resolution[q]
        if isinstance(r, (bool, np.bool_, str)) or np.ndim(r) != 0 or not float(r) >= 0:
            raise ValueError(f"resolution[{q!r}] = {resolution[q]!r} is not allowed; allowed: >= 0 (inf allowed)")
        r = float(r)
        ch = last_change.get(q, np.nan) if isinstance(last_change, dict) else np.nan
        ch = float(ch) * (1.0 if q == "peak" else abs(float(summary[q])))
        out[q] = r + (ch if np.isfinite(ch) and ch >= 0 else np.inf)
    return out


def answer_text(best, words) -> str:
    """A case's answer as what the computed scales make it: a bracket, or a lower bound.

    Parameters
    ----------
    best : float
        The largest meeting scale (:func:`largest_meeting`), > 0.
    words : sequence of (float, str)
        (scale, goal word) of every scale computed for that order (any order); ``best`` among them, "met".

    Returns
    -------
    str
        "s in [best, next)" where the next computed scale up was "not met"; "s ≥ best (undecided at s = next)"
        where it was undecided; "s ≥ best (nothing larger computed)" where none was computed.
    """
    b = _scale("best", best)
    try:
        w = sorted((float(s_), str(v)) for s_, v in words)
    except (TypeError, ValueError):
        raise ValueError(f"words = {words!r} is not allowed; allowed: (scale, word) pairs") from None
    if (b, "met") not in w:
        raise ValueError(f"words = {words!r} is not allowed; allowed: pairs holding (best, 'met') = ({b:g}, 'met')")
    up = [(s_, v) for s_, v in w if s_ > b]
    if not up:
        return f"s ≥ {b:g} (nothing larger computed)"
    if up[0][1] == "not met":
        return f"s in [{b:g}, {up[0][0]:g})"
    return f"s ≥ {b:g} ({up[0][1]} at s = {up[0][0]:g})"


def _open_text(d, curve, reference):
    """Where a goal verdict is open: the margins within the resolution, and its parts (reference, truncation)."""
    from . import goal

    res = reference.known_resolution()
    wide = with_truncation(res, curve.last_change, goal.summary(curve))
    out = []
    for q in _open_quantities(d, wide):
        x = float(d[q])
        f = (lambda v: f"{100 * v:.2f} %") if q == "peak" else (lambda v: f"{v:.1e}")
        out.append(f"{q} {f'{100 * x:+.2f} %' if q == 'peak' else f(x)}, margin {f(abs(abs(x) - goal.GOAL[q]))} "
                   f"within HB's {f(res[q])} + M's {f(wide[q] - res[q])}")
    return "; ".join(out) or "decided"


def _refine_next(params, span, reference):
    """The reference one level finer (:func:`beltvib.studies.reference.refine_reference`): the next of the package's
    levels, then :data:`DECIDE_HB_LEVELS`; None where none remains."""
    from ..solvers import harmonic_balance as hb

    N0, H0 = reference.levels[-1]
    nxt = [lv for lv in tuple(hb.LEVELS) + DECIDE_HB_LEVELS if lv[0] >= N0 and lv[1] >= H0 and lv != (N0, H0)]
    return refine_reference(params, span, reference, nxt[0]) if nxt else None


def reach_table(cases=None, scales=(1.0, 0.25, 0.0625), e1=None, r1=None, n_gamma=41, order2_M=None,
                order2_scales=(0.0625,), n_gamma2=26, down_scales=(0.015625, 0.00390625),
                slope_tol=0.15) -> ReachTable:
    """Per case and forcing scale: the goal verdicts of order 1 (M converged) and order 2 on the whole curve.

    HB is converged by the package's rule (:func:`beltvib.studies.reference.hb_reference`: the levels and criterion of
    :func:`beltvib.solvers.harmonic_balance.continuation` without levels, the finer levels near the peak and the
    folds only), order 1 with M converged by :func:`beltvib.theory.multimode.continuation` without M, order 2 with
    the truncation ``order2_M`` (converged in M by the same rule unless an integer) at the scales ``order2_scales``,
    above them while it meets and below them on order 1's descent while it has not met; peak and primary folds by
    :mod:`beltvib.studies.goal`, the verdict against the reference's last change and the theory's own last change
    in M (:func:`with_truncation`).  Per case the scales are computed
    from the smallest up and stop after the first at which order 1 fails and order 2 (where computed) fails too
    (:func:`upward_until_failure`): the larger ones cannot change the largest scale that meets the goal
    (:func:`largest_meeting`).  Where order 1 does not meet the goal at the smallest of
    ``scales``, the ``down_scales`` are computed from the largest down until one meets (:func:`downward_until_met`):
    the case's largest meeting scale is then computed, not estimated; only where none meets is the s^(2/3) law
    carried from the smallest computed scale (:func:`crossing_scale`, an estimate), and where the descent computed
    smaller scales the law carried from the smallest of ``scales`` is checked against them (the observed exponents
    of the peak error, :func:`slope_words` within ``slope_tol``).  The span of each case and scale: from the
    order-1 (M = 1) folds
    on a coarse curve.  A reference whose levels ran out before two agreed is marked "not converged" in the table and
    decides no verdict (its resolution unknown: "undecided" unless the curve fails for a reason beyond the numbers).

    Parameters
    ----------
    cases : sequence of (E_e, E_v, convention), optional
        E_e >= 0, E_v > 0; default (None) :data:`REACH_CASES`, all 12.
    scales, order2_scales : sequence of float
        Forcing scales, 0 < s <= 10.
    down_scales : sequence of float
        Forcing scales below the smallest of ``scales`` (0 < s < min(scales)), computed only for the cases that fail
        there; () computes none.
    e1, r1 : float or None
        None: the paper's.
    n_gamma, n_gamma2 : int
        Speeds per span of the order-1 and order-2 curves, >= 1.
    order2_M : int, sequence of int or None
        The order-2 truncation: an integer 0 <= M; None, converged in M (M = 1, 2, ...); a sequence, converged over
        these levels only (:func:`beltvib.theory.multimode.continuation`'s ``M``).  The verdict allows for the last
        change in M beside the reference's (:func:`with_truncation`; undecided when it could cross the goal), as
        order 1's does.
    slope_tol : float
        An observed exponent of the peak error "agrees" with 2/3 within this (absolute), 0 < slope_tol < 1.

    Returns
    -------
    ReachTable
    """
    from ..model.parameters import FORCING_CONVENTIONS
    from ..solvers import harmonic_balance as hb
    from ..studies import goal
    from ..studies.validation import markdown_table
    from ..theory import multimode

    cases = [tuple(c) for c in (REACH_CASES if cases is None else cases)]
    for c in cases:
        _check_case(*c)
    scales, order2_scales = _check_scales("reach_scales", scales), _check_scales("order2_scales", order2_scales)
    down_scales = list(down_scales)
    if any(isinstance(v, (bool, str)) or not isinstance(v, numbers.Real) or not 0 < v < min(scales)
           for v in down_scales) or len(set(down_scales)) != len(down_scales):
        raise ValueError(f"down_scales = {down_scales!r} is not allowed; allowed: distinct forcing scales "
                         f"0 < s < min(reach_scales) = {min(scales):g}, or none")
    tol_ = check_real("slope_tol", slope_tol, "0 < slope_tol < 1")
    if not 0 < tol_ < 1:
        raise ValueError(f"slope_tol = {slope_tol!r} is not allowed; allowed: 0 < slope_tol < 1")
    check_mode_number(n_gamma, "n_gamma"), check_mode_number(n_gamma2, "n_gamma2")
    fixed2 = order2_M is not None and np.ndim(order2_M) == 0
    levels2 = None
    if fixed2:
        multimode.resonant_set(1, order2_M)
    else:
        try:
            levels2 = multimode.check_M_levels(order2_M)
        except ValueError as exc:
            raise ValueError(f"order2_{exc}") from None
    M2_text = (f"M = {order2_M}" if fixed2 else "M converged" if order2_M is None
               else f"M refined up to {levels2[-1]}")
    rows, best, peak1, folds1, skipped, stops, hb_levels, below = [], {}, {}, {}, [], {}, [], {}
    o2_down, o2_all, o2_levels, o2_words, o1_changes, refined, hb_refined = 0, {}, [], {}, [], [], []
    done_all = {}
    levels1 = multimode.check_M_levels(None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", hb.ContinuationWarning)
        for Ee, Ev, conv in cases:
            met2 = []

            def judge(s, up):
                p = scaled_params(Ee, Ev, conv, s, e1, r1)
                c0 = multimode.continuation(p, (0.2, 0.36), M=1, n_gamma=81)
                sm0 = goal.summary(c0)
                top = sm0["upper"] + 0.015 if np.isfinite(sm0["upper"]) else 0.37   # no upper fold below 0.36
                span = (round(sm0["lower"] - 0.01, 4), round(min(top, 0.37), 4))
                h = hb_reference(p, span)
                hb_levels.append((h.levels[-1], h.converged, h.last_change["peak"]))
                h_rule = h
                refine = lambda h_: _refine_next(p, span, h_)
                c1 = multimode.continuation(p, span, M=None, n_gamma=n_gamma)
                # the theory is known to within its last change in M (below M_RTOL where the levels agreed), the
                # reference within its last change in (N, H); where these leave the verdict undecided, the larger
                # part is refined further (decide)
                run1 = lambda M: multimode.continuation(p, span, M=M, n_gamma=n_gamma)
                c1, h, d1, v1, k1, r1_ = decide(c1, run1, h, levels1, refine=refine)
                refined.append((1, k1, r1_, v1.word, (Ee, Ev, conv, s), _open_text(d1, c1, h)))
                # order 2 at its scales, above them while it meets, below them on order 1's descent while it has
                # not met (the reference is there already)
                up2 = s > max(order2_scales) and met2 and met2[-1][0] < s and met2[-1][1] == "met"
                down2 = s < min(order2_scales) and met2 and not any(w == "met" for _, w in met2)
                v2, cells2 = None, ["not computed"] * 5
                if s in order2_scales or up2 or down2:
                    c2 = multimode.continuation(p, span, M=order2_M, order=2, n_gamma=n_gamma2)
                    if fixed2:   # at a fixed M the verdict is on that M
                        res = h.known_resolution()
                        d2 = goal.differences(c2, h.summary)
                        v2 = goal.goal_verdict(d2, res, clean=d2["n_folds"] <= h.n_folds)
                    else:        # as order 1
                        h_before = h
                        c2, h, d2, v2, k2, r2_ = decide(
                            c2, lambda M: multimode.continuation(p, span, M=M, order=2, n_gamma=n_gamma2),
                            h, levels2, refine=refine)
                        refined.append((2, k2, r2_, v2.word, (Ee, Ev, conv, s), _open_text(d2, c2, h)))
                        if h is not h_before:    # order 1 judged again against the finer reference (not refined)
                            c1, _, d1, v1, _, _ = decide(c1, run1, h, levels1, extra=0, hb_extra=0)
                    met2.append((s, v2.word))
                    if not fixed2:
                        o2_levels.append((c2.levels[-1], bool(c2.levels_agree), _largest_change(c2.last_change)))
                    m2 = (str(order2_M) if fixed2 else
                          str(c2.levels[-1]) + ("" if c2.levels_agree else " not converged"))
                    cells2 = [m2, f"{d2['peak']:+.2%}", f"{d2['lower']:+.5f}", f"{d2['upper']:+.5f}", v2.word]
                    o2_all[Ee, Ev, conv, s] = (d1["peak"], d2["peak"])
                if h is not h_rule:
                    hb_refined.append(((Ee, Ev, conv, s), h_rule.levels[-1], h.levels[-1]))
                ref = h.summary
                o1_changes.append(_largest_change(c1.last_change))
                d0 = goal.differences(c0, ref)
                peak1[Ee, Ev, conv, s] = d1["peak"]
                folds1[Ee, Ev, conv, s] = (abs(d1["lower"]) <= goal.GOAL["lower"]
                                           and abs(d1["upper"]) <= goal.GOAL["upper"])   # False for NaN
                cells = [f"{d1['peak']:+.2%}", f"{d1['lower']:+.5f}", f"{d1['upper']:+.5f}", v1.word,
                         f"{d0['peak']:+.2%}"] + cells2
                hb_cell = str(h.levels[-1]) + ("" if h.converged else " not converged") + (
                    "" if h is h_rule else f" (past {h_rule.levels[-1]})")
                row = dict(zip(REACH_HEADS, [f"{Ee:g}", f"{Ev:g}", conv, f"{s:g}", hb_cell,
                                             f"{ref['peak']:.6f}", f"{ref['lower']:.5f}", f"{ref['upper']:.5f}",
                                             str(c1.levels[-1]) + ("" if c1.levels_agree else " not converged")]
                               + cells))
                # going up, the walk goes on while either order meets; going down, until order 1 meets
                go_on = v1.word == "met" or (up and v2 is not None and v2.word == "met")
                return go_on, (row, v1.word)

            done = upward_until_failure(scales, lambda s: judge(s, up=True))
            s0 = min(scales)
            # order 1 fails at the smallest scale: its largest meeting scale lies below, computed from above
            down = ({} if not down_scales or done[s0][1][1] == "met"
                    else downward_until_met(down_scales, lambda s: judge(s, up=False)))
            below[Ee, Ev, conv] = list(down)
            done = {**down, **done}                       # ascending: every scale of the descent is below s0
            met2.sort()
            o2_down += sum(1 for s_, _ in met2 if s_ < min(order2_scales))
            rows += [row for _, (row, _) in done.values()]
            skipped += [(Ee, Ev, conv, s) for s in scales if s not in done]
            best[Ee, Ev, conv] = (largest_meeting(list(done), np.array([w == "met" for _, (_, w) in done.values()])),
                                  largest_meeting([s_ for s_, _ in met2], np.array([w == "met" for _, w in met2]))
                                  if met2 else float("nan"))
            # the first scale from below that does not meet the goal, and its word ("not met" or "undecided")
            stops[Ee, Ev, conv] = (next(((s_, w) for s_, (_, (_, w)) in done.items() if w != "met"), None),
                                   next(((s_, w) for s_, w in met2 if w != "met"), None))
            o2_words[Ee, Ev, conv] = list(met2)          # (scale, order-2 word), ascending
            done_all[Ee, Ev, conv] = done
    tables = {f"reach_table_{key}": markdown_table([{k: r[k] for k in REACH_HEADS[:4] + cols} for r in rows])
              for key, cols in (("hb", REACH_HEADS[4:8]), ("o1", REACH_HEADS[8:13]), ("o2", REACH_HEADS[14:]))}
    G = {}
    nonmono = []   # the order-1 peak error smaller at the largest computed scale than at a smaller one: not accuracy
    nonmono_cases = set()
    computed = {c: sorted((k[3] for k in peak1 if k[:3] == c), reverse=True) for c in cases}
    for Ee, Ev, conv in cases:
        sc = computed[Ee, Ev, conv]
        e = [abs(peak1[Ee, Ev, conv, s]) for s in sc]
        if len(e) > 1 and e[0] < max(e[1:]):
            nonmono_cases.add((Ee, Ev, conv))
            nonmono.append(f"Eₑ = {Ee:g}, Eᵥ = {Ev:g} ({conv}): {100 * e[0]:.2f} % at s = {sc[0]:g} against "
                           f"{100 * max(e[1:]):.2f} % at s = {sc[1 + int(np.argmax(e[1:]))]:g}")
    G["reach_nonmono"] = "; ".join(nonmono) if nonmono else "in none of the cases computed"
    # where order 1 fails at the smallest computed scale on the peak alone: the s^(2/3) law carried from there (an
    # estimate, only where nothing smaller was computed that meets)
    est = {}
    for (Ee, Ev, conv), (b1, _) in best.items():
        s_ = min(computed[Ee, Ev, conv])
        if not np.isfinite(b1) and folds1[Ee, Ev, conv, s_] \
                and stops[Ee, Ev, conv][0] is not None and stops[Ee, Ev, conv][0][1] == "not met":
            est[Ee, Ev, conv] = (s_, crossing_scale(s_, peak1[Ee, Ev, conv, s_], goal.GOAL["peak"], ORDER_SLOPES[1]))
    G["reach_o1_estimate"] = ("; ".join(f"{c[0]:g}/{c[1]:g} ({c[2]}) from s = {v[0]:g}: s ≈ {v[1]:.2g}"
                                        for c, v in est.items()) if est else "none")
    G["reach_o1_estimate_n"] = len(est)
    G["reach_o1_est_lo"], G["reach_o1_est_hi"] = ((min(v for _, v in est.values()), max(v for _, v in est.values()))
                                                  if est else (float("nan"), float("nan")))
    G["reach_o1_estimate_text"] = (
        "nowhere (every case meets the goal at a computed scale)"
        if not est else f"in {len(est)} case{'s' if len(est) > 1 else ''} not met down to the smallest computed "
        f"scale, the law s^(2/3) carried from there would put a {100 * goal.GOAL['peak']:g} % peak error at s ≈ "
        f"{min(v for _, v in est.values()):.2g} to {max(v for _, v in est.values()):.2g}: an extrapolation, not "
        f"computed ({G['reach_o1_estimate']})")
    G.update(law_check(cases, min(scales), below, peak1, best, goal.GOAL["peak"], tol_))
    G["reach_nonmono_n"] = len(nonmono)
    lines, best_rows, answers = [], [], {}
    undecided = lambda st: st is not None and st[1] == "undecided"
    for (Ee, Ev, conv), (b1, b2) in best.items():
        st1, st2 = stops[Ee, Ev, conv]
        s_lo = min(computed[Ee, Ev, conv])
        w1 = [(s_, w) for s_, (_, (_, w)) in sorted(done_all[Ee, Ev, conv].items())]
        t1 = answer_text(b1, w1) if np.isfinite(b1) else (
            f"not met at any computed scale (down to s = {s_lo:g}: peak {peak1[Ee, Ev, conv, s_lo]:+.2%}, folds "
            + ("within" if folds1[Ee, Ev, conv, s_lo] else "beyond") + " the goal)")
        t2 = answer_text(b2, o2_words[Ee, Ev, conv]) if np.isfinite(b2) else (
            "not met at any computed scale (s = " + ", ".join(
            f"{s_:g}" for s_ in sorted([s_ for s_, _ in o2_words[Ee, Ev, conv]] or order2_scales, reverse=True)) + ")")
        if undecided(st1) and not np.isfinite(b1):   # the resolution does not decide the first failure: say so
            t1 = f"undecided at s = {st1[0]:g}"
        if (Ee, Ev, conv) in nonmono_cases and np.isfinite(b1):   # its error smaller at a larger scale
            t1 += " (error not falling with s)"
        if undecided(st2) and not np.isfinite(b2):
            t2 = f"undecided at s = {st2[0]:g}"
        answers[Ee, Ev, conv] = (t1, t2)
        lines.append(f"Eₑ = {Ee:g}, Eᵥ = {Ev:g} ({conv}): order 1 {t1}; order 2 ({M2_text}) {t2}")
        best_rows.append({"Eₑ": f"{Ee:g}", "Eᵥ": f"{Ev:g}", "forcing": conv, "order 1: largest s": t1,
                          f"order 2 ({M2_text}): largest s": t2})
    G["reach_best"] = "; ".join(lines)
    tables["reach_best_table"] = markdown_table(best_rows)
    every_s = sorted(set(scales) | {s_ for v in below.values() for s_ in v}, reverse=True)
    n1 = {s_: sum(1 for b1, _ in best.values() if np.isfinite(b1) and b1 >= s_) for s_ in every_s}
    G["reach_n_cases"] = len(cases)
    G["reach_o1_met_counts"] = ", ".join(f"{n1[s_]} at s = {s_:g}" for s_ in every_s)
    G["reach_o1_never"] = sum(1 for c, (b1, _) in best.items() if not np.isfinite(b1) and not undecided(stops[c][0]))
    G["reach_o2_met_n"] = sum(1 for _, b2 in best.values() if np.isfinite(b2))
    G["reach_skipped_n"] = len(skipped)
    name = lambda c: f"{c[0]:g}/{c[1]:g} ({c[2]})"
    parts = []
    for s_ in every_s:
        at = [name(c) + (" (nothing larger computed)" if "nothing larger" in answers[c][0] else "")
              for c, (b1, _) in best.items() if b1 == s_]
        if at:
            parts.append(f"from s = {s_:g} down in " + ", ".join(at))
    never = [name(c) for c, (b1, _) in best.items() if not np.isfinite(b1) and not undecided(stops[c][0])]
    open_ = [name(c) for c, (b1, _) in best.items() if not np.isfinite(b1) and undecided(stops[c][0])]
    o2 = [name(c) + f" ({answers[c][1]})" for c, (_, b2) in best.items() if np.isfinite(b2)]
    o2_open = [name(c) for c, (_, b2) in best.items() if not np.isfinite(b2) and o2_words[c]
               and all(w == "undecided" for _, w in o2_words[c])]
    o2_never = [name(c) for c, (_, b2) in best.items() if not np.isfinite(b2) and o2_words[c]
                and name(c) not in o2_open]
    # an answer whose next computed scale up is undecided (not "not met"): the answer may be larger
    up_open = {i: [f"{name(c)} at s = {stops[c][i][0]:g}" for c, b in best.items()
                   if np.isfinite(b[i]) and undecided(stops[c][i])] for i in (0, 1)}
    G["reach_summary"] = ("order 1 (M converged) meets the goal " + ("; ".join(parts) if parts else "in no case")
                          + (f"; at no computed scale (down to s = {min(every_s):g}) in the other {len(never)}"
                             if parts and never else "")
                          + ("; undecided at the smallest scale in " + ", ".join(open_) if open_ else "")
                          + ("; undecided at the next scale up in " + ", ".join(up_open[0]) if up_open[0] else "")
                          + f" (Eₑ/Eᵥ, of {len(cases)} case{'s' if len(cases) > 1 else ''}); order 2 ({M2_text}) "
                          + "in "
                          + (", ".join(o2) if o2 else "none")
                          + ("; undecided at the next scale up in " + ", ".join(up_open[1]) if up_open[1] else "")
                          + ("; undecided at every computed scale in " + ", ".join(o2_open) if o2_open else "")
                          + ("; at no computed scale in " + ", ".join(o2_never) if o2_never else ""))
    G["reach_hb_level_rtol"] = hb.LEVEL_RTOL
    # how the references converged: the finest (N, H) any needed, the largest last change of the peak (relative)
    finest = max((lv for lv, _, _ in hb_levels), default=None)
    G["reach_hb_finest"] = str(finest) if finest is not None else "none"
    G["reach_hb_finest_note"] = (f"up to (N, H) = {finest}, the package's last level (a finer need would read not "
                                 "converged)" if finest == tuple(hb.LEVELS[-1])
                                 else f"up to (N, H) = {finest}, below the last of the package's levels "
                                 f"{tuple(hb.LEVELS[-1])}")
    G["reach_hb_last_max"] = max((ch for _, ok, ch in hb_levels if ok), default=float("nan"))
    n_open = sum(1 for _, ok, _ in hb_levels if not ok)
    G["reach_hb_converged"] = (f"all {len(hb_levels)} references converged" if not n_open else
                               f"{len(hb_levels) - n_open} of {len(hb_levels)} references converged, {n_open} not "
                               "(their verdicts undecided)")
    G["reach_o2_M"] = M2_text
    o1_levels = [int(r["order 1 M"].split()[0]) for r in rows]
    G["reach_o1_M_max"] = max(o1_levels) if o1_levels else 0
    G["reach_o2_levels"] = ("M = " + str(order2_M) if fixed2 else "M = 1, 2, ..." if order2_M is None
                            else "M = " + ", ".join(str(v) for v in levels2))
    G["reach_o2_scales"] = ", ".join(f"{s_:g}" for s_ in order2_scales)
    G["reach_o2_down_n"] = o2_down
    G["reach_o2_up_n"] = sum(1 for k in o2_all if k[3] > max(order2_scales))
    # every case-scale with both orders: order 2 against order 1 (M converged), by the peak error
    a1, a2 = ([v[i] for v in o2_all.values()] for i in (0, 1))
    closer = sum(1 for x, y in zip(a1, a2) if abs(y) < abs(x))
    G["reach_o2_closer_n"] = closer
    G["reach_o2_vs_o1"] = (
        "no case-scale computed with both orders" if not a1 else
        f"at the {len(a1)} case-scales with both orders, order 2's peak errs by {min(a2):+.2%} to {max(a2):+.2%}, "
        f"order 1's (M converged) by {min(a1):+.2%} to {max(a1):+.2%}; order 2 is the closer to HB at {closer} of "
        f"{len(a1)}")
    G["reach_o1_last_max"] = max(o1_changes, default=float("nan"))
    # verdicts left open by the resolution, refined further in HB or M (decide)
    tried = [r for r in refined if r[1] or r[2]]
    still = [r for r in refined if r[3] == "undecided"]
    n_hb = len({r[4] for r in tried if r[2]})
    G["reach_refined_text"] = (
        "no verdict was left open by the references' or the theories' last changes" if not tried else
        f"{len(tried)} verdict{'s' if len(tried) > 1 else ''} left open by these last changes (order 1: "
        f"{sum(1 for r in tried if r[0] == 1)}, order 2: {sum(1 for r in tried if r[0] == 2)}) refined further, "
        f"where the larger part lay: HB at {n_hb} case-scale{'' if n_hb == 1 else 's'} by up to {DECIDE_HB_EXTRA} "
        f"further levels ({', '.join(f'{name(c)} s = {c[3]:g} to {b}' for c, a, b in hb_refined) or 'none'}), M by "
        f"up to {DECIDE_EXTRA_LEVELS} further levels: {sum(1 for r in tried if r[3] != 'undecided')} decided, "
        f"{sum(1 for r in tried if r[3] == 'undecided')} still undecided")
    G["reach_undecided_text"] = (
        "none" if not still else "; ".join(
            f"order {r[0]} at {name(r[4])} s = {r[4][3]:g}: {r[5]}" + (
                f" (at the caps: {r[2]} further HB and {r[1]} further M levels)" if r[1] or r[2] else "")
            for r in still))
    if o2_levels:
        ok_M = [m for m, ok, _ in o2_levels if ok]
        n_ok = len(ok_M)
        G["reach_o2_M_needed"] = (f"order 2 converged in M at {n_ok} of {len(o2_levels)} case-scales"
                                  + ("" if not ok_M else ", with M = " + (f"{min(ok_M)}" if min(ok_M) == max(ok_M)
                                                                           else f"{min(ok_M)} to {max(ok_M)}"))
                                  + ("" if n_ok == len(o2_levels) else
                                     f"; at the other {len(o2_levels) - n_ok} the levels ran out at M = "
                                     f"{max(m for m, ok, _ in o2_levels if not ok)}"))
        G["reach_o2_last_max"] = max(ch for _, _, ch in o2_levels)
    else:
        G["reach_o2_M_needed"] = f"order 2 at the fixed truncation {M2_text}"
        G["reach_o2_last_max"] = float("nan")
    G["reach_scales_list"] = ", ".join(f"{s_:g}" for s_ in scales)
    G["reach_down_scales"] = ", ".join(f"{s_:g}" for s_ in sorted(down_scales, reverse=True)) or "none"
    G["reach_down_n"] = sum(1 for v in below.values() if v)
    G["reach_down_computed_n"] = sum(len(v) for v in below.values())
    every = [(a, b, c) for a in (400.0, 800.0, 1000.0) for b in (25.0, 50.0) for c in FORCING_CONVENTIONS]
    G["reach_left_out"] = ", ".join(f"{a:g}/{b:g} ({c})" for a, b, c in every
                                    if [a, b, c] not in [list(x) for x in cases]) or "none"
    return ReachTable(rows=rows, best=best, tables=tables, glue=G)
