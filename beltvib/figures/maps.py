"""The figures of the chapter "Validity maps" (:func:`beltvib.studies.maps.validity_map`).

* :func:`validity_figure`: one theory's errors over E_e x E_v, a column per forcing scale, a row per quantity;
  cells the reference does not resolve hatched, the paper's cases starred; the legend lists only what is drawn.
* :func:`unresolved_note`: the caption's sentence on the hatched cells, as the figure draws them.
"""
from __future__ import annotations

import numpy as np

from . import check_result
from ..io.plotting import new_figure, save_figure
from ..studies.maps import ERROR_COLUMNS, RESOLVE_FACTOR, ValidityMap

__all__ = ["validity_figure", "unresolved_note", "PAPER_CASES"]

#: the paper's cases (E_e, E_v) of Figs. 4-6, forcing scale 1
PAPER_CASES = tuple((Ee, Ev) for Ee in (400.0, 800.0, 1000.0) for Ev in (0.0, 25.0, 50.0))
_UNRESOLVED = dict(facecolor="0.93", edgecolor="0.45", hatch="////", linewidth=0.0)
_LABELS = {"peak_error": "|peak error| (relative)", "fold_upper_error": "|upper fold error| (γ)",
           "fold_lower_error": "|lower fold error| (γ)"}


def _heat(ax, vm, Z, R, title, vmax):
    from matplotlib.patches import Rectangle

    xe, ye = np.arange(len(vm.Ee) + 1) - 0.5, np.arange(len(vm.Ev) + 1) - 0.5
    ax.set_facecolor("0.85")                                  # no value (E_v = 0: no peak in the span)
    mesh = ax.pcolormesh(xe, ye, np.ma.masked_invalid(Z.T), cmap="viridis", vmin=0.0, vmax=vmax, shading="flat")
    for i in range(len(vm.Ee)):
        for j in range(len(vm.Ev)):
            v = Z[i, j]
            if np.isfinite(v) and not R[i, j]:
                ax.add_patch(Rectangle((i - 0.5, j - 0.5), 1.0, 1.0, **_UNRESOLVED))
            dark = not np.isfinite(v) or not R[i, j] or v > 0.6 * vmax
            ax.text(i, j, "n/a" if not np.isfinite(v) else f"{v:.1e}", ha="center", va="center", fontsize=6,
                    color="k" if dark else "w",
                    bbox=dict(facecolor="0.93", edgecolor="none", pad=0.5) if np.isfinite(v) and not R[i, j] else None)
    ax.set_xticks(range(len(vm.Ee)), [f"{v:g}" for v in vm.Ee])
    ax.set_yticks(range(len(vm.Ev)), [f"{v:g}" for v in vm.Ev])
    ax.set_xlabel("Eₑ")
    ax.set_ylabel("Eᵥ")
    ax.set_title(title, fontsize=8)
    return mesh


def _check(vm, method):
    check_result(vm, ValidityMap, "vm")
    if method not in ("ms-single", "ms-multi"):
        raise ValueError(f"method = {method!r} is not allowed; allowed: 'ms-single' or 'ms-multi'")


def _cells(vm, method):
    """(any cell hatched, any cell n/a) of the figure of ``method``: a finite error the reference does not resolve,
    no value."""
    hatched = missing = False
    for col, _ in ERROR_COLUMNS:
        Z = np.abs(vm.select(method, col))
        R = vm.select(method, col.replace("_error", "_resolved")).astype(bool)
        hatched = hatched or bool(np.any(np.isfinite(Z) & ~R))
        missing = missing or bool(np.any(~np.isfinite(Z)))
    return hatched, missing


def unresolved_note(vm: ValidityMap, method: str) -> str:
    """The caption's sentence on the cells :func:`validity_figure` hatches (an error below the reference's
    resolution), or that it hatches none.

    Parameters
    ----------
    vm : ValidityMap
    method : {"ms-single", "ms-multi"}

    Returns
    -------
    str
    """
    _check(vm, method)
    rule = f"below {RESOLVE_FACTOR:g} times the reference's last change, to its finest level from the one before"
    if _cells(vm, method)[0]:
        return f"Hatched: not resolved (the error is {rule})."
    return f"No cell is unresolved (none has an error {rule})."


def validity_figure(vm: ValidityMap, method: str, path) -> str:
    """The errors of ``method`` ("ms-single" or "ms-multi") against harmonic balance over the grid, saved to
    ``path``; the colour scale of each row is shared by both theories.

    Parameters
    ----------
    vm : ValidityMap
    method : {"ms-single", "ms-multi"}
    path : str or Path

    Returns
    -------
    str
        The path written.
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    _check(vm, method)
    scales = vm.forcing_scale
    fig, axes = new_figure(len(ERROR_COLUMNS), len(scales), figsize=(3.3 * len(scales), 2.9 * len(ERROR_COLUMNS)))
    axes = np.atleast_2d(axes).reshape(len(ERROR_COLUMNS), len(scales))
    for r, (col, _) in enumerate(ERROR_COLUMNS):
        Z = np.abs(vm.select(method, col))                    # (Ee, Ev, scale)
        R = vm.select(method, col.replace("_error", "_resolved")).astype(bool)
        vmax = float(np.nanmax(np.abs(np.stack([vm.select(m, col) for m in ("ms-single", "ms-multi")])))) or 1.0
        for k, s in enumerate(scales):
            mesh = _heat(axes[r, k], vm, Z[:, :, k], R[:, :, k], f"{_LABELS[col]}, scale {s:g}", vmax)
            if s == 1.0:
                for Ee, Ev in PAPER_CASES:
                    if Ee in vm.Ee and Ev in vm.Ev:
                        axes[r, k].plot(vm.Ee.index(Ee), vm.Ev.index(Ev) + 0.3, "r*", ms=8, mec="w", mew=0.5)
        fig.colorbar(mesh, ax=axes[r, :].tolist(), shrink=0.8)
    N, H = vm.hb_modes, vm.hb_harmonics
    hatched, missing = _cells(vm, method)
    starred = 1.0 in scales and any(Ee in vm.Ee and Ev in vm.Ev for Ee, Ev in PAPER_CASES)
    handles = ([Patch(**_UNRESOLVED, label=f"not resolved: error below {RESOLVE_FACTOR:g} x the change of the "
                      f"reference ({N}, {H}) → ({N + vm.hb_refine[0]}, {H + vm.hb_refine[1]})")] if hatched else []) \
        + ([Patch(facecolor="0.85", label="n/a: no such peak or fold")] if missing else []) \
        + ([Line2D([], [], ls="none", marker="*", color="r", mec="w", mew=0.5, ms=8,
                   label="the paper's cases (Figs. 4-6)")] if starred else [])
    if handles:   # only what the figure draws, one entry a line (the text is raised to the page's legible size)
        fig.legend(handles=handles, loc="outside lower center", ncol=1, fontsize=7, frameon=False)
    save_figure(fig, path)
    return str(path)
