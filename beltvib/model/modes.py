"""Linear modes of the axially moving string (eqs. 23-24) and the quadrature grid on (0, 1)."""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from .parameters import check_finite, check_gamma, check_mode_number

__all__ = ["omega", "omega_unchecked", "mode_shape", "gauss_legendre", "inner"]


def omega(k, gamma):
    """Natural frequency omega_k = k pi (1 - gamma^2), eq. (23)."""
    return omega_unchecked(check_mode_number(k), check_gamma(gamma))


def omega_unchecked(k, gamma):
    """:func:`omega` without its input checks, for inner loops whose inputs are already validated.

    The caller guarantees what :func:`omega` checks: ``k`` a positive int, ``gamma`` a float or float array with
    0 <= gamma < 1.  Nothing is checked here (a wrong input gives a wrong number, not an error); call
    :func:`omega` anywhere else.  The checks cost far more than the formula (``benchmarks/checked_entries.py``).
    """
    return k * np.pi * ((1.0 - gamma) * (1.0 + gamma))   # factored: 1 - gamma**2 cancels as gamma -> 1


def mode_shape(k, gamma, xi, derivative: int = 0):
    """Complex eigenfunction psi_k = sqrt(2) sin(k pi xi) exp(i k pi gamma xi), eq. (24).

    ``derivative`` = 0, 1 or 2 gives psi_k, d psi_k / d xi or d^2 psi_k / d xi^2.  ``gamma`` and
    ``xi`` broadcast against each other (e.g. ``gamma[:, None]`` and ``xi[None, :]``).
    Normalised so that <psi_k, psi_k> = 1.
    """
    k = check_mode_number(k)
    gamma = check_gamma(gamma)
    xi = check_finite("xi", xi, "finite real numbers (the span is 0 <= xi <= 1)")
    if derivative not in (0, 1, 2):
        raise ValueError(f"derivative = {derivative!r} is not allowed; allowed: 0, 1 or 2")
    b = k * np.pi
    a = b * gamma
    phase = np.sqrt(2.0) * np.exp(1j * a * xi)
    s, c = np.sin(b * xi), np.cos(b * xi)
    if derivative == 0:
        return phase * s
    if derivative == 1:
        return phase * (1j * a * s + b * c)
    return phase * (-(a**2 + b**2) * s + 2j * a * b * c)


@lru_cache(maxsize=16)
def _gauss_legendre(n: int):
    x, w = np.polynomial.legendre.leggauss(n)
    x = 0.5 * (x + 1.0)
    w = 0.5 * w
    x.setflags(write=False)
    w.setflags(write=False)
    return x, w


def gauss_legendre(n: int = 96):
    """Gauss-Legendre nodes and weights on (0, 1) (read-only arrays, cached)."""
    n = check_mode_number(n, name="n")
    return _gauss_legendre(n)


def inner(u, w, weights):
    """Standard inner product <u, w> = int_0^1 u conj(w) d xi on a quadrature grid (last axis)."""
    return np.sum(u * np.conj(w) * weights, axis=-1)
