"""The comparisons of Figs. 2 and 3 (sec. 4) under both forcing conventions, as the book's chapters show them.

* :func:`fig2_study`: multiple scales (eqs. 44, 58) against the discretize-first route of Moon and Wickert
  (:func:`beltvib.theory.discretized.discretized_response`, first-order and exact detuning), the psi_k coefficient
  against the exact boundary-value solution, the four claims of sec. 4 about Fig. 2 and the viscous-projection
  check.
* :func:`fig3_study`: the full Kelvin non-linearity (eq. 35) against the quasi-static stretch (eq. 58): the
  coefficients at the linear resonance, the difference off resonance, the ratio at the end of the range, the folds.

Each returns a frozen dataclass with the curves, the tables (lists of dicts) and ``glue``, the chapter's glued
values (key -> number or string); with ``directory`` the data files are written there (CSV, deterministic).
Derived-forcing glue keys and files carry no suffix, the other forcing's the suffix ``_<convention>``.
"""
from __future__ import annotations

import functools
import os
from dataclasses import dataclass, field

import numpy as np

from ..io.tables import write_rows
from ..model.excitation import excitation_frequency
from ..model.modes import omega
from ..model.parameters import (BeltParameters, reject, check_choice, check_conventions, check_gamma,
                                check_mode_number, check_nonnegative, check_positive)
from ..model.resonances import resonance_speeds
from ..numerics.readout import response_folds as folds
from ..numerics.readout import QUANTITIES, response_values, verdict
from ..theory.coefficients import coefficients
from ..theory.discretized import discretized_response
from ..theory.response import response
from .analysis import detuning

__all__ = ["suffixes", "Fig2Settings", "Fig2Study", "fig2_study", "fig2_claims", "Fig3Settings", "Fig3Study",
           "fig3_study", "speed_range"]


def suffixes(conventions) -> dict:
    """{convention: suffix of its glue keys and files}: "" for "derived", "_<convention>" otherwise."""
    return {conv: "" if conv == "derived" else f"_{conv}" for conv in check_conventions(conventions)}


def speed_range(gamma_min, gamma_max, n_gamma):
    """np.linspace(gamma_min, gamma_max, n_gamma) after checking 0 <= gamma_min < gamma_max < 1 and n_gamma >= 1."""
    check_gamma([gamma_min, gamma_max], "gamma_min/gamma_max")
    if not gamma_min < gamma_max:
        raise ValueError(f"gamma_max = {gamma_max} is not allowed; allowed: gamma_min < gamma_max < 1")
    return np.linspace(gamma_min, gamma_max, check_mode_number(n_gamma, "n_gamma"))


def _belts(Ee_values, e1, r1, conventions, kelvin):
    if isinstance(Ee_values, str) or np.ndim(Ee_values) != 1 or len(Ee_values) < 1:
        raise reject("Ee_values", repr(Ee_values), "a non-empty list of E_e >= 0")
    return {conv: [BeltParameters.paper(Ee, e1=e1, r1=r1, forcing_convention=conv, kelvin=kelvin) for Ee in Ee_values]
            for conv in conventions}


def _path(directory, name):
    return None if directory is None else os.path.join(os.fspath(directory), name)


@dataclass(frozen=True)
class Fig2Study:
    """The result of :func:`fig2_study`.

    ``params[conv]``: one belt per E_e; ``ms[(conv, Ee)]``: multiple scales on the fine grid ``gamma``;
    ``disc[(conv, Ee, detuning)]``: the discretize-first route on ``gamma_d``; ``rel[(conv, Ee, detuning)]``:
    the largest relative amplitude difference at each speed of ``gamma_d`` (NaN where the root counts differ);
    ``resonant``: the speeds of ``gamma_d`` with |mu| < resonant_fraction omega_k; ``rows``, ``mode_rows``: the
    tables fig2_agreement.csv and fig2_modal_check.csv; ``glue``: the chapter's values."""

    conventions: list
    params: dict
    gamma: np.ndarray
    gamma_d: np.ndarray
    k: int
    n_theta: int
    n_xi: int
    resonant_fraction: float
    ms: dict
    disc: dict
    rel: dict
    resonant: np.ndarray
    rows: list
    mode_rows: list
    glue: dict = field(default_factory=dict)

    @property
    def Ee_values(self):
        return [p.Ee for p in self.params[self.conventions[0]]]


@dataclass(frozen=True)
class Fig2Settings:
    """The parameters of the Fig. 2 chapter (its parameters cell), checked on construction (``ValueError`` naming
    the parameter, its value and the allowed range).

    Parameters
    ----------
    Ee_values : list of float
        The E_e of the panels (E_v = 0), a non-empty list of E_e >= 0.
    e1, r1 : float or None
        Eccentricity and pulley radius over the span (None: BeltParameters.E1_PAPER / R1_PAPER).
    gamma_min, gamma_max : float
        The speed range, 0 < gamma_min < gamma_max < 1.
    n_gamma, n_gamma_discretized : int
        Speeds of the multiple-scales grid and of the (slower) discretize-first grid.
    k : int
        Mode number.
    forcing_conventions : sequence of str
        The forcings computed, each "derived" (eq. 2) or "printed" (eq. 5).
    n_theta, n_xi : int
        Fast-phase samples and Gauss-Legendre nodes of the discretize-first route.
    Ev_check : float
        E_v of the viscous-projection check (E_e = Ee_values[0]).
    resonant_fraction : float
        |mu| / omega_k below which a speed counts as resonant.
    identical_tol, near_tol : float
        Relative amplitude differences for "reproduced" (first-order detuning) and "agrees" (exact detuning).
    kelvin : str
        Kelvin law of :class:`beltvib.BeltParameters`.
    """
    Ee_values: list
    e1: float | None = None
    r1: float | None = None
    gamma_min: float = 0.1
    gamma_max: float = 0.4
    n_gamma: int = 3001
    n_gamma_discretized: int = 151
    k: int = 1
    forcing_conventions: list = ("derived", "printed")
    n_theta: int = 16
    n_xi: int = 64
    Ev_check: float = 25.0
    resonant_fraction: float = 0.05
    identical_tol: float = 1e-10
    near_tol: float = 0.05
    kelvin: str = "partial"

    def __post_init__(self):
        speed_range(self.gamma_min, self.gamma_max, self.n_gamma)
        if not self.gamma_min > 0:
            raise ValueError(f"gamma_min = {self.gamma_min} is not allowed; allowed: 0 < gamma_min < gamma_max < 1")
        set_ = functools.partial(object.__setattr__, self)
        set_("n_gamma", check_mode_number(self.n_gamma, "n_gamma"))
        set_("n_gamma_discretized", check_mode_number(self.n_gamma_discretized, "n_gamma_discretized"))
        set_("k", check_mode_number(self.k))
        set_("n_theta", check_mode_number(self.n_theta, "n_theta"))
        set_("n_xi", check_mode_number(self.n_xi, "n_xi"))
        check_nonnegative("Ev_check", self.Ev_check)
        for name in ("resonant_fraction", "identical_tol", "near_tol"):
            check_positive(name, getattr(self, name))
        set_("forcing_conventions", check_conventions(self.forcing_conventions))
        _belts(self.Ee_values, self.e1, self.r1, self.forcing_conventions, self.kelvin)


def fig2_study(settings: Fig2Settings, directory=None) -> Fig2Study:
    """Figure 2 of sec. 4: multiple scales against the discretize-first route, for each E_e and forcing.

    Parameters
    ----------
    settings : Fig2Settings
        The chapter's parameters.
    directory : path or None
        Where the CSV files are written (None: not written).

    Returns
    -------
    Fig2Study
    """
    if not isinstance(settings, Fig2Settings):
        raise reject("settings", repr(type(settings).__name__), "a Fig2Settings")
    s = settings
    Ee_values, e1, r1, gamma_min, gamma_max, k = s.Ee_values, s.e1, s.r1, s.gamma_min, s.gamma_max, s.k
    n_theta, n_xi, Ev_check, resonant_fraction = s.n_theta, s.n_xi, s.Ev_check, s.resonant_fraction
    identical_tol, near_tol, kelvin = s.identical_tol, s.near_tol, s.kelvin
    gamma = speed_range(gamma_min, gamma_max, s.n_gamma)
    gamma_d = np.linspace(gamma_min, gamma_max, s.n_gamma_discretized)
    CONV = s.forcing_conventions
    SFX = suffixes(CONV)
    params = _belts(Ee_values, e1, r1, CONV, kelvin)
    p0 = params[CONV[0]][0]
    e1, r1 = p0.e1, p0.r1
    Ee_values = [p.Ee for p in params[CONV[0]]]
    g = {"fig2_e1": float(e1), "fig2_r1": float(r1), "fig2_gamma_min": float(gamma_min),
         "fig2_gamma_max": float(gamma_max)}

    ms, ms_d, disc = {}, {}, {}
    for conv in CONV:
        for p in params[conv]:
            key = (conv, p.Ee)
            ms[key] = response(p, gamma, k=k, model="quasi-static")
            ms_d[key] = response(p, gamma_d, k=k, model="quasi-static")   # the same speeds as the second route
            if directory is not None:
                ms[key].to_csv(_path(directory, f"fig2_Ee{p.Ee:g}_multiple_scales{SFX[conv]}.csv"))
            for det in ("expanded", "exact"):
                c = discretized_response(p, gamma_d, k=k, model="quasi-static", detuning=det, n_theta=n_theta,
                                         n_xi=n_xi)
                disc[(conv, p.Ee, det)] = c
                if directory is not None:
                    c.to_csv(_path(directory, f"fig2_Ee{p.Ee:g}_discretized_{det}{SFX[conv]}.csv"))

    # where the two routes agree: root by root at the speeds with the same number of states
    mu = excitation_frequency(gamma_d, r1) - omega(k, gamma_d)
    resonant = np.abs(mu) < resonant_fraction * omega(k, gamma_d)
    rows, rel = [], {}
    for conv in CONV:
        for p in params[conv]:
            for det in ("expanded", "exact"):
                a, b = disc[(conv, p.Ee, det)], ms_d[(conv, p.Ee)]
                same_count = a.n_roots == b.n_roots
                r = np.abs(a.amplitude / b.amplitude - 1.0)
                r = np.where(same_count[:, None], r, np.nan)
                rel[(conv, p.Ee, det)] = np.array([np.nanmax(x) if np.isfinite(x).any() else np.nan for x in r])
                same_stab = np.all((a.stable == b.stable) | np.isnan(a.amplitude), axis=1) & same_count
                rows.append(dict(forcing=conv, Ee=p.Ee, detuning=det, speeds=gamma_d.size,
                                 same_count=int(same_count.sum()), same_stability=int(same_stab.sum()),
                                 max_rel_diff=float(np.nanmax(r)),
                                 max_rel_diff_resonant=float(np.nanmax(r[resonant])) if resonant.any()
                                 else float("nan"),
                                 folds_discretized=";".join(f"{f.gamma:.4f}" for f in folds(a)),
                                 # on the same grid as the discretized route's (a like-for-like comparison)
                                 folds_multiple_scales=";".join(f"{f.gamma:.4f}" for f in folds(b, locate=False))))
    if directory is not None:
        write_rows(_path(directory, "fig2_agreement.csv"), rows, float_format="%.6e")

    g.update({"fig2_speeds": int(gamma_d.size), "fig2_n_gamma": int(gamma.size),
              "fig2_res_fraction": float(resonant_fraction), "fig2_near_tol_pct": float(100 * near_tol),
              "fig2_identical_tol": float(identical_tol)})
    words = {}                                    # conv -> {claim: verdict word}: compared across forcings
    i_lo, i_hi = 0, gamma_d.size - 1
    for conv in CONV:
        x = SFX[conv]
        exp_rows = [r for r in rows if r["detuning"] == "expanded" and r["forcing"] == conv]
        ex_rows = [r for r in rows if r["detuning"] == "exact" and r["forcing"] == conv]
        exp_max = max(r["max_rel_diff"] for r in exp_rows)
        exp_all = all(r["same_count"] == r["speeds"] and r["same_stability"] == r["speeds"] for r in exp_rows)
        ex_res, ex_max = max(r["max_rel_diff_resonant"] for r in ex_rows), max(r["max_rel_diff"] for r in ex_rows)
        words[conv] = {"first-order detuning identical": verdict(exp_max, 0.0, identical_tol, relative=False,
                                                                 words="reproduction") if exp_all else "differs",
                       "exact detuning near resonance": verdict(ex_res, 0.0, near_tol, relative=False),
                       "exact detuning over the range": verdict(ex_max, 0.0, near_tol, relative=False)}
        g[f"fig2_identical{x}"] = words[conv]["first-order detuning identical"]
        g[f"fig2_exact_res_word{x}"] = words[conv]["exact detuning near resonance"]
        g[f"fig2_exact_max_word{x}"] = words[conv]["exact detuning over the range"]
        g[f"fig2_expanded_max{x}"] = float(exp_max)
        g[f"fig2_expanded_count_all{x}"] = "all" if exp_all else "not all"
        g[f"fig2_exact_max{x}"] = float(100 * ex_max)
        g[f"fig2_exact_res{x}"] = float(100 * ex_res)
        g[f"fig2_exact_count{x}"] = int(sum(r["speeds"] - r["same_count"] for r in ex_rows))
        g[f"fig2_exact_folds{x}"] = "; ".join(f"Eₑ = {r['Ee']:g}: {r['folds_discretized']} (exact) vs "
                                              f"{r['folds_multiple_scales']} (multiple scales)" for r in ex_rows)
        g[f"fig2_exact_at_min{x}"] = float(100 * max(rel[(conv, Ee, "exact")][i_lo] for Ee in Ee_values))
        g[f"fig2_exact_at_max{x}"] = float(100 * max(rel[(conv, Ee, "exact")][i_hi] for Ee in Ee_values))
    s_lo = coefficients(k, gamma_d[i_lo], model="quasi-static").s   # s = 2 omega_k m_k + g_k, the factor of A' in (37)
    g["fig2_mu_over_s_min"] = float(mu[i_lo] / np.real(s_lo))       # linear: the same for both forcings

    mode_rows = _modal_check(CONV, e1, r1, k, (gamma_min, float(gamma_d[gamma_d.size // 2]), gamma_max))
    if directory is not None:
        write_rows(_path(directory, "fig2_modal_check.csv"), mode_rows, float_format="%.6e")
    for conv in CONV:
        mr = [r for r in mode_rows if r["forcing"] == conv]
        g[f"fig2_coef_err{SFX[conv]}"] = max(r["coef_rel_diff"] for r in mr)
        g[f"fig2_one_err_lo{SFX[conv]}"] = mr[0]["single_mode_err"]
        g[f"fig2_two_err_lo{SFX[conv]}"] = mr[0]["with_minus_k_err"]

    for conv in CONV:
        claims = fig2_claims([ms[(conv, Ee)] for Ee in Ee_values], Ee_values)
        words[conv].update({c: claims[c] for c in ("single valued, then three values",
                                                   "intermediate unstable, others stable",
                                                   "maximum only from lower speeds", "larger E_e, smaller response")})
        x = SFX[conv]
        g[f"fig2_claim_structure{x}"] = claims["single valued, then three values"]
        g[f"fig2_claim_middle{x}"] = claims["intermediate unstable, others stable"]
        g[f"fig2_claim_jump{x}"] = claims["maximum only from lower speeds"]
        g[f"fig2_claim_Ee_fraction{x}"] = claims["fraction"]
        g[f"fig2_critical_speeds{x}"] = claims["critical"]

    for conv in CONV:       # the viscous projection, decided by the numerical Kelvin stress
        x = SFX[conv]
        pv = BeltParameters(Ee=Ee_values[0], Ev=Ev_check, e1=e1, r1=r1, forcing_convention=conv, kelvin=kelvin)
        dv = discretized_response(pv, gamma_d, k=k, model="quasi-static", detuning="expanded", n_theta=n_theta,
                                  n_xi=n_xi)
        if directory is not None:
            dv.to_csv(_path(directory, f"fig2_viscous_check_discretized{x}.csv"))
        out = {}
        for visc in ("derived", "paper"):
            m = response(pv, gamma_d, k=k, model="quasi-static", viscous=visc)
            same = dv.n_roots == m.n_roots
            out[visc] = float(np.nanmax(np.abs(dv.amplitude[same] / m.amplitude[same] - 1.0)))
            g[f"fig2_visc_{visc}{x}"] = out[visc]
            g[f"fig2_visc_count_{visc}{x}"] = int((~same).sum())
        words[conv]["viscous projection"] = min(out, key=out.get)
        g[f"fig2_visc_winner{x}"] = min(out, key=out.get)
    g["fig2_visc_Ev"] = float(Ev_check)
    g["fig2_visc_Ee"] = float(Ee_values[0])

    changed = [claim for claim in words[CONV[0]] if len({words[conv][claim] for conv in CONV}) > 1]
    g["fig2_forcing_verdicts"] = (
        "none changes with the forcing: the printed forcing moves the folds and the amplitudes, not what the "
        "figure says" if not changed else f"{len(changed)} change with the forcing: " + "; ".join(
            f"{claim} ({', '.join(f'{conv}: {words[conv][claim]}' for conv in CONV)})" for claim in changed))
    g["fig2_n_verdicts"] = len(words[CONV[0]])
    return Fig2Study(CONV, params, gamma, gamma_d, k, int(n_theta), int(n_xi), float(resonant_fraction), ms, disc,
                     rel, resonant, rows, mode_rows, g)


def _modal_check(conventions, e1, r1, k, speeds):
    """The psi_k coefficient of multiple scales (E_e = E_v = 0: (alpha/2) e^{-i theta}, eq. 64) against the psi_k
    coordinate of the exact boundary-value solution, and the midspan error of psi_k alone and with psi_-k."""
    from ..model.excitation import forcing_shape
    from ..theory.bvp import direct_response, modal_coordinate, signed_mode

    mode_rows = []
    for conv in conventions:
        p_lin = BeltParameters(Ee=0.0, Ev=0.0, e1=e1, r1=r1, forcing_convention=conv)
        for g in speeds:
            W = float(excitation_frequency(g, r1))

            def f0(x, g=g, conv=conv):
                return forcing_shape(x, g, e1, r1, conv)

            c_k, c_mk = modal_coordinate(f0, W, g, k), modal_coordinate(f0, W, g, -k)
            cl = response(p_lin, [g], k=k)
            j = int(np.nanargmax(cl.amplitude[0]))
            c_ms = 0.5 * cl.amplitude[0, j] * np.exp(-1j * cl.phase[0, j])
            s_k, s_mk = signed_mode(k, g, [0.5])[0], signed_mode(-k, g, [0.5])[0]
            exact = abs(direct_response(f0, W, g, [0.5])[0])
            mode_rows.append(dict(forcing=conv, gamma=float(g), coef_rel_diff=float(abs(c_ms - c_k) / abs(c_k)),
                                  single_mode_err=float(abs(c_k * s_k) / exact - 1),
                                  with_minus_k_err=float(abs(c_k * s_k + c_mk * s_mk) / exact - 1)))
    return mode_rows


def _holds(ok):
    return "holds" if all(ok) else "does not hold"


def fig2_claims(curves, Ee_values) -> dict:
    """The four statements of sec. 4 about Fig. 2 on the multiple-scales curves of one forcing (one per E_e, the
    same speeds): each "holds" or "does not hold"; "fraction": the % of speeds where the largest stable amplitude
    does not increase with E_e; "critical": the first speed with three states, per E_e."""
    structure, middle_unstable, outer_stable, bends_right, critical = [], [], [], [], {}
    for Ee, c in zip(Ee_values, curves):
        nr = c.n_roots
        fl = folds(c)
        first = np.argmax(nr == 3) if (nr == 3).any() else nr.size
        structure.append(bool((nr[:first] == 1).all() and (nr[first:] == 3).all() and len(fl) == 1))
        three = nr == 3
        middle_unstable.append(bool((~c.stable[three, 1]).all()))
        outer_stable.append(bool(c.stable[three][:, [0, 2]].all() and c.stable[nr == 1, 0].all()))
        # hardening: at speeds with three states the large-amplitude branch continues the single branch from below
        i = first
        bends_right.append(bool(i < nr.size and abs(c.amplitude[i - 1, 0] - c.amplitude[i, 2])
                                < abs(c.amplitude[i - 1, 0] - c.amplitude[i, 0])))
        critical[Ee] = fl[0].gamma if fl else float("nan")
    top = np.array([np.nanmax(np.where(c.stable, c.amplitude, np.nan), axis=1) for c in curves])
    decreasing = np.all(np.diff(top, axis=0) <= 1e-15 * top[:-1], axis=0)
    return {"single valued, then three values": _holds(structure),
            "intermediate unstable, others stable": _holds(middle_unstable + outer_stable),
            "maximum only from lower speeds": _holds(bends_right), "larger E_e, smaller response": _holds(decreasing),
            "fraction": float(100 * decreasing.mean()),
            "critical": ", ".join(f"{critical[Ee]:.4f} (Eₑ = {Ee:g})" for Ee in Ee_values)}


@dataclass(frozen=True)
class Fig3Study:
    """The result of :func:`fig3_study`: ``curves[(conv, Ee, model)]`` on ``gamma``, ``rows[conv]`` (E_e, largest
    relative difference off resonance, ratio full / quasi-static at gamma_max, folds full, folds quasi-static)
    and ``glue``."""

    conventions: list
    params: dict
    gamma: np.ndarray
    k: int
    curves: dict
    rows: dict
    glue: dict = field(default_factory=dict)

    @property
    def Ee_values(self):
        return [p.Ee for p in self.params[self.conventions[0]]]


@dataclass(frozen=True)
class Fig3Settings:
    """The parameters of the Fig. 3 chapter (its parameters cell), checked on construction (``ValueError`` naming
    the parameter, its value and the allowed range).

    Parameters
    ----------
    Ee_values : list of float
        The E_e of the panels, a non-empty list of E_e >= 0.
    e1, r1 : float or None
        Eccentricity and pulley radius over the span (None: the paper's).
    gamma_min, gamma_max, n_gamma : float, float, int
        The speed grid, 0 <= gamma_min < gamma_max < 1.
    k : int
        Mode number.
    forcing_conventions : sequence of str
        The forcings computed ("derived", "printed").
    quantity : {"alpha", "midspan", "peak"}
        The amplitude compared (:func:`beltvib.numerics.readout.response_values`).
    non_resonant_fraction : float
        |mu| / omega_k above which a speed counts as non-resonant.
    close_tol : float
        Relative difference for "close" off resonance and "different" at gamma_max.
    kelvin : str
        Kelvin law.
    """
    Ee_values: list
    e1: float | None = None
    r1: float | None = None
    gamma_min: float = 0.1
    gamma_max: float = 0.4
    n_gamma: int = 3001
    k: int = 1
    forcing_conventions: list = ("derived", "printed")
    quantity: str = "alpha"
    non_resonant_fraction: float = 0.25
    close_tol: float = 0.01
    kelvin: str = "partial"

    def __post_init__(self):
        speed_range(self.gamma_min, self.gamma_max, self.n_gamma)
        set_ = functools.partial(object.__setattr__, self)
        set_("n_gamma", check_mode_number(self.n_gamma, "n_gamma"))
        set_("k", check_mode_number(self.k))
        check_positive("non_resonant_fraction", self.non_resonant_fraction)
        check_positive("close_tol", self.close_tol)
        check_choice("quantity", self.quantity, QUANTITIES)
        set_("forcing_conventions", check_conventions(self.forcing_conventions))
        _belts(self.Ee_values, self.e1, self.r1, self.forcing_conventions, self.kelvin)


def fig3_study(settings: Fig3Settings, directory=None) -> Fig3Study:
    """Figure 3 of sec. 4: the full model (eq. 35) against the quasi-static stretch (eq. 58), E_v = 0.

    Parameters
    ----------
    settings : Fig3Settings
        The chapter's parameters.
    directory : path or None
        Where the curves are written as CSV (None: not written).

    Returns
    -------
    Fig3Study
    """
    if not isinstance(settings, Fig3Settings):
        raise reject("settings", repr(type(settings).__name__), "a Fig3Settings")
    s = settings
    Ee_values, e1, r1, k, quantity, kelvin = s.Ee_values, s.e1, s.r1, s.k, s.quantity, s.kelvin
    non_resonant_fraction, close_tol, gamma_max = s.non_resonant_fraction, s.close_tol, s.gamma_max
    gamma = speed_range(s.gamma_min, s.gamma_max, s.n_gamma)
    CONV = s.forcing_conventions
    SFX = suffixes(CONV)
    params = _belts(Ee_values, e1, r1, CONV, kelvin)
    r1 = params[CONV[0]][0].r1
    Ee_values = [p.Ee for p in params[CONV[0]]]
    g = {}
    gamma_r = float(resonance_speeds(r1, 1, k))          # Omega = omega_k (eqs. 6, 23), closed form
    m_full = float(coefficients(k, gamma_r, model="full").m2k)
    m_qs = float(coefficients(k, gamma_r, model="quasi-static").m2k)
    g.update({"fig3_gamma_r": gamma_r, "fig3_m2k_full": m_full, "fig3_m2k_qs": m_qs, "fig3_m2k_ratio": m_full / m_qs})
    curves = {}
    for conv in CONV:
        for p in params[conv]:
            for model in ("full", "quasi-static"):
                c = response(p, gamma, k=k, model=model)
                curves[(conv, p.Ee, model)] = c
                if directory is not None:
                    c.to_csv(_path(directory, f"fig3_Ee{p.Ee:g}_{model}{SFX[conv]}.csv"))

    mu = detuning(curves[(CONV[0], Ee_values[0], "full")])        # Omega - omega_k, eq. (36): not forcing-dependent
    non_res = np.abs(mu) > non_resonant_fraction * omega(k, gamma)
    summary, all_rows = {}, {}
    for conv in CONV:
        x = SFX[conv]
        rows = []
        for Ee in Ee_values:
            full, qs = curves[(conv, Ee, "full")], curves[(conv, Ee, "quasi-static")]
            af, aq = response_values(full, quantity), response_values(qs, quantity)
            single = non_res & (full.n_roots == 1) & (qs.n_roots == 1)
            d_non_res = float(np.max(np.abs(af[single, 0] / aq[single, 0] - 1.0))) if single.any() else float("nan")
            top_ratio = float(np.nanmax(af[-1]) / np.nanmax(aq[-1]))
            fold_full = [f.gamma for f in folds(full)]
            fold_qs = [f.gamma for f in folds(qs)]
            rows.append((Ee, d_non_res, top_ratio, fold_full, fold_qs))
            tag = f"{Ee:g}"
            g[f"fig3_nonres_diff_{tag}{x}"] = 100 * d_non_res
            g[f"fig3_top_ratio_{tag}{x}"] = top_ratio
            g[f"fig3_fold_full_{tag}{x}"] = float(fold_full[0]) if fold_full else float("nan")
            g[f"fig3_fold_qs_{tag}{x}"] = float(fold_qs[0]) if fold_qs else float("nan")
        all_rows[conv] = rows
        nonres_max = max(r[1] for r in rows)
        top_min, top_max = min(r[2] for r in rows), max(r[2] for r in rows)
        close = verdict(1.0 + nonres_max, 1.0, close_tol)                       # close off resonance
        apart = [verdict(r[2], 1.0, close_tol) for r in rows]                   # different at the end of the range
        summary[conv] = dict(close=close, apart="differs" if all(a == "differs" for a in apart) else "agrees",
                             direction="overestimates" if top_max < 1.0 else "underestimates" if top_min > 1.0 else
                             "neither over- nor underestimates")
        g[f"fig3_nonres_diff_max{x}"] = float(100 * nonres_max)
        g[f"fig3_fold_full_first{x}"] = float(rows[0][3][0]) if rows[0][3] else float("nan")
        g[f"fig3_fold_qs_first{x}"] = float(rows[0][4][0]) if rows[0][4] else float("nan")
        g[f"fig3_top_ratio_min{x}"] = float(top_min)
        g[f"fig3_top_ratio_max{x}"] = float(top_max)
        g[f"fig3_close_word{x}"] = summary[conv]["close"]
        g[f"fig3_apart_word{x}"] = summary[conv]["apart"]
        g[f"fig3_verdict{x}"] = ("reproduced" if (summary[conv]["close"], summary[conv]["apart"]) == ("agrees",
                                                                                                       "differs")
                                 else "differs")
        g[f"fig3_direction{x}"] = summary[conv]["direction"]
    g["fig3_gamma_max"] = float(gamma_max)
    g["fig3_Ee_first"] = float(Ee_values[0])
    g["fig3_close_tol_pct"] = float(100 * close_tol)
    g["fig3_non_resonant_fraction"] = float(non_resonant_fraction)
    g["fig3_larger"] = "full" if abs(m_full) > abs(m_qs) else "quasi-static"
    changed = [kw for kw in ("close", "apart", "direction") if len({summary[conv][kw] for conv in CONV}) > 1]
    g["fig3_forcing_verdicts"] = ("are the same under both forcings" if not changed else
                                  "change with the forcing (" + "; ".join(
                                      f"{kw}: " + ", ".join(f"{conv} {summary[conv][kw]}" for conv in CONV)
                                      for kw in changed) + ")")
    return Fig3Study(CONV, params, gamma, k, curves, all_rows, g)
