"""The paper's closed forms exactly as printed (eqs. 33-35, 45, 52-63), for comparison only.

Nothing in the solvers uses these; :mod:`beltvib.studies.errata` and the tests compare them with the
derived forms in :mod:`beltvib.theory.coefficients` and :mod:`beltvib.theory.response`.
"""
from __future__ import annotations

import numpy as np

from .parameters import check_gamma, check_mode_number, check_nonnegative

__all__ = ["m_k", "g_k", "m2k_full", "m2k_quasi_static", "C_full", "D_full", "c1_full", "c2_full", "c3_full",
           "C_quasi_static", "D_quasi_static", "c1_quasi_static", "c2_quasi_static", "c3_quasi_static",
           "theta", "P", "Q", "FIG4_REDUCTIONS_PCT", "FIG4_EV"]

#: the vibration reductions (%) section 4 states for Fig. 4 (E_e = 400), at E_v = :data:`FIG4_EV`: quoted for
#: comparison with our computations, never an output of them
FIG4_REDUCTIONS_PCT = (40.3, 55.6)
FIG4_EV = (25.0, 50.0)


def _kg(k, gamma):
    return check_mode_number(k), check_gamma(gamma)


def P(gamma):
    """3 + 2 gamma^2 + 3 gamma^4, the polynomial of eqs. (35), (52)-(56)."""
    return 3 + 2 * gamma**2 + 3 * gamma**4


def Q(k, gamma):
    """2 k^2 pi^2 gamma^2 (1 + gamma^2)^2 + sin^2(k pi gamma), the bracket of eqs. (58)-(63)."""
    return 2 * k**2 * np.pi**2 * gamma**2 * (1 + gamma**2) ** 2 + np.sin(k * np.pi * gamma) ** 2


def m_k(k, gamma):
    """Eq. (33): m_k = 1."""
    k, gamma = _kg(k, gamma)
    return np.ones_like(gamma)


def g_k(k, gamma):
    """Eq. (34): g_k = 2 k pi gamma^2."""
    k, gamma = _kg(k, gamma)
    return 2 * k * np.pi * gamma**2


def m2k_full(k, gamma):
    """Eq. (35): m_2k = -(1/4) pi^4 k^4 (3 + 2 gamma^2 + 3 gamma^4)."""
    k, gamma = _kg(k, gamma)
    return -0.25 * np.pi**4 * k**4 * P(gamma)


def C_full(k, gamma, Ev):
    """Eq. (52): C_k = -(1/16) pi^4 k^4 (1 - gamma^2) P E_v."""
    k, gamma = _kg(k, gamma)
    return -np.pi**4 * k**4 * (1 - gamma**2) * P(gamma) * check_nonnegative("Ev", Ev) / 16


def D_full(k, gamma, Ee):
    """Eq. (53): D_k = -(3/32) E_e pi^3 k^3 P."""
    k, gamma = _kg(k, gamma)
    return -3 * check_nonnegative("Ee", Ee) * np.pi**3 * k**3 * P(gamma) / 32


def c1_full(k, gamma, mu):
    """Eq. (54): c_1 = k^2 pi^2 mu^2."""
    k, gamma = _kg(k, gamma)
    return k**2 * np.pi**2 * np.asarray(mu) ** 2


def c2_full(k, gamma, Ee, mu):
    """Eq. (55): c_2 = -(3 E_e k^5 pi^5 / 16) P mu."""
    k, gamma = _kg(k, gamma)
    return -3 * check_nonnegative("Ee", Ee) * k**5 * np.pi**5 * P(gamma) * np.asarray(mu) / 16


def c3_full(k, gamma, Ee, Ev):
    """Eq. (56) as printed: both terms carry E_e^2."""
    k, gamma = _kg(k, gamma)
    Ee = check_nonnegative("Ee", Ee)
    check_nonnegative("Ev", Ev)  # printed (56) does not use E_v at all
    return (9 * Ee**2 * k**8 * np.pi**8 * P(gamma) ** 2 / 1024
            + Ee**2 * k**10 * np.pi**10 * (1 - gamma**2) ** 2 * P(gamma) ** 2 / 256)


def m2k_quasi_static(k, gamma):
    """Eq. (58): m_2k = -(k^2 pi^2 / (6 gamma^2)) Q (singular-looking at gamma = 0; use gamma > 0)."""
    k, gamma = _kg(k, gamma)
    return -k**2 * np.pi**2 * Q(k, gamma) / (6 * gamma**2)


def C_quasi_static(k, gamma, Ee):
    """Eq. (59) as printed (with E_e)."""
    k, gamma = _kg(k, gamma)
    return -check_nonnegative("Ee", Ee) * np.pi**2 * k**2 * (1 - gamma**2) * Q(k, gamma) / (24 * gamma**2)


def D_quasi_static(k, gamma, Ee):
    """Eq. (60)."""
    k, gamma = _kg(k, gamma)
    return -check_nonnegative("Ee", Ee) * np.pi * k * Q(k, gamma) / (16 * gamma**2)


def c1_quasi_static(k, gamma, mu):
    """Eq. (61): c_1 = k^2 pi^2 mu^2."""
    return c1_full(k, gamma, mu)


def c2_quasi_static(k, gamma, Ee, mu):
    """Eq. (62) as printed (no 1 / gamma^2)."""
    k, gamma = _kg(k, gamma)
    return -check_nonnegative("Ee", Ee) * k**3 * np.pi**3 * Q(k, gamma) * np.asarray(mu) / 8


def c3_quasi_static(k, gamma, Ee, Ev):
    """Eq. (63)."""
    k, gamma = _kg(k, gamma)
    Ee, Ev = check_nonnegative("Ee", Ee), check_nonnegative("Ev", Ev)
    w = k * np.pi * (1 - gamma**2)
    return (9 * Ee**2 + 4 * w**2 * Ev**2) * k**4 * np.pi**4 * Q(k, gamma) ** 2 / (2304 * gamma**4)


def theta(f, C, D):
    """Eq. (45) as printed: tan^-1((C Re f - (1 + D) Im f) / ((1 + D) Re f + C Im f))."""
    f = np.asarray(f)
    return np.arctan((C * f.real - (1 + D) * f.imag) / ((1 + D) * f.real + C * f.imag))
