"""The figures of the chapters that reproduce the paper's Figs. 2-6 (sec. 4).

Each function draws from a study's result (:mod:`beltvib.studies.paper`, :mod:`beltvib.studies.damping`), saves
the PNG files into ``directory`` (:func:`beltvib.io.plotting.save_figure`: deterministic, 200 dpi, the key to the
line styles in the figure) and returns ``(images, captions)``: {glue key: PNG path} and {glue key: caption text}.
Every speed axis is the transport speed gamma over the range the paper states (0.1 to 0.4), the amplitude axis
is the modal amplitude alpha_k (eq. 38) unless ``quantity`` says otherwise.
"""
from __future__ import annotations

import os

import numpy as np

from . import check_result
from ..io.plotting import (SPEED_LABEL, STACK_COLUMNS, caption, new_figure, plain_symbols, plot_response,
                        reference_line, save_figure)
from ..studies.damping import ViscoelasticStudy
from ..studies.equations import CoefficientStudy
from ..studies.paper import Fig2Study, Fig3Study

__all__ = ["fig2", "fig2_difference", "fig3", "viscoelastic", "sensitivity", "coefficients"]


def _save(fig, directory, name):
    path = name if directory is None else os.path.join(os.fspath(directory), name)
    save_figure(fig, path)
    return path


def _speed_axis(ax, gamma):
    ax.set_xlim(float(gamma[0]), float(gamma[-1]))
    ax.set_xlabel(SPEED_LABEL)


def fig2(study, quantity="alpha", directory=None):
    """Figure 2, one PNG per forcing (``fig2<suffix>.png``): per E_e, multiple scales (line), the discretize-first
    route with first-order detuning (markers) and with exact detuning (thin line).

    Parameters
    ----------
    study : beltvib.studies.paper.Fig2Study
    quantity : {"alpha", "midspan", "peak"}
    directory : path or None
        Where the PNG files go (None: the working directory).

    Returns
    -------
    (dict, dict)
        {glue key: PNG path}, {glue key: caption}.
    """
    check_result(study, Fig2Study, "study")
    images, captions = {}, {}
    Ee_values = study.Ee_values
    for conv in study.conventions:
        x = "" if conv == "derived" else f"_{conv}"
        fig, axes = new_figure(1, len(Ee_values), figsize=(4.0 * len(Ee_values), 3.6))
        axes = np.atleast_1d(axes)
        for ax, p in zip(axes, study.params[conv]):
            plot_response(study.ms[(conv, p.Ee)], ax=ax, label="multiple scales (eq. 44, 58)", quantity=quantity,
                          color="C0")
            plot_response(study.disc[(conv, p.Ee, "expanded")], ax=ax, label="discretized, first-order detuning",
                          quantity=quantity, color="C1", marker="o", ms=3.5, mfc="none", markevery=4, lw=0.0,
                          jumps=False)
            plot_response(study.disc[(conv, p.Ee, "exact")], ax=ax, label="discretized, exact detuning",
                          quantity=quantity, color="C2", lw=1.0)
            _speed_axis(ax, study.gamma)
            ax.set_title(f"$E_e$ = {p.Ee:g}, forcing {conv}")
            ax.legend(fontsize=7)
        images[f"fig2{x}"] = _save(fig, directory, f"fig2{x}.png")
        order = "top to bottom" if len(Ee_values) >= STACK_COLUMNS else "left to right"
        captions[f"fig2_caption{x}"] = plain_symbols(caption(
            "Figure 2 reproduced: quasi-static response by multiple scales (line) and by the discretize-first route "
            f"with first-order (markers) and exact (thin line) detuning, forcing {conv}; panels from {order} "
            + ", ".join(f"E_e = {Ee:g}" for Ee in Ee_values), study.params[conv][0], study.gamma, k=study.k,
            points_discretized=study.gamma_d.size, averaging_samples=study.n_theta,
            projection_nodes=study.n_xi, quantity=quantity)).replace(f"Eₑ = {Ee_values[0]:g}, Eᵥ", "Eᵥ")
    return images, captions


def fig2_difference(study, directory=None):
    """The relative amplitude difference of the discretize-first route against multiple scales over the speed, one
    PNG per forcing (``fig2_difference<suffix>.png``); solid: exact detuning, dotted: first-order detuning,
    shaded: the resonant speeds.  Returns ({glue key: PNG path}, {glue key: caption})."""
    check_result(study, Fig2Study, "study")
    images, captions = {}, {}
    g, Ee_values = study.gamma_d, study.Ee_values
    p0 = study.params[study.conventions[0]][0]
    for conv in study.conventions:
        x = "" if conv == "derived" else f"_{conv}"
        fig, ax = new_figure()
        for j, Ee in enumerate(Ee_values):
            ax.semilogy(g, np.maximum(study.rel[(conv, Ee, "exact")], 1e-17), color=f"C{j}",
                        label=f"exact detuning, $E_e$ = {Ee:g}")
            ax.semilogy(g, np.maximum(study.rel[(conv, Ee, "expanded")], 1e-17), color=f"C{j}", ls=":",
                        label=f"first-order detuning, $E_e$ = {Ee:g}")
        if study.resonant.any():
            ax.axvspan(g[study.resonant].min(), g[study.resonant].max(), color="0.9", zorder=0,
                       label=rf"resonant: $|\mu| < {study.resonant_fraction:g}\,\omega_k$")
        ax.set_title(f"forcing {conv}")
        _speed_axis(ax, g)
        ax.set_ylabel(r"max. relative difference of $\alpha_k$")
        ax.legend(fontsize=7)
        images[f"fig2_diff{x}"] = _save(fig, directory, f"fig2_difference{x}.png")
        captions[f"fig2_diff_caption{x}"] = plain_symbols(
            "Relative difference of the steady-state amplitudes alpha_k, discretize-first route against multiple "
            "scales, at the speeds where both find the same number of states (largest over the roots); solid: exact "
            f"detuning, dotted: first-order detuning; shaded: |μ| < {study.resonant_fraction:g} omega_k. Parameters: "
            f"E_e = {', '.join(f'{Ee:g}' for Ee in Ee_values)}, E_v = 0, e_1 = {p0.e1:g}, r_1 = {p0.r1:g}, forcing "
            f"convention '{conv}', gamma in [{g[0]:g}, {g[-1]:g}] ({g.size} points), k = {study.k}, averaging "
            f"samples = {study.n_theta}, projection nodes = {study.n_xi}.")
    return images, captions


def fig3(study, quantity="alpha", directory=None):
    """Figure 3, one PNG per forcing (``fig3<suffix>.png``): per E_e the full model (eq. 35) and the quasi-static
    stretch (eq. 58).  Returns ({glue key: PNG path}, {glue key: caption})."""
    check_result(study, Fig3Study, "study")
    images, captions = {}, {}
    Ee_values = study.Ee_values
    p0 = study.params[study.conventions[0]][0]
    order = "top to bottom" if len(Ee_values) >= STACK_COLUMNS else "left to right"   # new_figure stacks a row
    for conv in study.conventions:
        x = "" if conv == "derived" else f"_{conv}"
        fig, axes = new_figure(1, len(Ee_values), figsize=(4.0 * len(Ee_values), 3.6))
        axes = np.atleast_1d(axes)
        for ax, Ee in zip(axes, Ee_values):
            plot_response(study.curves[(conv, Ee, "full")], ax=ax, label="full (eq. 35)", quantity=quantity,
                          color="C0")
            plot_response(study.curves[(conv, Ee, "quasi-static")], ax=ax, label="quasi-static (eq. 58)",
                          quantity=quantity, color="C3", lw=1.0)
            _speed_axis(ax, study.gamma)
            ax.set_title(f"$E_e$ = {Ee:g}, forcing {conv}")
        images[f"fig3{x}"] = _save(fig, directory, f"fig3{x}.png")
        captions[f"fig3_caption{x}"] = caption(
            "Figure 3 reproduced: multiple-scales response without (full, eq. 35) and with the quasi-static stretch "
            f"(eq. 58), forcing {conv}, one panel per Eₑ, " + order, None, study.gamma,
            Ee_values=", ".join(f"{Ee:g}" for Ee in Ee_values), Ev=p0.Ev, e1=p0.e1, r1=p0.r1,
            forcing_convention=conv, k=study.k, quantity={"alpha": "αₖ (eq. 38)"}.get(quantity, quantity))
    return images, captions


def viscoelastic(study, quantity="alpha", directory=None):
    """Figures 4-6 (``fig<N>.png``): the response for each E_v, one panel per forcing (the plotted forcing first).
    Where the paper states a reduction (Fig. 4), the amplitude it implies, (1 - reduction) times our undamped
    maximum, is drawn as a reference line in the damped curve's colour.  Returns ({"visco_fig": path},
    {"visco_caption": caption})."""
    check_result(study, ViscoelasticStudy, "study")
    convs = study.conventions
    fig, axes = new_figure(1, len(convs), figsize=(4.6 * len(convs), 3.6))
    axes = np.atleast_1d(axes)
    for ax, conv in zip(axes, convs):
        for j, (Ev, c) in enumerate(study.curves[conv].items()):
            plot_response(c, ax=ax, label=f"$E_v$ = {Ev:g}", quantity=quantity, color=f"C{j}")
        for j, Ev in enumerate(study.Ev_values):
            if j and float(Ev) in study.paper:
                ref = study.glue[f"refmax_{conv}"]
                reference_line(ax, ref * (1 - study.paper[float(Ev)] / 100), color=f"C{j}",
                               label=f"paper: {study.paper[float(Ev)]:g} % below the $E_v$ = {study.Ev_values[0]:g} "
                                     "maximum")
        _speed_axis(ax, study.gamma)
        ax.legend(fontsize=7, loc="upper left")   # a fixed place: "best" costs a search over every curve
        ax.set_title(f"Figure {study.figure_number}: $E_e$ = {study.Ee:g}, forcing {conv}", fontsize=9)
    path = _save(fig, directory, f"fig{study.figure_number}.png")
    extra = dict(model=study.model, viscous=study.viscous) if study.model == "quasi-static" else dict(model=study.model)
    text = caption(f"Figure {study.figure_number} reproduced: steady-state amplitude αₖ for several Eᵥ, one curve "
                   f"each (multiple scales), left the forcing {convs[0]}"
                   + "".join(f", right the forcing {conv}" for conv in convs[1:])
                   + ("; dash-dotted: the largest amplitudes the paper's stated reductions imply" if study.paper
                      else ""), None, study.gamma, Ee=study.Ee,
                   Ev_values=", ".join(f"{v:g}" for v in study.Ev_values), e1=study.e1, r1=study.r1, k=study.k,
                   **extra, **({} if study.kelvin == "partial" else {"kelvin": study.kelvin}))
    return {"visco_fig": path}, {"visco_caption": text}


def sensitivity(study, directory=None):
    """The reductions of a Fig. 4-6 study over the end of the speed range (left) and the number of grid points
    (right), both forcings; the paper's stated values as reference lines.  Returns ({"visco_sens_fig": path},
    {"visco_sens_caption": caption})."""
    check_result(study, ViscoelasticStudy, "study")
    fig, axes = new_figure(1, 2, figsize=(9.0, 3.6))
    damped = study.Ev_values[1:]
    for conv, mk in zip(("derived", "printed"), ("o", "s")):
        for j, Ev in enumerate(damped):
            for ax, col, kind in ((axes[0], 2, "gamma_max"), (axes[1], 3, "n_gamma")):
                x = [s[col] for s in study.sens if s[0] == kind and s[1] == conv]
                y = [s[4 + j] for s in study.sens if s[0] == kind and s[1] == conv]
                ax.plot(x, y, marker=mk, color=f"C{j}", label=f"$E_v$ = {Ev:g}, {conv}" if kind == "gamma_max"
                        else None)
    for j, Ev in enumerate(damped):
        if float(Ev) in study.paper:
            for a in axes:
                reference_line(a, study.paper[float(Ev)], f"the paper's {study.paper[float(Ev)]:g} %, $E_v$ = {Ev:g}",
                               color=f"C{j}")
    reference_line(axes[0], study.gamma[-1], rf"the plotted range: $\gamma \leq$ {study.gamma[-1]:g}", axis="x",
                   color="0.3", lw=0.8)
    axes[0].set_xlabel(r"end of the transport-speed range $\gamma_\mathrm{max}$")
    axes[1].set_xlabel("grid points on the range")
    axes[1].set_xscale("log")
    for a in axes:
        a.set_ylabel("maximum-amplitude reduction (%)")
    fig.legend(*axes[0].get_legend_handles_labels(), fontsize=8, loc="outside right upper")   # clear of the data
    path = _save(fig, directory, f"fig{study.figure_number}_sensitivity.png")
    g = study.gamma
    text = caption(
        f"Reductions of the maximum stable amplitude αₖ of Eᵥ = {', '.join(f'{v:g}' for v in damped)} against "
        f"Eᵥ = {study.Ev_values[0]:g}, over the end of the speed range γₘₐₓ (left, grid spacing {study.spacing:g}) and "
        f"over the number of grid points on [{g[0]:g}, {g[-1]:g}] (right); circles: forcing 'derived', squares: "
        "'printed'; vertical line: the end of the plotted range" + ("; dash-dotted: the paper's stated values"
                                                               if study.paper else ""),
        None, None, legend=False, Ee=study.Ee, e1=study.e1, r1=study.r1, k=study.k,
        **(dict(model=study.model, viscous=study.viscous) if study.model == "quasi-static"
           else dict(model=study.model)))
    return {"visco_sens_fig": path}, {"visco_sens_caption": text}


def coefficients(study, directory=None):
    """The non-linear coefficient -m_2k / k^4 of the full model (eq. 35, solid) and the quasi-static stretch
    (eq. 58, dashed), closed form (lines) and quadrature (circles), left; the ratio m_2k^v / m_2k of the
    quasi-static model, right.  Returns ({"ms_fig": path}, {"ms_fig_caption": caption})."""
    from ..theory.coefficients import coefficients as coefficients_of

    check_result(study, CoefficientStudy, "study")
    gamma = study.gamma
    fig, axes = new_figure(1, 2, figsize=(9.0, 3.6))
    for j, k in enumerate(study.k_values):
        for model, ls in (("full", "-"), ("quasi-static", "--")):
            cf = coefficients_of(k, gamma, model=model)
            qd = coefficients_of(k, gamma[::6], model=model, method="quadrature", n_quadrature=study.n_quadrature)
            axes[0].plot(gamma, -cf.m2k / k**4, color=f"C{j}", ls=ls, label=f"k = {k}, {model}")
            axes[0].plot(gamma[::6], -qd.m2k.real / k**4, color=f"C{j}", ls="none", marker="o", ms=3)
        cq = coefficients_of(k, gamma, model="quasi-static")
        axes[1].plot(gamma, cq.m2k_viscous / cq.m2k, color=f"C{j}", label=f"k = {k}")
    axes[0].plot([], [], color="0.4", ls="none", marker="o", ms=3, label="quadrature of (31)")
    axes[0].set_ylabel(r"$-m_{2k}/k^4$")
    axes[1].set_ylabel(r"$m_{2k}^{v}/m_{2k}$ (quasi-static)")
    for ax in axes:
        _speed_axis(ax, gamma)
        ax.legend(fontsize=7)
    path = _save(fig, directory, "coefficients.png")
    text = (f"Left: the non-linear coefficient −m₂ₖ/k⁴ of the full model (eq. 35, solid) and of the quasi-static "
            f"stretch (eq. 58, dashed), closed form (lines) and quadrature of (31) with (27) / (57) (circles, "
            f"{study.n_quadrature} nodes). Right: ratio of the derived viscous projection m₂ₖᵛ of the quasi-static "
            f"model to the m₂ₖ that the paper reuses. Parameters: k = {', '.join(map(str, study.k_values))}, γ in "
            f"[{gamma[0]:g}, {gamma[-1]:g}] ({gamma.size} points).")
    return {"ms_fig": path}, {"ms_fig_caption": text}
