"""The figures and files of the ``harmonic_balance`` chapter (:mod:`beltvib.studies.hb`).

:func:`save_study` writes the study's files (:func:`beltvib.figures.dns.write_files`) and its figures, one per
forcing (suffix ``_printed`` for the printed one), and returns the page's glued values with the figure captions
and the figure paths.  Each ``*_figure`` function draws one figure of an :class:`~beltvib.studies.hb.HbStudy`.
"""
from __future__ import annotations

import os

import numpy as np

from . import check_result
from ..model.parameters import check_choice
from ..studies.hb import HbStudy
from ..io.plotting import (MIDSPAN_LABEL, PEAK_LABEL, SPEED_LABEL, STACK_COLUMNS, caption, new_figure, plain_symbols,
                           plot_hb_curve, plot_response, reference_line, response_values, save_figure, stability_gid)
from .dns import write_files

__all__ = ["curves_figure", "convergence_figure", "mode2_figure", "save_study"]



def _check(study, settings, forcing):
    d = check_result(study, HbStudy, "study").data
    check_choice("forcing", forcing, tuple(settings.forcing_conventions))
    return d


def curves_figure(study, settings, forcing):
    """Multiple scales, harmonic balance and the DNS sweeps of each E_v (one panel each), one forcing."""
    d = _check(study, settings, forcing)
    EVS = d["EVS"]
    fig, axes = new_figure(1, len(EVS), figsize=(4.2 * len(EVS), 3.8))
    axes = np.atleast_1d(axes)
    for j, (ax, Ev) in enumerate(zip(axes, EVS)):
        plot_response(d["ms"][forcing, Ev], ax=ax, label="multiple scales" if j == 0 else None, quantity="midspan",
                      color="C0", lw=1.0)
        plot_hb_curve(d["hb"][forcing, Ev], ax=ax, label="harmonic balance" if j == 0 else None)
        for dr, marker in (("up", "^"), ("down", "v")):
            sw = d["dns"][forcing, Ev].get(dr)
            if sw is None:
                continue
            ok = sw.converged
            ax.plot(sw.gamma[ok], sw.midspan_amplitude[ok], marker, ls="none", ms=5, mfc="none", color="C3",
                    label=f"DNS sweep {dr}" if j == 0 else None)
        top = max(np.nanmax(response_values(d["ms"][forcing, Ev], "midspan")),
                  d["hb"][forcing, Ev].midspan_amplitude.max())
        ax.set_ylim(0, 1.08 * top)
        ax.set_ylabel(MIDSPAN_LABEL)
        ax.set_xlabel(SPEED_LABEL)
        ax.set_title(f"$E_e$ = {settings.Ee:g}, $E_v$ = {Ev:g}, forcing {forcing}")
    axes[0].legend(fontsize=7, loc="upper left")
    return fig


def convergence_figure(study, settings, forcing):
    """The tip of the resonance for each (N, H) of the convergence study, and multiple scales."""
    from ..theory.response import response

    d = _check(study, settings, forcing)
    fig, ax = new_figure(figsize=(6.4, 3.6))
    for j, (N, H) in enumerate(settings.convergence_pairs):
        for g, a, st in d["conv_curves"][forcing, N, H].segments():
            ax.plot(g, a, "-" if st else "--", color=f"C{j % 10}", lw=1.1, gid=stability_gid(bool(st)))
        ax.plot([], [], color=f"C{j % 10}", label=f"N = {N}, H = {H}")
    g_tip = np.linspace(*settings.convergence_span[forcing], 2001)
    plot_response(response(d["p_conv"][forcing], g_tip, k=1, model=settings.model), ax=ax, quantity="midspan",
                  color="0.5", lw=0.8, label="multiple scales")
    ax.set_xlim(*settings.convergence_span[forcing])
    ax.set_xlabel(SPEED_LABEL)
    ax.set_ylabel(MIDSPAN_LABEL)
    ax.set_title(f"forcing {forcing}", fontsize=9)
    ax.legend(fontsize=6, ncol=2)
    return fig, g_tip


def mode2_figure(study, settings, forcing):
    """The second-mode resonance: spatial peak amplitude, harmonic balance and multiple scales k = 2."""
    d = _check(study, settings, forcing)
    p2, c2, m2, g_m2 = d["mode2" + ("" if forcing == "derived" else f"_{forcing}")]
    fig, ax = new_figure(figsize=(6.4, 3.6))
    plot_response(m2, ax=ax, quantity="peak", color="C0", lw=1.0, label="multiple scales, k = 2")
    plot_hb_curve(c2, ax=ax, quantity="peak")
    reference_line(ax, settings.gamma_max, r"end of the paper's range, $\gamma_\mathrm{max}$", axis="x", color="0.6",
                   lw=0.8)
    reference_line(ax, d["g_res2"], r"linear resonance $\Omega = \omega_2$", axis="x", color="C1", lw=0.8)
    ax.set_ylabel(PEAK_LABEL)
    ax.set_xlabel(SPEED_LABEL)
    ax.set_title(f"forcing {forcing}", fontsize=9)
    ax.legend(fontsize=8)
    return fig


def save_study(study, settings, directory: str = "."):
    """Write the study's files and its figures into ``directory``.

    Returns
    -------
    (dict, dict)
        The page's glued values (the study's, with the captions ``hb_caption``, ``hb_conv_caption``,
        ``hb_mode2_caption`` of each forcing) and {figure glue key: path of the PNG}.
    """
    check_result(study, HbStudy, "study")
    write_files(study.files, "", directory)
    d = study.data
    glued, figures = dict(study.glue), {}
    s, EVS = settings, d["EVS"]
    for fc in s.forcing_conventions:
        x = "" if fc == "derived" else f"_{fc}"
        path = os.path.join(directory, f"hb_vs_multiple_scales{x}.png")
        figures[f"hb_fig{x}"] = save_figure(curves_figure(study, s, fc), path)
        # the panels name their Eᵥ: the first panel's value is dropped from the parameter list (its last occurrence)
        glued[f"hb_caption{x}"] = "".join(plain_symbols(caption(
            "Multiple scales (blue, eqs. 44-51) against the harmonic balance of the Galerkin model "
            f"(black, N = {s.n_modes} sine modes, H = {s.harmonics}) and DNS sweeps (red triangles), forcing {fc}, "
            f"panels from {'top to bottom' if len(EVS) >= STACK_COLUMNS else 'left to right'} "
            + ", ".join(f"E_v = {v:g}" for v in EVS) + "; open circles: folds located by the continuation. "
            "Midspan amplitude of w, the belt's displacement less the chord of the moving end",
            d["params"][fc, EVS[0]], d["gamma_ms"], model=s.model, DNS_speeds=d["gamma_dns"][fc].size)).rsplit(
            f"Eᵥ = {EVS[0]:g}, ", 1))
        fig, g_tip = convergence_figure(study, s, fc)
        figures[f"hb_conv_fig{x}"] = save_figure(fig, os.path.join(directory, f"convergence_in_N_H{x}.png"))
        glued[f"hb_conv_caption{x}"] = plain_symbols(caption(
            f"The tip of the resonance for the (N, H) of the convergence study (harmonic balance) and multiple scales "
            f"(grey), forcing {fc}", d["p_conv"][fc], g_tip, model=s.model))
        p2, _, _, g_m2 = d[f"mode2{x}"]
        figures[f"hb_mode2_fig{x}"] = save_figure(mode2_figure(study, s, fc),
                                                  os.path.join(directory, f"mode2_resonance{x}.png"))
        glued[f"hb_mode2_caption{x}"] = plain_symbols(caption(
            "Second-mode resonance: spatial peak amplitude, harmonic balance (black) and multiple scales k = 2 (blue), "
            f"forcing {fc}; grey line: the end of the paper's speed range gamma_max, orange line: the linear resonance "
            "speed of mode 2", p2, g_m2, n_modes=s.n_modes, harmonics=s.harmonics, model=s.model))
    return glued, figures
