"""What the chapters compute from a solution: resonance speeds, the largest stable steady state, the
maximum-amplitude reduction of Fig. 4, the detuning, and the harmonic-balance states at given speeds.

* :func:`resonance_speeds`, :func:`resonance_speeds_in` (from :mod:`beltvib.model.resonances`): the speeds
  where h Omega = omega_k (eqs. 6, 23) in closed form, vectorized over h and k.
* :func:`largest_stable` and :func:`amplitude_reduction`: the largest stable amplitude alpha_k of a
  :class:`~beltvib.theory.response.ResponseCurve` (its maximum located between the grid speeds), and the reduction
  100 (1 - max_damped / max_reference) % the paper quotes for Fig. 4.
* :func:`detuning`: mu = Omega - omega_k (eq. 36, eps = 1) at the speeds of a curve.
* :func:`hb_states_at`: every state of a :class:`~beltvib.solvers.harmonic_balance.HarmonicBalanceCurve` at
  given speeds (Newton at exactly that speed from the interpolated coefficients of each branch).
"""
from __future__ import annotations

import warnings

import numpy as np

from ..model.excitation import excitation_frequency
from ..model.problem import BeltProblem
from ..solvers.harmonic_balance import BASES, ContinuationWarning, periodic_state
from ..model.modes import omega
from ..model.parameters import check_choice, check_finite
from ..model.resonances import resonance_speeds, resonance_speeds_in
from ..numerics.readout import response_peak

__all__ = ["resonance_speeds", "resonance_speeds_in", "largest_stable", "amplitude_reduction", "detuning",
           "hb_states_at"]


def largest_stable(curve, locate: bool = True):
    """(alpha, gamma): the largest stable steady-state amplitude alpha_k of a ResponseCurve, and the speed where it
    is reached; (nan, nan) if no state is stable. Located between the grid speeds where the curve allows it
    (``locate``, default), else the maximum over the grid: :func:`beltvib.numerics.readout.response_peak`."""
    if not np.any(np.asarray(curve.stable) & np.isfinite(np.asarray(curve.amplitude))):
        return float("nan"), float("nan")
    return response_peak(curve, "alpha", locate=locate)


def amplitude_reduction(curve, reference):
    """Reduction of the largest stable amplitude of ``curve`` against ``reference``, in per cent:
    100 (1 - max curve / max reference) (the quantity of sec. 4 for Fig. 4)."""
    return 100.0 * (1.0 - largest_stable(curve)[0] / largest_stable(reference)[0])


def detuning(curve):
    """mu = Omega - omega_k (eq. 36, eps = 1) at the speeds of a ResponseCurve (its r1 and mode k)."""
    return excitation_frequency(curve.gamma, curve.params.r1) - omega(curve.k, curve.gamma)


def hb_states_at(curve, gamma, *, slope=None, linear_damping=None, basis=None):
    """Every converged harmonic-balance state of ``curve`` at the speed ``gamma``: the coefficients are
    interpolated between the bracketing points of each branch, then Newton at exactly ``gamma``
    (:func:`beltvib.solvers.harmonic_balance.periodic_state`, with the curve's model, N, H and n_time).

    ``slope`` ({"w", "total"}), ``linear_damping`` (>= 0) and ``basis`` ({"odd", "full"}) are those of the
    curve (what :func:`~beltvib.solvers.harmonic_balance.continuation` was given) unless given here: a state of
    another problem than the curve's is only found when it is close to the curve's (the guess is the curve's).

    Returns a list of :class:`~beltvib.solvers.harmonic_balance.PeriodicState` (branch order); a guess on which
    Newton does not converge is skipped (its warning is not shown).
    """
    g = float(check_finite("gamma", gamma, "a speed 0 < gamma < 1"))
    slope = getattr(curve, "slope", "w") if slope is None else slope
    basis = getattr(curve, "basis", "odd") if basis is None else basis
    linear_damping = getattr(curve, "linear_damping", 0.0) if linear_damping is None else linear_damping
    problem = BeltProblem(curve.params, model=curve.model, viscous=curve.viscous, slope=slope,
                          linear_damping=linear_damping)
    check_choice("basis", basis, BASES)
    out = []
    for b in range(curve.n_branches):
        idx = np.flatnonzero(curve.branch == b)
        gs, xs = curve.gamma[idx], curve.coefficients[idx]
        for i in range(idx.size - 1):
            if (gs[i] - g) * (gs[i + 1] - g) <= 0 and gs[i] != gs[i + 1]:
                w = (g - gs[i]) / (gs[i + 1] - gs[i])
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", ContinuationWarning)
                    st = periodic_state(problem, g, n_modes=curve.n_modes, harmonics=curve.harmonics,
                                        n_time=curve.n_time, basis=basis, x0=xs[i] + w * (xs[i + 1] - xs[i]))
                if st.converged:
                    out.append(st)
    return out
