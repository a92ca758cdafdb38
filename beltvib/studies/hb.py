"""The ``harmonic_balance`` chapter's study: harmonic balance of the Galerkin model against multiple scales and DNS.

:class:`HbSettings` holds (and checks) the chapter's parameters; :func:`hb_study` computes both forcings' curves,
tables and glued values into an :class:`HbStudy`.  The read-outs: :func:`fold_words` (on which side the upper
fold lies, whether multiple scales over- or underestimates the peaks), :func:`convergence_rows` (the first
converged (N, H) of the convergence study, :func:`beltvib.numerics.readout.agree`), :func:`dns_deviation` (DNS
against both curves at each DNS speed) and :func:`lead_text` (the page's answer).  The folds and peaks of the
damped belts are those of harmonic balance converged by the package's rule
(:func:`beltvib.studies.reference.hb_reference`); the full-range curves drawn and the DNS comparison use the
chapter's one explicit level.  Figures and files:
:mod:`beltvib.figures.hb`.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..io.plotting import plain_symbols
from ..model.excitation import excitation_frequency, forcing_shape
from ..model.modes import omega
from ..model.parameters import (BeltParameters, reject, check_choice, check_conventions, check_gamma,
                                check_mode_number, check_nonnegative, check_positive)
from ..model.problem import BeltProblem
from ..numerics import readout
from ..numerics.continuation import ContinuationOptions
from ..numerics.readout import response_folds as ms_folds
from ..numerics.readout import response_values
from ..solvers.harmonic_balance import LEVEL_RTOL, continuation
from ..solvers.simulate import sweep
from ..theory.bvp import direct_response, modal_coordinate, signed_mode
from ..theory.response import response
from .analysis import hb_states_at, resonance_speeds
from .goal import GOAL, summary as hb_summary
from .damping import damping_step
from .reference import hb_reference
from .validation import match_folds, sweep_peak

__all__ = ["HbSettings", "HbStudy", "hb_study", "fold_words", "convergence_rows", "dns_deviation", "lead_text"]

_NAN = float("nan")


@dataclass(frozen=True)
class HbSettings:
    """The parameters of the ``harmonic_balance`` chapter (its parameters cell), checked on construction
    (``ValueError`` naming the parameter, its value and the allowed range): spans [lo, hi] with 0 < lo < hi < 1,
    ``dns_resonance_span`` and ``convergence_span`` dicts {forcing convention: span} for each of
    ``forcing_conventions``, counts positive integers, tolerances positive."""
    Ee: float
    Ev_values: list
    e1: float | None
    r1: float | None
    forcing_conventions: list
    gamma_min: float
    gamma_max: float
    n_modes: int
    harmonics: int
    model: str
    n_dns: int
    dns_resonance_span: dict
    n_dns_resonance: int
    n_gamma_ms: int
    non_resonant_fraction: float
    convergence_pairs: list
    convergence_span: dict
    Ev_convergence: float
    convergence_rtol: float
    convergence_tol: float
    mode2_span: list
    Ev_mode2: float
    kelvin: str
    undamped_directions: tuple = ("up", "down")
    undamped_refine: int = 3

    def __post_init__(self):
        fcs = self.forcing_conventions
        check_conventions(fcs)
        for name in ("dns_resonance_span", "convergence_span"):
            spans = getattr(self, name)
            if not isinstance(spans, dict) or set(spans) < set(fcs) or not set(fcs) <= set(spans):
                raise reject(name, repr(spans), f"a dict with a span [lo, hi] for each of {list(fcs)}")
        check_gamma([self.gamma_min, self.gamma_max] + [g for sp in self.convergence_span.values() for g in sp]
                    + list(self.mode2_span), "gamma_min/gamma_max/spans")
        for fc in fcs:
            check_gamma(self.dns_resonance_span[fc], "dns_resonance_span")
        for name, (lo, hi) in {"gamma_min/gamma_max": (self.gamma_min, self.gamma_max), "mode2_span": self.mode2_span,
                               **{f"convergence_span[{c}]": self.convergence_span[c] for c in fcs}}.items():
            if not 0 < lo < hi:
                raise reject(name, repr((lo, hi)), "0 < lo < hi < 1")
        for name in ("n_modes", "harmonics", "n_dns", "n_gamma_ms", "n_dns_resonance"):
            object.__setattr__(self, name, check_mode_number(getattr(self, name), name))
        object.__setattr__(self, "convergence_pairs", [
            (check_mode_number(n, "convergence_pairs"), check_mode_number(h, "convergence_pairs"))
            for n, h in self.convergence_pairs])
        for name in ("non_resonant_fraction", "convergence_tol", "convergence_rtol"):
            check_positive(name, getattr(self, name))
        check_nonnegative("Ev_values", self.Ev_values)
        check_choice("model", self.model, ("full", "quasi-static"))
        dirs = self.undamped_directions
        if isinstance(dirs, str) or len(set(dirs)) != len(dirs) or not set(dirs) <= {"up", "down"} or "up" not in dirs:
            raise reject("undamped_directions", repr(dirs), '["up"] or ["up", "down"]')
        object.__setattr__(self, "undamped_directions", tuple(dirs))
        r = self.undamped_refine
        if isinstance(r, bool) or not isinstance(r, (int, np.integer)) or not 0 <= r <= 8:
            raise reject("undamped_refine", repr(r), "an integer 0 <= undamped_refine <= 8")
        base = BeltParameters.paper(self.Ee, e1=self.e1, r1=self.r1, kelvin=self.kelvin)
        object.__setattr__(self, "e1", base.e1)
        object.__setattr__(self, "r1", base.r1)

    def belt(self, forcing, Ev):
        """The belt of this chapter with the forcing convention ``forcing`` and viscosity ``Ev``."""
        return BeltParameters(Ee=self.Ee, Ev=Ev, e1=self.e1, r1=self.r1, forcing_convention=forcing,
                              kelvin=self.kelvin)


@dataclass(frozen=True)
class HbStudy:
    """Both forcings' results: ``glue`` (the page's values, keys already with the forcing's suffix), ``files``
    {file name: a curve (its ``to_csv``), ``("rows", rows, float_format)`` or ``("text", markdown)``} and
    ``data`` (the results the figures draw)."""
    glue: dict
    files: dict
    data: dict


def _sfx(fc):
    return "" if fc == "derived" else f"_{fc}"


def fold_words(upper_shifts, peak_differences) -> dict:
    """{"side", "peak"}: the words of the page for the upper folds' shifts (multiple scales less harmonic
    balance, in gamma) and the peak differences of the damped belts: "at higher speed"/"at lower
    speed"/"on either side" and "overestimates"/"underestimates"/"misses"."""
    ups, pk = np.asarray(upper_shifts, float), np.asarray(peak_differences, float)
    if ups.ndim != 1 or pk.ndim != 1 or not ups.size or not pk.size or not np.all(np.isfinite(ups)) \
            or not np.all(np.isfinite(pk)):
        raise reject("upper_shifts/peak_differences", f"{ups!r}/{pk!r}", "non-empty 1-d arrays of finite numbers")
    return dict(side="at higher speed" if all(u > 0 for u in ups) else
                ("at lower speed" if all(u < 0 for u in ups) else "on either side"),
                peak="overestimates" if all(v > 0 for v in pk) else
                ("underestimates" if all(v < 0 for v in pk) else "misses"))


def convergence_rows(study, pairs, forcings, rtol, tol):
    """(rows, chosen): each (N, H) of the convergence study with the changes of its peak (relative) and folds
    (in gamma) to (N, H + 2) and (N + 4, H), and the first pair per forcing whose changes are all within
    ``rtol`` / ``tol`` (None if none; :func:`beltvib.numerics.readout.agree`).

    ``study``: {(forcing, N, H): {"peak", "upper", "lower", "lost", "h3"}}."""
    check_positive("rtol", rtol)
    check_positive("tol", tol)
    crit = {"peak": rtol, "upper": tol, "lower": tol}

    def summary_of(v):
        return {q: v[q] for q in crit}

    def d_(d, q):
        return _NAN if d is None else (d["peak"] if q == "peak" else max(d["upper"], d["lower"]))
    rows, chosen = [], {}
    for fc in forcings:
        chosen[fc] = None
        for N, H in pairs:
            if (fc, N, H) not in study:
                raise reject("study", f"a dict without {(fc, N, H)!r}", "a result for every forcing and pair")
            dh = (readout.changes(summary_of(study[fc, N, H + 2]), summary_of(study[fc, N, H]),
                                  absolute=("upper", "lower")) if (fc, N, H + 2) in study else None)
            dn = (readout.changes(summary_of(study[fc, N + 4, H]), summary_of(study[fc, N, H]),
                                  absolute=("upper", "lower")) if (fc, N + 4, H) in study else None)
            ok = dh is not None and dn is not None and readout.agree(dh, crit) and readout.agree(dn, crit)
            if ok and chosen[fc] is None:
                chosen[fc] = (N, H)
            v = study[fc, N, H]
            rows.append(dict(forcing=fc, N=N, H=H, peak=v["peak"], upper_fold=v["upper"], lower_fold=v["lower"],
                             stability_lost_at=v["lost"], h3_over_h1_at_peak=v["h3"],
                             change_H2_peak_rel=d_(dh, "peak"), change_H2_folds=d_(dh, "folds"),
                             change_N4_peak_rel=d_(dn, "peak"), change_N4_folds=d_(dn, "folds"), converged=int(ok)))
    return rows, chosen


def dns_deviation(rows) -> dict:
    """Summary of the DNS comparison rows of one belt (``rel_diff_hb``, ``rel_diff_ms``, ``non_resonant``,
    ``same_stability``): the largest and median relative differences from harmonic balance and multiple scales,
    the largest at non-resonant speeds, the count of shared stability verdicts and of states."""
    if not rows:
        raise reject("rows", repr(rows), "a non-empty list of comparison rows")
    e_hb, e_ms = np.array([r["rel_diff_hb"] for r in rows]), np.array([r["rel_diff_ms"] for r in rows])
    nr = np.array([r["non_resonant"] == 1 for r in rows])
    return dict(hb=float(np.nanmax(e_hb)), hb_med=float(np.nanmedian(e_hb)),
                ms=float(np.nanmax(e_ms)), ms_med=float(np.nanmedian(e_ms)),
                ms_nonres=float(np.nanmax(e_ms[nr])) if nr.any() else _NAN,
                same=sum(r["same_stability"] for r in rows), n=len(rows))


def lead_text(summary, dev, words, damped, damped_dev, forcings, converged: bool = True) -> str:
    """The page's answer, from the numbers of every forcing: how far multiple scales misses the damped peaks
    and folds of harmonic balance, and the DNS off resonance.

    ``converged``: whether the harmonic balance of the damped peaks and folds (``summary``'s ``peak_hb``, ``f_hb``)
    is converged in (N, H) by the package's rule; the sentence says which it is."""
    if not isinstance(converged, (bool, np.bool_)):
        raise reject("converged", repr(converged), "True or False")
    lead = []
    close = "]" * (len(forcings) - 1)
    if damped:
        S = {fc: [summary[fc, Ev] for Ev in damped] for fc in forcings}
        which = "converged in $(N, H)$" if converged else "at the finest $(N, H)$ computed, not converged"
        lead.append("**How far to trust the paper's curves.** Against the harmonic balance of the PDE (" + which
                    + "), multiple scales "
                    + "; ".join(f"{words[fc]['peak']} the damped peaks by "
                                + ", ".join(f"{100 * (s['peak_ms'] / s['peak_hb'] - 1):+.1f} %" for s in S[fc])
                                + f" ($E_v$ = {', '.join(f'{Ev:g}' for Ev in damped)}, forcing {fc})"
                                for fc in forcings)
                    + "; it finds the lower fold within "
                    + " [".join(f"{max(abs(s['f_ms'][0] - s['f_hb'][0]) for s in S[fc]):.4f}" for fc in forcings)
                    + close + " in $\\gamma$ but puts the upper fold (the jump down) up to "
                    + " [".join(f"{max(abs(s['f_ms'][1] - s['f_hb'][1]) for s in S[fc]):.4f}" for fc in forcings)
                    + close + " away.")
    if damped_dev:
        lead.append("Off resonance it misses the DNS by up to " + " [".join(
            f"{100 * max(dev[fc, Ev]['ms_nonres'] for Ev in damped_dev):.1f} %" for fc in forcings) + close
                    + ", because it keeps one mode, not because of the detuning. The undamped belt (the paper's "
                    "Fig. 3) has super-harmonic resonances with folds of their own, which the paper's theory cannot "
                    "show.")
    return " ".join(lead)


def _level_text(level, converged, refined=True) -> str:
    """The level as "(N, H)", with ", not converged" where refined without converging, ", not refined" where not
    refined."""
    return f"({level[0]}, {level[1]})" + ("" if converged else ", not converged" if refined else ", not refined")


def _folds_and_peaks(s, params, hb, ms, dns, refs, G, files):
    """The table of folds and peaks: multiple scales against harmonic balance converged by the package's rule where
    ``refs`` holds the belt (the damped ones: its primary fold pair and peak, :func:`beltvib.studies.goal.summary`),
    else against the drawn curve at the chapter's level (the undamped belt, which does not converge in (N, H): the
    chapter "The paper judged by the PDE"; its peak by the same read-out, and the fold nearest each multiple-scales
    fold, since its upper branch leaves the span and super-harmonic folds break it)."""
    SUPER = [(k, float(resonance_speeds(s.r1, 3, k))) for k in range(1, s.n_modes + 1)]
    summary, fp_rows = {}, []
    for (conv, Ev) in params:
        c, m = hb[conv, Ev], ms[conv, Ev]
        f_ms = sorted(f.gamma for f in ms_folds(m, "midspan"))
        at_level = hb_summary(c)                       # the drawn curve, at the chapter's level
        ref = refs.get((conv, Ev))
        read, level, converged = ((ref.summary, tuple(ref.levels[-1]), bool(ref.converged)) if ref is not None
                                  else (at_level, (s.n_modes, s.harmonics), False))
        if ref is not None:      # the primary pair of the reference; the drawn curve's other folds listed
            f_hb = [float(read[q]) for q in ("lower", "upper")]
            _, rest = match_folds([at_level["lower"], at_level["upper"]], sorted(c.folds))
        else:                    # no hysteresis pair (the undamped belt): the fold nearest each multiple-scales fold
            f_hb, rest = match_folds(f_ms, sorted(c.folds))
        other = [f"{g:.4f} (nearest 3Ω = {plain_symbols(f'omega_{k}')}: {gs:.4f})" for g in rest
                 for k, gs in [min(SUPER, key=lambda kg, g=g: abs(kg[1] - g))]]
        peak_ms = float(readout.response_peak(m, "midspan")[0])
        peak_hb = float(read["peak"])
        peak_dns = sweep_peak(dns[conv, Ev]["up"])[0]      # over the converged states (not a failed Newton's)
        summary[conv, Ev] = dict(f_ms=f_ms, f_hb=f_hb, peak_ms=peak_ms, peak_hb=peak_hb, peak_dns=peak_dns, other=other,
                                 level=level, converged=converged, refined=ref is not None,
                                 level_peak_err=100 * (at_level["peak"] / peak_hb - 1),
                                 level_upper_err=float(at_level["upper"] - read["upper"]))

        def at(f, i):
            return f[i] if len(f) > i else _NAN
        fp_rows.append(dict(forcing=conv, Ev=Ev, hb_N=level[0], hb_H=level[1], hb_refined=int(ref is not None),
                            hb_converged=int(converged),
                            ms_fold_lo=at(f_ms, 0), hb_fold_lo=at(f_hb, 0), ms_fold_hi=at(f_ms, 1),
                            hb_fold_hi=at(f_hb, 1), ms_peak=peak_ms, hb_peak=peak_hb,
                            ms_vs_hb_pct=100 * (peak_ms / peak_hb - 1), dns_peak=peak_dns, n_other_hb_folds=len(rest)))
    files["folds_and_peaks.csv"] = ("rows", fp_rows, "%.6e")

    def f4(v):
        return "-" if not np.isfinite(v) else f"{v:.4f}"
    for conv in s.forcing_conventions:
        table = ("| Eᵥ | HB (N, H) | MS lower fold | HB lower fold | MS upper fold | HB upper fold | MS peak "
                 "| HB peak | MS vs HB (%) | DNS up-sweep max |\n" + "|---" * 10 + "|\n" + "\n".join(
                     f"| {r['Ev']:g} | {_level_text((r['hb_N'], r['hb_H']), r['hb_converged'], r['hb_refined'])} "
                     f"| {f4(r['ms_fold_lo'])} | {f4(r['hb_fold_lo'])} | {f4(r['ms_fold_hi'])} "
                     f"| {f4(r['hb_fold_hi'])} | {r['ms_peak']:.5f} | {r['hb_peak']:.5f} | {r['ms_vs_hb_pct']:+.1f} "
                     f"| {r['dns_peak']:.5f} |" for r in fp_rows if r["forcing"] == conv))
        files[f"folds_and_peaks{_sfx(conv)}.md"] = ("text", table + "\n")
    for (conv, Ev), v in summary.items():
        tag = f"{Ev:g}{_sfx(conv)}"
        G(f"hb_peak_ms_{tag}", v["peak_ms"])
        G(f"hb_peak_hb_{tag}", v["peak_hb"])
        G(f"hb_peak_diff_{tag}", 100 * (v["peak_ms"] / v["peak_hb"] - 1))
        G(f"hb_lower_fold_ms_{tag}", v["f_ms"][0] if v["f_ms"] else _NAN)
        G(f"hb_lower_fold_hb_{tag}", v["f_hb"][0] if v["f_hb"] else _NAN)
        G(f"hb_upper_fold_ms_{tag}", v["f_ms"][1] if len(v["f_ms"]) > 1 else _NAN)
        G(f"hb_upper_fold_hb_{tag}", v["f_hb"][1] if len(v["f_hb"]) > 1 else _NAN)
        G(f"hb_ref_level_{tag}", _level_text(v["level"], v["converged"], v["refined"]))
    EVS = [float(Ev) for Ev in s.Ev_values]
    damped = [Ev for Ev in EVS if Ev > 0 and all(len(summary[conv, Ev]["f_ms"]) == 2
                                                 and len(summary[conv, Ev]["f_hb"]) == 2
                                                 for conv in s.forcing_conventions)]
    words = {}
    for conv in s.forcing_conventions:
        x = _sfx(conv)
        if not damped:
            break
        S = [summary[conv, Ev] for Ev in damped]
        G(f"hb_lower_fold_dmax{x}", max(abs(v["f_ms"][0] - v["f_hb"][0]) for v in S))
        G(f"hb_upper_fold_dmax{x}", max(abs(v["f_ms"][1] - v["f_hb"][1]) for v in S))
        G(f"hb_peak_diff_range{x}", ", ".join(f"{100 * (v['peak_ms'] / v['peak_hb'] - 1):+.1f} %" for v in S))
        words[conv] = fold_words([v["f_ms"][1] - v["f_hb"][1] for v in S], [v["peak_ms"] - v["peak_hb"] for v in S])
        G(f"hb_upper_fold_side{x}", words[conv]["side"])
        G(f"hb_peak_word{x}", words[conv]["peak"])
        # the drawn curves (the chapter's level) against the converged read-out: how far the figure is from it
        G(f"hb_level_peak_err{x}", ", ".join(f"{v['level_peak_err']:+.2f} %" for v in S))
        G(f"hb_level_upper_err{x}", max(abs(v["level_upper_err"]) for v in S))
        G(f"hb_ref_levels{x}", ", ".join(_level_text(v["level"], v["converged"]) for v in S))
        # the step of the midspan peak from the lightest to the heaviest damping (damping.damping_step), by the
        # converged harmonic balance and by the DNS up-sweep maxima (each a sweep's last stable state before the
        # fold: at or below the tip), the check of the chapter "The paper judged by the PDE"
        if len(S) > 1:
            G(f"hb_step_hb{x}", damping_step(S[0]["peak_hb"], S[-1]["peak_hb"])[0])
            G(f"hb_step_dns{x}", damping_step(S[0]["peak_dns"], S[-1]["peak_dns"])[0])
    G("hb_damped_list", ", ".join(f"{Ev:g}" for Ev in damped))
    G("hb_ref_converged", "converged" if damped and all(summary[c, Ev]["converged"] for c in s.forcing_conventions
                                                         for Ev in damped) else "not all converged")
    # where the two forcings agree: the same words for the direction of the peak error and of the upper fold
    same_words = all(len({words[c][w] for c in s.forcing_conventions}) == 1 for w in ("side", "peak")) \
        if words else False
    G("hb_forcings_agree", "the same under both forcings" if same_words else "not the same under the two forcings")
    return summary, damped, words, SUPER


def _dns_comparison(s, params, hb, dns, G, files):
    cmp_rows, dev = [], {}
    EVS = [float(Ev) for Ev in s.Ev_values]
    for (conv, Ev), p in params.items():
        for d, sw in dns[conv, Ev].items():
            for i, (g, a, ok) in enumerate(zip(sw.gamma, sw.midspan_amplitude, sw.converged)):
                if not ok:
                    continue
                states = hb_states_at(hb[conv, Ev], g)
                a_hb = np.array([st.midspan_amplitude for st in states])
                a_ms = response_values(response(p, [g], k=1, model=s.model), "midspan")[0]
                a_ms = a_ms[np.isfinite(a_ms)]
                mu = float(excitation_frequency(g, s.r1) - omega(1, g))
                j = int(np.argmin(np.abs(a_hb - a))) if a_hb.size else -1
                cmp_rows.append(dict(forcing=conv, Ev=Ev, direction=d, gamma=float(g), dns_midspan=float(a),
                                     rel_diff_hb=float(abs(a_hb[j] - a) / a) if j >= 0 else _NAN,
                                     rel_diff_ms=float(np.min(np.abs(a_ms - a)) / a) if a_ms.size else _NAN,
                                     non_resonant=int(abs(mu) > s.non_resonant_fraction * float(omega(1, g))),
                                     same_stability=int(j >= 0 and bool(states[j].stable == sw.stable[i]))))
    files["dns_vs_hb_vs_ms.csv"] = ("rows", cmp_rows, "%.12e")
    for conv in s.forcing_conventions:
        lines = ["| Eᵥ | DNS states | vs HB median (%) | vs HB max (%) | same stability | vs MS median (%) "
                 "| vs MS max (%) | vs MS non-resonant max (%) |", "|---|---|---|---|---|---|---|---|"]
        for Ev in EVS:
            sel = [r for r in cmp_rows if r["forcing"] == conv and r["Ev"] == Ev]
            if not sel:
                continue
            v = dev[conv, Ev] = dns_deviation(sel)
            lines.append(f"| {Ev:g} | {v['n']} | {100 * v['hb_med']:.4f} | {100 * v['hb']:.2f} | {v['same']} "
                         f"| {100 * v['ms_med']:.2f} | {100 * v['ms']:.1f} | {100 * v['ms_nonres']:.1f} |")
        files[f"dns_agreement{_sfx(conv)}.md"] = ("text", "\n".join(lines) + "\n")
    damped_dev = [Ev for Ev in EVS if Ev > 0]
    for conv in s.forcing_conventions:
        x = _sfx(conv)
        if damped_dev:
            D = [dev[conv, Ev] for Ev in damped_dev]
            G(f"hb_dns_hb_max{x}", 100 * max(v["hb"] for v in D))
            G(f"hb_dns_ms_max{x}", 100 * max(v["ms"] for v in D))
            G(f"hb_dns_ms_nonres{x}", 100 * max(v["ms_nonres"] for v in D))
            G(f"hb_dns_hb_med{x}", 100 * max(v["hb_med"] for v in D))
            G(f"hb_dns_ms_med{x}", 100 * max(v["ms_med"] for v in D))
            sel = [r for r in cmp_rows if r["forcing"] == conv and r["Ev"] in damped_dev]
            worst = max(sel, key=lambda r: r["rel_diff_hb"])
            G(f"hb_dns_hb_argmax{x}", worst["gamma"])
            G(f"hb_dns_hb_argmax_Ev{x}", worst["Ev"])
    G("hb_nonres_fraction", float(s.non_resonant_fraction))
    # the undamped belt: which DNS states are stable by their own Floquet multipliers, where the up sweep stops
    undamped = [Ev for Ev in EVS if Ev == 0]
    for conv in s.forcing_conventions:
        x = _sfx(conv)
        if not undamped:
            break
        sweeps = dns[conv, undamped[0]]
        s_up = sweeps["up"]
        conv_up = np.flatnonzero(s_up.converged)
        unstable_up = s_up.converged & ~s_up.stable
        G(f"hb_u_converged{x}", f"{sum(int(w.converged.sum()) for w in sweeps.values())}/"
                                f"{sum(int(w.gamma.size) for w in sweeps.values())}")
        G(f"hb_u_last{x}", float(s_up.gamma[conv_up[-1]]) if conv_up.size else _NAN)
        G(f"hb_u_n_unstable{x}", f"{int(unstable_up.sum())} of {int(s_up.converged.sum())}")
        G(f"hb_u_fmax{x}", float(np.max(s_up.floquet_max[s_up.converged])))
        G(f"hb_u_first_unstable{x}", float(s_up.gamma[unstable_up][0]) if unstable_up.any() else _NAN)
        G(f"hb_u_same{x}", f"{dev[conv, undamped[0]]['same']}/{dev[conv, undamped[0]]['n']}")
        G(f"hb_u_dev{x}", 100 * dev[conv, undamped[0]]["hb"])
    return dev, damped_dev, undamped


def _off_resonance(s, hb, ms, damped_dev, G):
    # multiple scales keeps the exact psi_1 coefficient; the rest is the omitted modes, mostly psi_{-1}. A linear
    # ratio: the forcing's scale cancels, so it is computed once
    fc0, g0 = s.forcing_conventions[0], s.gamma_min
    W0 = float(excitation_frequency(g0, s.r1))

    def f_lin(x):
        return forcing_shape(x, g0, s.e1, s.r1, fc0)
    c_p, c_m = modal_coordinate(f_lin, W0, g0, 1), modal_coordinate(f_lin, W0, g0, -1)
    lin_ms = response(BeltParameters(Ee=0.0, Ev=0.0, e1=s.e1, r1=s.r1, forcing_convention=fc0, kelvin=s.kelvin), [g0])
    jl = int(np.nanargmax(lin_ms.amplitude[0]))
    c_ms = 0.5 * lin_ms.amplitude[0, jl] * np.exp(-1j * lin_ms.phase[0, jl])
    s_p, s_m = signed_mode(1, g0, [0.5])[0], signed_mode(-1, g0, [0.5])[0]
    exact_mid = abs(direct_response(f_lin, W0, g0, [0.5])[0])
    G("hb_coef_err", float(abs(c_ms - c_p) / abs(c_p)))
    G("hb_one_mode_err", float(abs(c_p * s_p) / exact_mid - 1))
    G("hb_two_mode_err", float(abs(c_p * s_p + c_m * s_m) / exact_mid - 1))
    EVS = [float(Ev) for Ev in s.Ev_values]
    Ev_ref = damped_dev[0] if damped_dev else EVS[0]
    for conv in s.forcing_conventions:
        i0 = int(np.flatnonzero(np.isclose(hb[conv, Ev_ref].gamma, g0))[0])
        G(f"hb_ratio_gamma_min{_sfx(conv)}", float(hb[conv, Ev_ref].midspan_amplitude[i0] / float(
            np.nanmax(response_values(ms[conv, Ev_ref], "midspan")[0]))))
    G("hb_ratio_Ev", float(Ev_ref))


def _convergence(s, refs, hb_options, G, files, data):
    study, conv_curves, p_conv = {}, {}, {}
    for fc in s.forcing_conventions:
        p_conv[fc] = s.belt(fc, s.Ev_convergence)
        for N, H in s.convergence_pairs:
            t0 = time.perf_counter()
            c = continuation(BeltProblem(p_conv[fc], model=s.model), tuple(s.convergence_span[fc]),
                             **{**hb_options, "n_modes": N, "harmonics": H})
            dt = time.perf_counter() - t0
            pk = readout.peak(c)                     # the peak at its speed (a local fit), not at a traced point
            lo_, hi_ = readout.fold_pair(c)          # the primary resonance's folds
            lost = np.flatnonzero(c.stable[:-1] & ~c.stable[1:])
            study[fc, N, H] = dict(peak=pk.value, upper=hi_, lower=lo_,
                                   lost=float(c.gamma[lost[0] + 1]) if lost.size else _NAN, time=dt,
                                   h3=float(c.midspan_harmonics[pk.index, 2] / c.midspan_harmonics[pk.index, 0])
                                   if H >= 3 else 0.0)
            files[f"hb_convergence_N{N}_H{H}{_sfx(fc)}.csv"] = c
            conv_curves[fc, N, H] = c
    rows_c, chosen = convergence_rows(study, s.convergence_pairs, s.forcing_conventions, s.convergence_rtol,
                                      s.convergence_tol)
    files["convergence_in_N_H.csv"] = ("rows", rows_c, "%.6e")   # deterministic: no timings in the file

    def e1f(v):
        return "-" if not np.isfinite(v) else f"{v:.1e}"
    for fc in s.forcing_conventions:
        R = [r for r in rows_c if r["forcing"] == fc]
        lines = ["| N | H | peak | upper fold | lower fold | stability lost at | 3rd/1st harmonic at peak |",
                 "|---|---|---|---|---|---|---|"]
        lines += [f"| {r['N']} | {r['H']} | {r['peak']:.6f} | {r['upper_fold']:.5f} | {r['lower_fold']:.5f} "
                  f"| {r['stability_lost_at']:.5f} | {r['h3_over_h1_at_peak']:.4f} |" for r in R]
        lines += ["", "| N | H | H+2: peak change (rel.) | H+2: fold change | N+4: peak change (rel.) "
                  "| N+4: fold change | converged |", "|---|---|---|---|---|---|---|"]
        lines += [f"| {r['N']} | {r['H']} | {e1f(r['change_H2_peak_rel'])} | {e1f(r['change_H2_folds'])} "
                  f"| {e1f(r['change_N4_peak_rel'])} | {e1f(r['change_N4_folds'])} "
                  f"| {'yes' if r['converged'] else 'no'} |" for r in R]
        files[f"convergence_in_N_H{_sfx(fc)}.md"] = ("text", "\n".join(lines) + "\n")
    data.update(conv_curves=conv_curves, p_conv=p_conv)
    for fc in s.forcing_conventions:
        x = _sfx(fc)
        ref_pair = chosen[fc] if chosen[fc] is not None else s.convergence_pairs[-1]
        ref = study[(fc, *ref_pair)]
        G(f"hb_conv_criterion{x}", "satisfied" if chosen[fc] is not None else "not satisfied by any pair of the study")
        G(f"hb_conv_N{x}", ref_pair[0])
        G(f"hb_conv_H{x}", ref_pair[1])
        G(f"hb_conv_peak{x}", ref["peak"])
        G(f"hb_conv_upper{x}", ref["upper"])
        # two routes to the converged tip: this study's pairs on the tip, and the package's rule on the whole span
        # (the folds and peaks of the page); the peak relative, the upper fold in gamma
        rule = refs.get((fc, float(s.Ev_convergence)))
        if rule is None:
            rule = hb_reference(p_conv[fc], (s.gamma_min, s.gamma_max), model=s.model)
        G(f"hb_conv_rule_level{x}", _level_text(rule.levels[-1], rule.converged))
        G(f"hb_conv_vs_rule_peak{x}", 100 * (ref["peak"] / rule.summary["peak"] - 1))
        G(f"hb_conv_vs_rule_upper{x}", abs(ref["upper"] - rule.summary["upper"]))
        # ... and how far this study's pairs at least as fine as the rule's last level move the peak from it
        Nr, Hr = rule.levels[-1]
        finer = [study[fc, N, H]["peak"] for N, H in s.convergence_pairs if N >= Nr and H >= Hr]
        G(f"hb_conv_spread{x}", max(abs(100 * (v / rule.summary["peak"] - 1)) for v in finer) if finer else _NAN)
    G("hb_conv_tol", float(s.convergence_tol))
    G("hb_conv_rtol", float(s.convergence_rtol))
    G("hb_conv_Ev", float(s.Ev_convergence))


def _mode2(s, hb_options, G, files, data):
    g_res2 = float(resonance_speeds(s.r1, 1, 2))          # Omega = omega_2
    g_m2 = np.linspace(*s.mode2_span, 3001)
    for fc in s.forcing_conventions:
        x = _sfx(fc)
        p2 = s.belt(fc, s.Ev_mode2)
        c2 = continuation(BeltProblem(p2, model=s.model), tuple(s.mode2_span), **hb_options)
        files[f"hb_mode2_Ev{s.Ev_mode2:g}{x}.csv"] = c2
        m2 = response(p2, g_m2, k=2, model=s.model)
        files[f"ms_mode2_Ev{s.Ev_mode2:g}{x}.csv"] = m2
        data[f"mode2{x}"] = (p2, c2, m2, g_m2)
        f2_ms = sorted(f.gamma for f in ms_folds(m2, "peak"))
        f2_hb, _ = match_folds(f2_ms, sorted(c2.folds))
        G(f"hb_mode2_folds_hb{x}", ", ".join(f"{g:.4f}" for g in f2_hb) or "none")
        G(f"hb_mode2_folds_ms{x}", ", ".join(f"{g:.4f}" for g in f2_ms) or "none")
        G(f"hb_mode2_peak_hb{x}", float(c2.max_amplitude.max()))
        G(f"hb_mode2_peak_ms{x}", float(np.nanmax(response_values(m2, "peak"))))
    G("hb_mode2_res", float(g_res2))
    G("hb_mode2_Ev", float(s.Ev_mode2))
    data["g_res2"] = g_res2


def _undamped(s, hb, ms, undamped, SUPER, G):
    sup = [(k, g) for k, g in SUPER if s.gamma_min < g < s.gamma_max]
    G("hb_superharmonic_speeds", ", ".join(f"{g:.4f} (k = {k})" for k, g in sup) or "none")
    G("hb_capture_tol", float(GOAL["lower"]))
    for fc in s.forcing_conventions:
        x = _sfx(fc)
        if not undamped:
            break
        c0 = hb[fc, undamped[0]]
        G(f"hb_undamped_branches{x}", c0.n_branches)
        G(f"hb_undamped_folds{x}", ", ".join(f"{g:.4f}" for g in sorted(c0.folds)))
        # the paper's theory captures an HB fold if it has a fold within the goal's tolerance of it
        f_theory = [f.gamma for f in ms_folds(ms[fc, undamped[0]], "midspan")]
        hit = readout.captured_mask(sorted(c0.folds), f_theory, GOAL["lower"])
        n_hb, n_captured = len(hit), int(hit.sum())
        G(f"hb_undamped_folds_missed{x}", ", ".join(f"{g:.4f}" for g, h in zip(sorted(c0.folds), hit) if not h)
          or "none")
        G(f"hb_undamped_folds_captured{x}", int(n_captured))
        G(f"hb_undamped_folds_n{x}", int(n_hb))
        G(f"hb_undamped_folds_word{x}", readout.share_verdict(int(n_captured), n_hb, words="capture") if n_hb
          else "none to capture")
        top_hb = float(c0.midspan_amplitude[np.isclose(c0.gamma, s.gamma_max)].max())
        top_ms = float(np.nanmax(response_values(ms[fc, undamped[0]], "midspan")[-1]))
        G(f"hb_undamped_top_hb{x}", top_hb)
        G(f"hb_undamped_top_ms{x}", top_ms)
        G(f"hb_undamped_top_diff{x}", 100 * (top_ms / top_hb - 1))


def hb_study(s: HbSettings) -> HbStudy:
    """Every computation of the ``harmonic_balance`` chapter, both forcings.

    Parameters
    ----------
    s : HbSettings
        The chapter's parameters.

    Returns
    -------
    HbStudy
        The glued values (keys with the forcing's suffix; ``hb_lead`` the page's answer in Markdown), the files
        and the figures' data.  ``hb_time_max*`` are wall times (not in any file).
    """
    if not isinstance(s, HbSettings):
        raise reject("s", repr(type(s).__name__), "an HbSettings")
    glue, files, data = {}, {}, {}

    def G(key, value):
        glue[key] = value
    CONV = list(s.forcing_conventions)
    params = {(conv, float(Ev)): s.belt(conv, Ev) for conv in CONV for Ev in s.Ev_values}
    EVS = [float(Ev) for Ev in s.Ev_values]
    span = (s.gamma_min, s.gamma_max)
    gamma_ms = np.linspace(s.gamma_min, s.gamma_max, s.n_gamma_ms)
    gamma_dns = {conv: np.unique(np.round(np.concatenate([
        np.linspace(s.gamma_min, s.gamma_max, s.n_dns),
        np.linspace(*s.dns_resonance_span[conv], s.n_dns_resonance)]), 12)) for conv in CONV}
    # a continuation that stops early raises (ContinuationError): never a silent partial curve
    hb_options = dict(n_modes=s.n_modes, harmonics=s.harmonics, options=ContinuationOptions(on_failure="raise"))
    timing, hb, ms, dns = {}, {}, {}, {}
    for (conv, Ev), p in params.items():
        x = _sfx(conv)
        t0 = time.perf_counter()
        hb[conv, Ev] = continuation(BeltProblem(p, model=s.model), span, **hb_options)
        timing[conv, Ev] = time.perf_counter() - t0
        files[f"hb_Ee{s.Ee:g}_Ev{Ev:g}{x}.csv"] = hb[conv, Ev]
        ms[conv, Ev] = response(p, gamma_ms, k=1, model=s.model)
        files[f"ms_Ee{s.Ee:g}_Ev{Ev:g}{x}.csv"] = ms[conv, Ev]
        # the undamped belt: its sweeps as the settings say (an up sweep without refinement is enough to see where
        # it loses the branch; each refinement at a failed solve costs a full transient and Newton search)
        dirs, refine = (s.undamped_directions, s.undamped_refine) if Ev == 0 else (("up", "down"), 3)
        dns[conv, Ev] = {d: sweep(BeltProblem(p, model=s.model), gamma_dns[conv], direction=d, n_modes=s.n_modes,
                                  progress=False,
                                  refine=refine) for d in dirs}
        for d, sw in dns[conv, Ev].items():
            files[f"dns_Ee{s.Ee:g}_Ev{Ev:g}_{d}{x}.csv"] = sw
    for conv in CONV:
        G(f"hb_time_max{_sfx(conv)}", float(max(timing[conv, Ev] for Ev in EVS)))
    G("hb_n_modes", s.n_modes)
    G("hb_harmonics", s.harmonics)
    data.update(params=params, hb=hb, ms=ms, dns=dns, gamma_ms=gamma_ms, gamma_dns=gamma_dns, EVS=EVS)

    # the damped belts' peaks and folds: harmonic balance converged by the package's rule over the span
    refs = {(conv, Ev): hb_reference(p, span, model=s.model) for (conv, Ev), p in params.items() if Ev > 0}
    G("hb_ref_rtol", float(LEVEL_RTOL))
    summary, damped, words, SUPER = _folds_and_peaks(s, params, hb, ms, dns, refs, G, files)
    dev, damped_dev, undamped = _dns_comparison(s, params, hb, dns, G, files)
    _off_resonance(s, hb, ms, damped_dev, G)
    _convergence(s, refs, hb_options, G, files, data)
    _mode2(s, hb_options, G, files, data)
    _undamped(s, hb, ms, undamped, SUPER, G)
    G("hb_lead", lead_text(summary, dev, words, damped, damped_dev, CONV,
                           converged=glue["hb_ref_converged"] == "converged"))
    return HbStudy(glue=glue, files=files, data=data)
