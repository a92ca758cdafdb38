"""The multi-mode chapter's study: the consistent first-order theory (and the second order) against converged harmonic
balance and DNS, per case and truncation, with the goal verdicts (:mod:`beltvib.studies.goal`).

:func:`goal_table` computes the chapter's tables (first-order curves for every truncation M and the converged-in-M
limit, the second order, HB refined until two levels agree and, where a verdict is within the tolerances, on; the
M rule and the resolution check on the slowest case; DNS at the peak and both folds on one case per forcing; the
second order at a further truncation); :func:`overlay_dns` the DNS points of the overlay figure;
:func:`backbone_study` the undamped backbone against HB; :func:`galerkin_detuning` the detuning of the Galerkin
model's internal resonances. Each returns the page's glued values (``glue``; values of type :class:`Markdown` are
Markdown tables) and, where it has them, the curves to write (``curves``: file name -> curve with ``to_csv``).
"""
from __future__ import annotations

import functools
import time
import warnings
from dataclasses import dataclass, fields

import numpy as np

from ..model.modes import omega
from ..model.problem import BeltProblem
from ..model.parameters import (FORCING_CONVENTIONS, BeltParameters, check_choice, check_mode_number,
                                check_nonnegative)
from ..numerics import readout
from ..solvers.galerkin import gyroscopic_matrix
from ..solvers.harmonic_balance import ContinuationWarning, continuation as hb_continuation, periodic_state
from ..solvers.simulate import ShootingOptions, steady_state
from ..theory import multimode
from . import backbone as bbk
from . import goal
from .analysis import hb_states_at, resonance_speeds

__all__ = ["Settings", "Markdown", "galerkin_frequencies", "galerkin_detuning", "dns_seed", "dns_fold", "value_range",
           "GoalTable", "goal_table", "overlay_dns", "backbone_study", "missing_keys"]


class Markdown(str):
    """A glued value that is a Markdown table (the notebook glues it as IPython's Markdown)."""


def _quiet(f):
    """f with the continuation's warnings (a curve that ends early: the read-outs handle it) silenced."""
    @functools.wraps(f)
    def wrapped(*args, **kwargs):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ContinuationWarning)
            return f(*args, **kwargs)
    return wrapped


@dataclass(frozen=True)
class Settings:
    """The chapter's parameters (the parameters cell of notebooks/multimode.md documents each); validated."""

    cases: object
    e1: object
    r1: object
    model: object
    M_values: object
    M_limit: object
    M_rule: object
    n_gamma: object
    n_gamma_check: object
    hb_levels: object
    hb_peak_tol: object
    hb_fold_tol: object
    hb_peak_tol_decide: object
    hb_fold_tol_decide: object
    hb_decide_extra: object
    hb_margin: object
    ms_top: object
    goal_peak: object
    goal_fold: object
    extras: object
    overlay_case: object
    dns_modes: object
    dns_per_forcing: object
    dns_check_extra: object
    dns_folds: object
    dns_fold_bracket: object
    dns_fold_tol: object
    backbone: object
    backbone_Ee: object
    backbone_mu: object
    backbone_ratio: object
    goal_backbone: object
    backbone_M: object
    galerkin_N: object
    order2_M: object
    n_gamma2: object
    order2_extra_M: object
    order2_extra_cases: object
    order2_check_case: object
    n_gamma2_check: object

    def __post_init__(self):
        _check_settings(self)


SETTINGS = tuple(f.name for f in fields(Settings))


def _check_settings(settings):
    """ValueError naming the parameter, its value and the allowed range."""
    (cases, e1, r1, model, M_values, M_limit, M_rule, n_gamma, n_gamma_check, hb_levels, hb_peak_tol, hb_fold_tol,
     hb_peak_tol_decide, hb_fold_tol_decide, hb_decide_extra, hb_margin, ms_top, goal_peak, goal_fold, extras,
     overlay_case, dns_modes, dns_per_forcing, dns_check_extra, dns_folds, dns_fold_bracket, dns_fold_tol, backbone,
     backbone_Ee, backbone_mu, backbone_ratio, goal_backbone, backbone_M, galerkin_N, order2_M, n_gamma2,
     order2_extra_M, order2_extra_cases, order2_check_case, n_gamma2_check) = (getattr(settings, k) for k in
     SETTINGS)
    # validate the parameters cell (ValueError naming the parameter and its allowed range)
    if not cases:
        raise ValueError("cases = [] is not allowed; allowed: a list of [Ee, Ev, forcing_convention]")
    for Ee_, Ev_, conv_ in cases:
        check_nonnegative("Ee", Ee_), check_nonnegative("Ev", Ev_)
        check_choice("forcing_convention", conv_, FORCING_CONVENTIONS)
        if Ev_ <= 0:
            raise ValueError(f"Ev = {Ev_!r} is not allowed in cases; allowed: Ev > 0 (peak and folds need damping; "
                             "E_v = 0 is the backbone section)")
    for M_ in list(M_values) + list(order2_M) + [M_limit, backbone_M]:
        multimode.resonant_set(1, M_)
    if not backbone_mu or any(not (isinstance(m_, (int, float)) and 0 < m_ < 1) for m_ in backbone_mu):
        raise ValueError(f"backbone_mu = {backbone_mu!r} is not allowed; allowed: detunings 0 < mu < 1 "
                         "(Omega below omega_2)")
    if not (isinstance(backbone_ratio, (int, float)) and 1 < backbone_ratio < 1.5):
        raise ValueError(f"backbone_ratio = {backbone_ratio!r} is not allowed; allowed: 1 < backbone_ratio < 1.5")
    if not (isinstance(goal_backbone, (int, float)) and 0 < goal_backbone < 0.5):
        raise ValueError(f"goal_backbone = {goal_backbone!r} is not allowed; allowed: 0 < goal_backbone < 0.5")
    for Ee_ in backbone_Ee:
        check_nonnegative("backbone_Ee", Ee_)
    for name_, v_ in (("hb_peak_tol", hb_peak_tol), ("hb_fold_tol", hb_fold_tol),
                      ("hb_peak_tol_decide", hb_peak_tol_decide), ("hb_fold_tol_decide", hb_fold_tol_decide),
                      ("hb_margin", hb_margin), ("dns_fold_bracket", dns_fold_bracket),
                      ("dns_fold_tol", dns_fold_tol)):
        if not (isinstance(v_, (int, float)) and 0 < v_ < 0.1):
            raise ValueError(f"{name_} = {v_!r} is not allowed; allowed: 0 < {name_} < 0.1")
    check_mode_number(hb_decide_extra, "hb_decide_extra")
    for name_, v_ in (("M_rule", M_rule), ("dns_per_forcing", dns_per_forcing), ("dns_folds", dns_folds)):
        if not isinstance(v_, bool):
            raise ValueError(f"{name_} = {v_!r} is not allowed; allowed: True or False")
    check_mode_number(dns_check_extra, "dns_check_extra")
    if not (isinstance(ms_top, (int, float)) and 0.4 < ms_top < 1):
        raise ValueError(f"ms_top = {ms_top!r} is not allowed; allowed: 0.4 < ms_top < 1")
    if len(hb_levels) < 2:
        raise ValueError(f"hb_levels = {hb_levels!r} is not allowed; allowed: at least two (N, H) levels")
    for N_, H_ in hb_levels:
        check_mode_number(N_, "N"), check_mode_number(H_, "H")
    if not 0 <= overlay_case < len(cases):
        raise ValueError(f"overlay_case = {overlay_case!r} is not allowed; allowed: 0 <= overlay_case < {len(cases)}")
    for name_, v_ in (("n_gamma", n_gamma), ("n_gamma_check", n_gamma_check), ("n_gamma2", n_gamma2),
                      ("n_gamma2_check", n_gamma2_check)):
        check_mode_number(v_, name_)
    multimode.resonant_set(1, order2_extra_M)
    for v_ in order2_extra_cases:
        if not 0 <= v_ < len(cases):
            raise ValueError(f"order2_extra_cases = {order2_extra_cases!r} is not allowed; allowed: indices "
                             f"0 <= i < {len(cases)}")
    for name_, v_ in (("order2_check_case", order2_check_case),):
        if not 0 <= v_ < len(cases):
            raise ValueError(f"{name_} = {v_!r} is not allowed; allowed: 0 <= {name_} < {len(cases)}")


def galerkin_frequencies(gamma, n_modes):
    """The natural frequencies of the gyroscopic N-mode Galerkin model of the moving string, increasing.

    Parameters
    ----------
    gamma : float
        Transport speed, 0 <= gamma < 1.
    n_modes : int
        Sine modes N >= 1.

    Returns
    -------
    ndarray (N,)
        omega_n^(N), which approach n omega_1 = n pi (1 - gamma^2) from above as N grows.
    """
    ok = np.ndim(gamma) == 0 and not isinstance(gamma, (bool, str))
    g = float(gamma) if ok else float("nan")
    if not 0 <= g < 1:
        raise ValueError(f"gamma = {gamma!r} is not allowed; allowed: 0 <= gamma < 1")
    N = check_mode_number(n_modes, "n_modes")
    G = gyroscopic_matrix(g, N)
    K = np.diag((1 - g * g) * (np.pi * np.arange(1, N + 1)) ** 2)
    A = np.block([[np.zeros((N, N)), np.eye(N)], [-K, -G]])
    return np.sort(np.abs(np.linalg.eigvals(A).imag))[::2]


def galerkin_detuning(r1, galerkin_N):
    """The relative detuning (omega_n^(N) - n omega_1) / (n omega_1) of the odd Galerkin frequencies at the primary
    resonance speed (Omega = omega_1), per N.

    Parameters
    ----------
    r1 : float
        Pulley radius / span, > 0.
    galerkin_N : sequence of int
        Numbers of sine modes, each >= 1.

    Returns
    -------
    (float, dict, dict)
        The resonance speed, {N: (odd n, detuning)} (arrays) and the glued values.
    """
    g_res = float(resonance_speeds(r1, 1, 1))
    w1 = float(omega(1, g_res))
    curves, detune = {}, {}
    for N_ in galerkin_N:
        w = galerkin_frequencies(g_res, N_)
        n = np.arange(1, N_ + 1, 2)
        rel = (w[n - 1] - n * w1) / (n * w1)
        detune[N_] = dict(zip(n.tolist(), rel.tolist()))
        curves[N_] = (n, rel)
    G = {"mm_g_res": g_res,
         "mm_detune_3_16": 100 * detune[16][3] if 16 in detune else float("nan"),
         "mm_detune_9_16": 100 * detune[16][9] if 16 in detune else float("nan"),
         "mm_detune_9_32": 100 * detune[32][9] if 32 in detune else float("nan")}
    return g_res, curves, G


def dns_seed(y0, n_from, n_to):
    """The HB state (q, q') at tau = 0 with n_from sine modes as a DNS start with n_to modes (zero-padded or cut)."""
    q, v = np.zeros(n_to), np.zeros(n_to)
    n = min(n_from, n_to)
    q[:n], v[:n] = y0[:n], y0[n_from:n_from + n]
    return np.concatenate([q, v])


def dns_fold(p, ref, g_f, branch, n_dns, bracket=0.001, tol=5e-5, model="full"):
    """The fold g_f of the HB curve ref located by DNS: bisection, to tol in gamma, on whether the DNS
    steady state keeps the branch that ends there ("upper": the large-amplitude branch, which ends at the upper fold
    as gamma rises; "lower": the small-amplitude branch, which ends at the lower fold as gamma falls), each solve
    started from the last orbit kept. Returns (fold speed or nan when not bracketed within bracket, solves)."""
    upper = branch == "upper"
    inside, outside = (g_f - bracket, g_f + bracket) if upper else (g_f + bracket,
                                                                                      g_f - bracket)
    states = [s for s in hb_states_at(ref, inside) if s.stable]
    if not states:
        return float("nan"), 0
    s0 = (max if upper else min)(states, key=lambda s: s.midspan_amplitude)
    y, a_ref, n = dns_seed(s0.y0, ref.n_modes, n_dns), float(s0.midspan_amplitude), 0

    def keeps(g, y, a_ref):
        d = steady_state(BeltProblem(p, model=model), g, n_modes=n_dns, y0=y)
        same = d.converged and d.stable and (d.midspan_amplitude > 0.7 * a_ref if upper
                                             else d.midspan_amplitude < 1.5 * a_ref)
        return same, d

    ok, d = keeps(inside, y, a_ref)
    n += 1
    if not ok:
        return float("nan"), n
    y, a_ref = d.y0, float(d.midspan_amplitude)
    ok_out, _ = keeps(outside, y, a_ref)
    n += 1
    if ok_out:
        return float("nan"), n
    a, b = inside, outside
    while abs(b - a) > tol:
        m = 0.5 * (a + b)
        ok, d = keeps(m, y, a_ref)
        n += 1
        if ok:
            a, y, a_ref = m, d.y0, float(d.midspan_amplitude)
        else:
            b = m
    return 0.5 * (a + b), n


def md_table(head, body):
    """A Markdown table of the header cells head and the rows body (lists of strings)."""
    return "\n".join(["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
                     + ["| " + " | ".join(b) + " |" for b in body])


def num(v, fmt):
    """v in the format fmt, or "—" where it is not finite."""
    return format(v, fmt) if np.isfinite(v) else "—"


def value_range(vals, fmt):
    """'a to b' in the format fmt over the finite values, or the one value when both ends print alike ('n/a' if
    none)."""
    vals = [v for v in vals if np.isfinite(v)]
    if not vals:
        return "n/a"
    a, b = format(min(vals), fmt), format(max(vals), fmt)
    return a if a == b else f"{a} to {b}"


@dataclass(frozen=True)
class GoalTable:
    """The result of :func:`goal_table`: ``results`` (one dict per case), ``Ms`` (the first-order truncations),
    ``rows`` and ``comments`` (the file multimode_table.csv), ``curves`` (file name -> curve), ``glue``."""

    results: list
    Ms: list
    rows: list
    comments: list
    curves: dict
    glue: dict
    g_res: float
    M_limit: int


@_quiet
def goal_table(settings: Settings) -> GoalTable:
    """The chapter's tables: every case against converged HB, with the checks of convergence in M and (N, H), of the
    resolution of the curves, and DNS (the module docstring; the chapter states each criterion).

    Parameters
    ----------
    settings : Settings

    Returns
    -------
    GoalTable
    """
    if not isinstance(settings, Settings):
        raise ValueError(f"settings = {settings!r} is not allowed; allowed: a beltvib.studies.multimode.Settings")
    (cases, e1, r1, model, M_values, M_limit, M_rule, n_gamma, n_gamma_check, hb_levels, hb_peak_tol, hb_fold_tol,
     hb_peak_tol_decide, hb_fold_tol_decide, hb_decide_extra, hb_margin, ms_top, goal_peak, goal_fold, extras,
     overlay_case, dns_modes, dns_per_forcing, dns_check_extra, dns_folds, dns_fold_bracket, dns_fold_tol, backbone,
     backbone_Ee, backbone_mu, backbone_ratio, goal_backbone, backbone_M, galerkin_N, order2_M, n_gamma2,
     order2_extra_M, order2_extra_cases, order2_check_case, n_gamma2_check) = (getattr(settings, k) for k in
     SETTINGS)
    G, curves = {}, {}

    def glue(key, value, display=False):
        G[key] = value

    T = time.process_time
    g_res = float(resonance_speeds(r1, 1, 1))     # Omega = omega_1 (eqs. 6, 23)

    def case_params(Ee_, Ev_, conv_, scale=1.0):
        return BeltParameters(Ee=Ee_, Ev=Ev_, e1=e1 * scale, r1=r1, forcing_convention=conv_)

    LIMIT = dict(peak=goal_peak, lower=goal_fold, upper=goal_fold)
    QS = ("peak", "lower", "upper")

    def scored(c, ref_s, res, clean_folds=False):
        """The curve c against the reference summary ref_s (beltvib.studies.goal): its differences, with the goal
        verdict against a reference resolved to res (clean_folds: the curve must have no fold beyond the two)."""
        d = goal.differences(c, ref_s)
        v = goal.goal_verdict(d, res, LIMIT, clean=(d["n_folds"] == 2) if clean_folds else True)
        d.update(met=v.met, decided=v.decided, word=v.word, converged=c.converged)
        return d

    results, timing, timing1, timing2, timing_dns = [], {}, {}, {}, {}
    Ms = sorted(set(M_values) | {M_limit})
    for ci, (Ee_, Ev_, conv_) in enumerate(cases):
        p = case_params(Ee_, Ev_, conv_)
        # the single-mode folds set the span of the theory's curves; with the printed forcing on a stiff belt its upper
        # fold lies beyond gamma = 0.4: then it is sought up to ms_top
        single = multimode.continuation(p, (0.1, 0.4), M=0, n_gamma=n_gamma)
        if single.folds.size < 2:
            single = multimode.continuation(p, (0.1, ms_top), M=0, n_gamma=n_gamma)
        lo0 = float(np.min(single.folds))
        # where the single-mode upper branch does not end below ms_top, the curves are followed up to ms_top
        span_ms = (lo0 - 0.02, float(np.max(single.folds)) + 0.01 if single.folds.size >= 2 else ms_top)
        t1 = T()
        mm = {M_: multimode.continuation(p, span_ms, M=M_, n_gamma=n_gamma) for M_ in Ms}
        timing1[ci] = T() - t1
        # HB and order 2 on a span that ends hb_margin past the converged-in-M upper fold (HB's lies within a few
        # thousandths of it; the HB check below fails if its upper fold is not on the span)
        span = (span_ms[0], min(span_ms[1], readout.fold_pair(mm[M_limit]).upper + hb_margin))
        t2 = T()
        mm2 = {M_: multimode.continuation(p, span, M=M_, n_gamma=n_gamma2, order=2) for M_ in order2_M}
        timing2[ci] = T() - t2
        t0 = T()
        hb, summ = [], []
        res = dict(peak=hb_peak_tol, lower=hb_fold_tol, upper=hb_fold_tol)
        refined, n_at_refine = False, 0
        for N_, H_ in hb_levels:   # refine until two consecutive levels agree (the stated criterion)
            # peak and folds need no stability: "none" (the overlay and DNS cases are computed once more with it below)
            if len(hb) < 2:   # the first two levels over the whole span (the second is the DNS folds' model below)
                hb.append(hb_continuation(BeltProblem(p, model=model), span, n_modes=N_, harmonics=H_,
                                          stability="none"))
                summ.append(goal.summary(hb[-1]))
            else:             # the finer ones near the peak and the folds only, seeded from the level before
                lv = goal.local_level(BeltProblem(p, model=model), span, hb[-1], summ[-1], N_, H_, stability="none")
                hb.append(lv.curve)
                summ.append(lv.summary)
            if len(hb) < 2:
                continue
            ref_s, ch = summ[-1], readout.changes(summ[-1], summ[-2], absolute=("lower", "upper"))
            hb_ok = bool(hb[-1].converged and readout.agree(ch, res))
            if not hb_ok and not (refined and len(hb) - n_at_refine >= hb_decide_extra):
                continue
            # converged: are the goal verdicts decided at this resolution? If one is not, refine on to the tighter
            # tolerances (one more level at least) for the quantities it rests on
            undecided = [1 for c in mm.values() if not scored(c, ref_s, res)["decided"]] + \
                        [1 for c in mm2.values() if not scored(c, ref_s, res, clean_folds=True)["decided"]]
            if not undecided or (refined and len(hb) - n_at_refine >= hb_decide_extra):
                break
            if not refined:
                refined, n_at_refine = True, len(hb)
                res = dict(peak=hb_peak_tol_decide, lower=hb_fold_tol_decide, upper=hb_fold_tol_decide)
        ref = hb[-1]
        ref_s = summ[-1]
        ch = readout.changes(summ[-1], summ[-2], absolute=("lower", "upper"))
        base = dict(peak=hb_peak_tol, lower=hb_fold_tol, upper=hb_fold_tol)
        hb_ok = bool(ref.converged and readout.agree(ch, base))   # the chapter's criterion
        # the reference's resolution: the tolerance its last two levels met (or, where they did not, their change)
        resol = {q: max(res[q], ch[q]) if np.isfinite(ch[q]) else float("inf") for q in ch}
        timing[ci] = T() - t0
        curves[f"hb_case{ci}.csv"] = ref
        diffs = {M_: scored(c, ref_s, resol) for M_, c in mm.items()}
        diffs2 = {M_: scored(c, ref_s, resol, clean_folds=True) for M_, c in mm2.items()}
        for M_, c in mm.items():
            curves[f"mm_case{ci}_M{M_}.csv"] = c
        for M_, c in mm2.items():
            curves[f"mm2_case{ci}_M{M_}.csv"] = c
        results.append(dict(Ee=Ee_, Ev=Ev_, conv=conv_, p=p, span=span, span_ms=span_ms, mm=mm, hb_peak=ref_s["peak"],
                            hb_lo=ref_s["lower"], hb_hi=ref_s["upper"], hb_ref=ref, hb_same=None, mm2=mm2,
                            diffs2=diffs2,
                            met2=[M_ for M_ in order2_M if diffs2[M_]["met"]], dns=None,
                            hb_level=(ref.n_modes, ref.harmonics), hb_prev=(hb[-2].n_modes, hb[-2].harmonics),
                            hb_change=ch, hb_ok=hb_ok, refined=refined, resol=resol, diffs=diffs, ref_s=ref_s,
                            met=[M_ for M_ in Ms if diffs[M_]["met"]], M_rule=None))
        # the HB level with the overlay's N (DNS folds with dns_modes sine modes are compared with the same model)
        same = [(c, s_) for c, s_ in zip(hb, summ) if c.n_modes == dns_modes]
        results[-1]["hb_same"] = same[-1] if same else (ref, ref_s)
        del hb

    lab = lambda r: f"Eₑ = {r['Ee']:g}, Eᵥ = {r['Ev']:g} ({r['conv']})"
    # is M_limit converged? The rule of beltvib.numerics.readout (that of multimode.continuation without M): M_limit,
    # M_limit + 1, ... until two successive truncations agree (peak and both folds, relative, multimode.M_RTOL); on the
    # case whose peak moves most from M = 3 to M_limit (the slowest convergence in M among the table's truncations)
    t_rule = T()
    M_prev = max(M_ for M_ in Ms if M_ < M_limit)
    move = lambda i: abs(results[i]["diffs"][M_limit]["value"] / results[i]["diffs"][M_prev]["value"] - 1) \
        if np.isfinite(results[i]["diffs"][M_prev]["value"]) and np.isfinite(results[i]["diffs"][M_limit]["value"]) \
        else -1.0
    rule_case = max(range(len(results)), key=move) if M_rule else None
    # every case's converged-in-M first order: the rule from M_limit on (M_rule), else M_limit itself
    for r in results:
        if M_rule:
            m_rule = readout.converged_reference(
                lambda M_, r=r: r["mm"][M_] if M_ in r["mm"] else multimode.continuation(r["p"], r["span_ms"], M=M_,
                                                                                         n_gamma=n_gamma),
                range(M_limit, multimode.MAX_MODE // 2 + 1), goal.summary, {q: multimode.M_RTOL for q in QS})
            r["M_rule"] = dict(M=m_rule.level, converged=m_rule.converged, change=max(m_rule.last_change.values()),
                               first_change=max(m_rule.changes[0].values()),
                               peak_shift=m_rule.summary["peak"] / goal.summary(r["mm"][M_limit])["peak"] - 1)
            r["M_inf"], r["mm_inf"] = m_rule.level, m_rule.value
            r["diffs_inf"] = scored(m_rule.value, r["ref_s"], r["resol"])
        else:
            r["M_inf"], r["mm_inf"], r["diffs_inf"] = M_limit, r["mm"][M_limit], r["diffs"][M_limit]
    t_rule = T() - t_rule
    # the resolution of the first-order curves: every truncation of the table once more at n_gamma_check, on the case of
    # the M rule (the slowest in M); peak and folds must not move by more than the tightest
    # resolution a verdict is decided to (hb_peak_tol_decide, hb_fold_tol_decide)
    t_res = T()
    res_chk = {}
    if M_rule and n_gamma_check != n_gamma:
        r = results[rule_case]
        for M_ in Ms:
            fine = goal.summary(multimode.continuation(r["p"], r["span_ms"], M=M_, n_gamma=n_gamma_check))
            res_chk[M_] = readout.changes(goal.summary(r["mm"][M_]), fine, absolute=("lower", "upper"))
    t_res = T() - t_res
    # DNS at the HB peak speed, from the HB orbit there, with the reference's sine modes (shooting on the period map):
    # on one case per forcing, that whose HB reference needed the finest level (ties: the larger peak), both folds too
    dns_idx = sorted({max((i for i, r in enumerate(results) if r["conv"] == cv),
                          key=lambda i: (results[i]["hb_level"], results[i]["hb_peak"]))
                      for cv in sorted({r["conv"] for r in results})}) if dns_per_forcing else []
    for k_, ci in enumerate(dns_idx):
        r = results[ci]
        t3 = T()
        p, ref = r["p"], r["hb_ref"]
        pk_ref = readout.peak(ref)                  # the peak located at its speed (not at the nearest grid point)
        i_pk, g_pk = pk_ref.index, float(pk_ref.gamma)
        st_pk = periodic_state(BeltProblem(p, model=model), g_pk, n_modes=ref.n_modes, harmonics=ref.harmonics,
                               x0=ref.coefficients[i_pk])
        n_dns = ref.n_modes
        d_pk = steady_state(BeltProblem(p, model=model), g_pk, n_modes=n_dns,
                            y0=dns_seed(st_pk.y0, ref.n_modes, n_dns), options=ShootingOptions(prefer_stable=False))
        dns = dict(gamma=g_pk, n_modes=n_dns, value=float(d_pk.midspan_amplitude), hb=float(st_pk.midspan_amplitude),
                   converged=bool(d_pk.converged), stable=bool(d_pk.stable))
        if k_ == 0:   # the DNS's own modal convergence, on the first DNS case
            n_chk = n_dns + dns_check_extra
            d_chk = steady_state(BeltProblem(p, model=model), g_pk, n_modes=n_chk,
                                 y0=dns_seed(st_pk.y0, ref.n_modes, n_chk),
                                 options=ShootingOptions(prefer_stable=False))
            dns.update(check_modes=n_chk, check_value=float(d_chk.midspan_amplitude),
                       check_converged=bool(d_chk.converged))
        if dns_folds:   # both folds by DNS with dns_modes sine modes, against the HB level of the same N
            hb_same, s_same = r["hb_same"]
            dns["lower"], n_lo = dns_fold(p, hb_same, s_same["lower"], "lower", dns_modes, dns_fold_bracket,
                                          dns_fold_tol, model)
            dns["upper"], n_hi = dns_fold(p, hb_same, s_same["upper"], "upper", dns_modes, dns_fold_bracket,
                                          dns_fold_tol, model)
            dns.update(fold_solves=n_lo + n_hi, hb_lower=s_same["lower"], hb_upper=s_same["upper"],
                       hb_level=(hb_same.n_modes, hb_same.harmonics))
        else:
            dns["lower"] = dns["upper"] = dns["hb_lower"] = dns["hb_upper"] = float("nan")
        r["dns"] = dns
        timing_dns[ci] = T() - t3
    if extras:   # the overlay draws stable/unstable parts and seeds its DNS from stable orbits: HB with stability
        r = results[overlay_case]
        r["hb_ref"] = hb_continuation(BeltProblem(r["p"], model=model), r["span"], n_modes=r["hb_ref"].n_modes,
                                      harmonics=r["hb_ref"].harmonics)
    rows = []
    for ci, r in enumerate(results):
        dn = r["dns"] or {}
        for order, dd in ((1, r["diffs"]), (2, r["diffs2"])):
            for M_, d in dd.items():
                rows.append({"Ee": r["Ee"], "Ev": r["Ev"], "forcing": r["conv"], "order": order, "M": M_,
                             "peak": d["value"],
                             "lower_fold": d["lower_fold"], "upper_fold": d["upper_fold"], "n_folds": d["n_folds"],
                             "hb_peak": r["hb_peak"], "hb_lower_fold": r["hb_lo"], "hb_upper_fold": r["hb_hi"],
                             "hb_N": r["hb_level"][0], "hb_H": r["hb_level"][1], "peak_rel_diff": d["peak"],
                             "stable_peak_rel_diff": d["stable_peak"], "lower_diff": d["lower"],
                             "upper_diff": d["upper"],
                             "goal": d["word"], "dns_peak": dn.get("value", float("nan")),
                             "dns_lower_fold": dn.get("lower", float("nan")),
                             "dns_upper_fold": dn.get("upper", float("nan"))})
    table_comments = ([f"multimode (order 1 and 2) vs converged harmonic balance (levels {hb_levels}, refined until "
                       f"two agree: peak {hb_peak_tol!r}, folds {hb_fold_tol!r}; where a goal verdict is within "
                       f"that of its limit, "
                       f"on to peak {hb_peak_tol_decide!r}, folds {hb_fold_tol_decide!r}); goal: peak {goal_peak!r} "
                       f"(relative), folds {goal_fold!r}, verdict met / not met / undecided; DNS at the HB peak speed "
                       f"(the HB reference's N) on one case per forcing, nan elsewhere; midspan amplitude max over tau "
                       f"of |w(1/2, tau)|; e1={e1!r} r1={r1!r} model={model}"])

    case_head = ["$E_e$", "$E_v$", "forcing"]
    case_cols = lambda r: [f"{r['Ee']:g}", f"{r['Ev']:g}", r["conv"]]
    theory_head = case_head + [f"M = {M_}" for M_ in Ms] + [f"order 2, M = {M_}" for M_ in order2_M]
    theory_cols = lambda r, key, f: case_cols(r) + [f(r["diffs"][M_][key]) for M_ in Ms] + \
        [f(r["diffs2"][M_][key]) for M_ in order2_M]
    tables = {
        "hb": md_table(case_head + ["HB peak", "lower fold", "upper fold", "(N, H)", "peak change", "fold change"],
                       [case_cols(r) + [f"{r['hb_peak']:.6f}", f"{r['hb_lo']:.5f}", f"{r['hb_hi']:.5f}",
                                        f"({r['hb_level'][0]}, {r['hb_level'][1]})", f"{r['hb_change']['peak']:.1e}",
                                        f"{max(r['hb_change']['lower'], r['hb_change']['upper']):.1e}"]
                                       for r in results]),
        "peak": md_table(theory_head, [theory_cols(r, "peak", lambda v: num(100 * v, "+.2f")) for r in results]),
        "lower": md_table(theory_head, [theory_cols(r, "lower", lambda v: num(v, "+.5f")) for r in results]),
        "upper": md_table(theory_head, [theory_cols(r, "upper", lambda v: num(v, "+.5f")) for r in results]),
        "verdict": md_table(theory_head, [theory_cols(r, "word", str) for r in results]),
    }
    for key_, t_ in tables.items():
        glue(f"mm_table_{key_}", Markdown(t_), display=False)
    dns_rows = [r for r in results if r["dns"] is not None]
    glue("mm_table_dns", Markdown(md_table(
        case_head + ["DNS peak", "vs HB (%)", "N", "lower fold vs HB", "upper fold vs HB"],
        [case_cols(r) + [num(r["dns"]["value"], ".6f"), num(100 * (r["dns"]["value"] / r["hb_peak"] - 1), "+.3f"),
                         str(r["dns"]["n_modes"]), num(r["dns"]["lower"] - r["dns"]["hb_lower"], "+.1e"),
                         num(r["dns"]["upper"] - r["dns"]["hb_upper"], "+.1e")] for r in dns_rows])), display=False)
    glue("mm_hb_levels", ", ".join(str(tuple(v)) for v in hb_levels), display=False)
    glue("mm_hb_peak_tol", hb_peak_tol, display=False)
    glue("mm_hb_fold_tol", hb_fold_tol, display=False)
    glue("mm_goal_peak_pct", 100 * goal_peak, display=False)
    glue("mm_goal_fold", goal_fold, display=False)
    glue("mm_hb_local_half", goal.LOCAL_HALF_WIDTH, display=False)
    all_hb_ok = all(r["hb_ok"] for r in results)
    n_hb_ok = sum(1 for r in results if r["hb_ok"])
    glue("mm_hb_all_ok", "all converged" if all_hb_ok else
         f"{n_hb_ok} of {len(results)} converged by the chapter's criterion; the verdicts on the others are judged "
         "against their own last change (the table)", display=False)
    lim = [r["diffs_inf"] for r in results]
    glue("mm_Minf_peak_range", value_range([d["peak"] for d in lim], "+.2%"), display=False)
    glue("mm_Minf_upper_range", value_range([d["upper"] for d in lim], "+.5f"), display=False)
    glue("mm_Minf_lower_range", value_range([d["lower"] for d in lim], "+.5f"), display=False)
    m0 = [r["diffs"][0] for r in results]
    glue("mm_M0_peak_range", value_range([d["peak"] for d in m0], "+.2%"), display=False)
    glue("mm_M0_upper_range", value_range([d["upper"] for d in m0], "+.5f"), display=False)
    # the same per forcing convention (the report cites both): keys ..._derived and ..._printed
    for conv_ in FORCING_CONVENTIONS:
        sub = [r for r in results if r["conv"] == conv_]
        if not sub:
            continue
        for key_, M_, q, fmt in (("mm_M0_peak_range", 0, "peak", "+.2%"), ("mm_M0_upper_range", 0, "upper", "+.5f"),
                                 ("mm_Minf_peak_range", None, "peak", "+.2%"),
                                 ("mm_Minf_lower_range", None, "lower", "+.5f"),
                                 ("mm_Minf_upper_range", None, "upper", "+.5f")):
            glue(f"{key_}_{conv_}", value_range([(r["diffs_inf"] if M_ is None else r["diffs"][M_])[q] for r in sub],
                                                fmt), display=False)
        glue(f"mm_n_cases_{conv_}", len(sub), display=False)
        glue(f"mm_n_met_{conv_}", sum(1 for r in sub if r["met"]), display=False)
        glue(f"mm_n_limit_met_{conv_}", sum(1 for r in sub if r["diffs_inf"]["met"]), display=False)
        glue(f"mm2_n_met_{conv_}", sum(1 for r in sub if r["met2"]), display=False)
        glue(f"mm_met_list_{conv_}", "; ".join(f"Eₑ = {r['Ee']:g}, Eᵥ = {r['Ev']:g}: M = "
                                               + ", ".join(map(str, r["met"]))
                                               for r in sub if r["met"]) or "none", display=False)
        glue(f"mm2_stable_peak_range_{conv_}",
             value_range([r["diffs2"][order2_M[0]]["stable_peak"] for r in sub], "+.2%"),
             display=False)
    met_at = {f"Eₑ = {r['Ee']:g}, Eᵥ = {r['Ev']:g} ({r['conv']})": r["met"] for r in results}
    n_met = sum(1 for r in results if r["met"])
    glue("mm_n_met", n_met, display=False)
    glue("mm_n_cases", len(results), display=False)
    glue("mm_met_list", "; ".join(f"{lab(r)}: M = " + ", ".join(str(M_) + ("" if r["diffs"][M_]["decided"]
                                                                           else " (undecided)")
                                                            for M_ in r["met"]) for r in results if r["met"]) or "none",
         display=False)
    glue("mm_unmet_list", "; ".join(k for k, v in met_at.items() if not v) or "none", display=False)
    limit_met = [r for r in results if r["diffs_inf"]["met"]]
    glue("mm_n_limit_met", len(limit_met), display=False)
    # the verdict words of the report's rows, from the numbers (readout.share_verdict / verdict / worst_verdict)
    glue("mm_limit_met_word", readout.share_verdict(len(limit_met), len(results)), display=False)
    glue("mm_any_met_word", readout.share_verdict(n_met, len(results)), display=False)
    gap = [1 - abs(r["diffs_inf"]["peak"]) / abs(r["diffs"][0]["peak"]) for r in results if r["diffs"][0]["peak"]]
    glue("mm_gap_closed_range", value_range([100 * v for v in gap], ".0f") + " %", display=False)
    glue("mm_M_limit", M_limit, display=False)
    # M_limit against the rule (M_limit + 1, ... until two agree by multimode.M_RTOL): per case, the M where it is met,
    # the change M_limit -> M_limit + 1 and how far the peak moves from M_limit to that M
    rr = results[rule_case] if M_rule else None
    n_conv = sum(1 for r in results if M_rule and r["M_rule"]["converged"])
    glue("mm_M_inf_range", value_range([r["M_inf"] for r in results], "d").replace(" to ", "-"), display=False)
    glue("mm_M_rule_text", "not applied in this run (M_rule = False): M_∞ is M = " + str(M_limit) if not M_rule else
         f"applied to every case from M = {M_limit} on: met at M = "
         + value_range([r["M_inf"] for r in results], "d").replace(" to ", "-")
         + f" in {n_conv} of {len(results)} cases"
         + ("" if n_conv == len(results) else f" (the others not met up to M = {multimode.MAX_MODE // 2})")
         + f"; the peak moves by {value_range([r['M_rule']['peak_shift'] for r in results], '+.2%')} from M = "
         f"{M_limit}, most at {lab(max(results, key=lambda r: abs(r['M_rule']['peak_shift'])))}; M = {M_limit} → "
         f"{M_limit + 1} changes the slowest case in M ({lab(rr)}, whose peak moves most from M = {M_prev} to "
         f"{M_limit}: {100 * move(rule_case):.1f} %) by {rr['M_rule']['first_change']:.1e}",
         display=False)
    glue("mm_M_rule_tol", multimode.M_RTOL, display=False)
    glue("mm_M_rule_shift_range", value_range([r["M_rule"]["peak_shift"] for r in results], "+.2%") if M_rule
         else "n/a (not checked)", display=False)
    glue("mm_M_rule_time", t_rule, display=False)
    glue("mm_n_gamma", n_gamma, display=False)
    glue("mm_n_gamma_check", n_gamma_check, display=False)
    if res_chk:
        pk_ch = max(ch_["peak"] for ch_ in res_chk.values())
        fo_ch = max(max(ch_["lower"], ch_["upper"]) for ch_ in res_chk.values())
        ok_res = pk_ch < hb_peak_tol_decide and fo_ch < hb_fold_tol_decide
        glue("mm_res_check_text", f"at {lab(results[rule_case])}, every truncation M = {', '.join(map(str, Ms))} "
             f"followed once more with {n_gamma_check} speeds per span moves its peak by at most {pk_ch:.1e} "
             "(relative) "
             f"and its folds by at most {fo_ch:.1e} in γ: " + ("below the tightest resolution a verdict is decided to "
             f"({hb_peak_tol_decide:.0e} and {hb_fold_tol_decide:.0e}), so the coarser curves decide the same verdicts"
             if ok_res else f"NOT below the tightest resolution a verdict is decided to ({hb_peak_tol_decide:.0e} and "
             f"{hb_fold_tol_decide:.0e}): the coarser curves do not resolve every verdict"), display=False)
    else:
        glue("mm_res_check_text", "not checked in this run", display=False)
    glue("mm_res_check_time", t_res, display=False)
    loops_all = [f"{lab(r)}: " + ", ".join(f"{'order 2, ' if o == 2 else ''}M = {M_} ({d['n_folds']} folds)"
                                           for o, dd in ((1, r["diffs"]), (2, r["diffs2"])) for M_, d in dd.items()
                                           if d["n_folds"] > 2) for r in results]
    loops_all = [t for t in loops_all if not t.endswith(": ")]
    glue("mm_loops_all", "; ".join(loops_all) or "none", display=False)
    sp_list = [f"{lab(r)}, {'order 2, ' if o == 2 else ''}M = {M_}: {d['stable_peak']:+.2%} "
               f"(all branches {d['peak']:+.2%})"
               for r in results for o, dd in ((1, r["diffs"]), (2, r["diffs2"])) for M_, d in dd.items()
               if np.isfinite(d["peak"]) and abs(d["stable_peak"] - d["peak"]) > 1e-4]
    glue("mm_stable_peak_list", "; ".join(sp_list) or "nowhere", display=False)
    glue("mm_Mlimit_h", 2 * M_limit + 1, display=False)
    glue("mm_hb_time_max", max(timing.values()), display=False)
    sign_cases = [f"Eₑ = {r['Ee']:g}, Eᵥ = {r['Ev']:g}" for r in results
                  if len({np.sign(r['diffs'][M_]['peak']) for M_ in Ms if np.isfinite(r['diffs'][M_]['peak'])}) > 1]
    glue("mm_sign_change", ("the peak error changes sign with M for " + "; ".join(sign_cases)) if sign_cases
         else "the peak error keeps its sign in every case", display=False)
    glue("mm_M3_to_Minf", float(100 * np.nanmax([abs(r["diffs_inf"]["peak"] - r["diffs"][3]["peak"])
                                                 for r in results]))
         if 3 in Ms else float("nan"), display=False)
    # the second order (37''): its errors and fold counts, the resolution check, the verdict per case
    M2 = order2_M[0]


    def order2_texts(M2_):
        """The sentences on the second order at M = M2_: the cases with only the two folds, the cases with loops."""
        d2 = [(r, r["diffs2"][M2_]) for r in results]
        clean = [(r, d) for r, d in d2 if d["n_folds"] == 2]
        loops = [(r, d) for r, d in d2 if d["n_folds"] != 2]
        if clean:
            fmax = max(max(abs(d["lower"]), abs(d["upper"])) for _, d in clean)
            f1 = value_range([max(abs(r["diffs"][M2_]["lower"]), abs(r["diffs"][M2_]["upper"])) for r, _ in clean],
                             ".4f") \
                if M2_ in Ms else "not in the table"
            clean_text = (f"Where the second-order curve at M = {M2_} has only the two folds of the primary resonance "
                          f"({len(clean)} of {len(results)} cases), it puts both folds within {fmax:.4f} of HB "
                          f"(first order at the same M: {f1}), but its peak is off by "
                          f"{value_range([d['peak'] for _, d in clean], '+.2%')}.")
        else:
            fmax = float("nan")
            clean_text = (f"In none of the {len(results)} cases has the second-order curve at M = {M2_} only the two "
                          "folds of "
                          "the primary resonance.")
        loop_list = "; ".join(f"{lab(r)}: {d['n_folds']} folds" for r, d in loops)
        loops_text = (f"In {len(loops)} cases ({loop_list}; peak {value_range([d['peak'] for _, d in loops], '+.2%')} "
                      f"over all branches, {value_range([d['stable_peak'] for _, d in loops], '+.2%')} over the stable "
                      "states) the curve forms loops and further folds that HB does not have; the larger peak lies "
                      "on an unstable loop.") \
            if loops else \
            "In no case does it form loops or further folds."
        return d2, clean, loops, fmax, clean_text, loops_text


    d2, clean, loops, fmax2, clean_text, loops_text = order2_texts(M2)
    glue("mm2_M", M2, display=False)
    glue("mm2_n_gamma", n_gamma2, display=False)
    glue("mm2_n_clean", len(clean), display=False)
    glue("mm2_fold_max", fmax2, display=False)
    glue("mm1_fold_range_clean", value_range([max(abs(r["diffs"][M2]["lower"]), abs(r["diffs"][M2]["upper"]))
                                              for r, _ in clean],
                                             ".4f") if clean else "n/a (no case without loops)", display=False)
    glue("mm2_peak_range", value_range([d["peak"] for _, d in d2], "+.2%"), display=False)
    glue("mm2_peak_range_clean", value_range([d["peak"] for _, d in clean], "+.2%") if clean else "n/a", display=False)
    glue("mm2_loop_list", "; ".join(f"{lab(r)}: {d['n_folds']} folds" for r, d in loops) or "none", display=False)
    glue("mm2_n_loops", len(loops), display=False)
    glue("mm2_clean_text", clean_text, display=False)
    glue("mm2_loops_text", loops_text, display=False)
    # the second-order summary in words from the numbers, over every case: the folds (the primary pair, loop folds
    # by) against the first order at the same M, and the peak over the stable states (what a sweep reaches)
    if M2 in Ms:
        f2 = [max(abs(d["lower"]), abs(d["upper"])) for _, d in d2]
        f1_ = [max(abs(r["diffs"][M2]["lower"]), abs(r["diffs"][M2]["upper"])) for r, _ in d2]
        n_closer = sum(1 for a, b in zip(f2, f1_) if np.isfinite(a) and np.isfinite(b) and a < b)
        glue("mm2_fold_words", ("closer in the folds than the first order at the same M" if n_closer == len(d2) else
                                f"closer in the folds in {n_closer} of {len(d2)} cases" if n_closer else
                                "not closer in the folds"), display=False)
    else:
        glue("mm2_fold_words", "not compared with the first order (M not in the table)", display=False)
    sp = [d["stable_peak"] for _, d in d2]
    glue("mm2_stable_peak_range", value_range(sp, "+.2%"), display=False)
    glue("mm2_stable_below_text", f"{sum(1 for v in sp if np.isfinite(v) and v < 0)} of {len(d2)}", display=False)
    # the further truncations of the second order (M = 2 once its curves are affordable): what they change
    more2 = []
    for M2_ in order2_M[1:]:
        _, c2_, l2_, _, ct_, lt_ = order2_texts(M2_)
        n_met_ = sum(1 for r in results if r["diffs2"][M2_]["met"])
        shift = value_range([r["diffs2"][M2_]["peak"] - r["diffs2"][M2]["peak"] for r in results], "+.2%")
        more2.append(f"{ct_} {lt_} From M = {M2} to M = {M2_} the second-order peak moves by {shift} of the HB peak; "
                     f"the goal is met at M = {M2_} in {n_met_} of {len(results)} cases.")
    glue("mm2_more_text", " ".join(more2) if more2 else
         f"The second order is in this table at M = {M2} only; M = 2 is below for some cases, with its cost.",
         display=False)
    n_met2 = sum(1 for r in results if r["met2"])
    glue("mm2_n_met", n_met2, display=False)
    glue("mm2_met_list", "; ".join(lab(r) for r in results if r["met2"]) or "none", display=False)
    glue("mm1_met_M2_list", "; ".join(lab(r) for r in results if M2 in r["met"]) or "none", display=False)
    glue("mm1_n_met_M2", sum(1 for r in results if M2 in r["met"]), display=False)
    glue("mm2_time_max", max(timing2.values()), display=False)
    glue("mm2_time_min", min(timing2.values()), display=False)
    glue("mm1_time_mean", sum(timing1.values()) / len(timing1) / len(Ms), display=False)
    # DNS at the HB peak speed (one case per forcing): against HB there, and the theory's peaks against it
    dn_all = [r for r in results if r["dns"] is not None]
    dn_ok = [r for r in dn_all if r["dns"]["converged"]]
    glue("mm_dns_cases", "; ".join(lab(r) for r in dn_all) or "none", display=False)
    glue("mm_dns_n_cases", len(dn_all), display=False)
    glue("mm_n_no_dns", len(results) - len(dn_all), display=False)
    glue("mm_dns_peak_n", len(dn_ok), display=False)
    glue("mm_dns_peak_dev", 100 * max(abs(r["dns"]["value"] / r["hb_peak"] - 1) for r in dn_ok) if dn_ok
         else float("nan"),
         display=False)
    glue("mm_dns_peak_unstable", "; ".join(lab(r) for r in dn_ok if not r["dns"]["stable"]) or "none", display=False)
    glue("mm_dns_Minf_range", value_range([r["diffs_inf"]["value"] / r["dns"]["value"] - 1 for r in dn_ok], "+.2%")
         if dn_ok else "n/a", display=False)
    glue("mm_dns_N", value_range([r["dns"]["n_modes"] for r in dn_all], "d"), display=False)
    glue("mm_dns_time_max", max(timing_dns.values()) if timing_dns else float("nan"), display=False)
    fold_dev = [abs(r["dns"][q] - r["dns"]["hb_" + q]) for r in dn_all for q in ("lower", "upper")]
    fold_ok = [v for v in fold_dev if np.isfinite(v)]
    # "agrees" within the HB reference's tolerances, "agrees partly" within the accuracy goal only
    dns_words = [readout.verdict(r["dns"]["value"], r["hb_peak"], hb_peak_tol, partial=goal_peak) for r in dn_ok]
    dns_words += [readout.verdict(v, 0.0, hb_fold_tol, relative=False, partial=goal_fold)
                  for v in fold_ok] if dns_folds else []
    glue("mm_dns_word", readout.worst_verdict(*dns_words) if dns_words else "not computed", display=False)
    glue("mm_dns_peak_tol_pct", 100 * hb_peak_tol, display=False)
    glue("mm_dns_fold_tol_abs", hb_fold_tol, display=False)
    shift = [abs(r["dns"]["hb_" + q] - r["hb_" + ("lo" if q == "lower" else "hi")]) for r in dn_all
             for q in ("lower", "upper")]
    glue("mm_dns_fold_ref_shift", float(np.nanmax(shift)) if dns_folds and shift else float("nan"), display=False)
    glue("mm_dns_fold_n", len(fold_ok), display=False)
    glue("mm_dns_fold_total", len(fold_dev) if dns_folds else 0, display=False)
    glue("mm_dns_fold_dev", max(fold_ok) if fold_ok else float("nan"), display=False)
    glue("mm_dns_fold_tol", dns_fold_tol, display=False)
    glue("mm_dns_modes", dns_modes, display=False)
    glue("mm_dns_fold_solves", sum(r["dns"].get("fold_solves", 0) for r in dn_all), display=False)
    rc_ = dn_all[0]["dns"] if dn_all else {}
    glue("mm_dns_check_case", lab(dn_all[0]) if dn_all else "n/a", display=False)
    glue("mm_dns_check_N", f"{rc_['n_modes']} and {rc_['check_modes']}" if rc_ else "n/a", display=False)
    glue("mm_dns_check_change", abs(rc_["check_value"] / rc_["value"] - 1)
         if rc_ and rc_["converged"] and rc_["check_converged"]
         else float("nan"), display=False)
    # which goal verdicts the reference's resolution decides
    verdicts_all = [(r, o, M_, d) for r in results for o, dd in ((1, r["diffs"]), (2, r["diffs2"]))
                    for M_, d in dd.items()]
    undecided = [f"{lab(r)}, order {o}, M = {M_}" for r, o, M_, d in verdicts_all if d["word"] == "undecided"]
    glue("mm_n_verdicts", len(verdicts_all), display=False)
    glue("mm_n_undecided", len(undecided), display=False)
    glue("mm_undecided_list", "; ".join(undecided) or "none", display=False)
    ref_list = [r for r in results if r["refined"]]
    glue("mm_refined_text", ("refined for a verdict within the tolerances of its limit: " + "; ".join(
        f"{lab(r)} to {r['hb_level']} (last change: peak {r['hb_change']['peak']:.1e}, "
        f"folds {r['hb_change']['lower']:.1e} "
        f"and {r['hb_change']['upper']:.1e})" for r in ref_list)) if ref_list
         else "no reference needed refining for a verdict", display=False)
    glue("mm_hb_peak_tol_decide", hb_peak_tol_decide, display=False)
    glue("mm_hb_fold_tol_decide", hb_fold_tol_decide, display=False)
    glue("mm_hb_decide_extra", hb_decide_extra, display=False)
    glue("mm_hb_margin", hb_margin, display=False)
    glue("mm_ms_top", ms_top, display=False)
    beyond = [f"{lab(r)}: " + (f"at γ = {r['diffs'][0]['upper_fold']:.4f}" if r["diffs"][0]["n_folds"] >= 2
                               else f"none below γ = {ms_top:g}, the upper branch does not end")
              for r in results if r["span_ms"][1] > 0.41]
    glue("mm_beyond_list", "; ".join(beyond) or "in no case", display=False)
    no_up = [lab(r) for r in results if r["diffs_inf"]["n_folds"] < 2]
    glue("mm_Minf_no_upper", "; ".join(no_up) or "none", display=False)
    t_chk = float("nan")
    if extras:   # the resolution check
        rc = results[order2_check_case]
        t_chk = time.process_time()
        chk = multimode.continuation(case_params(rc["Ee"], rc["Ev"], rc["conv"]), rc["span"], M=M2,
                                     n_gamma=n_gamma2_check,
                                     order=2)
        t_chk = time.process_time() - t_chk
        fine = rc["mm2"][M2]
        c_lo, c_hi = readout.fold_pair(chk)
        f_lo, f_hi = readout.fold_pair(fine)
        glue("mm2_check_case", lab(rc), display=False)
        glue("mm2_check_n", n_gamma2_check, display=False)
        glue("mm2_check_peak", abs(readout.peak(fine).value / readout.peak(chk).value - 1), display=False)
        glue("mm2_check_fold", max(abs(c_lo - f_lo), abs(c_hi - f_hi)), display=False)
        glue("mm2_check_nfolds", f"{fine.folds.size} and {chk.folds.size}", display=False)
    glue("mm_hb_levels_used", "; ".join(f"{lab(r)}: {r['hb_prev']} → {r['hb_level']}" for r in results),
         display=False)
    glue("mm_time_cases", "; ".join(f"{lab(r)}: order 1 {timing1[ci]:.1f} s, order 2 {timing2[ci]:.1f} s, "
                                    f"HB {timing[ci]:.1f} s"
                                    + (f", DNS {timing_dns[ci]:.1f} s" if ci in timing_dns else "")
                                    for ci, r in enumerate(results)), display=False)
    glue("mm2_check_time", t_chk, display=False)
    if extras and order2_extra_cases:   # (the cell of the second order at M = 2)
        # the second order at a further truncation, on the cases it is affordable for (its cost is glued below)
        t_x = T()
        ex_lines = ["| $E_e$ | $E_v$ | forcing | quantity | order 2, M = " + f"{M2} | order 2, M = {order2_extra_M} |",
                    "|---|---|---|---|---|---|"]
        ex, t_each = [], []
        for ci in order2_extra_cases:
            r = results[ci]
            t_c = T()
            c = multimode.continuation(case_params(r["Ee"], r["Ev"], r["conv"]), r["span"], M=order2_extra_M,
                                       n_gamma=n_gamma2,
                                       order=2)
            t_each.append(T() - t_c)
            curves[f"mm2_case{ci}_M{order2_extra_M}.csv"] = c
            d = scored(c, dict(peak=r["hb_peak"], lower=r["hb_lo"], upper=r["hb_hi"]), r["resol"], clean_folds=True)
            ex.append((r, d))
            d1 = r["diffs2"][M2]
            for q, f in (("peak", lambda v: num(100 * v, "+.2f") + " %"), ("lower", lambda v: num(v, "+.5f")),
                         ("upper", lambda v: num(v, "+.5f")), ("n_folds", str), ("word", str)):
                name = {"peak": "peak", "lower": "lower fold", "upper": "upper fold", "n_folds": "folds",
                        "word": "goal"}[q]
                ex_lines.append(f"| {r['Ee']:g} | {r['Ev']:g} | {r['conv']} | {name} | {f(d1[q])} | {f(d[q])} |")
        t_x = T() - t_x
        glue("mm2x_table", Markdown("\n".join(ex_lines)), display=False)
        glue("mm2x_M", order2_extra_M, display=False)
        glue("mm2x_time", t_x / len(order2_extra_cases), display=False)
        glue("mm2x_time_range", value_range(t_each, ".0f"), display=False)
        cl = [(r, d) for r, d in ex if d["n_folds"] == 2]
        txt = []
        for r, d in ex:
            d1 = r["diffs2"][M2]
            if d["n_folds"] == 2:
                txt.append(f"at {lab(r)} the curve keeps only the two folds, its peak moves from {d1['peak']:+.2%} to "
                           f"{d['peak']:+.2%} and its folds are within {max(abs(d['lower']), abs(d['upper'])):.5f} "
                           "of HB "
                           f"(M = {M2}: {max(abs(d1['lower']), abs(d1['upper'])):.5f})")
            else:
                txt.append(f"at {lab(r)} it has {d['n_folds']} folds (M = {M2}: {d1['n_folds']}), "
                           f"peak {d['peak']:+.2%}")
        glue("mm2x_text", "; ".join(txt), display=False)
        glue("mm2x_n_met", sum(1 for _, d in ex if d["met"]), display=False)
        glue("mm2x_n", len(ex), display=False)
    return GoalTable(results=results, Ms=Ms, rows=rows, comments=table_comments, curves=curves, glue=G, g_res=g_res,
                     M_limit=M_limit)


@_quiet
def overlay_dns(table: GoalTable, overlay_case=0, dns_modes=16, model="full") -> dict:
    """DNS of the overlay case at three speeds between its HB folds, from the stable HB orbits there.

    Parameters
    ----------
    table : GoalTable
        Computed with ``extras`` (its overlay case's HB reference carries stability).
    overlay_case : int
        Index into the table's cases.
    dns_modes : int
        Sine modes of the DNS, >= 1.
    model : {"full", "quasi-static"}

    Returns
    -------
    dict
        "points" (one dict per DNS state: gamma, dns, hb, converged, stable) and "glue".
    """
    if not isinstance(table, GoalTable):
        raise ValueError(f"table = {table!r} is not allowed; allowed: a GoalTable")
    if not (isinstance(overlay_case, int) and 0 <= overlay_case < len(table.results)):
        raise ValueError(f"overlay_case = {overlay_case!r} is not allowed; allowed: 0 <= overlay_case < "
                         f"{len(table.results)}")
    check_mode_number(dns_modes, "dns_modes")
    r = table.results[overlay_case]
    p, ref = r["p"], r["hb_ref"]
    # DNS: independent route (time integration + Newton on the period map), started from the HB orbit
    g_dns = sorted({round(float(g), 5) for g in (r["hb_lo"] + 0.0015, 0.5 * (r["hb_lo"] + r["hb_hi"]),
                                                 r["hb_hi"] - 0.001)})
    dns = []
    t0 = time.process_time()
    for g in g_dns:
        for st in hb_states_at(ref, g):
            if not st.stable:
                continue
            d = steady_state(BeltProblem(p, model=model), g, n_modes=dns_modes,
                             y0=dns_seed(st.y0, ref.n_modes, dns_modes))
            dns.append(dict(gamma=g, dns=d.midspan_amplitude, hb=st.midspan_amplitude, converged=d.converged,
                            stable=d.stable))
    dns_time = time.process_time() - t0
    ok = [d for d in dns if d["converged"]]
    dev = [abs(d["dns"] / d["hb"] - 1) for d in ok]
    G = {"mm_dns_n": len(ok), "mm_dns_hb_max": 100 * max(dev) if dev else float("nan"), "mm_dns_time": dns_time,
         "mm_overlay_Ee": r["Ee"], "mm_overlay_Ev": r["Ev"]}
    return {"points": dns, "glue": G}


@_quiet
def backbone_study(settings: Settings) -> dict:
    """The undamped backbone (E_v = 0) against HB followed along the branch, at the detunings ``backbone_mu``.

    Parameters
    ----------
    settings : Settings

    Returns
    -------
    dict
        "rows" and "comments" (the file backbone.csv), "glue" (with the Markdown table "mm_backbone_table").
    """
    if not isinstance(settings, Settings):
        raise ValueError(f"settings = {settings!r} is not allowed; allowed: a beltvib.studies.multimode.Settings")
    s_ = settings
    e1, r1, model, hb_levels, n_gamma, M_limit = s_.e1, s_.r1, s_.model, s_.hb_levels, s_.n_gamma, s_.M_limit
    backbone_mu, backbone_ratio, backbone_Ee = s_.backbone_mu, s_.backbone_ratio, s_.backbone_Ee
    goal_backbone, backbone_M = s_.goal_backbone, s_.backbone_M
    G = {}
    T = time.process_time
    Nb, Hb = hb_levels[1]
    bb_rows, bb_worst, t_bb = [], {}, T()
    mu_goal = bbk.largest_goal_detuning(goal_backbone)
    mu_t = sorted(float(m_) for m_ in backbone_mu)
    n_path = int(np.ceil(np.log(mu_t[-1] / mu_t[0]) / np.log(backbone_ratio)))
    mu_path = np.unique(np.concatenate([np.geomspace(mu_t[0], mu_t[-1], n_path + 1), mu_t]))
    for Ee_b in backbone_Ee:
        pb = BeltParameters(Ee=Ee_b, Ev=0.0, e1=e1, r1=r1)
        g_path = bbk.detuning_speed(mu_path, r1)
        g_t = bbk.detuning_speed(np.array(mu_t), r1)
        curves_bb = {M_: multimode.continuation(pb, (0.2, float(g_t[-1]) + 0.005), M=M_, n_gamma=n_gamma)
                     for M_ in (0, backbone_M, M_limit)}
        s = multimode.steady_states(pb, float(g_path[0]), M=M_limit)
        i = int(np.argmax(s.midspan_amplitude))
        x0 = multimode.sine_coefficients(s.modes, s.B[i], float(g_path[0]), Nb, Hb)
        hb_path = bbk.follow_branch(pb, g_path, x0, Nb, Hb, model=model)   # NaN where HB left the branch
        for m_, g in zip(mu_t, g_t):
            row = {"Ee": Ee_b, "mu": m_, "gamma": float(g), "hb": float(hb_path[np.flatnonzero(mu_path == m_)[0]]),
                   "lin": bbk.linearization_error(m_)}
            row.update({M_: float(readout.largest_at(c, float(g))) for M_, c in curves_bb.items()})
            bb_rows.append(row)
        bb_worst[Ee_b] = float(np.max([abs(o[M_limit] / o["hb"] - 1) for o in bb_rows
                                       if o["Ee"] == Ee_b and o["mu"] <= mu_goal]))
    t_bb = T() - t_bb
    rows = [{"Ee": o["Ee"], "mu": o["mu"], "gamma": o["gamma"], "hb": o["hb"], "M0": o[0],
             f"M{backbone_M}": o[backbone_M], f"M{M_limit}": o[M_limit], "linearization_error": o["lin"]}
            for o in bb_rows]
    comments = [f"undamped backbone (E_v = 0) at fractional detunings mu = (Omega - omega_1)/omega_1: largest "
                f"midspan amplitude max over tau |w(1/2, tau)| of the multi-mode curves and of HB (N, H) = "
                f"{(Nb, Hb)} followed along the branch; linearization_error = sqrt(2/(2+mu)) - 1; "
                f"e1={e1!r} r1={r1!r}"]
    G["mm_backbone_level"] = str((Nb, Hb))
    G["mm_backbone_ratio"] = backbone_ratio
    lines = ["| $E_e$ | $\\mu$ | $\\gamma$ | HB | M = 0 | " + f"M = {backbone_M} | M = {M_limit} | "
             "$\\sqrt{2/(2+\\mu)}-1$ |", "|---|---|---|---|---|---|---|---|"]
    for o in bb_rows:
        lines.append(f"| {o['Ee']:g} | {o['mu']:g} | {o['gamma']:.4f} | {o['hb']:.5f} | {o[0] / o['hb'] - 1:+.1%} "
                     f"| {o[backbone_M] / o['hb'] - 1:+.1%} | {o[M_limit] / o['hb'] - 1:+.1%} | {o['lin']:+.1%} |")
    G["mm_backbone_table"] = Markdown("\n".join(lines))
    worst = float(max(bb_worst.values()))   # nan if HB left the branch
    G["mm_backbone_worst"] = 100 * worst
    G["mm_backbone_Ee"] = ", ".join(f"{E:g}" for E in backbone_Ee)
    G["mm_backbone_worst_each"] = "; ".join(f"Eₑ = {E:g}: {100 * w:.1f} %" for E, w in bb_worst.items())
    G["mm_backbone_verdict"] = ("could not be checked (HB left the branch)" if not np.isfinite(worst)
                                else readout.verdict(worst, 0.0, goal_backbone, relative=False, words="goal"))
    G["mm_backbone_mu_goal"] = mu_goal
    G["mm_backbone_mu_max"] = mu_t[-1]
    last = [o for o in bb_rows if o["mu"] == mu_t[-1]]
    G["mm_backbone_lin_top"] = 100 * last[0]["lin"]
    G["mm_backbone_err_top_range"] = value_range([100 * (o[M_limit] / o["hb"] - 1) for o in last], "+.1f") + " %"
    G["mm_backbone_gmax"] = last[0]["gamma"]
    G["mm_goal_backbone_pct"] = 100 * goal_backbone
    G["mm_backbone_time"] = t_bb
    return {"rows": rows, "comments": comments, "glue": G}


EXTRA_KEYS = ("mm_detune_fig", "mm_detune_caption", "mm_g_res", "mm_detune_3_16", "mm_detune_9_16", "mm_detune_9_32",
              "mm_overlay_fig", "mm_overlay_caption", "mm_dns_n", "mm_dns_hb_max", "mm_dns_time", "mm_overlay_Ee",
              "mm_overlay_Ev", "mm2_check_case", "mm2_check_n", "mm2_check_peak", "mm2_check_fold",
              "mm2_check_nfolds", "mm2x_table", "mm2x_M", "mm2x_time", "mm2x_text", "mm2x_n_met", "mm2x_n",
              "mm2x_time_range")
BACKBONE_KEYS = ("mm_backbone_worst", "mm_backbone_verdict", "mm_backbone_lin_top", "mm_backbone_gmax",
                 "mm_goal_backbone_pct", "mm_backbone_level", "mm_backbone_ratio", "mm_backbone_Ee",
                 "mm_backbone_worst_each", "mm_backbone_err_top_range", "mm_backbone_time", "mm_backbone_mu_goal",
                 "mm_backbone_mu_max", "mm_backbone_table")
_TEXT_ENDINGS = ("_caption", "_word", "_verdict", "_level", "_case", "_ok", "_range", "_nfolds", "_backbone_Ee",
                 "_each", "_text")


def missing_keys(extras: bool, backbone: bool) -> dict:
    """The keys of the sections a run does not compute, with their placeholders: None for a figure (the notebook
    draws one), a :class:`Markdown` note for a table, "n/a (not computed in this run)" for a text, NaN for a number.

    Parameters
    ----------
    extras, backbone : bool
        Whether those sections were computed.

    Returns
    -------
    dict
    """
    for name, v in (("extras", extras), ("backbone", backbone)):
        if not isinstance(v, bool):
            raise ValueError(f"{name} = {v!r} is not allowed; allowed: True or False")
    out = {}
    for key in (EXTRA_KEYS if not extras else ()) + (BACKBONE_KEYS if not backbone else ()):
        out[key] = (None if key.endswith("_fig") else Markdown("*(not computed in this run)*")
                    if key.endswith("_table") else "n/a (not computed in this run)" if key.endswith(_TEXT_ENDINGS)
                    else float("nan"))
    return out
