"""The undamped backbone: the multi-mode theory against harmonic balance where the expansion's ordering holds.

With E_v = 0 the large-amplitude branch of the forced belt never ends.  First-order multiple scales replaces
omega_k^2 - Omega^2 by 2 omega_k (omega_k - Omega), so on a backbone (detuning proportional to the amplitude
squared) the first order alone makes the amplitude smaller by the factor sqrt(2 / (2 + mu)), mu = (Omega -
omega_k) / omega_k the fractional detuning (:func:`linearization_error`).  That term is of second order in the
expansion, not a truncation in M, so a goal of a few per cent on the backbone is a test of the first order only
where that term is below the goal; beyond, the comparison shows how much of the error it explains.  The string's
omega_2 = 2 omega_1: for mu >= 1 the excitation has passed omega_2, a mode the resonant set k, 3k, ... leaves out.
"""
from __future__ import annotations

import numbers

import numpy as np

from ..model.modes import omega
from ..model.parameters import (BeltParameters, check_finite, check_gamma, check_mode_number, check_params,
                                check_positive)
from ..model.problem import BeltProblem
from ..solvers.harmonic_balance import periodic_state

__all__ = ["detuning_speed", "fractional_detuning", "linearization_error", "largest_goal_detuning", "follow_branch"]


def _check_mu(mu, name="mu"):
    m = np.asarray(check_finite(name, mu, "finite numbers > -1"), float)
    if np.any(m <= -1):
        raise ValueError(f"{name} = {mu!r} is not allowed; allowed: finite numbers > -1")
    return m


def fractional_detuning(gamma, r1, k: int = 1):
    """(Omega - omega_k) / omega_k at the speed ``gamma``: Omega = gamma / r1 (eq. 6), omega_k = k pi (1 - gamma^2).

    Parameters
    ----------
    gamma : float or array_like
        Transport speed, 0 <= gamma < 1.
    r1 : float
        Pulley radius / span, > 0.
    k : int
        Mode number (positive integer).
    """
    g = np.asarray(check_gamma(gamma), float)
    r1 = check_positive("r1", r1)
    k = check_mode_number(k)
    w = omega(k, g)
    return (g / r1 - w) / w


def detuning_speed(mu, r1, k: int = 1):
    """The speed gamma at which the fractional detuning (Omega - omega_k) / omega_k equals ``mu``.

    Solves k pi (1 + mu) (1 - gamma^2) = gamma / r1 for its root in (0, 1).

    Parameters
    ----------
    mu : float or array_like
        Fractional detuning, > -1.
    r1 : float
        Pulley radius / span, > 0.
    k : int
        Mode number (positive integer).

    Returns
    -------
    float or numpy.ndarray
    """
    m = _check_mu(mu)
    r1 = check_positive("r1", r1)
    k = check_mode_number(k)
    a = k * np.pi * (1.0 + m)
    g = (-1.0 / r1 + np.sqrt(1.0 / r1 ** 2 + 4.0 * a * a)) / (2.0 * a)
    return float(g) if g.ndim == 0 else g


def linearization_error(mu):
    """Relative amplitude error on a backbone from the first order's detuning 2 omega (omega - Omega) alone:
    sqrt(2 / (2 + mu)) - 1 (negative: the first order is too small).

    Parameters
    ----------
    mu : float or array_like
        Fractional detuning (Omega - omega_k) / omega_k, > -1.
    """
    m = _check_mu(mu)
    e = np.sqrt(2.0 / (2.0 + m)) - 1.0
    return float(e) if e.ndim == 0 else e


def largest_goal_detuning(goal):
    """The largest fractional detuning at which :func:`linearization_error` stays within ``goal`` (0 < goal < 1):
    mu* = 2 / (1 - goal)^2 - 2."""
    g = float(check_finite("goal", goal, "a number 0 < goal < 1"))
    if not 0 < g < 1:
        raise ValueError(f"goal = {goal!r} is not allowed; allowed: a number 0 < goal < 1")
    return 2.0 / (1.0 - g) ** 2 - 2.0


def follow_branch(params: BeltParameters, gammas, x0, n_modes: int, harmonics: int, model: str = "full",
                  max_change: float = 0.15):
    """Harmonic balance followed point by point along a branch, Newton from the previous state.

    Parameters
    ----------
    params : BeltParameters
    gammas : sequence of float
        The speeds in the order followed (at least one, each 0 <= gamma < 1); the first state starts from ``x0``.
    x0 : array_like, shape (2 H + 1, N)
        Seed coefficients at ``gammas[0]`` (e.g. :func:`beltvib.theory.multimode.sine_coefficients`).
    n_modes, harmonics : int
        The harmonic-balance level (N, H).
    model : {"full", "quasi-static"}
    max_change : float
        Largest relative change of the midspan amplitude from one speed to the next that still counts as the
        same branch (0 < max_change < 1); a larger change or a Newton failure ends the branch.

    Returns
    -------
    numpy.ndarray, shape (len(gammas),)
        The midspan amplitude max over tau |w(1/2, tau)| at each speed, NaN from where the branch was lost.
    """
    params = check_params(params)
    g = np.asarray(check_finite("gammas", gammas, "a non-empty sequence of speeds 0 <= gamma < 1"), float)
    if g.ndim != 1 or g.size == 0 or np.any((g < 0) | (g >= 1)):
        raise ValueError(f"gammas = {gammas!r} is not allowed; allowed: a non-empty sequence of speeds 0 <= gamma < 1")
    if isinstance(max_change, bool) or not isinstance(max_change, numbers.Real) or not 0 < max_change < 1:
        raise ValueError(f"max_change = {max_change!r} is not allowed; allowed: a number 0 < max_change < 1")
    out = np.full(g.size, np.nan)
    x, prev = x0, None
    for i, gi in enumerate(g):
        st = periodic_state(BeltProblem(params, model=model), float(gi), n_modes=n_modes, harmonics=harmonics, x0=x,
                            stability="none")
        a = float(st.midspan_amplitude)
        if not st.converged or (prev is not None and abs(a / prev - 1) >= max_change):
            break
        out[i], x, prev = a, st.coefficients, a
    return out
