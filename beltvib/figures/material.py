"""The figures and data files of the chapter "The Kelvin law with the material derivative"
(:func:`beltvib.studies.material_law.material_law`).

* :func:`damping_ratio_figure`: the damping factor of the material law against the speed.
* :func:`figs_both_laws`: Figs. 4-6 under both laws.
* :func:`validation_figure`: Fig. 4's resonance by multiple scales, harmonic balance and DNS under both laws.
* :func:`write_tables`: the study's curves and tables as the chapter's CSV files.

Each figure function saves the figure to ``path`` and returns its caption.
"""
from __future__ import annotations


import numpy as np

from . import check_directory, check_result
from ..io.plotting import (MIDSPAN_LABEL, SPEED_LABEL, STACK_COLUMNS, caption, new_figure, plot_hb_curve,
                           plot_response, reference_line, save_figure)
from ..io.tables import write_csv
from ..studies.material_law import MaterialLaw

__all__ = ["damping_ratio_figure", "figs_both_laws", "validation_figure", "write_tables"]


def damping_ratio_figure(result: MaterialLaw, path="damping_ratio.png") -> str:
    """The ratio of the effective damping coefficients, material over the paper's law, against the speed.

    Parameters
    ----------
    result : MaterialLaw
    path : str or Path

    Returns
    -------
    str
        The caption.
    """
    check_result(result, MaterialLaw, "result")
    st = result.settings
    k, gamma_res = st["k"], st["gamma_res"]
    fig, ax = new_figure()
    for (mdl, visc), r in result.ratios.items():
        ax.plot(result.g_ratio, r, label=f"{mdl}" + (f" ({visc} viscous term)" if mdl == "quasi-static" else ""))
    reference_line(ax, gamma_res, r"primary resonance $\Omega = \omega_k$", axis="x", color="0.5")
    ax.set_yscale("log")
    ax.set_xlabel(SPEED_LABEL)
    ax.set_ylabel("effective damping, material / partial")
    ax.legend(fontsize=8)
    save_figure(fig, path)
    return (f"Ratio of the effective damping coefficients (the imaginary parts of the coefficient of A²Ā in (28)) of "
            f"the material and the paper's Kelvin law against the speed, mode k = {k}; dash-dotted: the primary "
            f"resonance Ω = ω{chr(0x2080 + k)}, γ = {gamma_res:.4f} (r₁ = {st['base'].r1:g}). It does not depend on "
            "Eₑ or Eᵥ.")


def figs_both_laws(result: MaterialLaw, path="figs4to6_both_laws.png") -> str:
    """Figs. 4-6 under the paper's Kelvin law (thin) and the material law (thick), multiple scales.

    Parameters
    ----------
    result : MaterialLaw
    path : str or Path

    Returns
    -------
    str
        The caption.
    """
    check_result(result, MaterialLaw, "result")
    st = result.settings
    Ee_values, Ev_values, laws, base = st["Ee_values"], st["Ev_values"], st["laws"], st["base"]
    fig, axes = new_figure(1, len(Ee_values), figsize=(4.2 * len(Ee_values), 3.8))
    axes = np.atleast_1d(axes)
    for ax, Ee in zip(axes, Ee_values):
        for j, Ev in enumerate(Ev_values):
            for law in laws:
                if Ev == 0.0 and law == "material":
                    continue                  # identical to the partial law without damping
                style = dict(color=f"C{j}", lw=1.6) if law == "material" else dict(color=f"C{j}", lw=0.8, alpha=0.55)
                plot_response(result.curves[(Ee, Ev, law)], ax=ax, label=f"$E_v$ = {Ev:g}, {law}" if Ev else
                              "$E_v$ = 0", jumps=False, **style)
        ax.set_title(f"$E_e$ = {Ee:g}")
        ax.set_xlim(0.18, 0.3)
        ax.legend(fontsize=7, loc="upper left")   # one size in every panel, where the curves leave room
    save_figure(fig, path)
    return caption(
        f"Figs. 4-6 (Eₑ = {', '.join(f'{v:g}' for v in Ee_values)}, panels from "
        f"{'top to bottom' if len(Ee_values) >= STACK_COLUMNS else 'left to right'}) under the paper's Kelvin law "
        f"(thin, pale) and the material law (thick), multiple scales (44)-(51), Eᵥ = "
        f"{', '.join(f'{v:g}' for v in Ev_values)}; the undamped curves are the same for both laws; shown: "
        "0.18 ≤ γ ≤ 0.3", base, st["gamma"], legend=False, k=st["k"], model=st["model"]
    ).replace(f"Eₑ = {base.Ee:g}, Eᵥ = {base.Ev:g}, ", "")


def validation_figure(result: MaterialLaw, path="validation_material.png") -> str:
    """Fig. 4's resonance under both laws by multiple scales, harmonic balance and DNS (midspan amplitude).

    Parameters
    ----------
    result : MaterialLaw
    path : str or Path

    Returns
    -------
    str
        The caption.
    """
    check_result(result, MaterialLaw, "result")
    st = result.settings
    fig, ax = new_figure()
    for law, color in zip(st["laws"], ("0.6", "k")):
        plot_response(result.ms[law], ax=ax, quantity="midspan", color="C0" if law == "material" else "C9", lw=1.0,
                      label=f"multiple scales, {law}", jumps=False)
        plot_hb_curve(result.hb_ref[law], ax=ax, label=f"harmonic balance, {law}", color=color)
    ax.plot([r["gamma"] for r in result.dns_rows], [r["dns"] for r in result.dns_rows], "^", ms=6, mfc="none",
            color="C3", label="DNS, material")
    ax.set_xlim(*st["hb_ref_span"])
    ax.set_ylabel(MIDSPAN_LABEL)
    ax.legend(fontsize=7)
    save_figure(fig, path)
    N, H = st["hb_level"]
    return caption(f"The resonance of Fig. 4 (Eᵥ = {st['hb_Ev']:g}) under both laws: multiple scales (blue: "
                   f"material, cyan: partial), harmonic balance of the Galerkin model at the converged level "
                   f"(N = {N}, H = {H}; black: material, grey: partial; circles: folds) and DNS steady "
                   f"states under the material law (triangles, N = {st['dns_n_modes']}, started from harmonic "
                   f"balance at N = {st['hb_n_modes']}, H = {st['hb_harmonics']})",
                   st["validation_params"], None, model=st["model"], hb_span=st["hb_ref_span"])


def write_tables(result: MaterialLaw, directory=".") -> list:
    """Write the study's files into ``directory``: damping_ratio.csv, ms_*.csv, reductions_both_laws.csv,
    hb_*.csv (the DNS check's level, and ``*_N<N>_H<H>.csv`` the converged level on the tip), dns_material.csv,
    peak_drop_by_theory.csv.

    Parameters
    ----------
    result : MaterialLaw
    directory : str or Path, an existing folder

    Returns
    -------
    list of str
        The names of the files written.
    """
    check_result(result, MaterialLaw, "result")
    d = check_directory(directory)
    names = ["damping_ratio.csv"]
    write_csv(d / names[0], {"gamma": result.g_ratio, **{f"{m}_{v}": r for (m, v), r in result.ratios.items()}},
              float_format="%.12e")
    for (Ee, Ev, law), c in result.curves.items():
        if Ev == 0.0 and law == "material":
            continue
        names.append(f"ms_Ee{Ee:g}_Ev{Ev:g}_{law}.csv")
        c.to_csv(str(d / names[-1]))
    tables = (("reductions_both_laws.csv", result.rows, "%.6e"), ("dns_material.csv", result.dns_rows, "%.9e"),
              ("peak_drop_by_theory.csv", result.mm_rows, "%.9e"))
    for law, c in result.hb.items():
        names.append(f"hb_Ee{c.params.Ee:g}_Ev{c.params.Ev:g}_{law}.csv")
        c.to_csv(str(d / names[-1]))
    N, H = result.settings["hb_level"]
    for law, c in result.hb_ref.items():
        names.append(f"hb_Ee{c.params.Ee:g}_Ev{c.params.Ev:g}_{law}_N{N}_H{H}.csv")
        c.to_csv(str(d / names[-1]))
    for name, rows, fmt in tables:
        write_csv(d / name, {c: [r[c] for r in rows] for c in rows[0]}, float_format=fmt)
        names.append(name)
    return names
