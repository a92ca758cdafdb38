"""The boundary-value problem of the linear moving-belt operator at one frequency, by two routes.

    L_W[w] = -W^2 w + i W G w + K w = g(xi),   w(0) = w(1) = 0,   G = 2 gamma d/dxi,
    K = (gamma^2 - 1) d^2/dxi^2   (eq. 16, M = I).

* :func:`modal_response`: the modal sum over the complex modes psi_n, n = +-1, +-2, ... (eqs. 23-24,
  Wickert & Mote 1990) with the state-space normalisation s_n = 2 n pi (:func:`modal_weight`), or the
  printed denominators of (71)-(72) (``normalization="printed"``);
* :func:`direct_response`: variation of parameters with the impulse response of the constant-coefficient
  operator (no modes), Gauss-Legendre quadrature of the convolution.

General: used by the first-order correction (:mod:`beltvib.theory.correction`, eqs. 66-72) and by the
validation chapters for the exact linear forced response (W = Omega, g = f_0 of eq. 5).  The
derivation of the normalisation is in the book, "How the solvers work", section "The first-order correction".
"""
from __future__ import annotations

import numbers

import numpy as np

from .coefficients import coefficients
from ..model.modes import gauss_legendre, inner, mode_shape, omega
from ..model.parameters import check_choice, check_finite, check_gamma, check_mode_number

__all__ = ["signed_frequency", "signed_mode", "modal_weight", "modal_factors", "modal_response", "direct_response",
           "modal_coordinate", "profile_coordinate", "nodal_coordinate", "check_signed_mode", "check_scalar_gamma",
           "check_xi", "NORMALIZATIONS"]

#: ``"state-space"``: the Wickert-Mote normalisation; ``"printed"``: (71)-(72) as printed.
NORMALIZATIONS = ("state-space", "printed")


def check_signed_mode(n, name: str = "n") -> int:
    """A non-zero integer mode index n = +-1, +-2, ... (sign = direction of the frequency)."""
    allowed = "a non-zero integer (+-1, +-2, ...)"
    if isinstance(n, bool) or not isinstance(n, numbers.Real):
        raise ValueError(f"{name} = {n!r} is not allowed; allowed: {allowed}")
    try:
        magnitude = check_mode_number(abs(n), name)
    except ValueError:
        raise ValueError(f"{name} = {n!r} is not allowed; allowed: {allowed}") from None
    return magnitude if n > 0 else -magnitude


def check_scalar_gamma(gamma) -> float:
    """A scalar speed 0 <= gamma < 1 as a float, else ValueError naming ``gamma``."""
    if np.ndim(gamma) != 0:
        raise ValueError(f"gamma = {gamma!r} is not allowed; allowed: a scalar 0 <= gamma < 1")
    return float(check_gamma(gamma))


def _check_callable(name, g):
    if not callable(g):
        raise ValueError(f"{name} = {g!r} is not allowed; allowed: a callable g(xi) returning an array like xi")


def check_xi(xi):
    """Finite positions xi on the span as an array, else ValueError naming ``xi``."""
    return check_finite("xi", xi, "finite real numbers (the span is 0 <= xi <= 1)")


def _check_problem(g, W, gamma, xi):
    """The arguments of :func:`modal_response` and :func:`direct_response` checked: (W, gamma, xi)."""
    _check_callable("g", g)
    return float(check_finite("W", W, "a finite real frequency")), check_scalar_gamma(gamma), check_xi(xi)


def signed_frequency(n, gamma):
    """omega_n = n pi (1 - gamma^2) for signed n: eq. (23) for n >= 1, omega_{-n} = -omega_n."""
    n = check_signed_mode(n)
    return np.sign(n) * omega(abs(n), gamma)


def signed_mode(n, gamma, xi, derivative: int = 0):
    """psi_n of eq. (24) for n >= 1 and psi_{-n} = conj(psi_n); ``derivative`` 0, 1 or 2 in xi."""
    n = check_signed_mode(n)
    shape = mode_shape(abs(n), gamma, xi, derivative=derivative)
    return shape if n > 0 else np.conj(shape)


def modal_weight(n, gamma):
    """s_n = 2 omega_n m_n + g_n = 2 omega_n <psi_n, psi_n> - i <G psi_n, psi_n> for signed n (= 2 n pi).

    <A phi_n, phi_n> = omega_n s_n is the state-space normalisation.  For n <= -1: m_{-n} = m_n,
    g_{-n} = -g_n, omega_{-n} = -omega_n, so s_{-n} = -s_n (from eqs. 29-30 with psi_{-n} = conj psi_n).
    """
    n = check_signed_mode(n)
    return np.sign(n) * coefficients(abs(n), gamma).s


def modal_factors(n, W, gamma):
    """1 / (s_n (omega_n - W)) for an array of signed n: the weights of the state-space modal sum
    w = sum_n <g, psi_n> psi_n / (s_n (omega_n - W)) of :func:`modal_response` (one source for both it and the
    second-order multi-mode theory, :mod:`beltvib.theory.multimode`).  ``inf`` where W = omega_n (the caller
    excludes n)."""
    n = np.atleast_1d(np.asarray(n))
    gamma = check_scalar_gamma(gamma)
    W = float(check_finite("W", W, "a finite real frequency"))
    s = np.array([float(modal_weight(int(v), gamma)) for v in n.ravel()]).reshape(n.shape)
    om = np.array([float(signed_frequency(int(v), gamma)) for v in n.ravel()]).reshape(n.shape)
    with np.errstate(divide="ignore"):
        return 1.0 / (s * (om - W))


def _default_nodes(n_modes, frequency_bound):
    """Gauss-Legendre nodes resolving exp(i kappa xi) for |kappa| up to the highest mode and forcing."""
    return int(2.0 * np.pi * n_modes + 2.0 * frequency_bound) + 64


def modal_response(g, W, gamma, xi, n_modes: int = 48, exclude=(), normalization: str = "state-space",
                   n_quadrature: int | None = None):
    """Forced response w(xi) of L_W[w] = g by the modal sum over n = +-1, ..., +-n_modes (eqs. 71-72 corrected).

    Parameters
    ----------
    g : callable
        ``g(xi)`` -> complex array, the forcing shape.
    W : float
        Fast frequency of the forcing (finite real).
    gamma : float
        Transport speed, 0 <= gamma < 1 (scalar).
    xi : array_like
        Points where w is returned.
    n_modes : int
        Modes n = +-1 ... +-n_modes are summed.
    exclude : iterable of int
        Signed indices left out of the sum (the resonant n with omega_n = W: its coefficient is
        0/0 once the forcing has been made orthogonal to psi_n).
    normalization : {"state-space", "printed"}
        ``"state-space"``: <g, psi_n> psi_n / (s_n (omega_n - W)) (derived);
        ``"printed"``: <g, psi_n> psi_n / (1 - W / omega_n), (71)-(72) as printed.
    n_quadrature : int, optional
        Gauss-Legendre nodes for the projections <g, psi_n> (default: enough for the highest mode).

    Returns
    -------
    ndarray
        w at ``xi`` (complex).

    Raises
    ------
    ValueError
        On invalid input, or if a non-excluded denominator vanishes (W = omega_n).
    """
    W, gamma, xi = _check_problem(g, W, gamma, xi)
    n_modes = check_mode_number(n_modes, "n_modes")
    check_choice("normalization", normalization, NORMALIZATIONS)
    excluded = {check_signed_mode(n, "exclude") for n in exclude}
    if n_quadrature is None:
        n_quadrature = _default_nodes(n_modes, abs(W) / (1.0 - gamma))
    nodes, weights = gauss_legendre(check_mode_number(n_quadrature, "n_quadrature"))
    g_nodes = np.asarray(g(nodes), dtype=complex)
    if g_nodes.shape != nodes.shape:
        raise ValueError(f"g = {g!r} is not allowed; allowed: g(xi) returns an array of the shape of xi "
                         f"(got {g_nodes.shape} for {nodes.shape})")
    w = np.zeros(np.shape(xi), dtype=complex)
    for m in range(1, n_modes + 1):
        psi_m_nodes = mode_shape(m, gamma, nodes)
        psi_m_xi = mode_shape(m, gamma, xi)
        for n, psi_nodes, psi_xi in ((m, psi_m_nodes, psi_m_xi), (-m, np.conj(psi_m_nodes), np.conj(psi_m_xi))):
            if n in excluded:
                continue
            om = float(signed_frequency(n, gamma))
            if abs(om - W) <= 1e-12 * max(abs(W), abs(om)):
                raise ValueError(f"W = {W!r} is not allowed; allowed: W != omega_n = {om!r} (n = {n}); "
                                 f"exclude n = {n} after making g orthogonal to psi_{n}")
            if normalization == "state-space":
                factor = modal_factors(n, W, gamma)[0]
            else:
                factor = 1.0 / (1.0 - W / om)
            w += inner(g_nodes, psi_nodes, weights) * psi_xi * factor
    return w


def _resonant_index(W, gamma):
    """Signed n with omega_n = W (to 1e-10 relative), or None."""
    unit = np.pi * (1.0 - gamma**2)
    ratio = W / unit
    n = int(np.rint(ratio))
    if n != 0 and abs(ratio - n) <= 1e-10 * max(1.0, abs(ratio)):
        return n
    return None


def _impulse_response(t, W, gamma):
    """K(t) with L_W[K] = 0, K(0) = 0, (gamma^2 - 1) K'(0) = 1: (e^{r1 t} - e^{r2 t}) / ((gamma^2 - 1)(r1 - r2)).

    r_j = i lambda_j are the roots of (gamma^2 - 1) r^2 + 2 i W gamma r - W^2 = 0: lambda_1 = W / (1 - gamma),
    lambda_2 = -W / (1 + gamma); written with expm1 so that W = 0 (K = t / (gamma^2 - 1)) is exact.
    """
    r2 = -1j * W / (1.0 + gamma)
    d = 2j * W / (1.0 - gamma**2)          # r1 - r2
    z = d * t
    with np.errstate(invalid="ignore", divide="ignore"):
        phi1 = np.where(z == 0, 1.0, np.expm1(z) / np.where(z == 0, 1.0, z))
    return np.exp(r2 * t) * t * phi1 / (gamma**2 - 1.0)


def direct_response(g, W, gamma, xi, n_quadrature: int = 96):
    """Direct solution of L_W[w] = g, w(0) = w(1) = 0, by variation of parameters (no modes).

    w(xi) = int_0^xi K(xi - eta) g(eta) d eta + C K(xi), with the impulse response K of
    :func:`_impulse_response` and C from w(1) = 0.  The convolution is integrated by Gauss-Legendre
    quadrature on (0, xi) (smooth integrand, spectral accuracy).

    At an eigenfrequency, W = omega_m, K(1) = 0 and K is proportional to psi_m: the problem is
    solvable only if <g, psi_m> = 0 (L_W is self-adjoint for real W); then C is fixed by the zero
    state-space coordinate along phi_m, <w, 2 i omega_m psi_m + G psi_m> = 0, which is the solution
    the modal sum without n = m returns.

    Parameters
    ----------
    g : callable
        ``g(xi)`` -> complex array (vectorised), the forcing shape.
    W : float
        Fast frequency (finite real).
    gamma : float
        Transport speed, 0 <= gamma < 1 (scalar).
    xi : array_like
        Points in [0, 1] where w is returned.
    n_quadrature : int
        Gauss-Legendre nodes of each convolution integral.

    Returns
    -------
    ndarray
        w at ``xi`` (complex).

    Raises
    ------
    ValueError
        On invalid input, or at an eigenfrequency when g is not orthogonal to psi_m (no bounded
        solution: the response grows secularly).
    """
    W, gamma, xi = _check_problem(g, W, gamma, xi)
    if np.any((xi < 0) | (xi > 1)):
        raise ValueError(f"xi = {xi!r} is not allowed; allowed: 0 <= xi <= 1")
    nodes, weights = gauss_legendre(check_mode_number(n_quadrature, "n_quadrature"))

    def particular(x):
        x = np.asarray(x, dtype=float)
        eta = x[..., None] * nodes
        vals = np.asarray(g(eta), dtype=complex)
        return np.sum(_impulse_response(x[..., None] - eta, W, gamma) * vals * weights, axis=-1) * x

    m = _resonant_index(W, gamma)
    k1 = _impulse_response(1.0, W, gamma)
    if m is None:
        c = -particular(1.0) / k1
        return particular(xi) + c * _impulse_response(xi, W, gamma)
    # eigenfrequency: solvability and the normalisation along phi_m
    gq, wq = gauss_legendre(max(n_quadrature, 96))
    g_q = np.asarray(g(gq), dtype=complex)
    psi = signed_mode(m, gamma, gq)
    overlap = inner(g_q, psi, wq)
    size = np.sqrt(np.sum(np.abs(g_q) ** 2 * wq))
    if abs(overlap) > 1e-9 * max(size, 1e-300):
        raise ValueError(f"W = {W!r} is not allowed for this g: W = omega_{m} and <g, psi_{m}> = {overlap:.6g} != 0 "
                         f"(no bounded solution; allowed: W != omega_n, or g orthogonal to psi_{m})")
    chi = 2j * signed_frequency(m, gamma) * psi + 2.0 * gamma * signed_mode(m, gamma, gq, derivative=1)
    wp_q = particular(gq)
    kq = _impulse_response(gq, W, gamma)
    c = -inner(wp_q, chi, wq) / inner(kq, chi, wq)
    return particular(xi) + c * _impulse_response(xi, W, gamma)


def modal_coordinate(g, W, gamma, n, n_quadrature: int = 120):
    """The phi_n coordinate of the exact (direct, mode-free) solution w of L_W[w] = g, w(0) = w(1) = 0.

    With u = [i W w, w] and the A-orthogonal eigenvectors phi_n = [i omega_n psi_n, psi_n] ("How the solvers work"),

        c_n = <A u, phi_n> / <A phi_n, phi_n> = (W omega_n <w, psi_n> + <w, K psi_n>) / (omega_n s_n),

    K psi_n = (gamma^2 - 1) psi_n'' (K is real symmetric), inner products by Gauss-Legendre on the
    :func:`direct_response` values.  The modal sum says c_n = <g, psi_n> / (s_n (omega_n - W)); first-order
    multiple scales keeps exactly this coefficient for n = k (the psi_k amplitude (alpha/2) e^{-i theta} of
    eq. 64 at E_e = E_v = 0), so the single-mode error off resonance is that of the omitted modes n != k.
    """
    n = check_signed_mode(n)
    gamma = check_scalar_gamma(gamma)
    xq, wq = gauss_legendre(check_mode_number(n_quadrature, "n_quadrature"))
    w = direct_response(g, W, gamma, xq, n_quadrature=max(96, int(n_quadrature)))
    return nodal_coordinate(w, float(W), gamma, n, xq, wq)


def nodal_coordinate(w, W, gamma, n, nodes, weights):
    """c_n = (W omega_n <w, psi_n> + <w, K psi_n>) / (omega_n s_n) on quadrature nodes (last axis of ``w``);
    ``W`` and ``gamma`` scalars or arrays broadcasting against ``w``'s leading axes."""
    W, gamma = np.asarray(W, float), np.asarray(gamma, float)
    g_col = gamma[..., None]
    psi = signed_mode(n, g_col, nodes)
    k_psi = (g_col**2 - 1.0) * signed_mode(n, g_col, nodes, derivative=2)
    wn = signed_frequency(n, gamma)
    return (W * wn * inner(w, psi, weights) + inner(w, k_psi, weights)) / (wn * modal_weight(n, gamma))


def profile_coordinate(w, W, gamma, n, n_quadrature: int = 120):
    """The phi_n coordinate of a given displacement profile w(xi) oscillating at the frequency W.

    The state u = [i W w, w] (the profile of one harmonic, e^{i W tau}) expanded in the A-orthogonal
    eigenvectors phi_n = [i omega_n psi_n, psi_n] has the coordinate

        c_n = (W omega_n <w, psi_n> + <w, K psi_n>) / (omega_n s_n),   K psi_n = (gamma^2 - 1) psi_n'',

    the formula of :func:`modal_coordinate`, here for any profile instead of the exact linear solution.  For the
    response (alpha/2) e^{i(W tau - theta)} psi_k of first-order multiple scales (eq. 64) it returns
    (alpha/2) e^{-i theta} at n = k (W = omega_k) and 0 at every other n.

    Parameters
    ----------
    w : callable
        ``w(xi)`` -> complex array of the shape of xi, the complex amplitude of the harmonic e^{i W tau}.
    W : float
        Frequency of the harmonic (finite real).
    gamma : float
        Transport speed, 0 <= gamma < 1 (scalar).
    n : int
        Signed mode index (n >= 1: psi_n of eq. 24; n <= -1: its conjugate, the backward wave).
    n_quadrature : int
        Gauss-Legendre nodes of the inner products.

    Returns
    -------
    complex

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    _check_callable("w", w)
    n = check_signed_mode(n)
    gamma = check_scalar_gamma(gamma)
    W = float(check_finite("W", W, "a finite real frequency"))
    xq, wq = gauss_legendre(check_mode_number(n_quadrature, "n_quadrature"))
    values = np.asarray(w(xq), dtype=complex)
    if values.shape != xq.shape:
        raise ValueError(f"w = {w!r} is not allowed; allowed: w(xi) returns an array of the shape of xi "
                         f"(got {values.shape} for {xq.shape})")
    return complex(nodal_coordinate(values, W, gamma, n, xq, wq))
