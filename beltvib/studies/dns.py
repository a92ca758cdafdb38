"""The ``validation_dns`` chapter's study: DNS sweeps of the Galerkin model against first-order multiple scales.

:class:`DnsSettings` holds (and checks) the chapter's parameters; :func:`dns_study` computes everything of one
forcing convention (sweeps, comparison rows, tables, glued values) into a :class:`DnsStudy`;
:func:`projection_check` and :func:`viscous_ratio` are the forcing-free checks of the quasi-static viscous term;
:func:`resonance_rows` lists the resonances p Omega = omega_n in the range; :func:`forcing_verdicts` says which
verdict words change with the forcing.  The figures and the files are :mod:`beltvib.figures.dns`.

The read-outs are those of :mod:`beltvib.studies.validation` and :mod:`beltvib.numerics.readout`; a jump of a
sweep is a speed bracket ``(lo, hi)`` (numbers, :func:`~beltvib.studies.validation.jump_bracket`), written as
text "0.2400-0.2425" only in the files and the glued words (:func:`~beltvib.studies.validation.bracket_text`).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..model.excitation import excitation_frequency, forcing_shape
from ..model.modes import gauss_legendre, mode_shape, omega
from ..model.parameters import (BeltParameters, reject, check_choice, check_conventions, check_gamma,
                                check_mode_number, check_nonnegative, check_positive)
from ..model.problem import BeltProblem
from ..numerics import readout
from ..numerics.readout import response_values, verdict, worst_verdict
from ..solvers.galerkin import GalerkinModel, sine_basis
from ..solvers.simulate import ShootingOptions, steady_state, sweep
from ..theory.bvp import direct_response, modal_coordinate, signed_mode
from ..theory.coefficients import coefficients
from ..theory.response import response
from .analysis import resonance_speeds
from .validation import (bracket_text, comparison_row, failed_near_jumps, fold_speeds, jump_bracket,
                         located_sweep_peak, markdown_table, matched_ratio, multiple_scales_values, speed_grid,
                         stable_peak, sweep_jump, sweep_pair, sweep_peak)

__all__ = ["DnsSettings", "DnsStudy", "dns_study", "QS_PROJECTION_TOL", "projection_word", "comparison_tables",
           "error_table_rows", "resonance_rows", "projection_check", "viscous_ratio", "forcing_verdicts",
           "qs_winner", "shrink_word", "fold_distance", "VERDICT_CLAIMS"]

#: the verdicts of the page whose words :func:`forcing_verdicts` compares across the forcings: claim -> glue key
VERDICT_CLAIMS = {"peak, Eᵥ = {0}": "verdict_peak_{0}", "peak, Eᵥ = {1}": "verdict_peak_{1}",
                  "lower fold": "verdict_lower_fold", "upper fold": "verdict_upper_fold",
                  "quasi-static projection": "qs_winner", "peak error with the forcing shrunk": "small_err_word"}

_SPAN_NAMES = ("fold_spans", "qs_spans", "zoom_spans", "total_slope_spans")


@dataclass(frozen=True)
class DnsSettings:
    """The parameters of the ``validation_dns`` chapter (its parameters cell), checked on construction.

    Each ``*_spans`` is a dict {forcing convention: [lo, hi]} with 0 < lo < hi < 1 for each of
    ``forcing_conventions``; ``Ev_values`` are exactly two values (the panels); steps, tolerances and
    h_omega values are positive, ``peak_tol`` and ``fold_tol`` floats in (0, 0.1).  ``ValueError`` names the
    parameter, its value and the allowed range.
    """
    Ee: float
    Ev_values: list
    e1: float | None
    r1: float | None
    forcing_conventions: list
    n_modes: int
    h_omega: float
    gamma_min: float
    gamma_max: float
    gamma_step: float
    fold_spans: dict
    fold_step: float
    refine: int
    n_gamma_theory: int
    quasi_static_Ev: list
    qs_spans: dict
    forcing_scale: float
    zoom_spans: dict
    zoom_step: float
    convergence_modes: list
    convergence_gammas: list
    h_omega_fine: float
    off_resonance_gammas: list
    approach_span: list
    harmonic_orders: list
    max_mode_listed: int
    total_slope_spans: dict
    kelvin: str
    peak_tol: float
    fold_tol: float
    base: BeltParameters = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        check_nonnegative("Ee", self.Ee)
        check_nonnegative("Ev_values", self.Ev_values)
        check_nonnegative("quasi_static_Ev", self.quasi_static_Ev)
        fcs = self.forcing_conventions
        check_conventions(fcs)
        for name in _SPAN_NAMES:
            spans = getattr(self, name)
            if not isinstance(spans, dict) or not set(fcs) <= set(spans):
                raise reject(name, repr(spans), f"a dict with a span [lo, hi] for each of {list(fcs)}")
        base = BeltParameters.paper(self.Ee, e1=self.e1, r1=self.r1, kelvin=self.kelvin)
        object.__setattr__(self, "base", base)
        object.__setattr__(self, "e1", base.e1)
        object.__setattr__(self, "r1", base.r1)
        object.__setattr__(self, "n_modes", check_mode_number(self.n_modes, "n_modes"))
        object.__setattr__(self, "convergence_modes",
                           [check_mode_number(n, "convergence_modes") for n in self.convergence_modes])
        check_gamma([self.gamma_min, self.gamma_max], "gamma_min/gamma_max")
        for name in _SPAN_NAMES:
            check_gamma([g for fc in fcs for g in getattr(self, name)[fc]], name)
        for name in ("convergence_gammas", "off_resonance_gammas", "approach_span"):
            check_gamma(getattr(self, name), name)
        spans = {"gamma_min/gamma_max": (self.gamma_min, self.gamma_max),
                 **{f"{name}[{fc}]": getattr(self, name)[fc] for name in _SPAN_NAMES for fc in fcs}}
        for name, (lo, hi) in spans.items():
            if not 0 < lo < hi:
                raise reject(name, repr((lo, hi)), "0 < lo < hi < 1")
        for name in ("gamma_step", "fold_step", "zoom_step", "forcing_scale", "h_omega", "h_omega_fine"):
            check_positive(name, getattr(self, name))
        for name in ("peak_tol", "fold_tol"):
            value = getattr(self, name)
            if not (isinstance(value, float) and 0 < value < 0.1):
                raise reject(name, repr(value), f"0 < {name} < 0.1")
        if not len(self.Ev_values) == 2:
            raise reject("Ev_values", repr(self.Ev_values), "two values (the panels of the figure)")


@dataclass(frozen=True)
class DnsStudy:
    """Everything of one forcing convention: ``glue`` (the page's values, keys without the forcing's suffix),
    ``files`` {file name without suffix: a ResponseCurve/SweepResult (its ``to_csv``), ``("rows", rows,
    float_format)``, ``("columns", columns, float_format, nonfinite)`` or ``("text", markdown)``} and ``data``
    (the results the figures draw)."""
    forcing: str
    glue: dict
    files: dict
    data: dict

    @property
    def suffix(self) -> str:
        """"" for the derived forcing, "_printed" for the printed one (glue keys and file names)."""
        return "" if self.forcing == "derived" else f"_{self.forcing}"


_JUMP_KEYS = ("DNS jump down (up sweep)", "DNS jump up (down sweep)")


def error_table_rows(rows):
    """The comparison rows with their jump brackets as text (:func:`bracket_text`), as the files hold them."""
    return [{k: bracket_text(v) if k in _JUMP_KEYS else v for k, v in r.items()} for r in rows]


def comparison_tables(rows, fmt, off: bool = True) -> str:
    """The comparison rows as Markdown tables of at most 9 columns, one number per cell: peaks; jumps (each
    bracket in two columns) and folds; the errors off resonance (``off=True``)."""
    if not isinstance(rows, list) or not rows:
        raise reject("rows", repr(rows)[:60], "a non-empty list of comparison rows")

    def ends(b):
        t = bracket_text(b)
        return (f"{b[0]:.4f}", f"{b[1]:.4f}") if t[0].isdigit() else (t, "-")
    peaks = [{k: r[k] for k in ("case", "DNS peak", "at gamma", "MS peak", "MS at gamma", "peak error")} for r in rows]
    jumps = []
    for r in rows:
        (d0, d1), (u0, u1) = ends(r[_JUMP_KEYS[0]]), ends(r[_JUMP_KEYS[1]])
        jumps.append({"case": r["case"], "up sweep jumps down after": d0, "before": d1,
                      "MS upper fold": r["MS upper fold"], "down sweep jumps up after": u1, "before ": u0,
                      "MS lower fold": r["MS lower fold"]})
    tables = [peaks, jumps]
    if off:
        tables.append([{k: v for k, v in r.items() if k == "case" or k.startswith("error at")} for r in rows])
    return "\n\n".join(markdown_table(t, fmt) for t in tables)


def resonance_rows(r1, gamma_min, gamma_max, orders, max_mode):
    """The resonances p Omega = omega_n (closed form, eqs. 6 and 23) inside (gamma_min, gamma_max), for p in
    ``orders`` and n = 1..max_mode, as rows {"p", "mode n", "speed gamma where p Omega = omega_n"}."""
    check_positive("r1", r1)
    check_gamma([gamma_min, gamma_max], "gamma_min/gamma_max")
    max_mode = check_mode_number(max_mode, "max_mode")
    return [{"p": p, "mode n": n, "speed gamma where p Omega = omega_n": float(resonance_speeds(r1, p, n))}
            for p in orders for n in range(1, max_mode + 1)
            if max(gamma_min, 1e-6) < resonance_speeds(r1, p, n) < gamma_max]


def fold_distance(brackets, folds):
    """The largest distance in gamma from a fold to the farther end of its jump bracket, over the pairs with a
    jump (nan if none); brackets (lo, hi) of :func:`jump_bracket`, folds the matching multiple-scales speeds."""
    d = [max(abs(b[0] - f), abs(b[1] - f)) for b, f in zip(brackets, folds) if b is not None and np.isfinite(b[0])]
    return float(max(d)) if d else float("nan")


def qs_winner(r_dns, r_ms):
    """"derived" if at every E_v the DNS ratio of the two quasi-static PDEs' peaks (averaged / mimic) lies closer
    to the derived projection's predicted ratio than to 1 (no difference), else "paper's"."""
    r_dns, r_ms = np.asarray(r_dns, float), np.asarray(r_ms, float)
    if r_dns.shape != r_ms.shape or r_dns.size == 0 or not np.all(np.isfinite(r_dns) & np.isfinite(r_ms)):
        raise reject("r_dns/r_ms", f"shapes {r_dns.shape}/{r_ms.shape}", "finite arrays of the same non-empty shape")
    return "derived" if bool(np.all(np.abs(r_dns - r_ms) < np.abs(r_dns - 1))) else "paper's"


def shrink_word(small_error, full_error) -> str:
    """"shrinks" if the peak error with the forcing shrunk is smaller in size than at full forcing, else "grows"."""
    if not (np.isfinite(small_error) and np.isfinite(full_error)):
        raise reject("small_error/full_error", repr((small_error, full_error)), "finite numbers")
    return "shrinks" if abs(small_error) < abs(full_error) else "grows"


def forcing_verdicts(glued: dict, conventions, Ev_values) -> tuple[int, str]:
    """(number of verdicts, sentence): which verdict words of the page (:data:`VERDICT_CLAIMS`) differ between
    the forcings; ``glued`` holds every forcing's values with the suffixed keys."""
    if isinstance(conventions, str) or not conventions:
        raise reject("conventions", repr(conventions), "a non-empty list of forcing conventions")
    sfx = {fc: "" if fc == "derived" else f"_{fc}" for fc in conventions}
    claims = {c.format(*(f"{Ev:g}" for Ev in Ev_values)): key.format(*(f"{Ev:g}" for Ev in Ev_values))
              for c, key in VERDICT_CLAIMS.items()}
    missing = [key + sfx[fc] for key in claims.values() for fc in conventions if key + sfx[fc] not in glued]
    if missing:
        raise reject("glued", f"a dict without {missing[0]!r}", "the glued values of every forcing")
    changed = [c for c, key in claims.items() if len({glued[key + sfx[fc]] for fc in conventions}) > 1]
    if not changed:
        return len(claims), "none changes with the forcing: it moves the numbers, not the verdicts"
    return len(claims), f"{len(changed)} change with the forcing: " + "; ".join(
        f"{c} ({', '.join(f'{fc}: {glued[claims[c] + sfx[fc]]}' for fc in conventions)})" for c in changed)


def projection_check(base, gamma=0.24, k=1, amplitude=0.01, n_modes=40, n_points=300, n_time=64) -> dict:
    """The quasi-static viscous projection by Fourier analysis in time of the Galerkin restoring force on a
    prescribed v_0 = psi_k A e^{i omega tau} + cc (no multiple scales), against both projections m_2k^v.

    Returns the glued values {"qs_proj_derived_err", "qs_proj_paper_vs_derived", "qs_proj_gamma",
    "qs_proj_paper_err"}: the relative error of the dissipative part against the derived coefficient, the
    paper's coefficient over the derived one less 1, the speed, and the error of the paper-mimic PDE against
    the paper's coefficient."""
    check_gamma(gamma)
    k = check_mode_number(k, "k")
    check_positive("amplitude", amplitude)
    xg, wg = gauss_legendre(n_points)
    cvec = (wg * mode_shape(k, gamma, xg)) @ sine_basis(n_modes, xg)      # psi_k in the sine basis
    w0 = float(omega(k, gamma))
    ts = np.arange(n_time) * 2 * np.pi / w0 / n_time
    e_t = amplitude * np.exp(1j * w0 * ts)
    proj = {}
    for visc in ("derived", "paper"):
        gm = GalerkinModel(replace(base, Ev=1.0), gamma, n_modes=n_modes, model="quasi-static", viscous=visc)
        r_t = gm.restoring_force(2 * np.real(np.outer(e_t, cvec)), 2 * np.real(np.outer(1j * w0 * e_t, cvec)))
        proj[visc] = -((np.exp(-1j * w0 * ts) @ r_t) / ts.size) @ np.conj(cvec) / amplitude**3
    co = {v: coefficients(k, gamma, model="quasi-static", viscous=v) for v in ("derived", "paper")}
    pred = {v: 2j * w0 * 1.0 * co[v].m2k_viscous for v in co}   # viscous part per unit Ev
    visc_part = {v: proj[v].imag for v in proj}                   # Im: the viscous (dissipative) part
    return {"qs_proj_derived_err": float(abs(visc_part["derived"] / pred["derived"].imag - 1)),
            "qs_proj_paper_vs_derived": float(pred["paper"].imag / pred["derived"].imag - 1),
            "qs_proj_gamma": gamma,
            "qs_proj_paper_err": float(abs(visc_part["paper"] / pred["paper"].imag - 1))}


#: relative tolerance of "the paper's coefficient is the projection": quadrature rounding (the closed forms and the
#: quadrature of the coefficients agree to about 1e-12)
QS_PROJECTION_TOL = 1e-9


def projection_word(ratio) -> str:
    """The verdict on "the paper's quasi-static viscous coefficient is the projection of the averaged law".

    The worst :func:`beltvib.numerics.readout.verdict` of each ratio m_2k^v(paper) / m_2k^v(derived)
    (:func:`viscous_ratio`) against 1 within :data:`QS_PROJECTION_TOL`: "agrees" when every speed does, else
    "differs".
    """
    ratio = np.atleast_1d(np.asarray(ratio, float))
    if ratio.ndim != 1 or ratio.size < 1 or not np.all(np.isfinite(ratio)):
        raise ValueError(f"ratio = {ratio!r} is not allowed; allowed: a non-empty 1-d array of finite numbers")
    return worst_verdict(*(verdict(float(r), 1.0, QS_PROJECTION_TOL) for r in ratio))


def viscous_ratio(gamma, k=1):
    """m_2k^v(paper) / m_2k^v(derived), the real part, at the speeds ``gamma`` (quasi-static model)."""
    gamma = check_gamma(np.atleast_1d(np.asarray(gamma, float)))
    return np.array([float(np.real(coefficients(k, float(g), model="quasi-static", viscous="paper").m2k_viscous
                                   / coefficients(k, float(g), model="quasi-static", viscous="derived").m2k_viscous))
                     for g in gamma])


def _convergence(s, conv_params, G, files):
    conv = {n: sweep(conv_params, s.convergence_gammas, n_modes=n, options=ShootingOptions(h_omega=s.h_omega),
                     refine=0)
            for n in s.convergence_modes}
    fine_dt = sweep(conv_params, s.convergence_gammas, n_modes=s.n_modes,
                    options=ShootingOptions(h_omega=s.h_omega_fine), refine=0)
    n_ref = max(s.convergence_modes)
    rows = []
    for i, g in enumerate(conv[n_ref].gamma):
        row = {"gamma": float(g)}
        for n in s.convergence_modes:
            row[f"N={n}"] = float(conv[n].midspan_amplitude[i])
        for n in s.convergence_modes[:-1]:
            row[f"rel. diff. N={n}"] = float(conv[n].midspan_amplitude[i] / conv[n_ref].midspan_amplitude[i] - 1)
        row[f"rel. diff. h_omega={s.h_omega_fine:g}"] = float(fine_dt.midspan_amplitude[i] /
                                                               conv[s.n_modes].midspan_amplitude[i] - 1)
        rows.append(row)
    files["convergence.csv"] = ("rows", rows, "%.6e")
    fmt_c = {k: ("{:.4f}" if k == "gamma" else "{:.3e}" if k.startswith("N=") else "{:+.1e}") for k in rows[0]}
    files["convergence.md"] = ("text", "\n\n".join(
        markdown_table([{k: r[k] for k in r if k == "gamma" or pick(k)} for r in rows], fmt_c)
        for pick in (lambda k: k.startswith("N="), lambda k: k.startswith("rel."))) + "\n")
    all_converged = all(bool(r.converged.all()) for r in conv.values()) and bool(fine_dt.converged.all())
    G("conv_err_N", max(abs(r[f"rel. diff. N={s.n_modes}"]) for r in rows)
      if s.n_modes in s.convergence_modes[:-1] else float("nan"))
    G("conv_err_dt", max(abs(r[f"rel. diff. h_omega={s.h_omega_fine:g}"]) for r in rows))
    G("conv_nref", n_ref)
    G("conv_all", "all" if all_converged else "not all")
    G("n_modes_used", s.n_modes)
    st = steady_state(conv_params, s.convergence_gammas[2], n_modes=s.n_modes,
                      options=ShootingOptions(h_omega=s.h_omega))
    p_in, p_out = st.power_balance      # energy: mean input power = mean dissipation at one steady state
    G("power_gamma", float(st.gamma))
    G("power_in", p_in)
    G("power_mismatch", abs(p_in - p_out) / p_in)
    G("power_floquet", st.floquet_max)


def _full_model(s, fc, belts, full, curves, G):
    """The comparison rows of the full model, the jumps against the folds, the verdict words."""
    Ev0, Ev1 = s.Ev_values
    rows = [comparison_row(f"full, E_v = {Ev:g}", belts[Ev], full[Ev], curves[Ev], s.off_resonance_gammas,
                         locate_peak=True) for Ev in s.Ev_values]
    r25, r50 = rows
    G("peak_err_25", r25["peak error"])
    G("peak_err_50", r50["peak error"])
    G("dns_peak_25", r25["DNS peak"])
    G("ms_peak_25", r25["MS peak"])
    # the largest Floquet multiplier at the end of the upper branch (the last speed before the jump down) and before
    up = full[Ev0]["up"]
    j = sweep_jump(up, "down")
    i_end = np.flatnonzero(np.isclose(up.gamma, j[0]))[0] if j else 0
    i_before = int(np.flatnonzero(up.converged[:i_end])[-2]) if j else 0
    nan = float("nan")
    G("jd_25", bracket_text(r25[_JUMP_KEYS[0]]))
    G("fl_end_25", float(up.floquet_max[i_end]) if j else nan)
    G("fl_before_25", float(up.floquet_max[i_before]) if j else nan)
    G("g_before_25", float(up.gamma[i_before]) if j else nan)
    G("g_end_25", float(up.gamma[i_end]) if j else nan)
    G("fold_hi_25", r25["MS upper fold"])
    G("ju_25", bracket_text(r25[_JUMP_KEYS[1]]))
    G("fold_lo_25", r25["MS lower fold"])
    # each jump against its multiple-scales fold: the farther end of the bracket
    lo_dist = fold_distance([r[_JUMP_KEYS[1]] for r in rows], [fold_speeds(curves[Ev])[0] for Ev in s.Ev_values])
    up_dist = fold_distance([r[_JUMP_KEYS[0]] for r in rows], [fold_speeds(curves[Ev])[1] for Ev in s.Ev_values])
    G("lower_fold_dist", lo_dist)
    for Ev, r in zip(s.Ev_values, rows):
        G(f"verdict_peak_{Ev:g}", readout.verdict(r["DNS peak"], r["MS peak"], s.peak_tol))
    G("verdict_lower_fold", readout.verdict(lo_dist, 0.0, s.fold_tol, relative=False))
    G("verdict_upper_fold", readout.verdict(up_dist, 0.0, s.fold_tol, relative=False))
    G("upper_fold_dist", up_dist)
    G("peak_tol_pct", 100 * s.peak_tol)
    G("fold_tol", s.fold_tol)
    G("jd_50", bracket_text(r50[_JUMP_KEYS[0]]))
    G("fold_hi_50", r50["MS upper fold"])
    keys_off = [k for k in r25 if k.startswith("error at")]
    G("off_err_low", r25[keys_off[0]])
    G("off_err_mid", r25[keys_off[1]])
    G("off_word", readout.worst_verdict(*(readout.verdict(r25[k], 0.0, s.peak_tol, relative=False)
                                            for k in keys_off[:2])))
    G("off_gamma_low", float(keys_off[0].split()[-1]))
    G("off_gamma_mid", float(keys_off[1].split()[-1]))
    return rows


def _off_resonance(s, fc, base, belts, full, small, small_belt, G, files, data):
    Ev0 = s.Ev_values[0]
    p_lin = replace(base, Ee=0.0)                       # the linear belt (E_e = E_v = 0)
    g_lin = full[Ev0]["up"].gamma
    lin_exact = np.array([2 * abs(direct_response(
        lambda x, g=g: forcing_shape(x, g, s.e1, s.r1, fc), float(excitation_frequency(g, s.r1)), float(g),
        [0.5])[0]) for g in g_lin])
    lin_single = np.nanmax(response_values(response(p_lin, g_lin), "midspan"), axis=1)
    lin_ratio = lin_exact / lin_single
    ratios = {Ev: matched_ratio(full[Ev]["up"], *multiple_scales_values(belts[Ev], full[Ev]["up"].gamma))
              for Ev in s.Ev_values}
    small_ratio = matched_ratio(small["up"], *multiple_scales_values(small_belt, small["up"].gamma))
    data.update(g_lin=g_lin, lin_ratio=lin_ratio, ratios=ratios, small_ratio=small_ratio)
    files["off_resonance.csv"] = ("columns", {
        "gamma": g_lin, "linear_exact_midspan": lin_exact[:len(g_lin)],
        "linear_single_mode_midspan": lin_single[:len(g_lin)],
        **{f"dns_over_ms_Ev{Ev:g}": np.asarray(ratios[Ev], float)[:len(g_lin)] for Ev in s.Ev_values}},
        "%.6e", None)
    i_low = int(np.argmin(np.abs(g_lin - s.off_resonance_gammas[0])))
    i_mid = int(np.argmin(np.abs(g_lin - s.off_resonance_gammas[1])))
    G("lin_err_low", float(lin_ratio[i_low] - 1))
    G("lin_err_mid", float(lin_ratio[i_mid] - 1))
    G("dns_err_low", float(ratios[Ev0][i_low] - 1))
    G("dns_err_mid", float(ratios[Ev0][i_mid] - 1))
    # the psi_1 coefficient of multiple scales against that of the exact solution, and what the omitted modes
    # add: psi_{-1} alone, then all of them (the exact solution)
    mc_rows = []
    for g in s.off_resonance_gammas:
        W = float(excitation_frequency(g, s.r1))
        f0 = lambda x, g=g: forcing_shape(x, g, s.e1, s.r1, fc)   # noqa: E731
        c_plus, c_minus = modal_coordinate(f0, W, g, 1), modal_coordinate(f0, W, g, -1)
        cl = response(p_lin, [g])
        j = int(np.nanargmax(cl.amplitude[0]))
        c_ms = 0.5 * cl.amplitude[0, j] * np.exp(-1j * cl.phase[0, j])       # (alpha/2) e^{-i theta}, eq. (64)
        s_p, s_m = signed_mode(1, g, [0.5])[0], signed_mode(-1, g, [0.5])[0]
        exact = abs(direct_response(f0, W, g, [0.5])[0])
        mc_rows.append({"gamma": float(g), "|c_1(MS) - c_1(exact)| / |c_1|": float(abs(c_ms - c_plus) / abs(c_plus)),
                        "single mode / exact - 1": float(abs(c_plus * s_p) / exact - 1),
                        "ψ₁ + ψ₋₁ / exact - 1": float(abs(c_plus * s_p + c_minus * s_m) / exact - 1)})
    files["off_resonance_modes.csv"] = ("rows", mc_rows, "%.6e")
    files["off_resonance_modes.md"] = ("text", markdown_table(mc_rows, {
        "gamma": "{:.2f}", "|c_1(MS) - c_1(exact)| / |c_1|": "{:.1e}", "single mode / exact - 1": "{:+.1%}",
        "ψ₁ + ψ₋₁ / exact - 1": "{:+.1%}"}) + "\n")
    G("mc_coef_err", max(r["|c_1(MS) - c_1(exact)| / |c_1|"] for r in mc_rows))
    G("mc_one_low", mc_rows[0]["single mode / exact - 1"])
    G("mc_two_low", mc_rows[0]["ψ₁ + ψ₋₁ / exact - 1"])
    G("mc_gamma_low", mc_rows[0]["gamma"])
    return ratios


def _harmonics(s, up, res_rows, G, data):
    up_ok = up.converged
    h3 = np.where(up_ok, up.midspan_harmonics[:, 2] / up.midspan_harmonics[:, 0], np.nan)
    i_pk = int(np.nanargmax(up.midspan_amplitude))
    data.update(h3=h3, i_pk=i_pk)
    G("h3_peak", float(h3[i_pk]))
    # the paper's premise: the response is the resonant mode alone; the 3:1 coupling's third harmonic against the
    # peak tolerance (a share of the first harmonic, at midspan)
    G("h3_premise_word", readout.verdict(float(h3[i_pk]), 0.0, s.peak_tol, relative=False, words="premise"))
    G("h3_gamma", float(up.gamma[i_pk]))
    G("q3_peak", float(up.modal_amplitude[i_pk, 2] / up.modal_amplitude[i_pk, 0]))
    # the superharmonic resonances 3 Omega = omega_n of odd n (even modes have a node at midspan)
    odd3 = [r["speed gamma where p Omega = omega_n"] for r in res_rows if r["p"] == 3 and r["mode n"] % 2 == 1
            and r["mode n"] > 3]
    if odd3:
        i_sh = int(np.nanargmin(np.abs(up.gamma - odd3[0])))
        G("sh_gamma", float(odd3[0]))
        G("sh_h3", float(h3[i_sh]))
        G("sh_n", int([r["mode n"] for r in res_rows if r["speed gamma where p Omega = omega_n"] == odd3[0]][0]))
    else:
        G("sh_gamma", float("nan"))
        G("sh_h3", float("nan"))
        G("sh_n", 0)


def _belt_and_slope(s, up, total, up_peak, G, files):
    ok = up.converged
    files["belt_displacement.csv"] = ("columns", {
        "gamma": up.gamma, "w_midspan_amplitude": up.midspan_amplitude,
        "V_midspan_amplitude": up.belt_midspan_amplitude, "converged": up.converged}, "%.6e", "nan")
    i_lo = int(np.argmin(np.abs(up.gamma - s.gamma_min)))
    i_pk = int(np.nanargmax(np.where(ok, up.midspan_amplitude, np.nan)))
    G("belt_g_lo", float(up.gamma[i_lo]))
    G("belt_V_lo", float(up.belt_midspan_amplitude[i_lo]))
    G("belt_w_lo", float(up.midspan_amplitude[i_lo]))
    G("belt_ratio_pk", float(up.belt_midspan_amplitude[i_pk] / up.midspan_amplitude[i_pk]))
    G("belt_g_pk", float(up.gamma[i_pk]))
    # what the dropped coupling does: peak and jump of the up sweep over the same span
    pk_w, g_w = up_peak                           # each peak at its speed, not at a grid speed (the error table's)
    pk_t, g_t = located_sweep_peak(total)[:2]
    jw, jt = (bracket_text(jump_bracket(sweep_jump(r, "down"))) for r in (up, total))
    G("ts_peak_change", pk_t / pk_w - 1)
    G("ts_jump_w", jw)
    G("ts_jump_t", jt)
    G("ts_Ev", s.Ev_values[0])
    files["total_slope.csv"] = ("rows", [{"stress from": "w_xi (paper)", "peak": pk_w, "at gamma": g_w,
                                          "jump down": jw},
                                         {"stress from": "V_xi (total)", "peak": pk_t, "at gamma": g_t,
                                          "jump down": jt}], "%.6e")


def _quasi_static(s, belts, qs, qs_curves, qs_table, approach_span, G, files):
    qs_rows = []
    for Ev, row in zip(s.quasi_static_Ev, qs_table):
        p_avg = row["DNS peak"]                                     # at the peak's speed (the error table's)
        p_mim = located_sweep_peak(qs[Ev, "paper"]["up"])[0]
        m_d, _ = stable_peak(qs_curves[Ev, "derived"])
        m_p, _ = stable_peak(qs_curves[Ev, "paper"])
        j_avg, j_mim = sweep_jump(qs[Ev, "derived"]["up"], "down"), sweep_jump(qs[Ev, "paper"]["up"], "down")
        f_d, f_p = fold_speeds(qs_curves[Ev, "derived"])[1], fold_speeds(qs_curves[Ev, "paper"])[1]
        qs_rows.append({"E_v": Ev, "DNS peak, averaged PDE": p_avg, "DNS peak, paper-mimic PDE": p_mim,
                        "MS peak, derived": m_d, "MS peak, paper": m_p,
                        "own bias, averaged PDE vs derived": p_avg / m_d - 1,
                        "own bias, mimic PDE vs paper": p_mim / m_p - 1,
                        "cross, averaged PDE vs paper": p_avg / m_p - 1, "cross, mimic PDE vs derived": p_mim / m_d - 1,
                        "peak ratio DNS (averaged / mimic)": p_avg / p_mim,
                        "peak ratio MS (derived / paper)": m_d / m_p,
                        "last resonant speed DNS averaged": j_avg[0] if j_avg else float("nan"),
                        "last resonant speed DNS mimic": j_mim[0] if j_mim else float("nan"),
                        "MS upper fold derived": f_d, "MS upper fold paper": f_p})
    files["quasi_static_peaks.csv"] = ("rows", qs_rows, "%.6e")
    fmt_qs = {k: ("{:g}" if k == "E_v" else "{:.4e}" if "peak," in k else "{:+.1%}" if k.startswith(("own", "cross"))
                  else "{:.3f}" if "ratio" in k else "{:.4f}") for k in qs_rows[0]}
    files["quasi_static_peaks.md"] = ("text", "\n\n".join(
        markdown_table([{k: r[k] for k in ["E_v", *cols]} for r in qs_rows], fmt_qs) for cols in (
            [k for k in qs_rows[0] if "peak," in k],
            [k for k in qs_rows[0] if k.startswith(("own", "cross")) or "ratio" in k],
            [k for k in qs_rows[0] if "resonant speed" in k or "upper fold" in k])) + "\n")
    r_dns = np.array([r["peak ratio DNS (averaged / mimic)"] for r in qs_rows])
    r_ms = np.array([r["peak ratio MS (derived / paper)"] for r in qs_rows])
    d_dns = np.array([r["last resonant speed DNS averaged"] - r["last resonant speed DNS mimic"] for r in qs_rows])
    d_ms = np.array([r["MS upper fold derived"] - r["MS upper fold paper"] for r in qs_rows])
    for name, arr in {"qs_rdns": r_dns - 1, "qs_rms": r_ms - 1, "qs_ddns": d_dns, "qs_dms": d_ms}.items():
        G(name + "_0", float(arr[0]))
        G(name + "_1", float(arr[-1]))
    G("qs_bias_avg", float(np.mean([r["own bias, averaged PDE vs derived"] for r in qs_rows])))
    G("qs_bias_mim", float(np.mean([r["own bias, mimic PDE vs paper"] for r in qs_rows])))
    G("qs_cross_avg", float(np.mean([r["cross, averaged PDE vs paper"] for r in qs_rows])))
    G("qs_cross_mim", float(np.mean([r["cross, mimic PDE vs derived"] for r in qs_rows])))
    G("qs_Ev0", s.quasi_static_Ev[0])
    G("qs_Ev1", s.quasi_static_Ev[-1])
    winner = qs_winner(r_dns, r_ms)
    G("qs_winner", winner)
    G("qs_verdict_sentence", "the DNS differences between the two PDEs follow the derived projection at every Eᵥ"
      if winner == "derived" else "the DNS differences between the two PDEs do not follow the derived projection "
      "at every Eᵥ: the test is inconclusive here")
    qs_up = qs[s.quasi_static_Ev[0], "derived"]["up"]
    qs_h3 = qs_up.midspan_harmonics[:, 2] / qs_up.midspan_harmonics[:, 0]
    on_branch = (qs_up.gamma > approach_span[0]) & (qs_up.gamma <= sweep_peak(qs_up)[1])
    i_h3 = int(np.flatnonzero(on_branch)[np.argmax(qs_h3[on_branch])])
    G("qs_h3_max", float(qs_h3[i_h3]))
    G("qs_h3_gamma", float(qs_up.gamma[i_h3]))


def dns_study(s: DnsSettings, forcing: str) -> DnsStudy:
    """Every computation of the ``validation_dns`` chapter that depends on the forcing convention ``forcing``.

    Parameters
    ----------
    s : DnsSettings
        The chapter's parameters.
    forcing : str
        One of ``s.forcing_conventions``.

    Returns
    -------
    DnsStudy
        The glued values, the files and the figures' data of this forcing.
    """
    if not isinstance(s, DnsSettings):
        raise reject("s", repr(type(s).__name__), "a DnsSettings")
    check_choice("forcing", forcing, tuple(s.forcing_conventions))
    glue, files, data = {}, {}, {}

    def G(key, value):
        glue[key] = value
    fc = forcing
    base = BeltParameters.paper(s.Ee, e1=s.e1, r1=s.r1, forcing_convention=fc, kelvin=s.kelvin)
    fold_span, qs_span, zoom_span, ts_span = (s.fold_spans[fc], s.qs_spans[fc], s.zoom_spans[fc],
                                              s.total_slope_spans[fc])
    Ev0 = s.Ev_values[0]
    belts = {Ev: replace(base, Ev=Ev) for Ev in [*s.Ev_values, *s.quasi_static_Ev, 1.0]}
    small_belt = replace(belts[Ev0], e1=s.e1 * s.forcing_scale)
    gamma_grid = np.unique(np.concatenate([speed_grid(s.gamma_min, s.gamma_max, s.gamma_step),
                                           speed_grid(*fold_span, s.fold_step)]))
    gamma_theory = np.linspace(s.gamma_min, s.gamma_max, s.n_gamma_theory)
    qs_grid = speed_grid(*qs_span, s.fold_step)
    zoom_grid = np.unique(np.concatenate([speed_grid(s.gamma_min, s.gamma_max, 2 * s.gamma_step),
                                          speed_grid(*zoom_span, s.zoom_step)]))
    opts = dict(n_modes=s.n_modes, options=ShootingOptions(h_omega=s.h_omega), refine=s.refine)
    res_rows = resonance_rows(s.r1, s.gamma_min, s.gamma_max, s.harmonic_orders, s.max_mode_listed)
    data.update(belts=belts, gamma_grid=gamma_grid, qs_grid=qs_grid, res_rows=res_rows, ts_span=ts_span,
                qs_span=qs_span)

    _convergence(s, belts[Ev0], G, files)

    full = {Ev: sweep_pair(belts[Ev], gamma_grid, **opts) for Ev in s.Ev_values}
    curves = {Ev: response(belts[Ev], gamma_theory) for Ev in s.Ev_values}
    for Ev in s.Ev_values:
        for d, res in full[Ev].items():
            files[f"dns_full_Ev{Ev:g}_{d}.csv"] = res
        files[f"ms_full_Ev{Ev:g}.csv"] = curves[Ev]
    data.update(full=full, curves=curves)
    table_full = _full_model(s, fc, belts, full, curves, G)
    fmt = {"DNS peak": "{:.4e}", "MS peak": "{:.4e}", "at gamma": "{:.5f}", "MS at gamma": "{:.4f}",
           "DNS peak on the grid": "{:.4e}", "at grid gamma": "{:.4f}",
           "peak error": "{:+.1%}", "MS upper fold": "{:.4f}", "MS lower fold": "{:.4f}"}
    fmt.update({k: "{:+.1%}" for k in table_full[0] if k.startswith("error at")})
    files["peaks_and_folds.md"] = ("text", comparison_tables(table_full, fmt, off=False) + "\n")

    # the same with the forcing shrunk: the resonance narrows, the linear ratio does not change
    small = sweep_pair(small_belt, zoom_grid, **opts)
    for d, res in small.items():
        files[f"dns_full_Ev{Ev0:g}_forcing{s.forcing_scale:g}_{d}.csv"] = res
    data.update(small=small)
    ratios = _off_resonance(s, fc, base, belts, full, small, small_belt, G, files, data)
    _harmonics(s, full[Ev0]["up"], res_rows, G, data)

    # shrinking the forcing: the peak and the folds
    small_curve = response(small_belt, np.linspace(*zoom_span, s.n_gamma_theory))
    small_row = comparison_row(f"full, E_v = {Ev0:g}, forcing x {s.forcing_scale:g}", small_belt, small,
                             small_curve, s.off_resonance_gammas, locate_peak=True)
    G("small_peak_err", small_row["peak error"])
    G("small_err_word", shrink_word(small_row["peak error"], table_full[0]["peak error"]))
    # by how much the error shrank, against the factor an error of the next order (alpha^2 ~ f^(2/3)) would shrink by
    G("small_err_factor", abs(table_full[0]["peak error"]) / abs(small_row["peak error"]))
    G("next_order_factor", s.forcing_scale ** (-2.0 / 3.0))
    G("small_jd", bracket_text(small_row[_JUMP_KEYS[0]]))
    G("small_fold_hi", small_row["MS upper fold"])
    G("small_dns_peak", small_row["DNS peak"])
    G("forcing_scale", s.forcing_scale)
    i_small = int(np.nanargmax(small["up"].midspan_amplitude))
    G("small_h3", float(small["up"].midspan_harmonics[i_small, 2] / small["up"].midspan_harmonics[i_small, 0]))

    # the second mode near gamma = 0.39
    curve_k2 = response(belts[Ev0], gamma_theory, k=2)
    files[f"ms_full_Ev{Ev0:g}_k2.csv"] = curve_k2
    data.update(curve_k2=curve_k2)
    up = full[Ev0]["up"]
    i39 = int(np.argmin(np.abs(up.gamma - s.off_resonance_gammas[-1])))
    G("g39", float(up.gamma[i39]))
    G("max39", float(up.max_amplitude[i39]))
    G("mid39", float(up.midspan_amplitude[i39]))
    ms1_39 = float(np.nanmax(response_values(response(belts[Ev0], [up.gamma[i39]]), "peak")))
    G("ms1_39", ms1_39)
    G("ms2_39", float(np.nanmax(response_values(response(belts[Ev0], [up.gamma[i39]], k=2), "peak"))))
    # does the single-mode (k = 1) theory capture the spatial maximum there, within the peak tolerance?
    G("mode2_word", readout.verdict(ms1_39, float(up.max_amplitude[i39]), s.peak_tol, words="capture"))

    # the belt's displacement V, and the stress from the belt's total slope
    total = sweep(BeltProblem(belts[Ev0], slope="total"), speed_grid(*ts_span, s.fold_step), direction="up", **opts)
    files[f"dns_full_Ev{Ev0:g}_total_slope_up.csv"] = total
    data.update(total=total)
    _belt_and_slope(s, up, total, (table_full[0]["DNS peak"], table_full[0]["at gamma"]), G, files)

    # the quasi-static model, both viscous projections
    qs, qs_curves = {}, {}
    for Ev in s.quasi_static_Ev:
        for visc in ("derived", "paper"):
            dirs = ("up", "down") if (Ev == s.quasi_static_Ev[0] and visc == "derived") else ("up",)
            qs[Ev, visc] = sweep_pair(BeltProblem(belts[Ev], model="quasi-static", viscous=visc), qs_grid,
                                      directions=dirs, **opts)
            qs_curves[Ev, visc] = response(belts[Ev], gamma_theory, model="quasi-static", viscous=visc)
            for d, res in qs[Ev, visc].items():
                files[f"dns_qs_{visc}_Ev{Ev:g}_{d}.csv"] = res
            files[f"ms_qs_{visc}_Ev{Ev:g}.csv"] = qs_curves[Ev, visc]
    data.update(qs=qs, qs_curves=qs_curves)
    qs_table = [comparison_row(f"quasi-static (derived), E_v = {Ev:g}", belts[Ev], qs[Ev, "derived"],
                               qs_curves[Ev, "derived"], s.off_resonance_gammas, model="quasi-static",
                               viscous="derived", locate_peak=True) for Ev in s.quasi_static_Ev]
    _quasi_static(s, belts, qs, qs_curves, qs_table, s.approach_span, G, files)
    all_rows = table_full + [small_row] + qs_table
    files["error_table.csv"] = ("rows", error_table_rows(all_rows), "%.6e")
    fmt_all = dict(fmt)
    fmt_all.update({k: "{:+.1%}" for r in all_rows for k in r if k.startswith("error at")})
    files["error_table.md"] = ("text", comparison_tables(all_rows, fmt_all) + "\n")
    data.update(rows=all_rows)

    every = [r for d in full.values() for r in d.values()] + list(small.values()) + \
        [r for d in qs.values() for r in d.values()]
    G("n_solved", sum(r.gamma.size for r in every))
    G("n_failed", sum(int((~r.converged).sum()) for r in every))
    G("n_failed_jump", failed_near_jumps(every, 2 * s.fold_step))

    # the approach to resonance: DNS / MS on the up sweep between the last off-resonance speed and the peak
    band = (up.gamma >= s.approach_span[0]) & (up.gamma <= s.approach_span[1])
    G("approach_lo", float(np.nanmin(ratios[Ev0][band] - 1)))
    G("approach_hi", float(np.nanmax(ratios[Ev0][band] - 1)))
    G("approach_g0", s.approach_span[0])
    G("approach_g1", s.approach_span[1])
    return DnsStudy(forcing=fc, glue=glue, files=files, data=data)
