"""The consistent first-order theory of the string: multiple scales over the resonant modes k, 3k, 5k, ...

The string's frequencies are exact multiples, omega_n = n omega_1 (eq. 23), so the single-mode first order (28) is
not consistent: the cubic of v_0 is resonant with psi_3k, psi_5k, ...  This module takes v_0 over the resonant set
R = {k, 3k, ..., (2M+1) k} (eq. 22'), builds the cubic solvability tensor of (28') by quadrature, and solves the
autonomous slow flow (37') for its steady states: at one speed, or continued over a speed span with folds and
stability.  ``order=2`` adds the non-resonant response v_1 and its feedback (37'').  M = 0 is the paper's (37).
The derivation is in the book, "How the solvers work", section "The consistent first order".

Main entry points
-----------------
:func:`continuation` -> :class:`MultimodeCurve`
    all branches on a speed span, with folds and stability; without ``M`` converged in M by :data:`M_RTOL`.
:func:`steady_states` -> :class:`SteadyStates`
    every steady state at one speed, lifted from the single-mode roots of (44).
:func:`tensor` -> :class:`MultimodeTensor`, :func:`resonant_set`
    the coefficients c_abc^j of (28') and the modes of R.
:func:`modal_content` -> :class:`ModalContent`, :func:`sine_coefficients`
    a harmonic-balance state split into the resonant part of (22') and the rest, and the way back.
:class:`SlowFlow`, :class:`SecondOrderFlow`, :class:`TabulatedSecondOrderFlow`
    the slow flow itself (order 1, order 2, order 2 tabulated in gamma): residual and Jacobians at a given state.

Examples
--------
>>> from beltvib import BeltParameters
>>> from beltvib.theory.multimode import continuation
>>> curve = continuation(BeltParameters(Ee=400.0, Ev=25.0), (0.15, 0.3), M=1, n_gamma=41)
>>> curve.converged
True
"""
from __future__ import annotations

import itertools
import math
import numbers
from dataclasses import dataclass, field

import numpy as np

from ..numerics.branch import BranchResult
from ..numerics.continuation import ContinuationOptions, follow, newton
from .bvp import modal_factors
from .cubic_flow import CubicFlow
from .polynomial_flow import PolynomialFlow, chebyshev_basis
from .coefficients import coefficients, forcing, forcing_unchecked
from ..model.excitation import excitation_frequency, forcing_prefactor
from ..model.modes import gauss_legendre, mode_shape, omega
from ..model.parameters import (KELVIN_LAWS, MODELS, VISCOUS_CHOICES, BeltParameters, check_choice, check_gamma,
                                check_mode_number, check_params)
from .response import response
from ..io.tables import write_csv

__all__ = ["MAX_MODE", "ORDERS", "V1_MODES", "MAX_V1_MODES", "resonant_set", "MultimodeTensor", "tensor",
           "SteadyStates", "steady_states",
           "MultimodeCurve", "continuation", "check_M_levels", "slow_flow_residual",
           "ModalContent", "modal_content", "sine_coefficients", "M_RTOL", "SlowFlow", "SecondOrderFlow",
           "TabulatedSecondOrderFlow", "TABLE_NODES", "table_coefficients", "TableCoefficients"]

#: Highest mode (2M+1) k allowed (quadrature nodes and the cost grow with it).
MAX_MODE = 31
#: ``order``: 1, the consistent first order (37'); 2, with v_1 and its feedback (37'').
ORDERS = (1, 2)
#: Default modes per sign in the modal sums of v_1 (order 2), and the cap.
V1_MODES = 32
MAX_V1_MODES = 256
_CSV_FORMAT = "%.12e"
_STABILITY_TOL = 1e-9
_TOL = 1e-11          # Newton / corrector: max |F| / |f_k|
_N_TAU = 512
_MEMO_SIZE = 200000   # entries of the second-order flow's memo of evaluated points (a few hundred bytes each)


# ---------------------------------------------------------------------------------------------- inputs
def _check_truncation(M, k):
    if isinstance(M, (bool, np.bool_)) or not isinstance(M, numbers.Real) or not np.isfinite(M) \
            or not float(M).is_integer() or M < 0:
        raise ValueError(f"M = {M!r} is not allowed; allowed: an integer M >= 0 with (2M+1) k <= {MAX_MODE}")
    M = int(M)
    if (2 * M + 1) * k > MAX_MODE:
        raise ValueError(f"M = {M!r} is not allowed for k = {k}: the highest mode (2M+1) k = {(2 * M + 1) * k} "
                         f"exceeds the cap MAX_MODE = {MAX_MODE}; allowed: 0 <= M <= {(MAX_MODE // k - 1) // 2}")
    return M


def _check_common(k, M, model, viscous):
    k = check_mode_number(k)
    if k > MAX_MODE:
        raise ValueError(f"k = {k!r} is not allowed; allowed: 1 <= k <= MAX_MODE = {MAX_MODE}")
    M = _check_truncation(M, k)
    check_choice("model", model, MODELS)
    check_choice("viscous", viscous, VISCOUS_CHOICES)
    return k, M


def _check_span(gamma_span):
    try:
        lo, hi = (float(v) for v in gamma_span)
    except (TypeError, ValueError):
        raise ValueError(
            f"gamma_span = {gamma_span!r} is not allowed; allowed: (lo, hi) with 0 <= lo < hi < 1") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and 0.0 <= lo < hi < 1.0):
        raise ValueError(f"gamma_span = {gamma_span!r} is not allowed; allowed: (lo, hi) with 0 <= lo < hi < 1")
    return lo, hi


def resonant_set(k: int = 1, M: int = 1):
    """R = (k, 3k, ..., (2M+1) k): the modes whose frequencies are odd multiples of omega_k (eq. 23).

    Parameters
    ----------
    k : int
        The resonant mode, >= 1.
    M : int
        Truncation, 0 <= M and (2M+1) k <= ``MAX_MODE``.

    Returns
    -------
    tuple of int

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    k = check_mode_number(k)
    M = _check_truncation(M, k)
    return tuple((2 * m + 1) * k for m in range(M + 1))


# ---------------------------------------------------------------------------------------------- tensor
def _strain_rate(s, p, q, omega_s, gamma, kelvin="partial"):
    """Rate of the strain factor of signed mode s: rho_s = i omega_s p_s (Kelvin law with d/dtau, eq. 12),
    rho_s = i omega_s p_s + gamma q_s under the material law (d/dtau + gamma d/dxi, issue #11).

    The single place where the viscous rate is defined."""
    if kelvin == "material":
        return 1j * omega_s * p + gamma * q
    return 1j * omega_s * p


@dataclass(frozen=True)
class _Structure:
    """Index bookkeeping of the resonant cubic monomials (independent of gamma)."""

    modes: tuple          # R
    signed: np.ndarray    # S: +R then -R
    triples: np.ndarray   # (T, 3) ordered triples (indices into S) with sum in R
    target: np.ndarray    # (T,) index into R of the equation
    group: np.ndarray     # (T,) multiset index of each ordered triple
    g_idx: np.ndarray     # (G, 3) a representative (sorted) triple of each multiset
    g_target: np.ndarray  # (G,) equation of each multiset
    g_self: np.ndarray    # (G,) bool: the self-term {j, j, -j} of equation j


def _structure(modes):
    m = len(modes)
    signed = np.array(list(modes) + [-j for j in modes])
    where = {j: i for i, j in enumerate(modes)}
    triples, target, keys = [], [], {}
    group = []
    for t in itertools.product(range(2 * m), repeat=3):
        total = int(signed[list(t)].sum())
        if total in where:
            key = (where[total],) + tuple(sorted(t))
            triples.append(t)
            target.append(where[total])
            group.append(keys.setdefault(key, len(keys)))
    g_idx = np.zeros((len(keys), 3), dtype=int)
    g_target = np.zeros(len(keys), dtype=int)
    for key, gi in keys.items():
        g_target[gi] = key[0]
        g_idx[gi] = key[1:]
    g_self = np.array([sorted(signed[g_idx[i]].tolist()) == sorted([modes[g_target[i]]] * 2 + [-modes[g_target[i]]])
                       for i in range(len(keys))])
    return _Structure(modes=tuple(modes), signed=signed, triples=np.array(triples), target=np.array(target),
                      group=np.array(group), g_idx=g_idx, g_target=g_target, g_self=g_self)


_STRUCTURES = {}


def _get_structure(modes):
    if modes not in _STRUCTURES:
        _STRUCTURES[modes] = _structure(modes)
    return _STRUCTURES[modes]


@dataclass(frozen=True)
class MultimodeTensor:
    """Coefficients of the cubic terms of (28') per unit E_e and per unit E_v, arrays over gamma.

    ``elastic[..., g]`` and ``viscous[..., g]`` multiply the monomial Z_a Z_b Z_c of multiset g
    (``monomials[g]``, signed mode numbers) in the equation of mode ``modes[equation[g]]``; the coefficient
    in (28') is E_e elastic + E_v viscous (already summed over the orderings of the multiset).
    """

    gamma: np.ndarray
    modes: tuple
    model: str
    viscous_projection: str
    monomials: np.ndarray   # (G, 3) signed mode numbers
    equation: np.ndarray    # (G,) index into modes
    self_term: np.ndarray   # (G,) bool
    elastic: np.ndarray     # gamma.shape + (G,)
    viscous: np.ndarray     # gamma.shape + (G,)
    n_quadrature: int
    kelvin: str = "partial"

    def coefficient(self, Ee, Ev):
        """E_e elastic + E_v viscous, gamma.shape + (G,)."""
        return Ee * self.elastic + Ev * self.viscous

    def entry(self, j, monomial):
        """(elastic, viscous) of the monomial (signed modes, any order) in the equation of mode j (0 if absent)."""
        key = sorted(int(v) for v in monomial)
        for g in range(self.equation.size):
            if self.modes[self.equation[g]] == j and sorted(self.monomials[g].tolist()) == key:
                return self.elastic[..., g], self.viscous[..., g]
        zero = np.zeros(np.shape(self.gamma))
        return zero, zero


def _default_nodes(modes):
    return 24 + 8 * max(modes)


def _tensor_arrays(st, gamma, model, viscous, n, kelvin="partial"):
    """Ordered-triple coefficients by Gauss-Legendre quadrature, summed per multiset: (elastic, viscous)."""
    xi, w = gauss_legendre(n)
    g = np.asarray(gamma, dtype=float)[..., None]
    m = len(st.modes)
    p_plus = np.stack([mode_shape(j, g, xi, derivative=1) for j in st.modes], axis=-2)   # (..., m, n)
    q_plus = np.stack([mode_shape(j, g, xi, derivative=2) for j in st.modes], axis=-2)
    p = np.concatenate([p_plus, np.conj(p_plus)], axis=-2)                                # (..., S, n)
    q = np.concatenate([q_plus, np.conj(q_plus)], axis=-2)
    om_s = np.sign(st.signed) * omega(1, np.asarray(gamma, dtype=float))[..., None] * np.abs(st.signed)  # (..., S)
    rho = _strain_rate(st.signed, p, q, om_s[..., None], g[..., None], kelvin)
    a, b, c = st.triples.T
    pj = np.conj(p_plus[..., st.target, :])                                               # (..., T, n)
    if model == "full":
        pab = p[..., a, :] * p[..., b, :]
        el = -0.5 * np.sum(pab * p[..., c, :] * pj * w, axis=-1)
        vi = -np.sum(pab * rho[..., c, :] * pj * w, axis=-1)
    else:
        pw = p * w
        I = np.einsum("...an,...bn->...ab", pw, p)                                         # int p_a p_b
        Jm = np.einsum("...cn,...jn->...cj", pw, np.conj(p_plus))                          # int p_c conj(p_j)
        Ir = np.einsum("...an,...bn->...ab", pw, rho)                                      # int p_a rho_b
        Iab = I[..., a, b]
        Jcj = Jm[..., c, st.target]
        el = -0.5 * Iab * Jcj
        if viscous == "derived":
            vi = -Ir[..., a, b] * Jcj
        else:
            om_j = omega(1, np.asarray(gamma, dtype=float))[..., None] * np.array(st.modes)[st.target]
            vi = -(1j * om_j / 3.0) * Iab * Jcj
            if kelvin == "material":   # the gamma part of the rate, as for "derived"
                Ig = np.einsum("...an,...bn->...ab", pw, rho - _strain_rate(st.signed, p, q, om_s[..., None],
                                                                            g[..., None]))
                vi = vi - Ig[..., a, b] * Jcj
    G = st.g_idx.shape[0]
    inc = np.zeros((st.triples.shape[0], G))
    inc[np.arange(st.triples.shape[0]), st.group] = 1.0
    return el @ inc, vi @ inc


def tensor(gamma, k: int = 1, M: int = 1, model: str = "full", viscous: str = "derived",
           n_quadrature: int | None = None, kelvin: str = "partial") -> MultimodeTensor:
    """The cubic coefficients of the amplitude equations (28') over R = {k, ..., (2M+1)k}, vectorized over gamma.

    Parameters
    ----------
    gamma : float or array_like
        Transport speeds, 0 <= gamma < 1.
    k, M : int
        The resonant set, as in :func:`resonant_set`.
    model : {"full", "quasi-static"}
        Local Kelvin stress or the quasi-static stretch (57).
    viscous : {"derived", "paper"}
        Quasi-static viscous term: the averaged-stress PDE, or the model that makes the paper's reuse exact.
    n_quadrature : int, optional
        Gauss-Legendre nodes (default: enough for the wavenumbers of R).
    kelvin : {"partial", "material"}
        The Kelvin law: the partial time derivative (eq. 12) or the material derivative.

    Returns
    -------
    MultimodeTensor
        The elastic and viscous coefficients c_abc^j per unit E_e and E_v, summed over the orderings of each
        monomial.

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    gamma = check_gamma(gamma)
    k, M = _check_common(k, M, model, viscous)
    check_choice("kelvin", kelvin, KELVIN_LAWS)
    modes = resonant_set(k, M)
    n = _default_nodes(modes) if n_quadrature is None else check_mode_number(n_quadrature, "n_quadrature")
    st = _get_structure(modes)
    el, vi = _tensor_arrays(st, gamma, model, viscous, n, kelvin)
    return MultimodeTensor(gamma=gamma, modes=modes, model=model, viscous_projection=viscous,
                           monomials=st.signed[st.g_idx], equation=st.g_target, self_term=st.g_self,
                           elastic=el, viscous=vi, n_quadrature=n, kelvin=kelvin)


# the cubic coefficients per unit E_e and E_v at the Chebyshev nodes and the two test speeds of :class:`SlowFlow`,
# by (modes, model, viscous, quadrature, Kelvin law, nodes): they do not depend on E_e, E_v, e_1 or the forcing, so
# the curves of one truncation share them (bit-identical: the same arrays, read-only)
_NODE_TABLES = {}
_TEST_SPEEDS = (0.1234567, 0.8765432)


def _node_tables(st, nodes, model, viscous, n, kelvin):
    """((elastic, viscous) at the nodes, ((g_test, (elastic, viscous)), ...)) of :func:`_tensor_arrays`, cached."""
    key = (st.modes, model, viscous, n, kelvin, nodes.tobytes())
    hit = _NODE_TABLES.get(key)
    if hit is None:
        def frozen(arrays):
            for a in arrays:
                a.setflags(write=False)
            return arrays

        at_nodes = frozen(_tensor_arrays(st, nodes, model, viscous, n, kelvin))
        tests = tuple((g, frozen(_tensor_arrays(st, np.array([g]), model, viscous, n, kelvin))) for g in _TEST_SPEEDS)
        hit = _NODE_TABLES[key] = (at_nodes, tests)
    return hit


# ---------------------------------------------------------------------------------------------- slow flow
class SlowFlow:
    """The slow flow (37') of the consistent first order, F(x, gamma) in real form x = (Re B, Im B), with Jacobians.

    The steady states of :func:`continuation` and :func:`steady_states` (``order=1``) are its zeros F = 0; use it to
    evaluate F, dF/dx and dF/dgamma at a state of your own.

    Parameters
    ----------
    params : BeltParameters
    k, M : int
        The resonant mode and the truncation R = {k, 3k, ..., (2M+1) k}, as in :func:`continuation`.
    model, viscous : str
        As in :func:`beltvib.theory.response.response`.
    n_quadrature : int, optional
        Gauss-Legendre nodes of the coefficients (default: enough for the wavenumbers of the resonant set).
    coupling : float
        Factor on the cubic terms that couple the modes (1: the flow (37'); the lift of a single-mode state to the
        coupled one switches it on gradually).

    Attributes
    ----------
    modes : tuple of int
        The resonant set R; the unknowns are B_j, j in R (``m`` of them), x = (Re B, Im B) of size 2m.
    s : ndarray (m,)
        s_j = 2 j pi of eqs. (33)-(34).

    Notes
    -----
    :meth:`residual` gives (F, dF/dx, dF/dgamma), :meth:`complex_residual` F as complex (m,), :meth:`coeffs` the
    detuning, forcing and cubic coefficients at one speed, :meth:`assess` stability and residual at many points.
    Every gamma-dependent coefficient (the cubic tensor and f_k) is an entire function of gamma (the full
    model's tensor is even a polynomial of degree <= 6: the phases of the resonant products cancel), so it is
    tabulated once at Chebyshev nodes of [0, 1] and interpolated (exact to rounding; checked at construction
    against direct evaluation at two off-node speeds); d/dgamma comes from the same expansion.
    """

    def __init__(self, params, k, M, model, viscous, n_quadrature=None, coupling=1.0):
        check_params(params)
        k, M = _check_common(k, M, model, viscous)
        if n_quadrature is not None:
            n_quadrature = check_mode_number(n_quadrature, "n_quadrature")
        self.params, self.k, self.M, self.model, self.viscous = params, k, M, model, viscous
        self.modes = resonant_set(k, M)
        self.m = m = len(self.modes)
        self.st = st = _get_structure(self.modes)
        self.n = _default_nodes(self.modes) if n_quadrature is None else n_quadrature
        self.s = 2.0 * np.pi * np.array(self.modes, dtype=float)  # s_j = 2 omega_j m_j + g_j = 2 j pi (eqs. 33-34)
        self.ratio = np.array(self.modes, dtype=float) / k
        self.coupling = coupling
        # full model: a polynomial of degree <= 6 in gamma (elastic 4, viscous 6: omega_s = s pi (1 - gamma^2)),
        # so 8 nodes are exact; quasi-static: entire functions with wavenumbers up to 2 max(R) pi in gamma;
        # f_k (eq. 32, closed form of coefficients.forcing): entire, wavenumber k pi
        cheb = np.polynomial.chebyshev
        n_t = 8 if model == "full" else 20 + 4 * max(self.modes)
        n_f = 24 + 4 * k
        n_cheb = max(n_t, n_f)

        def nodes_of(n):
            return 0.5 * (1.0 + np.cos(np.pi * (np.arange(n) + 0.5) / n))   # Chebyshev points in (0, 1)

        gt, gf = nodes_of(n_t), nodes_of(n_f)
        (el, vi), tests = _node_tables(st, gt, model, viscous, self.n, params.kelvin)
        coef_t = cheb.chebfit(2.0 * gt - 1.0, params.Ee * el + params.Ev * vi, n_t - 1)
        fk = forcing(k, gf, params.e1, params.r1, convention=params.forcing_convention)
        coef_f = cheb.chebfit(2.0 * gf - 1.0, fk, n_f - 1)
        self._coef = np.zeros((n_cheb, coef_t.shape[1] + 1), dtype=complex)
        self._coef[:n_t, :-1] = coef_t
        self._coef[:n_f, -1] = coef_f
        table_scale = np.r_[np.max(np.abs(params.Ee * el + params.Ev * vi), axis=0), np.max(np.abs(fk))]
        self._dcoef = cheb.chebder(self._coef) * 2.0
        self._orders = np.arange(n_cheb, dtype=float)
        for g_test, (el_t, vi_t) in tests:  # guard: the interpolation reproduces direct evaluation
            ref = np.concatenate([params.Ee * el_t[0] + params.Ev * vi_t[0],
                                  forcing(k, g_test, params.e1, params.r1,
                                          convention=params.forcing_convention).reshape(1)])
            got = cheb.chebval(2.0 * g_test - 1.0, self._coef)
            scale = np.maximum(table_scale, 1e-300)
            if np.max(np.abs(got - ref) / scale) > 1e-10:
                raise RuntimeError(f"multimode: Chebyshev interpolation of the coefficients failed at gamma = {g_test} "
                                   f"(error {np.max(np.abs(got - ref) / scale):.3e}); raise n_cheb")
        # the one-hot incidence matrix monomial -> equation (complex, as the products it multiplies) of
        # complex_residual; the continuation's residual and Jacobian are the compiled CubicFlow's
        G = st.g_idx.shape[0]
        self._to_eq = np.zeros((G, m), dtype=complex)
        self._to_eq[np.arange(G), st.g_target] = 1.0
        self._i0, self._i1, self._i2 = (np.ascontiguousarray(v) for v in st.g_idx.T)
        self._lin = self.ratio * self.s                     # (j/k) s_j, times sigma in (37')
        self._flow = CubicFlow(self._lin, st.g_idx, st.g_target)   # the compiled residual (beltvib.theory.cubic_flow)
        self._mask = np.where(st.g_self, 1.0, 0.0)
        self._cache_g = None
        self._basis_g = None
        self._dcache_key = None
        self._last_key = None

    def _basis(self, g):
        if self._basis_g != g:
            self._T = np.cos(self._orders * np.arccos(min(max(2.0 * g - 1.0, -1.0), 1.0)))   # T_n(2 g - 1)
            self._basis_g = g
        return self._T

    def coeffs(self, g):
        """(sigma, f_k, c) at one speed: detuning (36), forcing (32), cubic coefficients per multiset."""
        if self._cache_g != g:
            row = self._basis(g) @ self._coef
            c = row[:-1]
            if self.coupling != 1.0:
                c = c * (self._mask + self.coupling * (1.0 - self._mask))
            sigma = g / self.params.r1 - self.k * np.pi * (1.0 - g * g)   # Omega - omega_k, eqs. (6), (23), (36)
            self._cache = (sigma, row[-1], c)
            self._cache_g = g
        return self._cache

    def dcoeffs(self, g):
        """d/dgamma of (sigma, f_k, c) (the last speed's kept: Newton at a fixed speed asks again)."""
        key = (g, self.coupling)
        if self._dcache_key != key:
            row = self._basis(g)[:-1] @ self._dcoef
            c = row[:-1]
            if self.coupling != 1.0:
                c = c * (self._mask + self.coupling * (1.0 - self._mask))
            self._dcache = (1.0 / self.params.r1 + 2.0 * self.k * np.pi * g, row[-1], c)
            self._dcache_key = key
        return self._dcache

    def complex_residual(self, B, g):
        """F (m,) complex at the amplitudes B (m,) and the speed g."""
        sigma, fk, c = self.coeffs(g)
        Z = np.concatenate([B, np.conj(B)])
        F = self._lin * sigma * B + (c * Z[self._i0] * Z[self._i1] * Z[self._i2]) @ self._to_eq
        F[0] += fk
        return F

    def residual(self, x, g, jacobian=True):
        """(R, dR/dx, dR/dg) with R = (Re F, Im F), the interface of the package's continuation."""
        if jacobian:   # the continuation asks again at the point it has just corrected (its tangent)
            key = (g, x.tobytes())
            if self._last_key == key:
                return self._last
            out = self._residual(x, g, True)
            self._last_key, self._last = key, out
            return out
        return self._residual(x, g, False)

    def _residual(self, x, g, jacobian):
        sigma, fk, c = self.coeffs(g)
        if not jacobian:
            return self._flow.evaluate(x, sigma, fk, c, jacobian=False)
        dsig, dfk, dc = self.dcoeffs(g)
        return self._flow.evaluate(x, sigma, fk, c, dsig, dfk, dc)

    def norm(self, R, g):
        """Residual measure of the continuation: max |R| / |f_k|."""
        return float(np.abs(R).max()) / max(abs(self.coeffs(g)[1]), 1e-300)

    def assess(self, X, gam):
        """(stable, max |F| / |f_k|) at many points: slow-flow eigenvalues in one batched call."""
        return _assess(self, X, gam, lambda x, g: self.residual(x, g)[:2])


def _assess(flow, X, gam, residual_jacobian):
    """(stable, max |F| / |f_k|) of ``flow`` at the states X (n, 2m) and speeds gam (n,), the eigenvalues of all
    slow-flow Jacobians in one batched call; ``residual_jacobian(x, g)`` gives (R, dR/dx) of the flow."""
    m = flow.m
    inv_s = np.concatenate([1.0 / flow.s, 1.0 / flow.s])
    jac = np.empty((len(gam), 2 * m, 2 * m))
    res = np.empty(len(gam))
    for i, (x, g) in enumerate(zip(X, gam)):
        R, J = residual_jacobian(x, float(g))
        jac[i] = np.vstack([J[m:], -J[:m]]) * inv_s[:, None]   # Re B' = Im F / s, Im B' = -Re F / s
        res[i] = flow.norm(R, float(g))
    if not len(gam):
        return np.empty(0, bool), res
    lam = np.linalg.eigvals(jac)
    stable = np.max(lam.real, axis=1) <= _STABILITY_TOL * np.maximum(np.max(np.abs(lam), axis=1), 1e-300)
    return stable, res


# ---------------------------------------------------------------------------------------------- second order
def _check_order(order):
    if isinstance(order, (bool, np.bool_)) or order not in ORDERS:
        raise ValueError(f"order = {order!r} is not allowed; allowed: one of {ORDERS} (1: the consistent first "
                         "order (37'); 2: with v_1 and its feedback, eq. (37''))")
    return int(order)


def _check_v1_modes(n_modes, k, M):
    n_modes = check_mode_number(n_modes, "n_modes")
    need = 3 * (2 * M + 1) * k
    if not need <= n_modes <= MAX_V1_MODES:
        raise ValueError(f"n_modes = {n_modes!r} is not allowed; allowed: an integer {need} <= n_modes <= "
                         f"{MAX_V1_MODES} (v_1 needs the modes up to 3 (2M+1) k = {need})")
    return n_modes


def _check_v1_harmonics(v1_harmonics, M):
    if v1_harmonics is None:
        return
    top = 3 * (2 * M + 1)
    if isinstance(v1_harmonics, (bool, np.bool_)) or not isinstance(v1_harmonics, numbers.Integral) \
            or not 2 * M + 1 <= v1_harmonics <= top or v1_harmonics % 2 == 0:
        raise ValueError(f"v1_harmonics = {v1_harmonics!r} is not allowed; allowed: an odd integer "
                         f"{2 * M + 1} <= v1_harmonics <= {top} (2M+1 to 3 (2M+1))")


def _default_v1_modes(k, M):
    return max(V1_MODES, 3 * (2 * M + 1) * k + 12)


class _Strain:
    """Slope fields of a displacement on the (tau, xi) grid, each (t, b, x): x = v_xi, r = R[v_xi] (the Kelvin strain
    rate, eq. 12 or the material law), xx = v_xixi (material law only, else None)."""

    __slots__ = ("x", "r", "xx", "pairs", "_x2", "_xr")

    def __init__(self, x, r, xx):
        self.x, self.r, self.xx = x, r, xx
        self.pairs = {}                   # the pair forms P(v, v) of :meth:`SecondOrderFlow._trilinear`, once
        self._x2 = self._xr = None

    @property
    def x2(self):
        if self._x2 is None:
            self._x2 = self.x * self.x
        return self._x2

    @property
    def xr(self):
        if self._xr is None:
            self._xr = self.x * self.r
        return self._xr

    def split(self, n):
        """(the first n of the batch, the rest), views."""
        cut = lambda u, s: None if u is None else u[:, s]  # noqa: E731
        head, tail = slice(None, n), slice(n, None)
        return (_Strain(cut(self.x, head), cut(self.r, head), cut(self.xx, head)),
                _Strain(cut(self.x, tail), cut(self.r, tail), cut(self.xx, tail)))

    def join(self, other):
        """The batch of self followed by other (axis 1)."""
        cat = lambda u, v: (None if u is None  # noqa: E731
                            else np.concatenate([np.broadcast_to(u, u.shape), v], axis=1))
        return _Strain(cat(self.x, other.x), cat(self.r, other.r), cat(self.xx, other.xx))


@dataclass(frozen=True)
class _OpsDerivatives:
    """d/dgamma of the gamma-dependent operators of :class:`_Ops` (closed forms), for dF/dgamma."""

    p: np.ndarray
    q: np.ndarray
    pw: np.ndarray
    pR: np.ndarray
    qR: np.ndarray
    pwR: np.ndarray
    Omega: float
    sigma: float
    fac: np.ndarray
    fproj: np.ndarray
    fk: complex


class _Ops:
    """Everything of the second-order evaluation that depends on gamma only (one speed), from the closed form of
    eq. (24), psi_n(xi) = sqrt(2) sin(n pi xi) e^{i n pi gamma xi} (the sines of the grid are tabulated once per flow),
    and on request (:meth:`derivatives`) their gamma-derivatives in closed form."""

    def __init__(self, flow, g):
        p = flow.params
        b = flow.b_n[:, None]                                     # n pi, (N, 1)
        a = b * g
        y = a * flow.xi[None, :]
        ph = np.empty(y.shape, dtype=complex)                     # sqrt(2) e^{i n pi gamma xi}, (N, nx)
        ph.real, ph.imag = np.cos(y), np.sin(y)                   # (the bits of np.exp(1j y), without its cost)
        ph *= np.sqrt(2.0)
        s = flow.sin_t                                            # sin(n pi xi); flow.bcos_t = n pi cos(n pi xi)
        self.psi1 = ph * s
        ias = np.empty(y.shape, dtype=complex)                    # 1j * a * s + b * c, as complex arithmetic does
        ias.real, ias.imag = flow.bcos_t, a * s
        self.p1 = ph * ias                                        # psi_n'
        N = self.p1.shape[0]
        self.p = np.empty((2 * N, y.shape[1]), dtype=complex)     # (2N, nx) signed +n then -n
        self.p[:N] = self.p1
        np.conjugate(self.p1, out=self.p[N:])
        if flow.kelvin == "material":
            c = flow.cos_t
            self.q1 = ph * (-(a * a + b * b) * s + 2j * a * b * c)   # psi_n''
            self.q = np.concatenate([self.q1, np.conj(self.q1)])
        else:
            self.q1 = self.q = None
        mid = np.sqrt(2.0) * np.exp(0.5j * flow.b_n * g) * np.sin(0.5 * flow.b_n)
        self.mid = np.concatenate([mid, np.conj(mid)])            # psi_n(1/2)
        self.pw = np.empty_like(self.p)                           # projection weights: -int X conj(p_n)
        np.multiply(self.p[N:], flow.w, out=self.pw[:N])          # conj(p) w: the halves are each other's conj
        np.multiply(self.p1, flow.w, out=self.pw[N:])
        R = flow.r_index                                          # rows of the resonant modes j in R
        self.pR, self.midR, self.pwR = self.p[R], self.mid[R], self.pw[R]
        self.qR = None if self.q is None else self.q[R]
        om1 = np.pi * (1.0 - g) * (1.0 + g)                       # omega_1, eq. (23)
        self.om1 = om1
        self.Omega = g / p.r1                                     # eq. (6)
        self.sigma = self.Omega - flow.k * om1                    # eq. (36)
        # 1 / (s_n (omega_n - h omega_k)), eq. (71)-(72) corrected
        self.fac = flow.base_fac / om1
        f0 = self.Omega**2 * flow.f_unit                          # f_0 = P e1 Omega^2 (xi - 2 i r1), eq. (5)
        self._psis = np.concatenate([np.conj(self.psi1), self.psi1])
        self.fproj = (f0 * flow.w) @ self._psis.T                 # <f_0, psi_n>
        self.fk = complex(forcing_unchecked(flow.k, np.float64(g), p.e1, p.r1, p.forcing_convention))   # eq. (32)
        self.g = g
        self._flow = flow
        self._d = None

    def derivatives(self):
        """d/dgamma of every operator: d psi_n / d gamma = i n pi xi psi_n, hence d psi_n' / d gamma =
        i n pi (psi_n + xi psi_n'), d psi_n'' / d gamma = i n pi (2 psi_n' + xi psi_n''); d Omega = 1 / r1,
        d omega_1 = -2 pi gamma, d f_0 = 2 Omega / r1 P e1 (xi - 2 i r1); d f_k from the Chebyshev expansion of
        the first-order flow (:meth:`SlowFlow.dcoeffs`)."""
        if self._d is None:
            flow, g = self._flow, self.g
            r1 = flow.params.r1
            b = flow.b_n[:, None]
            ibx = flow.ibx                                        # i n pi xi
            dpsi = ibx * self.psi1
            dp1 = flow.ib * self.psi1 + ibx * self.p1
            N = dp1.shape[0]
            dp = np.empty((2 * N, dp1.shape[1]), dtype=complex)
            dp[:N] = dp1
            np.conjugate(dp1, out=dp[N:])
            dpw = np.empty_like(dp)                               # conj(dp) w, by halves as in __init__
            np.multiply(dp[N:], flow.w, out=dpw[:N])
            np.multiply(dp1, flow.w, out=dpw[N:])
            R = flow.r_index
            if self.q1 is not None:
                dq1 = 2j * b * self.p1 + ibx * self.q1
                dq = np.concatenate([dq1, np.conj(dq1)])
                dqR = dq[R]
            else:
                dq = dqR = None
            f0 = self.Omega**2 * flow.f_unit
            df0 = (2.0 * self.Omega / r1) * flow.f_unit
            psis = self._psis
            dpsis = np.concatenate([np.conj(dpsi), dpsi])
            dfproj = (df0 * flow.w) @ psis.T + (f0 * flow.w) @ dpsis.T
            self._d = _OpsDerivatives(p=dp, q=dq, pw=dpw, pR=dp[R], qR=dqR, pwR=dpw[R], Omega=1.0 / r1,
                                      sigma=1.0 / r1 + 2.0 * flow.k * np.pi * g,
                                      fac=self.fac * (2.0 * np.pi * g / self.om1), fproj=dfproj,
                                      fk=complex(flow.first.dcoeffs(g)[1]))
        return self._d


# the weights base of :class:`SecondOrderFlow` by (k, n_modes, harmonics of v_1): independent of the belt, the
# forcing and gamma, so the flows of one truncation share them (bit-identical: the same array, read-only)
_BASE_FACTORS = {}


def _base_factors(k, N, h1):
    """(H1, 2N) 1 / (s_n (omega_n - h omega_k)) at gamma = 0 times omega_1(0), zero at n = h k (cached)."""
    key = (int(k), int(N), tuple(int(h) for h in h1))
    base = _BASE_FACTORS.get(key)
    if base is None:
        n_abs = np.arange(1, N + 1)
        signed = np.r_[n_abs, -n_abs]
        base = np.empty((len(h1), 2 * N))
        for i, h in enumerate(h1):
            W = h * k * float(omega(1, 0.0))
            with np.errstate(divide="ignore"):
                base[i] = modal_factors(signed, W, 0.0) * float(omega(1, 0.0))
            base[i, signed == h * k] = 0.0
        base.setflags(write=False)
        _BASE_FACTORS[key] = base
    return base


class SecondOrderFlow:
    """The slow flow (37'') of the second order in real form, with the interface of :class:`SlowFlow`.

    The steady states of :func:`continuation` and :func:`steady_states` with ``order=2`` are its zeros (continued
    through :class:`TabulatedSecondOrderFlow`, its table in gamma).

    Parameters
    ----------
    params, k, M, model, viscous, n_quadrature
        As in :class:`SlowFlow` (``n_quadrature``: the nodes in xi of the time-domain evaluation).
    n_modes : int, optional
        Modes per sign n = +-1..+-n_modes in the modal sums of v_1, as in :func:`continuation`.
    v1_harmonics : int, optional
        v_1 kept on the harmonics h <= v1_harmonics only, as in :func:`steady_states`.

    Attributes
    ----------
    first : SlowFlow
        The first-order flow of the same truncation.
    h0, h1 : ndarray of int
        The harmonics of v_0 (1, 3, ..., 2M+1) and of v_1 (1, 3, ..., 3 (2M+1), or those <= ``v1_harmonics``).
    blend : float
        Factor on the feedback of v_1 (1: the flow (37'')).

    Notes
    -----
    :meth:`residual` gives (F, dF/dx, dF/dgamma); :meth:`evaluate` F and the midspan harmonics of v_0 + v_1 at many
    states; :meth:`tangent` and :meth:`wirtinger` the derivatives of F along given directions of B and with respect to
    B and conj(B); :meth:`midspan` the midspan amplitude.

    Evaluated in the time domain on a (tau, xi) grid (alternating frequency-time, as harmonic balance does): v_0 and
    its strain rate from B, the flux X(v_0) of N, its harmonics projected on every psi_n (n = +-1..+-N), v_1 from the
    state-space modal sum at the fast frequencies h omega_k (:func:`beltvib.theory.bvp.modal_factors`), the
    linearized flux dX(v_0; v_1) and its projections on psi_j.

    Jacobians (the book, "How the solvers work"): the flux is X(v) = T(v, v, v) with T the symmetric trilinear form
    of the model (:meth:`_trilinear`), so the linearized flux is 3 T(v, v, u) and its derivative in v along w is
    6 T(v, w, u); one tangent pass through the same evaluation along the 2|R| real directions of B (and gamma) gives
    dF exactly (to rounding).
    """

    def __init__(self, params, k, M, model, viscous, n_quadrature=None, n_modes=None, v1_harmonics=None):
        self.first = SlowFlow(params, k, M, model, viscous, n_quadrature)
        k, M = self.first.k, self.first.M
        if n_quadrature is not None:
            n_quadrature = check_mode_number(n_quadrature, "n_quadrature")
        if n_modes is not None:
            n_modes = _check_v1_modes(n_modes, k, M)
        _check_v1_harmonics(v1_harmonics, M)
        self.params, self.k, self.M, self.model, self.viscous = params, k, M, model, viscous
        self.modes, self.m, self.s = self.first.modes, self.first.m, self.first.s
        self.kelvin = params.kelvin
        self.n_modes = N = _default_v1_modes(k, M) if n_modes is None else n_modes
        self.n_abs = np.arange(1, N + 1)
        self.signed = np.r_[self.n_abs, -self.n_abs]
        top = max(self.modes)
        # the integrands carry wavenumbers up to (3 (2M+1) k + N) pi (1 + gamma) (< 2 pi (3 (2M+1) k + N))
        self.n_xi = (int(np.pi * (3 * top + N)) + 48) if n_quadrature is None else n_quadrature
        self.xi, self.w = gauss_legendre(self.n_xi)
        self.b_n = np.pi * self.n_abs
        self.sin_t = np.sin(np.outer(self.b_n, self.xi))
        self.cos_t = np.cos(np.outer(self.b_n, self.xi))
        self.bcos_t = self.b_n[:, None] * self.cos_t               # n pi cos(n pi xi), for psi_n' (:class:`_Ops`)
        self.ib = 1j * self.b_n[:, None]                           # i n pi and i n pi xi, for :meth:`_Ops.derivatives`
        self.ibx = self.ib * self.xi[None, :]
        self.f_unit = forcing_prefactor(params.forcing_convention) * params.e1 * (self.xi - 2j * params.r1)   # eq. (5)
        self.h0 = np.array(self.modes) // k                       # harmonics of v_0: 1, 3, ..., 2M+1
        self.h0i = (self.h0 - 1) // 2                             # their positions in h1
        self.h1 = np.arange(1, 3 * (2 * M + 1) + 1, 2)            # harmonics of N(v_0) and v_1: 1, 3, ..., 3 (2M+1)
        if v1_harmonics is not None:   # v_1 kept on the harmonics <= v1_harmonics only (the truncation of an HB with H)
            self.h1 = self.h1[self.h1 <= max(v1_harmonics, 2 * M + 1)]
        self.n_t = 6 * (2 * M + 1) + 2                           # alias-free for products up to harmonic 6 (2M+1)
        th = 2.0 * np.pi * np.arange(self.n_t) / self.n_t
        self.E0 = np.exp(1j * np.outer(self.h0, th))
        self.E1 = np.exp(1j * np.outer(self.h1, th))
        self._synth = {id(E): np.ascontiguousarray(np.concatenate([2.0 * E.real.T, -2.0 * E.imag.T], axis=1))
                       for E in (self.E0, self.E1)}   # fields from harmonic amplitudes (:meth:`_field`)
        self._dft = {flag: (np.ascontiguousarray(E.real / self.n_t), np.ascontiguousarray(-E.imag / self.n_t))
                     for flag, E in ((False, self.E1), (True, self.E0))}   # harmonics h1 / h0 of a sampled field
        self.r_index = np.array([j - 1 for j in self.modes])      # +j rows of the signed list
        # v_1 weights 1 / (s_n (omega_n - h omega_k)) = base / omega_1(gamma): s_n = 2 n pi and omega_n - h omega_k =
        # (n - h k) omega_1 at every speed (eqs. 23, 33-34), so base is taken once at gamma = 0; the resonant mode
        # n = h k of each harmonic is excluded (the psi_j, j in R, are the unknowns B_j; the others are truncated)
        self.base_fac = _base_factors(k, N, self.h1)
        self._dirs = np.concatenate([np.eye(self.m), 1j * np.eye(self.m)]).astype(complex)   # d Re B_i, d Im B_i
        self.blend = 1.0
        self._ops_cache = {}
        # (R, J, midspan harmonics) of every exact-Jacobian evaluation with dF/dgamma, by (gamma, x): the corrector
        # returns the point it last evaluated, so :func:`_summary` finds every point of a curve here
        self._memo = {}
        self._tangent_mid = None
        self._last_key = None

    # ------------------------------------------------------------------ evaluation
    def ops(self, g):
        """The flow's operators at the speed g (sigma, Omega, the modal factors of v_1; the last few are cached)."""
        o = self._ops_cache.get(g)
        if o is None:
            if len(self._ops_cache) > 6:
                self._ops_cache.clear()
            o = self._ops_cache[g] = _Ops(self, g)
        return o

    def coeffs(self, g):
        """(sigma, f_k, c) of the first-order flow at one speed (:meth:`SlowFlow.coeffs`)."""
        return self.first.coeffs(g)

    def _field(self, A, E):
        """2 Re sum_h A_h(xi) e^{i h theta}: amplitudes A (H, b, x), E (H, t) -> field (t, b, x)."""
        H, b, x = A.shape
        A2 = A.reshape(H, b * x)
        Es = self._synth.get(id(E))
        if Es is None:
            Es = np.ascontiguousarray(np.concatenate([2.0 * E.real.T, -2.0 * E.imag.T], axis=1))   # (t, 2H)
        # one real product with contiguous operands (the strided .real / .imag views made matmul slow)
        return (Es @ np.concatenate([A2.real, A2.imag])).reshape(-1, b, x)

    def _harm(self, X, idx):
        """Complex amplitudes X_h of X = sum_h X_h e^{i h theta} + cc for the harmonics idx: (t, b, x) -> (H, b, x)
        (the discrete Fourier sum (1/n_t) sum_t X(theta_t) e^{-i h theta_t} as two real products: n_t is small)."""
        t, b, x = X.shape
        if t == 1:   # one sample (single-harmonic components, :func:`_table_values`): every harmonic is the sample
            return X if len(idx) == 1 else np.repeat(X, len(idx), axis=0)
        if idx is self.h0 or idx is self.h1:
            Er, Ei = self._dft[idx is self.h0]
        else:
            E = np.exp(-2j * np.pi * np.outer(idx, np.arange(t)) / t) / t
            Er, Ei = E.real, E.imag
        X2 = X.reshape(t, b * x)
        return (Er @ X2 + 1j * (Ei @ X2)).reshape(-1, b, x)

    @staticmethod
    def _project(Ah, P):
        """-int A_h conj(p_n) for amplitudes (H, b, x) and weighted conj slopes P (n, x): (H, b, n)."""
        H, b, x = Ah.shape
        return -(Ah.reshape(H * b, x) @ P.T).reshape(H, b, -1)

    def _strain(self, Ax, Axx, Ar, E):
        """The fields of :class:`_Strain` from their harmonic amplitudes (H, b, x), in one product."""
        b = Ax.shape[1]
        f = self._field(np.concatenate([Ax, Ar] if Axx is None else [Ax, Ar, Axx], axis=1), E)
        return _Strain(f[:, :b], f[:, b:2 * b], None if Axx is None else f[:, 2 * b:])

    def _v1_amplitudes(self, o, D):
        """Slope amplitudes (H1, b, x) of v_1 = sum_h sum_n D_hn psi_n e^{i h theta} + cc: (Ux, Uxx or None)."""
        H1, nb, _ = D.shape
        D2 = D.reshape(H1 * nb, -1)
        Ux = (D2 @ o.p).reshape(H1, nb, -1)
        Uxx = (D2 @ o.q).reshape(H1, nb, -1) if o.q is not None else None
        return Ux, Uxx

    def _trilinear(self, a, b, c, idx, Wr, g, dWr=None):
        """Harmonics ``idx`` (H, b, x) of the symmetric trilinear form T of the flux, X(v) = T(v, v, v) with
        N = d/dxi X:

        full (eqs. 11-12), X = E_e v_xi^3 / 2 + E_v v_xi^2 R[v_xi]:
            T(a, b, c) = (E_e / 2) a_x b_x c_x + (E_v / 3) (a_x b_x c_r + a_x b_r c_x + a_r b_x c_x);
        quasi-static (eq. 57), X = sigma(tau) v_xi, with P(a, b) the symmetric pair form of sigma:
            T(a, b, c) = (P(a, b) c_x + P(b, c) a_x + P(a, c) b_x) / 3,
            "derived": P(a, b) = (E_e / 2) int a_x b_x + (E_v / 2) int (a_x b_r + a_r b_x);
            "paper": harmonic h of T_e (P_e = (1/2) int a_x b_x) times E_e + (2/3) E_v i h W, plus (material law)
            E_v gamma T_g (P_g = (1/2) int (a_x b_xx + a_xx b_x)).
        3 T(v, v, u) is the linearization 3 N(v, v, u) of (37''), 6 T(v, w, u) its derivative in v along
        w. With ``dWr`` (d W / d gamma of the rate frequency) also returns the derivative of T in the explicit gamma of
        the coefficients ("paper" only; None otherwise): the gamma-derivative of the fields is the caller's."""
        p = self.params
        Ee, Ev = p.Ee, p.Ev
        same = a is b                     # T(v, v, c): the pair products of v are computed once
        if self.model == "full":
            if same:   # a.x2 (E_e c.x / 2 + E_v c.r / 3) + (2 E_v / 3) a.xr c.x, in place (the same roundings)
                if "f" not in a.pairs:
                    a.pairs["f"] = (2.0 * Ev / 3.0) * a.xr
                X = np.multiply(c.x, 0.5 * Ee)
                tmp = np.multiply(c.r, Ev / 3.0)
                X += tmp
                X *= a.x2
                np.multiply(a.pairs["f"], c.x, out=tmp)
                X += tmp
            else:
                # (a.x b.x) (E_e c.x / 2 + E_v c.r / 3) + (E_v / 3) c.x (a.x b.r + a.r b.x), in place
                X = np.multiply(a.x, b.x)
                if X.shape != np.broadcast_shapes(X.shape, c.x.shape):
                    X = X * (0.5 * Ee * c.x + (Ev / 3.0) * c.r) + (Ev / 3.0) * c.x * (a.x * b.r + a.r * b.x)
                else:
                    X *= 0.5 * Ee * c.x + (Ev / 3.0) * c.r
                    tmp = np.multiply(a.x, b.r)
                    tmp2 = np.multiply(a.r, b.x)
                    tmp += tmp2
                    tmp *= (Ev / 3.0) * c.x
                    X += tmp
            out = self._harm(X, idx)
            return out if dWr is None else (out, None)
        w = self.w

        def ip(u, v):
            return np.sum(u * v * w, axis=-1)[..., None]

        def sym(P, key):
            if same:
                if key not in a.pairs:
                    a.pairs[key] = P(a, a)
                return (a.pairs[key] * c.x + 2.0 * P(a, c) * a.x) / 3.0
            return (P(a, b) * c.x + P(b, c) * a.x + P(a, c) * b.x) / 3.0

        if self.viscous == "derived":
            out = self._harm(sym(lambda u, v: 0.5 * Ee * ip(u.x, v.x) + 0.5 * Ev * (ip(u.x, v.r) + ip(u.r, v.x)),
                                 "d"), idx)
            return out if dWr is None else (out, None)
        Te = self._harm(sym(lambda u, v: 0.5 * ip(u.x, v.x), "e"), idx)
        out = (Ee + (2.0 / 3.0) * Ev * 1j * Wr * idx)[:, None, None] * Te
        if self.kelvin == "material":
            Tg = self._harm(sym(lambda u, v: 0.5 * (ip(u.x, v.xx) + ip(u.xx, v.x)), "g"), idx)
            out = out + Ev * g * Tg
        if dWr is None:
            return out
        d = ((2.0 / 3.0) * Ev * 1j * dWr * idx)[:, None, None] * Te
        if self.kelvin == "material":
            d = d + Ev * Tg
        return out, d

    def evaluate(self, B, g, rate_frequency=None, second=True):
        """(F (b, m) complex, c (b, H1) harmonics of v_0 + v_1 at xi = 1/2) for B (b, m) at one speed.

        ``rate_frequency``: the frequency of harmonic 1 in the Kelvin rates (default Omega, the actual one; omega_k
        gives the first-order rates of (28')).  ``second=False``: the first-order part alone (no v_1)."""
        o = self.ops(g)
        Wr = o.Omega if rate_frequency is None else rate_frequency
        mat = self.kelvin == "material"
        B = np.asarray(B, dtype=complex)
        nb = B.shape[0]
        h0i = self.h0i
        Bt = B.T[:, :, None]
        Ax = Bt * o.pR[:, None, :]                                 # harmonic amplitudes of v_0,xi (m, b, x)
        Axx = Bt * o.qR[:, None, :] if mat else None
        Ar = (1j * Wr * self.h0)[:, None, None] * Ax + (g * Axx if mat else 0.0)   # R[v_xi]
        v = self._strain(Ax, Axx, Ar, self.E0)
        idx1 = self.h1
        G = self._project(self._trilinear(v, v, v, idx1, Wr, g), o.pw)   # <N_h, psi_n>, (H1, b, 2N)
        G[0] += o.fproj                                            # + <f_0, psi_n> at harmonic 1 (eq. 5)
        C = G[h0i, :, self.r_index].T                              # <N(v_0)_{h_j} + f, psi_j>, (b, m)
        C[:, 0] += o.fk - o.fproj[self.r_index[0]]                 # f_k of eq. (32) in closed form
        F = ((self.h0 * o.sigma) * self.s)[None, :] * B + C        # Delta_j s_j B_j + ..., Delta_j = (j/k) sigma
        if not second:
            mid = np.zeros((nb, idx1.size), dtype=complex)
            mid[:, h0i] = B * o.midR[None]
            return F, mid
        D = G * o.fac[:, None, :]                                  # modal coordinates of v_1 (H1, b, 2N)
        Ux, Uxx = self._v1_amplitudes(o, D)
        Ur = (1j * Wr * idx1)[:, None, None] * Ux + (g * Uxx if mat else 0.0)
        u = self._strain(Ux, Uxx, Ur, self.E1)
        L = 3.0 * self._trilinear(v, v, u, self.h0, Wr, g)         # 3 N(v_0, v_0, v_1), harmonics of v_0
        dproj = -np.sum(L * o.pwR[:, None, :], axis=-1).T          # <3 N(v_0, v_0, v_1)_{h_j}, psi_j>, (b, m)
        F = F + self.blend * dproj
        mid = (D @ o.mid).T                                        # v_1 harmonics at xi = 1/2, (b, H1)
        mid[:, h0i] += B * o.midR[None]
        return F, mid

    def tangent(self, B, g, dB, dgamma=False):
        """F (m,) at one state B (m,) and its derivatives dF (d, m) along the real directions dB (d, m) of B (F is not
        complex-differentiable: dF[dB] = dF/dB dB + dF/dconj(B) conj(dB)), plus d/dgamma as a last row if ``dgamma``.

        The same pass as :meth:`evaluate` (Kelvin rates at Omega) carried to first order in the perturbation (forward
        mode): v_0 and v_1 are linear in their amplitudes, the flux is T(v, v, v), its tangent 3 T(v, v, dv), the
        tangent of the feedback 3 T(v, v, u) is 6 T(v, dv, u) + 3 T(v, v, du); along gamma the operators of
        :meth:`_Ops.derivatives` enter too."""
        o = self.ops(g)
        Wr = o.Omega
        mat = self.kelvin == "material"
        h0, h1, h0i, r = self.h0, self.h1, self.h0i, self.r_index
        B = np.asarray(B, dtype=complex)
        dB = np.asarray(dB, dtype=complex)
        rate0 = (1j * Wr * h0)[:, None, None]
        rate1 = (1j * Wr * h1)[:, None, None]
        # primal, one state (batch axis of size 1)
        Bt = B[:, None, None]
        Ax = Bt * o.pR[:, None, :]
        Axx = Bt * o.qR[:, None, :] if mat else None
        Ar = rate0 * Ax + (g * Axx if mat else 0.0)
        # tangent amplitudes of v_0 along the directions (m, d, x), and along gamma
        dBt = dB.T[:, :, None]
        dAx = dBt * o.pR[:, None, :]
        dAxx = dBt * o.qR[:, None, :] if mat else None
        dAr = rate0 * dAx + (g * dAxx if mat else 0.0)
        if dgamma:
            od = o.derivatives()
            gAx = Bt * od.pR[:, None, :]
            gAxx = Bt * od.qR[:, None, :] if mat else None
            gAr = rate0 * gAx + (1j * od.Omega * h0)[:, None, None] * Ax + ((g * gAxx + Axx) if mat else 0.0)
            dAx = np.concatenate([dAx, gAx], axis=1)
            dAr = np.concatenate([dAr, gAr], axis=1)
            if mat:
                dAxx = np.concatenate([dAxx, gAxx], axis=1)
        # v_0 and its tangents dv as one batch of fields (v first)
        cat = lambda u, w: None if u is None else np.concatenate([u, w], axis=1)   # noqa: E731
        vdv = self._strain(cat(Ax, dAx), cat(Axx, dAxx), cat(Ar, dAr), self.E0)
        v, dv = vdv.split(1)
        # first-order part: G = <N(v_0)_h + f, psi_n>; T(v, v, v) and its tangent 3 T(v, v, dv) as one batch
        if dgamma:
            Th, Xg = self._trilinear(v, v, vdv, h1, Wr, g, dWr=od.Omega)
        else:
            Th = self._trilinear(v, v, vdv, h1, Wr, g)
        Gall = self._project(Th, o.pw)
        G, dG = Gall[:, :1].copy(), 3.0 * Gall[:, 1:]                             # (H1, 1, 2N), (H1, d, 2N)
        G[0] += o.fproj
        Xh = Th[:, :1]
        if dgamma:
            extra = self._project(Xh, od.pw)[:, 0] + (0.0 if Xg is None else self._project(Xg[:, :1], o.pw)[:, 0])
            extra[0] += od.fproj
            dG[:, -1] += extra
        lin = (h0 * o.sigma) * self.s
        C = G[h0i, 0][:, r].diagonal().copy()
        C[0] += o.fk - o.fproj[r[0]]
        F = lin * B + C
        dC = dG[h0i][:, :, r].diagonal(axis1=0, axis2=2).copy()                  # (d, m)
        nd = dB.shape[0]
        dF = np.zeros((nd + (1 if dgamma else 0), self.m), dtype=complex)
        dF[:nd] = lin * dB
        dF += dC
        if dgamma:
            dF[-1] += (h0 * od.sigma) * self.s * B
            dF[-1, 0] += od.fk - od.fproj[r[0]]
        # second-order part: v_1 and the feedback 3 T(v_0, v_0, v_1)
        D = G * o.fac[:, None, :]                                                 # (H1, 1, 2N)
        dD = dG * o.fac[:, None, :]
        Ux, Uxx = self._v1_amplitudes(o, D)
        Ur = rate1 * Ux + (g * Uxx if mat else 0.0)
        dUx, dUxx = self._v1_amplitudes(o, dD)
        if dgamma:
            dD_g = G[:, 0] * od.fac                                               # the weights' own derivative
            gx = (dD_g @ o.p)[:, None, :] + (D[:, 0] @ od.p)[:, None, :]
            dUx[:, -1:] += gx
            if mat:
                gxx = (dD_g @ o.q)[:, None, :] + (D[:, 0] @ od.q)[:, None, :]
                dUxx[:, -1:] += gxx
        dUr = rate1 * dUx + (g * dUxx if mat else 0.0)
        if dgamma:
            dUr[:, -1:] += (1j * od.Omega * h1)[:, None, None] * Ux + (Uxx if mat else 0.0)
        udu = self._strain(cat(Ux, dUx), cat(Uxx, dUxx), cat(Ur, dUr), self.E1)
        u, du = udu.split(1)
        if dgamma:
            Tu, Lg = self._trilinear(v, v, udu, h0, Wr, g, dWr=od.Omega)
            Lg = None if Lg is None else Lg[:, :1]
        else:
            Tu = self._trilinear(v, v, udu, h0, Wr, g)
        L = Tu[:, :1]                                                             # T(v, v, u)
        dL = 6.0 * self._trilinear(v, dv, u, h0, Wr, g) + 3.0 * Tu[:, 1:]         # (m, d, x)
        F = F - self.blend * 3.0 * np.sum(L[:, 0] * o.pwR, axis=-1)
        ddp = -np.sum(dL * o.pwR[:, None, :], axis=-1).T                          # (d, m)
        if dgamma:
            ddp[-1] -= 3.0 * np.sum(L[:, 0] * od.pwR, axis=-1)
            if Lg is not None:
                ddp[-1] -= 3.0 * np.sum(Lg[:, 0] * o.pwR, axis=-1)
        dF += self.blend * ddp
        mid = (D @ o.mid).T                                                       # as :meth:`evaluate`, (1, H1)
        mid[:, h0i] += B * o.midR[None]
        self._tangent_mid = mid
        return F, dF

    def wirtinger(self, B, g):
        """(dF/dB, dF/dconj(B)), each (m, m) [equation, mode], from the two real directions of each B_i:
        dF[e_i] = dF/dB_i + dF/dconj(B_i), dF[i e_i] = i (dF/dB_i - dF/dconj(B_i))."""
        m = self.m
        _, dF = self.tangent(B, g, self._dirs)
        dx, dy = dF[:m].T, dF[m:].T
        return 0.5 * (dx - 1j * dy), 0.5 * (dx + 1j * dy)

    def complex_residual(self, B, g):
        """F (m,) complex at the amplitudes B (m,) and the speed g (:meth:`evaluate` of one state)."""
        F, _ = self.evaluate(np.asarray(B, dtype=complex)[None], g)
        return F[0]

    # ------------------------------------------------------------------ the interface of the continuation
    residual = SlowFlow.residual   # the same memo of the last (R, J, dR/dg) as the first-order flow

    def _residual(self, x, g, jacobian, speed_derivative=True):
        m = self.m
        if not jacobian:
            F, _ = self.evaluate((x[:m] + 1j * x[m:])[None], g)
            return np.concatenate([F[0].real, F[0].imag])
        F, dF = self.tangent(x[:m] + 1j * x[m:], g, self._dirs, dgamma=speed_derivative)
        # columns: d/d Re B_i = dF/dB_i + dF/dconj B_i, d/d Im B_i = i (dF/dB_i - dF/dconj B_i)
        # (eq. J of the docstring)
        J = np.concatenate([dF[:2 * m].real.T, dF[:2 * m].imag.T])
        dg = np.concatenate([dF[-1].real, dF[-1].imag]) if speed_derivative else None
        R = np.concatenate([F.real, F.imag])
        if speed_derivative:
            if len(self._memo) >= _MEMO_SIZE:
                self._memo.clear()
            self._memo[(g, x.tobytes())] = (R, J, self._tangent_mid)
        return R, J, dg

    norm = SlowFlow.norm

    def assess(self, X, gam):
        """(stable, max |F| / |f_k|) at many points, as :meth:`SlowFlow.assess`."""
        return _assess(self, X, gam, lambda x, g: self._residual(x, g, True, speed_derivative=False)[:2])

    def midspan(self, X, gam):
        """max over tau of |v_0 + v_1| at xi = 1/2 for states X (n, 2m) at speeds gam (n,)."""
        m = self.m
        out = np.empty(len(gam))
        r = self.h1.astype(float)
        for i, (x, g) in enumerate(zip(X, gam)):
            _, c = self.evaluate((x[:m] + 1j * x[m:])[None], float(g))
            out[i] = _max_abs_series(c, r)[0]
        return out


# ---------------------------------------------------------------------------------------------- second order, tabulated
_TABLE_TOL = 1e-13     # the last Chebyshev coefficients of every tabulated coefficient, relative to its size
#: Chebyshev node counts a :class:`TabulatedSecondOrderFlow` tries in turn until the tail is below its tolerance.
TABLE_NODES = (16, 32, 64, 128)
_TABLE_STRUCTURES = {}


def _orderings(t):
    """Distinct orderings of the multiset t (a tuple)."""
    n = math.factorial(len(t))
    for v in set(t):
        n //= math.factorial(t.count(v))
    return n


class _TableStructure:
    """Index bookkeeping of the second-order flow (37'') as a polynomial in Z = (B, conj B) (independent of gamma).

    The signed components s = 0..2|R|-1 of v_0 are +h_j (B_j) then -h_j (conj B_j).  N(v_0) at harmonic h on psi_n
    is a cubic form over the multisets ``mono3`` (sum of harmonics h); v_1 at (h, n) is fac_hn times it (plus the
    forcing at h = 1), so the feedback 3 T(v_0, v_0, v_1) on psi_j is a form of degree 2 (forcing) and 5 in Z, summed
    over the ``terms`` of equation j (pair of components, sign, the field of v_1).  F_j is the sum over the monomials
    of equation j (degree 0: f_k; 1: Delta_j s_j B_j; 3: the first order; 2 and 5: the feedback, times blend)."""

    def __init__(self, h0, h1):
        h0, h1 = np.asarray(h0), np.asarray(h1)
        m = h0.size
        m2 = 2 * m
        hs = np.r_[h0, -h0]
        where1 = {int(h): i for i, h in enumerate(h1)}
        cwr = itertools.combinations_with_replacement
        mono3 = [t for t in cwr(range(m2), 3) if int(hs[list(t)].sum()) in where1]
        self.idx3 = np.array(mono3, dtype=int).reshape(-1, 3)
        self.ih3 = np.array([where1[int(hs[list(t)].sum())] for t in mono3], dtype=int)
        self.mult3 = np.array([_orderings(t) for t in mono3], dtype=float)
        self.groups = [np.flatnonzero(self.ih3 == i) for i in range(h1.size)]
        pairs = list(cwr(range(m2), 2))
        self.pairs = np.array(pairs, dtype=int)
        self.mult2 = np.array([_orderings(t) for t in pairs], dtype=float)
        flip = lambda t: tuple((s + m) % m2 for s in t)   # noqa: E731  conj: +h_j <-> -h_j
        keys = {}

        def key(j, t):
            return keys.setdefault((j, tuple(sorted(t))), len(keys))

        self.mu_fk = key(0, ())
        self.mu_lin = np.array([key(j, (j,)) for j in range(m)], dtype=int)   # Delta_j s_j B_j
        first = [(t, j, key(j, mono3[t])) for j in range(m) for t in self.groups[where1[int(h0[j])]]]
        self.first_t, self.first_j, self.first_mu = (np.array(v, dtype=int) for v in zip(*first))
        # the feedback on psi_j: per equation j, one term per (pair of components, sign, field of v_1): the field of
        # v_1 made by the cubic monomial t (t >= 0) or by the forcing (t = -1), conjugated where the sign is -1
        self.terms = []
        for j in range(m):
            rows = []
            for p, (a, b) in enumerate(pairs):
                need = int(h0[j] - hs[a] - hs[b])
                if abs(need) in where1:
                    ih, sig = where1[abs(need)], (1 if need > 0 else -1)
                    rows += [(p, sig, t, key(j, pairs[p] + (mono3[t] if sig > 0 else flip(mono3[t]))))
                             for t in self.groups[ih]]
                    if h1[ih] == 1:
                        rows.append((p, sig, -1, key(j, pairs[p])))
            self.terms.append(tuple(np.array(v, dtype=int) for v in zip(*rows)) if rows else None)
        self.blocks = [_blocks(terms) for terms in self.terms]
        self.n_mono = len(keys)
        ks = list(keys)
        self.eq = np.array([k[0] for k in ks], dtype=int)
        self.degree = np.array([len(k[1]) for k in ks], dtype=int)
        self.idx = np.full((self.n_mono, 5), m2, dtype=int)      # index m2: the constant 1 appended to Z
        for i, k in enumerate(ks):
            self.idx[i, :len(k[1])] = k[1]
        self.feedback = np.isin(self.degree, (2, 5))
        # midspan harmonics of v_0 + v_1: (h, monomial) -> coefficient, degrees 0 (forcing), 1 (B_j) and 3
        mkeys = {}

        def mkey(ih, t):
            return mkeys.setdefault((ih, tuple(sorted(t))), len(mkeys))

        self.mid_mu3 = [np.array([mkey(i, mono3[t]) for t in g], dtype=int) for i, g in enumerate(self.groups)]
        self.mid_mu0 = mkey(0, ())
        self.mid_mu1 = np.array([mkey(where1[int(h0[j])], (j,)) for j in range(m)], dtype=int)
        mk = list(mkeys)
        self.mid_h = np.array([k[0] for k in mk], dtype=int)
        self.mid_idx = np.full((len(mk), 3), m2, dtype=int)
        for i, k in enumerate(mk):
            self.mid_idx[i, :len(k[1])] = k[1]
        self.mid_degree = np.array([len(k[1]) for k in mk], dtype=int)
        self.v1_harmonic = np.r_[h1[self.ih3], 1]                 # the harmonic of each field of v_1 (rows of D)
        self._local_plan = None

    def local_plan(self):
        """The feedback blocks laid out for :func:`_feedback_local` (:class:`_LocalPlan`), made once."""
        if self._local_plan is None:
            self._local_plan = _LocalPlan(self)
        return self._local_plan


class _LocalPlan:
    """The feedback blocks of every equation (:func:`_blocks`) laid out for :func:`_feedback_local`.

    ``t0``: the first field of v_1 of every block (its harmonic gives the block's rate), each once; per equation j
    with feedback terms ``equations[j]`` = (rate, pos, neg, blocks): ``rate`` (pairs,) per pair the index of its
    block's rate among (the rates of ``t0``, then their conjugates: sign -1), ``pos`` / ``neg`` the pairs of the
    blocks of sign +1 / -1, block after block; ``blocks`` per block (sign, start, stop, field key, fields t, factor
    -3 mult2 of its pairs): its rows in ``pos`` or ``neg`` and the key of its fields of v_1 (rows t of D, conjugated
    for sign -1; the same key for every equation that needs them).  ``mu``: the monomials of all terms, equation
    after equation and block after block, as :func:`_feedback_local` adds them."""

    def __init__(self, st):
        keys, mus, t0 = {}, [], {}
        for blocks in st.blocks:
            for _, t, _, _ in blocks:
                t0.setdefault(int(t[0]), len(t0))
        self.t0 = list(t0)
        n_pairs = st.pairs.shape[0]
        self.equations = []
        for blocks in st.blocks:
            if not blocks:
                self.equations.append(None)
                continue
            rate = np.zeros(n_pairs, dtype=int)          # (a pair in no block of the equation: its row unused)
            split = {1: [], -1: []}
            laid = []
            for sign, t, pairs, mu in blocks:
                sign = int(sign)
                rate[pairs] = t0[int(t[0])] + (0 if sign > 0 else len(t0))
                start = sum(p.size for p in split[sign])
                split[sign].append(pairs)
                key = keys.setdefault((sign, tuple(int(v) for v in t)), len(keys))
                laid.append((sign, start, start + pairs.size, key, t, -3.0 * st.mult2[pairs]))
                mus.append(mu.ravel())
            pos, neg = (np.concatenate(split[s]) if split[s] else np.zeros(0, dtype=int) for s in (1, -1))
            self.equations.append((rate, pos, neg, laid))
        self.mu = np.concatenate(mus) if mus else np.zeros(0, dtype=int)
        self.n_keys = len(keys)


@dataclass(frozen=True)
class TableCoefficients:
    """The polynomial form of the second-order flow at one speed (:func:`table_coefficients`).

    coef : (n_mono,) complex, the coefficients of F (the linear term Delta_j s_j B_j left zero);
    mid : (n_mid,) complex, those of the midspan harmonics of v_0 + v_1;
    degree, mid_degree : the degree in (B, conj B) of each;
    feedback : (n_mono,) bool, the coefficients of the feedback of v_1.
    """

    coef: np.ndarray
    mid: np.ndarray
    degree: np.ndarray
    mid_degree: np.ndarray
    feedback: np.ndarray


def table_coefficients(flow, gamma, local=None) -> TableCoefficients:
    """The coefficients of the second-order flow's polynomial form at one speed, as its table in gamma
    (:class:`TabulatedSecondOrderFlow`) takes them at each node.

    Parameters
    ----------
    flow : SecondOrderFlow
    gamma : float
        0 <= gamma < 1.
    local : bool or None
        The feedback terms by the linearity of the local flux in v_1 (True; the default for the full model) or
        field by field on the xi grid (False; the quasi-static models, whose flux is an integral in xi).

    Returns
    -------
    TableCoefficients

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    if not isinstance(flow, SecondOrderFlow):
        raise ValueError(f"flow = {flow!r} is not allowed; allowed: a SecondOrderFlow")
    g = float(check_gamma(gamma, "gamma"))
    if local is not None and not isinstance(local, (bool, np.bool_)):
        raise ValueError(f"local = {local!r} is not allowed; allowed: True, False or None")
    if local and flow.model != "full":
        raise ValueError(f"local = {local!r} is not allowed for model = {flow.model!r}; allowed: True for the full "
                         "model only (a flux local in xi)")
    st = _table_structure(flow.h0, flow.h1)
    coef, mid = _table_values(flow, st, g, local=local)
    return TableCoefficients(coef=coef, mid=mid, degree=st.degree, mid_degree=st.mid_degree, feedback=st.feedback)


def _blocks(terms):
    """The feedback terms of one equation (``_TableStructure.terms``) as blocks of one sign and one list of fields of
    v_1: [(sign, fields t (n_t,), pairs (n_p,), monomials mu (n_t, n_p))], every (field, pair) of a block a term
    (the pairs of one sign and one needed harmonic share the fields of that harmonic)."""
    if terms is None:
        return []
    p_, sig, t, mu = terms
    runs = {}
    for p in np.unique(p_):                      # each pair's terms are one sign and one harmonic's fields
        rows = np.flatnonzero(p_ == p)
        runs.setdefault((int(sig[rows[0]]), tuple(t[rows])), []).append((int(p), mu[rows]))
    return [(sg, np.array(tt, dtype=int), np.array([p for p, _ in v], dtype=int),
             np.stack([m for _, m in v], axis=1)) for (sg, tt), v in runs.items()]


def _table_structure(h0, h1):
    key = (tuple(int(h) for h in h0), tuple(int(h) for h in h1))
    if key not in _TABLE_STRUCTURES:
        _TABLE_STRUCTURES[key] = _TableStructure(*key)
    return _TABLE_STRUCTURES[key]


def _table_values(flow, st, g, local=None):
    """(coefficients of F (n_mono,), of the midspan harmonics (n_mid,)) of the polynomial form of ``flow``
    (a :class:`SecondOrderFlow`) at one speed, from its own operators (:class:`_Ops`) and flux
    (:meth:`SecondOrderFlow._trilinear`, applied to single-harmonic components; Kelvin rates at Omega); the linear
    term Delta_j s_j B_j is left zero (:class:`TabulatedSecondOrderFlow` adds it).

    The feedback terms <3 T(a, b, u), psi_j> are linear in the field u of v_1, and u is a modal sum (u = D psi);
    where the flux is local in xi (``local``, default: the full model, eq. 12) T(a, b, u) = alpha u_xi + beta R[u]
    pointwise, with alpha and beta the flux of :meth:`SecondOrderFlow._trilinear` at unit fields of u, so each term
    is D . K with K = int (alpha, beta) psi' conj(psi_j') w, one matrix product per pair of components
    (:func:`_feedback_local`), instead of a field of v_1 per term on the xi grid (the quasi-static models, whose
    flux is an integral in xi, and ``local=False``)."""
    if local is None:
        local = flow.model == "full"
    o = _Ops(flow, g)
    W = o.Omega
    mat = flow.kelvin == "material"
    h0, h1 = flow.h0, flow.h1
    xs = np.concatenate([o.pR, np.conj(o.pR)])                       # slopes of the components (2m, nx)
    xxs = np.concatenate([o.qR, np.conj(o.qR)]) if mat else None
    rs = (1j * W * np.r_[h0, -h0])[:, None] * xs + (g * xxs if mat else 0.0)

    def comp(rows):
        return _Strain(xs[rows][None], rs[rows][None], None if xxs is None else xxs[rows][None])

    n2 = o.p.shape[0]
    gam = np.zeros((st.idx3.shape[0], n2), dtype=complex)            # <N_h(monomial), psi_n>, times its orderings
    for ih, grp in enumerate(st.groups):
        if grp.size:
            t = st.idx3[grp]
            T = flow._trilinear(comp(t[:, 0]), comp(t[:, 1]), comp(t[:, 2]), h1[ih:ih + 1], W, g)[0]
            gam[grp] = -(T @ o.pw.T) * st.mult3[grp][:, None]
    coef = np.zeros(st.n_mono, dtype=complex)
    coef[st.mu_fk] = o.fk
    coef[st.first_mu] = gam[st.first_t, flow.r_index[st.first_j]]
    # the fields of v_1 made by each cubic monomial and by the forcing (rows n3): their modal coordinates
    D = np.concatenate([gam * o.fac[st.ih3], (o.fac[0] * o.fproj)[None]])
    if local:   # the flux of every pair of components at unit fields of v_1, (pairs, nx) each, for _feedback_local
        nx = o.p.shape[1]  # (one sample of single-harmonic components: every harmonic of it is the same field)
        one, zero = np.ones((1, 1, nx), dtype=complex), np.zeros((1, 1, nx), dtype=complex)
        a, b = comp(st.pairs[:, 0]), comp(st.pairs[:, 1])
        unit = [flow._trilinear(a, b, _Strain(*u, zero if mat else None), h0[:1], W, g)[0]
                for u in ((one, zero), (zero, one))]
        _feedback_local(flow, o, st, D, unit, coef)
    else:       # field by field: slope, second derivative and rate of each field of v_1, on the xi grid
        ux = D @ o.p
        uxx = D @ o.q if mat else None
        ur = (1j * W * st.v1_harmonic)[:, None] * ux + (g * uxx if mat else 0.0)
        for j, terms in enumerate(st.terms):
            if terms is None:
                continue
            p_, sig, t, mu = terms
            conj = (sig < 0)[:, None]

            def field(u):
                return None if u is None else np.where(conj, np.conj(u[t]), u[t])[None]

            ab = st.pairs[p_]
            T = flow._trilinear(comp(ab[:, 0]), comp(ab[:, 1]), _Strain(field(ux), field(ur), field(uxx)),
                                h0[j:j + 1], W, g)[0]
            np.add.at(coef, mu, -3.0 * st.mult2[p_] * (T @ o.pwR[j]))
    mid = np.zeros(st.mid_h.size, dtype=complex)
    for ih, grp in enumerate(st.groups):
        if grp.size:
            mid[st.mid_mu3[ih]] = (gam[grp] * o.fac[ih]) @ o.mid
    mid[st.mid_mu0] = (o.fac[0] * o.fproj) @ o.mid
    mid[st.mid_mu1] = o.midR
    return coef, mid


def _feedback_local(flow, o, st, D, unit, coef):
    """Add the feedback terms of every equation to ``coef`` (:func:`_table_values`) for a flux local in xi.

    Per pair of components (a, b) the flux is linear and pointwise in the field u of v_1:
    T(a, b, u) = alpha u_xi + beta R[u], alpha = T(a, b; u_xi = 1, R[u] = 0), beta = T(a, b; u_xi = 0, R[u] = 1)
    (:meth:`SecondOrderFlow._trilinear` itself; ``unit``: (alpha, beta), (pairs, nx) each, the same at every
    harmonic), and u_xi = D psi', R[u] = i W h u_xi + gamma u_xixi (the material law), with the conjugate fields
    for the terms of sign -1. So <T(a, b, u), psi_j> = D . K with K = int alpha psi' pw_j + i W h int beta psi' pw_j
    + gamma int beta psi'' pw_j (conjugated psi for sign -1): per equation the three integrals of every pair in
    one product each, per block of terms (:func:`_blocks`) one product D K^T.

    The layout (:class:`_LocalPlan`) only moves numbers: K of all pairs of an equation in one pass (each pair's
    rate is its block's), the rows of the blocks gathered once per equation (the sign -1 ones with psi conjugated:
    the halves of the signed list swapped), the fields of v_1 of a block (rows of D, conjugated for sign -1) once
    for every equation that needs them, the monomials added in one call in the order of the terms; every product
    and sum is the one of the term-by-term evaluation, on the same operands."""
    W, g = o.Omega, o.g
    mat = flow.kelvin == "material"
    plan = st.local_plan()
    h = st.v1_harmonic                                           # the harmonic of each field of v_1 (rows of D)
    u0, u1 = unit
    n_pairs, n2 = u0.shape[0], o.p.shape[0]
    n = n2 // 2
    swap = np.r_[n:2 * n, 0:n]                     # conj(psi_n') = psi_{-n}': the signed list's halves swapped
    pT, qT = o.p.T, (o.q.T if mat else None)
    alpha, beta = np.empty_like(u0), np.empty_like(u1)
    Ka, Kb = np.empty((n_pairs, n2), dtype=complex), np.empty((n_pairs, n2), dtype=complex)
    Kq = np.empty((n_pairs, n2), dtype=complex) if mat else None
    rates = [1j * W * h[t] for t in plan.t0]                    # one harmonic per block, i W h (conj: sign -1)
    rates = np.array(rates + [np.conj(r) for r in rates])
    fields = [None] * plan.n_keys
    V = []
    for j, eq in enumerate(plan.equations):
        if eq is None:
            continue
        rate, pos, neg, blocks = eq
        np.multiply(u0, o.pwR[j], out=alpha)                     # (pairs, nx), weighted by psi_j
        np.multiply(u1, o.pwR[j], out=beta)
        np.matmul(alpha, pT, out=Ka)                             # (pairs, 2N) each
        np.matmul(beta, pT, out=Kb)
        if mat:
            np.matmul(beta, qT, out=Kq)
        K = np.multiply(rates[rate][:, None], Kb)               # each pair's rate is its block's
        K += Ka
        if mat:
            K += g * Kq
        Kp = {1: K[pos], -1: K[np.ix_(neg, swap)]}
        for sign, start, stop, key, t, scale in blocks:
            Dt = fields[key]
            if Dt is None:
                Dt = fields[key] = D[t] if sign > 0 else np.conj(D[t])
            V.append(((Dt @ Kp[sign][start:stop].T) * scale[None, :]).ravel())   # (n_t, n_p)
    if V:
        np.add.at(coef, plan.mu, np.concatenate(V))


def _converged_table(coef, degree):
    """Whether the last two Chebyshev coefficients (rows of ``coef``) of every column are below :data:`_TABLE_TOL`
    of the column's size (a column below 1e-8 of the largest of its degree: of that size)."""
    size = np.max(np.abs(coef), axis=0)
    for d in np.unique(degree):
        sel = degree == d
        size[sel] = np.maximum(size[sel], 1e-8 * np.max(size[sel]))
    return bool(np.all(np.max(np.abs(coef[-2:]), axis=0) <= _TABLE_TOL * np.maximum(size, 1e-300)))


class TabulatedSecondOrderFlow:
    """The second-order flow (37'') of ``exact`` tabulated in gamma, with the interface of :class:`SlowFlow`.

    At one speed the flow is a polynomial in (B, conj B) (degrees 0 to 5); its coefficients are tabulated at Chebyshev
    nodes of the speed interval ``domain`` and interpolated: the flow that :func:`continuation` follows at order 2.

    Parameters
    ----------
    exact : SecondOrderFlow
        The flow tabulated (its per-speed evaluation is used outside ``domain``).
    domain : (float, float)
        The speed interval of the table, 0 <= lo < hi < 1.
    node_counts : tuple of int
        The Chebyshev node counts tried in turn (default :data:`TABLE_NODES`).

    Attributes
    ----------
    domain : (float, float)
        The interval of the table; (inf, -inf) when no table was made (the exact evaluation everywhere).
    n_nodes : int
        The Chebyshev node count of the table (0: none).
    blend : float
        Factor on the feedback of v_1, as :attr:`SecondOrderFlow.blend`.

    Notes
    -----
    Every coefficient is an analytic function of gamma on the interval; the node count is the first of
    ``node_counts`` at which the last Chebyshev coefficients of every one are below :data:`_TABLE_TOL` of its
    size (:func:`_converged_table`); when none is, or outside ``domain``, the exact per-speed evaluation is used.
    dF/dgamma comes from the same expansion.
    """

    def __init__(self, exact, domain, node_counts=TABLE_NODES):
        if not isinstance(exact, SecondOrderFlow):
            raise ValueError(f"exact = {exact!r} is not allowed; allowed: a SecondOrderFlow")
        _check_span(domain)
        node_counts = tuple(check_mode_number(n, "node_counts") for n in node_counts)
        self.exact = exact
        for name in ("first", "params", "k", "M", "model", "viscous", "modes", "m", "s", "h0", "h1", "n_modes",
                     "kelvin"):
            setattr(self, name, getattr(exact, name))
        self.blend = 1.0
        self._last_key = self._fk = None
        self.st = st = _table_structure(exact.h0, exact.h1)
        a, b = (float(v) for v in domain)
        self.n_nodes = 0
        self.domain = (a, b)
        m, m2 = self.m, 2 * self.m
        for n in node_counts:
            x = np.cos(np.pi * (np.arange(n) + 0.5) / n)
            vals = [_table_values(exact, st, g) for g in 0.5 * (a + b) + 0.5 * (b - a) * x]
            T = np.cos(np.outer(np.arange(n), np.arccos(x))) * (2.0 / n)
            T[0] *= 0.5
            F = np.array([v[0] for v in vals])
            g_n = 0.5 * (a + b) + 0.5 * (b - a) * x                  # Delta_j s_j (sigma of eq. 36, as :class:`_Ops`)
            sigma = g_n / self.params.r1 - self.k * (np.pi * (1.0 - g_n) * (1.0 + g_n))
            F[:, st.mu_lin] = (self.h0 * self.s) * sigma[:, None]
            cf = T @ F                                               # Chebyshev coefficients (n, n_mono)
            cm = T @ np.array([v[1] for v in vals])                  # and of the midspan harmonics (n, n_mid)
            if _converged_table(cf, st.degree) and _converged_table(cm, st.mid_degree):
                self.n_nodes = n
                break
        if not self.n_nodes:             # no table: the exact evaluation everywhere
            self.domain = (np.inf, -np.inf)
            return
        dcf = np.zeros_like(cf)
        dcf[:-1] = np.polynomial.chebyshev.chebder(cf) * (2.0 / (b - a))
        # the residual, its Jacobian and dF/dgamma (compiled, beltvib.theory.polynomial_flow), |f_k| beside them
        self._poly = PolynomialFlow(m, st.idx, st.eq, cf, dcf, (a, b), scale_index=st.mu_fk)
        self._cm = np.ascontiguousarray(cm)
        self._w1 = np.where(st.feedback, 1.0, 0.0)                           # the feedback (times blend)
        self._w0 = 1.0 - self._w1                                            # the first-order part
        self._to_z = np.zeros((m2 + 1, m2), dtype=complex)                   # Z = (B, conj B, 1) from x
        self._to_z[np.arange(m), np.arange(m)] = self._to_z[m + np.arange(m), np.arange(m)] = 1.0
        self._to_z[np.arange(m), m + np.arange(m)], self._to_z[m + np.arange(m), m + np.arange(m)] = 1j, -1j
        self._one = np.zeros(m2 + 1, dtype=complex)
        self._one[m2] = 1.0
        self._to_h = np.zeros((st.mid_h.size, self.h1.size), dtype=complex)
        self._to_h[np.arange(st.mid_h.size), st.mid_h] = 1.0

    def _inside(self, g):
        return self.domain[0] <= g <= self.domain[1]

    def _eval(self, x, g, jacobian=True):
        """(R, dR/dgamma, dR/dx, |f_k|) at the state x (2m,) and speed g inside the domain, or at states (n, 2m) and
        speeds (n,) (leading axis n on every result); the derivatives None without ``jacobian`` (one state only):
        :class:`~beltvib.theory.polynomial_flow.PolynomialFlow`, the feedback's coefficients times ``blend``."""
        w = None if self.blend == 1.0 else self._w0 + self.blend * self._w1
        if x.ndim == 1:
            R, J, dg, fk = self._poly.evaluate(x, g, w, jacobian)
        else:
            R, J, dg, fk = self._poly.evaluate_many(x, g, w)
        return R, dg, J, fk

    def _residual(self, x, g, jacobian, speed_derivative=True):
        g = float(g)
        if not self._inside(g):
            self.exact.blend = self.blend
            self._fk = None
            return self.exact._residual(x, g, jacobian, speed_derivative)
        R, dg, J, fk = self._eval(x, g, jacobian)
        self._fk = (g, fk)
        if not jacobian:
            return R
        return R, J, dg if speed_derivative else None

    residual = SlowFlow.residual

    def coeffs(self, g):
        """(sigma, f_k, c) of the first-order flow at one speed (:meth:`SlowFlow.coeffs`)."""
        return self.first.coeffs(g)

    def norm(self, R, g):
        """Residual measure of the continuation: max |R| / |f_k| (f_k from the table inside the domain)."""
        fk = self._fk[1] if self._fk is not None and self._fk[0] == g else abs(self.first.coeffs(g)[1])
        return float(np.abs(R).max()) / max(fk, 1e-300)

    def summary(self, X, gam):
        """(stable, max |F| / |f_k|, midspan amplitude) at the points of a curve, as :func:`_summary`: inside the
        domain all points in one pass, the slow-flow eigenvalues in one batched call."""
        X, gam = np.asarray(X, dtype=float).reshape(-1, 2 * self.m), np.asarray(gam, dtype=float)
        inside = (gam >= self.domain[0]) & (gam <= self.domain[1])
        stable, res = np.empty(gam.size, bool), np.empty(gam.size)
        if np.any(~inside):
            self.exact.blend = self.blend
            stable[~inside], res[~inside] = self.exact.assess(X[~inside], gam[~inside])
        if np.any(inside):
            m = self.m
            R, _, J, fk = self._eval(X[inside], gam[inside])
            inv_s = np.concatenate([1.0 / self.s, 1.0 / self.s])
            jac = np.concatenate([J[:, m:], -J[:, :m]], axis=1) * inv_s[:, None]   # as :func:`_assess`
            lam = np.linalg.eigvals(jac)
            stable[inside] = np.max(lam.real, axis=1) <= _STABILITY_TOL * np.maximum(np.max(np.abs(lam), axis=1),
                                                                                     1e-300)
            res[inside] = np.max(np.abs(R), axis=1) / np.maximum(fk, 1e-300)
        return stable, res, self.midspan(X, gam)

    def assess(self, X, gam):
        """(stable, max |F| / |f_k|) at many points, as :meth:`SlowFlow.assess`."""
        return self.summary(X, gam)[:2]

    def midspan(self, X, gam):
        """max over tau of |v_0 + v_1| at xi = 1/2 for states X (n, 2m) at speeds gam (n,), as
        :meth:`SecondOrderFlow.midspan` (inside the domain from the table, in one pass)."""
        X, gam = np.asarray(X, dtype=float).reshape(-1, 2 * self.m), np.asarray(gam, dtype=float)
        inside = (gam >= self.domain[0]) & (gam <= self.domain[1])
        out = np.empty(gam.size)
        if np.any(~inside):
            out[~inside] = self.exact.midspan(X[~inside], gam[~inside])
        if np.any(inside):
            Z = X[inside] @ self._to_z.T + self._one
            mono = np.prod(Z[:, self.st.mid_idx], axis=-1)
            basis = chebyshev_basis(gam[inside], self.domain, self.n_nodes)
            out[inside] = _max_abs_series(((basis @ self._cm) * mono) @ self._to_h,
                                          self.h1.astype(float))
        return out


def slow_flow_residual(params: BeltParameters, gamma, B, k: int = 1, M: int = 1, model: str = "full",
                       viscous: str = "derived", order: int = 1, n_modes: int | None = None):
    """F_j of (37') (``order=1``) or (37'') (``order=2``) at complex amplitudes ``B`` (|R|,) and one speed: zero at a
    steady state.  ``n_modes``: modes per sign in the modal sums of v_1 (order 2 only)."""
    check_params(params)
    k, M = _check_common(k, M, model, viscous)
    order, n_modes = _check_order_options(order, n_modes, k, M)
    if np.ndim(gamma) != 0:
        raise ValueError(f"gamma = {gamma!r} is not allowed; allowed: a scalar 0 <= gamma < 1")
    g = float(check_gamma(gamma))
    B = np.asarray(B, dtype=complex)
    if B.shape != (M + 1,) or not np.all(np.isfinite(B)):
        raise ValueError(f"B has shape {B.shape}; allowed: ({M + 1},) finite complex amplitudes")
    return _make_flow(params, k, M, model, viscous, None, order, n_modes).complex_residual(B, g)


def _check_order_options(order, n_modes, k, M):
    order = _check_order(order)
    if n_modes is not None:
        if order == 1:
            raise ValueError(f"n_modes = {n_modes!r} is not allowed with order = 1; allowed: None (v_1 and its modal "
                             "sums exist at order 2 only)")
        n_modes = _check_v1_modes(n_modes, k, M)
    return order, n_modes


def _make_flow(params, k, M, model, viscous, n_quadrature, order, n_modes):
    if order == 1:
        return SlowFlow(params, k, M, model, viscous, n_quadrature)
    return SecondOrderFlow(params, k, M, model, viscous, n_quadrature, n_modes)


def _summary(flow, X, gam):
    """(stable, residual, midspan amplitude) at the points of a curve; order 2 in one pass per point (one operator
    build per speed)."""
    if not len(gam):
        return np.empty(0, bool), np.empty(0), np.empty(0)
    if isinstance(flow, TabulatedSecondOrderFlow):
        return flow.summary(X, gam)
    if not isinstance(flow, SecondOrderFlow):
        return (*flow.assess(X, gam), _flow_midspan(flow, X, gam))
    m, r, mids = flow.m, flow.h1.astype(float), []

    def residual_jacobian(x, g):
        hit = flow._memo.get((g, x.tobytes()))
        if hit is not None:   # evaluated by the continuation (the same bits as a new evaluation)
            mids.append(_max_abs_series(hit[2], r)[0])
            return hit[:2]
        out = flow._residual(x, g, True, speed_derivative=False)[:2]
        mids.append(_max_abs_series(flow.evaluate((x[:m] + 1j * x[m:])[None], g)[1], r)[0])
        return out

    stable, res = _assess(flow, X, gam, residual_jacobian)
    return stable, res, np.array(mids)


def _flow_midspan(flow, X, gam):
    if isinstance(flow, (SecondOrderFlow, TabulatedSecondOrderFlow)):
        return flow.midspan(X, gam)
    m = flow.m
    return _midspan(flow.modes, flow.k, gam, X[:, :m] + 1j * X[:, m:])


# ---------------------------------------------------------------------------------------------- results
def _midspan(modes, k, gamma, B):
    """max over tau of |v(1/2, tau)|, v = sum_j 2 Re(psi_j(1/2) B_j e^{i (j/k) theta}); B (n, m), gamma (n,)."""
    gamma = np.asarray(gamma, float)
    c = np.stack([mode_shape(j, gamma, 0.5) for j in modes], axis=-1) * B               # (n, m)
    return _max_abs_series(c, np.array(modes, float) / k)


def _max_abs_series(c, r):
    """max over theta of |2 Re sum_h c_h e^{i r_h theta}|, c (n, H), r (H,) (sampled, then Newton-refined)."""
    th = 2.0 * np.pi * np.arange(_N_TAU) / _N_TAU
    e = np.exp(1j * np.outer(th, r))                                                      # (nt, m)
    v = 2.0 * np.real(c @ e.T)                                                            # (n, nt)
    sgn = np.sign(v[np.arange(v.shape[0]), np.argmax(np.abs(v), axis=1)])
    t = th[np.argmax(np.abs(v), axis=1)]
    for _ in range(4):  # Newton on d v / d theta = 0 at the sampled maximum of |v|
        et = np.exp(1j * np.outer(t, r))
        d1 = 2.0 * np.real(np.sum(c * 1j * r * et, axis=1))
        d2 = 2.0 * np.real(np.sum(c * -(r**2) * et, axis=1))
        t = t - np.where(d2 != 0, d1 / np.where(d2 != 0, d2, 1.0), 0.0)
    vt = 2.0 * np.real(np.sum(c * np.exp(1j * np.outer(t, r)), axis=1))
    return np.maximum(np.abs(vt), np.max(np.abs(v), axis=1)) * (sgn != 0)


@dataclass(frozen=True)
class SteadyStates:
    """Fixed points of the slow flow (37') at one speed, one row per state.

    B : (n, |R|) complex amplitudes in the rotating frame; amplitudes = |B_j|; alpha_k = 2 |B_k| of (38);
    midspan_amplitude : max over tau of |v(1/2, tau)|; stable : slow-flow Jacobian; residual : max |F| / |f_k|;
    converged : Newton converged; single_mode_alpha : the root of (44) each state was lifted from.
    """

    gamma: float
    modes: tuple
    B: np.ndarray
    amplitudes: np.ndarray
    midspan_amplitude: np.ndarray
    stable: np.ndarray
    residual: np.ndarray
    converged: np.ndarray
    single_mode_alpha: np.ndarray


def _lift(flow, B_single, g, n_steps=8):
    """Newton from the single-mode state (the other B_j = 0); if that fails, the coupling is switched on in
    steps (homotopy 0 -> 1) with Newton at each step."""
    x = np.concatenate([np.r_[B_single, np.zeros(flow.m - 1)].real, np.r_[B_single, np.zeros(flow.m - 1)].imag])
    if flow.m == 1:
        x1, ok, _ = newton(flow.residual, x, g, tol=_TOL, norm=flow.norm)
        return x1, ok
    x1, ok, _ = newton(flow.residual, x, g, tol=_TOL, norm=flow.norm, max_iter=12)
    if ok:
        return x1, ok
    lam, step = 0.0, 1.0 / n_steps
    while lam < 1.0:
        trial = min(1.0, lam + step)
        flow.coupling = trial
        flow._cache_g = flow._last_key = None
        xn, ok, _ = newton(flow.residual, x, g, tol=_TOL, norm=flow.norm, max_iter=15)
        if ok:
            x, lam = xn, trial
            step = min(step * 2.0, 1.0)
        else:
            step *= 0.5
            if step < 1.0 / 64:
                flow.coupling, flow._cache_g, flow._last_key = 1.0, None, None
                return x, False
    flow.coupling, flow._cache_g, flow._last_key = 1.0, None, None
    x, ok, _ = newton(flow.residual, x, g, tol=_TOL, norm=flow.norm)
    return x, ok


def _single_mode_states(params, g, k, model, viscous):
    """B_k of every root of (44) at speed g: B = -f_k / (s sigma + c |B|^2), |B| = alpha / 2."""
    curve = response(params, [g], k=k, model=model, viscous=viscous)
    co = coefficients(k, g, model=model, viscous=viscous)
    c = 3.0 * params.Ee * float(co.m2k) + 2j * float(co.omega) * params.Ev * float(co.m2k_viscous)
    if params.kelvin == "material":   # + 2 gamma E_v m_2k^g (beltvib.theory.coefficients)
        c += 2.0 * g * params.Ev * complex(co.m2k_gamma)
    sigma = float(excitation_frequency(g, params.r1) - omega(k, g))
    fk = complex(forcing(k, g, params.e1, params.r1, convention=params.forcing_convention))
    alpha = curve.amplitude[0][~np.isnan(curve.amplitude[0])]
    return alpha, -fk / (float(co.s) * sigma + c * (alpha / 2.0) ** 2)


def _lift2(flow, x, g, n_steps=4):
    """A first-order fixed point x corrected to the second-order equations (37''): Newton, else the feedback of v_1
    switched on in steps (homotopy in ``flow.blend``)."""
    x1, ok, _ = newton(flow.residual, x, g, tol=_TOL, norm=flow.norm, max_iter=15)
    if ok:
        return x1, ok
    lam, step = 0.0, 1.0 / n_steps
    while lam < 1.0:
        trial = min(1.0, lam + step)
        flow.blend, flow._last_key = trial, None
        xn, ok, _ = newton(flow.residual, x, g, tol=_TOL, norm=flow.norm, max_iter=15)
        if ok:
            x, lam = xn, trial
            step = min(2.0 * step, 1.0)
        else:
            step *= 0.5
            if step < 1.0 / 64:
                break
    flow.blend, flow._last_key = 1.0, None
    if lam < 1.0:
        return x, False
    return x, True


def _states_at(flow, g):
    if isinstance(flow, (SecondOrderFlow, TabulatedSecondOrderFlow)):
        return [(a, *(_lift2(flow, x, g) if ok else (x, False))) for a, x, ok in _states_at(flow.first, g)]
    alpha, Bk = _single_mode_states(flow.params, g, flow.k, flow.model, flow.viscous)
    out = []
    for a, b in zip(alpha, Bk):
        x, ok = _lift(flow, b, g)
        out.append((a, x, ok))
    return out


def steady_states(params: BeltParameters, gamma, k: int = 1, M: int = 1, model: str = "full",
                  viscous: str = "derived", n_quadrature: int | None = None, order: int = 1,
                  n_modes: int | None = None, v1_harmonics: int | None = None) -> SteadyStates:
    """Fixed points of the multi-mode slow flow (37') (``order=1``) or of (37'') (``order=2``) at one speed, lifted
    from every root of (44).

    Each single-mode state (B_k from :func:`beltvib.theory.response.response`, the other B_j = 0) is lifted by a
    homotopy that switches the mode coupling on, with Newton at each step; at order 2 the first-order state is then
    corrected (a homotopy in the feedback of v_1 where Newton alone fails).  States that coincide after lifting are
    listed once.

    Parameters
    ----------
    params : BeltParameters
    gamma : float
        Transport speed (scalar), 0 <= gamma < 1.
    k, M : int
        The resonant set, as in :func:`resonant_set`.
    model, viscous : str
        As in :func:`tensor`.
    n_quadrature : int, optional
        Gauss-Legendre nodes of the coefficients.
    order : {1, 2}
        The first order (37') or the second order (37''); at order 2 the midspan amplitude is that of v_0 + v_1.
    n_modes : int, optional
        Order 2 only: modes per sign in the modal sums of v_1 (default ``max(V1_MODES, 3 (2M+1) k + 12)``).
    v1_harmonics : int, optional
        Order 2 only: v_1 kept on the harmonics h <= v1_harmonics (an odd integer, 2M+1 <= v1_harmonics <= 3 (2M+1);
        default all): the truncation of a harmonic balance with H = v1_harmonics, for comparisons with it.

    Returns
    -------
    SteadyStates

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    check_params(params)
    k, M = _check_common(k, M, model, viscous)
    order, n_modes = _check_order_options(order, n_modes, k, M)
    if v1_harmonics is not None and order == 1:
        raise ValueError(f"v1_harmonics = {v1_harmonics!r} is not allowed with order = 1; allowed: None "
                         "(v_1 exists at order 2 only)")
    _check_v1_harmonics(v1_harmonics, M)
    if np.ndim(gamma) != 0:
        raise ValueError(f"gamma = {gamma!r} is not allowed; allowed: a scalar 0 <= gamma < 1")
    g = float(check_gamma(gamma))
    if n_quadrature is not None:
        n_quadrature = check_mode_number(n_quadrature, "n_quadrature")
    if order == 2 and v1_harmonics is not None:
        flow = SecondOrderFlow(params, k, M, model, viscous, n_quadrature, n_modes, v1_harmonics=int(v1_harmonics))
    else:
        flow = _make_flow(params, k, M, model, viscous, n_quadrature, order, n_modes)
    rows = []
    for a, x, ok in _states_at(flow, g):
        if any(np.max(np.abs(x - r[1])) <= 1e-8 * max(np.max(np.abs(x)), 1e-300) for r in rows):
            continue
        rows.append((a, x, ok))
    m = flow.m
    X = np.array([r[1] for r in rows]).reshape(-1, 2 * m)
    B = X[:, :m] + 1j * X[:, m:]
    return SteadyStates(gamma=g, modes=flow.modes, B=B, amplitudes=np.abs(B),
                        midspan_amplitude=_flow_midspan(flow, X, np.full(len(rows), g)),
                        stable=flow.assess(X, np.full(len(X), g))[0],
                        residual=flow.assess(X, np.full(len(X), g))[1],
                        converged=np.array([r[2] for r in rows], dtype=bool),
                        single_mode_alpha=np.array([r[0] for r in rows]))


@dataclass(frozen=True)
class MultimodeCurve(BranchResult):
    """Steady states of the multi-mode slow flow (37') followed along gamma, branch by branch.

    A :class:`~beltvib.numerics.branch.BranchResult`: ``amplitudes`` is ``midspan_amplitude`` (midspan w),
    ``folds`` the located folds, ``levels`` the truncations M computed.

    Attributes
    ----------
    gamma : (n,) speeds, each branch in arclength order
    midspan_amplitude : (n,) max over tau of |v(1/2, tau)| (the quantity of :mod:`beltvib.solvers.harmonic_balance`)
    mode_amplitudes : (n, |R|) |B_j| (alpha_j = 2 |B_j|)
    B : (n, |R|) complex amplitudes in the rotating frame
    stable : (n,) bool, slow-flow Jacobian
    branch, is_fold : (n,) branch index, located fold
    residual : (n,) max |F| / |f_k| at each point
    folds, fold_amplitude, fold_branch : fold speeds, midspan amplitudes and branches
    converged : every branch left the span and every point converged (``messages`` says why not)
    order : 1 (37') or 2 (37''); n_modes : modes per sign in v_1 (order 2; 0 at order 1)
    notes : seeds skipped (a single-mode state with no multi-mode state nearby; not a failure)
    levels : the truncations M computed when :func:`continuation` chose M (empty when one M was given)
    last_change : {"peak", "lower", "upper"}: relative changes between the last two ``levels`` (empty when M was given)
    levels_agree : the last two ``levels`` agreed by :data:`M_RTOL`; None when one M was given
    """

    gamma: np.ndarray
    midspan_amplitude: np.ndarray
    mode_amplitudes: np.ndarray
    B: np.ndarray
    stable: np.ndarray
    branch: np.ndarray
    is_fold: np.ndarray
    residual: np.ndarray
    folds: np.ndarray
    fold_amplitude: np.ndarray
    fold_branch: np.ndarray
    converged: bool
    messages: tuple
    notes: tuple
    params: BeltParameters
    k: int
    M: int
    modes: tuple
    model: str
    viscous: str
    gamma_span: tuple
    n_gamma: int
    order: int = 1
    n_modes: int = 0
    levels: tuple = ()
    last_change: dict = field(default_factory=dict)
    levels_agree: bool | None = None

    amplitude_quantity = "midspan w: max_tau |w(1/2, tau)|"

    @property
    def n_branches(self):
        return int(self.branch.max()) + 1 if self.branch.size else 0

    def segments(self):
        """Runs of constant stability along each branch, sharing their end points: a list of
        (gamma, midspan_amplitude, stable), the form of :meth:`HarmonicBalanceCurve.segments`."""
        out = []
        for b in range(self.n_branches):
            idx = np.flatnonzero(self.branch == b)
            start = 0
            for i in range(1, idx.size + 1):
                if i == idx.size or self.stable[idx[i]] != self.stable[idx[start]]:
                    sel = idx[start:min(i + 1, idx.size)]
                    out.append((self.gamma[sel], self.midspan_amplitude[sel], bool(self.stable[idx[start]])))
                    start = i
        return out

    def to_csv(self, path_or_file):
        """One row per point through :func:`beltvib.io.tables.write_csv` (fixed float format, deterministic bytes).

        Columns: branch, gamma, midspan_amplitude, stable, is_fold, residual, abs_B<j>, re_B<j>, im_B<j> for j in R;
        the first comment line holds the case, the truncation, the folds and the success flag."""
        p = self.params
        lo, hi = self.gamma_span
        cols = {"branch": np.asarray(self.branch, dtype=int), "gamma": self.gamma,
                "midspan_amplitude": self.midspan_amplitude, "stable": np.asarray(self.stable, dtype=int),
                "is_fold": np.asarray(self.is_fold, dtype=int), "residual": self.residual}
        cols.update({f"abs_B{j}": self.mode_amplitudes[:, i] for i, j in enumerate(self.modes)})
        cols.update({f"re_B{j}": self.B[:, i].real for i, j in enumerate(self.modes)})
        cols.update({f"im_B{j}": self.B[:, i].imag for i, j in enumerate(self.modes)})
        head = (f"beltvib multimode: k={self.k} M={self.M} modes={' '.join(map(str, self.modes))} "
                f"model={self.model} viscous={self.viscous} gamma_span=({lo!r}, {hi!r}) n_gamma={self.n_gamma} "
                f"Ee={p.Ee!r} Ev={p.Ev!r} e1={p.e1!r} r1={p.r1!r} forcing_convention={p.forcing_convention} "
                + ("" if p.kelvin == "partial" else f"kelvin={p.kelvin} ")
                + ("" if self.order == 1 else f"order={self.order} n_modes={self.n_modes} ")
                + f"converged={int(self.converged)} folds={' '.join(_CSV_FORMAT % g for g in self.folds)}")
        conv = []
        if self.levels:
            conv = [f"M = {' '.join(map(str, self.levels))} refined until two agree (rtol {M_RTOL:g}): "
                    f"{'agreed' if self.levels_agree else 'NOT converged'}; last change "
                    + " ".join(f"{q}={v:.3e}" for q, v in self.last_change.items())]
        write_csv(path_or_file, cols, comments=[head, *conv, *self.messages, *self.notes], float_format=_CSV_FORMAT,
                  nonfinite="nan")


@dataclass(frozen=True)
class _Branch:
    x: np.ndarray
    g: np.ndarray
    is_fold: np.ndarray


def _on_branch(flow, x0, g0, branches):
    """Whether the fixed point x0 at g0 lies on a traced branch: a branch point interpolated to g0 within 5 %,
    then Newton at g0 from it, must land on x0 (to 1e-7 relative)."""
    size = max(np.max(np.abs(x0)), 1e-300)
    for path in branches:
        g, X = path.g, path.x
        for i in np.flatnonzero((g[:-1] - g0) * (g[1:] - g0) <= 0):
            d = g[i + 1] - g[i]
            w = 0.0 if d == 0 else (g0 - g[i]) / d
            xi = X[i] + w * (X[i + 1] - X[i])
            if np.max(np.abs(xi - x0)) > 0.05 * size:
                continue
            x, ok, _ = newton(flow.residual, xi, g0, tol=_TOL, norm=flow.norm)
            if ok and np.max(np.abs(x - x0)) <= 1e-7 * size:
                return True
    return False


def continuation(params: BeltParameters, gamma_span=(0.1, 0.4), k: int = 1, M=None, model: str = "full",
                 viscous: str = "derived", n_gamma: int = 301, n_seeds: int = 5,
                 n_quadrature: int | None = None, order: int = 1, n_modes: int | None = None,
                 tabulate: bool = True) -> MultimodeCurve:
    """All branches of the multi-mode steady state (37') on a speed span, with folds and stability.

    Parameters
    ----------
    params : BeltParameters
    gamma_span : (float, float)
        0 <= lo < hi < 1.
    k : int
        The resonant mode (Omega near omega_k).
    M : int or sequence of int, optional
        Truncation: R = {k, 3k, ..., (2M+1) k}, (2M+1) k <= MAX_MODE.  M = 0 is the paper's (37).  Without it the
        result is converged in M: M = 1, 2, ... (while (2M+1) k <= MAX_MODE) until two successive truncations
        agree by :data:`M_RTOL` (relative changes of the peak and of both folds of the primary resonance,
        :mod:`beltvib.numerics.readout`); the finer is returned, ``levels`` and ``last_change`` recorded on it.
        A sequence (at least two increasing truncations, e.g. ``range(1, 6)``): the same rule over these levels
        only (``levels_agree`` False when they ran out before two agreed).
    model, viscous : as in :func:`beltvib.theory.response.response`.
    n_gamma : int
        Resolution: the largest continuation step moves gamma by at most (hi - lo) / (n_gamma - 1).
    n_seeds : int
        Seed speeds (evenly spaced, ends included): every root of (44) there is lifted and followed in both
        directions unless it lies on a branch already traced.
    order : {1, 2}
        1: the consistent first order (37'); 2: the second order (37'') with the non-resonant response v_1 and its
        feedback (the book, "How the solvers work"); the midspan amplitude is then that of v_0 + v_1.
    n_modes : int, optional
        Order 2 only: modes per sign n = +-1..+-n_modes in the modal sums of v_1, 3 (2M+1) k <= n_modes <=
        ``MAX_V1_MODES`` (default ``max(V1_MODES, 3 (2M+1) k + 12)``).
    n_quadrature : int, optional
        Gauss-Legendre nodes of the coefficients (default: enough for the wavenumbers of the resonant set).
    tabulate : bool
        Order 2: follow the flow tabulated in gamma (:class:`TabulatedSecondOrderFlow`, the default) or evaluate it
        exactly at every speed (:class:`SecondOrderFlow`; slower, a check of the table).

    Returns
    -------
    MultimodeCurve

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    return _continuation(params, gamma_span, k, M, model, viscous, n_gamma, n_seeds, n_quadrature, order, n_modes,
                         tabulate)


def _continuation(params, gamma_span=(0.1, 0.4), k=1, M=None, model="full", viscous="derived", n_gamma=301,
                  n_seeds=5, n_quadrature=None, order=1, n_modes=None, tabulate=True, predictor="euler"):
    """:func:`continuation`'s work (it and :func:`_converged_in_M`, for each M, call it).  ``tabulate=False``: order 2
    by the exact per-speed evaluation (:class:`SecondOrderFlow`) instead of its table in gamma
    (:class:`TabulatedSecondOrderFlow`), for checks and the benchmark; ``predictor``: that of the continuation
    (:class:`~beltvib.numerics.continuation.ContinuationOptions`; "quadratic" for the benchmark: it changes the
    sampling of coarse curves)."""
    check_params(params)
    if not isinstance(tabulate, (bool, np.bool_)):
        raise ValueError(f"tabulate = {tabulate!r} is not allowed; allowed: True or False")
    if M is None or (not isinstance(M, (str, bytes)) and np.ndim(M) == 1):
        return _converged_in_M(params, gamma_span, k, levels=M, model=model, viscous=viscous, n_gamma=n_gamma,
                               n_seeds=n_seeds, n_quadrature=n_quadrature, order=order, n_modes=n_modes,
                               tabulate=tabulate, predictor=predictor)
    k, M = _check_common(k, M, model, viscous)
    lo, hi = _check_span(gamma_span)
    n_gamma = check_mode_number(n_gamma, "n_gamma")
    if n_gamma < 2:
        raise ValueError(f"n_gamma = {n_gamma!r} is not allowed; allowed: an integer >= 2")
    n_seeds = check_mode_number(n_seeds, "n_seeds")
    if n_seeds < 2:
        raise ValueError(f"n_seeds = {n_seeds!r} is not allowed; allowed: an integer >= 2")
    if n_quadrature is not None:
        n_quadrature = check_mode_number(n_quadrature, "n_quadrature")
    order, n_modes = _check_order_options(order, n_modes, k, M)
    flow = _make_flow(params, k, M, model, viscous, n_quadrature, order, n_modes)
    m = flow.m
    g_scale = 0.1
    ds_max = (hi - lo) / (n_gamma - 1) / g_scale
    # amplitude unit of the scaled continuation coordinates: the largest single-mode |B_k| on the span
    single = response(params, np.linspace(lo, hi, 301), k=k, model=model, viscous=viscous).amplitude
    amp_scale = max(0.5 * float(np.nanmax(single)) if np.any(~np.isnan(single)) else 0.0, 1e-12)
    if order == 2 and tabulate:   # the table covers the span and two of the largest steps beyond it
        step = 2.0 * (hi - lo) / (n_gamma - 1)
        flow = TabulatedSecondOrderFlow(flow, (max(lo - step, 0.0), min(hi + step, 0.5 * (1.0 + hi))))
    branches, messages, notes = [], [], []
    for g0 in np.linspace(lo, hi, n_seeds):
        g0 = float(g0)
        for a, x0, ok in _states_at(flow, g0):
            if not ok:
                notes.append(f"seed at gamma = {g0:.6f} (alpha = {a:.4e}): lifting to M = {M} did not converge "
                             "(no multi-mode state near this single-mode one); seed skipped")
                continue
            if _on_branch(flow, x0, g0, branches):
                continue
            scale = np.full(2 * m, amp_scale)
            steps = ContinuationOptions(ds=ds_max, ds_min=1e-9, ds_max=ds_max, max_steps=20000, tol=_TOL,
                                        g_scale=g_scale, fold_tol=1e-9, fold_iterations=40, predictor=predictor)
            parts = []
            for d in (-1, 1):
                if (d < 0 and g0 <= lo) or (d > 0 and g0 >= hi):
                    continue
                path = follow(flow.residual, x0, g0, (lo, hi), direction=d, options=steps, norm=flow.norm,
                              scale=lambda x: scale, g_bounds=(0.0, 1.0))
                messages.extend(path.messages)
                parts.append((d, path))
            if len(parts) == 2:
                (_, down), (_, up) = parts
                path = _Branch(x=np.vstack([down.x[::-1], up.x[1:]]), g=np.r_[down.g[::-1], up.g[1:]],
                               is_fold=np.r_[down.is_fold[::-1], up.is_fold[1:]])
            else:
                p = parts[0][1]
                path = _Branch(x=p.x, g=p.g, is_fold=p.is_fold)
            branches.append(path)
    if not branches:
        messages.append("no seed converged")
    gam = np.concatenate([b.g for b in branches]) if branches else np.empty(0)
    X = np.vstack([b.x for b in branches]) if branches else np.empty((0, 2 * m))
    br = np.concatenate([np.full(b.g.size, i) for i, b in enumerate(branches)]) if branches else np.empty(0, int)
    fold = np.concatenate([b.is_fold for b in branches]) if branches else np.empty(0, bool)
    B = X[:, :m] + 1j * X[:, m:]
    stable, res, mid = _summary(flow, X, gam)
    converged = not messages and bool(np.all(res < 1e-8))
    return MultimodeCurve(gamma=gam, midspan_amplitude=mid, mode_amplitudes=np.abs(B), B=B, stable=stable, branch=br,
                          is_fold=fold, residual=res, folds=gam[fold], fold_amplitude=mid[fold], fold_branch=br[fold],
                          converged=converged, messages=tuple(messages), notes=tuple(notes), params=params, k=k, M=M,
                          modes=flow.modes,
                          model=model, viscous=viscous, gamma_span=(lo, hi), n_gamma=n_gamma, order=order,
                          n_modes=getattr(flow, "n_modes", 0))


#: the criterion of :func:`continuation` without M: relative changes of the peak and of both primary folds below this
M_RTOL = 1e-3


def check_M_levels(levels, k: int = 1) -> tuple:
    """The truncations M that :func:`continuation` refines over: ``levels`` (at least two increasing integers
    0 <= M with (2 M + 1) k <= MAX_MODE) as a tuple, or for None M = 1, 2, ... while (2 M + 1) k <= MAX_MODE.

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    k = check_mode_number(k, "k", maximum=MAX_MODE)
    if levels is None:
        out = tuple(range(1, (MAX_MODE // k - 1) // 2 + 1))
        if len(out) < 2:
            raise ValueError(f"k = {k!r} is not allowed without M; allowed: (2 M + 1) k <= {MAX_MODE} for M = 1 "
                             "and 2")
        return out
    if isinstance(levels, (str, bytes)) or np.ndim(levels) != 1 or any(
            isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Integral) for v in levels):
        raise ValueError(f"M = {levels!r} is not allowed; allowed: an integer, None, or at least two increasing "
                         "integers")
    out = tuple(int(v) for v in levels)
    if len(out) < 2 or any(b <= a for a, b in zip(out, out[1:])) or out[0] < 0 or (2 * out[-1] + 1) * k > MAX_MODE:
        raise ValueError(f"M = {levels!r} is not allowed; allowed: at least two increasing integers "
                         f"0 <= M with (2 M + 1) k <= {MAX_MODE}")
    return out


def _converged_in_M(params, gamma_span, k, levels=None, **kw):
    """:func:`continuation` over M = 1, 2, ... (or over ``levels``) until two successive truncations agree by
    :data:`M_RTOL`."""
    import dataclasses

    from ..numerics import readout

    k = check_mode_number(k, "k", maximum=MAX_MODE)
    levels = check_M_levels(levels, k)

    ref = readout.converged_reference(lambda M: _continuation(params, gamma_span, k=k, M=M, **kw), levels,
                                      readout.peak_and_folds,
                                      {q: M_RTOL for q in ("peak", "lower", "upper")})
    return dataclasses.replace(ref.value, levels=ref.levels, last_change=dict(ref.last_change),
                               levels_agree=bool(ref.converged))


# ---------------------------------------------------------------------------------------------- HB decomposition
@dataclass(frozen=True)
class ModalContent:
    """A harmonic-balance state split into the resonant content of (22') and the rest (the part v_1 would carry).

    B : (|R|,) complex amplitudes in the normalization of (37'): the harmonic (j/k) Omega of v is
        2 Re(psi_j B_j e^{i (j/k) Omega tau}) + the rest, B_j = <v_(j/k), psi_j> / 2 (<psi_j, psi_j> = 1);
    midspan_resonant : max over tau of |v(1/2, tau)| of the resonant part alone (the quantity multimode returns);
    midspan_total : the state's own midspan amplitude;
    nonresonant : (|R|,) ||v_(j/k) / 2 - psi_j B_j|| / |B_j| per resonant harmonic (L2 on the span).
    """

    gamma: float
    modes: tuple
    B: np.ndarray
    midspan_resonant: float
    midspan_total: float
    nonresonant: np.ndarray


def modal_content(state, k: int = 1, M: int = 1) -> ModalContent:
    """Project a :class:`beltvib.solvers.harmonic_balance.PeriodicState` onto the resonant modes R = {k, ..., (2M+1) k}.

    Mode j = (2m+1) k is read from harmonic 2m+1 of the state (frequency (j/k) Omega), so 2M+1 <= H is required.
    Separates the two parts of a difference between the multi-mode theory and harmonic balance: the resonant
    amplitudes (what (37') solves for) and the non-resonant remainder of each harmonic (first order leaves it
    out; the paper's v1 contains it).

    Parameters
    ----------
    state : PeriodicState
        A harmonic-balance state with H >= 2M+1 harmonics.
    k, M : int
        The resonant set, as in :func:`resonant_set`.

    Returns
    -------
    ModalContent
        B_j of each resonant mode, the midspan amplitudes of the resonant part and of the whole state, and the
        non-resonant remainder of each harmonic relative to |B_j|.

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    if not all(hasattr(state, a) for a in ("gamma", "coefficients", "midspan_amplitude")):   # a PeriodicState
        raise ValueError(f"state = {type(state).__name__} is not allowed; allowed: a harmonic_balance.PeriodicState")
    k = check_mode_number(k)
    M = _check_truncation(M, k)
    X = np.asarray(state.coefficients)
    H, N = (X.shape[0] - 1) // 2, X.shape[1]
    if 2 * M + 1 > H:
        raise ValueError(f"M = {M!r} is not allowed for a state with H = {H} harmonics; allowed: 2M+1 <= H")
    g = float(state.gamma)
    modes = resonant_set(k, M)
    xi, w = gauss_legendre(48 + 2 * N + 4 * max(modes))
    S = np.sqrt(2.0) * np.sin(np.outer(np.arange(1, N + 1), np.pi * xi))         # Galerkin basis (N, n)
    B, rest = [], []
    for m_, j in enumerate(modes):
        h = 2 * m_ + 1
        V = ((X[2 * h - 1] - 1j * X[2 * h]) @ S) / 2.0          # v_h = 2 Re(V e^{i h Omega tau})
        psi = mode_shape(j, g, xi)
        b = complex(np.sum(V * np.conj(psi) * w))
        B.append(b)
        rest.append(float(np.sqrt(np.sum(np.abs(V - b * psi) ** 2 * w))) / max(abs(b), 1e-300))
    B = np.array(B)
    mid = float(_midspan(modes, k, np.array([g]), B[None, :])[0])
    return ModalContent(gamma=g, modes=modes, B=B, midspan_resonant=mid, midspan_total=float(state.midspan_amplitude),
                        nonresonant=np.array(rest))


def sine_coefficients(modes, B, gamma, n_modes: int, harmonics: int, k: int = 1, n_quadrature: int = 96):
    """The harmonic-balance coefficients of a multi-mode state: the inverse of :func:`modal_content`.

    The state v = sum_j 2 Re(psi_j B_j e^{i (j/k) Omega tau}) (a point of :func:`steady_states` or
    :func:`continuation`) is projected on ``n_modes`` sine modes at the harmonics (j/k) Omega; the result is the
    layout of :func:`beltvib.solvers.harmonic_balance.periodic_state`'s ``x0`` (a seed for harmonic balance).

    Parameters
    ----------
    modes : sequence of int
        The resonant modes j of the state (``SteadyStates.modes``), each an odd multiple of k.
    B : array_like of complex, shape (len(modes),)
        Their complex amplitudes (one row of ``SteadyStates.B``).
    gamma : float
        Transport speed, 0 <= gamma < 1.
    n_modes, harmonics : int
        Sine modes N and harmonics H of the harmonic-balance state (positive integers); modes whose harmonic
        j/k exceeds H are left out.
    k : int
        The resonant mode (positive integer).
    n_quadrature : int
        Gauss-Legendre points of the projection (at least 8).

    Returns
    -------
    numpy.ndarray, shape (2 H + 1, N)
        [X_0, X_1c, X_1s, ..., X_Hc, X_Hs]: q_j(theta) = X_0 + sum_h X_hc cos(h theta) + X_hs sin(h theta).

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    k = check_mode_number(k)
    n_modes = check_mode_number(n_modes, "n_modes")
    harmonics = check_mode_number(harmonics, "harmonics")
    if isinstance(n_quadrature, bool) or not isinstance(n_quadrature, numbers.Integral) or n_quadrature < 8:
        raise ValueError(f"n_quadrature = {n_quadrature!r} is not allowed; allowed: an integer >= 8")
    g = float(check_gamma(gamma))
    try:
        modes = [int(j) for j in modes]
    except (TypeError, ValueError):
        raise ValueError(f"modes = {modes!r} is not allowed; allowed: a sequence of odd multiples of k = {k}") from None
    if not modes or any(j <= 0 or j % k or (j // k) % 2 == 0 for j in modes):
        raise ValueError(f"modes = {modes!r} is not allowed; allowed: a non-empty sequence of odd multiples of k = {k}")
    B = np.asarray(B, complex)
    if B.shape != (len(modes),) or not np.all(np.isfinite(B)):
        raise ValueError(f"B = {B!r} is not allowed; allowed: {len(modes)} finite complex amplitudes, one per mode")
    xi, w = gauss_legendre(int(n_quadrature))
    S = np.sqrt(2.0) * np.sin(np.outer(np.arange(1, n_modes + 1), np.pi * xi))
    X = np.zeros((2 * harmonics + 1, n_modes))
    for j, b in zip(modes, B):
        h = j // k
        if h > harmonics:
            continue
        a = (S * w) @ mode_shape(j, g, xi) * b
        X[2 * h - 1], X[2 * h] = 2 * a.real, -2 * a.imag
    return X
