"""The figure and the data files of the chapter "The paper judged by the PDE"
(:func:`beltvib.studies.pde_claims.paper_by_the_pde`).

* :func:`figs4to6`: Figs. 4-6 by the PDE and by multiple scales, both forcings, and its caption.
* :func:`fig3`: Fig. 3 by the PDE: the full and the quasi-static model, undamped, both forcings, and its caption.
* :func:`content_figure`: the content of the finest undamped and damped states per harmonic and per mode (log axes).
* :func:`write_tables`: every curve and table of the study as the chapter's CSV files.
"""
from __future__ import annotations


import numpy as np

from . import check_directory, check_result
from ..io.plotting import SPEED_LABEL, caption, new_figure, reference_line, save_figure, stability_gid
from ..io.tables import write_csv
from ..model.parameters import BeltParameters
from ..numerics.readout import peak
from ..studies.pde_claims import CONV, PaperByThePDE
from ..studies.projection import modal_branches

__all__ = ["figs4to6", "fig3", "content_figure", "write_tables"]


def _stability_lines(ax, branches, color, lw_unstable):
    """The branches of ``branches`` (:func:`modal_branches`) on ``ax``: stable states solid, unstable dashed."""
    for br in range(branches.n_branches):
        idx = branches.indices(br)
        g, a, s = branches.gamma[idx], branches.amplitude[idx], branches.stable[idx]
        ax.plot(g, np.where(s, a, np.nan), "-", color=color, lw=1.3, gid=stability_gid(True))
        ax.plot(g, np.where(~s, a, np.nan), "--", color=color, lw=lw_unstable, gid=stability_gid(False))


def figs4to6(result: PaperByThePDE, path="figs4to6_pde.png"):
    """Figs. 4-6 by the PDE (alpha_1 of the harmonic-balance orbit, thick) and by multiple scales (thin, stable
    states), one column per E_e, one row per forcing, saved to ``path``.

    Parameters
    ----------
    result : PaperByThePDE
    path : str or Path

    Returns
    -------
    str
        The caption.
    """
    check_result(result, PaperByThePDE, "result")
    from matplotlib.lines import Line2D

    st = result.settings
    Ee_values, Ev_all, paper_Ee = st["Ee_values"], st["Ev_all"], st["paper_Ee"]
    paper = {float(r["Ev"]): float(r["paper_pct"]) for r in result.rows}   # the reductions the paper states
    ms, hb = result.ms, result.hb
    fig, axes = new_figure(len(CONV), len(Ee_values), figsize=(3.3 * len(Ee_values), 2.9 * len(CONV) + 0.9))
    axes = np.atleast_2d(axes).reshape(len(CONV), len(Ee_values))
    for i, conv in enumerate(CONV):
        for j, Ee in enumerate(Ee_values):
            ax = axes[i, j]
            for m, Ev in enumerate(Ev_all):
                c = ms[Ee, conv, Ev]
                for r in range(c.amplitude.shape[1]):
                    ax.plot(c.gamma, np.where(c.stable[:, r], c.amplitude[:, r], np.nan), color=f"C{m}", lw=0.7,
                            alpha=0.5, gid=stability_gid(True))
                b = modal_branches(hb[Ee, conv, Ev], stable=None if Ee == paper_Ee else "infer")
                _stability_lines(ax, b, f"C{m}", lw_unstable=0.9)
                tip = result.tip_reads.get((Ee, conv, Ev))
                if tip:                                   # the damped maximum converged by the package's rule
                    ax.plot(tip["alpha"].gamma, tip["alpha"].value, "x", color=f"C{m}", ms=5, mew=1.2)
            if Ee == paper_Ee and paper:
                # the paper's stated reductions (Fig. 4) below the undamped maximum of its own theory
                top = float(np.nanmax(ms[Ee, conv, 0.0].amplitude))
                for m, Ev in enumerate(Ev_all):
                    if float(Ev) in paper:
                        reference_line(ax, top * (1 - paper[float(Ev)] / 100), f"paper: {paper[float(Ev)]:g} % below "
                                       "MS at $E_v$ = 0", color=f"C{m}")
            ax.set_xlim(st["gamma_min"], st["gamma_max"])
            ax.set_ylim(0, 1.05 * max(peak(modal_branches(hb[Ee, conv, 0.0], stable="infer")).value,
                                      float(np.nanmax(ms[Ee, conv, 0.0].amplitude))))
            ax.set_title(f"$E_e$ = {Ee:g}, {conv}", fontsize=9)
            ax.set_xlabel(SPEED_LABEL)
            ax.set_ylabel(r"modal amplitude $\alpha_1$")
    handles = [Line2D([], [], color=f"C{m}", lw=1.3, label=f"$E_v$ = {Ev:g}") for m, Ev in enumerate(Ev_all)]
    handles += [Line2D([], [], color="0.3", lw=1.3, label="PDE (harmonic balance): thick"),
                Line2D([], [], color="0.3", lw=0.7, alpha=0.5, label="multiple scales (MS): thin, stable")]
    ax_ref = axes[0, list(Ee_values).index(paper_Ee)] if paper_Ee in Ee_values else axes[0, 0]
    handles += [h for h in ax_ref.get_legend_handles_labels()[0] if h.get_gid() == "beltvib:reference"]
    fig.legend(handles=handles, fontsize=7, loc="outside upper center", ncols=3)   # clear of the data
    save_figure(fig, path)
    N, H = st["level"]
    return caption(
        "Figures 4-6 by the PDE: the amplitude α₁ of the mode ψ₁ in the harmonic-balance orbit of the Galerkin "
        f"model (thick; N = {N}, H = {H}) and the single-mode multiple-scales α₁ (thin, stable states only), "
        "columns Eₑ = " + ", ".join(f"{v:g}" for v in Ee_values) + ", rows the derived and the printed forcing; "
        "Eᵥ = " + ", ".join(f"{v:g}" for v in Ev_all) + " in blue, orange, green"
        + (f"; dash-dotted (Eₑ = {paper_Ee:g}): the amplitudes the paper's stated reductions of Fig. 4 imply below "
           "the multiple-scales undamped maximum" if paper and paper_Ee in Ee_values else "")
        + ("; crosses: the damped maxima converged in (N, H) by the package's rule, on which the verdicts rest"
           if result.tip_reads else "")
        + f"; stability: Floquet multipliers for Eₑ = {paper_Ee:g}, inferred from the folds (saddle-node rule) for "
        "the other Eₑ, which for the undamped super-harmonic branches is only a guess", None, st["gamma_ms"],
        e1=BeltParameters.E1_PAPER, r1=BeltParameters.R1_PAPER)


def fig3(result: PaperByThePDE, path="fig3_pde.png"):
    """Fig. 3 by the PDE: alpha_1 of the harmonic-balance orbits of the full model (the study's undamped curve of
    Fig. 4, Floquet stability) and of the quasi-static stretch (its stability not computed: dotted), one panel per
    forcing, saved to ``path``; the curves the study already has, nothing recomputed.

    Parameters
    ----------
    result : PaperByThePDE
    path : str or Path

    Returns
    -------
    str
        The caption.
    """
    check_result(result, PaperByThePDE, "result")
    from matplotlib.lines import Line2D

    st = result.settings
    paper_Ee = st["paper_Ee"]
    fig, axes = new_figure(1, len(CONV), figsize=(3.6 * len(CONV), 3.6))
    axes = np.atleast_1d(axes)
    for ax, conv in zip(axes, CONV):
        full, qs = modal_branches(result.hb[paper_Ee, conv, 0.0]), modal_branches(result.qs[conv])
        _stability_lines(ax, full, "C0", lw_unstable=1.0)
        for br in range(qs.n_branches):                          # no stability computed: one style
            idx = qs.indices(br)
            ax.plot(qs.gamma[idx], qs.amplitude[idx], ":", color="C1", lw=1.3)
        ax.set_xlim(st["gamma_min"], st["gamma_max"])
        ax.set_ylim(0, 1.05 * max(peak(full).value, peak(qs).value))
        ax.set_title(f"$E_e$ = {paper_Ee:g}, $E_v$ = 0, {conv}", fontsize=9)
        ax.set_xlabel(SPEED_LABEL)
        ax.set_ylabel(r"modal amplitude $\alpha_1$")
    handles = [Line2D([], [], color="C0", lw=1.3, label="full model (PDE, Floquet)"),
               Line2D([], [], color="C1", lw=1.3, ls=":", label="quasi-static stretch (PDE, stability not computed)")]
    fig.legend(handles=handles, fontsize=7, loc="outside upper center", ncols=2)
    save_figure(fig, path)
    N, H = st["level"]
    return caption(
        "Fig. 3 by the PDE: the amplitude α₁ of the mode ψ₁ in the harmonic-balance orbits of the Galerkin model "
        f"(N = {N}, H = {H}), undamped, Eₑ = {paper_Ee:g}, with the full stretch (blue, its Floquet "
        "stability by line style) and the quasi-static stretch (orange, dotted: its stability not computed), the "
        "derived (left) and the printed forcing (right), γ from "
        f"{st['gamma_min']:g} to {st['gamma_max']:g}", None, None,
        e1=BeltParameters.E1_PAPER, r1=BeltParameters.R1_PAPER)


_CONTENT = (("u_end", "undamped, γ = {g_end:g}", "C0", "o", "-"), ("u_lo", "undamped, γ = {g_lo:g}", "C2", "s", "-"),
            ("d", "damped tip, Eᵥ = {Ev:g}, γ = {g_d:.4f}", "C1", "^", "--"))


def content_figure(result: PaperByThePDE, path="fig4_content_decay.png"):
    """The content of the finest harmonic-balance states of Fig. 4
    (:func:`beltvib.studies.pde_verdicts.content_decay`): the largest amplitude per odd harmonic h (left) and per
    sine mode n (right), relative to the fundamental of mode 1, on log axes: the undamped states at the end of the
    range and of the shortest range, and the damped tip at the same level, saved to ``path``.

    Parameters
    ----------
    result : PaperByThePDE
    path : str or Path

    Returns
    -------
    str
        The caption.
    """
    check_result(result, PaperByThePDE, "result")
    cd = result.convergence
    if "d" not in cd:
        raise ValueError("result = a study without the finest states is not allowed; allowed: a PaperByThePDE whose "
                         "refined backbone reached its finest level")
    fmt = dict(g_end=cd["gamma_max"], g_lo=cd["gamma_lo"], Ev=result.settings["Ev_all"][1], g_d=cd["gamma_d"])
    fig, axes = new_figure(1, 2, figsize=(7.2, 3.4))
    for key, label, color, marker, ls in _CONTENT:
        h = np.arange(1, cd[key].size + 1)
        odd = h % 2 == 1
        axes[0].loglog(h[odd], cd[key][odd], ls, marker=marker, ms=3.5, color=color, lw=1.0,
                       label=label.format(**fmt))
        n = np.arange(1, cd[key + "_mode"].size + 1)
        axes[1].loglog(n, cd[key + "_mode"], ls, marker=marker, ms=3.0, color=color, lw=1.0)
    axes[0].set_xlabel("harmonic $h$ (odd)")
    axes[0].set_ylabel(r"$\max_n |X_{h,n}| \,/\, |X_{1,1}|$")
    axes[1].set_xlabel("sine mode $n$")
    axes[1].set_ylabel(r"$\max_h |X_{h,n}| \,/\, |X_{1,1}|$")
    fig.legend(fontsize=7, loc="outside upper center", ncols=3)
    save_figure(fig, path)
    N, H = cd["level"]
    return caption(
        f"The content of the finest harmonic-balance states of Fig. 4 (N = {N}, H = {H}, {cd['forcing']} forcing, "
        f"Eₑ = {result.settings['paper_Ee']:g}): the largest amplitude of a sine mode in each odd harmonic (left) "
        "and of each mode over the harmonics (right), relative to mode 1 in the fundamental, log axes; the undamped "
        "backbone at the end of the range and of the shortest range (solid), the damped tip at its maximum (dashed)",
        None, None, e1=BeltParameters.E1_PAPER, r1=BeltParameters.R1_PAPER)


def write_tables(result: PaperByThePDE, directory=".") -> list:
    """Write the study's curves (hb_*.csv, hb_qs_*.csv) and tables (fig4_reductions.csv, fig4_undamped_levels.csv,
    fig4_reductions_range.csv, jump_speeds.csv, fig4_damping_step.csv) into ``directory``.

    Parameters
    ----------
    result : PaperByThePDE
    directory : str or Path, an existing folder

    Returns
    -------
    list of str
        The names of the files written.
    """
    check_result(result, PaperByThePDE, "result")
    d = check_directory(directory)
    names = []
    for (Ee, conv, Ev), c in result.hb.items():
        names.append(f"hb_Ee{Ee:g}_Ev{Ev:g}_{conv}.csv")
        c.to_csv(str(d / names[-1]))
    for conv, c in result.qs.items():
        names.append(f"hb_qs_Ee{result.settings['paper_Ee']:g}_Ev0_{conv}.csv")
        c.to_csv(str(d / names[-1]))
    rows = result.rows
    cols = [k for k in rows[0] if not isinstance(rows[0][k], str) or k == "convention"]
    write_csv(d / "fig4_reductions.csv", {k: [r[k] for r in rows] for k in cols}, float_format="%.6e")
    write_csv(d / "fig4_undamped_levels.csv", result.levels, float_format="%.6e")
    rr = result.range_rows
    write_csv(d / "fig4_reductions_range.csv", {k: [r[k] for r in rr] for k in rr[0]}, float_format="%.6e")
    jr = result.jump_rows
    write_csv(d / "jump_speeds.csv", {k: [r[k] for r in jr] for k in jr[0] if k != "convention"
                                      and not k.endswith("_verdict")} | {"convention": [r["convention"] for r in jr]},
              float_format="%.6e")
    names += ["fig4_reductions.csv", "fig4_undamped_levels.csv", "fig4_reductions_range.csv", "jump_speeds.csv"]
    sr = result.step_rows
    if sr:                                                       # the step between the damped curves of Fig. 4
        write_csv(d / "fig4_damping_step.csv", {k: [r[k] for r in sr] for k in sr[0] if not k.endswith("_verdict")
                                                 and k != "convention"} | {"convention": [r["convention"] for r in sr]},
                  float_format="%.6e")
        names.append("fig4_damping_step.csv")
    refs = result.refs
    if refs:                                                     # every undamped reference, level by level
        keys = list(refs)
        levs = refs[keys[0]].levels
        cols = {"N": [lv[0] for lv in levs], "H": [lv[1] for lv in levs]}
        for k in keys:
            name = f"alpha_qs_Ee{result.settings['paper_Ee']:g}_{k[1]}" if k[0] == "qs" else f"alpha_Ee{k[0]:g}_{k[1]}"
            vals = dict(zip(refs[k].levels, refs[k].summaries))
            cols[name] = [vals.get(lv, {"alpha": float("nan")})["alpha"] for lv in levs]
        write_csv(d / "undamped_references_levels.csv", cols, float_format="%.6e")
        names.append("undamped_references_levels.csv")
    cd = result.convergence
    if "d" in cd:
        h = np.arange(1, cd["d"].size + 1)
        write_csv(d / "fig4_content_harmonics.csv", {"h": h, **{k: cd[k] for k, *_ in _CONTENT}}, float_format="%.6e")
        n = np.arange(1, cd["d_mode"].size + 1)
        write_csv(d / "fig4_content_modes.csv", {"n": n, **{k: cd[k + "_mode"] for k, *_ in _CONTENT}},
                  float_format="%.6e")
        names += ["fig4_content_harmonics.csv", "fig4_content_modes.csv"]
    return names
