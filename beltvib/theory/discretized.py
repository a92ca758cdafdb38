"""The second route to the steady state: discretize first, then average numerically (Moon & Wickert style).

Where :mod:`beltvib.theory.response` applies multiple scales to the PDE (10) and solves the cubic (44) in closed
form, this module follows the discretize-first approach the paper compares with in Fig. 2: the displacement is
projected on the single complex mode psi_k by quadrature, the non-linear force is evaluated numerically on a grid
of phase and span and averaged over the fast phase, and every root of the averaged steady state is found by
bracketing and Brent's method.  No closed form of :mod:`beltvib.theory.coefficients` is used.  The steps are in the
book, "How the solvers work", section "Discretize first".

``detuning="exact"`` keeps the single-mode operator at Omega (the single-mode harmonic balance);
``detuning="expanded"`` expands it to first order in Omega - omega_k as averaging and the solvability condition
(37) do, and agrees with :func:`beltvib.theory.response.response` to quadrature accuracy.

Main entry points
-----------------
:func:`discretized_response` -> :class:`beltvib.theory.response.ResponseCurve`
    alpha = 2 |a| and theta_k = -arg(a) (eqs. 38, 41, 64) over speeds, with stability.
:func:`modal_system` -> :class:`ModalSystem`
    the averaged single-mode equation c a' + Lambda a - P(a) - f_k = 0 at one speed.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from ..model.excitation import excitation_frequency, forcing_shape
from ..model.modes import gauss_legendre, inner, mode_shape, omega
from ..model.parameters import (MODELS, BeltParameters, check_choice, check_gamma, check_mode_number, check_params,
                                check_positive)
from .response import ResponseCurve

__all__ = ["DETUNINGS", "ModalSystem", "modal_system", "discretized_response"]

DETUNINGS = ("exact", "expanded")

_N_THETA = 16   # fast-phase samples: the cubic force has harmonics up to 3; N >= 5 avoids aliasing onto 1
_N_XI = 64      # Gauss-Legendre nodes: the integrands are trigonometric in xi of wavenumber <= 4 k pi (1+gamma)


class ModalSystem:
    """The single-mode Galerkin projection of (10) at one speed, on a fixed (theta, xi) grid.

    Attributes
    ----------
    gamma, Omega, omega : floats, the speed, the excitation frequency (eq. 6), omega_k (eq. 23)
    Lambda : complex, the linear coefficient of a in the averaged modal equation (see ``detuning``)
    c : complex, the coefficient of a' (i (2 omega_k + g_k) in the multiple-scales notation)
    f : complex, the first harmonic of the projected force <f, psi_k> (numerically averaged)
    rate : float, the fast-time rate used in the viscous term (Omega or omega_k)
    """

    def __init__(self, params: BeltParameters, gamma: float, k: int, model: str, detuning: str,
                 n_theta: int, n_xi: int):
        self.params, self.k, self.model, self.detuning = params, k, model, detuning
        self.gamma = float(gamma)
        self.Omega = float(excitation_frequency(gamma, params.r1))
        self.omega = float(omega(k, gamma))
        xi, w = gauss_legendre(n_xi)
        self.w = np.asarray(w)
        self.theta = 2.0 * np.pi * np.arange(n_theta) / n_theta
        self.e = np.exp(1j * self.theta)                       # e^{i theta}
        self.psi = mode_shape(k, gamma, xi)
        self.dpsi = mode_shape(k, gamma, xi, derivative=1)
        ddpsi = mode_shape(k, gamma, xi, derivative=2)
        m = inner(self.psi, self.psi, w)                        # <psi, psi> (eq. 29)
        p1 = inner(self.dpsi, self.psi, w)                      # <psi', psi>
        p2 = inner(ddpsi, self.psi, w)                          # <psi'', psi>
        g = self.gamma

        def lam(freq):   # <L[psi e^{i freq tau}] e^{-i freq tau}, psi>, L the operator of (10)
            return -freq**2 * m + 2j * g * freq * p1 + (g * g - 1.0) * p2

        def a_dot(freq):  # coefficient of a' in the same projection (a'' neglected)
            return 2j * freq * m + 2.0 * g * p1

        if detuning == "exact":
            self.Lambda, self.c, self.rate = lam(self.Omega), a_dot(self.Omega), self.Omega
        else:
            self.Lambda = lam(self.omega) + 1j * (self.Omega - self.omega) * a_dot(self.omega)
            self.c, self.rate = a_dot(self.omega), self.omega
        # the real force f_0 e^{i Omega tau} + cc on the grid, projected and averaged (eqs. 5, 32)
        f0 = forcing_shape(xi, gamma, params.e1, params.r1, params.forcing_convention)
        force = f0[None, :] * self.e[:, None]
        force = force + np.conj(force)
        self.f = complex(np.mean(np.conj(self.e) * inner(force, self.psi, w)))

    def nonlinearity(self, a):
        """First harmonic P(a) of <N(v), psi_k> for v = psi_k a e^{i theta} + cc, numerically (any shape of a)."""
        a = np.asarray(a, dtype=complex)
        shape = a.shape
        a = a.reshape(-1, 1, 1)
        vx = self.dpsi[None, None, :] * a * self.e[None, :, None]
        vx = 2.0 * vx.real                                       # v_xi(theta, xi), real
        n_theta = self.theta.size
        wave = np.fft.fftfreq(n_theta, d=1.0 / n_theta)          # integer harmonics
        p = self.params

        def rate_of(q):  # d/dtau = rate d/dtheta, spectral in theta (axis 1)
            return np.fft.ifft(1j * wave[None, :, None] * np.fft.fft(q, axis=1), axis=1).real * self.rate

        if self.model == "quasi-static":
            strain = 0.5 * np.sum(vx**2 * self.w, axis=-1, keepdims=True)   # (1/2) int v_xi^2, eq. (57) model
        else:
            strain = 0.5 * vx**2                                             # Lagrangian strain, eq. (8)
        sigma = p.Ee * strain
        if p.Ev != 0.0:
            sigma = sigma + p.Ev * rate_of(strain)                           # Kelvin law, eq. (12)
        # weak form of N = d/dxi(sigma v_xi) (eq. 11, quasi-static: sigma(tau) v_xixi)
        proj = -np.sum(sigma * vx * np.conj(self.dpsi)[None, None, :] * self.w, axis=-1)
        return (np.mean(proj * np.conj(self.e)[None, :], axis=-1)).reshape(shape)

    def residual(self, a):
        """The averaged modal residual Lambda a - P(a) - f_k (zero at a steady state)."""
        a = np.asarray(a, dtype=complex)
        return self.Lambda * a - self.nonlinearity(a) - self.f

    def slow_flow(self, a):
        """a' of the averaged modal equation c a' + Lambda a - P(a) - f_k = 0."""
        return -self.residual(a) / self.c


def _check_common(params, k, model, detuning, n_theta, n_xi):
    check_params(params)
    k = check_mode_number(k)
    check_choice("model", model, MODELS)
    check_choice("detuning", detuning, DETUNINGS)
    n_theta = check_mode_number(n_theta, "n_theta")
    if n_theta < 5:
        raise ValueError(f"n_theta = {n_theta} is not allowed; allowed: an integer >= 5 (no aliasing of the "
                         "third harmonic onto the first)")
    n_xi = check_mode_number(n_xi, "n_xi")
    return k, n_theta, n_xi


def modal_system(params: BeltParameters, gamma: float, k: int = 1, model: str = "quasi-static",
                 detuning: str = "exact", n_theta: int = _N_THETA, n_xi: int = _N_XI) -> ModalSystem:
    """The averaged single-mode equation of (10) at one speed (the book, "How the solvers work", "Discretize first").

    Parameters
    ----------
    params : BeltParameters
    gamma : float
        Transport speed (scalar), 0 <= gamma < 1.
    k, model, detuning, n_theta, n_xi
        As in :func:`discretized_response`.

    Returns
    -------
    ModalSystem
        Lambda, c and f of c a' + Lambda a - P(a) - f_k = 0, and P as ``nonlinearity(a)``.

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    k, n_theta, n_xi = _check_common(params, k, model, detuning, n_theta, n_xi)
    g = check_gamma(gamma)
    if g.ndim != 0:
        raise ValueError(f"gamma = array of shape {g.shape} is not allowed; allowed: one speed 0 <= gamma < 1")
    return ModalSystem(params, float(g), k, model, detuning, n_theta, n_xi)


def _steady_states(sys: ModalSystem, n_r: int):
    """All steady amplitudes r = |a| at one speed: bracket |Lambda r - P(r)| - |f| on a log grid, refine."""
    f_abs = abs(sys.f)
    if f_abs == 0.0:
        return np.array([0.0])
    lam_abs = abs(sys.Lambda)
    p1 = abs(complex(sys.nonlinearity(1.0)))

    def h(r):
        r = np.asarray(r, dtype=float)
        return np.abs(sys.Lambda * r - sys.nonlinearity(r.astype(complex))) - f_abs

    scales = [s for s in (f_abs / lam_abs if lam_abs > 0 else np.inf, (f_abs / p1) ** (1 / 3) if p1 > 0 else np.inf)
              if np.isfinite(s)]
    r_lo = 1e-3 * min(scales)
    r_hi = 10.0 * max(scales)
    for _ in range(60):   # beyond every root: h > 0 and the cubic term dominates
        if h(r_hi) > 0 and (p1 == 0 or p1 * r_hi**3 > 4.0 * (lam_abs * r_hi + f_abs)):
            break
        r_hi *= 2.0
    r = np.geomspace(r_lo, r_hi, n_r)
    hv = h(r)
    brackets = [(r[i], r[i + 1]) for i in np.nonzero(np.sign(hv[:-1]) * np.sign(hv[1:]) <= 0)[0]]
    # two roots inside one cell (close branches, e.g. near a fold or along the backbone) leave no sign
    # change on the grid but an extremum of h that does not reach zero there: look for the crossing
    for i in range(1, n_r - 1):
        s = np.sign(hv[i])
        if s == 0 or np.sign(hv[i - 1]) != s or np.sign(hv[i + 1]) != s:
            continue
        if not (s * hv[i] <= s * hv[i - 1] and s * hv[i] <= s * hv[i + 1]):
            continue
        best = minimize_scalar(lambda x: s * float(h(x)), bounds=(r[i - 1], r[i + 1]), method="bounded",
                               options={"xatol": 1e-14 * r[i + 1]})
        if s * float(h(best.x)) < 0:
            brackets += [(r[i - 1], best.x), (best.x, r[i + 1])]
    roots = []
    for lo, hi in brackets:
        h_lo = float(h(lo))
        if h_lo == 0.0:
            roots.append(lo)
            continue
        roots.append(brentq(lambda x: float(h(x)), lo, hi, xtol=1e-15 * hi, rtol=1e-13))
    roots = np.unique(np.array(roots))
    if roots.size > 1:   # the same root found from two adjacent brackets
        keep = np.concatenate([[True], np.diff(roots) > 1e-10 * roots[1:]])
        roots = roots[keep]
    return roots


def _stability(sys: ModalSystem, a: complex):
    """Trace and determinant of the finite-difference Jacobian of the slow flow at a (in Re a, Im a)."""
    h = 1e-6 * max(abs(a), 1e-300)
    cols = []
    for d in (h, 1j * h):
        fp, fm = sys.slow_flow(a + d), sys.slow_flow(a - d)
        df = (fp - fm) / (2.0 * h)
        cols.append([df.real, df.imag])
    jac = np.array(cols).T
    return float(np.trace(jac)), float(np.linalg.det(jac))


def discretized_response(params: BeltParameters, gamma, k: int = 1, model: str = "quasi-static",
                         detuning: str = "exact", n_theta: int = _N_THETA, n_xi: int = _N_XI,
                         n_r: int = 400) -> ResponseCurve:
    """Steady-state response of mode ``k`` by the discretize-first route (single-mode Galerkin + numerical averaging).

    Parameters
    ----------
    params : BeltParameters
    gamma : array_like
        Transport speeds, 0 <= gamma < 1.
    k : int
        The mode onto which the PDE is projected.
    model : {"quasi-static", "full"}
        Span-averaged (quasi-static) stretch or the local Kelvin stress in the non-linear force.
    detuning : {"exact", "expanded"}
        Keep the exact single-mode linear term Lambda(Omega), or expand it to first order in the
        detuning like first-order averaging and multiple scales do (the book, "How the solvers work").
    n_theta, n_xi : int
        Fast-phase samples (>= 5) and Gauss-Legendre nodes in xi.
    n_r : int
        Points of the logarithmic amplitude grid on which the steady states are bracketed.

    Returns
    -------
    ResponseCurve
        ``amplitude`` alpha = 2 |a| (eq. 38 convention), ``phase`` theta_k = -arg(a) (eq. 41),
        ``stable`` from the eigenvalues of the slow-flow Jacobian (det > 0 and trace <= 0, a centre
        for E_v = 0 counts as stable, as in the paper); ``viscous = "discretized"``.  A speed with
        more than three steady states (never seen here) raises ``RuntimeError``.

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).

    Examples
    --------
    >>> from beltvib import BeltParameters
    >>> from beltvib.theory.discretized import discretized_response
    >>> curve = discretized_response(BeltParameters(Ee=400), [0.2, 0.25])
    >>> curve.amplitude.shape
    (2, 3)
    """
    k, n_theta, n_xi = _check_common(params, k, model, detuning, n_theta, n_xi)
    n_r = check_mode_number(n_r, "n_r")
    if n_r < 10:
        raise ValueError(f"n_r = {n_r} is not allowed; allowed: an integer >= 10")
    gamma = np.atleast_1d(check_gamma(gamma)).ravel()
    check_positive("gamma", gamma)   # Omega = gamma / r1 = 0 makes the forcing vanish identically
    n = gamma.size
    amp = np.full((n, 3), np.nan)
    phase = np.full((n, 3), np.nan)
    stable = np.zeros((n, 3), dtype=bool)
    for i, g in enumerate(gamma):
        sys = ModalSystem(params, float(g), k, model, detuning, n_theta, n_xi)
        r = _steady_states(sys, n_r)
        if r.size > 3:
            raise RuntimeError(f"gamma = {g}: {r.size} steady states found; the single-mode cubic allows at most 3")
        for j, rj in enumerate(r):
            g_r = complex(sys.Lambda * rj - sys.nonlinearity(complex(rj)))
            a = rj * sys.f / g_r / abs(sys.f / g_r) if g_r != 0 else complex(rj)   # e^{i phi} = f_k / G(r)
            tr, det = _stability(sys, a)
            amp[i, j] = 2.0 * rj
            phase[i, j] = -np.angle(a)
            scale = np.sqrt(abs(det))
            stable[i, j] = det > 0 and tr <= 1e-6 * scale
    return ResponseCurve(gamma=gamma, amplitude=amp, phase=phase, stable=stable, params=params, k=k,
                         model=model, viscous="discretized")
