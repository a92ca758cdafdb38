"""Harmonic balance converged by the package's rule, cheaply: the reference every chapter compares a theory with.

* :func:`hb_reference`: the levels (N, H) of :func:`beltvib.solvers.harmonic_balance.continuation` without levels,
  refined until the peak and both primary folds change by less than its relative criterion
  (:func:`beltvib.numerics.readout.converged_reference`); the first levels over the whole span, each finer one on
  windows around the coarser level's peak and folds (:func:`beltvib.studies.goal.local_level`), which narrow as
  the features settle (:func:`local_half_width`).
* :func:`refine_reference`: one further level, where a verdict needs a finer resolution than the last change.
* :class:`HBReference`: the read-out (peak, folds), the levels computed, the last change, and the resolution it
  gives a verdict.

Used by the reach of the consistent theory (:mod:`beltvib.studies.reach`) and by the harmonic-balance chapter
(:mod:`beltvib.studies.hb`).
"""
from __future__ import annotations

import numbers
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..model.parameters import BeltParameters, check_params, check_real
from ..model.problem import BeltProblem
from ..numerics import readout

__all__ = ["HBReference", "hb_reference", "refine_reference", "local_half_width", "LOCAL_MOVE_FACTOR",
           "LOCAL_MIN_HALF_WIDTH"]


#: :func:`hb_reference`: a local level's windows reach this many times the largest move of the peak's and the primary
#: folds' speeds between the two levels before it on each side of the features ...
LOCAL_MOVE_FACTOR = 4.0
#: ... and at least this far (at most :data:`beltvib.studies.goal.LOCAL_HALF_WIDTH`)
LOCAL_MIN_HALF_WIDTH = 1e-4


@dataclass(frozen=True)
class HBReference:
    """Converged harmonic balance on a span, read out (:func:`hb_reference`).

    Attributes
    ----------
    summary : {"peak", "lower", "upper"} of the finest level (:func:`beltvib.studies.goal.summary`)
    levels : the (N, H) computed, in order; last_change : the relative changes of the last two
    converged : the last two agreed by the criterion and every curve was complete
    n_folds : the folds of the finest level computed over the whole span (the finer ones cover windows only)
    local : per level, computed near the peak and the primary folds only
    half_widths : per level, the half width in gamma of its windows asked for (NaN: computed over the whole span)
    tail : the last two levels' (curve, summary, local), from which :func:`refine_reference` continues (not compared)
    """

    summary: dict
    levels: tuple
    last_change: dict
    converged: bool
    n_folds: int
    local: tuple
    half_widths: tuple = ()
    tail: tuple = field(default=(), repr=False, compare=False)

    def resolution(self) -> dict:
        """The reference's resolution for :func:`beltvib.studies.goal.goal_verdict`: the last change, the folds in
        gamma."""
        return {"peak": self.last_change["peak"], "lower": self.last_change["lower"] * self.summary["lower"],
                "upper": self.last_change["upper"] * self.summary["upper"]}

    def known_resolution(self) -> dict:
        """:meth:`resolution` where the reference converged; inf for every quantity where it did not (its resolution
        unknown: it decides no verdict on the numbers)."""
        from . import goal

        return self.resolution() if self.converged else {q: float("inf") for q in goal.QUANTITIES}


def _feature_speeds(curve, summary) -> np.ndarray:
    """The speeds of the peak (located, :func:`beltvib.numerics.readout.peak`) and of both primary folds."""
    return np.array([readout.peak(curve).gamma, summary["lower"], summary["upper"]], dtype=float)


def local_half_width(previous, last, factor: float = LOCAL_MOVE_FACTOR, minimum: float = LOCAL_MIN_HALF_WIDTH,
                     maximum: float | None = None) -> float:
    """The half width of the next local level's windows from how far the features moved between two levels.

    The peak and the primary folds converge in (N, H): where they moved by d (in gamma) from one level to the next,
    the next move is expected smaller, and :func:`beltvib.studies.goal.local_level` needs each feature a quarter of
    the half width inside its window.  ``factor`` d, within [``minimum``, ``maximum``], leaves room for a next move
    three times d; a window that does not hold its feature is widened, then the whole span computed (the same
    numbers, at a higher cost).

    Parameters
    ----------
    previous, last : array_like (3,)
        The speeds of the peak and both folds at two successive levels (:func:`hb_reference`).
    factor : float
        > 1.
    minimum, maximum : float
        0 < minimum <= maximum < 0.1; ``maximum`` None: :data:`beltvib.studies.goal.LOCAL_HALF_WIDTH`.

    Returns
    -------
    float
        ``maximum`` where a speed is missing (NaN) at either level.
    """
    from ..studies import goal

    hi = goal.LOCAL_HALF_WIDTH if maximum is None else check_real("maximum", maximum, "0 < maximum < 0.1")
    lo = check_real("minimum", minimum, "0 < minimum <= maximum")
    f = check_real("factor", factor, "factor > 1")
    if not 0 < hi < 0.1:
        raise ValueError(f"maximum = {maximum!r} is not allowed; allowed: 0 < maximum < 0.1")
    if not 0 < lo <= hi:
        raise ValueError(f"minimum = {minimum!r} is not allowed; allowed: 0 < minimum <= maximum = {hi!r}")
    if not f > 1:
        raise ValueError(f"factor = {factor!r} is not allowed; allowed: factor > 1")
    a, b = (np.asarray(v, dtype=float) if np.shape(v) == (3,) else None for v in (previous, last))
    for name, v, raw in (("previous", a, previous), ("last", b, last)):
        if v is None:
            raise ValueError(f"{name} = {raw!r} is not allowed; allowed: the three speeds (peak, lower, upper)")
    move = np.abs(b - a)
    if not np.all(np.isfinite(move)):
        return float(hi)
    return float(min(max(f * float(np.max(move)), lo), hi))


def _reference_span(gamma_span) -> tuple:
    """The span of an HB reference, checked: (lo, hi), 0 < lo < hi < 1."""
    span = tuple(check_real("gamma_span", g, "0 < lo < hi < 1") for g in np.ravel(np.asarray(gamma_span, dtype=object)))
    if len(span) != 2 or not 0 < span[0] < span[1] < 1:
        raise ValueError(f"gamma_span = {gamma_span!r} is not allowed; allowed: (lo, hi), 0 < lo < hi < 1")
    return span


def _local_options(predictor):
    """The continuation options of a local level (its predictor checked)."""
    from ..numerics.continuation import PREDICTORS, ContinuationOptions

    if not isinstance(predictor, str) or predictor not in PREDICTORS:
        raise ValueError(f"predictor = {predictor!r} is not allowed; allowed: one of {PREDICTORS}")
    return ContinuationOptions(predictor=predictor)


def _local_step(params, span, model, last, level, half_width, options) -> tuple:
    """One finer level on windows around the peak and the primary folds of the level ``last`` (curve, summary, local),
    seeded from it (:func:`beltvib.studies.goal.local_level`): the step of both :func:`hb_reference` and
    :func:`refine_reference`; returns its (curve, summary, local)."""
    from ..solvers import harmonic_balance as hb
    from ..studies import goal

    N, H = level
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", hb.ContinuationWarning)
        lv = goal.local_level(BeltProblem(params, model=model), span, last[0], last[1], N, H, half_width=half_width,
                              stability="none", options=options)
    return lv.curve, dict(lv.summary), bool(lv.local)


def hb_reference(params: BeltParameters, gamma_span, levels=None, rtol=None, whole: int = 2,
                 model: str = "full", half_width=None, predictor: str = "quadratic") -> HBReference:
    """Harmonic balance converged by the package's rule, the finer levels near the peak and the folds only.

    The levels and the criterion are those of :func:`beltvib.solvers.harmonic_balance.continuation` without levels
    (:data:`~beltvib.solvers.harmonic_balance.LEVELS`, relative changes of the peak and both primary folds below
    :data:`~beltvib.solvers.harmonic_balance.LEVEL_RTOL`, :func:`beltvib.numerics.readout.converged_reference`);
    the first ``whole`` levels are computed over the whole span, each finer one on windows around the coarser
    level's peak and folds, seeded from it (:func:`beltvib.studies.goal.local_level`, which falls back to the whole
    span where a window does not hold its feature).  The windows narrow as the features settle
    (:func:`local_half_width` of the two levels before).  The same numbers as the whole curves where the windows
    hold them, at a fraction of the cost on stiff belts (whose references need the finest levels, and whose finest
    levels need many continuation steps per unit of gamma).

    Parameters
    ----------
    params : BeltParameters
    gamma_span : (float, float)
        0 < lo < hi < 1.
    levels : sequence of (N, H), optional
        At least two; default the package's.
    rtol : float, optional
        0 < rtol < 0.1; default the package's.
    whole : int
        Levels computed over the whole span, >= 1.
    model : {"full", "quasi-static"}
    half_width : float, optional
        The windows' half width, 0 < half_width < 0.1, at every local level; default (None) :func:`local_half_width`
        (the first local level after a single whole one: :data:`beltvib.studies.goal.LOCAL_HALF_WIDTH`).
    predictor : {"quadratic", "euler"}
        The continuation's predictor on the windows (``ContinuationOptions.predictor``; the whole levels keep the
        package's default).  "quadratic" (default): the same states to the corrector's tolerance in fewer Newton
        iterations on the finely sampled windows (the located peak moves by about 1e-5 relative, a hundredth of
        the criterion; 15-30 % less CPU on the stiff belts' references).

    Returns
    -------
    HBReference
    """
    from ..solvers import harmonic_balance as hb
    from ..studies import goal

    check_params(params)
    span = _reference_span(gamma_span)
    levels = hb.LEVELS if levels is None else tuple(tuple(lv) for lv in levels)
    if len(levels) < 2 or any(len(lv) != 2 for lv in levels):
        raise ValueError(f"levels = {levels!r} is not allowed; allowed: at least two (N, H) pairs")
    tol = hb.LEVEL_RTOL if rtol is None else check_real("rtol", rtol, "0 < rtol < 0.1")
    if not 0 < tol < 0.1:
        raise ValueError(f"rtol = {rtol!r} is not allowed; allowed: 0 < rtol < 0.1")
    if isinstance(whole, bool) or not isinstance(whole, numbers.Integral) or whole < 1:
        raise ValueError(f"whole = {whole!r} is not allowed; allowed: an integer >= 1")
    if half_width is not None:
        hw_fixed = check_real("half_width", half_width, "0 < half_width < 0.1")
        if not 0 < hw_fixed < 0.1:
            raise ValueError(f"half_width = {half_width!r} is not allowed; allowed: 0 < half_width < 0.1")
    local_options = _local_options(predictor)
    done, widths = [], []

    def compute(level):
        N, H = level
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", hb.ContinuationWarning)
            if len(done) < whole:
                c = hb.continuation(BeltProblem(params, model=model), span, n_modes=N, harmonics=H, stability="none")
                done.append((c, goal.summary(c), False))
                widths.append(float("nan"))
            else:
                if half_width is not None:
                    hw = hw_fixed
                elif len(done) < 2:
                    hw = goal.LOCAL_HALF_WIDTH
                else:
                    hw = local_half_width(_feature_speeds(*done[-2][:2]), _feature_speeds(*done[-1][:2]))
                done.append(_local_step(params, span, model, done[-1], (N, H), hw, local_options))
                widths.append(float(hw))
        return done[-1]

    ref = readout.converged_reference(compute, levels, lambda r: r[1], {q: tol for q in goal.QUANTITIES})
    n_folds = readout.fold_pair([r for r in done if not r[2]][-1][0]).n_folds
    return HBReference(summary=dict(ref.value[1]), levels=tuple(ref.levels), last_change=dict(ref.last_change),
                       converged=bool(ref.converged and all(r[0].converged for r in done)), n_folds=int(n_folds),
                       local=tuple(r[2] for r in done), half_widths=tuple(widths), tail=tuple(done[-2:]))


def refine_reference(params: BeltParameters, gamma_span, reference: HBReference, level, model: str = "full",
                     predictor: str = "quadratic") -> HBReference:
    """A converged reference (:func:`hb_reference`) refined by one further level, its resolution that level's change.

    Where a goal verdict's margin lies within the reference's last change, one more level (N, H), computed on
    windows around the finest level's peak and folds and seeded from it (:func:`beltvib.studies.goal.local_level`,
    half width :func:`local_half_width` of the two finest levels), narrows the reference's resolution to the change
    between it and the finest: the levels :func:`hb_reference` computed are reused, not recomputed.

    Parameters
    ----------
    params : BeltParameters
        The case of ``reference``.
    gamma_span : (float, float)
        Its span, 0 < lo < hi < 1.
    reference : HBReference
        From :func:`hb_reference` or this function (its ``tail`` holds the two finest levels).
    level : (int, int)
        The next (N, H): N and H at least the finest level's, one of them larger, H odd >= 3.
    model : {"full", "quasi-static"}
    predictor : {"quadratic", "euler"}
        As for :func:`hb_reference`.

    Returns
    -------
    HBReference
        ``levels`` extended by ``level``, ``summary`` and ``last_change`` of the new finest level, ``converged`` as
        the reference's and the new curve complete.
    """
    check_params(params)
    span = _reference_span(gamma_span)
    if not isinstance(reference, HBReference) or len(reference.tail) != 2:
        raise ValueError(f"reference = {type(reference).__name__} is not allowed; allowed: an HBReference of "
                         "hb_reference or refine_reference (with its two finest levels)")
    if np.shape(level) != (2,) or any(isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Integral)
                                      for v in level):
        raise ValueError(f"level = {level!r} is not allowed; allowed: an (N, H) pair of integers")
    N, H = (int(v) for v in level)
    N0, H0 = (int(v) for v in reference.levels[-1])
    if H < 3 or H % 2 == 0 or N < N0 or H < H0 or (N, H) == (N0, H0):
        raise ValueError(f"level = {level!r} is not allowed; allowed: N >= {N0}, odd H >= max(3, {H0}), finer than "
                         f"the reference's finest {(N0, H0)}")
    options = _local_options(predictor)
    (c_prev, s_prev, _), (c_last, s_last, _) = reference.tail
    hw = local_half_width(_feature_speeds(c_prev, s_prev), _feature_speeds(c_last, s_last))
    new = _local_step(params, span, model, reference.tail[-1], (N, H), hw, options)
    curve, summary, local = new
    n_folds = reference.n_folds if local else readout.fold_pair(curve).n_folds
    return HBReference(summary=dict(summary), levels=tuple(reference.levels) + ((N, H),),
                       last_change=readout.changes(dict(summary), dict(s_last)),
                       converged=bool(reference.converged and curve.converged), n_folds=int(n_folds),
                       local=tuple(reference.local) + (bool(local),),
                       half_widths=tuple(reference.half_widths) + (float(hw),), tail=(reference.tail[-1], new))
