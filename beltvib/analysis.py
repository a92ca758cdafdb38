"""What the chapters compute from a solution: resonance speeds, the largest stable steady state, the
maximum-amplitude reduction of Fig. 4, the detuning, and the harmonic-balance states at given speeds.

* :func:`resonance_speeds`: the speeds where h Omega = omega_k (eqs. 6, 23), in closed form:
  h gamma / r1 = k pi (1 - gamma^2) is the quadratic k pi gamma^2 + (h / r1) gamma - k pi = 0, whose
  root in (0, 1) is gamma = 2 k pi / (h / r1 + sqrt((h / r1)^2 + 4 k^2 pi^2)) (the form without
  cancellation); vectorized over h and k.  :func:`resonance_speeds_in` lists those inside a span.
* :func:`largest_stable` and :func:`amplitude_reduction`: the largest stable amplitude alpha_k of a
  :class:`~beltvib.response.ResponseCurve` over its speed grid, and the reduction
  100 (1 - max_damped / max_reference) % the paper quotes for Fig. 4.
* :func:`detuning`: mu = Omega - omega_k (eq. 36, eps = 1) at the speeds of a curve.
* :func:`hb_states_at`: every state of a :class:`~beltvib.harmonic_balance.HarmonicBalanceCurve` at
  given speeds (Newton at exactly that speed from the interpolated coefficients of each branch).
"""
from __future__ import annotations

import warnings

import numpy as np

from .excitation import excitation_frequency
from .modes import omega
from .parameters import check_finite, check_gamma, check_positive

__all__ = ["resonance_speeds", "resonance_speeds_in", "largest_stable", "amplitude_reduction", "detuning",
           "hb_states_at"]


def _positive_integers(name, value):
    arr = np.asarray(value)
    if arr.dtype.kind not in "iuf" or arr.size == 0 or not np.all(np.isfinite(arr)) or \
            np.any(arr < 1) or np.any(arr != np.round(arr)):
        raise ValueError(f"{name} = {value!r} is not allowed; allowed: positive integers (1, 2, 3, ...)")
    return arr.astype(float)


def resonance_speeds(r1, h=1, k=1):
    """Speeds gamma in (0, 1) where h Omega = omega_k, Omega = gamma / r1 (eq. 6), omega_k = k pi (1 - gamma^2)
    (eq. 23): the root of k pi gamma^2 + (h / r1) gamma - k pi = 0.  h (harmonic) and k (mode) broadcast.

    >>> round(float(resonance_speeds(0.0733, 1, 1)), 6)
    0.219213
    """
    r1 = float(check_positive("r1", r1)) if np.ndim(r1) == 0 else check_positive("r1", r1)
    h = _positive_integers("h", h)
    k = _positive_integers("k", k)
    b = h / r1
    return 2.0 * k * np.pi / (b + np.sqrt(b * b + 4.0 * (k * np.pi) ** 2))


def resonance_speeds_in(r1, span, n_modes, harmonics):
    """Sorted distinct speeds inside the open ``span`` where h Omega = omega_k for h = 1..harmonics and
    k = 1..n_modes: the primary (h = 1) and super-harmonic (h > 1) resonances (rounded to 1e-10)."""
    lo, hi = (float(v) for v in check_gamma(span, name="span"))
    h, k = np.meshgrid(np.arange(1, int(harmonics) + 1), np.arange(1, int(n_modes) + 1), indexing="ij")
    g = resonance_speeds(r1, h, k).ravel()
    return [float(v) for v in np.unique(np.round(g[(g > lo) & (g < hi)], 10))]


def largest_stable(curve):
    """(alpha, gamma): the largest stable steady-state amplitude alpha_k of a ResponseCurve on its speed grid,
    and the speed where it is reached (the first, if several); (nan, nan) if no state is stable."""
    a = np.where(curve.stable, curve.amplitude, np.nan)
    if not np.any(np.isfinite(a)):
        return float("nan"), float("nan")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)          # all-NaN rows
        row = np.nanmax(a, axis=1)
    i = int(np.nanargmax(row))
    return float(row[i]), float(curve.gamma[i])


def amplitude_reduction(curve, reference):
    """Reduction of the largest stable amplitude of ``curve`` against ``reference``, in per cent:
    100 (1 - max curve / max reference) (the quantity of sec. 4 for Fig. 4)."""
    return 100.0 * (1.0 - largest_stable(curve)[0] / largest_stable(reference)[0])


def detuning(curve):
    """mu = Omega - omega_k (eq. 36, eps = 1) at the speeds of a ResponseCurve (its r1 and mode k)."""
    return excitation_frequency(curve.gamma, curve.params.r1) - omega(curve.k, curve.gamma)


def hb_states_at(curve, gamma):
    """Every converged harmonic-balance state of ``curve`` at the speed ``gamma``: the coefficients are
    interpolated between the bracketing points of each branch, then Newton at exactly ``gamma``
    (:func:`beltvib.harmonic_balance.periodic_state`, with the curve's model, N, H and n_time).

    Returns a list of :class:`~beltvib.harmonic_balance.PeriodicState` (branch order); a guess on which
    Newton does not converge is skipped (its warning is not shown).
    """
    from .harmonic_balance import ContinuationWarning, periodic_state

    g = float(check_finite("gamma", gamma, "a speed 0 < gamma < 1"))
    out = []
    for b in range(curve.n_branches):
        idx = np.flatnonzero(curve.branch == b)
        gs, xs = curve.gamma[idx], curve.coefficients[idx]
        for i in range(idx.size - 1):
            if (gs[i] - g) * (gs[i + 1] - g) <= 0 and gs[i] != gs[i + 1]:
                w = (g - gs[i]) / (gs[i + 1] - gs[i])
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", ContinuationWarning)
                    st = periodic_state(curve.params, g, n_modes=curve.n_modes, harmonics=curve.harmonics,
                                        model=curve.model, viscous=curve.viscous, n_time=curve.n_time,
                                        x0=xs[i] + w * (xs[i + 1] - xs[i]))
                if st.converged:
                    out.append(st)
    return out
