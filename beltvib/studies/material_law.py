"""The Kelvin law with the material derivative against the paper's eq. (12), by multiple scales and harmonic balance.

* :func:`damping_ratio`: the ratio of the material law's modal damping to the paper's, against the speed;
* :func:`m2k_gamma_check`: the symbolic check of that ratio (sympy);
* :func:`stable_peak`: the peak of a multiple-scales curve over its stable states (``readout.peak``);
* :func:`material_law`: the material-law chapter's study (:class:`MaterialLaw`); :func:`reduction_table` its table.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, field, replace

import numpy as np

from .analysis import amplitude_reduction
from ..model.parameters import (FORCING_CONVENTIONS, KELVIN_LAWS, MODELS, VISCOUS_CHOICES, BeltParameters, reject,
                                check_choice, check_finite, check_gamma, check_mode_number, check_nonnegative,
                                check_params)
from ..numerics.readout import Peak, peak, share_verdict, verdict
from ..numerics.readout import response_branches as branches
from ..numerics.readout import response_folds as folds
from ..theory.coefficients import coefficients
from ..theory.response import response

__all__ = ["damping_ratio", "m2k_gamma_check", "stable_peak", "MaterialLaw", "MaterialLawSettings", "material_law",
           "reduction_table"]


def damping_ratio(k, gamma, model: str = "full", viscous: str = "derived"):
    """The factor by which the Kelvin law with the material derivative multiplies the effective damping of mode k:
    the ratio of the imaginary parts of the coefficient of A^2 Abar in (28), material over the paper's law
    (:meth:`beltvib.theory.coefficients.Coefficients.viscous_factor`), at the speeds ``gamma``.

    Parameters
    ----------
    k : int >= 1
    gamma : array of speeds, 0 <= gamma < 1
    model, viscous : as :func:`beltvib.theory.coefficients.coefficients`

    Returns
    -------
    ndarray
    """
    co = coefficients(k, gamma, model=model, viscous=viscous)
    return (co.viscous_factor("material") / co.viscous_factor("partial")).real


def m2k_gamma_check(k: int = 1, gammas=(0.05, 0.2, 0.35, 0.6, 0.9)) -> dict:
    """The new coefficient m_2k^gamma of the material law evaluated symbolically (sympy: -int M_2k conj(psi_k') for
    the full model, [psi_k'^2]_0^1 <conj(psi_k''), psi_k> / 4 for the quasi-static one, eigenfunctions (24)) and by
    quadrature, against the closed forms of :mod:`beltvib.theory.coefficients`.

    Parameters
    ----------
    k : int >= 1
    gammas : speeds, 0 < gamma < 1

    Returns
    -------
    dict
        model -> (largest relative error of sympy, of the quadrature), both against the closed form.
    """
    import sympy as sp

    k = check_mode_number(k)
    gs = np.asarray(check_gamma(gammas, "gammas"), float)
    x, g = sp.symbols("xi gamma", positive=True)
    b = sp.Integer(k) * sp.pi
    psi = sp.sqrt(2) * sp.sin(b * x) * sp.exp(sp.I * b * g * x)
    p, q = sp.diff(psi, x), sp.diff(psi, x, 2)
    M2 = (p**2 * sp.conjugate(q) + 2 * p * sp.conjugate(p) * q) / 2                     # eq. (27)
    m2g_full = sp.simplify(sp.integrate(sp.expand(sp.expand(-M2 * sp.conjugate(p)).rewrite(sp.exp)), (x, 0, 1)))
    jump = sp.simplify((p**2).subs(x, 1) - (p**2).subs(x, 0))
    inner_q = sp.integrate(sp.expand((sp.conjugate(q) * sp.conjugate(psi)).rewrite(sp.exp)), (x, 0, 1))
    m2g_qs = sp.simplify(sp.Rational(1, 4) * jump * inner_q)
    sym = {"full": np.array([complex(m2g_full.subs(g, v)) for v in gs]),
           "quasi-static": np.array([complex(sp.N(m2g_qs.subs(g, v))) for v in gs])}
    out = {}
    for mdl in MODELS:
        closed = coefficients(k, gs, model=mdl).m2k_gamma
        quad = coefficients(k, gs, model=mdl, method="quadrature").m2k_gamma
        out[mdl] = (float(np.max(np.abs(sym[mdl] - closed) / np.abs(closed))),
                    float(np.max(np.abs(quad - closed) / np.abs(closed))))
    return out


def stable_peak(curve) -> Peak:
    """The largest stable alpha_k of a multiple-scales ResponseCurve, located by
    :func:`beltvib.numerics.readout.peak` on its branches (the read-out of the harmonic-balance curves)."""
    return peak([(b.gamma, b.value, b.stable) for b in branches(curve)], stable_only=True)


@dataclass(frozen=True)
class MaterialLaw:
    """The results of :func:`material_law`.

    Attributes
    ----------
    g_ratio, ratios : speeds and the damping ratio of (model, viscous) on them
    curves : multiple-scales curves keyed (E_e, E_v, law), derived forcing
    rows : the reductions, peaks and folds of Figs. 4-6 under both laws and forcings
    hb, ms : the validation case's harmonic-balance and multiple-scales curves by law
    dns_rows, mm_rows : the DNS steady states, and the peak drop by the consistent first order against M
    glue : dict of the page's glued values
    settings : the parameters the study ran with
    """

    g_ratio: np.ndarray
    ratios: dict
    curves: dict
    rows: list
    hb: dict
    ms: dict
    dns_rows: list
    mm_rows: list
    glue: dict = field(repr=False)
    settings: dict = field(repr=False)


def _drop(d):
    return 100.0 * (1 - d["material"] / d["partial"])


@dataclass(frozen=True)
class MaterialLawSettings:
    """The parameters of the chapter "The Kelvin law with the material derivative" (its parameters cell), checked
    on construction (``ValueError`` naming the parameter, its value and the allowed range).

    Parameters
    ----------
    Ee_values, Ev_values : list of float
        The belts (Ev_values[0] = 0, the undamped reference).
    e1, r1 : float or None
        None for the paper's.
    gamma_min, gamma_max, n_gamma : float, float, int
        The speed grid of Figs. 4-6, 0 <= gamma_min < gamma_max < 1.
    k, model, viscous : int, str, str
        Of the multiple-scales response.
    laws : list of str
        ("partial", "material").
    hb_Ee, hb_Ev, hb_span, hb_n_modes, hb_harmonics : float, float, (float, float), int, int
        The validation case and its harmonic balance.
    hb_check_levels, hb_check_span : (int, int), (float, float)
        (N, H) of the finer peak near it, and its span.
    other_forcing_span : (float, float)
        Span of the same drops under the other forcing.
    mm_M_values, mm_span, mm_n_gamma : list of int, (float, float), int
        The consistent first order's truncations M (at least two, increasing, >= 0) and its curve.
    dns_n_modes, dns_offsets, dns_between_folds : int, list of float, bool
        DNS speeds relative to the material upper fold (and between folds).
    ratio_gamma_max : float
        The damping ratio on [0, ratio_gamma_max].
    agree_factor : float
        The consistent theory "agrees" with harmonic balance when its drop lies within this fraction of the single
        mode's distance (0 < agree_factor < 1).
    """
    Ee_values: list = (400.0, 800.0, 1000.0)
    Ev_values: list = (0.0, 25.0, 50.0)
    e1: float | None = None
    r1: float | None = None
    gamma_min: float = 0.1
    gamma_max: float = 0.4
    n_gamma: int = 1501
    k: int = 1
    model: str = "full"
    viscous: str = "derived"
    laws: list = ("partial", "material")
    hb_Ee: float = 400.0
    hb_Ev: float = 25.0
    hb_span: tuple = (0.15, 0.35)
    hb_n_modes: int = 8
    hb_harmonics: int = 5
    hb_check_levels: tuple = (12, 7)
    hb_check_span: tuple = (0.2, 0.27)
    other_forcing_span: tuple = (0.2, 0.3)
    mm_M_values: list = (1, 2, 3, 4)
    mm_span: tuple = (0.18, 0.3)
    mm_n_gamma: int = 241
    dns_n_modes: int = 8
    dns_offsets: list = (-0.01, -0.002, 0.004)
    dns_between_folds: bool = True
    ratio_gamma_max: float = 0.95
    agree_factor: float = 0.5

    def __post_init__(self):
        (Ee_values, Ev_values, e1, r1, gamma_min, gamma_max, n_gamma, k, model, viscous, laws, hb_Ee, hb_Ev,
         hb_span, hb_n_modes, hb_harmonics, hb_check_levels, hb_check_span, other_forcing_span, mm_M_values,
         mm_span, mm_n_gamma, dns_n_modes, dns_offsets, dns_between_folds, ratio_gamma_max, agree_factor) = (
            self.Ee_values, self.Ev_values, self.e1, self.r1, self.gamma_min, self.gamma_max,
            self.n_gamma, self.k, self.model, self.viscous, self.laws, self.hb_Ee, self.hb_Ev,
            self.hb_span, self.hb_n_modes, self.hb_harmonics, self.hb_check_levels, self.hb_check_span,
            self.other_forcing_span, self.mm_M_values, self.mm_span, self.mm_n_gamma, self.dns_n_modes,
            self.dns_offsets, self.dns_between_folds, self.ratio_gamma_max, self.agree_factor)
        check_nonnegative("Ee_values", Ee_values)
        check_nonnegative("Ev_values", Ev_values)
        check_gamma([gamma_min, gamma_max] + list(hb_span) + [ratio_gamma_max],
                    "gamma_min/gamma_max/hb_span/ratio_gamma_max")
        if not (gamma_min < gamma_max and hb_span[0] < hb_span[1] and 0 < ratio_gamma_max):
            raise reject("gamma_max", repr(gamma_max), "gamma_min < gamma_max, hb_span increasing")
        n_gamma, k = check_mode_number(n_gamma, "n_gamma"), check_mode_number(k)
        check_choice("model", model, MODELS)
        check_choice("viscous", viscous, VISCOUS_CHOICES)
        for law in laws:
            check_choice("kelvin", law, KELVIN_LAWS)
        if list(laws) != ["partial", "material"]:
            raise reject("laws", repr(laws), "['partial', 'material'] (the chapter compares the two)")
        if len(Ev_values) < 2 or Ev_values[0] != 0.0:
            raise reject("Ev_values", repr(Ev_values), "[0.0, ...] with at least one damped value")
        check_nonnegative("hb_Ev", hb_Ev)
        hb_n_modes, hb_harmonics = check_mode_number(hb_n_modes, "hb_n_modes"), check_mode_number(hb_harmonics,
                                                                                                "hb_harmonics")
        dns_n_modes = check_mode_number(dns_n_modes, "dns_n_modes")
        hb_check_levels = [check_mode_number(v, "hb_check_levels") for v in hb_check_levels]
        check_gamma(list(hb_check_span) + list(mm_span) + list(other_forcing_span),
                    "hb_check_span/mm_span/other_forcing_span")
        for name, s in (("other_forcing_span", other_forcing_span), ("hb_check_span", hb_check_span),
                        ("mm_span", mm_span)):
            if not s[0] < s[1]:
                raise reject(name, repr(s), "increasing")
        mm_M_values = [check_mode_number(M + 1, "mm_M_values") - 1 for M in mm_M_values]
        if sorted(set(mm_M_values)) != list(mm_M_values) or len(mm_M_values) < 2:
            raise reject("mm_M_values", repr(mm_M_values), "at least two increasing truncations M >= 0")
        mm_n_gamma = check_mode_number(mm_n_gamma, "mm_n_gamma")
        if not 0 < agree_factor < 1:
            raise reject("agree_factor", repr(agree_factor), "0 < agree_factor < 1")
        if not isinstance(dns_between_folds, (bool, np.bool_)):
            raise reject("dns_between_folds", repr(dns_between_folds), "True or False")
        check_finite("dns_offsets", dns_offsets)
        BeltParameters.paper(Ee_values[0], e1=e1, r1=r1)
        set_ = functools.partial(object.__setattr__, self)
        for name, value in (("n_gamma", n_gamma), ("k", k), ("hb_n_modes", hb_n_modes),
                            ("hb_harmonics", hb_harmonics), ("dns_n_modes", dns_n_modes),
                            ("hb_check_levels", hb_check_levels), ("mm_M_values", mm_M_values),
                            ("mm_n_gamma", mm_n_gamma)):
            set_(name, value)


def material_law(settings: MaterialLawSettings) -> MaterialLaw:
    """The chapter "The Kelvin law with the material derivative": the damping ratio, Figs. 4-6 and their reductions
    under both laws, and the peak drop of Fig. 4 by multiple scales, harmonic balance, DNS and the consistent first
    order, under both forcings.

    Parameters
    ----------
    settings : MaterialLawSettings
        The chapter's parameters.

    Returns
    -------
    MaterialLaw
    """
    import warnings

    from scipy.optimize import brentq

    from . import analysis
    from ..numerics import readout
    from ..solvers.harmonic_balance import ContinuationWarning, continuation
    from ..model.problem import BeltProblem
    from ..solvers.simulate import ShootingOptions, steady_state
    from ..theory import multimode

    if not isinstance(settings, MaterialLawSettings):
        raise reject("settings", repr(type(settings).__name__), "a MaterialLawSettings")
    (Ee_values, Ev_values, e1, r1, gamma_min, gamma_max, n_gamma, k, model, viscous, laws, hb_Ee, hb_Ev, hb_span,
     hb_n_modes, hb_harmonics, hb_check_levels, hb_check_span, other_forcing_span, mm_M_values, mm_span,
     mm_n_gamma, dns_n_modes, dns_offsets, dns_between_folds, ratio_gamma_max, agree_factor) = (
        settings.Ee_values, settings.Ev_values, settings.e1, settings.r1, settings.gamma_min,
        settings.gamma_max, settings.n_gamma, settings.k, settings.model, settings.viscous, settings.laws,
        settings.hb_Ee, settings.hb_Ev, settings.hb_span, settings.hb_n_modes, settings.hb_harmonics,
        settings.hb_check_levels, settings.hb_check_span, settings.other_forcing_span, settings.mm_M_values,
        settings.mm_span, settings.mm_n_gamma, settings.dns_n_modes, settings.dns_offsets,
        settings.dns_between_folds, settings.ratio_gamma_max, settings.agree_factor)
    base = BeltParameters.paper(Ee_values[0], e1=e1, r1=r1)
    e1, r1 = base.e1, base.r1
    gamma = np.linspace(gamma_min, gamma_max, n_gamma)
    G = {}

    def params(Ee, Ev, law, convention="derived"):
        return BeltParameters(Ee=Ee, Ev=Ev, e1=e1, r1=r1, forcing_convention=convention, kelvin=law)

    def curve(Ee, Ev, law, convention="derived", g=gamma):
        return response(params(Ee, Ev, law, convention), g, k=k, model=model, viscous=viscous)

    sym_err = m2k_gamma_check(k)
    G["ml_sym_err"] = max(v[0] for v in sym_err.values())
    G["ml_quad_err"] = max(v[1] for v in sym_err.values())

    # the damping ratio
    g_ratio = np.linspace(0.0, ratio_gamma_max, 400)
    gamma_res = float(analysis.resonance_speeds(r1, 1, k))
    ratios = {(m, v): damping_ratio(k, g_ratio, m, v)
              for m, v in (("full", "derived"), ("quasi-static", "derived"), ("quasi-static", "paper"))}
    for gv, name in ((0.1, "01"), (gamma_res, "res"), (0.4, "04"), (0.8, "08")):
        G[f"ml_ratio_{name}"] = float(damping_ratio(k, np.array([gv]), model, viscous)[0])
        G[f"ml_ratio_qs_{name}"] = float(damping_ratio(k, np.array([gv]), "quasi-static", "derived")[0])
    G["ml_gamma_res"] = gamma_res

    # Figs. 4-6 under both laws: reductions (the Figs. 4-6 chapter's amplitude_reduction), peaks and folds
    curves = {(Ee, Ev, law): curve(Ee, Ev, law) for Ee in Ee_values for Ev in Ev_values for law in laws}
    rows = []
    for conv in FORCING_CONVENTIONS:
        for Ee in Ee_values:
            ref = curve(Ee, 0.0, "partial", conv)
            ref_max, _ = analysis.largest_stable(ref)
            for Ev in Ev_values[1:]:
                for law in laws:
                    c = curve(Ee, Ev, law, conv) if conv != "derived" else curves[(Ee, Ev, law)]
                    amax, gmax = analysis.largest_stable(c)
                    fl = sorted(f.gamma for f in folds(c))
                    rows.append(dict(convention=conv, Ee=Ee, Ev=Ev, law=law,
                                     reduction_pct=analysis.amplitude_reduction(c, ref), max_alpha=amax,
                                     gamma_at_max=gmax, ref_max_alpha=ref_max, fold_low=fl[0] if fl else np.nan,
                                     fold_high=fl[-1] if len(fl) > 1 else np.nan))
    by = {(r["convention"], r["Ee"], r["Ev"], r["law"]): r for r in rows}
    for (conv, Ee, Ev, law), r in by.items():
        tag = f"{conv}_{Ee:g}_{Ev:g}_{law}"
        G[f"ml_red_{tag}"] = float(r["reduction_pct"])
        G[f"ml_peak_{tag}"] = float(r["max_alpha"])
        G[f"ml_gpeak_{tag}"] = float(r["gamma_at_max"])
    diffs = [by[(c, Ee, Ev, "material")]["reduction_pct"] - by[(c, Ee, Ev, "partial")]["reduction_pct"]
             for c in FORCING_CONVENTIONS for Ee in Ee_values for Ev in Ev_values[1:]]
    G["ml_diff_min"], G["ml_diff_max"] = float(min(diffs)), float(max(diffs))
    # the paper's orderings, case by case: more E_v more reduction, more E_e less
    red = {key: r["reduction_pct"] for key, r in by.items()}
    order = [(red[(c, Ee, Ev_values[-1], law)] > red[(c, Ee, Ev_values[1], law)])
             and all(red[(c, Ee_values[i], Ev, law)] > red[(c, Ee_values[i + 1], Ev, law)]
                     for i in range(len(Ee_values) - 1))
             for c in FORCING_CONVENTIONS for law in laws for Ev in Ev_values[1:] for Ee in Ee_values]
    G["ml_order_same"] = share_verdict(sum(order), len(order), words="reproduction")
    step = (gamma_max - gamma_min) / (n_gamma - 1)
    at_end = [r for r in rows if r["gamma_at_max"] >= gamma_max - 0.5 * step]
    before_fold = [r["fold_high"] - r["gamma_at_max"] for r in rows
                   if r not in at_end and np.isfinite(r["fold_high"]) and r["fold_high"] >= r["gamma_at_max"]]
    G["ml_n_rows"], G["ml_n_at_fold"] = len(rows), len(before_fold)
    G["ml_before_fold_max"] = float(max(before_fold)) if before_fold else float("nan")
    G["ml_n_at_end"], G["ml_gamma_max"] = len(at_end), float(gamma_max)
    # the E_v that gives the paper's law the material law's peak (Fig. 4, derived forcing): the equivalent damping
    Ee4, Ev4 = Ee_values[0], Ev_values[1]
    g_fine = np.linspace(0.2, 0.3, 2001)
    Ev_equiv = brentq(lambda ev: analysis.largest_stable(curve(Ee4, ev, "partial", g=g_fine))[0]
                      - analysis.largest_stable(curve(Ee4, Ev4, "material", g=g_fine))[0], Ev4 * 0.5, Ev4 * 3.0,
                      xtol=1e-8)
    G["ml_Ev_equiv"], G["ml_Ev_equiv_ratio"] = float(Ev_equiv), float(Ev_equiv / Ev4)
    G["ml_Ee4"], G["ml_Ev4"] = float(Ee4), float(Ev4)

    # validation: harmonic balance and DNS of the PDE
    hb, ms = {}, {}
    for law in laws:
        p = params(hb_Ee, hb_Ev, law)
        with warnings.catch_warnings():
            warnings.simplefilter("error", ContinuationWarning)   # a curve that stops early fails the study
            hb[law] = continuation(BeltProblem(p, model=model, viscous=viscous), tuple(hb_span), n_modes=hb_n_modes,
                                   harmonics=hb_harmonics)
        ms[law] = response(p, np.linspace(*hb_span, 2001), k=k, model=model, viscous=viscous)
    c_hb = hb["material"]
    f_hi, f_lo = float(np.max(c_hb.folds)), float(np.min(c_hb.folds))
    dns_speeds = [f_hi + d for d in dns_offsets] + ([0.5 * (f_lo + f_hi)] if dns_between_folds else [])
    dns_rows = []
    for gd in dns_speeds:
        for st in analysis.hb_states_at(c_hb, gd):
            if not st.stable:
                continue
            d = steady_state(BeltProblem(params(hb_Ee, hb_Ev, "material"), model=model, viscous=viscous), gd,
                             n_modes=dns_n_modes, y0=st.y0 if dns_n_modes == hb_n_modes else None,
                             options=ShootingOptions(h_omega=0.25))
            dns_rows.append(dict(gamma=gd, hb=st.midspan_amplitude, dns=d.midspan_amplitude, dns_stable=d.stable,
                                 converged=d.converged, rel=abs(d.midspan_amplitude / st.midspan_amplitude - 1)))
    sqrt2 = float(np.sqrt(2.0))
    ms_peak = {law: stable_peak(ms[law]).value * sqrt2 for law in laws}     # midspan: alpha |psi(1/2)|
    hb_peak = {law: readout.peak(hb[law], stable_only=True).value for law in laws}
    ms_fold = {law: max(f.gamma for f in folds(ms[law])) for law in laws}
    for law in laws:
        G[f"ml_hb_peak_{law}"], G[f"ml_ms_peak_{law}"] = hb_peak[law], ms_peak[law]
        G[f"ml_hb_fold_{law}"] = float(np.max(hb[law].folds))
        G[f"ml_ms_fold_{law}"] = float(ms_fold[law])
        G[f"ml_hb_ms_{law}"] = 100.0 * (ms_peak[law] / hb_peak[law] - 1.0)
    hb_drop, ms_drop = _drop(hb_peak), _drop(ms_peak)
    G["ml_hb_drop"], G["ml_ms_drop"], G["ml_drop_ratio"] = hb_drop, ms_drop, ms_drop / hb_drop
    G["ml_ratio_hb_fold"] = float(damping_ratio(k, np.array([f_hi]), model, viscous)[0])
    G["ml_ratio_ms_fold"] = float(damping_ratio(k, np.array([float(ms_fold["material"])]), model, viscous)[0])
    G["ml_dns_n"] = len(dns_rows)
    G["ml_dns_err"] = float(max(r["rel"] for r in dns_rows))
    G["ml_dns_ok"] = share_verdict(sum(bool(r["converged"] and r["dns_stable"]) for r in dns_rows), len(dns_rows))
    G["ml_hb_N"], G["ml_hb_H"] = hb_n_modes, hb_harmonics

    # the same drop by a finer harmonic balance near the peak and by the consistent first order over 1, 3, ..., 2M+1
    hb_fine = {}
    for law in laws:
        with warnings.catch_warnings():
            warnings.simplefilter("error", ContinuationWarning)
            c = continuation(BeltProblem(params(hb_Ee, hb_Ev, law), model=model, viscous=viscous), tuple(hb_check_span),
                             n_modes=hb_check_levels[0], harmonics=hb_check_levels[1])
        hb_fine[law] = readout.peak(c, stable_only=True).value
    hb_drop_fine = _drop(hb_fine)
    mm_rows = []
    for M in mm_M_values:
        pk = {law: readout.peak(multimode.continuation(params(hb_Ee, hb_Ev, law), tuple(mm_span), k=k, M=M,
                                                       model=model, viscous=viscous, n_gamma=mm_n_gamma),
                                stable_only=True).value for law in laws}
        mm_rows.append(dict(M=M, peak_partial=pk["partial"], peak_material=pk["material"], drop_pct=_drop(pk)))
    mm_drop = mm_rows[-1]["drop_pct"]
    G["ml_hb_fine_N"], G["ml_hb_fine_H"] = hb_check_levels[0], hb_check_levels[1]
    G["ml_hb_drop_fine"], G["ml_hb_drop_change"] = hb_drop_fine, abs(hb_drop_fine - hb_drop)
    G["ml_mm_drops"] = ", ".join(f"{r['drop_pct']:.2f} %" for r in mm_rows)
    G["ml_mm_Ms"] = ", ".join(f"{r['M']}" for r in mm_rows)
    G["ml_mm_drop"], G["ml_mm_M"] = mm_drop, mm_rows[-1]["M"]
    G["ml_mm_last_change"] = abs(mm_rows[-1]["drop_pct"] - mm_rows[-2]["drop_pct"])
    # the consistent theory explains the single mode's excess when it lies within agree_factor of its distance
    G["ml_mm_word"] = verdict(mm_drop, hb_drop_fine, agree_factor * abs(ms_drop - hb_drop_fine), relative=False)
    # the same three drops under the other forcing (HB at hb_check_levels)
    other = next(c for c in FORCING_CONVENTIONS if c != "derived")
    o_hb, o_ms, o_mm = {}, {}, {}
    g_other = np.linspace(*other_forcing_span, 2001)
    for law in laws:
        p = params(hb_Ee, hb_Ev, law, other)
        with warnings.catch_warnings():
            warnings.simplefilter("error", ContinuationWarning)
            c = continuation(BeltProblem(p, model=model, viscous=viscous), tuple(other_forcing_span),
                             n_modes=hb_check_levels[0], harmonics=hb_check_levels[1])
        o_hb[law] = readout.peak(c, stable_only=True)
        o_ms[law] = stable_peak(response(p, g_other, k=k, model=model, viscous=viscous)).value
        o_mm[law] = readout.peak(multimode.continuation(p, tuple(other_forcing_span), k=k, M=mm_M_values[-1],
                                                        model=model, viscous=viscous, n_gamma=mm_n_gamma),
                                 stable_only=True).value
    if any(pk.at_end for pk in o_hb.values()):
        raise RuntimeError(f"the {other} forcing's HB peak sits at an end of other_forcing_span = {other_forcing_span}")
    o_hb_drop, o_ms_drop, o_mm_drop = _drop({law: v.value for law, v in o_hb.items()}), _drop(o_ms), _drop(o_mm)
    G["ml_other"] = other
    G["ml_o_hb_drop"], G["ml_o_ms_drop"], G["ml_o_mm_drop"] = o_hb_drop, o_ms_drop, o_mm_drop
    G["ml_o_mm_word"] = verdict(o_mm_drop, o_hb_drop, agree_factor * abs(o_ms_drop - o_hb_drop), relative=False)
    settings = dict(Ee_values=list(Ee_values), Ev_values=list(Ev_values), laws=list(laws), k=k, model=model,
                    base=base, gamma=gamma, gamma_res=gamma_res, hb_Ev=hb_Ev, hb_n_modes=hb_n_modes,
                    hb_harmonics=hb_harmonics, dns_n_modes=dns_n_modes, hb_span=tuple(hb_span),
                    validation_params=params(hb_Ee, hb_Ev, "material"))
    return MaterialLaw(g_ratio=g_ratio, ratios=ratios, curves=curves, rows=rows, hb=hb, ms=ms, dns_rows=dns_rows,
                       mm_rows=mm_rows, glue=G, settings=settings)


def reduction_table(result: MaterialLaw) -> str:
    """The reductions, peaks and folds of Figs. 4-6 under both laws and forcings (:func:`material_law`'s rows) as
    a Markdown table; "beyond" where the upper fold lies past the speed range."""
    if not isinstance(result, MaterialLaw):
        raise reject("result", type(result).__name__, "a MaterialLaw (material_law)")
    cell = lambda v: f"{v:.4f}" if np.isfinite(v) else "beyond"          # noqa: E731
    lines = ["| forcing | $E_e$ | $E_v$ | law | reduction (%) | max $\\alpha_1$ | at $\\gamma$ | lower fold "
             "| upper fold |", "|---|---|---|---|---|---|---|---|---|"]
    lines += [f"| {r['convention']} | {r['Ee']:g} | {r['Ev']:g} | {r['law']} | {r['reduction_pct']:.2f} "
              f"| {r['max_alpha']:.6f} | {r['gamma_at_max']:.4f} | {cell(r['fold_low'])} | {cell(r['fold_high'])} |"
              for r in result.rows]
    return "\n".join(lines)
