"""The figures and files of the ``validation_dns`` chapter (:mod:`beltvib.studies.dns`).

:func:`save_study` writes one forcing's files (CSV, Markdown tables) and figures, each named with the forcing's
suffix, and returns the glued values of the page (the study's and the figures' captions, suffixed) and the
figure paths; :func:`save_viscous_ratio` and :func:`write_resonances` the forcing-free ones.  Each ``*_figure``
function draws one figure of a :class:`~beltvib.studies.dns.DnsStudy` and returns it.
"""
from __future__ import annotations

import os

import numpy as np

from . import check_result
from ..model.parameters import reject
from ..studies.dns import DnsStudy, projection_word
from ..io.plotting import (MIDSPAN_LABEL, SPEED_LABEL, caption, new_figure, plain_symbols, plot_response,
                           reference_line, save_figure)
from ..io.tables import write_csv, write_rows

__all__ = ["full_figure", "off_resonance_figure", "harmonics_figure", "second_mode_figure", "belt_figure",
           "quasi_static_figure", "viscous_ratio_figure", "write_files", "save_study", "save_viscous_ratio",
           "write_resonances", "FIGURES"]



def _dns_markers(ax, sweeps, quantity="midspan_amplitude", label="DNS sweep {d}"):
    for d, mk in (("up", "^"), ("down", "v")):
        if d in sweeps:
            res = sweeps[d]
            ok = res.converged
            ax.plot(res.gamma[ok], getattr(res, quantity)[ok], mk, ms=4, mfc="none", color="k",
                    label=label.format(d=d))


def full_figure(study, settings):
    """DNS sweeps against the multiple-scales branches of the full model, one panel per E_v."""
    d = check_result(study, DnsStudy, "study").data
    fig, axes = new_figure(1, 2, figsize=(11, 4.2))
    for ax, Ev in zip(axes, settings.Ev_values):
        plot_response(d["curves"][Ev], ax=ax, quantity="midspan", label="multiple scales", logy=True, color="C0")
        _dns_markers(ax, d["full"][Ev])
        ax.set_title(f"$E_e$ = {settings.Ee:g}, $E_v$ = {Ev:g}")
        ax.set_xlabel(SPEED_LABEL)
        ax.set_ylabel(MIDSPAN_LABEL)
        ax.legend(fontsize=8)
    return fig


def off_resonance_figure(study, settings):
    """DNS / multiple scales - 1 along the up sweeps, and the exact linear response over the single-mode one."""
    d = check_result(study, DnsStudy, "study").data
    fig, ax = new_figure(figsize=(7.5, 4.2))
    ax.plot(d["g_lin"], d["lin_ratio"] - 1, "-", color="0.4", label="linear: exact BVP / single mode")
    for Ev, mk in zip(settings.Ev_values, ("o", "s")):
        ax.plot(d["full"][Ev]["up"].gamma, d["ratios"][Ev] - 1, mk, ms=3.5, mfc="none",
                label=f"DNS / MS, $E_v$ = {Ev:g}")
    ax.plot(d["small"]["up"].gamma, d["small_ratio"] - 1, "x", ms=4, color="C3",
            label=f"DNS / MS, $E_v$ = {settings.Ev_values[0]:g}, forcing x {settings.forcing_scale:g}")
    reference_line(ax, 0.0, "no difference", color="k", lw=0.6)
    ax.set_xlabel(SPEED_LABEL)
    ax.set_ylabel("relative difference of the midspan amplitude")
    ax.set_ylim(-0.6, 0.8)
    ax.legend(fontsize=8)
    return fig


def harmonics_figure(study, settings):
    """The third harmonic of the midspan displacement along the up sweep, and the modal content at its peak."""
    d = check_result(study, DnsStudy, "study").data
    up = d["full"][settings.Ev_values[0]]["up"]
    up_ok, h3, i_pk = up.converged, d["h3"], d["i_pk"]
    fig, axes = new_figure(1, 2, figsize=(11, 4.0))
    axes[0].semilogy(up.gamma[up_ok], h3[up_ok], "o-", ms=3, color="k", label="DNS: H3 / H1 at midspan")
    labelled = set()
    for r in d["res_rows"]:
        p3 = r["p"] == 3
        label = r"$3\Omega = \omega_n$" if p3 else r"$\Omega = \omega_n$"
        reference_line(axes[0], r["speed gamma where p Omega = omega_n"], label if p3 not in labelled else "_nolegend_",
                       axis="x", color="C1" if p3 else "C0", lw=0.8 if p3 else 2.0)
        labelled.add(p3)
    axes[0].legend(fontsize=8)
    axes[0].set_xlabel(SPEED_LABEL)
    axes[0].set_ylabel(r"third / first harmonic of $w(1/2, \tau)$")
    axes[0].set_title(f"$E_v$ = {settings.Ev_values[0]:g}, up sweep", fontsize=9)
    n = settings.n_modes
    axes[1].bar(np.arange(1, n + 1), up.modal_amplitude[i_pk] / np.max(up.modal_amplitude[i_pk]), color="0.5")
    axes[1].set_yscale("log")
    axes[1].set_xlabel("sine mode j")
    axes[1].set_ylabel(r"$\max_\tau |q_j|$ / largest")
    axes[1].set_title(f"modal content at the DNS peak, $\\gamma$ = {up.gamma[i_pk]:.4f}", fontsize=9)
    return fig


def second_mode_figure(study, settings):
    """The spatial maximum of the DNS displacement against the multiple-scales peaks of modes 1 and 2."""
    d = check_result(study, DnsStudy, "study").data
    Ev0 = settings.Ev_values[0]
    fig, ax = new_figure(figsize=(7.5, 4.2))
    plot_response(d["curves"][Ev0], ax=ax, quantity="peak", label="multiple scales, mode 1", logy=True, color="C0")
    plot_response(d["curve_k2"], ax=ax, quantity="peak", label="multiple scales, mode 2", logy=True, color="C2")
    _dns_markers(ax, d["full"][Ev0], "max_amplitude", "DNS sweep {d}: spatial max")
    up = d["full"][Ev0]["up"]
    ok = up.converged
    ax.plot(up.gamma[ok], up.midspan_amplitude[ok], ".", ms=3, color="0.5", label="DNS: midspan")
    ax.set_xlabel(SPEED_LABEL)
    ax.legend(fontsize=8)
    ax.set_ylabel(r"amplitude: $\max_{\xi,\tau}|w|$ (DNS), $\sqrt{2}\,\alpha_k$ (MS)")
    return fig


def belt_figure(study, settings):
    """Left: midspan amplitudes of w and of the belt's displacement V; right: the stress from w_xi and V_xi."""
    d = check_result(study, DnsStudy, "study").data
    Ev0 = settings.Ev_values[0]
    up, total, span = d["full"][Ev0]["up"], d["total"], d["ts_span"]
    ok = up.converged
    fig, axes = new_figure(1, 2, figsize=(11, 4.0))
    axes[0].semilogy(up.gamma[ok], up.midspan_amplitude[ok], "^", ms=4, mfc="none", color="k",
                     label=r"$w(1/2)$ (modal coordinates)")
    axes[0].semilogy(up.gamma[ok], up.belt_midspan_amplitude[ok], "o", ms=3.5, mfc="none", color="C2",
                     label=r"$V(1/2) = w(1/2) + s(\tau)/2$ (the belt)")
    axes[0].set_xlabel(SPEED_LABEL)
    axes[0].set_ylabel(r"midspan amplitude, $\max_\tau$")
    axes[0].set_title(f"DNS up sweep, $E_v$ = {Ev0:g}", fontsize=9)
    axes[0].legend(fontsize=8)
    in_span = (up.gamma >= span[0]) & (up.gamma <= span[1]) & ok
    axes[1].plot(up.gamma[in_span], up.midspan_amplitude[in_span], "^", ms=4, mfc="none", color="k",
                 label=r"stress from $w_\xi$ (the paper's $N(w)$)")
    okt = total.converged
    axes[1].plot(total.gamma[okt], total.midspan_amplitude[okt], "x", ms=4, color="C3",
                 label=r"stress from $V_\xi = w_\xi + s$ ($N(V)$)")
    axes[1].set_xlabel(SPEED_LABEL)
    axes[1].set_ylabel(MIDSPAN_LABEL)
    axes[1].set_title("the tip of the resonance, up sweeps", fontsize=9)
    axes[1].legend(fontsize=8)
    return fig


def quasi_static_figure(study, settings):
    """The quasi-static DNS of both PDEs against both multiple-scales projections, one panel per E_v."""
    d = check_result(study, DnsStudy, "study").data
    qs, qs_curves = d["qs"], d["qs_curves"]
    fig, axes = new_figure(1, len(settings.quasi_static_Ev), figsize=(11, 4.2))
    axes = np.atleast_1d(axes)
    for ax, Ev in zip(axes, settings.quasi_static_Ev):
        plot_response(qs_curves[Ev, "derived"], ax=ax, quantity="midspan", label="MS, derived projection", color="C0")
        plot_response(qs_curves[Ev, "paper"], ax=ax, quantity="midspan", label="MS, paper's projection", color="C3")
        _dns_markers(ax, qs[Ev, "derived"], label="DNS averaged-stress PDE, {d}")
        res = qs[Ev, "paper"]["up"]
        ok = res.converged
        ax.plot(res.gamma[ok], res.midspan_amplitude[ok], "x", ms=3, color="C3", label="DNS paper-mimic PDE, up")
        ax.set_xlim(*d["qs_span"])
        ax.set_title(f"quasi-static, $E_v$ = {Ev:g}")
        ax.set_xlabel(SPEED_LABEL)
        ax.set_ylabel(MIDSPAN_LABEL)
        ax.legend(fontsize=7)
    return fig


def _panels_caption(text, params, gamma, first, **extra):
    """A caption whose panels name their E_v: the first panel's value dropped from the parameter list."""
    return "".join(plain_symbols(caption(text, params, gamma, **extra)).rsplit(f"Eᵥ = {first:g}, ", 1))


def _captions(study, s):
    d = study.data
    belts, Ev0 = d["belts"], s.Ev_values[0]
    up = d["full"][Ev0]["up"]
    return {
        "fig_full": _panels_caption(
            f"DNS sweeps (N = {s.n_modes} sine modes) against the multiple-scales branches, full model; left E_v = "
            f"{s.Ev_values[0]:g}, right E_v = {s.Ev_values[1]:g}. Midspan amplitude of w, the belt's displacement "
            "less the chord of the moving end (DNS: max over a period of |w(1/2, tau)|; multiple scales: sqrt(2) "
            "alpha)", belts[Ev0], d["gamma_grid"], Ev0),
        "fig_off": plain_symbols(caption(
            "Relative difference of the midspan amplitude from the single-mode prediction: exact linear response "
            "(no modes) against the single-mode linear response, and DNS against multiple scales on the matching "
            "stable branch (up sweeps); dash-dotted: no difference", belts[Ev0], d["g_lin"], n_modes=s.n_modes,
            forcing_scale=s.forcing_scale, legend=False)),
        "fig_harm": plain_symbols(caption(
            "Left: the third harmonic of the DNS midspan displacement w over the first along the up sweep; dash-dotted "
            "vertical lines: the speeds where the forcing frequency (thick) or its third multiple (thin) meets a "
            "natural frequency of the string, p Omega = omega_n. Right: the sine-mode content at the DNS peak",
            belts[Ev0], up.gamma, n_modes=s.n_modes, legend=False)),
        "fig_k2": plain_symbols(caption(
            "Spatial maximum of the DNS displacement w against the multiple-scales peaks of modes 1 and 2",
            belts[Ev0], up.gamma, n_modes=s.n_modes)),
        "fig_belt": plain_symbols(caption(
            "Left: midspan amplitudes of w (the modal coordinates) and of the belt's displacement V = w + s(tau) xi "
            "along the DNS up sweep. Right: the up sweep with the stress from the slope of w (the paper's N(w)) and "
            "from the belt's total slope (N(V)) at the tip of the resonance (markers only: DNS states)", belts[Ev0],
            up.gamma, n_modes=s.n_modes, legend=False)),
        "fig_qs": _panels_caption(
            "Quasi-static stretch model: DNS of the averaged-stress PDE (true strain rate) and of the PDE that mimics "
            "the paper's viscous term, against the two multiple-scales projections; panels from left to right "
            + ", ".join(f"E_v = {v:g}" for v in s.quasi_static_Ev), belts[s.quasi_static_Ev[0]], d["qs_grid"],
            s.quasi_static_Ev[0], n_modes=s.n_modes),
    }


#: glue key of each figure -> (file name without the forcing's suffix, drawing function)
FIGURES = {"fig_full": ("dns_vs_ms_full.png", full_figure), "fig_off": ("off_resonance.png", off_resonance_figure),
           "fig_harm": ("harmonics.png", harmonics_figure), "fig_k2": ("second_mode.png", second_mode_figure),
           "fig_belt": ("belt_displacement.png", belt_figure), "fig_qs": ("quasi_static.png", quasi_static_figure)}


def _named(name, suffix):
    root, ext = os.path.splitext(name)
    return root + suffix + ext


def write_files(files: dict, suffix: str = "", directory: str = ".") -> list:
    """Write the files of a study (:attr:`beltvib.studies.dns.DnsStudy.files`) into ``directory``, each name
    with ``suffix`` before its extension; returns the paths written."""
    if not isinstance(files, dict):
        raise reject("files", repr(type(files).__name__), "a dict {name: content}")
    paths = []
    for name, spec in files.items():
        path = os.path.join(directory, _named(name, suffix))
        if hasattr(spec, "to_csv"):
            spec.to_csv(path)
        elif spec[0] == "rows":
            write_rows(path, spec[1], float_format=spec[2])
        elif spec[0] == "columns":
            write_csv(path, spec[1], float_format=spec[2], **({"nonfinite": spec[3]} if spec[3] else {}))
        elif spec[0] == "text":
            with open(path, "w") as fh:
                fh.write(spec[1])
        else:
            raise reject(f"files[{name!r}]", repr(spec)[:60], "an object with to_csv, or a rows/columns/text spec")
        paths.append(path)
    return paths


def save_study(study, settings, directory: str = "."):
    """Write one forcing's files and figures (names with its suffix) into ``directory``.

    Returns
    -------
    (dict, dict)
        The page's glued values of this forcing (the study's and each figure's ``<key>_caption``), keys with the
        forcing's suffix, and {figure glue key with suffix: path of the PNG}.
    """
    check_result(study, DnsStudy, "study")
    x = study.suffix
    write_files(study.files, x, directory)
    glued = {k + x: v for k, v in study.glue.items()}
    figures = {}
    for key, text in _captions(study, settings).items():
        name, draw = FIGURES[key]
        fig = draw(study, settings)
        figures[key + x] = save_figure(fig, os.path.join(directory, _named(name, x)))
        glued[f"{key}_caption{x}"] = text
    return glued, figures


def viscous_ratio_figure(gamma, ratio):
    """m_2k^v(paper) / m_2k^v(derived) against the speed."""
    fig, ax = new_figure(figsize=(6.4, 3.4))
    ax.plot(gamma, ratio, "-", color="k")
    ax.set_xlabel(SPEED_LABEL)
    ax.set_ylabel(r"$m_{2k}^v$(paper) / $m_{2k}^v$(derived)")
    reference_line(ax, 1.0, "equal coefficients", color="0.6", lw=0.6)
    ax.legend(fontsize=8)
    return fig


def save_viscous_ratio(gamma, ratio, directory: str = "."):
    """Write qs_viscous_ratio.csv and .png; returns (glued values, {"fig_qs_ratio": path}).

    The glued ``qs_projection_word`` is :func:`beltvib.studies.dns.projection_word` of the ratios.
    """
    gamma, ratio = np.asarray(gamma, float), np.asarray(ratio, float)
    if gamma.shape != ratio.shape or gamma.ndim != 1 or gamma.size < 2:
        raise reject("gamma/ratio", f"shapes {gamma.shape}/{ratio.shape}", "two 1-d arrays of the same length >= 2")
    write_csv(os.path.join(directory, "qs_viscous_ratio.csv"), {"gamma": gamma, "m2kv_paper_over_derived": ratio},
              float_format="%.6e")
    fig = viscous_ratio_figure(gamma, ratio)
    path = save_figure(fig, os.path.join(directory, "qs_viscous_ratio.png"))
    glued = {"fig_qs_ratio_caption": plain_symbols(caption(
        "The quasi-static viscous coefficient: the paper's m_2k^v (its (57) with the full model's factor) over the "
        "projection of the averaged law, mode k = 1; dash-dotted: equal coefficients", None, gamma, legend=False)),
        "qs_ratio_lo": float(ratio[0] - 1), "qs_ratio_hi": float(ratio[-1] - 1),
        "qs_ratio_g_lo": float(gamma[0]), "qs_ratio_g_hi": float(gamma[-1]),
        "qs_projection_word": projection_word(ratio)}
    return glued, {"fig_qs_ratio": path}


def write_resonances(rows, directory: str = ".") -> str:
    """Write resonances.csv (:func:`beltvib.studies.dns.resonance_rows`); returns its path."""
    path = os.path.join(directory, "resonances.csv")
    write_rows(path, rows, float_format="%.6e")
    return path
