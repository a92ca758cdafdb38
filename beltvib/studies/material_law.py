"""The Kelvin law with the material derivative against the paper's eq. (12), by multiple scales and harmonic balance.

* :func:`damping_ratio`: the ratio of the material law's modal damping to the paper's, against the speed;
* :func:`m2k_gamma_check`: the symbolic check of that ratio (sympy);
* :func:`stable_peak`: the peak of a multiple-scales curve over its stable states (``readout.peak``);
* :func:`drop_summary`, :func:`refine_drop`: the peak drop under the material law, refined over levels (N, H), M or
  grids by the package's rule (:func:`beltvib.numerics.readout.converged_reference`) with both laws at one level;
* :func:`resonance_verdict`: whether the 3:1 internal resonance explains the single mode's excess, in words;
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
from ..numerics.readout import Peak, response_peak, share_verdict
from ..numerics.readout import response_folds as folds
from ..theory.coefficients import coefficients
from ..theory.response import response

__all__ = ["damping_ratio", "m2k_gamma_check", "stable_peak", "drop_summary", "refine_drop", "resonance_verdict",
           "MaterialLaw",
           "MaterialLawSettings", "material_law", "reduction_table"]

#: the laws compared, in the order of :class:`MaterialLawSettings` ``laws``
LAWS = ("partial", "material")
#: the quantities read per law at each level (peak over stable states, the primary fold pair)
READOUTS = ("peak", "lower", "upper")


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
    """The largest stable alpha_k of a multiple-scales ResponseCurve, located between the grid speeds by
    :func:`beltvib.numerics.readout.response_peak` (the one read-out of a multiple-scales peak in the book), as a
    :class:`~beltvib.numerics.readout.Peak` (``index``: the nearest grid speed; ``branch`` -1: not read by branch);
    NaN where no state is stable."""
    g = np.asarray(curve.gamma, dtype=float)
    if not np.any(np.asarray(curve.stable) & np.isfinite(np.asarray(curve.amplitude))):
        return Peak(float("nan"), float("nan"), -1, -1, False, True)
    value, at = response_peak(curve, "alpha")
    return Peak(value, at, -1, int(np.argmin(np.abs(g - at))), bool(at in (g[0], g[-1])), True)


def drop_summary(readouts: dict) -> dict:
    """The read-out of one level of :func:`refine_drop`: the peak and folds of each law and the peak drop.

    Parameters
    ----------
    readouts : dict
        {law: {"peak", "lower", "upper"}} for both laws ("partial", "material"): the peak and the primary fold
        speeds of that law's curve (NaN where the curve has no such fold); peaks finite and > 0.

    Returns
    -------
    dict
        {"peak_<law>", "lower_<law>", "upper_<law>"} for each law, and "drop": 100 (1 - peak_material / peak_partial),
        the percentage by which the material law lowers the peak.
    """
    if not isinstance(readouts, dict) or set(readouts) != set(LAWS) or any(
            not isinstance(readouts[law], dict) or set(readouts[law]) != set(READOUTS) for law in LAWS):
        raise reject("readouts", repr(readouts)[:80], f"{{law: {{{', '.join(READOUTS)}}}}} for the laws {LAWS}")
    out = {}
    for law in LAWS:
        pk = readouts[law]["peak"]
        if isinstance(pk, (bool, str)) or np.ndim(pk) or not (np.isfinite(float(pk)) and float(pk) > 0):
            raise reject(f"readouts[{law!r}]['peak']", repr(pk), "a finite number > 0")
        for q in READOUTS:
            out[f"{q}_{law}"] = float(readouts[law][q])
    out["drop"] = 100.0 * (1.0 - out["peak_material"] / out["peak_partial"])
    return out


def refine_drop(compute, levels, rtol: float):
    """The peak drop under the material law by the package's rule: both laws at one level, refined over ``levels``
    until two successive levels agree (:func:`beltvib.numerics.readout.converged_reference`: every peak and fold
    speed of both laws changes by less than ``rtol``, relative); the drop's change at the last step is its
    resolution (``last_change["drop"]``, |new - old| in percentage points; the other changes relative).

    Parameters
    ----------
    compute : callable
        ``compute(level)`` -> (curves, readouts): anything (e.g. {law: curve}) and the read-outs of
        :func:`drop_summary`.
    levels : sequence
        At least two levels in refinement order ((N, H) pairs, truncations M, grid sizes).
    rtol : float
        0 < rtol < 0.1.

    Returns
    -------
    beltvib.numerics.readout.ConvergedReference
        ``value`` the (curves, readouts) of the last level, ``summary`` its :func:`drop_summary`, ``levels`` the
        levels computed, ``converged`` whether two agreed.
    """
    from ..numerics import readout

    if isinstance(rtol, (bool, str)) or np.ndim(rtol) or not 0 < float(rtol) < 0.1:
        raise reject("rtol", repr(rtol), "0 < rtol < 0.1")
    if not callable(compute):
        raise reject("compute", repr(compute), "a callable level -> (curves, readouts)")
    tol = {f"{q}_{law}": float(rtol) for law in LAWS for q in READOUTS}
    return readout.converged_reference(compute, levels, lambda r: drop_summary(r[1]), tol, absolute=("drop",))


#: the sentence of :func:`resonance_verdict` per case: both forcings agree, one differs, otherwise
RESONANCE_SENTENCES = {
    "agrees": "the single mode's excess comes mostly from the 3:1 internal resonance it leaves out (which the "
              "consistent theory keeps), not from the rest of the PDE",
    "differs": "the 3:1 internal resonance, which the consistent theory keeps, does not explain the single mode's "
               "excess by itself",
    "open": "the references' resolution does not decide whether the 3:1 internal resonance explains the single "
            "mode's excess",
}


def resonance_verdict(word_derived: str, word_other: str) -> str:
    """Whether the 3:1 internal resonance explains the single mode's excess drop, from the words of the consistent
    theory's drop against harmonic balance under the two forcings (:func:`beltvib.numerics.readout.judged`: "agrees",
    "agrees partly", "differs", "undecided"): :data:`RESONANCE_SENTENCES` "agrees" when both agree, "differs" when
    one differs, else "open"."""
    allowed = ("agrees", "agrees partly", "differs", "undecided")
    for name, w in (("word_derived", word_derived), ("word_other", word_other)):
        if w not in allowed:
            raise reject(name, repr(w), f"one of {allowed}")
    if word_derived == word_other == "agrees":
        return RESONANCE_SENTENCES["agrees"]
    if "differs" in (word_derived, word_other):
        return RESONANCE_SENTENCES["differs"]
    return RESONANCE_SENTENCES["open"]


@dataclass(frozen=True)
class MaterialLaw:
    """The results of :func:`material_law`.

    Attributes
    ----------
    g_ratio, ratios : speeds and the damping ratio of (model, viscous) on them
    curves : multiple-scales curves keyed (E_e, E_v, law), derived forcing
    rows : the reductions, peaks and folds of Figs. 4-6 under both laws and forcings
    hb : the validation case's harmonic-balance curves by law at the DNS check's level (hb_n_modes, hb_harmonics)
    hb_ref : its curves by law at the converged level, on hb_ref_span (the tip)
    ms : its multiple-scales curves by law on the converged grid
    dns_rows, mm_rows : the DNS steady states, and the peak drop by the consistent first order per M computed
    glue : dict of the page's glued values
    settings : the parameters the study ran with
    """

    g_ratio: np.ndarray
    ratios: dict
    curves: dict
    rows: list
    hb: dict
    hb_ref: dict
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
        The validation case and the harmonic balance the DNS checks (one explicit level, the whole span).
    hb_levels, hb_ref_span : list of (int, int) or None, (float, float)
        The levels (N, H) over which the reference peaks and folds of both laws are refined until two successive
        levels agree by :data:`beltvib.solvers.harmonic_balance.LEVEL_RTOL` (None: that module's ``LEVELS``), and
        the span they are computed on (the tip: the peak and both folds).
    other_forcing_span : (float, float)
        Span of the same drops under the other forcing (harmonic balance refined over ``hb_levels`` there too).
    mm_M_levels, mm_span, mm_n_gamma : list of int or None, (float, float), int
        The consistent first order's truncations M, refined until two successive ones agree by
        :data:`beltvib.theory.multimode.M_RTOL` (None: M = 1, 2, ... as :func:`beltvib.theory.multimode.continuation`
        without M), and its curve.
    ms_grid_levels : list of int
        The grid sizes over ``hb_span`` (and ``other_forcing_span``) of the single-mode peaks, refined by the same
        rule (at least two, increasing).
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
    hb_levels: list | None = None
    hb_ref_span: tuple = (0.2, 0.27)
    other_forcing_span: tuple = (0.2, 0.3)
    mm_M_levels: list | None = None
    mm_span: tuple = (0.18, 0.3)
    mm_n_gamma: int = 241
    ms_grid_levels: list = (1001, 2001, 4001)
    dns_n_modes: int = 8
    dns_offsets: list = (-0.01, -0.002, 0.004)
    dns_between_folds: bool = True
    ratio_gamma_max: float = 0.95
    agree_factor: float = 0.5

    def __post_init__(self):
        (Ee_values, Ev_values, e1, r1, gamma_min, gamma_max, n_gamma, k, model, viscous, laws, hb_Ee, hb_Ev,
         hb_span, hb_n_modes, hb_harmonics, hb_levels, hb_ref_span, other_forcing_span, mm_M_levels,
         mm_span, mm_n_gamma, ms_grid_levels, dns_n_modes, dns_offsets, dns_between_folds, ratio_gamma_max,
         agree_factor) = (
            self.Ee_values, self.Ev_values, self.e1, self.r1, self.gamma_min, self.gamma_max,
            self.n_gamma, self.k, self.model, self.viscous, self.laws, self.hb_Ee, self.hb_Ev,
            self.hb_span, self.hb_n_modes, self.hb_harmonics, self.hb_levels, self.hb_ref_span,
            self.other_forcing_span, self.mm_M_levels, self.mm_span, self.mm_n_gamma, self.ms_grid_levels,
            self.dns_n_modes, self.dns_offsets, self.dns_between_folds, self.ratio_gamma_max, self.agree_factor)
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
        from ..solvers.harmonic_balance import LEVELS
        from ..theory.multimode import check_M_levels

        if hb_levels is None:
            hb_levels = LEVELS
        if isinstance(hb_levels, (str, bytes)) or np.ndim(hb_levels) != 2 or np.shape(hb_levels)[1] != 2 \
                or len(hb_levels) < 2:
            raise reject("hb_levels", repr(hb_levels), "None or at least two (N, H) pairs")
        hb_levels = tuple((check_mode_number(N, "hb_levels N"), check_mode_number(H, "hb_levels H"))
                          for N, H in hb_levels)
        try:
            mm_M_levels = check_M_levels(None if mm_M_levels is None else list(mm_M_levels), k)
        except (ValueError, TypeError) as exc:
            raise reject("mm_M_levels", repr(mm_M_levels), "None or at least two increasing truncations M >= 0 "
                         f"({exc})") from None
        if isinstance(ms_grid_levels, (str, bytes)) or np.ndim(ms_grid_levels) != 1 or len(ms_grid_levels) < 2:
            raise reject("ms_grid_levels", repr(ms_grid_levels), "at least two increasing grid sizes >= 3")
        ms_grid_levels = tuple(check_mode_number(n, "ms_grid_levels") for n in ms_grid_levels)
        if ms_grid_levels[0] < 3 or any(b <= a for a, b in zip(ms_grid_levels, ms_grid_levels[1:])):
            raise reject("ms_grid_levels", repr(ms_grid_levels), "at least two increasing grid sizes >= 3")
        check_gamma(list(hb_ref_span) + list(mm_span) + list(other_forcing_span),
                    "hb_ref_span/mm_span/other_forcing_span")
        for name, s in (("other_forcing_span", other_forcing_span), ("hb_ref_span", hb_ref_span),
                        ("mm_span", mm_span)):
            if not s[0] < s[1]:
                raise reject(name, repr(s), "increasing")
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
                            ("hb_levels", hb_levels), ("mm_M_levels", mm_M_levels),
                            ("mm_n_gamma", mm_n_gamma), ("ms_grid_levels", ms_grid_levels)):
            set_(name, value)


def material_law(settings: MaterialLawSettings) -> MaterialLaw:
    """The chapter "The Kelvin law with the material derivative": the damping ratio, Figs. 4-6 and their reductions
    under both laws, and the peak drop of Fig. 4 by multiple scales, harmonic balance, DNS and the consistent first
    order, under both forcings.  The drops by harmonic balance (over ``hb_levels``), the consistent first order (over
    ``mm_M_levels``) and the single mode (over ``ms_grid_levels``) are each refined by :func:`refine_drop` (both laws
    at one level); a refinement that runs out of levels raises ``RuntimeError``.  The glue records the levels
    computed (``ml_*_levels``), the level reached (``ml_*_level``), the largest relative change of a peak or fold at
    the last step (``ml_*_last_change``) and the drop's change there (``ml_*_drop_res``, points).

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
    from ..solvers.harmonic_balance import LEVEL_RTOL, ContinuationWarning, continuation
    from ..model.problem import BeltProblem
    from ..solvers.simulate import ShootingOptions, steady_state
    from ..theory import multimode
    from ..theory.multimode import M_RTOL

    if not isinstance(settings, MaterialLawSettings):
        raise reject("settings", repr(type(settings).__name__), "a MaterialLawSettings")
    (Ee_values, Ev_values, e1, r1, gamma_min, gamma_max, n_gamma, k, model, viscous, laws, hb_Ee, hb_Ev, hb_span,
     hb_n_modes, hb_harmonics, hb_levels, hb_ref_span, other_forcing_span, mm_M_levels, mm_span,
     mm_n_gamma, ms_grid_levels, dns_n_modes, dns_offsets, dns_between_folds, ratio_gamma_max, agree_factor) = (
        settings.Ee_values, settings.Ev_values, settings.e1, settings.r1, settings.gamma_min,
        settings.gamma_max, settings.n_gamma, settings.k, settings.model, settings.viscous, settings.laws,
        settings.hb_Ee, settings.hb_Ev, settings.hb_span, settings.hb_n_modes, settings.hb_harmonics,
        settings.hb_levels, settings.hb_ref_span, settings.other_forcing_span, settings.mm_M_levels,
        settings.mm_span, settings.mm_n_gamma, settings.ms_grid_levels, settings.dns_n_modes, settings.dns_offsets,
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
    def hb_curve(p, span, level, **kw):
        with warnings.catch_warnings():
            warnings.simplefilter("error", ContinuationWarning)   # a curve that stops early fails the study
            return continuation(BeltProblem(p, model=model, viscous=viscous), tuple(span), n_modes=level[0],
                                harmonics=level[1], **kw)

    def read(c):                                 # HB and multi-mode curves: stable peak, primary folds
        pair = readout.fold_pair(c)
        return {"peak": readout.peak(c, stable_only=True).value, "lower": pair.lower, "upper": pair.upper}

    def read_ms(c):                              # single mode: midspan alpha |psi(1/2)|, located folds
        fl = sorted(f.gamma for f in folds(c))
        return {"peak": stable_peak(c).value * sqrt2, "lower": fl[0] if fl else np.nan,
                "upper": fl[-1] if len(fl) > 1 else np.nan}

    def by_hb(convention, span):
        def compute(level):
            cs = {law: hb_curve(params(hb_Ee, hb_Ev, law, convention), span, level) for law in laws}
            return cs, {law: read(c) for law, c in cs.items()}
        return refine_drop(compute, hb_levels, LEVEL_RTOL)

    def by_mm(convention, span):
        def compute(M):
            cs = {law: multimode.continuation(params(hb_Ee, hb_Ev, law, convention), tuple(span), k=k, M=int(M),
                                              model=model, viscous=viscous, n_gamma=mm_n_gamma) for law in laws}
            return cs, {law: read(c) for law, c in cs.items()}
        return refine_drop(compute, mm_M_levels, M_RTOL)

    def by_ms(convention, span):
        def compute(n):
            cs = {law: response(params(hb_Ee, hb_Ev, law, convention), np.linspace(*span, n), k=k, model=model,
                                viscous=viscous) for law in laws}
            return cs, {law: read_ms(c) for law, c in cs.items()}
        return refine_drop(compute, ms_grid_levels, LEVEL_RTOL)

    sqrt2 = float(np.sqrt(2.0))
    hb = {law: hb_curve(params(hb_Ee, hb_Ev, law), hb_span, (hb_n_modes, hb_harmonics)) for law in laws}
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
    G["ml_dns_n"] = len(dns_rows)
    G["ml_dns_err"] = float(max(r["rel"] for r in dns_rows))
    G["ml_dns_ok"] = share_verdict(sum(bool(r["converged"] and r["dns_stable"]) for r in dns_rows), len(dns_rows))
    G["ml_hb_N"], G["ml_hb_H"] = hb_n_modes, hb_harmonics
    G["ml_hb_dns_drop"] = _drop({law: readout.peak(hb[law], stable_only=True).value for law in laws})

    # the drop by each method under each forcing, every one refined by the package's rule (both laws at one level)
    other = next(c for c in FORCING_CONVENTIONS if c != "derived")
    refs = {("derived", "hb"): by_hb("derived", hb_ref_span), ("derived", "mm"): by_mm("derived", mm_span),
            ("derived", "ms"): by_ms("derived", hb_span), (other, "hb"): by_hb(other, other_forcing_span),
            (other, "mm"): by_mm(other, other_forcing_span), (other, "ms"): by_ms(other, other_forcing_span)}
    for (conv, method), ref in refs.items():
        if not ref.converged:
            raise RuntimeError(f"the {method} drop under the {conv} forcing did not converge over the levels "
                               f"{ref.levels} (last change {ref.last_change})")
    if any(readout.peak(c, stable_only=True).at_end for c in refs[(other, "hb")].value[0].values()):
        raise RuntimeError(f"the {other} forcing's HB peak sits at an end of other_forcing_span = {other_forcing_span}")
    fmt_level = {"hb": lambda lv: f"({lv[0]}, {lv[1]})", "mm": str, "ms": str}
    res = {}
    for (conv, method), ref in refs.items():
        tag = f"ml_{'' if conv == 'derived' else 'o_'}{method}"
        res[(conv, method)] = float(ref.last_change["drop"])
        G[f"{tag}_drop"], G[f"{tag}_drop_res"] = float(ref.summary["drop"]), res[(conv, method)]
        G[f"{tag}_level"] = fmt_level[method](ref.level)
        G[f"{tag}_levels"] = ", ".join(fmt_level[method](lv) for lv in ref.levels)
        G[f"{tag}_last_change"] = float(max(ref.last_change[q] for q in ref.tolerances))
    G["ml_hb_rtol"], G["ml_mm_rtol"] = LEVEL_RTOL, M_RTOL
    G["ml_hb_ref_span"] = f"[{hb_ref_span[0]:g}, {hb_ref_span[1]:g}]"
    G["ml_agree_factor"] = float(agree_factor)
    G["ml_hb_N_ref"], G["ml_hb_H_ref"] = refs[("derived", "hb")].level
    G["ml_mm_M"] = int(refs[("derived", "mm")].level)
    G["ml_hb_dns_drop_vs_ref"] = abs(G["ml_hb_dns_drop"] - G["ml_hb_drop"])
    sm, sh = refs[("derived", "ms")].summary, refs[("derived", "hb")].summary
    for law in laws:
        G[f"ml_hb_peak_{law}"], G[f"ml_ms_peak_{law}"] = sh[f"peak_{law}"], sm[f"peak_{law}"]
        G[f"ml_hb_fold_{law}"], G[f"ml_ms_fold_{law}"] = sh[f"upper_{law}"], sm[f"upper_{law}"]
        G[f"ml_hb_ms_{law}"] = 100.0 * (sm[f"peak_{law}"] / sh[f"peak_{law}"] - 1.0)
    G["ml_drop_ratio"] = G["ml_ms_drop"] / G["ml_hb_drop"]
    G["ml_ratio_hb_fold"] = float(damping_ratio(k, np.array([sh["upper_material"]]), model, viscous)[0])
    G["ml_ratio_ms_fold"] = float(damping_ratio(k, np.array([sm["upper_material"]]), model, viscous)[0])
    mm_rows = [dict(M=int(M), peak_partial=s_["peak_partial"], peak_material=s_["peak_material"], drop_pct=s_["drop"])
               for M, s_ in zip(refs[("derived", "mm")].levels, refs[("derived", "mm")].summaries)]
    G["ml_mm_drops"] = ", ".join(f"{r['drop_pct']:.2f} %" for r in mm_rows)
    # the consistent theory explains the single mode's excess when its drop lies within agree_factor of the single
    # mode's distance from harmonic balance, decided when the margin exceeds the two references' resolutions
    words = {}
    for conv in ("derived", other):
        d_hb, d_mm, d_ms = (float(refs[(conv, m)].summary["drop"]) for m in ("hb", "mm", "ms"))
        spread = res[(conv, "hb")] + res[(conv, "mm")]
        words[conv] = readout.judged(d_mm, d_hb, agree_factor * abs(d_ms - d_hb), spread, words="agreement")
    G["ml_mm_word"], G["ml_o_mm_word"], G["ml_other"] = words["derived"], words[other], other
    for pre in ("ml", "ml_o"):                  # each theory's drop against harmonic balance, in points
        for m in ("mm", "ms"):
            G[f"{pre}_{m}_minus_hb"] = G[f"{pre}_{m}_drop"] - G[f"{pre}_hb_drop"]
    G["ml_mm_side"] = ("on the same side" if all(G[f"{pre}_mm_minus_hb"] * G[f"{pre}_ms_minus_hb"] > 0
                                                 for pre in ("ml", "ml_o")) else
                       "on the other side" if all(G[f"{pre}_mm_minus_hb"] * G[f"{pre}_ms_minus_hb"] < 0
                                                  for pre in ("ml", "ml_o")) else "on either side by forcing")
    G["ml_mm_gap_share"] = 100.0 * abs(G["ml_mm_drop"] - G["ml_hb_drop"]) / abs(G["ml_ms_drop"] - G["ml_hb_drop"])
    G["ml_o_mm_gap_share"] = 100.0 * abs(G["ml_o_mm_drop"] - G["ml_o_hb_drop"]) / abs(G["ml_o_ms_drop"]
                                                                                       - G["ml_o_hb_drop"])
    G["ml_mm_conclusion"] = resonance_verdict(words["derived"], words[other])
    hb_ref = dict(refs[("derived", "hb")].value[0])
    settings = dict(Ee_values=list(Ee_values), Ev_values=list(Ev_values), laws=list(laws), k=k, model=model,
                    base=base, gamma=gamma, gamma_res=gamma_res, hb_Ev=hb_Ev, hb_n_modes=hb_n_modes,
                    hb_harmonics=hb_harmonics, dns_n_modes=dns_n_modes, hb_span=tuple(hb_span),
                    hb_level=tuple(refs[("derived", "hb")].level), hb_ref_span=tuple(hb_ref_span),
                    validation_params=params(hb_Ee, hb_Ev, "material"))
    ms = refs[("derived", "ms")].value[0]
    return MaterialLaw(g_ratio=g_ratio, ratios=ratios, curves=curves, rows=rows, hb=hb, hb_ref=hb_ref, ms=ms,
                       dns_rows=dns_rows, mm_rows=mm_rows, glue=G, settings=settings)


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
