"""The figure of the reach page: the error of orders 1 and 2 against the forcing scale
(:mod:`beltvib.studies.reach`)."""
from __future__ import annotations

import numpy as np

from . import check_result
from ..studies import reach
from ..io.plotting import caption, new_figure, save_figure

__all__ = ["slopes_figure"]


def slopes_figure(study, path="reach_slopes.png"):
    """Draw and save the slope figure of a :class:`beltvib.studies.reach.SlopeStudy`; one panel per forcing.

    Parameters
    ----------
    study : SlopeStudy
    path : str
        The file (PNG, SVG or PDF).

    Returns
    -------
    (str, str)
        The path and the figure's caption.
    """
    check_result(study, reach.SlopeStudy, "study")
    points, scales, deltas = study.points, list(study.scales), study.deltas
    fig, axes = new_figure(1, len(study.conventions), figsize=(9.0, 4.6))
    colors = ["C0", "C1", "C2", "C3"]
    for ax, conv in zip(np.atleast_1d(axes), study.conventions):
        for i, d in enumerate(deltas):
            ps = [points[conv, d, s] for s in scales]
            for q, mk, ls, lab in (("order1", "o", "-", "order 1"), ("order2", "s", "--", "order 2")):
                e = np.abs([p.errors()[q] for p in ps])
                ok = np.array([reach.resolved(x, p) for x, p in zip(e, ps)])
                ax.plot(scales, e, ls, color=colors[i], lw=1.0)
                ax.plot(np.array(scales)[ok], e[ok], mk, color=colors[i], label=f"{lab}, δ = {d:+g}")
                ax.plot(np.array(scales)[~ok], e[~ok], mk, mfc="none", color=colors[i])
        s_ref = np.array([min(scales), max(scales)])
        a1 = np.median([abs(points[conv, d, scales[0]].errors()["order1"]) for d in deltas])
        a2 = np.median([abs(points[conv, d, scales[0]].errors()["order2"]) for d in deltas])
        ax.plot(s_ref, a1 * (s_ref / scales[0]) ** reach.ORDER_SLOPES[1], ":", color="k", lw=1.5,
                label="slope 2/3 (order 1, expected)")
        ax.plot(s_ref, a2 * (s_ref / scales[0]) ** reach.ORDER_SLOPES[2], "-.", color="grey", lw=1.5,
                label="slope 4/3 (order 2, expected)")
        ax.axvline(1.0, color="k", lw=0.8, alpha=0.5, label="the paper's forcing, s = 1")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("forcing scale s = e₁ / e₁(paper)")
        ax.set_ylabel("|relative error of w| against HB")
        ax.set_title(f"{conv} forcing")
    from matplotlib.lines import Line2D

    handles, labels = np.atleast_1d(axes)[0].get_legend_handles_labels()
    handles.append(Line2D([], [], marker="o", mfc="none", ls="none", color="0.3"))
    labels.append("open: below twice the reference's resolution")
    fig.legend(handles, labels, fontsize=7, loc="outside lower center", ncol=4)   # constrained layout: below the axes
    save_figure(fig, path, key=False)
    Ee, Ev = study.glue["reach_Ee"], study.glue["reach_Ev"]
    text = caption(
        "Relative error of the midspan amplitude w of order 1 (circles, solid) and order 2 (squares, dashed) against "
        "converged harmonic balance, against the forcing scale, at fixed scaled fractional detunings δ (the speed "
        "where Ω/ω₁ - 1 = δ s^(2/3)); open markers: below twice the reference's resolution (left out of the "
        "fits); "
        "black dotted and grey dash-dotted: the slopes 2/3 and 4/3 that multiple scales predicts; vertical line: the "
        f"paper's forcing. Left: derived forcing, right: printed. Eₑ = {Ee:g}, Eᵥ = {Ev:g}")
    return path, text
