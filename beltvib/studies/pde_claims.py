"""The paper judged by the PDE: every figure and claim of section 4 in three columns, the paper, its single-mode
multiple-scales theory recomputed (:func:`beltvib.theory.response.response`) and the PDE (harmonic balance of the
Galerkin model, :func:`beltvib.solvers.harmonic_balance.continuation`), under both forcings.

* :func:`paper_by_the_pde`: the chapter's study (all curves, the Fig. 4 reductions, the jump speeds, the Fig. 2 and
  Fig. 3 checks, the claims of section 4), returned as a :class:`PaperByThePDE` with its tables and its glued values.
* :func:`holds_level_peak`: whether a refined backbone can be compared with its level curve like for like.
* :func:`reduction_tables`, :func:`levels_table`, :func:`references_table`, :func:`range_table`, :func:`jump_table`:
  the page's Markdown tables.

Every maximum and fold is read by :mod:`beltvib.numerics.readout`, every verdict word by ``readout.verdict``,
``share_verdict``, ``worst_verdict`` or ``judged`` from its numbers and tolerance, and the claims' words by
:mod:`beltvib.studies.pde_verdicts`.
"""
from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from .analysis import hb_states_at, largest_stable, resonance_speeds
from .damping import damping_step, reductions
from .projection import modal_amplitude, modal_branches, modal_coordinates, within
from .reference import hb_reference
from .validation import match_folds
from .pde_verdicts import (claim_word, ordered_claim, claim_from_words, reductions_sentence,
                           level_spread, reduction_spread, content_decay, monotone, two_regime_verdict, fold_claim,
                           stable_states_claim, reached_from_below, sweep_gap, fold_legs, ms_folds, fig2_structure)
from ..model.parameters import (FORCING_CONVENTIONS, BeltParameters, reject, check_gamma, check_mode_number,
                                check_nonnegative, check_positive)
from ..model.modes import omega
from ..model.printed import FIG4_REDUCTIONS_PCT
from ..numerics.readout import (as_branches, converged_reference, decided, fold_pair, folds as hb_folds, judged,
                                largest_at, peak, absolute_change, relative_change, share_verdict, sweeps, verdict,
                                worst_verdict)
from ..model.problem import BeltProblem
from ..numerics.continuation import ContinuationOptions
from ..solvers.harmonic_balance import LEVELS, ContinuationError, continuation
from ..theory.response import response

#: A branch that stops early is an error here (the claims need whole curves).
_RAISE = ContinuationOptions(on_failure="raise")

__all__ = ["PaperByThePDE", "PaperByThePDESettings", "paper_by_the_pde", "holds_level_peak", "reduction_tables",
           "step_table", "levels_table", "references_table", "range_table", "jump_table", "report_words"]

CONV = FORCING_CONVENTIONS


# ---------------------------------------------------------------------------------------------- the study
@dataclass(frozen=True)
class PaperByThePDE:
    """The chapter's results.

    Attributes
    ----------
    ms, hb, qs : dicts of curves: multiple scales and harmonic balance keyed by (E_e, forcing, E_v), the
        quasi-static harmonic balance by forcing
    tips : dict (E_e, forcing, E_v) -> :class:`beltvib.studies.reference.HBReference`, the damped tips converged by
        the package's rule (the cases of ``check_Ee`` x ``check_Ev``); ``tip_reads`` their read-out (the finest level's
        maxima and folds, and their changes from the level before)
    end_ref : dict forcing -> :class:`beltvib.numerics.readout.ConvergedReference` of Fig. 4's undamped backbone
    refs : dict (E_e, forcing) and ("qs", forcing) -> the refined undamped backbone of every reference
    convergence : dict of the content of the finest states per harmonic and mode (:func:`content_decay`)
    rows, range_rows, jump_rows : the tables of fig4_reductions.csv, fig4_reductions_range.csv, jump_speeds.csv
    step_rows : the table of fig4_damping_step.csv (the step from the lightest to the heaviest damping, per forcing)
    levels : dict of the columns of fig4_undamped_levels.csv
    glue : dict key -> value of the page's glued numbers and words
    markdown : dict key -> Markdown text glued as Markdown
    cpu : dict of the CPU seconds of the harmonic-balance curves
    settings : dict of the parameters the study ran with
    """

    ms: dict
    hb: dict
    tips: dict
    tip_reads: dict
    qs: dict
    end_ref: dict
    rows: list
    range_rows: list
    jump_rows: list
    levels: dict
    glue: dict = field(repr=False)
    markdown: dict = field(repr=False)
    cpu: dict = field(repr=False)
    settings: dict = field(repr=False)
    refs: dict = field(default_factory=dict, repr=False)
    convergence: dict = field(default_factory=dict, repr=False)
    step_rows: list = field(default_factory=list, repr=False)


def _check(Ee_values, Ev_damped, gamma_min, gamma_max, level, check_level, end_levels, end_span, gamma_max_values,
           paper_Ee, paper_reductions, tols, offres_speeds):
    check_gamma([gamma_min, gamma_max, *end_span, *gamma_max_values, *offres_speeds], "speeds")
    if not 0 < gamma_min < gamma_max or not all(gamma_min < g <= gamma_max for g in gamma_max_values):
        raise reject("gamma_max_values", repr(gamma_max_values), "gamma_min < g <= gamma_max")
    if not gamma_min <= end_span[0] < end_span[1] == gamma_max:
        raise reject("end_span", repr(end_span), "gamma_min <= lo < hi = gamma_max")
    for name, lev in (("level", level), ("check_level", check_level), *(("end_levels", v) for v in end_levels)):
        if len(lev) != 2:
            raise reject(name, repr(lev), "[N, H]")
        check_mode_number(lev[0], name), check_mode_number(lev[1], name)
    check_nonnegative("Ev_damped", Ev_damped)
    for name, v in tols.items():
        check_positive(name, v)
    if paper_Ee not in Ee_values or len(paper_reductions) != len(Ev_damped):
        raise reject("paper_Ee", repr(paper_Ee), "one of Ee_values, with one paper_reductions value per Ev_damped")


def _belt(Ee, Ev, conv):
    return BeltParameters(Ee=Ee, Ev=Ev, forcing_convention=conv)


def _pde_peak(curve, hi, lo, stable_only=False, quantity="alpha"):
    """The largest amplitude of a harmonic-balance curve within [lo, hi] (readout.peak of the cut curve)."""
    b = modal_branches(curve) if quantity == "alpha" else as_branches(curve)
    return peak(within(b, max(lo, b.span[0]), min(hi, b.span[1])), stable_only=stable_only)


def _ms_max(c, hi):
    """The largest single-mode amplitude alpha_1 over all roots up to hi (the paper's definition)."""
    return float(np.nanmax(c.amplitude[c.gamma <= hi + 1e-12]))


def _red(damped, ref):
    return 100.0 * (1.0 - damped / ref)                         # the paper's reduction (sec. 4)


def _primary_fold(curve, reference):
    """The fold of an undamped PDE curve paired with the speed ``reference`` (validation.match_folds among all the
    curve's folds; the others belong to super-harmonic resonances)."""
    return match_folds([reference], sorted(f.gamma for f in hb_folds(curve, stable="infer")))[0][0]


def _tip_levels(level, tip_levels):
    """The levels of the damped tips' refinement: ``tip_levels``, or by default ``level`` and then every level of
    :data:`beltvib.solvers.harmonic_balance.LEVELS` finer in both N and H."""
    if tip_levels is not None:
        return tuple(tuple(int(v) for v in lv) for lv in tip_levels)
    N, H = (int(v) for v in level)
    return ((N, H),) + tuple(lv for lv in LEVELS if lv[0] > N and lv[1] > H)


def _interior_peak(curve, lo, hi, quantity):
    """The largest amplitude of a (possibly local) curve within [lo, hi], which must lie inside one of its branches
    (a maximum at a branch's end is the edge of a window, not the tip: an error, never a number)."""
    b = modal_branches(curve) if quantity == "alpha" else as_branches(curve)
    cut = within(b, max(lo, b.span[0]), min(hi, b.span[1]))
    pk = peak(cut)
    idx = cut.indices(pk.branch) if pk.branch >= 0 else np.array([], int)
    if pk.at_end or idx.size < 3 or not idx[0] < pk.index < idx[-1]:
        raise ValueError(f"the {quantity} maximum of a damped tip at gamma = {pk.gamma!r} is not allowed; allowed: a "
                         "maximum inside a branch computed (not at the edge of a window)")
    return pk


def _tip_read(ref, lo, hi) -> dict:
    """The read-out of a damped tip converged by the package's rule (:func:`beltvib.studies.reference.hb_reference`):
    the largest alpha_1 and midspan amplitude and the primary folds at its finest level, and their changes from the
    level before (relative for the maxima, in gamma for the folds): the resolution a verdict resting on them has."""
    (c_prev, s_prev, _), (c_last, s_last, _) = ref.tail
    a, a_prev = (_interior_peak(c, lo, hi, "alpha") for c in (c_last, c_prev))
    m, m_prev = (_interior_peak(c, lo, hi, "midspan") for c in (c_last, c_prev))
    return dict(alpha=a, alpha_change=relative_change(a.value, a_prev.value), midspan=m,
                midspan_change=relative_change(m.value, m_prev.value), lower=float(s_last["lower"]),
                upper=float(s_last["upper"]), lower_shift=absolute_change(s_last["lower"], s_prev["lower"]),
                upper_shift=absolute_change(s_last["upper"], s_prev["upper"]), level=tuple(ref.levels[-1]),
                converged=bool(ref.converged))


def _refine_backbone(level_curve, problem, end_span, end_levels, convergence_tol, gamma_max_values=()):
    """An undamped backbone over end_span at each of end_levels, each seeded by the previous level's state at
    end_span[0] (the first by the state of ``level_curve`` there nearest the slowest point of the stretch of its
    branch, in the span, that holds its largest alpha_1: the branch of the reference); a level whose seed does not
    converge ends the study (None: its read-out is NaN). Each level's summary holds the largest alpha_1 over the span
    ("alpha"), alpha_1 at its end ("alpha_at_end"), over [end_span[0], g] for each g of gamma_max_values
    ("alpha_to_<g>") and the content of the last harmonic balanced at the span's end ("tail", :func:`content_decay`)."""
    g, a = np.asarray(level_curve.gamma), modal_amplitude(level_curve)
    inside = (g >= end_span[0]) & (g <= end_span[1])
    top = int(np.argmax(np.where(inside, a, -np.inf)))
    br = np.asarray(level_curve.branch)
    lo = hi = top                                                 # the stretch of its branch in the span holding it
    while lo > 0 and inside[lo - 1] and br[lo - 1] == br[top]:
        lo -= 1
    while hi < g.size - 1 and inside[hi + 1] and br[hi + 1] == br[top]:
        hi += 1
    i0 = lo + int(np.argmin(g[lo:hi + 1]))
    near = level_curve.coefficients[i0]
    # the state at end_span[0] nearest that point (Newton at exactly that speed)
    first = min(hb_states_at(level_curve, end_span[0]), key=lambda st: float(np.abs(st.coefficients - near).max()),
                default=None)
    g0, first = (end_span[0], first.coefficients) if first is not None else (float(g[i0]), near)
    seed = [first]

    def compute(lev):
        c = None
        for x in [x for x in (seed[0], first) if x is not None]:  # the previous level's state, else the first level's
            try:
                c = continuation(problem, tuple(end_span), n_modes=lev[0], harmonics=lev[1], stability="none",
                                 seed_states=[(end_span[0] if x is not first else g0, x)], options=_RAISE)
                break
            except ContinuationError:
                continue
        if c is None:
            seed[0] = None
            return None
        seed[0] = c.coefficients[int(np.argmin(np.abs(c.gamma - end_span[0])))]
        return c

    cuts = [g for g in gamma_max_values if end_span[0] < g < end_span[1]]

    def summarize(c):
        if c is None:
            return {"alpha": float("nan"), "alpha_at_end": float("nan"), "midspan": float("nan"),
                    "gamma": float("nan"), "tail": float("nan"), **{f"alpha_to_{g:g}": float("nan") for g in cuts}}
        b = modal_branches(c)
        pk = peak(b)
        at_end = max(hb_states_at(c, end_span[1]), key=lambda s: s.midspan_amplitude, default=None)
        return {"alpha": pk.value, "alpha_at_end": largest_at(b, end_span[1]), "midspan": peak(c).value,
                "gamma": pk.gamma,
                "tail": float(content_decay(at_end.coefficients)[-1]) if at_end is not None else float("nan"),
                **{f"alpha_to_{g:g}": peak(within(b, end_span[0], g)).value for g in cuts}}

    return converged_reference(compute, [tuple(v) for v in end_levels], summarize, {"alpha": convergence_tol},
                               stop=False)


def holds_level_peak(ref, level_peak, level, end_span, tol) -> bool:
    """Whether a refined backbone holds the maximum of its level curve, so that its levels can be compared with it
    like for like: the maximum lies in the refined span and, where the first refined level is the curve's own, the
    two agree within ``tol`` (relative; else the refinement followed another branch and its levels say nothing of
    this maximum).

    Parameters
    ----------
    ref : ConvergedReference (``levels``, ``summaries`` with "alpha")
    level_peak : beltvib.numerics.readout.Peak, the level curve's maximum
    level : (int, int), the level curve's (N, H)
    end_span : (float, float), the refined span
    tol : float > 0

    Returns
    -------
    bool
    """
    check_positive("tol", tol)
    if not level_peak.gamma >= end_span[0]:
        return False
    first = dict(zip(ref.levels, ref.summaries)).get(tuple(level))
    return first is None or relative_change(first["alpha"], level_peak.value) < tol


def _last_change(ref):
    """The relative change of alpha between the last two levels that have a value (NaN if fewer than two)."""
    vals = [sm["alpha"] for sm in ref.summaries if np.isfinite(sm["alpha"])]
    return relative_change(vals[-1], vals[-2]) if len(vals) > 1 else float("nan")


@dataclass(frozen=True)
class PaperByThePDESettings:
    """The parameters of the chapter "The paper judged by the PDE" (its parameters cell), checked on construction
    (``ValueError`` naming the parameter, its value and the allowed range).

    Parameters
    ----------
    Ee_values : list of float
        E_e of Figs. 4-6 (``paper_Ee`` among them: Fig. 4, Floquet stability; the others inferred).
    Ev_damped : list of float
        The damped E_v >= 0 (E_v = 0 is the undamped reference).
    gamma_min, gamma_max : float
        The speed range, 0 < gamma_min < gamma_max < 1.
    n_gamma_ms : int
        Speeds of the multiple-scales curves.
    level, check_level : (int, int)
        (N, H) of every harmonic-balance curve, and of Fig. 2's undamped primary hysteresis checked one level up.
    check_Ev, check_Ee : list of float
        The belts whose damped tips are converged by the package's rule (:func:`beltvib.studies.reference.hb_reference`
        on [tip_lo, upper fold + tip_margin], relative criterion ``convergence_tol``); the others' maxima are read at
        ``level`` and count as never refined.
    tip_levels : list of (int, int), optional
        The levels of that refinement, at least two; default ``level`` and every finer one of
        :data:`beltvib.solvers.harmonic_balance.LEVELS`.
    end_levels, end_span : list of (int, int), (float, float)
        The levels of Fig. 4's refined undamped backbone and its span (gamma_min <= lo < hi = gamma_max).
    tip_lo, tip_margin : float
        The refined tips span [tip_lo, upper fold + tip_margin] (tip_margin > 0).
    gamma_max_values : list of float
        Ends of the range for the reductions' dependence on it (gamma_min < g <= gamma_max).
    paper_Ee, paper_reductions : float, list of float
        Fig. 4 (one of ``Ee_values``) and the reductions (%) its paper states, one per ``Ev_damped`` (compared
        with, never computed).
    reduction_tol_pp, peak_tol, fold_tol, convergence_tol : float
        Tolerances (percentage points; relative; in gamma; relative change between levels), all > 0.
    offres_speeds : list of float
        Non-resonant speeds of the Fig. 3 comparison.
    """
    Ee_values: list = (400.0, 800.0, 1000.0)
    Ev_damped: list = (25.0, 50.0)
    gamma_min: float = 0.1
    gamma_max: float = 0.4
    n_gamma_ms: int = 3001
    level: tuple = (12, 7)
    check_level: tuple = (16, 9)
    check_Ev: list = (25.0, 50.0)
    check_Ee: list = (400.0, 800.0, 1000.0)
    tip_levels: list = None
    end_levels: list = ((12, 7), (16, 9))
    end_span: tuple = (0.26, 0.4)
    tip_lo: float = 0.2
    tip_margin: float = 0.02
    gamma_max_values: list = (0.3, 0.35, 0.38, 0.4)
    paper_Ee: float = 400.0
    paper_reductions: list = FIG4_REDUCTIONS_PCT
    reduction_tol_pp: float = 1.5
    peak_tol: float = 0.01
    fold_tol: float = 0.002
    convergence_tol: float = 1e-3
    offres_speeds: list = (0.1, 0.12)

    def __post_init__(self):
        check_gamma(self.tip_lo, "tip_lo")
        check_mode_number(self.n_gamma_ms, "n_gamma_ms")
        check_nonnegative("check_Ev", list(self.check_Ev))
        check_nonnegative("check_Ee", list(self.check_Ee))
        if self.tip_levels is not None:
            if len(self.tip_levels) < 2 or any(np.shape(lv) != (2,) for lv in self.tip_levels):
                raise reject("tip_levels", repr(self.tip_levels), "None or at least two (N, H) pairs")
            for lv in self.tip_levels:
                check_mode_number(lv[0], "tip_levels"), check_mode_number(lv[1], "tip_levels")
        _check(self.Ee_values, self.Ev_damped, self.gamma_min, self.gamma_max, self.level, self.check_level,
               self.end_levels, self.end_span, self.gamma_max_values, self.paper_Ee, self.paper_reductions,
               self.tols(), self.offres_speeds)

    def tols(self) -> dict:
        """{name: value} of the tolerances (and ``tip_margin``), each > 0."""
        return dict(reduction_tol_pp=self.reduction_tol_pp, peak_tol=self.peak_tol, fold_tol=self.fold_tol,
                    convergence_tol=self.convergence_tol, tip_margin=self.tip_margin)


def paper_by_the_pde(settings: PaperByThePDESettings) -> PaperByThePDE:
    """The chapter "The paper judged by the PDE": Figs. 2-6 and the claims of section 4 by the paper's own theory
    and by the PDE, under both forcings.

    Parameters
    ----------
    settings : PaperByThePDESettings
        The chapter's parameters.

    Returns
    -------
    PaperByThePDE
    """
    if not isinstance(settings, PaperByThePDESettings):
        raise reject("settings", repr(type(settings).__name__), "a PaperByThePDESettings")
    s = settings
    Ee_values, Ev_damped, gamma_min, gamma_max, n_gamma_ms = (s.Ee_values, s.Ev_damped, s.gamma_min, s.gamma_max,
                                                              s.n_gamma_ms)
    level, check_level, check_Ev, check_Ee, end_levels = s.level, s.check_level, s.check_Ev, s.check_Ee, s.end_levels
    end_span, tip_lo, tip_margin, gamma_max_values = s.end_span, s.tip_lo, s.tip_margin, s.gamma_max_values
    paper_Ee, paper_reductions, reduction_tol_pp, peak_tol = (s.paper_Ee, s.paper_reductions, s.reduction_tol_pp,
                                                              s.peak_tol)
    fold_tol, convergence_tol, offres_speeds = s.fold_tol, s.convergence_tol, s.offres_speeds
    t_start = time.process_time()
    paper = dict(zip(map(float, Ev_damped), map(float, paper_reductions)))
    Ev_all = [0.0] + [float(v) for v in Ev_damped]
    span = (gamma_min, gamma_max)
    G, M = {}, {}
    G["pde_N"], G["pde_H"] = int(level[0]), int(level[1])
    G["pde_check_N"], G["pde_check_H"] = int(check_level[0]), int(check_level[1])
    G["pde_check_list"] = (" and ".join(f"Eₑ = {Ee:g}" for Ee in check_Ee) + " (Eᵥ = "
                           + ", ".join(f"{v:g}" for v in check_Ev) + ")")

    # the curves
    gamma_ms = np.linspace(gamma_min, gamma_max, n_gamma_ms)
    G["pde_n_gamma_ms"] = int(n_gamma_ms)
    ms = {(Ee, conv, Ev): response(_belt(Ee, Ev, conv), gamma_ms) for Ee in Ee_values for conv in CONV for Ev in Ev_all}
    hb, cpu = {}, {}
    for Ee in Ee_values:
        for conv in CONV:
            for Ev in Ev_all:
                t0 = time.process_time()
                stab = "floquet" if Ee == paper_Ee else "none"      # Figs. 5-6: stability inferred from the folds
                hb[Ee, conv, Ev] = continuation(_belt(Ee, Ev, conv), span, n_modes=level[0], harmonics=level[1],
                                                stability=stab, options=_RAISE)
                cpu["level", Ee, conv, Ev] = time.process_time() - t0
    # the fold pair of the primary resonance on [tip_lo, gamma_max], stability inferred on that part of the curve (a
    # super-harmonic loop near gamma = 0.15 would mislead the inference on the whole curve)
    pairs = {key: fold_pair(within(c, tip_lo, gamma_max, stable="infer")) for key, c in hb.items() if key[2] > 0}
    # the damped tips of check_Ee x check_Ev converged by the package's rule, the finer levels on windows around the
    # peak and the folds: every damped maximum and fold a verdict rests on is read there, its resolution its change
    # from the level before (the other cases are read at level, never refined)
    tip_lv = _tip_levels(level, s.tip_levels)
    tips, tip_reads = {}, {}
    for (Ee, conv, Ev), fp in pairs.items():
        if Ev in check_Ev and Ee in check_Ee:
            t0 = time.process_time()
            hi = min(gamma_max, fp.upper + tip_margin) if np.isfinite(fp.upper) else gamma_max
            tips[Ee, conv, Ev] = hb_reference(_belt(Ee, Ev, conv), (tip_lo, hi), levels=tip_lv, rtol=convergence_tol,
                                              whole=1)
            tip_reads[Ee, conv, Ev] = _tip_read(tips[Ee, conv, Ev], tip_lo, hi)
            cpu["tip", Ee, conv, Ev] = time.process_time() - t0
    # every undamped reference refined over end_span through end_levels (the maxima sit at its end), each level
    # seeded by the previous one; Fig. 4's with the cuts of gamma_max_values
    refs = {}
    for Ee in Ee_values:
        for conv in CONV:
            t0 = time.process_time()
            refs[Ee, conv] = _refine_backbone(hb[Ee, conv, 0.0], _belt(Ee, 0.0, conv), end_span, end_levels,
                                              convergence_tol, gamma_max_values if Ee == paper_Ee else ())
            cpu["end", Ee, conv] = time.process_time() - t0
    end_ref = {conv: refs[paper_Ee, conv] for conv in CONV}
    end = {conv: dict(zip(end_ref[conv].levels, end_ref[conv].summaries)) for conv in CONV}
    finest = {conv: max((lev for lev, sm in end[conv].items() if np.isfinite(sm["alpha"])), key=lambda v: v[0])
              for conv in CONV}
    end_level = min(finest.values(), key=lambda v: v[0])          # the finest level both forcings reached
    G["pde_end_N"], G["pde_end_H"] = int(end_level[0]), int(end_level[1])
    G["pde_gamma_omega2"] = float(resonance_speeds(BeltParameters.R1_PAPER, 1, 2))

    def pde_peak(curve, hi=gamma_max, stable_only=False, lo=gamma_min, quantity="alpha"):
        return _pde_peak(curve, hi, lo, stable_only=stable_only, quantity=quantity)

    def ms_max(c, hi=gamma_max):
        return _ms_max(c, hi)

    # a damped maximum (alpha_1, midspan): the converged tip's, its resolution its last change (relative); at level
    # with an infinite resolution where not refined
    def damped_peak(k, quantity="alpha"):
        return tip_reads[k][quantity] if k in tip_reads else pde_peak(hb[k], quantity=quantity)

    res_case = {k: tip_reads[k]["alpha_change"] if k in tip_reads else float("inf") for k in pairs}
    res_mid_case = {k: tip_reads[k]["midspan_change"] if k in tip_reads else float("inf") for k in pairs}
    resolution = max(res_case[k] for k in tips)
    res_mid = max(res_mid_case[k] for k in tips)
    # how far the maxima at level lie from the converged tips, and the levels the rule stopped at
    move = {k: relative_change(tip_reads[k]["alpha"].value, pde_peak(hb[k]).value) for k in tips}
    G["pde_tip_move"] = 100 * max(abs(v) for v in move.values())
    G["pde_tip_move_400"] = 100 * max((abs(v) for k, v in move.items() if k[0] == paper_Ee), default=float("nan"))
    G["pde_tip_move_mid"] = 100 * max(abs(relative_change(tip_reads[k]["midspan"].value,
                                                          pde_peak(hb[k], quantity="midspan").value)) for k in tips)
    tip_fin = sorted({r["level"] for r in tip_reads.values()})
    G["pde_tip_levels"] = (f"({tip_fin[0][0]}, {tip_fin[0][1]})" if len(tip_fin) == 1 else
                           f"({tip_fin[0][0]}, {tip_fin[0][1]}) to ({tip_fin[-1][0]}, {tip_fin[-1][1]})")
    G["pde_tip_n_converged"] = f"{sum(r['converged'] for r in tip_reads.values())} of {len(tip_reads)}"
    G["pde_tip_rtol"] = float(convergence_tol)

    def u_levels(Ee, conv, quantity="alpha"):
        """The undamped maximum at the level curve, then at each level of its refinement (NaN where the level curve's
        maximum lies below the refined span: not comparable)."""
        pk = pde_peak(hb[Ee, conv, 0.0])
        lv = [sm[quantity] for sm in refs[Ee, conv].summaries]
        return np.array([pk.value] + (lv if holds_level_peak(refs[Ee, conv], pk, level, end_span, convergence_tol)
                                      else [float("nan")] * len(lv)))

    # Fig. 4: the maximum-amplitude reductions
    rows = []
    for conv in CONV:
        u = hb[paper_Ee, conv, 0.0]
        pu, pu_st = pde_peak(u), pde_peak(u, stable_only=True)
        pu_end = end[conv][end_level]
        pu_mid = pde_peak(u, quantity="midspan")
        ms_ref = ms_max(ms[paper_Ee, conv, 0.0])
        ms_ref_stable = largest_stable(ms[paper_Ee, conv, 0.0])[0]
        for Ev in Ev_damped:
            d, kd = hb[paper_Ee, conv, Ev], (paper_Ee, conv, Ev)
            pd, pd_mid = damped_peak(kd), damped_peak(kd, "midspan")
            lv_d = tip_reads[kd]["level"] if kd in tip_reads else tuple(level)
            r_ms = reductions(_belt(paper_Ee, 0.0, conv), [0.0, Ev], gamma_ms)[0]
            r = dict(convention=conv, Ev=Ev, paper_pct=paper[Ev], ms_pct=r_ms,
                     ms_pct_all_states=_red(ms_max(ms[paper_Ee, conv, Ev]), ms_ref),
                     pde_pct=_red(pd.value, pu.value), pde_end_pct=_red(pd.value, pu_end["alpha"]),
                     pde_midspan_pct=_red(pd_mid.value, pu_mid.value), pde_stable_pct=_red(pd.value, pu_st.value),
                     ref_alpha=pu.value, ref_gamma=pu.gamma, ref_at_end=pu.at_end, ref_end_alpha=pu_end["alpha"],
                     ref_end_gamma=pu_end["gamma"], ref_stable_alpha=pu_st.value, ref_stable_gamma=pu_st.gamma,
                     damped_alpha=pd.value, damped_gamma=pd.gamma, damped_stable=pde_peak(d, stable_only=True).value,
                     damped_last_change=res_case[kd], damped_N=int(lv_d[0]), damped_H=int(lv_d[1]),
                     ms_ref_alpha=ms_ref, ms_ref_stable_alpha=ms_ref_stable,
                     ms_damped_alpha=ms_max(ms[paper_Ee, conv, Ev]))
            # the reduction with the undamped reference of every level computed: its range over the levels, not
            # converged; the verdict is decided only where its margin exceeds that spread (readout.decided)
            by_level = [_red(pd.value, sm["alpha"]) for sm in end[conv].values() if np.isfinite(sm["alpha"])]
            r["pde_lo_pct"], r["pde_hi_pct"] = min(by_level + [r["pde_pct"]]), max(by_level + [r["pde_pct"]])
            r["pde_spread_pp"] = reduction_spread(by_level + [r["pde_pct"]], res_case[kd])
            r["ms_verdict"] = verdict(r_ms, paper[Ev], reduction_tol_pp, relative=False, words="reproduction")
            r["pde_verdict"] = judged(r["pde_end_pct"], paper[Ev], reduction_tol_pp, r["pde_spread_pp"])
            r["pde_decided"] = r["pde_verdict"] != "undecided"
            rows.append(r)
    for r in rows:
        t = f"{r['convention']}_{r['Ev']:g}"
        for k in ("ms_pct", "pde_pct", "pde_end_pct", "pde_midspan_pct", "pde_stable_pct", "pde_spread_pp",
                  "pde_lo_pct", "pde_hi_pct", "damped_alpha", "damped_gamma", "ms_damped_alpha",
                  "damped_last_change"):
            G[f"pde_{k}_{t}"] = float(r[k])
        G[f"pde_verdict_{t}"] = r["pde_verdict"]
        G[f"pde_ms_verdict_{t}"] = r["ms_verdict"]
    for conv in CONV:
        r = next(r for r in rows if r["convention"] == conv)
        for k in ("ref_alpha", "ref_gamma", "ref_end_alpha", "ref_end_gamma", "ref_stable_alpha", "ref_stable_gamma",
                  "ms_ref_alpha"):
            G[f"pde_{k}_{conv}"] = float(r[k])
        G[f"pde_ref_where_{conv}"] = ("at the end of the range" if r["ref_at_end"] else
                                      f"inside the range (γ = {r['ref_gamma']:.4f})")
        G[f"pde_ref_change_{conv}"] = 100 * (r["ref_end_alpha"] / r["ref_alpha"] - 1)
        G[f"pde_ref_ms_ratio_end_{conv}"] = r["ref_end_alpha"] / r["ms_ref_alpha"]
        last = _last_change(end_ref[conv])
        G[f"pde_ref_last_change_{conv}"] = 100 * last
        G[f"pde_ref_converged_{conv}"] = verdict(last, 0.0, convergence_tol, relative=False, words="convergence")
        G[f"pde_ref_finest_{conv}"] = f"({finest[conv][0]}, {finest[conv][1]})"
        G[f"pde_ref_ratio_{conv}"] = r["ref_alpha"] / r["ms_ref_alpha"]
        # where a slow sweep up leaves the undamped backbone (its first jump, over the Floquet verdict), and how
        # unstable the reference state is
        up_sweep = sweeps(modal_branches(hb[paper_Ee, conv, 0.0]))[0]
        G[f"pde_leave_{conv}"] = float(up_sweep.jumps[0].gamma) if up_sweep.jumps else float("nan")
        G[f"pde_ref_floquet_{conv}"] = float(hb[paper_Ee, conv, 0.0].floquet_max[
            pde_peak(hb[paper_Ee, conv, 0.0]).index])
    # the step from the lightest to the heaviest damping that the paper's two reductions imply: the undamped
    # reference cancels, so the PDE judges it by its converged damped maxima alone (damping.damping_step)
    step_rows = []
    if len(Ev_damped) > 1:
        Ev_a, Ev_b = Ev_damped[0], Ev_damped[-1]
        paper_step = damping_step(100.0 - paper[Ev_a], 100.0 - paper[Ev_b])[0]
        G["pde_step_paper"] = paper_step
        for conv in CONV:
            ra, rb = (next(r for r in rows if r["convention"] == conv and r["Ev"] == Ev) for Ev in (Ev_a, Ev_b))
            ms_step = damping_step(100.0 - ra["ms_pct"], 100.0 - rb["ms_pct"])[0]
            pde_step, pde_sp = damping_step(ra["damped_alpha"], rb["damped_alpha"],
                                            (res_case[paper_Ee, conv, Ev_a], res_case[paper_Ee, conv, Ev_b]))
            step_rows.append(dict(convention=conv, Ev_lighter=Ev_a, Ev_heavier=Ev_b, paper_pct=paper_step,
                                  ms_pct=ms_step, pde_pct=pde_step, pde_spread_pp=pde_sp,
                                  ms_verdict=verdict(ms_step, paper_step, reduction_tol_pp, relative=False,
                                                     words="reproduction"),
                                  pde_verdict=judged(pde_step, paper_step, reduction_tol_pp, pde_sp)))
            for k in ("ms_pct", "pde_pct", "pde_spread_pp", "ms_verdict", "pde_verdict"):
                G[f"pde_step_{k}_{conv}"] = step_rows[-1][k]
        # the PDE's step against the theory's, each case decided beyond the PDE's spread (the theory's is exact)
        sides = {("less" if r["pde_pct"] < r["ms_pct"] else "more") if decided(r["pde_pct"] - r["ms_pct"], 0.0,
                                                                               r["pde_spread_pp"]) else "undecided"
                 for r in step_rows}
        G["pde_step_side"] = (f"{sides.pop()} than" if len(sides) == 1 and "undecided" not in sides else
                              "not consistently more or less than")
    G["pde_fig4_sentence"] = reductions_sentence({(r["convention"], r["Ev"]): r["pde_verdict"] for r in rows},
                                                 paper)
    G["pde_max_spread"] = max(r["pde_spread_pp"] for r in rows)
    G["pde_min_spread"] = min(r["pde_spread_pp"] for r in rows)
    G["pde_min_margin"] = min(abs(r["pde_end_pct"] - r["paper_pct"]) - reduction_tol_pp for r in rows)
    G["pde_stable_min"] = min(r["pde_stable_pct"] for r in rows)
    G["pde_stable_max"] = max(r["pde_stable_pct"] for r in rows)
    G["pde_n_decided"] = f"{sum(r['pde_decided'] for r in rows)} of {len(rows)}"
    G["pde_reduction_tol"] = float(reduction_tol_pp)
    G["pde_paper_25"] = paper[Ev_damped[0]]
    G["pde_paper_50"] = paper[Ev_damped[-1]]
    G["pde_all_ms_stable_same"] = ("the same" if all(abs(r["ms_pct"] - r["ms_pct_all_states"]) < 1e-9 for r in rows)
                                   else "not the same")
    lev_list = end_ref[CONV[0]].levels
    levels = {"N": [lev[0] for lev in lev_list], "H": [lev[1] for lev in lev_list],
              **{f"alpha_{conv}": [end[conv].get(lev, {"alpha": float("nan")})["alpha"] for lev in lev_list]
                 for conv in CONV}}

    # the reductions against the end of the range
    range_rows = []
    for conv in CONV:
        for gm in gamma_max_values:
            g_grid = gamma_ms[gamma_ms <= gm + 1e-12]
            r_ms = reductions(_belt(paper_Ee, 0.0, conv), Ev_all, g_grid)
            u = pde_peak(hb[paper_Ee, conv, 0.0], hi=gm)
            # the converged tip where it lies within the range, else the level curve's largest amplitude up to gm
            # (a maximum at the cut, never refined)
            in_range = {Ev: damped_peak((paper_Ee, conv, Ev)).gamma <= gm for Ev in Ev_damped}
            d_gm = [damped_peak((paper_Ee, conv, Ev)).value if in_range[Ev] else
                    pde_peak(hb[paper_Ee, conv, Ev], hi=gm).value for Ev in Ev_damped]
            res_gm = {Ev: res_case[paper_Ee, conv, Ev] if in_range[Ev] else float("inf") for Ev in Ev_damped}
            r_pde = [_red(d, u.value) for d in d_gm]
            # the same reductions with the refined backbones' maxima over [end_span[0], gm] (comparable where the
            # level curve's maximum lies in that span; else the reference's spread is unknown)
            key = "alpha" if gm == gamma_max else f"alpha_to_{gm:g}"
            ref_vals = [sm[key] for sm in end[conv].values()] if u.gamma >= end_span[0] else []
            by_lev = [[_red(d, a) for a in ref_vals if np.isfinite(a)] + [r] for d, r in zip(d_gm, r_pde)]
            spread = [reduction_spread(v, res_gm[Ev]) for v, Ev in zip(by_lev, Ev_damped)]
            range_rows.append(dict(convention=conv, gamma_max=gm, ref_alpha=u.value, ref_gamma=u.gamma,
                                   **{f"ms_pct_Ev{Ev:g}": v for Ev, v in zip(Ev_damped, r_ms)},
                                   **{f"pde_pct_Ev{Ev:g}": v for Ev, v in zip(Ev_damped, r_pde)},
                                   **{f"pde_spread_pp_Ev{Ev:g}": v for Ev, v in zip(Ev_damped, spread)},
                                   **{f"pde_lo_pct_Ev{Ev:g}": min(v) for Ev, v in zip(Ev_damped, by_lev)},
                                   **{f"pde_hi_pct_Ev{Ev:g}": max(v) for Ev, v in zip(Ev_damped, by_lev)}))
    for conv in CONV:
        sel = [r for r in range_rows if r["convention"] == conv]
        for Ev in Ev_damped:
            for kind in ("ms", "pde"):
                vals = [r[f"{kind}_pct_Ev{Ev:g}"] for r in sel]
                G[f"pde_range_{kind}_lo_{conv}_{Ev:g}"] = float(min(vals))
                G[f"pde_range_{kind}_hi_{conv}_{Ev:g}"] = float(max(vals))
    G["pde_gm_lo"], G["pde_gm_hi"] = float(min(gamma_max_values)), float(max(gamma_max_values))
    G["pde_Ev_a"], G["pde_Ev_b"] = float(Ev_damped[0]), float(Ev_damped[-1])   # the damped cases' E_v, in the prose
    # the shortest range (below omega_2): the reductions there, their spread over the levels and their word against
    # the paper's (which is for the range up to gamma_max)
    for r in range_rows:
        if r["gamma_max"] != min(gamma_max_values):
            continue
        for Ev in Ev_damped:
            t = f"{r['convention']}_{Ev:g}"
            for kind in ("ms", "pde"):
                G[f"pde_gmlo_{kind}_{t}"] = float(r[f"{kind}_pct_Ev{Ev:g}"])
            for k in ("spread", "lo", "hi"):
                G[f"pde_gmlo_{k}_{t}"] = float(r[f"pde_{k}_pp_Ev{Ev:g}" if k == "spread" else f"pde_{k}_pct_Ev{Ev:g}"])
            G[f"pde_gmlo_verdict_{t}"] = judged(r[f"pde_pct_Ev{Ev:g}"], paper[Ev], reduction_tol_pp,
                                                r[f"pde_spread_pp_Ev{Ev:g}"])

    # the jump speeds
    jump_rows = []
    for (Ee, conv, Ev), fp in pairs.items():
        f_ms = ms_folds(ms[Ee, conv, Ev])
        fl = fold_pair(hb[Ee, conv, Ev]) if Ee == paper_Ee else None   # the same read-out over the Floquet verdict
        tr = tip_reads.get((Ee, conv, Ev))                            # the converged folds where refined
        jump_rows.append(dict(Ee=Ee, convention=conv, Ev=Ev, ms_lower=f_ms[0] if f_ms else float("nan"),
                              ms_upper=f_ms[1] if len(f_ms) > 1 else float("nan"),
                              pde_lower=tr["lower"] if tr else fp.lower, pde_upper=tr["upper"] if tr else fp.upper,
                              pde_n_folds=fp.n_folds, floquet_lower=fl.lower if fl else float("nan"),
                              floquet=fl is not None, pde_N=int(tr["level"][0]) if tr else int(level[0]),
                              pde_H=int(tr["level"][1]) if tr else int(level[1]),
                              last_upper_shift=tr["upper_shift"] if tr else float("nan"),
                              last_lower_shift=tr["lower_shift"] if tr else float("nan")))
    for r in jump_rows:
        r["lower_verdict"] = verdict(r["ms_lower"], r["pde_lower"], fold_tol, relative=False)
        r["upper_verdict"] = verdict(r["ms_upper"], r["pde_upper"], fold_tol, relative=False)
    d_lo = [abs(r["ms_lower"] - r["pde_lower"]) for r in jump_rows]
    up_words = [r["upper_verdict"] for r in jump_rows]
    n_agree = sum(w == "agrees" for w in up_words)
    G["pde_jump_upper_word"] = share_verdict(n_agree, len(up_words), words="agreement")
    # the cases that earned the word: those that agree, unless none does
    G["pde_jump_upper_n_word"] = f"{n_agree if n_agree else len(up_words)} of {len(up_words)}"
    d_up = [r["ms_upper"] - r["pde_upper"] for r in jump_rows if np.isfinite(r["ms_upper"])]
    G["pde_jump_lower_max"] = float(max(d_lo))
    G["pde_jump_lower_n_ok"] = f"{sum(d <= fold_tol for d in d_lo)} of {len(d_lo)}"
    G["pde_jump_upper_min"], G["pde_jump_upper_max"] = float(min(d_up)), float(max(d_up))
    G["pde_jump_upper_beyond"] = f"{sum(not np.isfinite(r['ms_upper']) for r in jump_rows)} of {len(jump_rows)}"
    G["pde_jump_upper_pde_max"] = float(max(r["pde_upper"] for r in jump_rows))
    G["pde_jump_last_shift"] = float(np.nanmax([max(r["last_upper_shift"], r["last_lower_shift"])
                                                for r in jump_rows]))
    n_floquet = sum(r["floquet"] for r in jump_rows)
    n_floquet_nan = sum(r["floquet"] and not np.isfinite(r["floquet_lower"]) for r in jump_rows)
    M["pde_floquet_sentence"] = (
        f"(Read over the Floquet verdict of the curves that have one, the fold pair misses the lower fold in "
        f"{n_floquet_nan} of the {n_floquet}: the sweep down starts at the span end on a state that a weak "
        "super-harmonic instability marks unstable.)" if n_floquet_nan else
        f"(Read over the Floquet verdict of the {n_floquet} curves that have one, the fold pair finds the same lower "
        "folds.)")
    G["pde_fold_tol"], G["pde_tip_lo"] = float(fold_tol), float(tip_lo)
    G["pde_tip_last_change"] = 100 * resolution
    for r in jump_rows:
        t = f"{r['Ee']:g}_{r['convention']}_{r['Ev']:g}"
        for k in ("ms_lower", "ms_upper", "pde_lower", "pde_upper"):
            G[f"pde_{k}_{t}"] = float(r[k])

    # the claims of section 4: damped maxima against E_e (alpha_1 and the midspan), single mode and PDE
    dmax = {}
    for Ee in Ee_values:
        for conv in CONV:
            for Ev in Ev_damped:
                dmax["ms", Ee, conv, Ev] = ms_max(ms[Ee, conv, Ev])
                dmax["pde", Ee, conv, Ev] = damped_peak((Ee, conv, Ev)).value
                dmax["mid", Ee, conv, Ev] = damped_peak((Ee, conv, Ev), "midspan").value
                dmax["ref_pde", Ee, conv] = pde_peak(hb[Ee, conv, 0.0]).value
                dmax["ref_ms", Ee, conv] = ms_max(ms[Ee, conv, 0.0])
    # a change of the PDE's damped maximum between two E_e is decided only where it exceeds the change of the maxima
    # from level to check_level (the resolution of the harmonic balance); the single-mode maxima are exact to the grid
    steps = [(a, b, conv, Ev) for a, b in zip(Ee_values, Ee_values[1:]) for conv in CONV for Ev in Ev_damped]
    trend = {}
    zero = {k: 0.0 for k in pairs}
    for kind, rc in (("ms", zero), ("pde", res_case), ("mid", res_mid_case)):
        d = [dmax[kind, b, conv, Ev] / dmax[kind, a, conv, Ev] - 1.0 for a, b, conv, Ev in steps]
        sp = [rc[a, conv, Ev] + rc[b, conv, Ev] for a, b, conv, Ev in steps]     # each step: the two maxima's changes
        known = [bool(decided(v, 0.0, x)) for v, x in zip(d, sp)]
        G[f"pde_claim_Ee_decided_{kind}"] = f"{sum(known)}"
        G[f"pde_claim_Ee_rise_{kind}"] = f"{sum(v > 0 for v, k in zip(d, known) if k)}"
        trend[kind] = ordered_claim([[(v, x)] for v, x in zip(d, sp)])
        G[f"pde_claim_Ee_{kind}"] = trend[kind]
    G["pde_resolution_pct"] = 100 * resolution
    G["pde_resolution_mid_pct"] = 100 * res_mid
    G["pde_n_steps"] = f"{len(steps)}"
    # the reductions and their spreads over the levels computed (every undamped reference refined, each damped maximum
    # by its own change; a case not refined: inf), the single-mode ones exact to the grid; a difference of two
    # reductions is read at each level like for like, its spread the range of the differences
    red_all, spread, red_lv = {}, {}, {}
    for Ee in Ee_values:
        for conv in CONV:
            for Ev in Ev_damped:
                for kind in ("ms", "pde"):
                    red_all[kind, Ee, conv, Ev] = _red(dmax[kind, Ee, conv, Ev], dmax["ref_" + kind, Ee, conv])
                red_lv[Ee, conv, Ev] = _red(dmax["pde", Ee, conv, Ev], u_levels(Ee, conv))
                spread["ms", Ee, conv, Ev] = 0.0
                spread["pde", Ee, conv, Ev] = reduction_spread(red_lv[Ee, conv, Ev], res_case[Ee, conv, Ev])

    def diff_spread(kind, a, b):
        """The spread of red(a) - red(b) over the levels (a, b keys (E_e, forcing, E_v))."""
        if kind == "ms":
            return 0.0
        ra, rb = red_lv[a], red_lv[b]
        extra = ((100.0 - np.nanmin(ra)) * res_case[a] + (100.0 - np.nanmin(rb)) * res_case[b])
        return level_spread(ra - rb, extra)
    # damping reduces the amplitude (the reduction > 0 beyond its spread), more with more damping (the damped
    # maxima apart by more than their resolution); the reduction falls with E_e (each step beyond the two spreads)
    cases = {}
    for kind, rc in (("ms", zero), ("pde", res_case)):
        cases["damping", kind] = [
            [(dmax[kind, Ee, conv, Ev_damped[0]] / dmax[kind, Ee, conv, Ev_damped[-1]] - 1.0,
              rc[Ee, conv, Ev_damped[0]] + rc[Ee, conv, Ev_damped[-1]]),
             *((red_all[kind, Ee, conv, Ev], spread[kind, Ee, conv, Ev]) for Ev in Ev_damped)]
            for Ee in Ee_values for conv in CONV]
        cases["red_falls", kind] = [
            [(red_all[kind, a, conv, Ev] - red_all[kind, b, conv, Ev], diff_spread(kind, (a, conv, Ev), (b, conv, Ev)))
             for a, b in zip(Ee_values, Ee_values[1:])] for conv in CONV for Ev in Ev_damped]
    for (claim, kind), cs in cases.items():
        G[f"pde_claim_{claim}_{kind}"] = ordered_claim(cs)
        n_known = sum(ordered_claim([c]) != "undecided" for c in cs)
        G[f"pde_claim_{claim}_n_{kind}"] = f"{n_known} of {len(cs)}"
    for conv in CONV:
        for Ev in Ev_damped:
            for kind in ("ms", "pde", "mid"):
                G[f"pde_dmax_{kind}_{conv}_{Ev:g}"] = ", ".join(f"{dmax[kind, Ee, conv, Ev]:.5f}" for Ee in Ee_values)
            for kind in ("ms", "pde"):
                G[f"pde_red_{kind}_{conv}_{Ev:g}"] = ", ".join(f"{red_all[kind, Ee, conv, Ev]:.1f} %"
                                                               for Ee in Ee_values)
            G[f"pde_red_spread_{conv}_{Ev:g}"] = ", ".join(
                f"{spread['pde', Ee, conv, Ev]:.1f}" if np.isfinite(spread["pde", Ee, conv, Ev]) else "not refined"
                for Ee in Ee_values)
    G["pde_Ee_list"] = ", ".join(f"{v:g}" for v in Ee_values)
    # the damped PDE tips against the single-mode ones over every case: earlier (the upper fold; a single-mode fold
    # beyond the range counts as later) and lower (the maxima)
    earlier = all(not np.isfinite(r["ms_upper"]) or r["ms_upper"] > r["pde_upper"] for r in jump_rows)
    lower = all(dmax["pde", Ee, conv, Ev] < dmax["ms", Ee, conv, Ev] for Ee in Ee_values for conv in CONV
                for Ev in Ev_damped)
    G["pde_tips_side"] = ("end earlier and lower than" if earlier and lower else "end earlier than" if earlier else
                          "lie lower than" if lower else "end neither consistently earlier nor lower than")
    G["pde_Ee_paper"] = float(paper_Ee)
    # "depends on the ratio E_v / E_e": two belts with the same ratio (25/400 and 50/800) should reduce alike, within
    # the reduction tolerance, decided where the margin exceeds the two spreads
    same_ratio = [(Ee_a, Ev_a, Ee_b, Ev_b) for Ee_a in Ee_values for Ev_a in Ev_damped for Ee_b in Ee_values
                  for Ev_b in Ev_damped if Ee_a < Ee_b and abs(Ev_a / Ee_a - Ev_b / Ee_b) < 1e-12]
    for kind in ("ms", "pde"):
        parts, words = [], []
        for conv in CONV:
            for Ee_a, Ev_a, Ee_b, Ev_b in same_ratio:
                ra, rb = red_all[kind, Ee_a, conv, Ev_a], red_all[kind, Ee_b, conv, Ev_b]
                words.append(judged(ra, rb, reduction_tol_pp,
                                    diff_spread(kind, (Ee_a, conv, Ev_a), (Ee_b, conv, Ev_b))))
                parts.append(f"{ra:.1f} % vs {rb:.1f} % ({conv}: {words[-1]})")
        G[f"pde_ratio_{kind}"] = "; ".join(parts) or "no pair of the runs has the same ratio"
        G[f"pde_ratio_word_{kind}"] = claim_from_words(words) if words else "undecided"
    G["pde_ratio_pair"] = ", ".join(f"Eᵥ/Eₑ = {Ev_a:g}/{Ee_a:g} = {Ev_b:g}/{Ee_b:g}"
                                    for Ee_a, Ev_a, Ee_b, Ev_b in same_ratio) or "none"

    # Fig. 3 by the PDE: the quasi-static stretch against the full model, undamped, E_e of Fig. 4
    qs = {}
    for conv in CONV:
        t0 = time.process_time()
        qs_problem = BeltProblem(_belt(paper_Ee, 0.0, conv), model="quasi-static")
        qs[conv] = continuation(qs_problem, span, n_modes=level[0], harmonics=level[1], stability="none",
                                options=_RAISE)
        cpu["qs", conv] = time.process_time() - t0
        t0 = time.process_time()                                  # refined as the full model's reference is
        refs["qs", conv] = _refine_backbone(qs[conv], qs_problem, end_span, end_levels, convergence_tol)
        cpu["end_qs", conv] = time.process_time() - t0
    fig3 = {}
    for conv in CONV:
        full_c, qs_c = hb[paper_Ee, conv, 0.0], qs[conv]
        off = []
        for g in offres_speeds:
            a_f = [2 * abs(modal_coordinates(s.coefficients, g, full_c.params.r1)) for s in hb_states_at(full_c, g)]
            a_q = [2 * abs(modal_coordinates(s.coefficients, g, qs_c.params.r1)) for s in hb_states_at(qs_c, g)]
            if len(a_f) == 1 and len(a_q) == 1:                  # one state at that speed: compare it
                off.append(abs(a_f[0] / a_q[0] - 1.0))
        p0 = _belt(paper_Ee, 0.0, conv)
        ms_f, ms_q = ms[paper_Ee, conv, 0.0], response(p0, gamma_ms, model="quasi-static")
        ms_off = [abs(float(np.nanmax(response(p0, [g]).amplitude)) /
                      float(np.nanmax(response(p0, [g], model="quasi-static").amplitude)) - 1.0)
                  for g in offres_speeds]
        fig3[conv] = dict(pde_off=max(off) if off else float("nan"), ms_off=max(ms_off),
                          pde_top=pde_peak(full_c).value / pde_peak(qs_c).value, ms_top=ms_max(ms_f) / ms_max(ms_q),
                          pde_fold_full=_primary_fold(full_c, pairs[paper_Ee, conv, Ev_damped[0]].lower),
                          pde_fold_qs=_primary_fold(qs_c, ms_folds(ms_q)[0]),
                          ms_fold_full=ms_folds(ms_f)[0], ms_fold_qs=ms_folds(ms_q)[0])
        for k, v in fig3[conv].items():
            G[f"pde_fig3_{k}_{conv}"] = float(v)
        f = fig3[conv]
        # the ratio at the maximum rests on the undamped maxima at the end of the range: read at each level like for
        # like (both models refined over end_span), its spread the range of the ratios
        pk_q = pde_peak(qs_c)
        qs_lv = ([sm["alpha"] for sm in refs["qs", conv].summaries]
                 if holds_level_peak(refs["qs", conv], pk_q, level, end_span, convergence_tol) else [])
        top_lv = [f["pde_top"]] + [a / b for a, b in zip(u_levels(paper_Ee, conv)[1:], qs_lv)]
        f["pde_top_spread"] = level_spread(top_lv)
        f["pde_top_lo"], f["pde_top_hi"] = float(np.nanmin(top_lv)), float(np.nanmax(top_lv))
        G[f"pde_fig3_top_spread_{conv}"] = float(f["pde_top_spread"])
        G[f"pde_fig3_top_lo_{conv}"], G[f"pde_fig3_top_hi_{conv}"] = f["pde_top_lo"], f["pde_top_hi"]
        G[f"pde_fig3_verdict_{conv}"] = two_regime_verdict(f["pde_off"], f["pde_top"], peak_tol, f["pde_top_spread"])
        G[f"pde_fig3_ms_verdict_{conv}"] = two_regime_verdict(f["ms_off"], f["ms_top"], peak_tol)
        G[f"pde_fig3_direction_{conv}"] = ("the same as" if (f["pde_top"] - 1) * (f["ms_top"] - 1) > 0 else
                                           "opposite to")
    G["pde_offres_speeds"] = ", ".join(f"{g:g}" for g in offres_speeds)
    G["pde_peak_tol_pct"] = 100 * peak_tol

    # Fig. 2 / conclusion 1 by the PDE: critical speed, the number of states above it, E_e against the response
    fig2 = {}
    for conv in CONV:
        for Ee in Ee_values:
            u = hb[Ee, conv, 0.0]
            states = hb_states_at(u, gamma_max)
            distinct = {round(float(st.midspan_amplitude), 9) for st in states}   # a branch end can be met twice
            fig2[Ee, conv] = dict(critical=_primary_fold(u, pairs[Ee, conv, Ev_damped[0]].lower),
                                  n_states=len(distinct), n_folds=len(hb_folds(u, stable="infer")),
                                  ms_critical=ms_folds(ms[Ee, conv, 0.0])[0],
                                  ms_states=int(np.sum(np.isfinite(ms[Ee, conv, 0.0].amplitude[-1]))),
                                  top=max(2 * abs(modal_coordinates(s.coefficients, gamma_max, u.params.r1))
                                          for s in states))
        for key, fmt in (("critical", ".4f"), ("ms_critical", ".4f"), ("n_states", ""), ("top", ".5f")):
            G[f"pde_fig2_{key}_{conv}"] = ", ".join(format(fig2[Ee, conv][key], fmt) for Ee in Ee_values)
    G["pde_fig2_three"] = claim_word([fig2[k]["n_states"] == 3 for k in fig2])
    G["pde_fig2_ms_three"] = claim_word([fig2[k]["ms_states"] == 3 for k in fig2])
    G["pde_fig2_max_states"] = int(max(v["n_states"] for v in fig2.values()))
    for conv in CONV:
        G[f"pde_fig2_n_folds_{conv}"] = ", ".join(str(fig2[Ee, conv]["n_folds"]) for Ee in Ee_values)
    # the largest undamped alpha_1 at gamma_max falls with E_e: each step's ratio read at each level like for like
    # (the refined backbones at the end of their span), decided where it exceeds the range of those ratios
    fig2_steps = []
    for conv in CONV:
        at_end = {}
        for Ee in Ee_values:
            lv = dict(zip(refs[Ee, conv].levels, refs[Ee, conv].summaries))
            same = tuple(level) not in lv or relative_change(lv[tuple(level)]["alpha_at_end"],
                                                             fig2[Ee, conv]["top"]) < convergence_tol
            at_end[Ee] = np.array([fig2[Ee, conv]["top"]] + [sm["alpha_at_end"] if same else float("nan")
                                                            for sm in refs[Ee, conv].summaries])
        fig2_steps.append([(fig2[a, conv]["top"] / fig2[b, conv]["top"] - 1.0,
                            level_spread(at_end[a] / at_end[b] - 1.0)) for a, b in zip(Ee_values, Ee_values[1:])])
    G["pde_fig2_Ee"] = ordered_claim(fig2_steps)
    G["pde_fig2_Ee_spread_max"] = float(max(sp for c in fig2_steps for _, sp in c))
    G["pde_fig2_Ee_margin_min"] = float(min(d for c in fig2_steps for d, _ in c))
    G["pde_fig2_Ee_excess_min"] = float(min(d - sp for c in fig2_steps for d, sp in c))   # margin beyond its range
    # Fig. 2's stability and jump claims by the PDE, on the Floquet curves of paper_Ee: the primary hysteresis
    # [tip_lo, critical + tip_margin] (the super-harmonic branches further up left out) at level and at check_level,
    # the change between them the resolution
    crit, legs, loss, loss_spread, gap, gap_spread, crit_shift = {}, {}, {}, {}, {}, {}, []
    for conv in CONV:
        u, gc = hb[paper_Ee, conv, 0.0], fig2[paper_Ee, conv]["critical"]
        hi = min(gamma_max, gc + tip_margin)
        for lev in (level, check_level):
            t0 = time.process_time()
            crit[conv, tuple(lev)] = continuation(_belt(paper_Ee, 0.0, conv), (tip_lo, hi), n_modes=lev[0],
                                                  harmonics=lev[1], stability="floquet", options=_RAISE)
            cpu["crit", conv, tuple(lev)] = time.process_time() - t0
        c_lev, c_chk = crit[conv, tuple(level)], crit[conv, tuple(check_level)]
        b_lev, b_chk = modal_branches(c_lev), modal_branches(c_chk)
        crit_shift.append(abs(_primary_fold(c_chk, gc) - _primary_fold(c_lev, gc)))
        legs[conv] = fold_legs(b_lev, gc) and fold_legs(b_chk, gc)
        # where the large state loses its stability: the largest stable state over the whole range (level curve)
        pk_all, pk_lev, pk_chk = peak(modal_branches(u), stable_only=True), peak(b_lev, stable_only=True), \
            peak(b_chk, stable_only=True)
        loss[conv], loss_spread[conv] = pk_all.gamma, abs(pk_chk.gamma - pk_lev.gamma)
        gap[conv] = sweep_gap(b_chk)
        gap_spread[conv] = abs(gap[conv] - sweep_gap(b_lev))
        G[f"pde_fig2_hi_{conv}"] = float(hi)
        G[f"pde_fig2_loss_{conv}"] = float(loss[conv])
        G[f"pde_fig2_loss_chk_{conv}"] = float(pk_chk.gamma)
        G[f"pde_fig2_loss_spread_{conv}"] = float(loss_spread[conv])
        G[f"pde_fig2_stable_max_{conv}"] = float(pk_all.value)
        G[f"pde_fig2_gap_pct_{conv}"] = 100 * float(gap[conv])
        G[f"pde_fig2_gap_spread_pct_{conv}"] = 100 * float(gap_spread[conv])
    G["pde_fig2_loss_margin"] = float(min(gamma_max - loss[c] for c in CONV))
    G["pde_gamma_max"] = float(gamma_max)
    short = [c for c in CONV if not gap[c] > peak_tol]
    G["pde_fig2_jump_note"] = (
        " and ".join(short) + ": the sweep down's jump up at the fold lands on the large state and reaches its "
        "largest stable amplitude" if short else "under both forcings the sweep down falls short of it")
    G["pde_fig2_legs"] = claim_word([legs[c] for c in CONV])
    G["pde_fig2_middle"] = stable_states_claim([loss[c] for c in CONV], gamma_max, [loss_spread[c] for c in CONV],
                                               [legs[c] for c in CONV])
    G["pde_fig2_jump"] = reached_from_below([gap[c] for c in CONV], [gap_spread[c] for c in CONV], peak_tol)
    # a fold's resolution: its largest change over every curve refined (the converged damped tips' lower folds, from
    # the level before their finest; the undamped critical speeds of paper_Ee, from level to check_level), applied to
    # every case as the damped maxima's is
    lower_shifts = [r["last_lower_shift"] for r in jump_rows if np.isfinite(r["last_lower_shift"])]
    fold_res = float(max(lower_shifts + crit_shift))
    G["pde_fold_resolution"] = fold_res
    keys2 = list(fig2)
    G["pde_fig2_critical_verdict"] = fold_claim([fig2[k]["ms_critical"] for k in keys2],
                                                [fig2[k]["critical"] for k in keys2], fold_tol, fold_res)
    G["pde_fig2_critical_dmax"] = float(max(abs(fig2[k]["critical"] - fig2[k]["ms_critical"]) for k in fig2))
    n_ok = sum(abs(fig2[k]["critical"] - fig2[k]["ms_critical"]) <= fold_tol for k in keys2)
    G["pde_fig2_critical_n_ok"] = f"{n_ok} of {len(keys2)}"
    for key, th, pd in (("pde_fig2_critical", [fig2[k]["ms_critical"] for k in keys2],
                         [fig2[k]["critical"] for k in keys2]),
                        ("pde_jump_lower", [r["ms_lower"] for r in jump_rows], [r["pde_lower"] for r in jump_rows])):
        n_dec = sum(bool(decided(abs(a - b), fold_tol, fold_res)) for a, b in zip(th, pd))
        G[f"{key}_n_decided"] = f"{n_dec} of {len(th)}"
    G["pde_jump_lower_word"] = fold_claim([r["ms_lower"] for r in jump_rows], [r["pde_lower"] for r in jump_rows],
                                          fold_tol, fold_res)
    n_st = len(steps)
    counts = (f"of the {n_st} steps in $E_e$, {G['pde_claim_Ee_decided_mid']} (midspan) and "
              f"{G['pde_claim_Ee_decided_pde']} ($\\alpha_1$) exceed their resolution (the two maxima's last "
              "changes in their refinement), and "
              f"{G['pde_claim_Ee_rise_mid']} and {G['pde_claim_Ee_rise_pde']} of them rise")
    M["pde_Ee_sentence"] = (
        "and it reverses one claim: under the same $E_v$ the damped maxima of the PDE do not grow with $E_e$ "
        f"(midspan: **{trend['mid']}**, $\\alpha_1$: **{trend['pde']}**; {counts})." if trend["mid"] == "differs" else
        f"on the claim that under the same $E_v$ the amplitude grows with $E_e$ its verdict is **{trend['mid']}** "
        f"(midspan) and **{trend['pde']}** ($\\alpha_1$): {counts}.")
    # why the undamped references do not converge: the string's spectrum is commensurate (omega_k = k omega_1 at every
    # speed), so on the hardening backbone every odd harmonic h Omega meets mode h; the content per harmonic of the
    # finest undamped states (at gamma_max and at the shortest range's end) against the damped tip's at that level
    conv_f = G["pde_conv_forcing"] = next((c for c in CONV if refs[paper_Ee, c].value is not None), CONV[0])
    fine = refs[paper_Ee, conv_f].value
    fine_level = refs[paper_Ee, conv_f].levels[-1]
    G["pde_conv_N"], G["pde_conv_H"] = int(fine_level[0]), int(fine_level[1])
    ks = np.arange(1, fine_level[0] + 1)
    G["pde_conv_commensurate"] = float(max(abs(omega(int(k), gamma_max) / (k * omega(1, gamma_max)) - 1.0) for k in ks))
    g_lo = float(min(gamma_max_values))
    conv_data = {"level": tuple(fine_level), "forcing": conv_f, "gamma_lo": g_lo, "gamma_max": float(gamma_max)}
    if fine is not None:
        for key, g in (("u_end", gamma_max), ("u_lo", g_lo)):
            st = max(hb_states_at(fine, g), key=lambda x: x.midspan_amplitude)
            conv_data[key] = content_decay(st.coefficients)
            conv_data[key + "_mode"] = content_decay(st.coefficients, over="mode")
        d_lev, pk_d = hb[paper_Ee, conv_f, Ev_damped[0]], pde_peak(hb[paper_Ee, conv_f, Ev_damped[0]])
        t0 = time.process_time()
        tip = continuation(_belt(paper_Ee, Ev_damped[0], conv_f),
                           (pk_d.gamma - tip_margin / 2, min(gamma_max, pairs[paper_Ee, conv_f, Ev_damped[0]].upper
                                                             + tip_margin / 2)),
                           n_modes=fine_level[0], harmonics=fine_level[1], stability="none",
                           seed_states=[(pk_d.gamma, d_lev.coefficients[pk_d.index])], options=_RAISE)
        cpu["tip_fine", conv_f] = time.process_time() - t0
        pk_t = peak(modal_branches(tip))
        conv_data["d"] = content_decay(tip.coefficients[pk_t.index])
        conv_data["d_mode"] = content_decay(tip.coefficients[pk_t.index], over="mode")
        conv_data["gamma_d"] = float(pk_t.gamma)
        hs = np.arange(1, conv_data["d"].size + 1)
        odd = hs % 2 == 1
        for key in ("u_end", "u_lo", "d"):
            G[f"pde_conv_{key}_h3"] = float(conv_data[key][2])
            G[f"pde_conv_{key}_hH"] = float(conv_data[key][odd][-1])
            G[f"pde_conv_{key}_min5"] = float(np.min(conv_data[key][odd & (hs >= 5)], initial=np.inf))
        G["pde_conv_gamma_d"] = conv_data["gamma_d"]
    tails = [sm["tail"] for sm in refs[paper_Ee, conv_f].summaries if np.isfinite(sm["tail"])]
    G["pde_conv_tail_lo"], G["pde_conv_tail_hi"] = float(min(tails)), float(max(tails))
    # the sequences of the undamped maxima over the levels: a one-sided bound only where every one is monotone
    seqs = {k: [sm["alpha"] for sm in r.summaries] for k, r in refs.items()}
    mono = {k: monotone(v) for k, v in seqs.items() if sum(np.isfinite(v)) > 1}
    G["pde_conv_n_ladders"], G["pde_conv_n_monotone"] = len(mono), sum(m != 0 for m in mono.values())
    G["pde_conv_n_failed"] = sum(not np.isfinite(v[-1]) for v in seqs.values())
    M["pde_conv_bound_sentence"] = (
        f"all {len(mono)} sequences are monotone, so the finest level bounds each limit from one side"
        if all(m != 0 for m in mono.values()) and len(set(mono.values())) == 1 else
        f"only {G['pde_conv_n_monotone']} of the {len(mono)} sequences are monotone, so the levels bound the limit "
        "from neither side, and no extrapolation is made: a verdict resting on them uses the range over all levels")

    # every verdict of the PDE column resting on its maxima and reductions, decided or not
    judged_words = [(f"Fig. 4 reduction, {r['convention']}, $E_v$ = {r['Ev']:g}", r["pde_verdict"]) for r in rows]
    judged_words += [(f"Fig. 4 reduction up to $\\gamma$ = {min(gamma_max_values):g}, {conv}, $E_v$ = {Ev:g}",
                      G[f"pde_gmlo_verdict_{conv}_{Ev:g}"]) for conv in CONV for Ev in Ev_damped]
    judged_words += [(f"Fig. 4, the step from $E_v$ = {r['Ev_lighter']:g} to {r['Ev_heavier']:g}, {r['convention']}",
                      r["pde_verdict"]) for r in step_rows]
    judged_words += [("damping reduces the amplitude", G["pde_claim_damping_pde"]),
                     ("the reduction falls with $E_e$", G["pde_claim_red_falls_pde"]),
                     ("equal reduction at equal $E_v/E_e$", G["pde_ratio_word_pde"]),
                     ("the damped maxima grow with $E_e$ ($\\alpha_1$)", trend["pde"]),
                     ("the damped maxima grow with $E_e$ (midspan)", trend["mid"]),
                     ("larger $E_e$, smaller response (Fig. 2)", G["pde_fig2_Ee"]),
                     *((f"Fig. 3, {conv}", G[f"pde_fig3_verdict_{conv}"]) for conv in CONV)]
    dec = [f"{lab}: {w}" for lab, w in judged_words if w != "undecided"]
    und = [lab for lab, w in judged_words if w == "undecided"]
    G["pde_n_judged"] = len(judged_words)
    G["pde_n_judged_decided"] = len(dec)
    G["pde_n_judged_undecided"] = len(und)
    M["pde_judged_sentence"] = (
        f"Of the {len(judged_words)} verdicts of the PDE column that rest on its maxima and reductions, "
        f"{len(dec)} are decided, their margin beyond the spread of their numbers over the $(N, H)$ levels computed"
        + (f" ({'; '.join(dec)})" if dec else "") + f", and {len(und)} are undecided"
        + (f" ({'; '.join(und)}): their margin lies within that spread (a number never refined counts as an "
           "infinite spread)" if und else "") + ".")
    G.update(report_words(ms, Ee_values, G, rows))
    G["pde_cpu_total"] = float(time.process_time() - t_start)
    settings = dict(Ee_values=list(Ee_values), Ev_all=Ev_all, paper_Ee=paper_Ee, gamma_min=gamma_min,
                    gamma_max=gamma_max, level=tuple(level), end_level=end_level, gamma_ms=gamma_ms)
    return PaperByThePDE(ms=ms, hb=hb, tips=tips, tip_reads=tip_reads, qs=qs, end_ref=end_ref, rows=rows,
                         range_rows=range_rows, jump_rows=jump_rows, levels=levels, glue=G, markdown=M, cpu=cpu,
                         settings=settings, refs=refs, convergence=conv_data, step_rows=step_rows)


def report_words(ms, Ee_values, G, rows):
    """The report's verdicts on Figs. 2-6 and the claims of section 4 by the paper's own theory (multiple scales,
    both forcings): each a reproduction word of readout.share_verdict / worst_verdict over its cases."""
    out = {}
    checks = [fig2_structure(ms[Ee, conv, 0.0]) for Ee in Ee_values for conv in CONV]
    for k in ("structure", "middle", "jump"):
        out[f"pde_rep_{k}"] = claim_word([c[k] for c in checks])
    # larger E_e, smaller response at the same speed: the largest stable alpha_1 at every speed of the grid
    flags = []
    for conv in CONV:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)          # a speed without a stable state
            top = np.array([np.nanmax(np.where(ms[Ee, conv, 0.0].stable, ms[Ee, conv, 0.0].amplitude, np.nan),
                                      axis=1) for Ee in Ee_values])
        flags += list(np.all(np.diff(top, axis=0) <= 1e-15 * np.abs(top[:-1]), axis=0))
    out["pde_rep_Ee_smaller"] = claim_word(flags)
    out["pde_rep_Ee_smaller_pct"] = float(100 * np.mean(flags))
    out["pde_rep_fig2"] = worst_verdict(*(out[f"pde_rep_{k}"] for k in ("structure", "middle", "jump", "Ee_smaller")),
                                        words="reproduction")
    out["pde_rep_fig3"] = worst_verdict(*(G[f"pde_fig3_ms_verdict_{c}"] for c in CONV), words="reproduction")
    out["pde_rep_fig4"] = claim_word([r["ms_verdict"] == "reproduced" for r in rows])
    out["pde_rep_fig56"] = worst_verdict(G["pde_claim_Ee_ms"], G["pde_claim_red_falls_ms"], words="reproduction")
    return out


# ---------------------------------------------------------------------------------------------- tables
def reduction_tables(result: PaperByThePDE) -> str:
    """The Fig. 4 reductions as two Markdown tables: the verdicts, then the PDE's reductions by read-out."""
    rows, end_level = result.rows, result.settings["end_level"]
    lines = ["| forcing | $E_v$ | the paper's (%) | multiple scales (%) | verdict | PDE at "
             f"({end_level[0]}, {end_level[1]}) (%) | PDE, range over the levels computed, not converged (%) "
             "| spread (points) | verdict |", "|---|---|---|---|---|---|---|---|---|"]
    lines += [f"| {r['convention']} | {r['Ev']:g} | {r['paper_pct']:.1f} | {r['ms_pct']:.1f} | {r['ms_verdict']} "
              f"| {r['pde_end_pct']:.1f} | {r['pde_lo_pct']:.1f} to {r['pde_hi_pct']:.1f} | {r['pde_spread_pp']:.1f} "
              f"| {r['pde_verdict']} |" for r in rows]
    lines += ["", f"| forcing | $E_v$ | PDE, $\\alpha_1$ (%) | PDE, reference at ({end_level[0]}, {end_level[1]}) (%) "
              "| PDE, midspan (%) | PDE, stable states only (%) |", "|---|---|---|---|---|---|"]
    lines += [f"| {r['convention']} | {r['Ev']:g} | {r['pde_pct']:.1f} | {r['pde_end_pct']:.1f} "
              f"| {r['pde_midspan_pct']:.1f} | {r['pde_stable_pct']:.1f} |" for r in rows]
    return "\n".join(lines)


def step_table(result: PaperByThePDE) -> str:
    """The step from the lightest to the heaviest damping of Fig. 4 (:func:`damping_step`) as a Markdown table: the
    paper's (implied by its two reductions), the single-mode theory's and the PDE's (its converged damped maxima)."""
    lines = ["| forcing | $E_v$ | the paper's, implied (%) | multiple scales (%) | verdict | PDE, converged damped "
             "maxima (%) | spread (points) | verdict |", "|---|---|---|---|---|---|---|---|"]
    lines += [f"| {r['convention']} | {r['Ev_lighter']:g} to {r['Ev_heavier']:g} | {r['paper_pct']:.1f} "
              f"| {r['ms_pct']:.1f} | {r['ms_verdict']} | {r['pde_pct']:.1f} | {r['pde_spread_pp']:.2f} "
              f"| {r['pde_verdict']} |" for r in result.step_rows]
    return "\n".join(lines)


def levels_table(result: PaperByThePDE) -> str:
    """Fig. 4's undamped maximum alpha_1 at each level of the refinement, and its change, as a Markdown table."""
    end_ref = result.end_ref
    end = {conv: dict(zip(end_ref[conv].levels, end_ref[conv].summaries)) for conv in CONV}
    lines = ["| $(N, H)$ | " + " | ".join(f"$\\alpha_1$, {conv} | change" for conv in CONV) + " |",
             "|---|" + "---|---|" * len(CONV)]
    for i, lev in enumerate(end_ref[CONV[0]].levels):
        cells = []
        for conv in CONV:
            sm = end[conv].get(lev)
            ok = (sm and np.isfinite(sm["alpha"]) and i > 0
                  and np.isfinite(end[conv][end_ref[conv].levels[i - 1]]["alpha"]))
            ch = end_ref[conv].changes[i - 1]["alpha"] if ok else float("nan")
            cells.append((f"{sm['alpha']:.5f}" if sm and np.isfinite(sm["alpha"]) else "no seed converged")
                         + (f" | {100 * ch:.1f} %" if np.isfinite(ch) else " | -"))
        lines.append(f"| ({lev[0]}, {lev[1]}) | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def references_table(result: PaperByThePDE) -> str:
    """Every undamped reference's largest alpha_1 over the refined span at each level, whether the sequence is monotone
    (:func:`monotone`) and its range relative to its smallest value, as a Markdown table."""
    refs = result.refs
    if not refs:
        return ""
    levs = next(iter(refs.values())).levels
    lines = ["| reference | " + " | ".join(f"({lv[0]}, {lv[1]})" for lv in levs) + " | monotone | range (%) |",
             "|---|" + "---|" * len(levs) + "---|---|"]
    for k, r in refs.items():
        name = (f"quasi-static, $E_e$ = {result.settings['paper_Ee']:g}, {k[1]}" if k[0] == "qs"
                else f"$E_e$ = {k[0]:g}, {k[1]}")
        vals = dict(zip(r.levels, r.summaries))
        a = [vals.get(lv, {"alpha": float("nan")})["alpha"] for lv in levs]
        fin = [v for v in a if np.isfinite(v)]
        mono = {1: "rises", -1: "falls", 0: "no"}[monotone(a)] if len(fin) > 1 else "-"
        rng = f"{100 * (max(fin) - min(fin)) / min(fin):.1f}" if len(fin) > 1 else "-"
        lines.append(f"| {name} | " + " | ".join(f"{v:.5f}" if np.isfinite(v) else "-" for v in a)
                     + f" | {mono} | {rng} |")
    return "\n".join(lines)


def range_table(result: PaperByThePDE) -> str:
    """The reductions against the end of the range, as a Markdown table."""
    Ev_damped = result.settings["Ev_all"][1:]
    lines = ["| forcing | $\\gamma_\\mathrm{max}$ | undamped max $\\alpha_1$ (PDE) | at $\\gamma$ | "
             + " | ".join(f"$E_v$ = {Ev:g}: MS (%) | $E_v$ = {Ev:g}: PDE (%) | spread (points)" for Ev in Ev_damped)
             + " |", "|---|---|---|---|" + "---|---|---|" * len(Ev_damped)]
    for r in result.range_rows:
        lines.append(f"| {r['convention']} | {r['gamma_max']:g} | {r['ref_alpha']:.5f} | {r['ref_gamma']:.4f} | "
                     + " | ".join(f"{r[f'ms_pct_Ev{Ev:g}']:.1f} | {r[f'pde_pct_Ev{Ev:g}']:.1f} | "
                                  f"{r[f'pde_spread_pp_Ev{Ev:g}']:.1f}" for Ev in Ev_damped) + " |")
    return "\n".join(lines)


def jump_table(result: PaperByThePDE) -> str:
    """The fold pairs (jump speeds) by multiple scales and by the PDE with their verdicts, as a Markdown table."""
    gamma_max = result.settings["gamma_max"]
    lines = ["| $E_e$ | forcing | $E_v$ | PDE at $(N, H)$ | lower fold: MS / PDE | verdict | upper fold: MS / PDE "
             "| verdict |", "|---|---|---|---|---|---|---|---|"]
    for r in result.jump_rows:
        up_ms = f"{r['ms_upper']:.4f}" if np.isfinite(r["ms_upper"]) else f"beyond {gamma_max:g}"
        lines.append(f"| {r['Ee']:g} | {r['convention']} | {r['Ev']:g} | ({r['pde_N']}, {r['pde_H']}) "
                     f"| {r['ms_lower']:.4f} / {r['pde_lower']:.4f} | {r['lower_verdict']} "
                     f"| {up_ms} / {r['pde_upper']:.4f} | {r['upper_verdict']} |")
    return "\n".join(lines)
