"""The first-order correction v_1 of the multiple-scales solution (eqs. 66-72).

The correction solves the forced boundary-value problem (66) at the two fast frequencies W = 3 omega_k (forcing
f_1 A^3, eq. 67) and W = omega_k (forcing f_2, eq. 68), by the modal sum over the complex modes with the
state-space normalisation s_n = 2 n pi that the printed (71)-(72) lack (or by the direct solution of
:mod:`beltvib.theory.bvp`, whose names are re-exported here).  The spectrum is commensurate, omega_3k = 3 omega_k,
and <f_1, psi_3k> never vanishes, so the n = 3k term of (71) is secular: :func:`h1` keeps the bounded part (the
secular forcing removed as (65)-(68) remove it at omega_k), :func:`resonant_projection` reports <f_1, psi_3k>, and
``third_harmonic="forced"`` solves at 3 Omega instead, keeping the 3:1 term with its detuned denominator.  The
derivation is in the book, "How the solvers work", section "The first-order correction"; the consequences are the
chapter on the first-order correction.  All shapes are for one speed (scalar gamma); sweeps loop over speeds.

Main entry points
-----------------
:func:`first_order_correction` -> :class:`FirstOrderCorrection`
    v_0 (eq. 64) and v_1 at one steady state (alpha, theta of :func:`beltvib.theory.response.response`).
:func:`f1`, :func:`f2_parts`, :func:`nonlinear_forcing`
    the forcings of (67)-(68).
:func:`h1`, :func:`h2_parts`, :func:`resonant_projection`, :func:`denominators`
    their responses, the secular projection and the modal denominators, corrected and as printed.

The numbers behind the errata's verdicts on (66)-(72) are computed in :mod:`beltvib.studies.errata`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bvp import (NORMALIZATIONS, check_scalar_gamma, check_xi, direct_response, modal_response, modal_weight,
                  signed_frequency, signed_mode)
from .coefficients import coefficients, forcing, material_operators, operators
from ..model.excitation import excitation_frequency, forcing_shape
from ..model.modes import gauss_legendre, inner, mode_shape, omega
from ..model.parameters import (KELVIN_LAWS, MODELS, VISCOUS_CHOICES, BeltParameters, check_choice, check_finite,
                                check_mode_number, check_nonnegative, check_params)
from ..io.tables import write_csv

__all__ = [
    "signed_frequency", "signed_mode", "modal_weight", "modal_response", "direct_response",
    "NORMALIZATIONS", "FREQUENCIES", "nonlinear_forcing", "f1", "f2_parts", "resonant_projection", "h1", "h2_parts",
    "Denominators", "denominators", "FirstOrderCorrection", "first_order_correction"
]

_METHODS = ("modal", "direct")
#: third harmonic of v_1: ``"fast"`` at 3 omega_k with the secular 3:1 term removed (multiple scales);
#: ``"forced"`` at the actual 3 Omega of the steady state (detuned 3:1 term kept).
FREQUENCIES = ("fast", "forced")
_CSV_FORMAT = "%.12e"
_QS_NODES = 96  # quadrature of the span integrals of the quasi-static stretch (57)


# ---------------------------------------------------------------------------------------------
# The forcing of (66): f_1 (eq. 67) and f_2 (eq. 68)
# ---------------------------------------------------------------------------------------------

def _check_model(model, viscous):
    check_choice("model", model, MODELS)
    check_choice("viscous", viscous, VISCOUS_CHOICES)


def nonlinear_forcing(k, gamma, xi, Ee, Ev, model: str = "full", viscous: str = "derived", kelvin: str = "partial"):
    """The e^{3 i omega_k T0} and e^{i omega_k T0} parts of N(v_0) per A^3 and per A^2 conj(A), eq. (25).

    Full model: (E_e + 2 i omega_k E_v) M_1k (eqs. 26, 67) and (3 E_e + 2 i omega_k E_v) M_2k (eq. 27),
    with M_1k = (3/2) psi'^2 psi'', M_2k = (1/2)(psi'^2 conj(psi'') + 2 |psi'|^2 psi'').
    Quasi-static stretch (N = sigma(tau) v_xixi, sigma = (E_e + E_v d/dtau)(1/2 int v_xi^2)):
    (1/2)(E_e + 2 i omega_k E_v) I_2 psi'' and 3 E_e M_2k(57) + 2 i omega_k E_v M_2k^v with
    I_2 = int psi'^2, I_0 = int |psi'|^2, M_2k(57) = psi'' I_0 / 3 + conj(psi'') I_2 / 6 and
    M_2k^v = conj(psi'') I_2 / 2 (``viscous="derived"``) or M_2k(57) (``"paper"``).
    Material Kelvin law (``kelvin="material"``, :mod:`beltvib.theory.coefficients`): plus gamma E_v M_1k^g and
    2 gamma E_v M_2k^g (:func:`beltvib.theory.coefficients.material_operators`).  Everything downstream (f_1, f_2,
    h_1, h_2, the first-order correction) follows from these two and from (28) with m_2k^g.

    Returns
    -------
    (n3, n1) : complex arrays at ``xi``
    """
    k = check_mode_number(k)
    gamma = check_scalar_gamma(gamma)
    xi = check_xi(xi)
    Ee = float(check_nonnegative("Ee", Ee))
    Ev = float(check_nonnegative("Ev", Ev))
    _check_model(model, viscous)
    check_choice("kelvin", kelvin, KELVIN_LAWS)
    om = float(omega(k, gamma))
    m1, m2, m2v = operators(k, gamma, xi, model=model, viscous=viscous, n_quadrature=_QS_NODES)  # eqs. (26)-(27), (57)
    n3, n1 = (Ee + 2j * om * Ev) * m1, 3.0 * Ee * m2 + 2j * om * Ev * m2v
    if kelvin == "material":
        m1g, m2g = material_operators(k, gamma, xi, model=model)
        n3, n1 = n3 + gamma * Ev * m1g, n1 + 2.0 * gamma * Ev * m2g
    return n3, n1


def f1(params: BeltParameters, gamma, xi, k: int = 1, model: str = "full", viscous: str = "derived"):
    """f_1(xi) = M_1k (E_e + 2 i omega_k E_v), eq. (67) (as printed; quasi-static analogue for that model)."""
    check_params(params)
    return nonlinear_forcing(k, gamma, xi, params.Ee, params.Ev, model, viscous, params.kelvin)[0]


def _secular_direction(n, gamma, xi):
    """2 i omega_n psi_n + G psi_n: the shape multiplying -A_n' in (25); <., psi_n> = i s_n."""
    return 2j * signed_frequency(n, gamma) * signed_mode(n, gamma, xi) + \
        2.0 * gamma * signed_mode(n, gamma, xi, derivative=1)


def f2_parts(params: BeltParameters, gamma, xi, k: int = 1, model: str = "full", viscous: str = "derived"):
    """The two parts of f_2(xi, T1) = F_f e^{i mu T1} + F_N A^2 conj(A), eq. (68) with (65) substituted.

    F_f = f_0 - (2 i omega_k psi_k + G psi_k) f_k / (i s_k),
    F_N = N_1 - (2 i omega_k psi_k + G psi_k) (3 E_e m_2k + 2 i omega_k E_v m_2k^v) / (i s_k),
    with f_0 (eq. 5), f_k (eq. 32), N_1 of :func:`nonlinear_forcing` and m_2k from
    :func:`beltvib.theory.coefficients.coefficients`.  Both are orthogonal to psi_k (the solvability (28)).

    Returns
    -------
    (F_f, F_N) : complex arrays at ``xi``
    """
    check_params(params)
    k = check_mode_number(k)
    gamma = check_scalar_gamma(gamma)
    xi = check_xi(xi)
    _check_model(model, viscous)
    co = coefficients(k, gamma, model=model, viscous=viscous)
    i_s = 1j * float(co.s)
    direction = _secular_direction(k, gamma, xi)
    f0 = forcing_shape(xi, gamma, params.e1, params.r1, params.forcing_convention)
    fk = complex(forcing(k, gamma, params.e1, params.r1, convention=params.forcing_convention))
    n1 = nonlinear_forcing(k, gamma, xi, params.Ee, params.Ev, model, viscous, params.kelvin)[1]
    proj = 3.0 * params.Ee * float(co.m2k) + 2j * float(co.omega) * params.Ev * float(co.m2k_viscous)
    if params.kelvin == "material":   # + 2 gamma E_v m_2k^g, the material law's part of (28)
        proj = proj + 2.0 * float(gamma) * params.Ev * complex(co.m2k_gamma)
    return f0 - direction * fk / i_s, n1 - direction * proj / i_s


def resonant_projection(params: BeltParameters, gamma, k: int = 1, model: str = "full", viscous: str = "derived",
                        n_quadrature: int = 128):
    """<f_1, psi_3k>: the 3:1 internal-resonance (secular) forcing of v_1 that (71) divides by zero.

    Full model, closed form: -(3/4) (k pi)^4 (1 + 6 gamma^2 + gamma^4) (E_e + 2 i omega_k E_v) (derived:
    the gamma-dependent phases of psi_k^3 and psi_3k cancel).  This function integrates numerically.

    Parameters
    ----------
    params : BeltParameters
    gamma : float
        Transport speed (scalar), 0 <= gamma < 1.
    k : int
        The resonant mode.
    model, viscous : str
        As in :func:`h1`.
    n_quadrature : int
        Gauss-Legendre nodes.

    Returns
    -------
    complex

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    check_params(params)
    k = check_mode_number(k)
    gamma = check_scalar_gamma(gamma)
    nodes, weights = gauss_legendre(check_mode_number(n_quadrature, "n_quadrature"))
    return complex(inner(f1(params, gamma, nodes, k, model, viscous), mode_shape(3 * k, gamma, nodes), weights))


def _remove_secular(g_values, n, gamma, xi, projection):
    """g - (2 i omega_n psi_n + G psi_n) <g, psi_n> / (i s_n): the part of g that (66) can balance."""
    return g_values - _secular_direction(n, gamma, xi) * projection / (1j * float(modal_weight(n, gamma)))


def _solve(g, W, gamma, xi, resonant, method, n_modes, normalization):
    check_choice("method", method, _METHODS)
    if method == "direct":
        return direct_response(g, W, gamma, xi)
    return modal_response(g, W, gamma, xi, n_modes=n_modes, exclude=(resonant,), normalization=normalization)


def h1(params: BeltParameters, gamma, xi, k: int = 1, model: str = "full", viscous: str = "derived",
       n_modes: int = 48, method: str = "modal", normalization: str = "state-space", frequency: str = "fast"):
    """h_1(xi) of eq. (71) corrected: the third-harmonic shape of v_1 (per A^3).

    ``frequency="fast"`` (multiple scales, as the paper): L_{3 omega_k}[h_1] = f_1 minus its secular
    part.  The n = 3k term of (71) is singular for every gamma (omega_3k = 3 omega_k); the secular part
    (2 i omega_3k psi_3k + G psi_3k) <f_1, psi_3k> / (i s_3k) is removed from f_1 (as (65) removes it at
    omega_k) and n = 3k is excluded; :func:`resonant_projection` gives what was removed.
    ``frequency="forced"`` (our regularisation at a steady state): the forcing f_1 A^3 e^{3 i omega_k T0}
    oscillates at 3 Omega, so L_{3 Omega}[h_1] = f_1 is solved as it stands; its psi_3k term has the
    detuned denominator s_3k (omega_3k - 3 Omega) = -3 mu s_3k, finite for mu != 0.

    ``method="modal"``: the state-space modal sum over n = +-1..+-n_modes (``normalization="printed"``
    applies the printed denominators instead); ``"direct"``: :func:`direct_response`.

    Parameters
    ----------
    params : BeltParameters
    gamma : float
        Transport speed (scalar), 0 <= gamma < 1.
    xi : array_like
        Points of the span, 0 <= xi <= 1.
    k : int
        The resonant mode.
    model : {"full", "quasi-static"}
        Local Kelvin stress or the quasi-static stretch.
    viscous : {"derived", "paper"}
        Quasi-static viscous term (ignored by the full model).
    n_modes : int
        Modes per sign n = +-1..+-n_modes of the modal sum.
    method : {"modal", "direct"}
        The modal sum, or the variation-of-parameters solution (:func:`direct_response`).
    normalization : {"state-space", "printed"}
        The modal denominators s_n (omega_n - W), or the printed 1 - W / omega_n of (71)-(72).
    frequency : {"fast", "forced"}
        Solve at 3 omega_k with the secular part removed, or at 3 Omega as it stands (see above).

    Returns
    -------
    numpy.ndarray
        Complex h_1 at ``xi``.

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    check_params(params)
    k = check_mode_number(k)
    gamma = check_scalar_gamma(gamma)
    xi = check_xi(xi)
    _check_model(model, viscous)
    check_choice("frequency", frequency, FREQUENCIES)
    if frequency == "forced":
        W = 3.0 * float(excitation_frequency(gamma, params.r1))
        check_choice("method", method, _METHODS)

        def g(x):
            return f1(params, gamma, x, k, model, viscous)

        if method == "direct":
            return direct_response(g, W, gamma, xi)
        return modal_response(g, W, gamma, xi, n_modes=n_modes, normalization=normalization)
    W = 3.0 * float(omega(k, gamma))
    proj = resonant_projection(params, gamma, k, model, viscous)

    def g(x):
        return _remove_secular(f1(params, gamma, x, k, model, viscous), 3 * k, gamma, x, proj)

    return _solve(g, W, gamma, xi, 3 * k, method, n_modes, normalization)


def h2_parts(params: BeltParameters, gamma, xi, k: int = 1, model: str = "full", viscous: str = "derived",
             n_modes: int = 48, method: str = "modal", normalization: str = "state-space"):
    """(H_f, H_N): h_2(xi, T1) = H_f e^{i mu T1} + H_N A^2 conj(A), eq. (72) corrected (n = k excluded).

    L_{omega_k}[H_f] = F_f and L_{omega_k}[H_N] = F_N (:func:`f2_parts`), zero phi_k coordinate.

    Parameters
    ----------
    params : BeltParameters
    gamma : float
        Transport speed (scalar), 0 <= gamma < 1.
    xi : array_like
        Points of the span, 0 <= xi <= 1.
    k : int
        The resonant mode.
    model : {"full", "quasi-static"}
        Local Kelvin stress or the quasi-static stretch.
    viscous : {"derived", "paper"}
        Quasi-static viscous term (ignored by the full model).
    n_modes : int
        Modes per sign n = +-1..+-n_modes of the modal sum.
    method : {"modal", "direct"}
        The modal sum, or the variation-of-parameters solution (:func:`direct_response`).
    normalization : {"state-space", "printed"}
        The modal denominators s_n (omega_n - W), or the printed 1 - W / omega_n of (71)-(72).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Complex H_f and H_N at ``xi``.

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    check_params(params)
    k = check_mode_number(k)
    gamma = check_scalar_gamma(gamma)
    xi = check_xi(xi)
    _check_model(model, viscous)
    W = float(omega(k, gamma))
    out = []
    for part in (0, 1):
        def g(x, part=part):
            return f2_parts(params, gamma, x, k, model, viscous)[part]
        out.append(_solve(g, W, gamma, xi, k, method, n_modes, normalization))
    return tuple(out)


# ---------------------------------------------------------------------------------------------
# The spectrum against the denominators of (71)-(72)
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Denominators:
    """The denominators of (71)-(72) over n = +-1..+-N, printed and corrected, for mode k at speed gamma.

    Attributes
    ----------
    n : (2N,) signed mode indices
    omega_n : (2N,) omega_n
    printed_h1, printed_h2 : 1 - 3 omega_k / omega_n and 1 - omega_k / omega_n, as printed
    corrected_h1, corrected_h2 : s_n (omega_n - 3 omega_k) and s_n (omega_n - omega_k) (state space)
    singular_h1, singular_h2 : bool, the denominator vanishes (omega_n = W to 1e-12 relative)
    """

    k: int
    gamma: float
    n: np.ndarray
    omega_n: np.ndarray
    printed_h1: np.ndarray
    printed_h2: np.ndarray
    corrected_h1: np.ndarray
    corrected_h2: np.ndarray
    singular_h1: np.ndarray
    singular_h2: np.ndarray


def denominators(k, gamma, n_modes: int = 12) -> Denominators:
    """Check every denominator of (71)-(72) for n = +-1..+-n_modes against the spectrum (23).

    omega_n - W = (n - W / omega_1) omega_1 with omega_1 = pi (1 - gamma^2): for W = 3 omega_k the
    n = 3k denominator vanishes at every gamma, for W = omega_k the n = k one (excluded in (72)).

    Parameters
    ----------
    k : int
        The resonant mode.
    gamma : float
        Transport speed (scalar), 0 <= gamma < 1.
    n_modes : int
        Modes per sign checked.

    Returns
    -------
    Denominators

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    k = check_mode_number(k)
    gamma = check_scalar_gamma(gamma)
    n_modes = check_mode_number(n_modes, "n_modes")
    n = np.concatenate([np.arange(1, n_modes + 1), -np.arange(1, n_modes + 1)])
    om = np.array([float(signed_frequency(int(j), gamma)) for j in n])
    s = np.array([float(modal_weight(int(j), gamma)) for j in n])
    wk = float(omega(k, gamma))
    tol = 1e-12 * 3.0 * wk
    return Denominators(k=k, gamma=gamma, n=n, omega_n=om, printed_h1=1.0 - 3.0 * wk / om,
                        printed_h2=1.0 - wk / om, corrected_h1=s * (om - 3.0 * wk), corrected_h2=s * (om - wk),
                        singular_h1=np.abs(om - 3.0 * wk) <= tol, singular_h2=np.abs(om - wk) <= tol)


# ---------------------------------------------------------------------------------------------
# The first-order steady state v_0 + v_1
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class FirstOrderCorrection:
    """Steady state v = v_0 + v_1 of mode k at one speed, as complex harmonic amplitudes on xi.

    v(xi, tau) = 2 Re[(v0 + v1_1) e^{i Omega tau} + v1_3 e^{3 i Omega tau}]  (eps = 1), with
    v0 = (alpha / 2) e^{-i theta} psi_k (eq. 64), v1_1 = H_f + (alpha^3 / 8) e^{-i theta} H_N and
    v1_3 = (alpha^3 / 8) e^{-3 i theta} h_1 (eq. 70 corrected; h_1 at 3 omega_k without the secular
    3:1 term, or at 3 Omega, see :func:`h1` and ``third_harmonic``).

    Attributes
    ----------
    xi : (m,) grid
    gamma, Omega, alpha, theta, k, model : the steady state (Omega = gamma / r1)
    v0, v1_1, v1_3 : (m,) complex amplitudes
    secular_projection : <f_1, psi_3k> (A^3 e^{3 i omega_k T0} forcing of psi_3k left out of v1_3)
    secular_rate : |<f_1, psi_3k>| (alpha / 2)^3 / |s_3k|, the growth of the left-out psi_3k amplitude per unit tau
    n_modes : modes per sign in the sums
    third_harmonic : "fast" or "forced" (the ``frequency`` of :func:`h1`)
    """

    xi: np.ndarray
    gamma: float
    Omega: float
    alpha: float
    theta: float
    k: int
    model: str
    v0: np.ndarray
    v1_1: np.ndarray
    v1_3: np.ndarray
    secular_projection: complex
    secular_rate: float
    n_modes: int
    third_harmonic: str = "fast"

    def displacement(self, tau, order: int = 1):
        """Real v(xi, tau) on the grid, shape (len(tau), len(xi)); ``order`` 0 gives v_0 alone."""
        tau = np.atleast_1d(check_finite("tau", tau, "finite real times"))
        if order not in (0, 1):
            raise ValueError(f"order = {order!r} is not allowed; allowed: 0 (v_0) or 1 (v_0 + v_1)")
        e1 = np.exp(1j * self.Omega * tau)[:, None]
        first = self.v0 if order == 0 else self.v0 + self.v1_1
        total = first[None, :] * e1
        if order == 1:
            total = total + self.v1_3[None, :] * e1**3
        return 2.0 * total.real

    def envelope(self, order: int = 1, n_tau: int = 256):
        """max over one period 2 pi / Omega of |v(xi, tau)| (uniform grid of ``n_tau`` times)."""
        n_tau = check_mode_number(n_tau, "n_tau")
        tau = np.arange(n_tau) * (2.0 * np.pi / self.Omega / n_tau)
        return np.max(np.abs(self.displacement(tau, order)), axis=0)

    def to_csv(self, path_or_file):
        """xi, |.| and arg of v0, v1_1, v1_3, and the envelopes of v0 and v0 + v1, fixed float format."""
        cols = {"xi": self.xi}
        for name in ("v0", "v1_1", "v1_3"):
            z = getattr(self, name)
            cols[f"{name}_re"], cols[f"{name}_im"] = z.real, z.imag
        cols["envelope_v0"] = self.envelope(order=0)
        cols["envelope_v0_v1"] = self.envelope(order=1)

        write_csv(path_or_file, cols, float_format=_CSV_FORMAT,
                  comments=[f"beltvib first-order correction: k={self.k} model={self.model} gamma={self.gamma!r} "
                            f"alpha={self.alpha!r} theta={self.theta!r} n_modes={self.n_modes} "
                            f"third_harmonic={self.third_harmonic}"])


def first_order_correction(params: BeltParameters, gamma, alpha, theta, k: int = 1, model: str = "full",
                           viscous: str = "derived", xi=None, n_modes: int = 48,
                           method: str = "modal", third_harmonic: str = "fast") -> FirstOrderCorrection:
    """v_0 (eq. 64) and the first-order correction v_1 (eqs. 70-72 corrected) at one steady state.

    Parameters
    ----------
    params : BeltParameters
    gamma : float
        Transport speed (scalar), 0 <= gamma < 1.
    alpha, theta : float
        Steady amplitude and phase of mode k, e.g. one root of :func:`beltvib.theory.response.response`.
    k : int
        The resonant mode.
    model, viscous : str
        As in :func:`beltvib.theory.response.response`.
    xi : array_like, optional
        Grid (default 201 points on [0, 1]).
    n_modes : int
        Modes per sign in the modal sums.
    method : {"modal", "direct"}
        Modal sums (71)-(72) corrected, or the direct boundary-value solve.
    third_harmonic : {"fast", "forced"}
        h_1 at 3 omega_k with the secular 3:1 term removed, or at 3 Omega with it (detuned), see :func:`h1`.

    Returns
    -------
    FirstOrderCorrection

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    check_params(params)
    k = check_mode_number(k)
    gamma = check_scalar_gamma(gamma)
    alpha = float(check_nonnegative("alpha", alpha))
    theta = float(check_finite("theta", theta, "a finite phase (rad)"))
    _check_model(model, viscous)
    xi = np.linspace(0.0, 1.0, 201) if xi is None else np.asarray(check_xi(xi), dtype=float)
    h1_xi = h1(params, gamma, xi, k, model, viscous, n_modes=n_modes, method=method, frequency=third_harmonic)
    hf, hn = h2_parts(params, gamma, xi, k, model, viscous, n_modes=n_modes, method=method)
    psi = mode_shape(k, gamma, xi)
    phase = np.exp(-1j * theta)
    proj = resonant_projection(params, gamma, k, model, viscous)
    return FirstOrderCorrection(
        xi=xi, gamma=gamma, Omega=float(excitation_frequency(gamma, params.r1)), alpha=alpha, theta=theta, k=k,
        model=model, v0=0.5 * alpha * phase * psi, v1_1=hf + alpha**3 / 8.0 * phase * hn,
        v1_3=alpha**3 / 8.0 * phase**3 * h1_xi, secular_projection=proj,
        secular_rate=abs(proj) * (alpha / 2.0) ** 3 / abs(float(modal_weight(3 * k, gamma))), n_modes=n_modes,
        third_harmonic=third_harmonic)
