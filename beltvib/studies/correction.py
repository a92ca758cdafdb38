"""The first-order correction v_1 (eqs. 66-72) as the chapter "The first-order correction" shows it.

:func:`correction_study` computes, with :mod:`beltvib.theory.correction`: the denominators of (71)-(72) against
the spectrum; the modal sums (state-space normalisation and as printed) against the direct boundary-value solve,
over the number of modes; the 3:1 internal resonance (the secular psi_3k term, its growth); the shape of v_0 + v_1
against the linear mode at one speed, for each E_v; the size of v_1 along the largest stable steady state over a
speed range; and, where :mod:`beltvib.solvers.simulate` is available, the harmonics of a direct numerical steady
state against v_0 + v_1.  It returns the tables, the glued values and the two paragraphs that depend on the DNS.
"""
from __future__ import annotations

import functools
import importlib.util
import os
from dataclasses import dataclass, field

import numpy as np

from ..io.tables import write_csv, write_rows
from ..model.modes import mode_shape, omega
from ..model.parameters import (MODELS, VISCOUS_CHOICES, BeltParameters, check_choice, check_gamma, check_mode_number,
                                check_nonnegative, reject)
from ..numerics.readout import share_verdict, verdict
from ..theory.correction import denominators, first_order_correction, h1, h2_parts, modal_weight
from ..theory.response import response
from .validation import largest_stable_state, relative_difference, shape_residual, steady_harmonic

__all__ = ["CorrectionSettings", "CorrectionStudy", "correction_study", "denominator_table"]

FMT = "%.10e"   # the float format of the chapter's tables


@dataclass(frozen=True)
class CorrectionStudy:
    """The result of :func:`correction_study`.

    ``d``: the :class:`~beltvib.theory.correction.Denominators` at gamma_shape; ``conv``: {"<part>_<norm>":
    relative difference to the direct solve per N of ``n_modes_convergence``}; ``corr[(Ev, variant)]``: the
    :class:`~beltvib.theory.correction.FirstOrderCorrection` ("fast", "forced"); ``summary``: shape_summary.csv;
    ``sweep``: correction_size.csv (columns); ``dns_rows``, ``dns_c[Ev]``: the DNS comparison and harmonics (empty
    without DNS); ``glue``, ``markdown``: the chapter's values and DNS paragraphs."""

    Ee: float
    Ev_values: list
    k: int
    gamma_shape: float
    xi: np.ndarray
    n_modes_convergence: list
    dns_modes: list
    d: object
    conv: dict
    corr: dict
    summary: list
    sweep: dict
    dns_rows: list
    dns_c: dict
    glue: dict = field(default_factory=dict)
    markdown: dict = field(default_factory=dict)


def denominator_table(study) -> str:
    """The denominators of (71)-(72) of a :class:`CorrectionStudy` as a Markdown table, the singular (3:1) and the
    excluded entries marked."""
    if not hasattr(study, "d"):
        raise ValueError(f"study = {type(study).__name__} is not allowed; allowed: a CorrectionStudy")
    d = study.d
    lines = ["| n | ωₙ | 1 − 3ωₖ/ωₙ | 1 − ωₖ/ωₙ | sₙ(ωₙ − 3ωₖ) | sₙ(ωₙ − ωₖ) | |", "|---|---|---|---|---|---|---|"]
    for i in np.argsort(d.n):
        flag = "singular (3:1)" if d.singular_h1[i] else ("excluded in (72)" if d.singular_h2[i] else "")
        lines.append(f"| {d.n[i]} | {d.omega_n[i]:.4f} | {d.printed_h1[i]:.4f} | {d.printed_h2[i]:.4f} | "
                     f"{d.corrected_h1[i]:.4f} | {d.corrected_h2[i]:.4f} | {flag} |")
    return "\n".join(lines)


def correction_verdict(rel_first: float, error_first: float, n_regular: int, n_speeds: int) -> tuple[str, str, str]:
    """The verdict on conclusion 3 (a correction at the first level of approximation, by the paper's (71)).

    Parameters
    ----------
    rel_first : float
        The first-harmonic correction v_1 over v_0 (largest over the span).
    error_first : float
        The error of that correction's modal sum against the direct solve (the resolution of ``rel_first``).
    n_regular, n_speeds : int
        Of ``n_speeds`` speeds checked, at how many no denominator of (71) vanishes.

    Returns
    -------
    (word, real, holds) : tuple of str
        ``real``: "resolved" when ``rel_first`` exceeds ``error_first`` (:func:`beltvib.numerics.readout.verdict`,
        vocabulary "resolution"); ``holds``: "holds", "holds partly" or "fails" by the share of regular speeds;
        ``word``: "reproduced", "partly" or "differs" by how many of the two hold.
    """
    rel_first, error_first = (float(check_nonnegative(n, v)) for n, v in (("rel_first", rel_first),
                                                                           ("error_first", error_first)))
    real = verdict(rel_first, 0.0, error_first, relative=False, words="resolution")
    holds = share_verdict(n_regular, n_speeds, words="premise")
    return share_verdict(int(real == "resolved") + int(holds == "holds"), 2, words="reproduction"), real, holds


@dataclass(frozen=True)
class CorrectionSettings:
    """The parameters of the chapter "The first-order correction" (its parameters cell), checked on construction
    (``ValueError`` naming the parameter, its value and the allowed range).

    Parameters
    ----------
    Ee, Ev_values : float, list of float
        The belt (one per E_v >= 0).
    e1, r1 : float or None
        Eccentricity and pulley radius (None: the paper's).
    forcing_convention, k, model, viscous, kelvin : str, int, str, str, str
        As in :class:`beltvib.BeltParameters` and :func:`beltvib.response`.
    gamma_shape : float
        The speed of the shape comparison (largest stable root), 0 <= gamma_shape < 1.
    n_modes, n_modes_convergence : int, list of int
        Modes per sign of the modal sums, and the N of the convergence study (positive integers).
    n_xi : int
        Points on the span.
    gamma_min, gamma_max, n_gamma, n_modes_sweep : float, float, int, int
        The speed sweep of the correction's size (0 <= gamma_min < gamma_max < 1) and its modes per sign.
    n_denominators : int
        Modes per sign of the denominator table.
    dns, dns_modes : bool, list of int
        Compare with the DNS steady state (:func:`beltvib.solvers.simulate.steady_state`) of these Galerkin sizes.
    """
    Ee: float = 400.0
    Ev_values: list = (25.0, 50.0)
    e1: float | None = None
    r1: float | None = None
    forcing_convention: str = "derived"
    k: int = 1
    model: str = "full"
    viscous: str = "derived"
    gamma_shape: float = 0.23
    n_modes: int = 48
    n_modes_convergence: list = (3, 6, 12, 24, 48, 96)
    n_xi: int = 201
    gamma_min: float = 0.15
    gamma_max: float = 0.30
    n_gamma: int = 31
    n_modes_sweep: int = 24
    n_denominators: int = 6
    dns: bool = True
    dns_modes: list = (16, 24)
    kelvin: str = "partial"

    def __post_init__(self):
        check_nonnegative("Ev_values", self.Ev_values)
        BeltParameters.paper(self.Ee, e1=self.e1, r1=self.r1, forcing_convention=self.forcing_convention,
                             kelvin=self.kelvin)
        check_choice("model", self.model, MODELS)
        check_choice("viscous", self.viscous, VISCOUS_CHOICES)
        check_gamma([self.gamma_shape, self.gamma_min, self.gamma_max], "gamma_shape/gamma_min/gamma_max")
        if not self.gamma_min < self.gamma_max:
            raise ValueError(f"gamma_max = {self.gamma_max!r} is not allowed; allowed: gamma_min < gamma_max < 1")
        if not isinstance(self.dns, (bool, np.bool_)):
            raise reject("dns", repr(self.dns), "True or False")
        set_ = functools.partial(object.__setattr__, self)
        set_("k", check_mode_number(self.k))
        for name in ("n_modes", "n_xi", "n_gamma", "n_modes_sweep", "n_denominators"):
            set_(name, check_mode_number(getattr(self, name), name))
        for name in ("n_modes_convergence", "dns_modes"):
            set_(name, [check_mode_number(n, name) for n in getattr(self, name)])
        set_("Ev_values", list(self.Ev_values))


def correction_study(settings: CorrectionSettings, directory=None) -> CorrectionStudy:
    """The first-order correction v_1 of the paper's Fig. 4 belt (eqs. 66-72) and its checks.

    Parameters
    ----------
    settings : CorrectionSettings
        The chapter's parameters.
    directory : path or None
        Where the CSV files are written (None: not written).

    Returns
    -------
    CorrectionStudy
    """
    if not isinstance(settings, CorrectionSettings):
        raise reject("settings", repr(type(settings).__name__), "a CorrectionSettings")
    s = settings
    Ee, Ev_values, e1, r1, forcing_convention, k = s.Ee, s.Ev_values, s.e1, s.r1, s.forcing_convention, s.k
    model, viscous, kelvin, gamma_shape, n_modes, n_xi = s.model, s.viscous, s.kelvin, s.gamma_shape, s.n_modes, s.n_xi
    n_modes_convergence, gamma_min, gamma_max, n_gamma = s.n_modes_convergence, s.gamma_min, s.gamma_max, s.n_gamma
    n_modes_sweep, n_denominators, dns, dns_modes = s.n_modes_sweep, s.n_denominators, s.dns, s.dns_modes

    def out(name):
        return None if directory is None else os.path.join(os.fspath(directory), name)

    params = {Ev: BeltParameters.paper(Ee, Ev, e1=e1, r1=r1, forcing_convention=forcing_convention, kelvin=kelvin)
              for Ev in Ev_values}
    xi = np.linspace(0.0, 1.0, n_xi)
    states = {Ev: largest_stable_state(p, gamma_shape, k=k, model=model, viscous=viscous) for Ev, p in params.items()}
    g = {}

    # the denominators of (71)-(72) against the spectrum
    d = denominators(k, gamma_shape, n_modes=n_denominators)
    order = np.argsort(d.n)
    if directory is not None:
        write_csv(out("denominators.csv"), {"n": list(d.n[order]), "omega_n": d.omega_n[order],
                                            "printed_h1": d.printed_h1[order], "printed_h2": d.printed_h2[order],
                                            "corrected_h1": d.corrected_h1[order],
                                            "corrected_h2": d.corrected_h2[order]}, float_format=FMT)
    speeds = np.linspace(0.0, 0.9, 10)
    at_speeds = [denominators(k, float(s), n_denominators) for s in speeds]
    singular_n = sorted({int(n) for ds in at_speeds for n in ds.n[ds.singular_h1]})
    g["singular_n"] = ", ".join(map(str, singular_n))
    g["n_speeds_checked"] = len(speeds)
    n_regular = sum(not np.any(ds.singular_h1) for ds in at_speeds)   # speeds where no denominator of (71) vanishes
    g["norm_factor_1"] = float(omega(1, gamma_shape) * modal_weight(1, gamma_shape))

    # modal sums against the direct solve, over N
    p0 = params[Ev_values[0]]
    direct = {"h1": h1(p0, gamma_shape, xi, k, model, viscous, method="direct")}
    direct["H_f"], direct["H_N"] = h2_parts(p0, gamma_shape, xi, k, model, viscous, method="direct")
    conv = {f"{name}_{norm}": [] for name in direct for norm in ("state-space", "printed")}
    for N in n_modes_convergence:
        for norm in ("state-space", "printed"):
            m1 = h1(p0, gamma_shape, xi, k, model, viscous, n_modes=N, normalization=norm)
            mf, mn = h2_parts(p0, gamma_shape, xi, k, model, viscous, n_modes=N, normalization=norm)
            for name, val in (("h1", m1), ("H_f", mf), ("H_N", mn)):
                conv[f"{name}_{norm}"].append(relative_difference(val, direct[name]))
    if directory is not None:
        write_csv(out("convergence.csv"), {"n_modes": n_modes_convergence, **{c: np.array(v) for c, v in conv.items()}},
                  float_format=FMT)
    i_n = n_modes_convergence.index(n_modes) if n_modes in n_modes_convergence else -1
    g["err_h1_N"] = conv["h1_state-space"][i_n]
    g["err_h2_N"] = max(conv["H_f_state-space"][i_n], conv["H_N_state-space"][i_n])
    g["err_printed_min"] = min(min(conv[f"{n}_printed"]) for n in direct)
    g["N_used"] = n_modes_convergence[i_n]

    # the 3:1 internal resonance
    corr = {}
    for Ev, p in params.items():
        a, th = states[Ev]
        for variant in ("fast", "forced"):
            corr[Ev, variant] = first_order_correction(p, gamma_shape, a, th, k, model, viscous, xi=xi,
                                                       n_modes=n_modes, third_harmonic=variant)
    rows = []
    for Ev, p in params.items():
        fo = corr[Ev, "fast"]
        proj, rate = fo.secular_projection, fo.secular_rate   # <f_1, psi_3k> and the growth rate
        tau_star = (fo.alpha / 2) / rate   # time for the secular psi_3k amplitude to reach |A_k|
        rows.append(dict(Ev=Ev, alpha=fo.alpha, proj_re=proj.real, proj_im=proj.imag, rate=rate, tau_star=tau_star,
                         periods=tau_star * fo.Omega / (2 * np.pi), mu=fo.Omega - float(omega(k, gamma_shape))))
    if directory is not None:
        write_rows(out("internal_resonance.csv"), rows, float_format=FMT)
    g["tau_star"], g["periods_star"], g["mu_shape"] = rows[0]["tau_star"], rows[0]["periods"], rows[0]["mu"]
    g["Ev0"] = Ev_values[0]

    # the shape of v_0 + v_1 against the linear mode
    summary = []
    for (Ev, variant), c in corr.items():
        if directory is not None:
            c.to_csv(out(f"shape_Ev{Ev:g}_{variant}.csv"))
    for Ev in Ev_values:
        env0 = corr[Ev, "fast"].envelope(order=0)
        for variant in ("fast", "forced"):
            c = corr[Ev, variant]
            env1 = c.envelope(order=1)
            summary.append(dict(Ev=Ev, variant=variant, alpha=c.alpha, peak_v0=float(env0.max()),
                                peak_v0_v1=float(env1.max()),
                                rel_v1_1=float(np.abs(c.v1_1).max() / np.abs(c.v0).max()),
                                rel_v1_3=float(np.abs(c.v1_3).max() / np.abs(c.v0).max()),
                                shape_change=float(np.max(np.abs(env1 / env1.max() - env0 / env0.max())))))
    if directory is not None:
        write_rows(out("shape_summary.csv"), summary, float_format=FMT)
    s0 = {(r["Ev"], r["variant"]): r for r in summary}
    g["rel11"] = s0[Ev_values[0], "fast"]["rel_v1_1"]
    g["rel13_fast"] = s0[Ev_values[0], "fast"]["rel_v1_3"]
    g["rel13_forced"] = s0[Ev_values[0], "forced"]["rel_v1_3"]
    g["shape_fast"] = s0[Ev_values[0], "fast"]["shape_change"]
    g["shape_forced"] = s0[Ev_values[0], "forced"]["shape_change"]
    g["v1_word"], g["v1_real_word"], g["v1_71_word"] = correction_verdict(g["rel11"], g["err_h1_N"], n_regular,
                                                                          len(speeds))

    # the size of the correction across the resonance
    gammas = np.linspace(gamma_min, gamma_max, n_gamma)
    g["gmin_t"], g["gmax_t"] = f"{gamma_min:g}", f"{gamma_max:g}"
    sweep = {"gamma": gammas}
    for Ev, p in params.items():
        c = response(p, gammas, k=k, model=model, viscous=viscous)
        amp = np.where(c.stable, c.amplitude, np.nan)
        r11, r13, alphas = [], [], []
        for i, s in enumerate(gammas):
            j = int(np.nanargmax(amp[i]))
            fo = first_order_correction(p, float(s), float(c.amplitude[i, j]), float(c.phase[i, j]), k, model,
                                        viscous, xi=xi[::4], n_modes=n_modes_sweep)
            r11.append(np.abs(fo.v1_1).max() / np.abs(fo.v0).max())
            r13.append(np.abs(fo.v1_3).max() / np.abs(fo.v0).max())
            alphas.append(fo.alpha)
        sweep[f"alpha_Ev{Ev:g}"] = np.array(alphas)
        sweep[f"rel_v1_1_Ev{Ev:g}"] = np.array(r11)
        sweep[f"rel_v1_3_Ev{Ev:g}"] = np.array(r13)
    if directory is not None:
        write_csv(out("correction_size.csv"), sweep, float_format=FMT)
    g["max_rel11"] = float(max(np.max(sweep[f"rel_v1_1_Ev{Ev:g}"]) for Ev in Ev_values))
    g["n_modes_sweep"] = n_modes_sweep
    i_res = int(np.argmax(sweep[f"alpha_Ev{Ev_values[0]:g}"]))
    g["rel11_at_peak"] = float(sweep[f"rel_v1_1_Ev{Ev_values[0]:g}"][i_res])
    g["gamma_at_peak"] = f"{gammas[i_res]:g}"
    g["rel11_min_gamma"] = float(sweep[f"rel_v1_1_Ev{Ev_values[0]:g}"][0])
    g["rel13_at_peak"] = float(sweep[f"rel_v1_3_Ev{Ev_values[0]:g}"][i_res])

    dns_rows, dns_c, md = [], {}, {}
    have_dns = dns and importlib.util.find_spec("beltvib.solvers.simulate") is not None
    if have_dns:
        dns_rows, dns_c = _dns(params, corr, gamma_shape, xi, k, model, viscous, dns_modes)
        if directory is not None:
            write_rows(out("dns_comparison.csv"), dns_rows, float_format=FMT)
    md["dns_text"], md["dns_reading"] = _dns_prose(dns_rows, Ev_values, dns_modes, have_dns)
    return CorrectionStudy(float(Ee), Ev_values, k, float(gamma_shape), xi, n_modes_convergence, dns_modes, d, conv,
                           corr, summary, sweep, dns_rows, dns_c, g, md)


def _dns(params, corr, gamma_shape, xi, k, model, viscous, dns_modes):
    from ..model.problem import BeltProblem
    from ..solvers.simulate import steady_state

    dns_rows, dns_c = [], {}
    for Ev, p in params.items():
        fast, forced = corr[Ev, "fast"], corr[Ev, "forced"]
        psi_k, psi_3k = mode_shape(k, gamma_shape, xi), mode_shape(3 * k, gamma_shape, xi)
        for nm in dns_modes:
            ss = steady_state(BeltProblem(p, model=model, viscous=viscous), gamma_shape, n_modes=nm)
            c1, c3 = steady_harmonic(ss, 1, xi), steady_harmonic(ss, 3, xi)
            dns_rows.append(dict(
                Ev=Ev, dns_modes=nm, converged=bool(ss.converged), stable=bool(ss.stable),
                peak_dns=float(ss.max_amplitude), peak_v0=float(fast.envelope(0).max()),
                c1_peak=float(np.abs(c1).max()), v0_peak=float(np.abs(fast.v0).max()),
                c1_phase_diff=float(np.angle(np.vdot(fast.v0, c1))),
                c1_resid_linear_mode=shape_residual(c1, psi_k), c1_resid_v0_v1=shape_residual(c1, fast.v0 + fast.v1_1),
                c3_peak=float(np.abs(c3).max()), v13_fast_peak=float(np.abs(fast.v1_3).max()),
                v13_forced_peak=float(np.abs(forced.v1_3).max()),
                c3_resid_psi3k=shape_residual(c3, psi_3k), c3_resid_fast=shape_residual(c3, fast.v1_3),
                c3_resid_forced=shape_residual(c3, forced.v1_3)))
        dns_c[Ev] = c1, c3             # the harmonics of the largest Galerkin model (dns_modes[-1])
    return dns_rows, dns_c


def _dns_prose(dns_rows, Ev_values, dns_modes, have_dns):
    if not have_dns:
        return ("The comparison with a direct numerical steady state is pending: beltvib.solvers.simulate is not "
                "available in this build (or dns = False).", " ")
    last = [r for r in dns_rows if r["dns_modes"] == dns_modes[-1] and r["Ev"] == Ev_values[0]][0]
    text = (f"At Eᵥ = {Ev_values[0]:g} ({dns_modes[-1]} Galerkin modes) the DNS first harmonic departs from the "
            f"linear mode by {last['c1_resid_linear_mode']:.4f} (shape residual) and from v₀ + v₁ by "
            f"{last['c1_resid_v0_v1']:.4f}; its peak differs from that of v₀ by "
            f"{last['c1_peak'] / last['v0_peak'] - 1:+.3f} (relative) and its phase by {last['c1_phase_diff']:+.3f} "
            f"rad. The DNS third harmonic (2|c₃| = {2 * last['c3_peak']:.3g} at its peak) has the shape residual "
            f"{last['c3_resid_psi3k']:.3f} against ψ₃ₖ alone, {last['c3_resid_fast']:.3f} against v₁,₃ 'fast' "
            f"(amplitude {2 * last['v13_fast_peak']:.3g}) and {last['c3_resid_forced']:.3f} against v₁,₃ 'forced' "
            f"(amplitude {2 * last['v13_forced_peak']:.3g}).")
    better = all(r["c1_resid_v0_v1"] < r["c1_resid_linear_mode"] for r in dns_rows)
    mostly_3k = all(r["c3_resid_psi3k"] < min(0.5, r["c3_resid_fast"]) for r in dns_rows)
    by_ev = {}
    for r in dns_rows:
        by_ev.setdefault(r["Ev"], []).append(r)
    spread = max(max(abs(a[q] / b[q] - 1) for a in rs for b in rs for q in ("c1_peak", "c3_peak"))
                 for rs in by_ev.values())
    reading = (("For every Eᵥ the first-harmonic correction moves the multiple-scales shape towards the DNS shape"
                if better else "The first-harmonic correction does not move the shape towards the DNS shape for "
                "every Eᵥ") + ". "
               + ("The DNS third harmonic is closer to ψ₃ₖ alone than to v₁,₃ 'fast': it is mostly the "
                  "internal-resonance term that (71) cannot contain. " if mostly_3k else
                  "The DNS third harmonic is not dominated by ψ₃ₖ at these parameters. ")
               + f"Between {', '.join(map(str, dns_modes))} Galerkin modes the DNS harmonic peaks change by at most "
               f"{spread:.1e} (relative).")
    return text, reading
