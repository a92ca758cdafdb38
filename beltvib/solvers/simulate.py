"""Direct numerical solution of the Galerkin model: periodic steady states by shooting, speed sweeps up and down.

Off resonance the belt's only damping is the weak Kelvin term, so integrating to a steady state is hopeless; the
forced periodic orbit is solved for directly, as the fixed point of the period map (a damped chord-Newton method
with the monodromy matrix, fixed-step RK4 with h omega_max <= ``h_omega``).  The orbit's Floquet multipliers give
its stability.  Where Newton fails, or finds an unstable orbit while a stable one is sought, the state is
integrated as a physical transient and Newton tried again, so that a sweep follows the attractor as a slowly
varied experiment would (jumps at folds; the step is halved where the amplitude jumps, ``refine``).  The method is
in the book, "How the solvers work", section "Direct simulation".

Main entry points
-----------------
:func:`steady_state` -> :class:`SteadyState`
    the periodic orbit at one speed, with its Floquet multipliers and a steady-state check over ``n_check``
    further periods (``converged``).
:func:`sweep` -> :class:`SweepResult`
    steady states over increasing (``direction="up"``) or decreasing speeds, each started from the previous one.
:func:`period_map`, :func:`n_steps_for`
    one forcing period of RK4 (with the monodromy), and the step count of ``h_omega``.
"""
from __future__ import annotations

import dataclasses
import os
import sys
from dataclasses import dataclass, field

import numpy as np

from .galerkin import GalerkinModel
from .stages import rk4_period
from ..numerics.branch import BranchResult
from ..numerics.monodromy import check_h_omega, ordered_product, steps_per_period
from ..model.parameters import (BeltParameters, check_choice, check_gamma, check_mode_number, options_or_default,
                                check_positive)
from ..model.problem import BeltProblem, as_problem
from ..io.tables import write_csv

__all__ = ["ShootingOptions", "SteadyState", "SweepResult", "steady_state",
           "sweep", "period_map", "DIRECTIONS", "n_steps_for"]

DIRECTIONS = ("up", "down")
_CSV_FORMAT = "%.12e"
_N_FINE = 1024          # trigonometric interpolation points per period for amplitudes
_N_HARMONICS = 8        # harmonics of the midspan displacement reported (h = 1..8)


def n_steps_for(model: GalerkinModel, h_omega: float = 0.5) -> int:
    """RK4 steps per forcing period, :func:`beltvib.numerics.monodromy.steps_per_period` with the highest linear
    frequency of the model, omega_max = (1 - gamma^2) N pi + gamma N pi, as the rate.

    Parameters
    ----------
    model : GalerkinModel
    h_omega : float
        Step control h omega_max <= h_omega.

    Returns
    -------
    int
    """
    omega_max = (1.0 - model.gamma**2) * model.wavenumbers[-1] + model.gamma * model.wavenumbers[-1]
    return steps_per_period(model.period, omega_max, h_omega)


def _monodromy(model, stages, chord, h, chunk: int = 64):
    """The monodromy matrix from the RK4 stage states of one period, ``stages`` (n_steps, 4, 2N).

    A = [[0, I], [B]] with B = [-(K + dr/dq), -(G + D + dr/dqdot)] at every stage (the Jacobians in one batch);
    the RK4 step matrix of z' = A z, S = I + h/6 (P_1 + 2 P_2 + 2 P_3 + P_4) with P_1 = A_1 and
    P_j = A_j X_(j-1), X_1 = I + h/2 P_1, X_2 = I + h/2 P_2, X_3 = I + h P_3 (the formula of
    :func:`beltvib.numerics.monodromy.rk4_step_matrices`), where A X = [X_bottom; B X] needs only the N x 2N block B;
    then the time-ordered product (:func:`beltvib.numerics.monodromy.ordered_product`)."""
    n = model.n_modes
    n_steps = stages.shape[0]
    lin = -np.concatenate([model.stiffness, model.gyroscopic + model.damping], axis=1)    # (N, 2N)
    eye = np.eye(2 * n)
    phi = eye
    for c0 in range(0, n_steps, chunk):
        st = stages[c0:c0 + chunk]
        m = st.shape[0]
        q, v = st[..., :n].reshape(-1, n), st[..., n:].reshape(-1, n)
        ch = None
        if chord is not None:   # half steps 2s, 2s + 1, 2s + 1, 2s + 2 of the four stages
            idx = (2 * np.arange(c0, c0 + m)[:, None] + np.array([0, 1, 1, 2])).ravel()
            ch = (chord[idx, 0, 0], chord[idx, 1, 0])
        jq, jqd = model.restoring_samples(q, v, None, ch, jacobian=True)[1:]
        b = np.empty((m, 4, n, 2 * n))
        b[..., :n] = jq.reshape(m, 4, n, n)
        b[..., n:] = jqd.reshape(m, 4, n, n)
        b = lin - b
        p = np.zeros((m, 2 * n, 2 * n))                 # P_1 = A_1
        p[:, :n, n:] = np.eye(n)
        p[:, n:] = b[:, 0]
        total = p.copy()
        for j, c, w in ((1, 0.5 * h, 2.0), (2, 0.5 * h, 2.0), (3, h, 1.0)):
            x = eye + c * p                              # X_(j-1)
            p = np.concatenate([x[:, n:], b[:, j] @ x], axis=1)   # P_j = A_j X_(j-1)
            total += w * p
        phi = ordered_product(eye + (h / 6.0) * total) @ phi
    return phi


def period_map(model: GalerkinModel, y0, n_steps: int, monodromy: bool = True, store: bool = False,
               n_periods: int = 1):
    """Integrate y = (q, qdot) over ``n_periods`` forcing periods from tau = 0 with fixed-step RK4.

    Parameters
    ----------
    model : GalerkinModel
    y0 : array_like, shape (2N,)
    n_steps : int
        RK4 steps per period.
    monodromy : bool
        Also integrate the variational equations (one period only) and return dP/dy0 (2N, 2N): the RK4 step
        of the variational equation with A at the four stage states of each step (as if integrated alongside).
    store : bool
        Return the states at every step of the last period, shape (n_steps, 2N) (tau = 0 .. T - h).

    Returns
    -------
    y_end : (2N,) ; phi : (2N, 2N) or None ; samples : (n_steps, 2N) or None

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    if not isinstance(model, GalerkinModel):
        raise ValueError(f"model = {model!r} is not allowed; allowed: a GalerkinModel")
    n = model.n_modes
    y0 = np.asarray(y0, dtype=float)
    if y0.shape != (2 * n,) or not np.all(np.isfinite(y0)):
        raise ValueError(f"y0 has shape {y0.shape} or non-finite entries; allowed: finite, shape ({2 * n},)")
    n_steps = check_mode_number(n_steps, name="n_steps")
    n_periods = check_mode_number(n_periods, name="n_periods")
    if monodromy and n_periods != 1:
        raise ValueError(f"n_periods = {n_periods!r} is not allowed with monodromy=True; allowed: 1")
    h = model.period / n_steps
    # the force at every half step of one period (it is T-periodic)
    tau_half = 0.5 * h * np.arange(2 * n_steps + 1)
    force = model.external_force(tau_half)
    # the chord slope (s, s') of the moving end at the same half steps (slope "total" only, beltvib.solvers.galerkin)
    chord = None if model.slope == "w" else np.stack(model.chord_at(model.Omega * tau_half), axis=1)[:, :, None]
    arrays = model.stage_arrays(force, chord)
    if arrays is not None:          # the compiled loop (beltvib.solvers.stages)
        y, samples, stages = rk4_period(arrays, y0, n_steps, h, n_periods=n_periods, store=store,
                                        monodromy=monodromy)
    else:
        y, samples, stages = _rk4_python(model.stage_function(force, chord), y0, n_steps, h, n_periods, store,
                                         monodromy)
    phi = _monodromy(model, stages, chord, h) if monodromy else None
    return y, phi, samples


def _rk4_python(k, y0, n_steps, h, n_periods, store, monodromy):
    """The RK4 loop of :func:`period_map` over a Python stage function k(i, y) (the models without compiled stages:
    the material Kelvin law, E_e = 0, the quasi-static stretch with the belt's total slope)."""
    n2 = y0.shape[0]
    hh, h6 = 0.5 * h, h / 6.0
    y = y0.copy()
    samples = np.empty((n_steps, n2)) if store else None
    stages = np.empty((n_steps, 4, n2)) if monodromy else None
    for period in range(n_periods):
        keep = store and period == n_periods - 1
        for s in range(n_steps):
            if keep:
                samples[s] = y
            i = 2 * s
            k1 = k(i, y)
            y2 = y + hh * k1
            k2 = k(i + 1, y2)
            y3 = y + hh * k2
            k3 = k(i + 1, y3)
            y4 = y + h * k3
            k4 = k(i + 2, y4)
            if monodromy:
                stages[s, 0], stages[s, 1], stages[s, 2], stages[s, 3] = y, y2, y3, y4
            y = y + h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return y, samples, stages


def _weights(model: GalerkinModel):
    """Scale of the state vector for norms: qdot is measured in units of Omega q."""
    n = model.n_modes
    return np.concatenate([np.ones(n), np.full(n, 1.0 / model.Omega)])


def _linear_guess(model: GalerkinModel):
    qc = model.linear_response()
    return np.concatenate([2.0 * qc.real, 2.0 * np.real(1j * model.Omega * qc)])


def _fine(samples):
    """Trigonometric interpolation of T-periodic samples (n, m) to _N_FINE points per period."""
    n = samples.shape[0]
    spec = np.fft.rfft(samples, axis=0)
    return np.fft.irfft(spec, n=_N_FINE, axis=0) * (_N_FINE / n)


@dataclass(frozen=True)
class SteadyState:
    """A periodic steady state of the Galerkin model at one speed.

    Attributes
    ----------
    gamma : float
    y0 : (2N,) state (q, qdot) at tau = 0 (forcing phase 0) on the orbit
    tau, q, qdot : samples of one period, (n_steps,), (n_steps, N), (n_steps, N)
    midspan_amplitude : max_tau |v(1/2, tau)| (trigonometric interpolation in tau)
    max_amplitude : max_{xi, tau} |v(xi, tau)| (201-point xi grid)
    midspan_harmonics : (8,) amplitudes of the harmonics h Omega, h = 1..8, of v(1/2, tau)
    modal_amplitude : (N,) max_tau |q_j|
    converged : Newton converged and the period windows agree to ss_tol
    stable : all Floquet multipliers |mu| <= 1 + floquet_tol
    floquet_max : max |mu|
    residual : scaled Newton residual |P(y0) - y0| / |y0|
    window_change : max relative change of the midspan amplitude between the check windows
    newton_iterations, transient_periods : work done
    n_steps : RK4 steps per period
    """

    gamma: float
    y0: np.ndarray
    tau: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    midspan_amplitude: float
    max_amplitude: float
    midspan_harmonics: np.ndarray
    modal_amplitude: np.ndarray
    converged: bool
    stable: bool
    floquet_max: float
    residual: float
    window_change: float
    newton_iterations: int
    transient_periods: int
    n_steps: int
    model: GalerkinModel = field(repr=False)

    @property
    def belt_midspan(self):
        """The belt's displacement V(1/2, tau) = w(1/2, tau) + s(tau) / 2 at the samples ``tau`` (V = w + s(tau) xi,
        :meth:`beltvib.solvers.galerkin.GalerkinModel.chord`; w is the modal coordinates' v)."""
        return self.model.midspan(self.q) + 0.5 * self.model.chord(self.tau)[0]

    @property
    def belt_midspan_amplitude(self):
        """max_tau |V(1/2, tau)| of the belt's displacement (trigonometric interpolation in tau, as for w)."""
        return float(np.max(np.abs(_fine(self.belt_midspan[:, None])[:, 0])))

    @property
    def power_balance(self):
        """(mean input power, mean dissipated power) over the period (should agree at a steady state)."""
        m = self.model
        return float(np.mean(m.power_input(self.tau, self.qdot))), float(np.mean(m.dissipation(self.q, self.qdot)))


def _newton(model, y, n_steps, rtol, max_iter, chord=True):
    """Damped chord-Newton on P(y) - y = 0.

    The monodromy matrix is integrated at the first iterate and again whenever the residual falls by
    less than a factor 5 in a step (plain Newton then; always with ``chord=False``); other steps reuse it (a chord
    step, at a fraction of the cost).  Steps are limited to half the state norm and halved while the residual grows.
    Returns (y, phi, scaled residual, period maps done, converged); phi is the monodromy matrix at
    the last iterate where it was integrated (for Floquet multipliers it differs from the one at the
    solution by the order of the last step).
    """
    w = _weights(model)
    nrm = lambda z: float(np.linalg.norm(z * w))  # noqa: E731
    eye = np.eye(2 * model.n_modes)

    def evaluate(z, mono):
        with np.errstate(all="ignore"):
            z_end, ph, _ = period_map(model, z, n_steps, monodromy=mono)
        r = z_end - z
        rn = nrm(r) / max(nrm(z), 1e-300)
        ok = np.isfinite(rn) and (ph is None or np.all(np.isfinite(ph)))
        return (r, ph, rn) if ok else (None, None, np.inf)

    res, phi, res_norm = evaluate(y, True)
    calls = 1
    if res is None:
        return y, None, np.inf, calls, False
    for _ in range(max_iter):
        if res_norm < rtol:
            return y, phi, res_norm, calls, True
        try:
            dy = np.linalg.solve(phi - eye, -res)
        except np.linalg.LinAlgError:
            return y, phi, res_norm, calls, False
        step, lim = nrm(dy), 0.5 * max(nrm(y), 1e-12)
        if step > lim:
            dy *= lim / step
        lam = 1.0
        for _ in range(6):
            y_try = y + lam * dy
            r_try, _, rn_try = evaluate(y_try, False)
            calls += 1
            if r_try is not None and rn_try * max(nrm(y_try), 1e-300) < res_norm * max(nrm(y), 1e-300):
                break
            lam *= 0.5
        else:
            return y, phi, res_norm, calls, False
        slow = not chord or rn_try * max(nrm(y_try), 1e-300) > 0.2 * res_norm * max(nrm(y), 1e-300)
        y, res, res_norm = y_try, r_try, rn_try
        if slow and res_norm >= rtol:          # poor contraction: refresh the monodromy matrix (Newton step)
            res, phi, res_norm = evaluate(y, True)
            calls += 1
            if res is None:
                return y, None, np.inf, calls, False
    return y, phi, res_norm, calls, res_norm < rtol


def _analyse(model, y0, phi, n_steps, residual, iters, transient, n_check, ss_tol, floquet_tol, converged):
    n = model.n_modes
    with np.errstate(all="ignore"):
        y_next, _, samples = period_map(model, y0, n_steps, monodromy=False, store=True)
    tau = np.arange(n_steps) * model.period / n_steps
    if not np.all(np.isfinite(samples)):       # a failed solve whose last iterate diverges: report NaN
        nan = float("nan")
        return SteadyState(gamma=model.gamma, y0=y0, tau=tau, q=samples[:, :n], qdot=samples[:, n:],
                           midspan_amplitude=nan, max_amplitude=nan, midspan_harmonics=np.full(_N_HARMONICS, nan),
                           modal_amplitude=np.full(n, nan), converged=False, stable=False, floquet_max=nan,
                           residual=residual, window_change=nan, newton_iterations=iters,
                           transient_periods=transient, n_steps=n_steps, model=model)
    fine = _fine(samples)
    mid = model.midspan(fine[:, :n])
    amp = float(np.max(np.abs(mid)))
    change = 0.0
    y = y_next       # the check windows are the n_check periods after the sampled one (not the sampled one again)
    for _ in range(n_check):
        with np.errstate(all="ignore"):
            y, _, s = period_map(model, y, n_steps, monodromy=False, store=True)
        a = float(np.max(np.abs(model.midspan(_fine(s)[:, :n]))))
        change = max(change, abs(a - amp) / max(amp, 1e-300))
    spec = np.fft.rfft(model.midspan(samples[:, :n])) / n_steps
    harm = 2.0 * np.abs(spec[1:_N_HARMONICS + 1])
    fq = fine[::4, :n]
    floq = float(np.max(np.abs(np.linalg.eigvals(phi)))) if phi is not None else np.nan
    return SteadyState(
        gamma=model.gamma, y0=y0, tau=tau, q=samples[:, :n], qdot=samples[:, n:], midspan_amplitude=amp,
        max_amplitude=float(np.max(model.spatial_max(fq))), midspan_harmonics=harm,
        modal_amplitude=np.max(np.abs(fine[:, :n]), axis=0), converged=bool(converged and change < ss_tol),
        stable=bool(floq <= 1.0 + floquet_tol), floquet_max=floq, residual=residual, window_change=change,
        newton_iterations=iters, transient_periods=transient, n_steps=n_steps, model=model)


def _solve(model, y_guess, n_steps, rtol, max_iter, n_transient, max_rounds, n_check, ss_tol, floquet_tol,
           prefer_stable):
    y = y_guess
    iters_total, transient = 0, 0
    best = None
    for rnd in range(max_rounds + 1):
        y_sol, phi, res, it, ok = _newton(model, y, n_steps, rtol, max_iter)
        iters_total += it
        if ok:
            floq = np.max(np.abs(np.linalg.eigvals(phi)))
            if floq <= 1.0 + floquet_tol or not prefer_stable or model.params.Ev == 0:
                return y_sol, phi, res, iters_total, transient, True
            if best is None:
                best = (y_sol, phi, res)
        if rnd == max_rounds:
            break
        # physical transient at this speed from the previous state, then Newton again
        with np.errstate(all="ignore"):
            y, _, _ = period_map(model, y, n_steps, monodromy=False, n_periods=n_transient)
        transient += n_transient
        if not np.all(np.isfinite(y)):
            break
    if best is not None:
        return best[0], best[1], best[2], iters_total, transient, True
    return y_sol if np.all(np.isfinite(y_sol)) else y_guess, phi, res, iters_total, transient, False


@dataclass(frozen=True)
class ShootingOptions:
    """How a periodic steady state is found by shooting (frozen, validated): :func:`steady_state`, :func:`sweep`.

    Parameters
    ----------
    h_omega : float
        Time-step control, h * omega_max <= h_omega (0 < h_omega <= 2).
    rtol : float
        Newton tolerance on the scaled residual |P(y0) - y0| / |y0|, 0 < rtol < 1e-2.
    max_iter, n_transient : int
        Newton iterations per attempt; plain-integration periods between attempts (>= 1).
    max_rounds, n_check : int
        Attempts; period windows compared after convergence (>= 0).
    ss_tol : float
        Tolerance of the windows' comparison (relative midspan amplitude).
    floquet_tol : float
        An orbit is stable when max |Floquet multiplier| <= 1 + floquet_tol.
    prefer_stable : bool
        Seek a stable orbit by a transient when Newton lands on an unstable one (E_v > 0 only).

    Raises
    ------
    ValueError
        If a field is outside its allowed range (the message names it, its value and the range).
    """

    h_omega: float = 0.5
    rtol: float = 1e-9
    max_iter: int = 12
    n_transient: int = 40
    max_rounds: int = 3
    n_check: int = 1
    ss_tol: float = 1e-6
    floquet_tol: float = 1e-6
    prefer_stable: bool = True

    def __post_init__(self):
        check_h_omega(self.h_omega)
        rtol = float(check_positive("rtol", self.rtol))
        if rtol >= 1e-2:
            raise ValueError(f"rtol = {self.rtol!r} is outside the allowed range 0 < rtol < 1e-2")
        for name in ("max_iter", "n_transient"):
            check_mode_number(getattr(self, name), name=name)
        for name in ("max_rounds", "n_check"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
                raise ValueError(f"{name} = {value!r} is not allowed; allowed: an integer >= 0")
        check_positive("ss_tol", self.ss_tol)
        check_positive("floquet_tol", self.floquet_tol)
        if not isinstance(self.prefer_stable, (bool, np.bool_)):
            raise ValueError(f"prefer_stable = {self.prefer_stable!r} is not allowed; allowed: True or False")

    def replace(self, **changes) -> "ShootingOptions":
        """A copy with the given fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


def _scalar_speed(gamma):
    if np.ndim(gamma) != 0:
        raise ValueError(f"gamma = {gamma!r} is not allowed; allowed: a scalar 0 < gamma < 1")
    g = float(check_gamma(gamma))
    if g <= 0:
        raise ValueError(f"gamma = {gamma!r} is not allowed for a forced model; allowed: 0 < gamma < 1 "
                         "(Omega = gamma / r1 must be positive)")
    return g


def steady_state(problem: BeltProblem | BeltParameters, gamma, n_modes: int = 16, y0=None, *,
                 options: ShootingOptions | None = None) -> SteadyState:
    """Periodic steady state of the Galerkin model at one speed (shooting + Newton on the period map).

    Parameters
    ----------
    problem : BeltProblem or BeltParameters
        The belt and its model (:class:`beltvib.model.problem.BeltProblem`; bare parameters: the full model).
    gamma : float
        Transport speed, 0 < gamma < 1.
    n_modes : int
        Sine modes of the Galerkin model.
    y0 : array_like (2N,), optional
        Initial guess (q, qdot) at tau = 0.  Default: the linear (E_e = E_v = 0) steady state; if
        Newton fails from it, the first-order multiple-scales states of the nearest resonant mode
        (stable, largest first), then a continuation in the forcing amplitude.  Only starting points:
        the orbit returned is the Galerkin model's.  Sweeps start each speed from the previous one.
    options : ShootingOptions, optional
        Time step, Newton tolerance and attempts, window check, stability threshold (default
        ``ShootingOptions()``).

    Returns
    -------
    SteadyState

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    o = options_or_default(options, ShootingOptions)
    gm = GalerkinModel.from_problem(as_problem(problem), _scalar_speed(gamma), n_modes)
    return _steady_state(gm, y0, n_steps_for(gm, o.h_omega), o.rtol, o.max_iter, o.n_transient, o.max_rounds,
                         o.n_check, o.ss_tol, o.floquet_tol, o.prefer_stable)


def _forcing_homotopy(gm, n_steps, rtol, max_iter):
    """Initial guess by continuation in the forcing amplitude: e1/16 ... e1/2, starting from the linear response."""
    y = None
    for scale in (0.0625, 0.125, 0.25, 0.5):
        p = dataclasses.replace(gm.params, e1=gm.params.e1 * scale)
        g = GalerkinModel(p, gm.gamma, gm.n_modes, model=gm.model, viscous=gm.viscous,
                          linear_damping=gm.linear_damping, slope=gm.slope)
        y = _linear_guess(g) if y is None else 2.0 * y
        y_new, _, _, _, ok = _newton(g, y, n_steps, rtol, 3 * max_iter, chord=False)
        if not ok:
            return None
        y = y_new
    return 2.0 * y


def _multiple_scales_guesses(gm):
    """First-order states v0 = psi_k (alpha/2) e^{i(Omega tau - theta)} + cc (eq. 64) at tau = 0, projected on the
    sine basis, for each root of (44) of the mode k closest to resonance: stable roots first, largest first.
    Used only as starting points of Newton (the orbit found is the Galerkin model's own)."""
    from ..model.modes import gauss_legendre, mode_shape, omega
    from ..theory.response import response
    from .galerkin import sine_basis

    kmax = gm.n_modes
    k = int(np.argmin([abs(gm.Omega - float(omega(j, gm.gamma))) for j in range(1, kmax + 1)])) + 1
    mdl = gm.model
    curve = response(gm.params, [gm.gamma], k=k, model=mdl, viscous=gm.viscous)
    xg, wg = gauss_legendre(4 * gm.n_modes + 16)
    c = (wg * mode_shape(k, gm.gamma, xg)) @ sine_basis(gm.n_modes, xg)
    order = sorted(range(3), key=lambda i: (not curve.stable[0, i], -np.nan_to_num(curve.amplitude[0, i])))
    out = []
    for i in order:
        a, th = curve.amplitude[0, i], curve.phase[0, i]
        if np.isfinite(a):
            z = a * c * np.exp(-1j * th)
            out.append(np.concatenate([z.real, np.real(1j * gm.Omega * z)]))
    return out


def _cold_start(gm, n_steps, rtol, max_iter):
    """Starting state without a previous steady state: the linear response, else the multiple-scales roots,
    else a continuation in the forcing amplitude; returns the first Newton-converged state (or the linear guess)."""
    lin = _linear_guess(gm)
    for guess in [lin] + _multiple_scales_guesses(gm):
        y, _, _, _, ok = _newton(gm, guess, n_steps, rtol, max_iter, chord=False)
        if ok:
            return y
    y_h = _forcing_homotopy(gm, n_steps, rtol, max_iter)
    return y_h if y_h is not None else lin


def _steady_state(gm, y0, n_steps, rtol, max_iter, n_transient, max_rounds, n_check, ss_tol, floquet_tol,
                  prefer_stable):
    if y0 is None:
        y0 = _cold_start(gm, n_steps, rtol, max_iter)
    else:
        y0 = np.asarray(y0, dtype=float)
        if y0.shape != (2 * gm.n_modes,) or not np.all(np.isfinite(y0)):
            raise ValueError(f"y0 has shape {y0.shape} or non-finite entries; allowed: finite, shape "
                             f"({2 * gm.n_modes},)")
    y, phi, res, iters, transient, ok = _solve(gm, y0, n_steps, rtol, max_iter, n_transient, max_rounds,
                                               ss_tol=ss_tol, n_check=n_check, floquet_tol=floquet_tol,
                                               prefer_stable=prefer_stable)
    return _analyse(gm, y, phi, n_steps, res, iters, transient, n_check, ss_tol, floquet_tol, ok)


@dataclass(frozen=True)
class SweepResult(BranchResult):
    """Steady states along a speed sweep (each speed starting from the previous steady state).

    A :class:`~beltvib.numerics.branch.BranchResult`: ``amplitudes`` is ``midspan_amplitude`` (midspan w);
    ``converged`` is the per-speed flag (the summary's ``converged``: every speed converged); a sweep locates no
    fold, so ``folds`` are the last speeds before its jumps (:meth:`jumps`; the fold lies within the next step);
    ``levels`` is () (one discretization).

    Attributes
    ----------
    gamma : (n,) speeds in the order visited (the requested ones plus any added near jumps)
    midspan_amplitude, max_amplitude : (n,) see :class:`SteadyState`
    converged, stable : (n,) bool
    floquet_max, residual, window_change : (n,)
    midspan_harmonics : (n, 8) harmonic amplitudes of v(1/2, tau), h = 1..8
    modal_amplitude : (n, N) max_tau |q_j|
    states : (n, 2N) orbit states at tau = 0
    direction, params, n_modes, model, viscous, n_steps, slope : what produced it
    belt_midspan_amplitude : (n,) max_tau |V(1/2, tau)| of the belt's displacement V = w + s(tau) xi
    """

    gamma: np.ndarray
    midspan_amplitude: np.ndarray
    max_amplitude: np.ndarray
    converged: np.ndarray
    stable: np.ndarray
    floquet_max: np.ndarray
    residual: np.ndarray
    window_change: np.ndarray
    midspan_harmonics: np.ndarray
    modal_amplitude: np.ndarray
    states: np.ndarray
    newton_iterations: np.ndarray
    direction: str
    params: BeltParameters
    n_modes: int
    model: str
    viscous: str
    h_omega: float
    slope: str = "w"
    belt_midspan_amplitude: np.ndarray | None = None

    amplitude_quantity = "midspan w: max_tau |w(1/2, tau)|"
    levels = ()

    @property
    def folds(self) -> np.ndarray:
        """(m,) the last converged speed before each jump of :meth:`jumps` (default ratio), in the order visited."""
        return np.array([j[0] for j in self.jumps()], dtype=float)

    def _success(self):
        return bool(np.all(self.converged))

    def _readout_points(self):
        """The converged states as branches in the order visited, split at every jump of :meth:`jumps`."""
        idx = np.flatnonzero(self.converged)
        starts = {j[1] for j in self.jumps()}
        cuts = [k for k in range(1, idx.size) if float(self.gamma[idx[k]]) in starts]
        return [(self.gamma[p], self.midspan_amplitude[p], self.stable[p]) for p in np.split(idx, cuts)]

    def _fold_speeds(self):
        """(lower, upper): the speed before the largest jump up (a sweep down) or down (a sweep up), else NaN."""
        down = self.direction == "up"
        js = [j for j in self.jumps() if (j[3] < j[2]) == down]
        g = max(js, key=lambda j: max(j[2], j[3]) / min(j[2], j[3]))[0] if js else float("nan")
        return (float("nan"), float(g)) if down else (float(g), float("nan"))

    def jumps(self, ratio: float = 2.0):
        """Jumps between consecutive converged speeds: (gamma_before, gamma_after, amplitude_before, amplitude_after)
        for each pair whose midspan amplitudes differ by more than the factor ``ratio`` (> 1)."""
        ratio = float(check_positive("ratio", ratio))
        if ratio <= 1.0:
            raise ValueError(f"ratio = {ratio!r} is outside the allowed range ratio > 1")
        idx = np.flatnonzero(self.converged)          # non-converged speeds (e.g. at a fold) are skipped
        a, g = self.midspan_amplitude[idx], self.gamma[idx]
        out = []
        for i in range(a.size - 1):
            if a[i + 1] > ratio * a[i] or a[i] > ratio * a[i + 1]:
                out.append((float(g[i]), float(g[i + 1]), float(a[i]), float(a[i + 1])))
        return out

    def to_csv(self, path_or_file):
        """One row per speed, fixed float format, non-finite values as nan (:func:`beltvib.io.tables.write_csv`)."""
        p = self.params
        cols = {"gamma": self.gamma, "midspan_amplitude": self.midspan_amplitude, "max_amplitude": self.max_amplitude,
                "converged": self.converged, "stable": self.stable, "floquet_max": self.floquet_max,
                "residual": self.residual, "window_change": self.window_change}
        cols.update({f"midspan_H{h + 1}": self.midspan_harmonics[:, h] for h in range(_N_HARMONICS)})
        cols.update({f"modal_q{j + 1}": self.modal_amplitude[:, j] for j in range(self.n_modes)})
        write_csv(path_or_file, cols, float_format=_CSV_FORMAT, nonfinite="nan",
                  comments=[f"beltvib sweep: direction={self.direction} model={self.model} viscous={self.viscous} "
                            f"n_modes={self.n_modes} h_omega={self.h_omega!r} Ee={p.Ee!r} Ev={p.Ev!r} e1={p.e1!r} "
                            f"r1={p.r1!r} forcing_convention={p.forcing_convention}"
                            + ("" if p.kelvin == "partial" else f" kelvin={p.kelvin}")])


def _progress_enabled(progress):
    if progress is not None:
        return bool(progress)
    if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
        return False
    return sys.stderr.isatty()


def sweep(problem: BeltProblem | BeltParameters, gamma, direction: str = "up", n_modes: int = 16, *,
          options: ShootingOptions | None = None, progress=None, refine: int = 3,
          jump_ratio: float = 1.5) -> SweepResult:
    """Sweep the speed up or down, each steady state starting from the previous one (jumps and hysteresis).

    Parameters
    ----------
    problem : BeltProblem or BeltParameters
        The belt and its model (:class:`beltvib.model.problem.BeltProblem`; bare parameters: the full model).
    gamma : array_like
        Speeds (0 < gamma < 1); visited in ascending order for ``direction="up"``, descending for
        ``"down"``; the result lists them in the order visited.
    direction : {"up", "down"}
    n_modes : int
    options : ShootingOptions, optional
        See :func:`steady_state`.
    progress : bool or None
        tqdm progress bar; None = only on an interactive terminal and never when CI is set.
    refine : int
        Where the midspan amplitude changes by more than ``jump_ratio`` (or its inverse) between two
        speeds, or the solve fails, the step is halved up to ``refine`` times (0 <= refine <= 8), each half continuing
        from the last state: a jump is then located to within step / 2**refine, and the extra
        speeds appear in the result (``gamma`` lists every speed visited, in order).
    jump_ratio : float
        Threshold (> 1) of the amplitude ratio that triggers the refinement.

    Returns
    -------
    SweepResult

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).

    Examples
    --------
    >>> from beltvib import BeltParameters
    >>> from beltvib.solvers.simulate import sweep
    >>> res = sweep(BeltParameters(Ee=400, Ev=25), [0.2, 0.21], n_modes=4)
    >>> bool(res.converged.all())
    True
    """
    problem = as_problem(problem)
    o = options_or_default(options, ShootingOptions)
    n_modes = check_mode_number(n_modes, name="n_modes")
    if n_modes > 256:
        raise ValueError(f"n_modes = {n_modes!r} is outside the allowed range 1 <= n_modes <= 256")
    check_choice("direction", direction, DIRECTIONS)
    g = np.atleast_1d(check_gamma(gamma)).ravel()
    if g.size == 0:
        raise ValueError("gamma = [] is not allowed; allowed: at least one speed 0 < gamma < 1")
    if np.any(g <= 0):
        raise ValueError(f"gamma = {g[g <= 0][0]!r} is outside the allowed range 0 < gamma < 1 (forced belt)")
    g = np.sort(g) if direction == "up" else np.sort(g)[::-1]
    if isinstance(refine, bool) or not isinstance(refine, (int, np.integer)) or not 0 <= refine <= 8:
        raise ValueError(f"refine = {refine!r} is not allowed; allowed: an integer 0 <= refine <= 8")
    jump_ratio = float(check_positive("jump_ratio", jump_ratio))
    if jump_ratio <= 1.0:
        raise ValueError(f"jump_ratio = {jump_ratio!r} is outside the allowed range jump_ratio > 1")
    from tqdm import tqdm

    results = []
    bar = tqdm(g, desc=f"sweep {direction} ({problem.model}, N={n_modes})", disable=not _progress_enabled(progress),
               leave=False)

    solved = {}     # (speed, start state) -> state: the refinement asks again for solves it did (a pure function)

    def solve(gi, y):
        key = (float(gi), None if y is None else np.asarray(y, dtype=float).tobytes())
        if key not in solved:
            gm = GalerkinModel.from_problem(problem, float(gi), n_modes)
            solved[key] = _steady_state(gm, y, n_steps_for(gm, o.h_omega), o.rtol, o.max_iter, o.n_transient,
                                        o.max_rounds, o.n_check, o.ss_tol, o.floquet_tol, o.prefer_stable)
        return solved[key]

    def jumped(prev, st):
        if prev is None or not prev.converged:
            return False
        if not st.converged:          # Newton failed (typically next to a fold): refine as for a jump
            return True
        ratio = st.midspan_amplitude / max(prev.midspan_amplitude, 1e-300)
        return ratio > jump_ratio or ratio < 1.0 / jump_ratio

    def advance(prev, g_from, g_to, depth):
        """States from g_from (state prev) to g_to; halve the step where the amplitude jumps."""
        st = solve(g_to, None if prev is None else prev.y0)
        if depth == 0 or not jumped(prev, st):
            return [st]
        mid = 0.5 * (g_from + g_to)
        first = advance(prev, g_from, mid, depth - 1)
        last = first[-1] if first[-1].converged else prev
        return first + advance(last, mid, g_to, depth - 1)

    prev, g_prev = None, None
    for gi in bar:
        solved.clear()          # a solve is asked again only within the refinement of one step
        new = advance(prev, g_prev, gi, refine if prev is not None else 0)
        results.extend(new)
        if new[-1].converged:
            prev = new[-1]
        g_prev = gi
    bar.close()

    def arr(name):
        return np.array([getattr(r, name) for r in results])

    return SweepResult(gamma=arr("gamma").astype(float), midspan_amplitude=arr("midspan_amplitude"),
                       max_amplitude=arr("max_amplitude"),
                       converged=arr("converged").astype(bool), stable=arr("stable").astype(bool),
                       floquet_max=arr("floquet_max"), residual=arr("residual"), window_change=arr("window_change"),
                       midspan_harmonics=np.stack([r.midspan_harmonics for r in results]),
                       modal_amplitude=np.stack([r.modal_amplitude for r in results]),
                       states=np.stack([r.y0 for r in results]), newton_iterations=arr("newton_iterations"),
                       direction=direction, params=problem.params, n_modes=int(n_modes), model=problem.model,
                       viscous=problem.viscous, h_omega=float(o.h_omega), slope=problem.slope,
                       belt_midspan_amplitude=np.array([r.belt_midspan_amplitude if np.isfinite(r.midspan_amplitude)
                                                        else np.nan for r in results]))
