"""Solvability coefficients of the multiple-scales analysis (eqs. 26-35, 57-58) and the forcing f_k (eq. 32).

The single-mode solvability condition (28), with the viscous projection kept apart, reads

    -i s A' + (3 E_e m_2k + 2 i omega_k E_v m_2k^v + 2 gamma E_v m_2k^g) A^2 conj(A) + f_k e^{i mu T_1} = 0,

s = 2 omega_k m_k + g_k; m_2k^g enters under the material Kelvin law only.  Every coefficient exists twice, a
closed form and a Gauss-Legendre quadrature of the inner products (29)-(32); the tests keep the two equal.  For the
full model m_2k^v = m_2k; for the quasi-static stretch ``viscous="derived"`` gives m_2k^v = -|int psi_k'^2|^2 / 2
and ``viscous="paper"`` the paper's reuse of m_2k.  The derivations (the two viscous projections, the material
law's m_2k^g) are in the book, "How the solvers work", section "The single-mode coefficients".

Main entry points
-----------------
:func:`coefficients` -> :class:`Coefficients`
    m_k, g_k, m_2k, m_2k^v, m_2k^g at one or many speeds, closed form or quadrature.
:func:`forcing`
    the modal forcing f_k of (32).
:func:`operators`, :func:`material_operators`
    the operators M_1k, M_2k of (26)-(27), (57) and their material-law parts M_1k^g, M_2k^g on a grid of xi.

Examples
--------
>>> from beltvib.theory.coefficients import coefficients
>>> c = coefficients(1, 0.2)
>>> bool(abs(c.m2k - coefficients(1, 0.2, method="quadrature").m2k) < 1e-8 * abs(c.m2k))
True
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.excitation import forcing_shape, forcing_shape_unchecked
from ..model.modes import gauss_legendre, inner, mode_shape, omega, omega_unchecked
from ..model.parameters import (FORCING_CONVENTIONS, KELVIN_LAWS, MODELS, VISCOUS_CHOICES, BeltParameters,
                                check_choice, check_gamma, check_mode_number, check_nonnegative, check_positive)

__all__ = ["Coefficients", "coefficients", "coefficients_unchecked", "forcing", "forcing_unchecked", "operators",
           "material_operators", "METHODS"]

METHODS = ("closed-form", "quadrature")

_QUADRATURE_NODES = 96


@dataclass(frozen=True)
class Coefficients:
    """Coefficients of the solvability condition (28) for mode k, arrays broadcast over gamma."""

    k: int
    gamma: np.ndarray
    model: str
    omega: np.ndarray        # omega_k, eq. (23)
    m_k: np.ndarray          # <M psi_k, psi_k>, eq. (29)
    g_k: np.ndarray          # -i <G psi_k, psi_k>, eq. (30)
    m2k: np.ndarray          # <M_2k, psi_k>, eq. (31) with (27) or (57): multiplies 3 E_e
    m2k_viscous: np.ndarray  # the projection multiplying 2 i omega_k E_v
    m2k_gamma: np.ndarray    # <M_2k^g, psi_k>, multiplying 2 gamma E_v under the material law (complex)

    @property
    def s(self):
        """s = 2 omega_k m_k + g_k, the factor of A' in (37)."""
        return 2.0 * self.omega * self.m_k + self.g_k

    def viscous_factor(self, kelvin: str = "partial"):
        """The coefficient of E_v A^2 conj(A) in (28): 2 i omega_k m_2k^v, plus 2 gamma m_2k^g for ``"material"``."""
        check_choice("kelvin", kelvin, KELVIN_LAWS)
        out = 2j * self.omega * self.m2k_viscous
        return out + 2.0 * self.gamma * self.m2k_gamma if kelvin == "material" else out


def _sin_k_pi_gamma(k, gamma):
    """sin(k pi gamma) without cancellation near its zeros gamma -> 1 (and gamma = j / k for dyadic j / k).

    sin(k pi gamma) = (-1)^(k+1) sin(pi u), u = k (1 - gamma) for gamma >= 1/2 (1 - gamma exact,
    Sterbenz), u = k gamma below; then sin(pi u) = (-1)^m sin(pi (u - m)) with m the integer nearest u.
    The plain np.sin(k * np.pi * gamma) carries an absolute rounding error ~ k pi eps, which is all of
    sin(k pi gamma) ~ k pi (1 - gamma) when 1 - gamma ~ eps (relative error 1e-4 at 1 - 1e-12).
    """
    upper = gamma >= 0.5
    u = np.where(upper, k * (1.0 - gamma), k * gamma)
    m = np.round(u)
    sign = np.where(m % 2, -1.0, 1.0) * np.where(upper, 1.0 if k % 2 else -1.0, 1.0)
    return sign * np.sin(np.pi * (u - m))


def _sinc_k(k, gamma):
    """sin(k pi gamma) / (pi gamma), finite at gamma = 0 (value k), accurate as gamma -> 1."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(gamma >= 0.5, _sin_k_pi_gamma(k, gamma) / (np.pi * gamma), k * np.sinc(k * gamma))


# j_1(h) = (sin h - h cos h) / h^2 = sum_{n >= 1} (-1)^(n+1) 2n h^(2n-1) / (2n+1)!  (spherical Bessel)
_J1_SERIES = np.array([(-1) ** (n + 1) * 2 * n / float(np.prod(np.arange(1, 2 * n + 2))) for n in range(1, 12)])


def _j1(h, sin_h, cos_h):
    """Spherical Bessel j_1(h) = (sin h - h cos h) / h^2 (h != 0), given sin h and cos h: its series for
    |h| < 1 (the direct form loses 3 / h^2 digits there: sin h and h cos h agree to h^3 / 3), the direct
    form beyond (error < 6 eps)."""
    out = (sin_h - h * cos_h) / (h * h)
    small = np.abs(h) < 1.0
    if np.any(small):
        hs = h[small]
        h2 = hs * hs
        series = np.zeros_like(hs)
        for c in _J1_SERIES[::-1]:
            series = series * h2 + c
        out[small] = hs * series
    return out


def _e0_e1(k, gamma):
    """E_n(l) = int_0^1 xi^n e^{i l xi} d xi (n = 0, 1) at l1 = k pi (1 - gamma) and l2 = -k pi (1 + gamma),
    without cancellation: with h = l / 2, E_0 = e^{i h} sin(h) / h and E_1 = e^{i h} [sin(h) / h + i j_1(h)] / 2,
    equal to (e^{i l} - 1) / (i l) and e^{i l} / (i l) + (e^{i l} - 1) / l^2 but accurate as l1 -> 0
    (gamma -> 1; 1 - gamma is exact for gamma >= 1/2).  h2 = h1 - k pi, so sin, cos and e^{i h} at h2 are
    (-1)^k times those at h1: one sine and one cosine per speed."""
    h1 = np.atleast_1d(0.5 * k * np.pi * (1.0 - gamma))
    h2 = np.atleast_1d(-0.5 * k * np.pi * (1.0 + gamma))
    s1, c1 = np.sin(h1), np.cos(h1)
    sign = -1.0 if k % 2 else 1.0
    s2, c2 = sign * s1, sign * c1
    rot1 = c1 + 1j * s1
    sinc1, sinc2 = s1 / h1, s2 / h2
    e0 = (rot1 * sinc1, sign * rot1 * sinc2)
    e1 = (0.5 * rot1 * (sinc1 + 1j * _j1(h1, s1, c1)), 0.5 * sign * rot1 * (sinc2 + 1j * _j1(h2, s2, c2)))
    shape = np.shape(gamma)
    return tuple(v.reshape(shape) for v in e0), tuple(v.reshape(shape) for v in e1)


def _closed_form(k, gamma, model, viscous):
    b = k * np.pi
    m_k = np.ones_like(gamma)                       # eq. (33)
    g_k = 2.0 * b * gamma**2                        # eq. (34)
    if model == "full":
        m2k = -0.25 * b**4 * (3 + 2 * gamma**2 + 3 * gamma**4)  # eq. (35)
        m2k_v = m2k
        m2k_g = -0.25j * b**5 * gamma * (7 + 6 * gamma**2 + 3 * gamma**4)  # material law ("How the solvers work")
    else:
        # int |psi'|^2 = b^2 (1 + gamma^2);  |int psi'^2|^2 = b^2 sin^2(b gamma) / gamma^2
        abs_p2_sq = b**2 * (np.pi * _sinc_k(k, gamma)) ** 2
        m2k = -(b**2 * (1 + gamma**2)) ** 2 / 3.0 - abs_p2_sq / 6.0  # eq. (58), finite at gamma = 0
        m2k_v = m2k if viscous == "paper" else -0.5 * abs_p2_sq
        m2k_g = -1j * b * gamma * abs_p2_sq     # -i b^3 sin^2(b gamma) / gamma, finite at gamma = 0
    return m_k, g_k, m2k, m2k_v, m2k_g


def _span_integrals(k, gamma, n):
    """int_0^1 |psi_k'|^2 and int_0^1 psi_k'^2 by Gauss-Legendre quadrature, shape of gamma."""
    xi, w = gauss_legendre(n)
    p = mode_shape(k, np.asarray(gamma)[..., None], xi, derivative=1)
    return np.sum(p * np.conj(p) * w, axis=-1), np.sum(p * p * w, axis=-1)


def operators(k, gamma, xi, model: str = "full", viscous: str = "derived", n_quadrature: int = _QUADRATURE_NODES):
    """The non-linear spatial operators of eq. (25) evaluated at ``xi``: (M_1k, M_2k, M_2k^v).

    N(v_0) = (E_e + 2 i omega_k E_v) M_1k A^3 e^{3 i omega_k T0}
             + (3 E_e M_2k + 2 i omega_k E_v M_2k^v) A^2 conj(A) e^{i omega_k T0} + ...
    Full model: M_1k = (3/2) psi'^2 psi'' (26), M_2k = M_2k^v = (1/2)(psi'^2 conj(psi'') + 2 |psi'|^2 psi'') (27).
    Quasi-static stretch: M_1k = (1/2) psi'' int psi'^2, M_2k of eq. (57), and M_2k^v = (1/2) conj(psi'') int psi'^2
    (``viscous="derived"``) or M_2k^v = M_2k (``"paper"``).  ``gamma`` and ``xi`` broadcast (e.g. gamma[:, None]).
    """
    k = check_mode_number(k)
    gamma = check_gamma(gamma)
    check_choice("model", model, MODELS)
    check_choice("viscous", viscous, VISCOUS_CHOICES)
    p = mode_shape(k, gamma, xi, derivative=1)
    q = mode_shape(k, gamma, xi, derivative=2)
    if model == "full":
        M2 = 0.5 * (p**2 * np.conj(q) + 2.0 * p * np.conj(p) * q)   # eq. (27)
        return 1.5 * p**2 * q, M2, M2                                 # eq. (26)
    int_pp, int_p2 = _span_integrals(k, gamma, check_mode_number(n_quadrature, "n_quadrature"))  # shape of gamma
    M2 = q * int_pp / 3.0 + np.conj(q) * int_p2 / 6.0                 # eq. (57)
    # derived: Ev d/dtau (1/2 int v_xi^2) v_xi_xi -> i omega Ev conj(q) int p^2 A^2 conj(A) = 2 i omega Ev M2v
    M2v = M2 if viscous == "paper" else 0.5 * np.conj(q) * int_p2
    return 0.5 * q * int_p2, M2, M2v


def _third_derivative(k, gamma, xi):
    """psi^(3) = sqrt2 e^{i a xi} [-i a (a^2 + 3 b^2) sin(b xi) - b (3 a^2 + b^2) cos(b xi)], a = b gamma, b = k pi."""
    b = k * np.pi
    a = b * gamma
    return np.sqrt(2.0) * np.exp(1j * a * xi) * (-1j * a * (a**2 + 3 * b**2) * np.sin(b * xi)
                                                 - b * (3 * a**2 + b**2) * np.cos(b * xi))


def material_operators(k, gamma, xi, model: str = "full"):
    """The operators of the material-derivative Kelvin law in (25), evaluated at ``xi``: (M_1k^g, M_2k^g).

    N_gamma(v_0) = gamma E_v [M_1k^g A^3 e^{3 i omega_k T0} + 2 M_2k^g A^2 conj(A) e^{i omega_k T0}] + cc.
    Full model: M_1k^g = d/dxi(psi'^2 psi'') = 2 psi' psi''^2 + psi'^2 psi^(3), M_2k^g = d M_2k / dxi with M_2k
    of (27).  Quasi-static stretch (the span average of eps_xi is eps(1) - eps(0)):
    M_1k^g = (1/2) [psi'^2]_0^1 psi'', M_2k^g = (1/4) [psi'^2]_0^1 conj(psi'') + (1/2) [|psi'|^2]_0^1 psi''.
    The same for either ``viscous`` choice (that choice concerns only the d/dtau part).  ``gamma`` and ``xi`` broadcast.
    """
    k = check_mode_number(k)
    gamma = check_gamma(gamma)
    check_choice("model", model, MODELS)
    p = mode_shape(k, gamma, xi, derivative=1)
    q = mode_shape(k, gamma, xi, derivative=2)
    if model == "full":
        r = _third_derivative(k, gamma, xi)
        m1 = 2.0 * p * q * q + p * p * r
        # d/dxi of (1/2)(p^2 conj(q) + 2 p conj(p) q)
        m2 = (p * q * np.conj(q) + 0.5 * p * p * np.conj(r) + (q * np.conj(p) + p * np.conj(q)) * q
              + p * np.conj(p) * r)
        return m1, m2
    p0, p1 = mode_shape(k, gamma, 0.0, derivative=1), mode_shape(k, gamma, 1.0, derivative=1)
    jump_p2 = p1 * p1 - p0 * p0
    jump_pp = (p1 * np.conj(p1) - p0 * np.conj(p0)).real
    return 0.5 * jump_p2 * q, 0.25 * jump_p2 * np.conj(q) + 0.5 * jump_pp * q


def _quadrature(k, gamma, model, viscous, n):
    xi, w = gauss_legendre(n)
    g = gamma[..., None]
    psi = mode_shape(k, g, xi)
    p = mode_shape(k, g, xi, derivative=1)
    m_k = inner(psi, psi, w)                               # eq. (29), M = I
    g_k = -1j * inner(2.0 * g * p, psi, w)                 # eq. (30), G = 2 gamma d/dxi
    _, M2, M2v = operators(k, g, xi, model, viscous, n)
    _, M2g = material_operators(k, g, xi, model)
    return m_k, g_k, inner(M2, psi, w), inner(M2v, psi, w), inner(M2g, psi, w)  # eq. (31)


def coefficients(k, gamma, model: str = "full", method: str = "closed-form", viscous: str = "derived",
                 n_quadrature: int = _QUADRATURE_NODES) -> Coefficients:
    """Solvability coefficients m_k, g_k, m_2k (and the viscous projection) of mode k, eqs. (29)-(35), (57)-(58).

    Parameters
    ----------
    k : int
        Mode number (positive integer).
    gamma : float or array_like
        Transport speeds, 0 <= gamma < 1.
    model : {"full", "quasi-static"}
        Full Kelvin non-linearity (27) or the quasi-static stretch (57).
    method : {"closed-form", "quadrature"}
        Closed forms (real arrays) or Gauss-Legendre quadrature of the inner products (complex
        arrays; their imaginary parts vanish to rounding).
    viscous : {"derived", "paper"}
        Quasi-static model only: our projection of the viscous term, or the paper's reuse of (57).

    n_quadrature : int
        Gauss-Legendre nodes of ``method="quadrature"``.

    Returns
    -------
    Coefficients
        Arrays of gamma's shape.  ``m2k_gamma`` (the material-law projection) is always returned; whether it
        enters is the law's choice (:meth:`Coefficients.viscous_factor`).

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    k = check_mode_number(k)
    gamma = check_gamma(gamma)
    check_choice("model", model, MODELS)
    check_choice("method", method, METHODS)
    check_choice("viscous", viscous, VISCOUS_CHOICES)
    if method == "closed-form":
        return coefficients_unchecked(k, gamma, model, viscous)
    m_k, g_k, m2k, m2k_v, m2k_g = _quadrature(k, gamma, model, viscous,
                                              check_mode_number(n_quadrature, "n_quadrature"))
    return Coefficients(k=k, gamma=gamma, model=model, omega=omega_unchecked(k, gamma), m_k=m_k, g_k=g_k,
                        m2k=m2k, m2k_viscous=m2k_v, m2k_gamma=m2k_g)


def coefficients_unchecked(k, gamma, model, viscous) -> Coefficients:
    """The closed-form :func:`coefficients` without its input checks, for inner loops whose inputs are already
    validated (:func:`beltvib.theory.response.slow_flow_coefficients` after :func:`~beltvib.theory.response.response`
    checked them).

    The caller guarantees what :func:`coefficients` checks: ``k`` a positive int, ``gamma`` a float array with
    0 <= gamma < 1, ``model`` one of :data:`MODELS`, ``viscous`` one of :data:`VISCOUS_CHOICES`.  Nothing is
    checked here; call :func:`coefficients` anywhere else (``benchmarks/checked_entries.py`` measures the
    difference).
    """
    m_k, g_k, m2k, m2k_v, m2k_g = _closed_form(k, gamma, model, viscous)
    return Coefficients(k=k, gamma=gamma, model=model, omega=omega_unchecked(k, gamma), m_k=m_k, g_k=g_k,
                        m2k=m2k, m2k_viscous=m2k_v, m2k_gamma=m2k_g)


def forcing(k, gamma, e1=BeltParameters.E1_PAPER, r1=BeltParameters.R1_PAPER, method: str = "closed-form",
            convention: str = "derived", n_quadrature: int = _QUADRATURE_NODES):
    """Modal forcing f_k = <f_0, psi_k>, eq. (32), with f_0 from eq. (5) and Omega = gamma / r1 (eq. 6).

    Closed form: with sin(k pi xi) exp(-i k pi gamma xi) = (e^{i l1 xi} - e^{i l2 xi}) / 2i,
    l1 = k pi (1 - gamma), l2 = -k pi (1 + gamma) (never zero for gamma < 1),
    f_k = P e1 Omega^2 sqrt(2) [J_1 - 2 i r1 J_0], J_n = int_0^1 xi^n sin(k pi xi) e^{-i k pi gamma xi} d xi,
    J_n = [E_n(l1) - E_n(l2)] / 2i, E_n(l) = int_0^1 xi^n e^{i l xi} d xi in a half-angle form that stays
    accurate to a few eps as gamma -> 1 (l1 -> 0; the plain (e^{i l} - 1) / (i l) lost all digits there).

    Parameters
    ----------
    k : int
        Mode number (positive integer).
    gamma : float or array_like
        Transport speeds, 0 <= gamma < 1.
    e1, r1 : float or array_like
        Pulley eccentricity (>= 0) and radius (> 0) over the span length; they broadcast with gamma.
    method : {"closed-form", "quadrature"}
        The closed form above or Gauss-Legendre quadrature of <f_0, psi_k> (``n_quadrature`` nodes).
    convention : {"derived", "printed"}
        The prefactor P (:func:`beltvib.model.excitation.forcing_prefactor`): the force derived from the end
        motion, or eq. (5) as printed.
    n_quadrature : int
        Nodes of ``method="quadrature"``.

    Returns
    -------
    numpy.ndarray
        Complex f_k, of the broadcast shape of gamma, e1 and r1.

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    k = check_mode_number(k)
    gamma = check_gamma(gamma)
    e1 = check_nonnegative("e1", e1)
    r1 = check_positive("r1", r1)
    check_choice("method", method, METHODS)
    check_choice("convention", convention, FORCING_CONVENTIONS)
    if method == "quadrature":
        xi, w = gauss_legendre(check_mode_number(n_quadrature, "n_quadrature"))
        g = gamma[..., None]
        f0 = forcing_shape(xi, g, e1[..., None] if e1.ndim else e1, r1[..., None] if r1.ndim else r1, convention)
        return inner(f0, mode_shape(k, g, xi), w)
    return forcing_unchecked(k, gamma, e1, r1, convention)


def forcing_unchecked(k, gamma, e1, r1, convention):
    """The closed-form :func:`forcing` without its input checks, for inner loops whose inputs are already
    validated (the slow flows of :mod:`beltvib.theory.response` and :mod:`beltvib.theory.multimode`, once per speed).

    The caller guarantees what :func:`forcing` checks: ``k`` a positive int, 0 <= ``gamma`` < 1 (float or float
    array), ``e1`` >= 0, ``r1`` > 0 and ``convention`` one of :data:`beltvib.model.parameters.FORCING_CONVENTIONS`.
    Nothing is checked here; call :func:`forcing` anywhere else (``benchmarks/checked_entries.py`` measures the
    difference).
    """
    # f_0 = P e1 Omega^2 (xi - 2 i r1) = slope * xi + f0_at
    f0_at = forcing_shape_unchecked(np.float64(0.0), gamma, e1, r1, convention)        # P e1 Omega^2 (-2 i r1)
    slope = forcing_shape_unchecked(np.float64(1.0), gamma, e1, r1, convention) - f0_at  # P e1 Omega^2
    # sin(k pi xi) e^{-i k pi gamma xi} = (e^{i l1 xi} - e^{i l2 xi}) / 2i; l1 = k pi (1 - gamma) -> 0 as
    # gamma -> 1, where the textbook forms (e^{i l} - 1) / (i l) cancel (relative error ~ eps / l1):
    # E_0, E_1 in the half-angle form instead, with 1 - gamma exact for gamma >= 1/2.
    (e0_1, e0_2), (e1_1, e1_2) = _e0_e1(k, gamma)
    j0 = (e0_1 - e0_2) / 2j        # J_0 = int sin(k pi xi) e^{-i k pi gamma xi}
    j1 = (e1_1 - e1_2) / 2j        # J_1 = int xi sin(k pi xi) e^{-i k pi gamma xi}
    return np.sqrt(2.0) * (slope * j1 + f0_at * j0)
