"""The eccentric-pulley excitation: frequency (eq. 6) and spatial shape f_0(xi) (eq. 5).

One source of truth: the multiple-scales forcing f_k, the Galerkin model and the harmonic balance
all take the force from here.  The total force is f(xi, tau) = f_0(xi) exp(i Omega tau) + cc.
"""
from __future__ import annotations

import numpy as np

from .parameters import FORCING_CONVENTIONS, check_choice, check_finite, check_gamma, check_nonnegative, check_positive

__all__ = ["excitation_frequency", "forcing_shape", "forcing_shape_unchecked", "forcing_prefactor"]


def excitation_frequency(gamma, r1):
    """Omega = gamma / r1, eq. (6) in non-dimensional form (no slip on the right pulley)."""
    gamma = check_gamma(gamma)
    r1 = check_positive("r1", r1)
    return gamma / r1


def forcing_prefactor(convention: str = "derived"):
    """Complex factor P in f_0 = P e_1 Omega^2 (xi - 2 i r_1).

    Substituting V = w + e_1 sin(Omega t) xi into (10) gives the force
    e_1 Omega^2 (xi sin(Omega tau) - 2 r_1 cos(Omega tau)) = (-i/2) e_1 Omega^2 (xi - 2 i r_1) e^{i Omega tau} + cc,
    so P = -i/2 ("derived").  Eq. (5) as printed has P = 1 ("printed"): the force of an end
    motion 2 e_1 cos(Omega t), twice the amplitude of (2).
    """
    check_choice("convention", convention, FORCING_CONVENTIONS)
    return _PREFACTOR[convention]


_PREFACTOR = {"derived": -0.5j, "printed": 1.0 + 0.0j}


def forcing_shape(xi, gamma, e1, r1, convention: str = "derived"):
    """Complex amplitude f_0(xi) of the force f = f_0(xi) e^{i Omega tau} + cc, eqs. (5)-(6)."""
    xi = check_finite("xi", xi, "finite real numbers (the span is 0 <= xi <= 1)")
    e1 = check_nonnegative("e1", e1)
    gamma = check_gamma(gamma)
    r1 = check_positive("r1", r1)
    check_choice("convention", convention, FORCING_CONVENTIONS)
    return forcing_shape_unchecked(xi, gamma, e1, r1, convention)


def forcing_shape_unchecked(xi, gamma, e1, r1, convention):
    """:func:`forcing_shape` without its input checks, for inner loops whose inputs are already validated.

    The caller guarantees what :func:`forcing_shape` checks: finite ``xi``, 0 <= ``gamma`` < 1, ``e1`` >= 0,
    ``r1`` > 0 and ``convention`` one of :data:`beltvib.model.parameters.FORCING_CONVENTIONS`.  Nothing is checked
    here; call :func:`forcing_shape` anywhere else (``benchmarks/checked_entries.py`` measures the difference).
    """
    big_omega = gamma / r1
    r1 = np.asarray(r1, dtype=float)
    return _PREFACTOR[convention] * e1 * big_omega**2 * (xi - 2j * r1)
