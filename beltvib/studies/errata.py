"""The verdict on every numbered equation of the paper, as data (the errata chapter renders it).

Each :class:`Verdict` says what is printed, what we derive, the verdict and the evidence.  Where a
numerical comparison is possible, ``check`` computes the discrepancy between the printed form and
the derived one (relative, or in radians for phases); :func:`table` evaluates all of them, so the
errata chapter shows numbers computed at build time, never typed in.  The formulas of ``printed``,
``derived`` and ``evidence`` are TeX between ``$...$`` (no bare ``|``: ``\\lvert``/``\\rvert``), with the
abbreviations P = 3 + 2 gamma^2 + 3 gamma^4 and Q = 2 k^2 pi^2 gamma^2 (1 + gamma^2)^2 + sin^2(k pi gamma) that
the errata chapter defines; :func:`markdown_table` renders them as math.

Verdicts: ``correct``; ``typo`` (a misprint that the paper's own later results do not inherit);
``error`` (a wrong formula that changes results if used); ``vague`` (underdetermined or inconsistent
statements that force a choice); ``not checked``.
"""
from __future__ import annotations

import dataclasses
import importlib
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from ..model import printed
from ..theory.bvp import modal_weight, signed_frequency, signed_mode
from ..theory.coefficients import coefficients, forcing, operators
from ..theory.correction import denominators, f1, f2_parts, first_order_correction, h1, h2_parts, resonant_projection
from ..model.modes import gauss_legendre, inner, mode_shape, omega
from ..model.parameters import BeltParameters, check_choice
from ..theory.response import cubic_coefficients, response, slow_flow, slow_flow_coefficients

__all__ = ["Verdict", "VERDICTS", "table", "verdict_for", "KINDS", "VERDICT_CHECKS", "verdict_check", "IMPLEMENTED_BY",
           "target", "markdown_table", "verdict_counts", "HTML_COLUMNS", "MARKDOWN_COLUMNS",
           "markdown_cell"]

KINDS = ("correct", "typo", "error", "vague", "not checked")

_K = (1, 2, 3, 4, 5)
_GAMMA = np.linspace(0.0, 0.95, 39)
_GAMMA_POS = _GAMMA[1:]


def _rel(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def _max_over_k(fn):
    return max(fn(k) for k in _K)


# ---------------------------------------------------------------------------------------------------------
# checks: each returns the discrepancy printed vs derived (0 up to rounding when the verdict is "correct")

def _check_15():
    """Relative size of (15) as printed minus N from (11)-(12), for a generic smooth field (sympy)."""
    import sympy as sp

    xi, tau, Ee, Ev = sp.symbols("xi tau E_e E_v", real=True)
    v = sp.Function("v")(xi, tau)
    vx = sp.diff(v, xi)
    E = lambda expr: Ee * expr + Ev * sp.diff(expr, tau)  # noqa: E731  (Kelvin operator, eq. 12)
    n11 = E(vx**2 / 2) * sp.diff(v, xi, 2) + vx * sp.diff(E(vx**2 / 2), xi)                 # eq. (11)
    n15 = (sp.Rational(3, 2) * Ee * vx**2 * sp.diff(v, xi, 2)
           + Ee * sp.diff(vx**2 / 2, tau) * sp.diff(v, xi, 2) + vx * Ev * sp.diff(vx * sp.diff(v, xi, 2), tau))
    field = sp.sin(sp.pi * xi) * sp.cos(tau) + sp.sin(2 * sp.pi * xi) * sp.sin(3 * tau) / 3
    subs = {Ee: 400, Ev: 25}
    pts = [(0.3, 0.2), (0.6, 1.1), (0.85, 2.0)]
    diff = [float(sp.N((n15 - n11).subs(v, field).doit().subs(subs).subs({xi: a, tau: b}))) for a, b in pts]
    ref = [float(sp.N(n11.subs(v, field).doit().subs(subs).subs({xi: a, tau: b}))) for a, b in pts]
    return float(np.max(np.abs(diff)) / np.max(np.abs(ref)))


def _check_material_law():
    """Ratio - 1 of the effective damping coefficients (material / partial law) of mode 1 at the primary
    resonance Omega = omega_1 of the paper's belt (r1 = R1_PAPER), from the quadrature coefficients."""
    from ..model.resonances import resonance_speeds

    g = np.atleast_1d(resonance_speeds(BeltParameters.R1_PAPER, 1, 1))
    co = coefficients(1, g, method="quadrature")
    return float(np.max(np.abs(co.viscous_factor("material") / co.viscous_factor("partial"))) - 1.0)


def _check_24():
    """Residual of -omega^2 psi + 2 i omega gamma psi' + (gamma^2 - 1) psi'' (relative to omega^2 |psi|)."""
    xi = np.linspace(0, 1, 201)

    def one(k):
        g = _GAMMA[:, None]
        w = omega(k, g)
        r = -w**2 * mode_shape(k, g, xi) + 2j * w * g * mode_shape(k, g, xi, 1) + (g**2 - 1) * mode_shape(k, g, xi, 2)
        return float(np.max(np.abs(r)) / np.max(w**2 * np.sqrt(2)))
    return _max_over_k(one)



def _check_25_27():
    """N(v_0) sampled in time (the corrected (15)) against the harmonics of (25) with M_1k, M_2k of (26)-(27).

    v_0 = psi_k A e^{i omega T0} + cc; the e^{i omega T0} and e^{3 i omega T0} Fourier coefficients of N(v_0)
    must equal (3 E_e + 2 i omega E_v) M_2k A^2 conj(A) and (E_e + 2 i omega E_v) M_1k A^3.
    """
    Ee, Ev, gamma, A = 400.0, 25.0, 0.3, 0.01 * np.exp(0.3j)
    xi = np.linspace(0.0, 1.0, 41)[:, None]
    n_t = 16

    def one(k):
        w = float(omega(k, gamma))
        t = 2 * np.pi * np.arange(n_t) / (n_t * w)
        e = np.exp(1j * w * t)[None, :]
        p, q = mode_shape(k, gamma, xi, 1), mode_shape(k, gamma, xi, 2)
        vx, vxx = 2 * (p * A * e).real, 2 * (q * A * e).real
        vxt, vxxt = 2 * (1j * w * p * A * e).real, 2 * (1j * w * q * A * e).real
        N = 1.5 * Ee * vx**2 * vxx + Ev * vx * vxt * vxx + Ev * vx * (vxt * vxx + vx * vxxt)  # (15), corrected
        c1 = np.mean(N * np.conj(e), axis=1)
        c3 = np.mean(N * np.conj(e) ** 3, axis=1)
        M1, M2, M2v = (m[:, 0] for m in operators(k, gamma, xi))
        e1 = (3 * Ee * M2 + 2j * w * Ev * M2v) * A * A * np.conj(A)
        e3 = (Ee + 2j * w * Ev) * M1 * A**3
        return max(_rel(c1, e1), _rel(c3, e3))
    return max(one(k) for k in (1, 2, 3))


def _check_35():
    return _max_over_k(lambda k: _rel(printed.m2k_full(k, _GAMMA),
                                      coefficients(k, _GAMMA, method="quadrature").m2k.real))


def _check_58():
    return _max_over_k(lambda k: _rel(printed.m2k_quasi_static(k, _GAMMA_POS),
                                      coefficients(k, _GAMMA_POS, "quasi-static", "quadrature").m2k.real))


def _derived(k, gamma, model, Ee=400.0, Ev=25.0, mu=0.3, viscous="derived"):
    """C, D (eqs. 46-47) and c1-c3 (eqs. 49-51) as the solver computes them: the slow-flow coefficients of
    :func:`beltvib.theory.response.slow_flow_coefficients` and :func:`beltvib.theory.response.cubic_coefficients`
    (the code that draws the figures), at a fixed detuning ``mu`` so that the printed closed forms can be
    compared."""
    sf = slow_flow_coefficients(BeltParameters(Ee=Ee, Ev=Ev), gamma, k=k, model=model, viscous=viscous)
    sf = dataclasses.replace(sf, mu=np.full_like(sf.gamma, mu))
    c3, c2, c1, _ = cubic_coefficients(sf)
    return {"C": sf.C.real, "D": sf.D.real, "c1": c1.real, "c2": c2.real, "c3": c3.real}


def _check_full(name):
    def check():
        def one(k):
            d = _derived(k, _GAMMA, "full")
            p = {"C": lambda: printed.C_full(k, _GAMMA, 25.0), "D": lambda: printed.D_full(k, _GAMMA, 400.0),
                 "c1": lambda: printed.c1_full(k, _GAMMA, 0.3), "c2": lambda: printed.c2_full(k, _GAMMA, 400.0, 0.3),
                 "c3": lambda: printed.c3_full(k, _GAMMA, 400.0, 25.0)}[name]()
            return _rel(p, d[name])
        return _max_over_k(one)
    return check


def _check_qs(name, viscous="paper"):
    def check():
        def one(k):
            g = _GAMMA_POS
            d = _derived(k, g, "quasi-static", viscous=viscous)
            p = {"C": lambda: printed.C_quasi_static(k, g, 25.0), "D": lambda: printed.D_quasi_static(k, g, 400.0),
                 "c1": lambda: printed.c1_quasi_static(k, g, 0.3),
                 "c2": lambda: printed.c2_quasi_static(k, g, 400.0, 0.3),
                 "c3": lambda: printed.c3_quasi_static(k, g, 400.0, 25.0)}[name]()
            if name == "C":  # printed (59) has E_e where E_v belongs: evaluate it with E_e = E_v to isolate that
                p = printed.C_quasi_static(k, g, 25.0)
            return _rel(p, d[name])
        return _max_over_k(one)
    return check


def _check_c_qs_printed_ee():
    """(59) as printed, evaluated with E_e = 400, E_v = 25, against the derived C_k."""
    return _max_over_k(lambda k: _rel(printed.C_quasi_static(k, _GAMMA_POS, 400.0),
                                      _derived(k, _GAMMA_POS, "quasi-static", viscous="paper")["C"]))


def _check_56_with_ev():
    """(56) with its second E_e^2 replaced by E_v^2, against the derived c_3 (tests the typo hypothesis)."""
    def one(k):
        g = _GAMMA
        P = printed.P(g)
        fixed = (9 * 400.0**2 * k**8 * np.pi**8 * P**2 / 1024
                 + 25.0**2 * k**10 * np.pi**10 * (1 - g**2) ** 2 * P**2 / 256)
        return _rel(fixed, _derived(k, g, "full")["c3"])
    return _max_over_k(one)


def _check_62_with_gamma():
    """(62) divided by gamma^2, against the derived c_2."""
    return _max_over_k(lambda k: _rel(printed.c2_quasi_static(k, _GAMMA_POS, 400.0, 0.3) / _GAMMA_POS**2,
                                      _derived(k, _GAMMA_POS, "quasi-static")["c2"]))


def _check_63_derived():
    """(63) against c_3 with our quasi-static viscous projection (E_e = 400, E_v = 25)."""
    return _max_over_k(lambda k: _rel(printed.c3_quasi_static(k, _GAMMA_POS, 400.0, 25.0),
                                      _derived(k, _GAMMA_POS, "quasi-static", viscous="derived")["c3"]))


def _check_5():
    """|f_k| with eq. (5) as printed over |f_k| derived from the boundary motion (2), minus 1."""
    g = _GAMMA_POS
    return _max_over_k(lambda k: float(np.max(np.abs(forcing(k, g, convention="printed")) /
                                              np.abs(forcing(k, g, convention="derived")) - 1.0)))


def _phase_points():
    params = BeltParameters(Ee=400.0, Ev=25.0)
    gamma = np.linspace(0.12, 0.4, 57)
    curve = response(params, gamma)
    sf = slow_flow_coefficients(params, gamma)
    return params, gamma, curve, sf


def _check_45():
    """Largest phase difference (rad, mod 2 pi, up to the arctan branch) between (45) and the fixed points."""
    _, _, curve, sf = _phase_points()
    th_p = printed.theta(sf.f[:, None], sf.C[:, None], sf.D[:, None])
    d = np.angle(np.exp(1j * (th_p - curve.phase)))
    d = np.minimum(np.abs(d), np.pi - np.abs(d))  # arctan is defined modulo pi
    return float(np.nanmax(d))


def _check_42_43():
    """Largest slow-flow residual at the returned fixed points, relative to |f_k| s / 2."""
    _, _, curve, sf = _phase_points()
    a_dot, t_dot = slow_flow(sf, curve.amplitude, curve.phase)
    scale = (np.abs(sf.f) * 2 / sf.s)[:, None]
    r = np.maximum(np.abs(a_dot) / scale, np.abs(t_dot * curve.amplitude) / scale)
    return float(np.nanmax(r))


# ---------------------------------------------------------------------------------------------
# Numbers behind the verdicts on (66)-(72), computed with beltvib.theory.correction and beltvib.theory.bvp
# ---------------------------------------------------------------------------------------------

#: The checks :func:`verdict_check` knows, by label.
VERDICT_CHECKS = ("(66)-(68)", "(67)", "(71) printed", "(71) n = 3k", "(72) printed", "normalization",
                  "biorthogonality", "internal resonance", "conclusion (3)")

_VERDICT_PARAMS = dict(Ee=400.0, Ev=25.0)
_VERDICT_GAMMA = 0.23
_VERDICT_XI = np.linspace(0.0, 1.0, 101)


def _sampled_third_harmonic(k, gamma, Ee, Ev, A, n_t=16):
    """Harmonic 3 of N(v_0) from time samples, N = 3/2 Ee v'^2 v'' + Ev v' v'_t v'' + Ev v' (v' v'')_t (no algebra)."""
    w = float(omega(k, gamma))
    e = np.exp(1j * w * np.arange(n_t) * 2 * np.pi / w / n_t)[:, None]
    z1 = mode_shape(k, gamma, _VERDICT_XI, 1)[None, :] * A * e
    z2 = mode_shape(k, gamma, _VERDICT_XI, 2)[None, :] * A * e
    vx, vxt, vxx, vxxt = 2 * z1.real, 2 * (1j * w * z1).real, 2 * z2.real, 2 * (1j * w * z2).real
    n = 1.5 * Ee * vx**2 * vxx + Ev * vx * vxt * vxx + Ev * vx * (vxt * vxx + vx * vxxt)
    return (np.fft.fft(n, axis=0) / n_t)[3]


def verdict_check(label: str) -> float:
    """The number behind one verdict on (66)-(72), at E_e = 400, E_v = 25, gamma = 0.23, k = 1 (see VERDICT_CHECKS).

    "(66)-(68)": largest |<F, psi_k>| / ||F|| of the two parts of f_2 (0: (66) is solvable at omega_k);
    "(67)": relative difference of f_1 A^3 and the third harmonic of the time-sampled N(v_0);
    "(71) printed" / "(72) printed": relative difference of the printed modal sum (48 modes per sign)
    to the direct solve (the corrected sums converge to it like N^-2: tests and notebook);
    "(71) n = 3k": fraction of 10 speeds in [0, 0.9] at which a denominator of (71) (n = +-1..+-12) vanishes;
    "normalization": largest relative difference of <A phi_n, phi_n> = omega_n^2 <psi_n, psi_n> + <K psi_n, psi_n>
    (quadrature) and omega_n s_n of :func:`modal_weight`, n = +-1..+-6, gamma in {0, 0.23, 0.6};
    "biorthogonality": largest |<A phi_m, phi_n>| / sqrt(<A phi_m, phi_m> <A phi_n, phi_n>), m != n, same set;
    "internal resonance": min over gamma in [0, 0.9] of |<f_1, psi_3k>| / ||f_1|| (> 0: never orthogonal);
    "conclusion (3)": max |v_1 first harmonic| / max |v_0| at the largest stable steady state.
    """
    check_choice("label", label, VERDICT_CHECKS)
    params = BeltParameters(**_VERDICT_PARAMS)
    gamma, xi, k = _VERDICT_GAMMA, _VERDICT_XI, 1

    def rel(a, b):
        return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))

    if label == "(66)-(68)":
        nodes, weights = gauss_legendre(160)
        psi = mode_shape(k, gamma, nodes)
        return max(abs(complex(inner(part, psi, weights))) / float(np.sqrt(np.sum(np.abs(part) ** 2 * weights)))
                   for part in f2_parts(params, gamma, nodes, k))
    if label == "(67)":
        A = 0.01 * np.exp(0.4j)
        return rel(f1(params, gamma, xi, k) * A**3, _sampled_third_harmonic(k, gamma, params.Ee, params.Ev, A))
    if label in ("(71) printed", "(72) printed"):
        if label == "(71) printed":
            return rel(h1(params, gamma, xi, k, normalization="printed"), h1(params, gamma, xi, k, method="direct"))
        modal = h2_parts(params, gamma, xi, k, normalization="printed")
        direct = h2_parts(params, gamma, xi, k, method="direct")
        return max(rel(m, d) for m, d in zip(modal, direct))
    if label == "(71) n = 3k":
        speeds = np.linspace(0.0, 0.9, 10)
        return float(np.mean([np.any(denominators(k, float(g), n_modes=12).singular_h1) for g in speeds]))
    if label in ("normalization", "biorthogonality"):
        nodes, weights = gauss_legendre(200)
        idx = [n for m in range(1, 7) for n in (m, -m)]
        worst = 0.0
        for g in (0.0, 0.23, 0.6):
            psi = {n: signed_mode(n, g, nodes) for n in idx}
            kpsi = {n: (g**2 - 1.0) * signed_mode(n, g, nodes, derivative=2) for n in idx}
            om = {n: float(signed_frequency(n, g)) for n in idx}
            a = {(m, n): complex(om[m] * om[n] * inner(psi[m], psi[n], weights) + inner(kpsi[m], psi[n], weights))
                 for m in idx for n in idx}
            for m in idx:
                if label == "normalization":
                    ref = om[m] * float(modal_weight(m, g))
                    worst = max(worst, abs(a[m, m] - ref) / ref)
                else:
                    for n in idx:
                        if n != m:
                            worst = max(worst, abs(a[m, n]) / np.sqrt(abs(a[m, m]) * abs(a[n, n])))
        return float(worst)
    if label == "internal resonance":
        nodes, weights = gauss_legendre(128)
        out = []
        for g in np.linspace(0.0, 0.9, 10):
            f = f1(params, float(g), nodes, k)
            out.append(abs(resonant_projection(params, float(g), k)) / float(np.sqrt(np.sum(np.abs(f) ** 2 * weights))))
        return float(min(out))
    curve = response(params, [gamma], k=k)
    amp = np.where(curve.stable[0], curve.amplitude[0], np.nan)
    j = int(np.nanargmax(amp))
    fo = first_order_correction(params, gamma, float(curve.amplitude[0, j]), float(curve.phase[0, j]), k, xi=xi)
    return float(np.max(np.abs(fo.v1_1)) / np.max(np.abs(fo.v0)))


@dataclass(frozen=True)
class Verdict:
    """The verdict on one printed equation (or statement) of the paper."""

    equation: str
    printed: str
    derived: str
    verdict: str
    evidence: str
    check: Optional[Callable[[], float]] = None
    measure: str = "relative difference printed vs derived"
    #: where the derived form lives in the solver, "module.function" (or "module.Class.method") of beltvib
    implemented_by: str = ""

    def __post_init__(self):
        if self.verdict not in KINDS:
            raise ValueError(f"verdict = {self.verdict!r} is not allowed; allowed: one of {KINDS}")


def target(name: str):
    """The object a verdict's ``implemented_by`` names ("module.function" inside beltvib); ValueError if absent."""
    parts = name.split(".")
    try:
        obj = importlib.import_module(f"beltvib.{'.'.join(parts[:2])}")   # beltvib.<layer>.<module>
        for p in parts[2:]:
            obj = getattr(obj, p)
    except (ImportError, AttributeError):
        raise ValueError(f"implemented_by = {name!r} is not allowed; allowed: an existing beltvib module.function") \
            from None
    return obj


#: The solver's code behind each verdict (equation label -> "module.function" inside beltvib).
IMPLEMENTED_BY = {
    "(5)": "model.excitation.forcing_shape", "(6)": "model.excitation.excitation_frequency",
    "(10)": "solvers.galerkin.GalerkinModel.rhs", "(11)": "solvers.galerkin.GalerkinModel.restoring_force",
    "(12)-(14)": "model.parameters.BeltParameters", "(15)": "solvers.galerkin.GalerkinModel.restoring_force",
    "(12)-(15), moving material": "theory.coefficients.material_operators",
    "(16)-(17)": "solvers.galerkin.gyroscopic_matrix", "(18)-(21)": "theory.coefficients.coefficients",
    "(22)-(24)": "model.modes.mode_shape", "(25)-(27)": "theory.coefficients.operators",
    "(28)-(32)": "theory.coefficients.coefficients",
    "(33)": "theory.coefficients.coefficients", "(34)": "theory.coefficients.coefficients",
    "(35)": "theory.coefficients.coefficients",
    "(36)-(38)": "theory.response.slow_flow_coefficients", "(39)-(43)": "theory.response.slow_flow",
    "(44), (48)-(51)": "theory.response.cubic_coefficients", "(45)": "theory.response.steady_phase",
    "(46)-(47)": "theory.response.slow_flow_coefficients", "(52)": "theory.response.slow_flow_coefficients",
    "(53)": "theory.response.slow_flow_coefficients", "(54)": "theory.response.cubic_coefficients",
    "(55)": "theory.response.cubic_coefficients", "(56)": "theory.response.cubic_coefficients",
    "(56) with Ev^2": "theory.response.cubic_coefficients", "(57)": "theory.coefficients.operators",
    "(58)": "theory.coefficients.coefficients", "(59)": "theory.response.slow_flow_coefficients",
    "(59) with Ev": "theory.response.slow_flow_coefficients", "(60)": "theory.response.slow_flow_coefficients",
    "(61)": "theory.response.cubic_coefficients", "(62)": "theory.response.cubic_coefficients",
    "(62) with 1/gamma^2": "theory.response.cubic_coefficients", "(63)": "theory.response.cubic_coefficients",
    "(64)": "theory.correction.first_order_correction", "(65)": "theory.response.slow_flow",
    "sec. 4, Fig. 4": "model.parameters.BeltParameters.paper", "sec. 4, Fig. 2": "theory.response.response",
    "(66)": "theory.correction.f2_parts", "(67), (69)": "theory.correction.f1", "(68)": "theory.correction.f2_parts",
    "(70)": "theory.correction.first_order_correction", "(71)": "theory.correction.h1",
    "(71) corrected": "theory.bvp.modal_weight",
    "(71), n = 3k": "theory.correction.denominators", "(72)": "theory.correction.h2_parts",
    "(72) corrected": "theory.bvp.modal_response",
    "sec. 3, (28)": "theory.multimode.continuation",
    "sec. 3 end, concl. (3)": "theory.correction.first_order_correction",
}


VERDICTS: list[Verdict] = [
    Verdict("(5)", r"$F = (x - 2ir_1)\,e_1\Omega^2 e^{i\Omega t} + cc$",
            r"$f = -\tfrac{i}{2}\,e_1\Omega^2(\xi - 2ir_1)\,e^{i\Omega\tau} + cc$ for $V(1, t) = "
            r"e_1\sin\Omega t$ of (2)",
            "error",
            r"Substituting $V = w + e_1\sin(\Omega t)\,x/L$ into (1) gives the force "
            r"$e_1\Omega^2(\xi\sin\Omega\tau - 2r_1\cos\Omega\tau)$; the printed form is the force of an "
            r"end motion $2e_1\cos\Omega t$: twice the amplitude, phase shifted. Check: $\lvert "
            r"f_k^{\mathrm{printed}}\rvert / \lvert f_k^{\mathrm{derived}}\rvert - 1$. The figures' "
            "amplitudes depend on which was used; both are available (`forcing_convention`).", _check_5,
            "ratio of magnitudes minus 1"),
    Verdict("(6)", r"$\Omega = c/r_1$", r"$\Omega = \gamma/r_1$ (non-dimensional)", "correct",
            r"No slip; in the units of (10) the speed is $\gamma$ and the radius $r_1/L$."),
    Verdict("(10)", r"$v_{tt} + 2\gamma v_{xt} + (\gamma^2 - 1)\,v_{xx}$ $= N(v) + f(x, t)$",
            r"same, with $f(\xi, \tau) = FL/T$", "correct",
            r"Scaling of (9) checked by hand; the printed $f(x, t)$ should read $f(\xi, \tau)$ (notation "
            "only)."),
    Verdict("(11)", r"$N = E(v_x^2/2)\,v_{xx} + v_x\,\{E(v_x^2/2)\}_x$",
            r"$N = \partial_\xi(\sigma v_\xi)$, $\sigma = E(v_\xi^2/2)$",
            "correct", "Product rule; used as the definition by the Galerkin model."),
    Verdict("(12)-(14)", r"$E = E_e + E_v\,\partial_\tau$, $E_e = E_0A/T$, $E_v = \eta\sqrt{A/(\rho T L^2)}$", "same",
            "correct",
            r"Scaling of $E^* = E_0 + \eta\,\partial_t$ with $t = \tau\sqrt{\rho A L^2/T}$. Note: for a "
            r"moving material the Kelvin rate should be the material derivative $\partial_\tau + "
            r"\gamma\,\partial_\xi$ (Mockensturm & Guo 2005); the paper uses the partial derivative, "
            "and so does this repository by default; see the verdict '(12)-(15), moving material' (both laws: "
            "`BeltParameters.kelvin`)."),
    Verdict("(15)", r"$N = \tfrac32 E_e v_x^2 v_{xx}$ $+ E_e\,\partial_\tau(v_x^2/2)\,v_{xx}$ $+ v_x "
                    r"E_v\,\partial_\tau(v_x v_{xx})$",
            r"$N = \tfrac32 E_e v_x^2 v_{xx}$ $+ E_v\,\partial_\tau(v_x^2/2)\,v_{xx}$ $+ v_x "
            r"E_v\,\partial_\tau(v_x v_{xx})$", "typo",
            "sympy expansion of (11) with (12) for a generic field: the second term carries $E_v$, not "
            "$E_e$. Eq. (25) and all later results use the correct form. Check: relative size of the "
            "difference.",
            _check_15),
    Verdict("(12)-(15), moving material",
            r"$E = E_e + E_v\,\partial_\tau$: the strain rate at a fixed point of the span",
            r"$E = E_e + E_v(\partial_\tau + \gamma\,\partial_\xi)$, the strain rate of a material particle; (15) "
            r"gains $\gamma E_v\,\partial_\xi(v_x^2 v_{xx})$, (28) gains $2\gamma E_v m_{2k}^{g}$, "
            r"$m_{2k}^{g} = -\tfrac{i}{4}(k\pi)^5\gamma(7 + 6\gamma^2 + 3\gamma^4)$", "error",
            "For a belt moving through the span the dashpot feels the material rate (Mockensturm & Guo 2005). The "
            "new term is purely imaginary in the single-mode theory: it adds damping, no stiffness, by the factor "
            r"$\dfrac{3 + 6\gamma^2 + 7\gamma^4}{(1 - \gamma^2)(3 + 2\gamma^2 + 3\gamma^4)}$ (full model; "
            r"$(1 + \gamma^2)/(1 - \gamma^2)$ quasi-static), unbounded as $\gamma \to 1$. The conclusions on damping "
            "hold qualitatively; the reductions of Figs. 4-6 grow (material-law chapter). Check: material over "
            "partial effective damping minus 1 at the primary resonance of Fig. 4 (quadrature).",
            _check_material_law, "relative increase of the damping coefficient"),
    Verdict("(16)-(17)", r"$M = I$, $G = 2\gamma\,\partial_\xi$, $K = (\gamma^2 - 1)\,\partial_\xi^2$", "same",
            "correct",
            r"$G$ is skew-symmetric, $K = (1 - \gamma^2)(-\partial_\xi^2)$ is positive definite for "
            r"$\gamma < 1$."),
    Verdict("(18)-(21)", "multiple-scales hierarchy", "same", "correct",
            r"$\varepsilon$ is a bookkeeping device set to 1 afterwards: $E_e$ in the hundreds is not "
            "small (see validation)."),
    Verdict("(22)-(24)", r"$\omega_k = k\pi(1 - \gamma^2)$, $\psi_k = \sqrt2\sin(k\pi\xi)\,e^{ik\pi\gamma\xi}$", "same",
            "correct", "Check: residual of the eigenvalue problem, relative.", _check_24, "relative residual"),
    Verdict("(25)-(27)", r"order-$\varepsilon$ equation, $M_{1k}$, $M_{2k}$", "same", "correct",
            r"Harmonic balance of $N(v_0)$ at $e^{i\omega T_0}$ and $e^{3i\omega T_0}$ with the correct "
            r"(15): $(3E_e + 2i\omega E_v)\,M_{2k}$ and $(E_e + 2i\omega E_v)\,M_{1k}$. Check: Fourier "
            r"coefficients of $N(v_0)$ sampled in time against these, $k$ = 1..3, $\gamma$ = 0.3.", _check_25_27),
    Verdict("(28)-(32)", "solvability condition and inner products", "same", "correct",
            r"$-\omega^2M + i\omega G + K$ is self-adjoint, so orthogonality to $\psi_k$ is the "
            "solvability condition. The paper's premise 'internal resonance does not exist' is false "
            r"for this string ($\omega_n = n\omega_1$), see (71)-(72); at first order only the 1:1 "
            "condition matters."),
    Verdict("(33)", "$m_k = 1$", "1 (quadrature)", "correct", "Check against quadrature of (29).",
            lambda: _max_over_k(lambda k: _rel(printed.m_k(k, _GAMMA),
                                               coefficients(k, _GAMMA, method="quadrature").m_k.real))),
    Verdict("(34)", r"$g_k = 2k\pi\gamma^2$", r"$2k\pi\gamma^2$ (quadrature)", "correct",
            "Check against quadrature of (30).",
            lambda: _max_over_k(lambda k: _rel(printed.g_k(k, _GAMMA),
                                               coefficients(k, _GAMMA, method="quadrature").g_k.real))),
    Verdict("(35)", r"$m_{2k} = -\tfrac14\pi^4k^4(3 + 2\gamma^2 + 3\gamma^4)$", "same (sympy and quadrature)",
            "correct",
            r"Check against quadrature of (31) with (27), $k$ = 1..5, $\gamma \in [0, 0.95]$; the "
            "imaginary part vanishes.",
            _check_35),
    Verdict("(36)-(38)", "detuning and polar form", "same", "correct",
            r"$\mu = \Omega - \omega_k$ with $\varepsilon = 1$."),
    Verdict("(39)-(43)", "slow flow", "same", "correct",
            "Derived by hand; check: the slow-flow residuals at the fixed points returned by "
            "`response()` (relative).",
            _check_42_43, "relative slow-flow residual at the roots"),
    Verdict("(44), (48)-(51)", r"cubic in $\alpha^2$ and its coefficients", "same", "correct",
            r"Eliminating $\theta$ from the steady (42)-(43); tests check every root against (44) and "
            "(42)-(43)."),
    Verdict("(45)", r"$\theta = \arctan\dfrac{C\,\mathrm{Re}f - (1 + D)\,\mathrm{Im}f}{(1 + D)\,\mathrm{Re}f + "
                    r"C\,\mathrm{Im}f}$",
            r"$e^{i\theta} = -(\mu + D\alpha^2 + iC\alpha^2)\,\bar f_k/\lvert f_k\rvert$", "error",
            r"Dimensionally inconsistent: $1 + D$ must read $\mu + D\alpha^2$ and $C$ must read "
            r"$C\alpha^2$; the arctangent also loses the quadrant. Check: largest phase difference (rad, "
            r"modulo $\pi$) at $E_e$ = 400, $E_v$ = 25.",
            _check_45, r"largest phase difference, rad (mod $\pi$)"),
    Verdict("(46)-(47)", r"$C_k = \omega E_v m_{2k}/(2s)$, $D_k = 3E_e m_{2k}/(4s)$", "same", "correct",
            r"Consistent with (42)-(43) as coefficients of $\alpha^2$ (not as used in (45))."),
    Verdict("(52)", r"$C_k = -\tfrac1{16}\pi^4k^4(1 - \gamma^2)\,P\,E_v$", "from (46) with (33)-(35)", "correct",
            "Check against (46) with quadrature coefficients.", _check_full("C")),
    Verdict("(53)", r"$D_k = -\tfrac{3}{32}E_e\pi^3k^3P$", "from (47)", "correct", "Check.", _check_full("D")),
    Verdict("(54)", r"$c_1 = k^2\pi^2\mu^2$", r"from (49) with $s = 2k\pi$", "correct", "Check.", _check_full("c1")),
    Verdict("(55)", r"$c_2 = -\tfrac{3}{16}E_e k^5\pi^5P\mu$", "from (50)", "correct", "Check.", _check_full("c2")),
    Verdict("(56)", r"$c_3 = \tfrac{9}{1024}E_e^2k^8\pi^8P^2$ $+ \tfrac{1}{256}E_e^2k^{10}\pi^{10}(1 - "
                    r"\gamma^2)^2P^2$",
            "second term with $E_v^2$", "typo",
            "Check: (56) as printed against (51) at $E_e$ = 400, $E_v$ = 25 (large); with $E_v^2$ in "
            "the second term the difference vanishes (see the next row). Figs. 4-6 vary with $E_v$, so "
            "the paper computed with $E_v^2$.",
            _check_full("c3")),
    Verdict("(56) with Ev^2", "(56), second term $E_v^2$", "from (51)", "correct", "Check.", _check_56_with_ev),
    Verdict("(57)", r"$M_{2k} = \tfrac13\psi_k''\int_0^1\psi_k'\bar\psi_k'\,d\xi$ $+ "
                    r"\tfrac16\bar\psi_k''\int_0^1\psi_k'^2\,d\xi$ (quasi-static)",
            r"same for the elastic term; the viscous term is $E_v\,\partial_\tau$ of the span-averaged "
            "strain", "error",
            r"The elastic part is right. Reusing $(3E_e + 2i\omega E_v)\,M_{2k}$ for the viscous part is "
            r"not: only the second-harmonic part of $\int_0^1 v_\xi^2\,d\xi$ has a rate, so the viscous "
            r"projection is $-\tfrac12\lvert\int_0^1\psi_k'^2\,d\xi\rvert^2$, not $m_{2k}$ (our "
            "derivation; the DNS chapter tests it). Available as `viscous='paper'` or `'derived'`."),
    Verdict("(58)", r"$m_{2k} = -\dfrac{k^2\pi^2}{6\gamma^2}\bigl(2k^2\pi^2\gamma^2(1 + \gamma^2)^2$ $+ "
                    r"\sin^2(k\pi\gamma)\bigr)$",
            r"same (finite limit at $\gamma = 0$)", "correct", "Check against quadrature of (31) with (57).",
            _check_58),
    Verdict("(59)", r"$C_k = -E_e\pi^2k^2(1 - \gamma^2)\,Q/(24\gamma^2)$", "$E_v$ in place of $E_e$", "typo",
            "Check: printed with $E_e$ = 400 against the derived $C_k$ ($E_v$ = 25, the paper's viscous "
            "reuse); with $E_e$ replaced by $E_v$ it agrees (next row).", _check_c_qs_printed_ee),
    Verdict("(59) with Ev", "(59), $E_v$ in place of $E_e$", "from (46) with (58)", "correct", "Check.",
            _check_qs("C")),
    Verdict("(60)", r"$D_k = -E_e\pi kQ/(16\gamma^2)$", "from (47) with (58)", "correct", "Check.", _check_qs("D")),
    Verdict("(61)", r"$c_1 = k^2\pi^2\mu^2$", "same", "correct", "Check.", _check_qs("c1")),
    Verdict("(62)", r"$c_2 = -E_ek^3\pi^3Q\mu/8$", r"$c_2 = -E_ek^3\pi^3Q\mu/(8\gamma^2)$", "error",
            r"A factor $1/\gamma^2$ is missing (compare (60) and (63)); check: printed against (50) with "
            "(58). With the factor restored it agrees (next row).", _check_qs("c2")),
    Verdict("(62) with 1/gamma^2", r"(62) divided by $\gamma^2$", "from (50) with (58)", "correct", "Check.",
            _check_62_with_gamma),
    Verdict("(63)", r"$c_3 = \dfrac{(9E_e^2 + 4\omega^2E_v^2)\,k^4\pi^4Q^2}{2304\gamma^4}$",
            "consistent with the paper's reuse of $m_{2k}$; differs with the derived viscous projection", "error",
            "Check: (63) against $c_3$ with our viscous projection ($E_e$ = 400, $E_v$ = 25); it agrees "
            "with the paper's own (57)-treatment to rounding (tested).", _check_63_derived),
    Verdict("(64)", r"$v_0 = \psi_k\,(\alpha/2)\,e^{i(\Omega t - \theta)} + cc$", r"same ($t$ meaning $\tau$)",
            "correct",
            r"$A = (\alpha/2)\,e^{i\beta}$, $\beta = \mu T_1 - \theta$, $\omega T_0 + \mu T_1 = "
            r"\Omega\tau$."),
    Verdict("(65)", r"$A' = \bigl((3E_e + 2i\omega E_v)\,m_{2k}A^2\bar A$ $+ f\,e^{i\mu T_1}\bigr)$ "
                    r"$/\,(2i\omega m + ig)$", "same",
            "correct", "Rearranged (37)."),
    Verdict("sec. 4, Fig. 4", "'$r_1$ and $e_1$ are 0.00083 and 0.0733'",
            "$e_1$ = 0.00083, $r_1$ = 0.0733 (as for Fig. 2)",
            "vague", r"Swapped in the text; with $r_1$ = 0.00083 the resonance would lie at $\gamma \approx "
                     "0.003$."),
    Verdict("sec. 4, Fig. 4", "'In Figure 4, $E_e$ = 1' and '$E_v$ = 0.1, 25, 50'",
            "caption: $E_e$ = 400; $E_v$ = 0, 25, 50",
            "vague", "We follow the caption; both are notebook parameters."),
    Verdict("sec. 4, Fig. 2", "three values of $E_e$, not stated", "chosen in the notebook", "vague",
            "The values are a notebook parameter."),
    # ---- begin block: eqs. (66)-(72), the first-order correction (numbers: verdict_check above) ----
    Verdict("(66)", r"$L[v_1] = f_1A^3e^{3i\omega T_0} + f_2\,e^{i\omega T_0} + cc$", r"same ($\varepsilon = 1$)",
            "correct",
            r"$f_0e^{i\Omega T_0} = f_0e^{i\mu T_1}e^{i\omega T_0}$; with (65) substituted both parts of "
            r"$f_2$ are orthogonal to $\psi_k$, so (66) is solvable at $\omega_k$. Check: largest "
            r"$\lvert\langle F, \psi_k\rangle\rvert/\lVert F\rVert$ ($E_e$ = 400, $E_v$ = 25, $\gamma$ = "
            "0.23).", lambda: _correction_check("(66)-(68)"), r"relative projection on $\psi_k$"),
    Verdict("(67), (69)", r"$f_1 = M_{1k}(E_e + 2i\omega_kE_v)$, $M_{1k} = \tfrac32\psi_k'^2\psi_k''$", "same",
            "correct",
            "Check: $f_1A^3$ against the third harmonic of $N(v_0)$ sampled in time from the Kelvin law "
            "(relative).",
            lambda: _correction_check("(67)")),
    Verdict("(68)", r"$f_2 = f(\xi)\,e^{i\mu T_1}$ $+ M_{2k}(\dots)\,A^2\bar A$ $- (2i\omega\psi_k + "
                    r"G\psi_k)\,A'$", "same with $f_0$ for $f$",
            "typo", r"$f(\xi)$ must read $f_0(\xi)$ (the shape of eq. 5); otherwise correct, see (66)."),
    Verdict("(70)", r"$v_1 = h_1A^3e^{3i\omega T_0} + h_2A^2\bar A\,e^{i\omega T_0} + cc$",
            r"$v_1 = h_1A^3e^{3i\omega T_0} + h_2\,e^{i\omega T_0} + cc$, $h_2 = H_fe^{i\mu T_1} + "
            r"H_NA^2\bar A$", "typo",
            r"$h_2$ of (72) is built from $f_2$, which already contains $A^2\bar A$ and the forcing part "
            r"$f_0e^{i\mu T_1}$; the factor $A^2\bar A$ in (70) is spurious. $v_1$ is fixed only up to "
            r"free solutions $\psi_k$ (and $\psi_{3k}$)."),
    Verdict("(71)", r"$h_1 = \sum_n \dfrac{\langle f_1, \psi_n\rangle\,\psi_n}{1 - 3\omega_k/\omega_n}$",
            r"$h_1 = \sum_n \dfrac{\langle f_1, \psi_n\rangle\,\psi_n}{s_n(\omega_n - 3\omega_k)}$, $s_n "
            r"= 2\omega_nm_n + g_n = 2n\pi$", "error",
            r"State-space (Wickert-Mote) biorthogonality: $\langle A\phi_n, \phi_n\rangle = \omega_ns_n "
            r"= 2n^2\pi^2(1 - \gamma^2)$ is missing from every term; $\psi_{-n} = \bar\psi_n$, "
            r"$\omega_{-n} = -\omega_n$. Check: printed series (48 modes per sign) against the direct "
            "solve of the boundary-value problem (relative; it does not converge).",
            lambda: _correction_check("(71) printed")),
    Verdict("(71) corrected", r"normalisation $\langle A\phi_n, \phi_n\rangle = \omega_ns_n$",
            r"quadrature of $\omega_n^2\langle\psi_n, \psi_n\rangle + \langle K\psi_n, \psi_n\rangle$",
            "correct", r"Check: relative difference, $n = \pm1, \dots, \pm6$, three speeds. The corrected sums "
                       "converge to the direct solve like $N^{-2}$ (tests, first-order-correction chapter).",
            lambda: _correction_check("normalization")),
    Verdict("(71), n = 3k", r"denominator $1 - 3\omega_k/\omega_{3k}$",
            r"0 for every $\gamma$ ($\omega_n = n\omega_1$)", "error",
            r"The $n = 3k$ term divides $\langle f_1, \psi_{3k}\rangle$ $= -\tfrac34(k\pi)^4(1 + "
            r"6\gamma^2 + \gamma^4)$ $\times(E_e + 2i\omega_kE_v) \ne 0$ by zero: a secular term (3:1 "
            r"internal resonance). We remove the secular forcing as (65) does at $\omega_k$ and report "
            r"it, or solve at $3\Omega$ (detuned). Check: fraction of 10 speeds in [0, 0.9] at which a "
            r"denominator of (71) vanishes ($n = \pm1, \dots, \pm12$).", lambda: _correction_check("(71) n = 3k"),
            "fraction of speeds with a zero denominator"),
    Verdict("(72)", r"$h_2 = \sum_{n \ne k} \dfrac{\langle f_2, \psi_n\rangle\,\psi_n}{1 - \omega_k/\omega_n}$",
            r"$h_2 = \sum_{n \ne k} \dfrac{\langle f_2, \psi_n\rangle\,\psi_n}{s_n(\omega_n - "
            r"\omega_k)}$", "error",
            "Same missing normalisation as (71); excluding $n = k$ is right. Check: printed series "
            "against the direct solve, largest over the parts $H_f$, $H_N$ (relative).",
            lambda: _correction_check("(72) printed")),
    Verdict("(72) corrected", r"A-orthogonality of $\phi_n = [i\omega_n\psi_n, \psi_n]$", "quadrature", "correct",
            r"Check: largest $\lvert\langle A\phi_m, \phi_n\rangle\rvert$ ($m \ne n$) relative to the "
            r"norms, $n = \pm1, \dots, \pm6$, three speeds.",
            lambda: _correction_check("biorthogonality"), "relative off-diagonal size"),
    Verdict("sec. 3, (28)", "'for the case where internal resonance does not exist'",
            r"$\omega_{3k} = 3\omega_k$ for every $\gamma$ and $\langle f_1, \psi_{3k}\rangle \ne 0$", "error",
            "The string's spectrum is commensurate, so the premise never holds, and (28) is incomplete already "
            r"at first order: since $\omega_{3k} = 3\omega_k$, the $3\omega_k$ part $f_1A^3$ of $N(v_0)$ is secular "
            r"at $O(\varepsilon)$ (it resonates with $\psi_{3k}$; kept in $v_1$ it grows like $\lvert\langle f_1, "
            r"\psi_{3k}\rangle\rvert\,\lvert A\rvert^3\tau/s_{3k}$). A consistent first order puts $A_{3k}, A_{5k}, "
            r"\dots$ into $v_0$ with one solvability condition each, coupled to (28) through the cubic terms "
            "(multi-mode chapter, `beltvib.theory.multimode`); $M = 0$ is (28). Measured there against harmonic "
            "balance "
            "converged in $(N, H)$ and against DNS, for $E_e$ = 400, 800, 1000, $E_v$ = 25, 50 and both forcing "
            "conventions: the consistent first order closes most of the single-mode error in the upper fold (with "
            "the printed forcing at $E_v$ = 25 on the stiffer belts the single-mode upper branch does not end at all "
            "on the span), but its peak stays off by per cents and its upper fold late; the second order (37'') also "
            "puts the folds close to HB where its curve has two folds, but overshoots the peak and forms loops at "
            "light "
            "damping; neither meets the accuracy goal (peak within 1 %, folds within 0.002) in every case (the "
            "numbers: report, 'The consistent "
            "theory'). Check: min over "
            r"$\gamma \in [0, 0.9]$ of $\lvert\langle f_1, \psi_{3k}\rangle\rvert/\lVert f_1\rVert$ (full model).",
            lambda: _correction_check("internal resonance"),
            "relative size of the 3:1 projection"),
    Verdict("sec. 3 end, concl. (3)", "'spatial variations of the first order solutions are different from the linear'",
            r"true but small; the largest shape effect is the excluded $\psi_{3k}$ third harmonic", "vague",
            r"$v_1$ is not proportional to $\psi_k$, but at Fig. 4 ($E_e$ = 400, $E_v$ = 25, $\gamma$ = "
            "0.23) its first harmonic is a few per cent of $v_0$, and a many-mode discretize-first "
            r"model would contain it too; the DNS third harmonic is mostly $\psi_{3k}$ "
            r"(first-order-correction chapter). Check: $\max_\xi\lvert v_1^{(1)}\rvert/\max_\xi\lvert "
            r"v_0\rvert$.",
            lambda: _correction_check("conclusion (3)"), "relative size of the first-harmonic correction"),
    # ---- end block: eqs. (66)-(72) ----
]
VERDICTS = [dataclasses.replace(v, implemented_by=IMPLEMENTED_BY[v.equation]) for v in VERDICTS]



def _correction_check(label):
    """Numbers for the (66)-(72) block (:func:`verdict_check`)."""
    return verdict_check(label)


def verdict_for(equation: str) -> Verdict:
    """The first verdict whose equation label is ``equation`` (e.g. "(45)")."""
    for v in VERDICTS:
        if v.equation == equation:
            return v
    raise ValueError(f"equation = {equation!r} is not allowed; allowed: one of {[v.equation for v in VERDICTS]}")


def table(evaluate: bool = True) -> list[dict]:
    """Rows for the errata chapter: equation, printed, derived, verdict, evidence, discrepancy, measure,
    implemented_by (the solver's function, "beltvib.module.function")."""
    rows = []
    for v in VERDICTS:
        value = v.check() if (evaluate and v.check is not None) else None
        rows.append({"equation": v.equation, "printed": v.printed, "derived": v.derived, "verdict": v.verdict,
                     "evidence": v.evidence, "discrepancy": value, "measure": v.measure if v.check else "",
                     "implemented_by": f"beltvib.{v.implemented_by}"})
    return rows


#: Columns of the errata chapter's table, in order.
HTML_COLUMNS = ("equation", "printed", "derived", "verdict", "discrepancy", "measure", "implemented_by", "evidence")


#: How the table writes the equation labels that hold a formula (the labels themselves are keys: unchanged).
_LABEL_TEX = {"(56) with Ev^2": r"(56) with $E_v^2$", "(59) with Ev": r"(59) with $E_v$",
              "(62) with 1/gamma^2": r"(62) with $1/\gamma^2$", "(71), n = 3k": r"(71), $n = 3k$"}


def markdown_cell(text: str) -> str:
    """One cell of a Markdown table: no line breaks, and no bare ``|`` (it would split the cell): inside
    ``$...$`` it becomes ``\vert``, outside ``&#124;``."""
    parts = str(text).replace("\n", " ").split("$")
    for i, part in enumerate(parts):
        parts[i] = part.replace("|", r"\vert " if i % 2 else "&#124;")
    return "$".join(parts)


#: The columns of :func:`markdown_table`: each groups fields of :data:`HTML_COLUMNS` that are read together.
MARKDOWN_COLUMNS = ("equation, verdict", "printed; derived", "evidence; discrepancy; code")


def markdown_table(rows) -> str:
    """The errata chapter's table as MyST Markdown from :func:`table` rows, its formulas (TeX in ``$...$``)
    rendered as math: three columns (:data:`MARKDOWN_COLUMNS`) so that formulas have room, discrepancies as
    %.2e with their measure, the solver's function as code; inside a ``container`` of class ``errata``
    (the book's CSS lays it out to the column width)."""
    def row(r):
        first = f"{markdown_cell(_LABEL_TEX.get(r['equation'], r['equation']))}<br>**{r['verdict']}**"
        second = f"*Printed:* {markdown_cell(r['printed'])}<br>*Derived:* {markdown_cell(r['derived'])}"
        third = markdown_cell(r["evidence"])
        if r["discrepancy"] is not None:
            third += f"<br>*Discrepancy:* {r['discrepancy']:.2e} ({markdown_cell(r['measure'])})"
        third += f"<br>*Code:* `{r['implemented_by']}`"
        return f"| {first} | {second} | {third} |"

    lines = ["| " + " | ".join(MARKDOWN_COLUMNS) + " |", "|" + "|".join(" --- " for _ in MARKDOWN_COLUMNS) + "|"]
    lines += [row(r) for r in rows]
    return "```{container} errata\n" + "\n".join(lines) + "\n```\n"


def verdict_counts(rows) -> dict:
    """Number of rows of each kind of :data:`KINDS`."""
    return {kind: sum(r["verdict"] == kind for r in rows) for kind in KINDS}
