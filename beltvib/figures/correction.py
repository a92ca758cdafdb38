"""The figures of the chapter on the first-order correction v_1 (eqs. 66-72), drawn from a
:class:`beltvib.studies.correction.CorrectionStudy`.

Each function saves one PNG (:func:`beltvib.io.plotting.save_figure`) into ``directory`` and returns its path.
The expansion w = v_0 + v_1 + ... is the paper's; every amplitude drawn is one of the displacement w.
"""
from __future__ import annotations

import os

import numpy as np

from . import check_result
from ..io.plotting import SPEED_LABEL, new_figure, save_figure
from ..studies.correction import CorrectionStudy

__all__ = ["convergence", "shape", "size", "dns_shape"]


def _save(fig, directory, name):
    path = name if directory is None else os.path.join(os.fspath(directory), name)
    save_figure(fig, path)
    return path


def convergence(study, directory=None):
    """The modal sums of v_1 against the direct solve over the modes per sign N: state-space normalisation (solid)
    and (71)-(72) as printed (dotted), with the slope N^-2 (``convergence.png``)."""
    check_result(study, CorrectionStudy, "study")
    conv, Ns = study.conv, study.n_modes_convergence
    fig, ax = new_figure()
    for name, marker in (("h1", "o"), ("H_f", "s"), ("H_N", "^")):
        ax.loglog(Ns, conv[f"{name}_state-space"], marker + "-", label=f"{name}, state-space (derived)")
        ax.loglog(Ns, conv[f"{name}_printed"], marker + ":", color="0.5", label=f"{name}, (71)-(72) as printed")
    Nref = np.array(Ns, float)
    ax.loglog(Nref, conv["h1_state-space"][0] * (Nref / Nref[0]) ** -2.0, "k--", lw=0.8, label=r"slope $N^{-2}$")
    ax.set_xlabel("modes per sign N")
    ax.set_ylabel("max relative difference to the direct solve")
    ax.legend(fontsize=7, ncol=2)
    return _save(fig, directory, "convergence.png")


def shape(study, directory=None):
    """Per E_v, the envelope max_tau |w| of v_0 (the linear mode) and of v_0 + v_1 (third harmonic "fast" and
    "forced"), and the amplitudes 2|v_1,1|, 2|v_1,3| along the span (``shape.png``)."""
    check_result(study, CorrectionStudy, "study")
    xi, Evs = study.xi, study.Ev_values
    fig, axes = new_figure(1, len(Evs), figsize=(4.2 * len(Evs), 3.6))
    axes = np.atleast_1d(axes)
    for ax, Ev in zip(axes, Evs):
        fast, forced = study.corr[Ev, "fast"], study.corr[Ev, "forced"]
        ax.plot(xi, fast.envelope(order=0), "k-", lw=2.2, label=r"$v_0$: linear mode $\alpha|\psi_k|$")
        ax.plot(xi, fast.envelope(order=1), "C0-", label=r"$v_0+v_1$ (fast)")
        ax.plot(xi, forced.envelope(order=1), "C1--", label=r"$v_0+v_1$ (forced)")
        ax.plot(xi, 2 * np.abs(fast.v1_1), "C2-", label=r"$2|v_{1,1}|$")
        ax.plot(xi, 2 * np.abs(fast.v1_3), "C0:", label=r"$2|v_{1,3}|$ fast")
        ax.plot(xi, 2 * np.abs(forced.v1_3), "C1:", label=r"$2|v_{1,3}|$ forced")
        ax.set_title(f"$E_e$ = {study.Ee:g}, $E_v$ = {Ev:g}, $\\gamma$ = {study.gamma_shape:g}")
        ax.set_xlabel(r"position on the span $\xi$")
    axes[0].set_ylabel(r"amplitude of $w$ over a period")
    fig.legend(*axes[0].get_legend_handles_labels(), fontsize=8, loc="outside lower center", ncols=3)   # off the data
    return _save(fig, directory, "shape.png")


def size(study, directory=None):
    """max|v_1| / max|v_0| of the first (solid) and third (dashed) harmonic along the largest stable steady state,
    over the speed (``correction_size.png``)."""
    check_result(study, CorrectionStudy, "study")
    g = study.sweep["gamma"]
    fig, ax = new_figure()
    for Ev in study.Ev_values:
        ax.semilogy(g, study.sweep[f"rel_v1_1_Ev{Ev:g}"], "-", label=f"first harmonic, $E_v$ = {Ev:g}")
        ax.semilogy(g, study.sweep[f"rel_v1_3_Ev{Ev:g}"], "--", label=f"third harmonic (fast), $E_v$ = {Ev:g}")
    ax.set_xlim(float(g[0]), float(g[-1]))
    ax.set_xlabel(SPEED_LABEL)
    ax.set_ylabel(r"$\max|v_1| / \max|v_0|$")
    ax.legend(fontsize=7)
    return _save(fig, directory, "correction_size.png")


def dns_shape(study, directory=None):
    """The first (top) and third (bottom) harmonics 2|c_h(xi)| of the DNS steady state against v_0, v_0 + v_1,1
    and the two v_1,3, per E_v (``dns_shape.png``); None without a DNS."""
    check_result(study, CorrectionStudy, "study")
    if not study.dns_c:
        return None
    xi, Evs = study.xi, study.Ev_values
    fig, axes = new_figure(2, len(Evs), figsize=(4.2 * len(Evs), 5.6))
    axes = np.asarray(axes).reshape(2, len(Evs))
    for col, Ev in enumerate(Evs):
        fast, forced = study.corr[Ev, "fast"], study.corr[Ev, "forced"]
        c1, c3 = study.dns_c[Ev]
        ax1, ax3 = axes[0, col], axes[1, col]
        ax1.plot(xi, 2 * np.abs(c1), "k-", lw=2.2, label=f"DNS, {study.dns_modes[-1]} modes")
        ax1.plot(xi, 2 * np.abs(fast.v0), "C0--", label=r"$v_0$ (linear mode)")
        ax1.plot(xi, 2 * np.abs(fast.v0 + fast.v1_1), "C1-", label=r"$v_0 + v_{1,1}$")
        ax1.set_title(f"first harmonic, $E_v$ = {Ev:g}")
        ax3.plot(xi, 2 * np.abs(c3), "k-", lw=2.2, label="DNS")
        ax3.plot(xi, 2 * np.abs(fast.v1_3), "C0-", label=r"$v_{1,3}$ fast (secular part removed)")
        ax3.plot(xi, 2 * np.abs(forced.v1_3), "C1--", label=r"$v_{1,3}$ forced (detuned 3:1 kept)")
        ax3.set_title(f"third harmonic, $E_v$ = {Ev:g}")
        ax3.set_xlabel(r"position on the span $\xi$")
        ax1.set_ylabel(r"amplitude $2|c_1(\xi)|$ of $w$")
        ax3.set_ylabel(r"amplitude $2|c_3(\xi)|$ of $w$")
    for row in axes:          # room above the curves for the legend of the row
        for ax in row:
            ax.set_ylim(0.0, 1.45 * max(float(np.nanmax(ln.get_ydata())) for ln in ax.get_lines()))
        row[0].legend(fontsize=7, loc="upper center", ncols=2 if row is axes[0] else 1)
    return _save(fig, directory, "dns_shape.png")
