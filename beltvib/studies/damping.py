"""The maximum-amplitude reductions of Figs. 4-6 (sec. 4): how much viscous damping E_v lowers the largest
stable steady state of the multiple-scales response (44).

* :func:`reductions`: 100 (1 - max alpha(E_v) / max alpha(E_v,ref)) % for each damped E_v against a reference
  E_v (:func:`beltvib.studies.analysis.amplitude_reduction`), the belts otherwise as ``params``.
* :func:`damping_step`: how much more damping lowers a maximum, from two maxima or two reductions against one
  reference (which cancels), and its spread from the maxima's resolutions.
* :func:`viscoelastic_study`: everything one of the chapters of Figs. 4-6 shows: the curves under both forcings,
  the reductions of every model against the paper's stated ones, their sensitivity to the speed range and grid,
  the other readings of sec. 4, and the chapter's glued values and prose.

The public functions check their arguments and call :func:`beltvib.theory.response.response` (which checks the
speeds, the mode number and the model).
"""
from __future__ import annotations

import functools
import os
from dataclasses import dataclass, field, replace

import numpy as np

from .analysis import amplitude_reduction, largest_stable, resonance_speeds
from ..io.tables import write_csv
from ..model.parameters import (FORCING_CONVENTIONS, MODELS, VISCOUS_CHOICES, BeltParameters, reject, check_choice,
                                check_gamma, check_mode_number, check_nonnegative, check_params, check_positive,
                                check_real)
from ..model.printed import FIG4_REDUCTIONS_PCT
from ..theory.response import response

__all__ = ["reductions", "damping_step", "ViscoelasticSettings", "ViscoelasticStudy", "viscoelastic_study",
           "reduction_table"]


def reductions(params, Ev_values, gamma, reference_Ev=None, k: int = 1, model: str = "full",
               viscous: str = "derived") -> list:
    """[reduction of E_v (%) for E_v in Ev_values[1:]]: the maximum-amplitude reduction (sec. 4) of each damped
    belt against the reference belt E_v = ``Ev_values[0]`` (or ``reference_Ev`` if given), all of them the belt
    ``params`` with only E_v changed, on the speeds ``gamma``, mode k, ``model`` and ``viscous`` of
    :func:`beltvib.theory.response.response` (eq. 44 with (35) or (58))."""
    check_params(params)
    if isinstance(Ev_values, str) or np.ndim(Ev_values) != 1 or len(Ev_values) < 2:
        raise reject("Ev_values", repr(Ev_values), "a list of a reference E_v and at least one more E_v >= 0")
    check_nonnegative("Ev_values", Ev_values)
    ref_Ev = Ev_values[0] if reference_Ev is None else float(check_nonnegative("reference_Ev", reference_Ev))
    ms = dict(k=k, model=model, viscous=viscous)
    ref = response(replace(params, Ev=ref_Ev), gamma, **ms)
    return [amplitude_reduction(response(replace(params, Ev=Ev), gamma, **ms), ref) for Ev in Ev_values[1:]]


def damping_step(lighter, heavier, resolutions=(0.0, 0.0)) -> tuple:
    """How much more damping lowers a maximum: the step 100 (1 - heavier / lighter) %, and its spread in percentage
    points, (100 - step) (res_lighter + res_heavier), from the two maxima's relative resolutions (their last changes
    between truncation levels; inf where one was never refined).

    Two reductions r_a, r_b (%) against one reference give the step with ``lighter`` = 100 - r_a and ``heavier`` =
    100 - r_b: the reference cancels, so the step of the paper's two Fig. 4 reductions can be judged by maxima that
    converge (the damped ones) when the undamped reference does not.

    Parameters
    ----------
    lighter, heavier : float > 0
        The maxima (or 100 minus the reductions) under the lighter and the heavier damping.
    resolutions : (float, float), each >= 0 or inf

    Returns
    -------
    (float, float)
        The step (%) and its spread (points).
    """
    a, b = (check_real(name, v, "a finite number > 0") for name, v in (("lighter", lighter), ("heavier", heavier)))
    for name, v, raw in (("lighter", a, lighter), ("heavier", b, heavier)):
        if not v > 0:
            raise reject(name, repr(raw), "a finite number > 0")
    try:
        res = [float(r) for r in np.ravel(np.asarray(resolutions, dtype=object))
               if not isinstance(r, (bool, str, np.bool_))]
    except (TypeError, ValueError):
        res = []
    if np.shape(resolutions) != (2,) or len(res) != 2 or not all(r >= 0 for r in res):
        raise reject("resolutions", repr(resolutions), "two numbers >= 0 (inf: never refined)")
    step = 100.0 * (1.0 - b / a)
    return step, (100.0 - step) * (res[0] + res[1])



@dataclass(frozen=True)
class ViscoelasticStudy:
    """The result of :func:`viscoelastic_study`.

    ``curves[conv][Ev]``: the multiple-scales curves on ``gamma`` under each forcing (``conventions[0]`` is the
    plotted one); ``rows``: the table reductions.csv (one dict per forcing, model and damped E_v);
    ``sens``: the rows of sensitivity.csv (varied, convention, gamma_max, n_gamma, reduction per damped E_v);
    ``paper``: {E_v: the paper's stated reduction (%)} where it applies (else empty); ``glue``: values and
    ``markdown``: the prose of the chapter (glue key -> MyST text)."""

    figure_number: int
    Ee: float
    Ev_values: list
    conventions: list
    gamma: np.ndarray
    gamma_min: float
    spacing: float
    k: int
    model: str
    viscous: str
    kelvin: str
    e1: float
    r1: float
    curves: dict
    rows: list
    sens: list
    paper: dict
    glue: dict = field(default_factory=dict)
    markdown: dict = field(default_factory=dict)


@dataclass(frozen=True)
class ViscoelasticSettings:
    """The parameters of the chapters of Figs. 4-6 (their parameters cell), checked on construction (``ValueError``
    naming the parameter, its value and the allowed range).

    Parameters
    ----------
    Ee : float
        The belt's E_e (Fig. 4: 400, Fig. 5: 800, Fig. 6: 1000).
    Ev_values : list of float
        The reference E_v (first) and the damped ones (at least two, each >= 0).
    e1, r1 : float or None
        Eccentricity and pulley radius over the span (None: the paper's).
    gamma_min, gamma_max, n_gamma : float, float, int
        The speed grid, 0 <= gamma_min < gamma_max < 1.
    k, model, viscous : int, str, str
        Mode, model ("full" eq. 35 or "quasi-static" eq. 58) and viscous projection of the response.
    forcing_convention : str
        The forcing of the plotted curves ("derived" or "printed"); both are computed.
    figure_number : int
        The paper's figure (names the files).
    explained_on : str or None
        None: this chapter explains the choices; else the run whose page does (linked from the prose).
    Ev : float or None
        Shortcut for one damped value: ``Ev_values`` becomes [Ev_values[0], Ev] on construction.
    paper_reductions, paper_Ev_values, paper_Ee : list, list, float
        The paper's stated reductions (%), for these E_v at this E_e (compared only where both match).
    Ee_alternatives, Ev_baseline_alternative : list, float
        The E_e and reference E_v of the sentence in sec. 4.
    gamma_max_values, n_gamma_values : list
        The range ends (each above gamma_min) and grid sizes of the sensitivity study.
    kelvin : str
        Kelvin law.
    """
    Ee: float = 400.0
    Ev_values: list = (0.0, 25.0, 50.0)
    e1: float | None = None
    r1: float | None = None
    gamma_min: float = 0.1
    gamma_max: float = 0.4
    n_gamma: int = 301
    k: int = 1
    model: str = "full"
    viscous: str = "derived"
    forcing_convention: str = "derived"
    figure_number: int = 4
    explained_on: str | None = None
    Ev: float | None = None
    paper_reductions: list = FIG4_REDUCTIONS_PCT
    paper_Ev_values: list = (25.0, 50.0)
    paper_Ee: float = 400.0
    Ee_alternatives: list = (1.0,)
    Ev_baseline_alternative: float = 0.1
    gamma_max_values: list = (0.3, 0.35, 0.4, 0.45, 0.5)
    n_gamma_values: list = (31, 101, 301, 1001, 3001)
    kelvin: str = "partial"

    def __post_init__(self):
        gamma_min, gamma_max = self.gamma_min, self.gamma_max
        check_gamma([gamma_min, gamma_max] + list(self.gamma_max_values), "gamma_min/gamma_max/gamma_max_values")
        if not gamma_min < gamma_max or not all(gamma_min < g for g in self.gamma_max_values):
            raise ValueError(f"gamma_max = {gamma_max} is not allowed; allowed: gamma_min < gamma_max < 1")
        set_ = functools.partial(object.__setattr__, self)
        set_("n_gamma", check_mode_number(self.n_gamma, "n_gamma"))
        set_("n_gamma_values", [check_mode_number(n, "n_gamma_values") for n in self.n_gamma_values])
        set_("k", check_mode_number(self.k))
        set_("figure_number", check_mode_number(self.figure_number, "figure_number"))
        check_nonnegative("Ev_values", self.Ev_values)
        check_choice("forcing_convention", self.forcing_convention, FORCING_CONVENTIONS)
        check_choice("model", self.model, MODELS)
        check_choice("viscous", self.viscous, VISCOUS_CHOICES)
        if len(self.Ev_values) < 2:
            raise ValueError(f"Ev_values = {self.Ev_values!r} is not allowed; allowed: a reference and at least one "
                             "more value")
        Ev_values = list(self.Ev_values)
        if self.Ev is not None:
            Ev_values = [Ev_values[0], float(check_nonnegative("Ev", self.Ev))]
        set_("Ev_values", Ev_values)
        if len(self.paper_reductions) != len(self.paper_Ev_values):
            raise ValueError(f"paper_reductions = {self.paper_reductions!r} is not allowed; allowed: one value per "
                             "paper_Ev_values")
        check_positive("paper_Ee", self.paper_Ee)
        check_positive("Ee_alternatives", list(self.Ee_alternatives))
        check_nonnegative("Ev_baseline_alternative", self.Ev_baseline_alternative)
        if self.explained_on is not None and not isinstance(self.explained_on, str):
            raise reject("explained_on", repr(self.explained_on), "None or the name of a run")
        BeltParameters.paper(self.Ee, e1=self.e1, r1=self.r1, forcing_convention=self.forcing_convention,
                             kelvin=self.kelvin)


def viscoelastic_study(settings: ViscoelasticSettings, directory=None) -> ViscoelasticStudy:
    """One of Figs. 4-6: the response for several E_v at one E_e, and the maximum-amplitude reductions.

    Parameters
    ----------
    settings : ViscoelasticSettings
        The chapter's parameters.
    directory : path or None
        Where the CSV files are written (None: not written).

    Returns
    -------
    ViscoelasticStudy
    """
    if not isinstance(settings, ViscoelasticSettings):
        raise reject("settings", repr(type(settings).__name__), "a ViscoelasticSettings")
    s = settings
    Ee, Ev_values, e1, r1, gamma_min, gamma_max = s.Ee, s.Ev_values, s.e1, s.r1, s.gamma_min, s.gamma_max
    n_gamma, k, model, viscous, forcing_convention = s.n_gamma, s.k, s.model, s.viscous, s.forcing_convention
    figure_number, explained_on, paper_reductions = s.figure_number, s.explained_on, s.paper_reductions
    paper_Ev_values, paper_Ee, Ee_alternatives = s.paper_Ev_values, s.paper_Ee, s.Ee_alternatives
    Ev_baseline_alternative, gamma_max_values, n_gamma_values = (s.Ev_baseline_alternative, s.gamma_max_values,
                                                                 s.n_gamma_values)
    kelvin = s.kelvin
    paper = dict(zip(map(float, paper_Ev_values), map(float, paper_reductions)))
    base = BeltParameters.paper(Ee, e1=e1, r1=r1, forcing_convention=forcing_convention, kelvin=kelvin)
    e1, r1 = base.e1, base.r1
    gamma = np.linspace(gamma_min, gamma_max, n_gamma)
    compared = Ee == paper_Ee and any(float(v) in paper for v in Ev_values[1:])   # the paper states numbers here
    belt = {conv: replace(base, forcing_convention=conv) for conv in FORCING_CONVENTIONS}
    ms_options = dict(k=k, model=model, viscous=viscous)
    convs = [forcing_convention] + [c for c in FORCING_CONVENTIONS if c != forcing_convention]
    curves = {conv: {Ev_: response(replace(belt[conv], Ev=Ev_), gamma, **ms_options) for Ev_ in Ev_values}
              for conv in convs}
    N = figure_number
    if directory is not None:
        for conv in convs:
            for Ev_, c in curves[conv].items():
                c.to_csv(_path(directory, f"fig{N}_Ev{Ev_:g}{'' if conv == forcing_convention else '_' + conv}.csv"))

    rows = _reduction_rows(belt, Ev_values, gamma, k, model, viscous, paper if Ee == paper_Ee else {})
    spacing = (gamma_max - gamma_min) / (n_gamma - 1)
    sens = []
    for conv in FORCING_CONVENTIONS:
        for gm in gamma_max_values:
            g = np.linspace(gamma_min, gm, int(round((gm - gamma_min) / spacing)) + 1)
            sens.append(("gamma_max", conv, gm, g.size, *reductions(belt[conv], Ev_values, g, **ms_options)))
        for n in n_gamma_values:
            g = np.linspace(gamma_min, gamma_max, n)
            sens.append(("n_gamma", conv, gamma_max, n, *reductions(belt[conv], Ev_values, g, **ms_options)))
        for Ee_alt in Ee_alternatives:
            sens.append((f"Ee={Ee_alt:g}", conv, gamma_max, n_gamma,
                         *reductions(replace(belt[conv], Ee=Ee_alt), Ev_values, gamma, **ms_options)))
        sens.append((f"Ev_ref={Ev_baseline_alternative:g}", conv, gamma_max, n_gamma,
                     *reductions(belt[conv], Ev_values, gamma, reference_Ev=Ev_baseline_alternative, **ms_options)))
    if directory is not None:
        write_csv(_path(directory, "reductions.csv"), {c: [r[c] for r in rows] for c in rows[0]},
                  float_format="%.6e")
        cols = ["varied", "convention", "gamma_max", "n_gamma"] + [f"reduction_Ev{v:g}_pct" for v in Ev_values[1:]]
        write_csv(_path(directory, "sensitivity.csv"), {c: [s[j] for s in sens] for j, c in enumerate(cols)},
                  float_format="%.6e")

    study = ViscoelasticStudy(N, float(Ee), Ev_values, convs, gamma, float(gamma_min), spacing, k, model, viscous,
                              kelvin, e1, r1, curves, rows, sens, paper if compared else {})
    _glue(study, base, paper, gamma_max, gamma_max_values, Ev_baseline_alternative, ms_options)
    _prose(study, explained_on, paper, paper_Ee, Ee_alternatives, Ev_baseline_alternative, gamma_max_values, n_gamma)
    return study


def _path(directory, name):
    return os.path.join(os.fspath(directory), name)


def _reduction_rows(belt, Ev_values, gamma, k, model, viscous, paper):
    """The rows of reductions.csv: each forcing, the chosen model first, then the others for reference."""
    rows = []
    variants = [(model, viscous)] + [v for v in (("full", "derived"), ("quasi-static", "derived"),
                                                 ("quasi-static", "paper"))
                                     if v != (model, viscous) and not (model == "full" and v == ("full", viscous))]
    for conv in FORCING_CONVENTIONS:
        for mdl, visc in variants:
            ref, g_ref = largest_stable(response(replace(belt[conv], Ev=Ev_values[0]), gamma, k=k, model=mdl,
                                                 viscous=visc))
            for Ev in Ev_values[1:]:
                m, g_m = largest_stable(response(replace(belt[conv], Ev=Ev), gamma, k=k, model=mdl, viscous=visc))
                red = 100.0 * (1.0 - m / ref)
                stated = paper.get(float(Ev), float("nan"))
                rows.append(dict(convention=conv, model=mdl, viscous=visc if mdl == "quasi-static" else "-", Ev=Ev,
                                 max_alpha=m, gamma_at_max=g_m, ref_max_alpha=ref, ref_gamma_at_max=g_ref,
                                 reduction_pct=red, paper_pct=stated, difference_pp=red - stated))
    return rows


def reduction_table(study) -> str:
    """The reductions of a :class:`ViscoelasticStudy` as a Markdown table (the paper's value and our difference in
    percentage points where the paper states one)."""
    if not hasattr(study, "rows") or not hasattr(study, "paper"):
        raise ValueError(f"study = {type(study).__name__} is not allowed; allowed: a ViscoelasticStudy")
    stated = any(np.isfinite(r["paper_pct"]) for r in study.rows)
    head = ["forcing", "model", "viscous", "Eᵥ", "max α₁", "at γ", "reduction (%)"] + (
        ["paper (%)", "difference (pp)"] if stated else [])
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in study.rows:
        cells = [r["convention"], r["model"], r["viscous"], f"{r['Ev']:g}", f"{r['max_alpha']:.5f}",
                 f"{r['gamma_at_max']:.4f}", f"{r['reduction_pct']:.2f}"]
        if stated:
            fin = np.isfinite(r["paper_pct"])
            cells += [f"{r['paper_pct']:.1f}" if fin else "-", f"{r['difference_pp']:.2f}" if fin else "-"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _glue(study, base, paper, gamma_max, gamma_max_values, Ev_baseline_alternative, ms_options):
    g, gamma, Ev_values = study.glue, study.gamma, study.Ev_values
    model, viscous = study.model, study.viscous
    main = {(r["convention"], r["Ev"]): r for r in study.rows
            if (r["model"], r["viscous"]) == (model, viscous if model == "quasi-static" else "-")}
    for (conv, Ev), r in main.items():
        g[f"red_{conv}_{Ev:g}"] = float(r["reduction_pct"])
        g[f"diff_{conv}_{Ev:g}"] = float(r["difference_pp"])
        g[f"absdiff_{conv}_{Ev:g}"] = float(abs(r["difference_pp"]))
        g[f"max_{conv}_{Ev:g}"] = float(r["max_alpha"])
        g[f"gmax_{conv}_{Ev:g}"] = float(r["gamma_at_max"])
    for conv in FORCING_CONVENTIONS:
        r = main[(conv, Ev_values[1])]
        g[f"refmax_{conv}"] = float(r["ref_max_alpha"])
        g[f"refgamma_{conv}"] = float(r["ref_gamma_at_max"])
    g["visco_Ee"] = float(study.Ee)
    g["visco_Ev1"] = float(Ev_values[1])
    g["visco_Ev2"] = float(Ev_values[-1])
    g["visco_gamma_min"] = float(study.gamma_min)
    g["visco_gamma_max"] = float(gamma_max)
    g["visco_n_gamma"] = int(gamma.size)
    ref_curve = study.curves[study.conventions[0]][Ev_values[0]]
    g["visco_ref_at_end"] = "at the end of the range" if largest_stable(ref_curve)[1] == gamma[-1] else \
        "inside the range"
    at_end = [1 for (conv, Ev), r in main.items()
              if Ev != Ev_values[0] and abs(r["gamma_at_max"] - gamma[-1]) <= 1e-12]
    g["visco_n_damped_at_end"] = len(at_end)
    sens = study.sens
    for conv in FORCING_CONVENTIONS:
        for j, Ev in enumerate(Ev_values[1:]):
            vals = [s[4 + j] for s in sens if s[0] == "gamma_max" and s[1] == conv]
            g[f"range_lo_{conv}_{Ev:g}"] = float(min(vals))
            g[f"range_hi_{conv}_{Ev:g}"] = float(max(vals))
            fine = [s[4 + j] for s in sens if s[0] == "n_gamma" and s[1] == conv and s[3] >= gamma.size]
            g[f"grid_spread_{conv}_{Ev:g}"] = float(max(fine) - min(fine)) if fine else float("nan")
            for s in sens:
                if s[0].startswith("Ee=") and s[1] == conv:
                    g[f"alt_Ee_{conv}_{Ev:g}"] = float(s[4 + j])
                if s[0].startswith("Ev_ref=") and s[1] == conv:
                    g[f"alt_Evref_{conv}_{Ev:g}"] = float(s[4 + j])
            pts = sorted((s[2], s[4 + j]) for s in sens if s[0] == "gamma_max" and s[1] == conv)
            xs, ys = np.array([q[0] for q in pts]), np.array([q[1] for q in pts])
            g[f"slope_{conv}_{Ev:g}"] = (float(0.01 * np.interp(gamma_max, xs[1:-1], np.gradient(ys, xs)[1:-1]))
                                         if xs.size >= 3 else float("nan"))
    g["gm_lo"] = float(min(gamma_max_values))
    g["gm_hi"] = float(max(gamma_max_values))
    g["visco_gamma_r"] = float(resonance_speeds(study.r1, 1, study.k))
    m01, g01 = largest_stable(response(replace(base, Ev=Ev_baseline_alternative), gamma, **ms_options))
    g["visco_Evalt"] = float(Ev_baseline_alternative)
    g["visco_Evalt_where"] = ("at the end of the range, like the undamped one" if g01 == gamma[-1]
                              else f"inside the range (γ = {g01:.3f})")
    same = all(abs(a - b) < 0.05 for a, b in zip(
        reductions(base, Ev_values, gamma, reference_Ev=Ev_baseline_alternative, **ms_options),
        reductions(base, Ev_values, gamma, **ms_options)))
    g["visco_Evalt_same"] = "equal to" if same else "different from"
    for pe, pr in paper.items():
        g[f"paper_{pe:g}"] = pr
    g["visco_swapped_gamma_r"] = float(resonance_speeds(study.e1, 1, study.k))   # Omega = omega_k, r1 and e1 swapped


def _prose(study, explained_on, paper, paper_Ee, Ee_alternatives, Ev_baseline_alternative, gamma_max_values,
           n_gamma):
    """The chapter's text from its numbers (study.markdown): the lead, the intro (the choices, on the page that
    explains them; a link on the others), the reading of the reductions, of the sensitivity and of sec. 4."""
    g, md = study.glue, study.markdown
    N, Ee, CONVS = study.figure_number, study.Ee, list(FORCING_CONVENTIONS)
    damped = [float(v) for v in study.Ev_values[1:]]
    compared = bool(study.paper)
    EXPLAINS = explained_on is None
    and_ = " and ".join
    red = {(conv, Ev): g[f"red_{conv}_{Ev:g}"] for conv in CONVS for Ev in damped}
    gmax = {(conv, Ev): g[f"gmax_{conv}_{Ev:g}"] for conv in CONVS for Ev in damped}
    link = f"{{doc}}`Fig. 4 <{explained_on}>`" if not EXPLAINS else ""
    lead = (f"**Figure {N}, $E_e$ = {Ee:g}: damping of $E_v$ = {and_(f'{Ev:g}' for Ev in damped)} lowers the "
            f"largest stable amplitude $\\alpha_1$ by {and_(f'{red[CONVS[0], Ev]:.1f} %' for Ev in damped)} with the "
            f"forcing derived from the end motion, by {and_(f'{red[CONVS[1], Ev]:.1f} %' for Ev in damped)} with "
            "eq. (5) as printed**")
    if compared:
        lead += f"; the paper states {and_(f'{paper[Ev]:.1f} %' for Ev in damped if Ev in paper)}"
    gap = {Ev: red[CONVS[0], Ev] - red[CONVS[1], Ev] for Ev in damped}
    larger = (CONVS[0] if all(v > 0 for v in gap.values()) else CONVS[1] if all(v < 0 for v in gap.values())
              else None)
    lead += (f". The {larger} forcing gives the larger reduction at every $E_v$, by "
             f"{and_(f'{abs(v):.1f}' for v in gap.values())} percentage points." if larger else
             ". Neither forcing gives the larger reduction at every $E_v$.")
    at_end = [(conv, Ev) for conv in CONVS for Ev in damped if abs(gmax[conv, Ev] - study.gamma[-1]) <= 1e-12]
    lead += (f" The damped maxima of Fig. {N} sit at $\\gamma$ = " + "; ".join(
        and_(f"{gmax[conv, Ev]:.3f}" for Ev in damped) + f" ({conv})" for conv in CONVS))
    lead += (f": {', '.join(f'{conv}, $E_v$ = {Ev:g}' for conv, Ev in at_end)} at the end of the range, where the "
             "reduction measures the range, not the damping." if at_end else ", at their upper folds.")
    md["visco_lead"] = lead
    if EXPLAINS:
        st = ", ".join(f"{paper[Ev]:.1f} % for $E_v$ = {Ev:g}" for Ev in damped if Ev in paper)
        md["visco_intro"] = (
            f"The response is the multiple-scales steady state of the first mode, eqs. (44)-(51), under both "
            f"forcings{f'; the paper states reductions for this figure ({st})' if compared else ''}. The "
            f"\"maximum amplitude\" is the largest *stable* $\\alpha_1$, located between the grid speeds. "
            "Figs. 5 and 6 run the same template. The paper is vague at four points; each choice is a parameter:\n\n"
            f"* section 4 says $E_e$ = {Ee_alternatives[0]:g} for Fig. 4, its caption {paper_Ee:g}: we follow the "
            "caption;\n"
            f"* section 4 gives the undamped curve $E_v$ = {Ev_baseline_alternative:g}, the captions "
            f"{study.Ev_values[0]:g}: we follow the captions;\n"
            f"* section 4 swaps $r_1$ and $e_1$: we keep $e_1$ = {study.e1:g}, $r_1$ = {study.r1:g};\n"
            "* the forcing amplitude: both are computed.")
    else:
        md["visco_intro"] = (f"Fig. {N} is the belt of {link} at $E_e$ = {Ee:g}; the choices the paper leaves open "
                             "are explained there." + ("" if compared else f" The paper states no numbers for "
                                                        f"Fig. {N}."))
    md["visco_table_note"] = (
        "(the columns *paper* and *difference* give the paper's stated reduction and ours minus it)" if compared
        else f"(the paper states no reductions for Figure {N})")
    ref_end = g["visco_ref_at_end"]
    text = (f"The undamped maximum of Fig. {N}, {g['refmax_' + CONVS[0]]:.5f} ({CONVS[0]}) and "
            f"{g['refmax_' + CONVS[1]]:.5f} ({CONVS[1]}), lies {ref_end} ($\\gamma$ = "
            f"{g['refgamma_' + CONVS[0]]:.3f}) on the backbone.")
    if EXPLAINS:
        text += (" There the amplitude is set by the non-linearity, not by the force; at an upper fold it grows with "
                 "the force (roughly as its cube root), so the doubled force of eq. (5) raises the damped maxima and "
                 "lowers the reductions.")
    else:
        text += f" Why the forcing moves the reductions: {link}."
    md["visco_damped_text"] = text
    sens = study.sens

    def span(conv, Ev):
        return f"{g[f'range_lo_{conv}_{Ev:g}']:.1f} % to {g[f'range_hi_{conv}_{Ev:g}']:.1f} %"

    def grid(conv):
        return and_(f"{g[f'grid_spread_{conv}_{Ev:g}']:.2f}" for Ev in damped)

    md["visco_sens_text"] = (
        f"With $\\gamma_\\mathrm{{max}}$ from {min(gamma_max_values):g} to {max(gamma_max_values):g} the reductions "
        f"at $E_e$ = {Ee:g} run over " + "; ".join(
            f"{span(CONVS[0], Ev)} ({CONVS[0]}) and {span(CONVS[1], Ev)} ({CONVS[1]}) for $E_v$ = {Ev:g}"
            for Ev in damped)
        + f"; beyond {n_gamma} grid points they move by at most {grid(CONVS[0])} ({CONVS[0]}), {grid(CONVS[1])} "
        f"({CONVS[1]}) percentage points" + (": the undamped maximum sits at the end of the range, so the reductions "
                                             "follow the range." if EXPLAINS else "."))
    alt = {conv: [g[f"alt_Evref_{conv}_{Ev:g}"] for Ev in damped] for conv in CONVS}
    bullets = []
    if EXPLAINS:
        bullets.append(f"With $r_1$ and $e_1$ swapped, the resonance $\\Omega = \\omega_1$ would move from $\\gamma$ = "
                       f"{g['visco_gamma_r']:.4f} to {g['visco_swapped_gamma_r']:.5f}, far outside the plotted range: "
                       "a typo.")
        for Ee_alt in Ee_alternatives:
            by_conv = {conv: [s[4 + j] for s in sens if s[0] == f"Ee={Ee_alt:g}" and s[1] == conv
                              for j in range(len(damped))] for conv in CONVS}
            b = (f"With $E_e$ = {Ee_alt:g} the reductions would be {and_(f'{v:.1f} %' for v in by_conv[CONVS[0]])} "
                 f"({CONVS[0]}; {and_(f'{v:.1f} %' for v in by_conv[CONVS[1]])} {CONVS[1]})")
            bullets.append(b + (f": the caption's {Ee:g} is the value behind the stated numbers." if compared
                                else "."))
    bullets.append(f"With $E_v$ = {Ev_baseline_alternative:g} for the reference curve the reductions are "
                   f"{and_(f'{v:.2f} %' for v in alt[CONVS[0]])} ({CONVS[0]}; "
                   f"{and_(f'{v:.2f} %' for v in alt[CONVS[1]])} {CONVS[1]}), {g['visco_Evalt_same']} those with "
                   f"$E_v$ = {study.Ev_values[0]:g}" + (f": its maximum lies {g['visco_Evalt_where']}." if EXPLAINS
                                                        else "."))
    md["visco_readings"] = "\n".join(f"* {b}" for b in bullets)
