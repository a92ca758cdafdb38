"""Galerkin model of the forced belt PDE (10) in a real sine basis, shared by time integration and harmonic balance.

With v(xi, tau) = sum_j q_j(tau) phi_j(xi), phi_j = sqrt(2) sin(j pi xi), the PDE becomes the ODE system

    M q'' + (G + D) q' + K q + r(q, q') = f e^{i Omega tau} + cc.

:class:`GalerkinModel` holds its operators, the non-linear restoring force r (full Kelvin model or quasi-static
stretch, the paper's or the material Kelvin law, the stress from the slope of w or of the belt) and its exact
Jacobians, and the read-outs of a state (displacement, midspan, power balance).  The derivation (the restoring
force and its quadrature, the two quasi-static viscous terms, the material law, the total slope) is in the book,
"How the solvers work", section "The Galerkin model".

Main entry points
-----------------
``GalerkinModel(params, gamma, n_modes=16, model="full", viscous="derived", linear_damping=0.0, slope="w")``
    the model at one speed; ``model.operators(gamma)`` gives M, C = G + D, K, f, Omega and their gamma derivatives
    at any speed, so one model serves a whole continuation in gamma.
``model.restoring_force(q, qdot)``, ``model.restoring_jacobians(q, qdot)``
    r and (dr/dq, dr/dqdot) for many samples at once, (n_samples, N) -> (n_samples, N) and (n_samples, N, N).
``model.rhs(tau, y)``
    the first-order right-hand side, y = (q, qdot).
``model.stage_arrays(force)``, ``model.force_arrays()``
    the arrays of the compiled stage function of the DNS (:mod:`beltvib.solvers.stages`) and of the compiled
    restoring force of the harmonic balance (:mod:`beltvib.solvers.aft`), where the model has them.
``model.midspan(q)``, ``model.spatial_max(q)``, ``model.displacement(q, xi)``
    v(1/2), max_xi |v| and v(xi) from modal coordinates.
:func:`gyroscopic_matrix`, :func:`sine_basis`, :func:`check_options`
    the closed-form G, the basis functions and the option check shared by the solvers.

Examples
--------
>>> from beltvib.model.parameters import BeltParameters
>>> from beltvib.solvers.galerkin import GalerkinModel
>>> model = GalerkinModel(BeltParameters(Ee=400.0, Ev=25.0), gamma=0.25, n_modes=8)
>>> model.operators(0.3).K.shape
(8, 8)

References
----------
Eqs. (5), (6), (8), (10)-(17) of the paper; the quasi-static model as in its eq. (57).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.excitation import excitation_frequency, forcing_prefactor, forcing_shape
from ..model.modes import gauss_legendre
from ..model.problem import SLOPES, BeltProblem, as_problem
from ..model.parameters import (MODELS, VISCOUS_CHOICES, BeltParameters, check_choice, check_finite, check_gamma,
                                check_mode_number, check_nonnegative, check_params)
from ..numerics.monodromy import check_h_omega
from .aft import ForceArrays
from .stages import FULL, QUASI_STATIC, QUASI_STATIC_PAPER, StageArrays, stage

__all__ = ["GalerkinModel", "SpeedOperators", "SLOPES", "check_options", "gyroscopic_matrix", "sine_basis"]


_N_XI_MAX = 201

# Which slope the Kelvin stress is computed from (the book, "How the solvers work"):
# "w" = the relative displacement w only (the paper's N(w)); "total" = the belt's V_xi = w_xi + s(tau).


def _check_n_modes(n_modes):
    n = check_mode_number(n_modes, name="n_modes")
    if n > 256:
        raise ValueError(f"n_modes = {n_modes!r} is outside the allowed range 1 <= n_modes <= 256")
    return n


def sine_basis(n_modes, xi, derivative: int = 0):
    """phi_j(xi) = sqrt(2) sin(j pi xi), j = 1..N, or its first or second derivative.

    Parameters
    ----------
    n_modes : int
        N, 1 <= N <= 256.
    xi : float or array_like
        Points of the span (finite).
    derivative : {0, 1, 2}
        The derivative in xi.

    Returns
    -------
    numpy.ndarray, shape (n_xi, N)

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    n = _check_n_modes(n_modes)
    xi = check_finite("xi", xi, "finite real numbers (the span is 0 <= xi <= 1)")
    if derivative not in (0, 1, 2):
        raise ValueError(f"derivative = {derivative!r} is not allowed; allowed: 0, 1 or 2")
    kj = np.pi * np.arange(1, n + 1)
    arg = np.multiply.outer(np.atleast_1d(xi), kj)
    if derivative == 0:
        return np.sqrt(2.0) * np.sin(arg)
    if derivative == 1:
        return np.sqrt(2.0) * kj * np.cos(arg)
    return -np.sqrt(2.0) * kj**2 * np.sin(arg)


def gyroscopic_matrix(gamma, n_modes):
    """Exact projection G_jn = <2 gamma phi_n', phi_j> = 8 gamma j n / (j^2 - n^2) (j + n odd, else 0), eq. (16).

    Parameters
    ----------
    gamma : float
        Transport speed, 0 <= gamma < 1.
    n_modes : int
        N, 1 <= N <= 256.

    Returns
    -------
    numpy.ndarray, shape (N, N)
        Skew-symmetric, exactly (integer products).

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    gamma = float(check_gamma(gamma))
    n = _check_n_modes(n_modes)
    j = np.arange(1, n + 1)[:, None]
    m = np.arange(1, n + 1)[None, :]
    odd = (j + m) % 2 == 1
    with np.errstate(divide="ignore", invalid="ignore"):
        g = np.where(odd, (8.0 * gamma) * (j * m) / (j**2 - m**2), 0.0)  # integer products: exactly skew
    return g


@dataclass(frozen=True)
class SpeedOperators:
    """The speed-dependent linear operators of the Galerkin model at one speed, and their gamma-derivatives.

    M q'' + C q' + K q + r(q, q') = f e^{i Omega tau} + cc with C = G + D (eq. 16); ``d*`` = d/dgamma.
    """

    gamma: float
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    f: np.ndarray
    Omega: float
    dM: np.ndarray
    dC: np.ndarray
    dK: np.ndarray
    df: np.ndarray
    dOmega: float


def check_options(params, n_modes, model, viscous, linear_damping=0.0, h_omega=None, slope="w"):
    """The one check of the Galerkin solvers' common inputs (GalerkinModel, simulate, harmonic_balance).

    Parameters
    ----------
    params, n_modes, model, viscous, linear_damping, slope
        As in :class:`GalerkinModel`.
    h_omega : float, optional
        RK4 step control, 0 < h_omega <= 2 (not checked when None).

    Returns
    -------
    (int, float)
        ``n_modes`` and ``linear_damping``.

    Raises
    ------
    ValueError
        If an input is outside its allowed range or the options do not combine (``slope="total"`` with the
        material law or with the quasi-static ``viscous="paper"`` model); the message names the parameter.
    """
    problem = BeltProblem(check_params(params), model=model, viscous=viscous, slope=slope,
                          linear_damping=linear_damping)
    n = _check_n_modes(n_modes)
    linear_damping = problem.linear_damping
    if h_omega is not None:
        check_h_omega(h_omega)
    return n, linear_damping


class GalerkinModel:
    """The PDE (10) with the Kelvin non-linearity, discretised in N sine modes (the book: "How the solvers work").

    Parameters
    ----------
    params : BeltParameters
        E_e, E_v, e_1, r_1 and the forcing convention (P = -i/2 "derived" or 1 "printed").
    gamma : float
        Transport speed, 0 <= gamma < 1.
    n_modes : int
        Number N of sine modes, 1 <= N <= 256.
    model : {"full", "quasi-static"}
        Local Kelvin stress (eqs. 11, 15) or the span-averaged (quasi-static stretch) stress.
    viscous : {"derived", "paper"}
        Quasi-static viscous term (ignored by the full model): the true rate of the averaged strain,
        or the model that makes the paper's reuse of (3 E_e + 2 i omega_k E_v) exact.
    slope : {"w", "total"}
        Stress from the slope of w only (the paper's N(w), default) or from the belt's total slope
        V_xi = w_xi + s(tau) (the book: "How the solvers work").
    linear_damping : float
        c >= 0 of an added linear damping term c v_tau in (10) (D = c I in this basis); 0 = the
        paper's belt.  Used for the linear-limit check.
    n_quadrature : int, optional
        Number of trapezoidal intervals for the full model's weak-form integrals; default 2N + 2
        (exact for M >= 2N + 1).

    Notes
    -----
    All arrays are computed once at construction; the force functions are vectorised over samples
    so that a harmonic-balance solver can evaluate them at all time collocation points at once.
    """

    def __init__(self, params: BeltParameters, gamma, n_modes: int = 16, model: str = "full",
                 viscous: str = "derived", linear_damping: float = 0.0, n_quadrature: int | None = None,
                 slope: str = "w"):
        n, linear_damping = check_options(params, n_modes, model, viscous, linear_damping, slope=slope)
        if np.ndim(gamma) != 0:
            raise ValueError(f"gamma = {gamma!r} is not allowed; allowed: a scalar 0 <= gamma < 1")
        gamma = float(check_gamma(gamma))
        if n_quadrature is None:
            n_quadrature = 2 * n + 2
        m_q = check_mode_number(n_quadrature, name="n_quadrature")
        if m_q < 2 * n + 1:
            raise ValueError(f"n_quadrature = {n_quadrature!r} is outside the allowed range n_quadrature >= "
                             f"2 n_modes + 1 = {2 * n + 1} (exactness of the trapezoidal rule)")
        self._build(params, gamma, n, model, viscous, linear_damping, m_q, slope)

    @classmethod
    def from_problem(cls, problem, gamma, n_modes: int = 16, n_quadrature: int | None = None) -> "GalerkinModel":
        """The model of a :class:`~beltvib.model.problem.BeltProblem` (validated when it was made) at one speed.

        Parameters
        ----------
        problem : BeltProblem or BeltParameters
            The belt and the model's choices (bare parameters: ``BeltProblem(params)``).
        gamma, n_modes, n_quadrature
            As in :class:`GalerkinModel`.

        Returns
        -------
        GalerkinModel
        """
        problem = as_problem(problem)
        return cls(problem.params, gamma, n_modes, model=problem.model, viscous=problem.viscous,
                   linear_damping=problem.linear_damping, n_quadrature=n_quadrature, slope=problem.slope)

    def _build(self, params, gamma, n, model, viscous, linear_damping, m_q, slope="w"):
        self.params = params
        self.slope = slope
        self._chord_amp = complex(forcing_prefactor(params.forcing_convention)) * params.e1   # s = c e^{i theta} + cc
        self.gamma = gamma
        self.n_modes = n
        self.model = model
        self.viscous = viscous
        self.linear_damping = linear_damping
        self.n_quadrature = m_q

        self.wavenumbers = np.pi * np.arange(1, n + 1)                    # j pi
        self.mass = np.eye(n)                                            # M = I, eq. (16)
        self.gyroscopic = gyroscopic_matrix(self.gamma, n)               # G, eq. (16)
        self.stiffness = np.diag((1.0 - self.gamma**2) * self.wavenumbers**2)  # K, eq. (16)
        self.damping = self.linear_damping * np.eye(n)
        self.Omega = float(excitation_frequency(self.gamma, params.r1))  # eq. (6)
        if self.Omega <= 0:
            raise ValueError(f"gamma = {gamma!r} is not allowed for a forced model; allowed: 0 < gamma < 1 "
                             "(Omega = gamma / r1 must be positive)")
        self.period = 2.0 * np.pi / self.Omega

        # trapezoidal rule on [0, 1] with M intervals (exact for the weak-form integrands, see module doc)
        xq = np.linspace(0.0, 1.0, m_q + 1)
        wq = np.full(m_q + 1, 1.0 / m_q)
        wq[[0, -1]] *= 0.5
        self._xq, self._wq = xq, wq
        self._dphi_q = sine_basis(n, xq, derivative=1)                   # (n_q, N)
        self._wdphi_q = wq[:, None] * self._dphi_q
        # (n_q, N*N): w_m phi_j'(x_m) phi_n'(x_m), so that a Jacobian is one matrix product
        self._outer_q = (self._wdphi_q[:, :, None] * self._dphi_q[:, None, :]).reshape(m_q + 1, n * n)

        # forcing f_j = <f_0, phi_j> by Gauss-Legendre (f_0 is linear in xi: exact with 2N+8 nodes)
        xg, wg = gauss_legendre(2 * n + 8)
        f0 = forcing_shape(xg, self.gamma, params.e1, params.r1, params.forcing_convention)
        self.forcing = (wg * f0) @ sine_basis(n, xg)                     # eq. (5) projected
        self._xi_mid_basis = sine_basis(n, 0.5)[0]
        self._xi_max = np.linspace(0.0, 1.0, _N_XI_MAX)
        self._max_basis = sine_basis(n, self._xi_max)

        # speed dependence (eqs. 5, 6, 16): G = gamma G_1, K = (1 - gamma^2) K_0, f = gamma^2 f_1
        j = np.arange(1, n + 1)[:, None]
        m = np.arange(1, n + 1)[None, :]
        with np.errstate(divide="ignore", invalid="ignore"):
            self._gyro_unit = np.where((j + m) % 2 == 1, 8.0 * (j * m) / (j**2 - m**2), 0.0)
        self._k0 = self.wavenumbers**2
        self._f_unit = self.forcing / self.gamma**2

        # the material Kelvin law ("How the solvers work"): Gauss-Legendre nodes for the full model's sine integrand,
        # the slopes phi_j'(0), phi_j'(1) for the quasi-static jump eps(1) - eps(0)
        self.kelvin = params.kelvin
        if self.kelvin == "material":
            xm, wm = gauss_legendre(4 * n + 24)
            self._dphi_m = sine_basis(n, xm, derivative=1)
            self._ddphi_m = sine_basis(n, xm, derivative=2)
            self._wdphi_m = wm[:, None] * self._dphi_m
            self._slope0 = sine_basis(n, 0.0, derivative=1)[0]
            self._slope1 = sine_basis(n, 1.0, derivative=1)[0]

    def operators(self, gamma=None) -> SpeedOperators:
        """M, C = G + D, K, f, Omega and their gamma-derivatives at the speed ``gamma`` (default: the model's).

        Closed forms (eqs. 5, 6, 16): dG/dgamma = G / gamma, dK/dgamma = -2 gamma diag((j pi)^2),
        dOmega/dgamma = 1 / r1, df/dgamma = 2 f / gamma; M and D are constant.
        """
        if gamma is None:
            g = self.gamma
        else:
            if np.ndim(gamma) != 0:
                raise ValueError(f"gamma = {gamma!r} is not allowed; allowed: a scalar 0 < gamma < 1")
            g = float(check_gamma(gamma))
            if g <= 0:
                raise ValueError(f"gamma = {gamma!r} is outside the allowed range 0 < gamma < 1 (forced belt)")
        return self._operators(g)

    def operators_at(self, g: float) -> SpeedOperators:
        """:meth:`operators` at the float speed ``g``, unchecked: the same closed forms (polynomials in g) at any
        real g, e.g. at g = 0 and 1 where a solver reads off their coefficients (the harmonic balance's speed
        quadratics).  The physical range 0 < g < 1 is the caller's responsibility."""
        return self._operators(g)

    def _operators(self, g: float) -> SpeedOperators:
        """The implementation of :meth:`operators_at`."""
        if g == self.gamma:
            gyro, stiff, force = self.gyroscopic, self.stiffness, self.forcing
        else:
            gyro = g * self._gyro_unit
            stiff = np.diag((1.0 - g**2) * self._k0)
            force = g**2 * self._f_unit
        n = self.n_modes
        return SpeedOperators(gamma=g, M=self.mass, C=gyro + self.damping, K=stiff, f=force,
                              Omega=g / self.params.r1, dM=np.zeros((n, n)), dC=self._gyro_unit,
                              dK=np.diag(-2.0 * g * self._k0), df=2.0 * g * self._f_unit,
                              dOmega=1.0 / self.params.r1)

    def __repr__(self):
        p = self.params
        return (f"GalerkinModel(Ee={p.Ee!r}, Ev={p.Ev!r}, e1={p.e1!r}, r1={p.r1!r}, gamma={self.gamma!r}, "
                f"n_modes={self.n_modes}, model={self.model!r}, viscous={self.viscous!r}, "
                f"linear_damping={self.linear_damping!r}, slope={self.slope!r}"
                + ("" if self.kelvin == "partial" else f", kelvin={self.kelvin!r}") + ")")

    # ------------------------------------------------------------------ inputs
    def _samples(self, name, q):
        q = check_finite(name, q, f"finite real modal coordinates, shape (n_samples, {self.n_modes})")
        if q.shape[-1:] != (self.n_modes,) or q.ndim not in (1, 2):
            raise ValueError(f"{name} has shape {q.shape}; allowed: ({self.n_modes},) or (n_samples, {self.n_modes})")
        return np.atleast_2d(q)

    def _pair(self, q, qdot):
        q2 = self._samples("q", q)
        qd2 = self._samples("qdot", qdot)
        if q2.shape != qd2.shape:
            raise ValueError(f"qdot has shape {np.shape(qdot)}; allowed: the shape of q, {np.shape(q)}")
        return q2, qd2

    # ------------------------------------------------------------------ the chord of the moving end
    def chord_at(self, theta, omega_exc=None):
        """Chord slope (s, s') at the phases theta = Omega tau, unchecked: s = c e^{i theta} + cc and
        s' = ds/dtau = Omega ds/dtheta, with Omega = ``omega_exc`` (default: the model's own speed).

        Parameters
        ----------
        theta : array_like
            Phases of the forcing (finite; not checked).
        omega_exc : float, optional
            The forcing frequency Omega of another speed (a continuation in gamma); default the model's.

        Returns
        -------
        (numpy.ndarray, numpy.ndarray)
            s and s', each of theta's shape (:meth:`chord` takes times and checks them).
        """
        return self._chord(theta, omega_exc)

    def _chord(self, theta, omega_exc=None):
        """The implementation of :meth:`chord_at`."""
        om = self.Omega if omega_exc is None else omega_exc
        z = self._chord_amp * np.exp(1j * np.asarray(theta, dtype=float))
        return 2.0 * z.real, -2.0 * om * z.imag

    def chord(self, tau):
        """Slope s(tau) and rate s'(tau) of the chord s(tau) xi = V - w of the moving end ("How the solvers work"):
        s = P e_1 e^{i Omega tau} + cc, the end motion whose force is eq. (5).  Arrays of tau's shape."""
        tau = check_finite("tau", tau)
        return self._chord(self.Omega * tau)

    def _chord_of(self, tau, n_samples):
        """The chord per sample for the public force functions: None (slope "w") or (s, s') of shape (n_samples,)."""
        if self.slope == "w":
            return None
        if tau is None:
            raise ValueError("tau = None is not allowed with slope = 'total'; allowed: the time(s) of the samples "
                             "(the restoring force depends on the phase of the end motion)")
        tau = check_finite("tau", tau)
        if tau.ndim > 1 or tau.size not in (1, n_samples):
            raise ValueError(f"tau has shape {tau.shape}; allowed: a scalar or ({n_samples},)")
        s, sd = self.chord(np.broadcast_to(tau.ravel(), (n_samples,)))
        return s, sd

    # ------------------------------------------------------------------ forces
    def external_force(self, tau):
        """F(tau) = f e^{i Omega tau} + cc = 2 Re(f e^{i Omega tau}), shape tau.shape + (N,)."""
        tau = check_finite("tau", tau)
        return 2.0 * np.real(np.multiply.outer(np.exp(1j * self.Omega * tau), self.forcing))

    def _full(self, q, qd, jac: bool, chord=None):
        u = q @ self._dphi_q.T                         # v_xi at the nodes, (s, n_q)
        if chord is not None:                          # total slope V_xi = w_xi + s(tau)
            u = u + chord[0][:, None]
        ee, ev = self.params.Ee, self.params.Ev
        u2 = u * u
        if ev:
            ud = qd @ self._dphi_q.T                   # v_xi,tau
            if chord is not None:
                ud = ud + chord[1][:, None]
            evuud = ev * u * ud
            sigma = 0.5 * ee * u2 + evuud              # Kelvin stress, eqs. (8), (12)
        else:
            sigma = 0.5 * ee * u2
        r = (sigma * u) @ self._wdphi_q                 # int sigma v_xi phi_j' dxi
        if not jac:
            return r
        n, s = self.n_modes, u.shape[0]
        # d(sigma u)/du = 3/2 E_e u^2 + 2 E_v u u_tau and d(sigma u)/du_tau = E_v u^2 (u^2, E_v u u_tau shared with r)
        dsu_du = 1.5 * ee * u2
        if ev:
            dsu_du += 2.0 * evuud
        jq = (dsu_du @ self._outer_q).reshape(s, n, n)          # int w d(sigma u)/du phi_j' phi_n'
        jqd = ((ev * u2) @ self._outer_q).reshape(s, n, n)
        return r, jq, jqd

    def _quasi_static(self, q, qd, jac: bool, chord=None):
        k2 = self.wavenumbers**2
        ee, ev = self.params.Ee, self.params.Ev
        k2q = k2 * q
        eps = 0.5 * np.sum(k2q * q, axis=1)             # 1/2 int v_xi^2 dxi (orthogonality)
        eps_dot = np.sum(k2q * qd, axis=1)
        if chord is not None:                           # 1/2 int V_xi^2 = eps_w + s^2/2 (int w_xi = 0)
            eps = eps + 0.5 * chord[0] ** 2
            eps_dot = eps_dot + chord[0] * chord[1]
        if self.viscous == "derived":
            sigma = ee * eps + ev * eps_dot             # (E_e + E_v d/dtau) eps
            r = sigma[:, None] * k2q
        else:                                           # paper mimic: E_e eps + (2 E_v/3) d/dtau(eps q)
            sigma = ee * eps + (2.0 / 3.0) * ev * eps_dot
            r = sigma[:, None] * k2q + (2.0 / 3.0) * ev * eps[:, None] * k2 * qd
        if not jac:
            return r
        n = self.n_modes
        eye = np.eye(n)
        if self.viscous == "derived":
            dsig_dq = ee * k2q + ev * k2 * qd
            jq = sigma[:, None, None] * (k2 * eye) + k2q[:, :, None] * dsig_dq[:, None, :]
            jqd = ev * k2q[:, :, None] * k2q[:, None, :]
        else:
            c = 2.0 / 3.0 * ev
            dsig_dq = ee * k2q + c * k2 * qd
            jq = (sigma[:, None, None] * (k2 * eye) + k2q[:, :, None] * dsig_dq[:, None, :]
                  + c * (k2 * qd)[:, :, None] * k2q[:, None, :])
            jqd = c * k2q[:, :, None] * k2q[:, None, :] + c * eps[:, None, None] * (k2 * eye)
        return r, jq, jqd

    def _material(self, q, jac: bool):
        """dr/dgamma of the material Kelvin law at samples q (it does not depend on qdot or gamma), and if
        asked its q-Jacobian: full model E_v int v_xi^2 v_xixi phi_j', quasi-static
        E_v (eps(1) - eps(0)) (j pi)^2 q_j."""
        ev = self.params.Ev
        if self.model == "full":
            u = q @ self._dphi_m.T                      # v_xi at the Gauss nodes
            ux = q @ self._ddphi_m.T                    # v_xixi
            r = (ev * u * u * ux) @ self._wdphi_m
            if not jac:
                return r
            # d/dq_n: E_v int (2 u u_xi phi_n' + u^2 phi_n'') phi_j'
            a = 2.0 * ev * u * ux
            b = ev * u * u
            jq = (np.einsum("sm,mj,mn->sjn", a, self._wdphi_m, self._dphi_m, optimize=True)
                  + np.einsum("sm,mj,mn->sjn", b, self._wdphi_m, self._ddphi_m, optimize=True))
            return r, jq
        k2 = self.wavenumbers**2
        u0, u1 = q @ self._slope0, q @ self._slope1
        jump = 0.5 * (u1 * u1 - u0 * u0)                # eps(1) - eps(0)
        k2q = k2 * q
        r = (ev * jump)[:, None] * k2q
        if not jac:
            return r
        djump = u1[:, None] * self._slope1 - u0[:, None] * self._slope0
        jq = (ev * jump)[:, None, None] * (k2 * np.eye(self.n_modes)) + ev * k2q[:, :, None] * djump[:, None, :]
        return r, jq

    def restoring_samples(self, q, qdot, gamma=None, chord=None, jacobian: bool = False):
        """The restoring force at many samples, unchecked: the one function of r behind every solver's inner loop.

        :meth:`restoring_force` and :meth:`restoring_jacobians` check their inputs and call it; a solver that
        evaluates r thousands of times on arrays it built itself (harmonic balance, shooting) calls it directly.

        Parameters
        ----------
        q, qdot : numpy.ndarray, shape (n_samples, N)
            Modal coordinates and velocities (finite, float; not checked).
        gamma : float, optional
            The speed of the material Kelvin law (r = r_0 + gamma r_g); None: the model's.  Ignored under the
            paper's law.
        chord : (numpy.ndarray, numpy.ndarray), optional
            The chord slope (s, s') of each sample, shape (n_samples,) each (:meth:`chord_at`), with slope
            "total"; None with slope "w".
        jacobian : bool
            Also return dr/dq and dr/dqdot.

        Returns
        -------
        numpy.ndarray (n_samples, N), or (r, dr/dq, dr/dqdot) with the Jacobians (n_samples, N, N)
            In one pass: the stress at the quadrature nodes is formed once for r and both Jacobians.
        """
        return self._force(q, qdot, gamma, jacobian, chord)

    def restoring_dgamma_samples(self, q):
        """dr/dgamma at fixed (q, qdot) of samples q (n_samples, N), unchecked: r_g(q) under the material Kelvin
        law (r is linear in gamma there, and r_g does not depend on qdot), None under the paper's law (zero).
        :meth:`restoring_dgamma` is the checked form."""
        return self._material(q, jac=False) if self.kelvin == "material" else None

    @property
    def midspan_basis(self):
        """phi_j(1/2), shape (N,): v(1/2) = q @ midspan_basis (:meth:`midspan`)."""
        return self._xi_mid_basis

    @property
    def grid_basis(self):
        """phi_j on the fixed grid of 201 points of the span, shape (201, N): max_xi |v| = max |grid_basis @ q|
        (:meth:`spatial_max`)."""
        return self._max_basis

    def _force(self, q, qd, gamma, jac: bool, chord=None):
        """The implementation of :meth:`restoring_samples` (positional ``jac`` and ``chord``)."""
        out = (self._full if self.model == "full" else self._quasi_static)(q, qd, jac, chord)
        if self.kelvin != "material":
            return out
        g = self.gamma if gamma is None else gamma
        if not jac:
            return out + g * self._material(q, jac=False)
        r, jq, jqd = out
        rg, jg = self._material(q, jac=True)
        return r + g * rg, jq + g * jg, jqd

    def _check_speed(self, gamma):
        if gamma is None:
            return None
        if np.ndim(gamma) != 0:
            raise ValueError(f"gamma = {gamma!r} is not allowed; allowed: a scalar 0 <= gamma < 1")
        return float(check_gamma(gamma))

    def restoring_force(self, q, qdot, gamma=None, tau=None):
        """Non-linear restoring force r(q, qdot; gamma) = -<N(v), phi_j>, vectorised: (n_samples, N) -> (n_samples, N).

        ``gamma`` (default: the model's speed) enters only under the material Kelvin law; ``tau`` (scalar or
        (n_samples,)): the time of the samples, required with slope "total" (ignored otherwise)."""
        q2, qd2 = self._pair(q, qdot)
        r = self._force(q2, qd2, self._check_speed(gamma), False, self._chord_of(tau, q2.shape[0]))
        return r if np.ndim(q) == 2 else r[0]

    def restoring_jacobians(self, q, qdot, gamma=None, tau=None):
        """(dr/dq, dr/dqdot), each (n_samples, N, N) (or (N, N) for a single sample), at ``gamma`` (default the
        model's)."""
        q2, qd2 = self._pair(q, qdot)
        _, jq, jqd = self._force(q2, qd2, self._check_speed(gamma), True, self._chord_of(tau, q2.shape[0]))
        return (jq, jqd) if np.ndim(q) == 2 else (jq[0], jqd[0])

    def restoring_dgamma(self, q, qdot):
        """dr/dgamma at fixed (q, qdot), (n_samples, N) (or (N,)): zero under the paper's law, r_g(q) under the
        material law (the restoring force is linear in gamma there)."""
        q2, qd2 = self._pair(q, qdot)
        rg = self.restoring_dgamma_samples(q2)
        rg = np.zeros_like(q2) if rg is None else rg
        return rg if np.ndim(q) == 2 else rg[0]

    def damping_matrix(self, q, tau=None):
        """C_nl(q) = dr/dqdot (r is linear in qdot), symmetric positive semi-definite, (n_samples, N, N)."""
        q2 = self._samples("q", q)
        _, jqd = self.restoring_jacobians(q2, np.zeros_like(q2), tau=tau)
        return jqd if np.ndim(q) == 2 else jqd[0]

    # ------------------------------------------------------------------ first-order form
    def rhs(self, tau, y):
        """y' for y = (q, qdot): q'' = F(tau) - (G + D) qdot - K q - r(q, qdot).  y is (2N,) or (2N, m)."""
        n = self.n_modes
        y = np.asarray(y, dtype=float)
        q, qd = y[:n], y[n:]
        qs, qds = (q.T, qd.T) if y.ndim == 2 else (q[None], qd[None])
        chord = None if self.slope == "w" else self._chord(np.full(qs.shape[0], self.Omega * float(tau)))
        r = self.restoring_samples(qs, qds, chord=chord)
        lin = qds @ (self.gyroscopic + self.damping).T + qs @ self.stiffness.T
        acc = self.external_force(tau)[None] - lin - r
        acc = acc.T if y.ndim == 2 else acc[0]
        return np.concatenate([qd, acc], axis=0)

    def force_arrays(self):
        """The arrays of the compiled restoring force at many samples (:class:`beltvib.solvers.aft.ForceArrays`,
        the harmonic balance's AFT assembly) for the full model with the paper's Kelvin law and the slope of w, else
        None: the trapezoidal rule of :meth:`restoring_force` (eqs. 8, 11, 12), its nodes' slopes and weights."""
        if self.model != "full" or self.kelvin != "partial" or self.slope != "w":
            return None
        return ForceArrays(np.ascontiguousarray(self._dphi_q.T), np.ascontiguousarray(self._wdphi_q),
                           np.ascontiguousarray(self._outer_q), float(self.params.Ee), float(self.params.Ev))

    # ------------------------------------------------------------------ the fused stage function (DNS)
    def linear_operator(self):
        """L (2N, N) with y @ L = K q + (G + D) qdot for y = (q, qdot): the linear terms of eq. (10) in one product."""
        n = self.n_modes
        lin = np.empty((2 * n, n))
        lin[:n] = self.stiffness.T
        lin[n:] = (self.gyroscopic + self.damping).T
        return lin

    def stage_arrays(self, force, chord=None):
        """The arrays of the compiled stage function (:class:`beltvib.solvers.stages.StageArrays`) for the full and
        quasi-static models with the paper's Kelvin law (the cases the book sweeps), else None.

        ``force`` (2 n + 1, N) is the external force at the half steps i of a period, ``chord`` (2 n + 1, 2, 1) the
        chord slope (s, s') there (slope "total") or None.  One product y @ b gives the linear terms and the slopes at
        the quadrature nodes (or the quasi-static stress factor); the stress is then a few element-wise operations:
        the same sums as :meth:`restoring_force` (its trapezoidal rule, eqs. 8, 11, 12), regrouped.
        """
        n = self.n_modes
        force = np.ascontiguousarray(force, dtype=float)
        if force.ndim != 2 or force.shape[1] != n:
            raise ValueError(f"force has shape {force.shape}; allowed: (2 n + 1, {n})")
        lin = self.linear_operator()
        ee, ev = float(self.params.Ee), float(self.params.Ev)
        none = np.zeros(0)
        if self.kelvin != "partial" or (self.model == "full" and ee == 0.0):
            return None
        if self.model == "full":
            # sigma v_xi = (E_e / 2) u^2 (u + (2 E_v / E_e) u_tau), u = v_xi at the nodes (eqs. 8, 12)
            dt = self._dphi_q.T                                # (N, n_q): u = q @ dt
            nq = dt.shape[1]
            b = np.zeros((2 * n, 2 * nq + n))
            b[:n, :nq] = dt
            b[n:, nq:2 * nq] = (2.0 * ev / ee) * dt
            b[:, 2 * nq:] = lin
            w = np.ascontiguousarray(0.5 * ee * self._wdphi_q)
            cs = np.zeros(force.shape[0])
            cd = np.zeros(force.shape[0])
            if chord is not None:      # slope "total": u = w_xi + s, u_tau = w_xi,tau + s' (the chord at the half step)
                cs = np.ascontiguousarray(chord[:, 0, 0], dtype=float)
                cd = cs + (2.0 * ev / ee) * chord[:, 1, 0]
            return StageArrays(FULL, b, w, cs, cd, none, 0.0, force)
        if chord is not None:
            return None
        # quasi-static: sigma = E_e eps + c E_v eps' with eps = 1/2 sum (j pi)^2 q_j^2: sigma = (k2 q) . (E_e q / 2 +
        # c E_v qdot); the paper mimic adds (2 E_v / 3) eps (j pi)^2 qdot_j
        c = 1.0 if self.viscous == "derived" else 2.0 / 3.0
        b = np.zeros((2 * n, 2 * n))
        b[:, :n] = lin
        b[:n, n:] = 0.5 * ee * np.eye(n)
        b[n:, n:] = c * ev * np.eye(n)
        kind, cv = (QUASI_STATIC, 0.0) if self.viscous == "derived" else (QUASI_STATIC_PAPER, c * ev)
        return StageArrays(kind, b, np.zeros((0, n)), none, none, np.ascontiguousarray(self.wavenumbers**2), cv,
                           force)

    def stage_function(self, force, chord=None):
        """k(i, y) = y' = (qdot, q'') at the half step i of a period, y = (q, qdot) of shape (2N,), with
        q'' = F(tau_i) - (G + D) qdot - K q - r(q, qdot) (eq. 10 in the sine basis).

        ``force`` (2 n + 1, N) is the external force at the half steps i, ``chord`` (2 n + 1, 2, 1) the chord
        slope (s, s') there (slope "total") or None.  Where :meth:`stage_arrays` describes the model, k is the
        compiled :func:`beltvib.solvers.stages.stage` (the function the RK4 loop of
        :func:`beltvib.solvers.simulate.period_map` runs); every other case calls the model's restoring force.
        """
        arrays = self.stage_arrays(force, chord)
        if arrays is not None:
            return lambda i, y: stage(arrays, i, y)
        lin, n = self.linear_operator(), self.n_modes

        def k(i, y):
            r = self.restoring_samples(y[None, :n], y[None, n:], chord=None if chord is None else chord[i])[0]
            return np.concatenate((y[n:], force[i] - y @ lin - r))
        return k

    # ------------------------------------------------------------------ outputs
    def displacement(self, q, xi):
        """v(xi) = sum_j q_j phi_j(xi) for samples q (n_samples, N) -> (n_samples, n_xi)."""
        q2 = self._samples("q", q)
        return q2 @ sine_basis(self.n_modes, xi).T

    def midspan(self, q):
        """v(1/2) for samples q (n_samples, N) -> (n_samples,)."""
        return self._samples("q", q) @ self._xi_mid_basis

    def spatial_max(self, q):
        """max over xi (fixed grid of 201 points) of |v(xi)| for each sample -> (n_samples,)."""
        return np.max(np.abs(self._samples("q", q) @ self._max_basis.T), axis=1)

    def power_input(self, tau, qdot):
        """Power of the external force, qdot . F(tau), per sample."""
        qd2 = self._samples("qdot", qdot)
        return np.sum(qd2 * self.external_force(np.broadcast_to(tau, qd2.shape[:1])), axis=1)

    def dissipation(self, q, qdot, tau=None):
        """Dissipated power qdot . (D + C_nl(q)) qdot >= 0 per sample (gyroscopic and elastic terms do no net work);
        under the material law plus gamma qdot . r_g(q) (not sign-definite per sample; "How the solvers work");
        ``tau`` as in :meth:`restoring_force` (slope "total": C_nl of the total slope)."""
        q2, qd2 = self._pair(q, qdot)
        c = self.damping_matrix(q2, tau)
        out = np.einsum("sj,sjn,sn->s", qd2, c, qd2) + self.linear_damping * np.sum(qd2**2, axis=1)
        if self.kelvin == "material":
            out = out + self.gamma * np.sum(qd2 * self._material(q2, jac=False), axis=1)
        return out

    def linear_response(self):
        """Complex amplitude Q of the linear steady state q = Q e^{i Omega tau} + cc (r omitted):
        (-Omega^2 M + i Omega (G + D) + K) Q = f."""
        om = self.Omega
        a = -om**2 * self.mass + 1j * om * (self.gyroscopic + self.damping) + self.stiffness
        return np.linalg.solve(a, self.forcing)
