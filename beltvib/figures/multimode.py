"""The figures of the multi-mode chapter (:mod:`beltvib.studies.multimode`): the Galerkin detuning of the internal
resonances, the overlay of the theories on HB and DNS, and the placeholder of a section a run does not compute."""
from __future__ import annotations

from . import check_result
from ..studies import multimode as study
from ..io.plotting import MIDSPAN_LABEL, SPEED_LABEL, caption, new_figure, plot_hb_curve, save_figure, stability_gid

__all__ = ["detuning_figure", "overlay_figure", "placeholder_figure"]


def detuning_figure(g_res, curves, path="galerkin_detuning.png"):
    """The relative detuning of the odd Galerkin frequencies per N
    (:func:`beltvib.studies.multimode.galerkin_detuning`).

    Parameters
    ----------
    g_res : float
        The resonance speed, 0 < g_res < 1.
    curves : dict
        {N: (odd n, detuning)}, at least one N.
    path : str

    Returns
    -------
    (str, str)
        The path and the caption.
    """
    if not (isinstance(g_res, float) and 0 < g_res < 1):
        raise ValueError(f"g_res = {g_res!r} is not allowed; allowed: a speed 0 < g_res < 1")
    if not isinstance(curves, dict) or not curves:
        raise ValueError(f"curves = {curves!r} is not allowed; allowed: a non-empty dict {{N: (n, detuning)}}")
    fig, ax = new_figure(figsize=(6.4, 3.4))
    for N_, (n, rel) in curves.items():
        ax.semilogy(n, rel, "o-", ms=3, label=f"N = {N_}")
    ax.set_xlabel("mode n (odd)")
    ax.set_ylabel(r"$(\omega_n^{(N)} - n\,\omega_1)/(n\,\omega_1)$")
    ax.legend(fontsize=8)
    save_figure(fig, path)
    text = caption("Relative detuning of the odd Galerkin frequencies from the exact nω₁ of the string, at the "
                   f"primary resonance speed γ = {g_res:.4f} (Ω = ω₁), for three numbers N of sine modes", None,
                   N=", ".join(map(str, curves)))
    return path, text


def overlay_figure(table, dns_points, overlay_case=0, n_gamma=301, dns_modes=16, path="overlay.png"):
    """Single-mode and multi-mode curves of one case against its HB reference and the DNS points.

    Parameters
    ----------
    table : beltvib.studies.multimode.GoalTable
    dns_points : list of dict
        :func:`beltvib.studies.multimode.overlay_dns` ``["points"]``.
    overlay_case : int
        Index into the table's cases.
    n_gamma, dns_modes : int
        For the caption.
    path : str

    Returns
    -------
    (str, str)
        The path and the caption.
    """
    check_result(table, study.GoalTable, "table")
    if not (isinstance(overlay_case, int) and 0 <= overlay_case < len(table.results)):
        raise ValueError(f"overlay_case = {overlay_case!r} is not allowed; allowed: 0 <= overlay_case < "
                         f"{len(table.results)}")
    r = table.results[overlay_case]
    p, ref, M_limit = r["p"], r["hb_ref"], table.M_limit
    fig, ax = new_figure(figsize=(7.0, 4.2))
    styles = {0: ("C0", "single-mode MS (M = 0)"), 1: ("C1", "multi-mode MS, M = 1"), 3: ("C2", "multi-mode MS, M = 3"),
              M_limit: ("C4", f"multi-mode MS, M = {M_limit}")}
    for M_, (col, lab) in styles.items():
        if M_ not in r["mm"]:
            continue
        first = True
        for g, v, st in r["mm"][M_].segments():
            ax.plot(g, v, "-" if st else "--", color=col, lw=1.0, label=lab if (st and first) else None,
                    gid=stability_gid(bool(st)))
            first = first and not st
    plot_hb_curve(ref, ax=ax, label=f"HB (N, H) = {(ref.n_modes, ref.harmonics)}")
    ok = [d for d in dns_points if d["converged"]]
    ax.plot([d["gamma"] for d in ok], [d["dns"] for d in ok], "s", ms=6, mfc="none", color="C3", label="DNS")
    ax.set_xlim(r["span"][0] + 0.01, r["span"][1])
    ax.set_ylim(0, 1.15 * max(float(r["mm"][0].midspan_amplitude.max()), r["hb_peak"]))
    ax.set_xlabel(SPEED_LABEL)
    ax.set_ylabel(MIDSPAN_LABEL)
    ax.legend(fontsize=7, loc="upper left")
    save_figure(fig, path)
    text = caption("Single-mode and multi-mode multiple scales against harmonic balance (black, open circles: its "
                   "folds) and DNS (red squares, started from the HB orbit)", p, speeds_per_curve=n_gamma,
                   DNS_modes=dns_modes)
    return path, text


def placeholder_figure(path):
    """A small figure saying "not computed in this run" (a section the run leaves out), saved to path."""
    fig, ax = new_figure(figsize=(3, 0.6))
    ax.axis("off")
    ax.text(0.5, 0.5, "not computed in this run", ha="center", va="center")
    save_figure(fig, path)
    return path
