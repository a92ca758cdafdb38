"""Periodic steady states of the Galerkin model by harmonic balance, continued in gamma through the folds.

The orbit of the Galerkin model (:mod:`beltvib.solvers.galerkin`) at the forcing period is written as a truncated
Fourier series in theta = Omega tau (the odd harmonics 1, 3, ..., <= H by default, the half-wave antisymmetric
orbits of this symmetric system), balanced by the alternating frequency-time method with an analytic Jacobian, and
followed in gamma by pseudo-arclength continuation, folds located and inserted.  Stability is from the Floquet
multipliers (monodromy along the orbit, or Hill's method), computed where stability can change.  The method is in
the book, "How the solvers work", section "Harmonic balance".

Main entry points
-----------------
:func:`continuation` -> :class:`HarmonicBalanceCurve`
    the whole response curve over a speed span; without ``n_modes`` and ``harmonics`` it is converged in (N, H)
    over :data:`LEVELS` by :data:`LEVEL_RTOL`, and the levels and the last change are recorded on the result.
:func:`periodic_state` -> :class:`PeriodicState`
    one speed: Newton from the linear response or a given guess, with its Floquet multipliers.
:class:`HarmonicBalanceSystem`
    the equations of one level (N, H): residual, Jacobians, Floquet multipliers and amplitudes at a given state.

Failure.  A branch that cannot proceed (the step below ``ds_min``, ``max_steps`` exhausted) stops with a
:class:`ContinuationWarning` naming the speed and the reason; what was computed is returned with
``converged = False`` and the reasons in ``messages`` (also in the CSV header).  ``on_failure="raise"`` raises
:class:`ContinuationError` instead, with the partial result as ``.result``.  A seed speed at which no periodic
state is found is skipped and listed in ``notes``: seeds are starting points, and no seed strategy guarantees that
every branch (an isola, say) is found.

Examples
--------
>>> from beltvib import BeltParameters
>>> from beltvib.solvers.harmonic_balance import continuation
>>> curve = continuation(BeltParameters(Ee=400.0, Ev=25.0), (0.15, 0.3), n_modes=4, harmonics=1)
>>> curve.converged
True

References
----------
Cameron & Griffin (1989), J. Appl. Mech. 56, 149-154 (AFT); Krack & Gross, *Harmonic Balance for
Nonlinear Vibration Problems* (Springer 2019) and NLvib; Seydel, *Practical Bifurcation and
Stability Analysis* (Springer 2010) for pseudo-arclength continuation and fold location.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from ..numerics import continuation as _cont
from ..numerics.branch import BranchResult
from .aft import BalancePlan, balance, speed_quadratic
from .galerkin import GalerkinModel
from ..numerics.monodromy import ordered_product, rk4_step_matrices_second_order, steps_per_period
from ..model.parameters import (BeltParameters, check_choice, check_finite, check_gamma, check_mode_number,
                                check_positive, check_speed_span)
from ..model.problem import BeltProblem, as_problem
from ..model.resonances import resonance_speeds_in
from ..io.tables import write_csv

__all__ = ["continuation", "periodic_state", "HarmonicBalanceCurve", "PeriodicState", "HarmonicBalanceSystem",
           "even_harmonic_content", "sampled_stability", "ContinuationWarning", "ContinuationError", "FAILURE_MODES",
           "STABILITY_METHODS", "STABILITY_POINTS", "BASES", "LEVELS", "LEVEL_RTOL"]

_CSV_FORMAT = "%.12e"
_N_FINE = 256            # phase samples per period for the amplitudes
FAILURE_MODES = _cont.FAILURE_MODES
STABILITY_METHODS = ("floquet", "hill")
BASES = ("odd", "full")    # the harmonics balanced: odd 1, 3, ..., <= H (symmetric orbits) or all 0..H
#: where :func:`continuation` computes the Floquet multipliers: where stability can change (the default) or everywhere
STABILITY_POINTS = ("changes", "every")
#: stability_points="changes": the multipliers at least every STABILITY_SAFEGUARD points of a branch
STABILITY_SAFEGUARD = 8
#: stability_points="changes": a checked point with |max |mu| - (1 + floquet_tol)| below this checks every point
#: up to its neighbouring checked points (a multiplier near the unit circle, and every point of an undamped belt)
STABILITY_NEAR = 1e-3
#: stability_points="changes": two checked points with one flag whose max |mu| nearer the threshold lies closer to it
#: than this multiple of the change of max |mu| between them check their middle point (bisection): the change across
#: the gap is the scale by which a point between may pass its ends (a collision of two multiplier pairs that lifts
#: one above the unit circle for a single point and leaves the ends with the same signature: Ee = 800, Ev = 25,
#: printed, N = 8, H = 5 at gamma = 0.3135, whose ends lie 0.2 of their change from the threshold)
STABILITY_STEP = 1.0


#: (N, H) levels of :func:`continuation` without levels, refined in this order until two successive ones agree
LEVELS = ((8, 5), (12, 7), (16, 9), (20, 11), (24, 13), (28, 15), (32, 17), (36, 19), (40, 21))
#: the criterion: relative changes of the peak and of both fold speeds of the primary resonance below this
LEVEL_RTOL = 1e-3


class ContinuationWarning(RuntimeWarning):
    """A branch of the continuation stopped before leaving the speed span (the result is partial)."""


class ContinuationError(RuntimeError):
    """Raised with ``on_failure="raise"``; the partial :class:`HarmonicBalanceCurve` is ``.result``."""

    def __init__(self, message, result=None):
        super().__init__(message)
        self.result = result


# ---------------------------------------------------------------------------------------------- pieces
class HarmonicBalanceSystem:
    """The harmonic-balance equations of one level (N modes, H harmonics) of the Galerkin model, by AFT.

    The orbit is the Fourier series q(theta) = X_0 + sum_h (X_hc cos(h theta) + X_hs sin(h theta)), theta = Omega tau,
    over the harmonics of ``basis``; the coefficients are the vector x = (X_c)_c of size ``nc * N``.  The residual
    R(x, gamma) = L(gamma) x + P r(E x, Omega dE x) - F(gamma) balances the Galerkin model at ``n_time`` phases
    per period (alternating frequency-time); its Jacobians are analytic.  This is the system that
    :func:`continuation` follows and :func:`periodic_state` solves; use it to evaluate the residual, the Jacobian
    or the Floquet multipliers at a state of your own.

    Parameters
    ----------
    model : GalerkinModel
        The Galerkin model (its modes, restoring force, slope and Kelvin law; its speed is not used: every method
        takes gamma).
    harmonics : int
        The highest harmonic H.
    n_time : int
        AFT phases per period; exact for the cubic restoring force when ``n_time > 4 H`` (``4 H + 2`` is the
        solvers' choice).
    basis : {"full", "odd"}
        The harmonics balanced: all of 0..H, or the odd ones 1, 3, ..., <= H (half-wave antisymmetric orbits; then
        half the phases are sampled when ``n_time`` is even).

    Attributes
    ----------
    hs : ndarray of int
        The harmonics balanced.
    nc, N, size : int
        Coefficients per mode (1 per constant, 2 per harmonic h > 0), modes, and ``nc * N``.
    theta, E, dE, P, Dth : ndarray
        The AFT phases, the basis functions at them (ns, nc) and their theta-derivative, the Fourier projection
        (nc, ns) and the theta-derivative on the coefficients (nc, nc).
    force_scale : float
        Factor on the forcing (1; the solvers' seeds use a homotopy in it).

    Notes
    -----
    The main methods: :meth:`residual` (R, dR/dx, dR/dgamma), :meth:`floquet_multipliers` (monodromy of the
    variational equation along the orbit, RK4), :meth:`hill_exponents` (Hill's method), :meth:`amplitudes`,
    :meth:`to_full` and :meth:`from_full` (this basis's vector and the full layout
    [X_0, X_1c, X_1s, ..., X_Hc, X_Hs] of :attr:`HarmonicBalanceCurve.coefficients`).  The linear part L(gamma)
    and dL/dgamma are assembled block by block (the harmonics decouple in L) and cached for the last speed.  For the
    full model with the paper's Kelvin law and the slope of w the residual and both Jacobians are one compiled call
    (:func:`beltvib.solvers.aft.balance`, from the model's
    :meth:`~beltvib.solvers.galerkin.GalerkinModel.force_arrays`); the other models and laws call the model's
    restoring force and its Jacobians in one place, :meth:`nonlinear`, and dR/dx is the linear part plus one
    matrix product of the sample Jacobians with the precomputed AFT maps.

    Examples
    --------
    >>> from beltvib import BeltParameters
    >>> from beltvib.solvers.galerkin import GalerkinModel
    >>> from beltvib.solvers.harmonic_balance import HarmonicBalanceSystem, periodic_state
    >>> st = periodic_state(BeltParameters(Ee=400.0, Ev=25.0), 0.235, n_modes=4, harmonics=3)
    >>> system = HarmonicBalanceSystem(GalerkinModel(BeltParameters(Ee=400.0, Ev=25.0), 0.235, n_modes=4), 3, 14,
    ...                                "odd")
    >>> R, J, Rg = system.residual(system.from_full(st.coefficients), 0.235)
    >>> bool(abs(R).max() < 1e-9 * system.force_norm(0.235))
    True
    """

    def __init__(self, model: GalerkinModel, harmonics: int, n_time: int, basis: str = "full"):
        self.model = model                                        # r(q, q'), midspan, spatial_max: any gamma
        self._ops_cache = (None, None)
        self._lin_cache = (None, None, None)
        self.H = H = harmonics
        self.N = N = model.n_modes
        self.basis = basis
        # the balanced harmonics: 0..H ("full") or the odd ones 1, 3, ..., <= H ("odd", no constant term)
        hs = np.arange(0, H + 1) if basis == "full" else np.arange(1, H + 1, 2)
        self.hs = hs
        self._has_const = bool(hs[0] == 0)
        harm = np.concatenate([[0] if self._has_const else [], np.repeat(hs[hs > 0], 2)]).astype(int)
        part = np.concatenate([[0] if self._has_const else [], np.tile([1, 2], int(np.sum(hs > 0)))]).astype(int)
        self._harm_c, self._part_c = harm, part                   # harmonic and kind (0 const, 1 cos, 2 sin)
        self.nc = nc = harm.size
        self.nt = n_time
        self.size = nc * N
        # the AFT samples: n_time phases over the period; in the odd basis the orbit is half-wave antisymmetric,
        # q(theta + pi) = -q(theta), and so are r and (for even n_time) the projection: half the phases suffice
        self.half = basis == "odd" and n_time % 2 == 0
        ns = n_time // 2 if self.half else n_time
        theta = 2.0 * np.pi * np.arange(ns) / n_time
        self.theta = theta
        self.ns = ns
        d = np.zeros((nc, nc))                                    # d/dtheta on the coefficients
        self._cos = np.flatnonzero(part == 1)                     # coefficient index of cos(h theta)
        self._h = harm[self._cos].astype(float)
        self.E = self._basis(theta)                               # (ns, nc)
        for i, h in zip(self._cos, self._h):
            d[i, i + 1] = h
            d[i + 1, i] = -h
        self.Dth = d
        self.dE = self.E @ d
        w = np.where(part == 0, 1.0 / ns, 2.0 / ns)
        self.P = w[:, None] * self.E.T                            # exact Fourier projection (n_time > 2H)
        # Jacobian projections: sum_m P_cm J_m E_md as one product, (ns, nc * nc) each
        self._PE = np.einsum("cm,md->mcd", self.P, self.E).reshape(ns, nc * nc)
        self._PdE = np.einsum("cm,md->mcd", self.P, self.dE).reshape(ns, nc * nc)
        self._PE_T = np.ascontiguousarray(self._PE.T)
        self._PdE_T = np.ascontiguousarray(self._PdE.T)
        self._c1 = int(np.flatnonzero((harm == 1) & (part == 1))[0])   # cos(theta), the forcing's harmonic
        self._eye_c = np.eye(nc)
        self._even_c = harm % 2 == 0
        even = np.repeat(self._even_c, N)
        self._hill_perm = np.concatenate([np.flatnonzero(even), np.flatnonzero(~even)])
        self._hill_n_even = int(even.sum())
        self._hill_k = np.repeat(harm, N)
        self._hill_part = np.repeat(part, N)
        self._full_balance = None                                 # the full basis (Hill's method of an odd basis)
        self._memo = (None, None, None)                           # the last (gamma, x, (R, J, Rg))
        self._norm_cache = (None, None)                           # the last ((gamma, force_scale), max |F|)
        # odd basis: flat indices of the diagonal (harmonic) blocks of the (size, size) Jacobian, in the order of
        # the blocks (n_h, 2N, 2N) of L
        nh, n2 = int(np.sum(part == 1)), 2 * N
        blk = (np.arange(nh)[:, None, None] * n2 + np.arange(n2)[None, :, None]) * self.size \
            + np.arange(nh)[:, None, None] * n2 + np.arange(n2)[None, None, :]
        self._diag_index = blk.ravel()
        self._speed_cache = (None, None)
        self._speed_fmax = None                                   # max |F| at the speed of _speed_cache
        self._poly = None                                         # the speed dependence as quadratics (odd basis)
        self._poly_flat = None                                    # its coefficients flattened into one array each
        self._force_cache = {}
        self.force_scale = 1.0                                    # homotopy in the forcing amplitude (seeds)
        arrays = model.force_arrays()                             # the compiled AFT where the model has it
        self._plan = (None if arrays is None else
                      BalancePlan(arrays, theta, harm, part, self.E, self.dE, np.where(part == 0, 1.0 / ns, 2.0 / ns)))

    # coefficients in the full layout [X_0, X_1c, X_1s, ..., X_Hc, X_Hs] and back
    def to_full(self, x):
        """Coefficients (..., size) of this basis as (..., 2H + 1, N) in the full layout (absent harmonics 0)."""
        x = np.asarray(x)
        X = x.reshape(x.shape[:-1] + (self.nc, self.N))
        if self.basis == "full":
            return X
        out = np.zeros(x.shape[:-1] + (2 * self.H + 1, self.N))
        out[..., self._full_index, :] = X
        return out

    def from_full(self, X):
        """(2H + 1, N) full-layout coefficients -> this basis's (size,) vector (absent harmonics dropped)."""
        X = np.asarray(X, dtype=float).reshape(2 * self.H + 1, self.N)
        return X[self._full_index].ravel().copy() if self.basis != "full" else X.ravel().copy()

    @property
    def _full_index(self):
        """Row of each coefficient of this basis in the full layout: 0 const, 2h - 1 cos, 2h sin."""
        return np.where(self._part_c == 0, 0, 2 * self._harm_c - 2 + self._part_c)

    def ops(self, gamma):
        """The Galerkin operators at gamma (:meth:`GalerkinModel.operators`; the last speed is cached)."""
        g, o = self._ops_cache
        if g != gamma:
            o = self.model.operators(float(gamma))
            self._ops_cache = (gamma, o)
        return o

    def _basis(self, theta):
        """The basis functions at the phases theta: (..., nc) (1, cos(h theta), sin(h theta) per coefficient)."""
        theta = np.asarray(theta, dtype=float)
        arg = np.multiply.outer(theta, self._h)                       # each harmonic once: cos and sin of it
        out = np.empty(theta.shape + (self.nc,))
        if self._has_const:
            out[..., 0] = 1.0
        out[..., self._cos] = np.cos(arg)
        out[..., self._cos + 1] = np.sin(arg)
        return out

    # the one place where the model's non-linear restoring force enters
    def _chord(self, gamma, theta=None):
        """The chord slope (s, s') of the moving end at the phases theta (default: the AFT samples) for the
        model's slope "total" (:meth:`beltvib.solvers.galerkin.GalerkinModel.chord`), None for slope "w"."""
        if self.model.slope == "w":
            return None
        return self.model.chord_at(self.theta if theta is None else theta, self.ops(gamma).Omega)

    def nonlinear(self, q, qd, gamma, jacobian=True):
        """r(q, q') at the samples and, if asked, its sample Jacobians (dr/dq, dr/dq') (model calls)."""
        m = self.model
        chord = self._chord(gamma)
        if not jacobian:
            return m.restoring_samples(q, qd, gamma, chord), None, None
        return m.restoring_samples(q, qd, gamma, chord, jacobian=True)     # r and its Jacobians in one pass

    def nonlinear_dgamma(self, q, qd, gamma, r):
        """The explicit gamma-derivative of r at fixed coefficients beyond q' (slope "total" only): the chord rate
        s' = Omega ds/dtheta grows with Omega and r is linear in it, so
        d r / d gamma = (dOmega / Omega) (r - r|_{s'=0})."""
        chord = self._chord(gamma)
        if chord is None or not self.model.params.Ev:
            return None
        o = self.ops(gamma)
        r0 = self.model.restoring_samples(q, qd, gamma, (chord[0], np.zeros_like(chord[1])))
        return (o.dOmega / o.Omega) * (r - r0)

    def jacobians(self, q, qd, gamma, theta=None):
        """(dr/dq, dr/dq') at the samples (n_samples, N, N) each; ``theta``: their phases (default: the AFT samples)."""
        return self.model.restoring_samples(q, qd, gamma, self._chord(gamma, theta), jacobian=True)[1:]

    def _blocks(self, a, b, c):
        """kron(I, a) + kron(D_theta, b) + kron(D_theta^2, c) (size, size), built block by block."""
        nc, N, ci, h = self.nc, self.N, self._cos, self._h
        out = np.zeros((nc, N, nc, N))
        if self._has_const:
            out[0, :, 0, :] = a
        diag = a[None] - (h * h)[:, None, None] * c[None]
        off = h[:, None, None] * b[None]
        out[ci, :, ci, :] = diag
        out[ci + 1, :, ci + 1, :] = diag
        out[ci, :, ci + 1, :] = off
        out[ci + 1, :, ci, :] = -off
        return out.reshape(self.size, self.size)

    def _project(self, jq, jqd, om):
        """sum_m P_cm (jq_m E_md + om jqd_m dE_md) as a (size, size) matrix (c, j), (d, n)."""
        nc, N = self.nc, self.N
        t = self._PE_T @ jq.reshape(self.ns, N * N)
        if jqd is not None:
            t += om * (self._PdE_T @ jqd.reshape(self.ns, N * N))
        return t.reshape(nc, nc, N, N).transpose(0, 2, 1, 3).reshape(self.size, self.size)

    # linear operator L(gamma) and its gamma-derivative (cached for the last speed)
    def _direct_pair(self, gamma):
        """L(gamma) = I (x) K + Omega D_theta (x) C + Omega^2 D_theta^2 (x) M and dL/dgamma, from the operators."""
        o = self.model.operators(float(gamma))
        om, dom = o.Omega, o.dOmega
        L = self._blocks(o.K, om * o.C, om**2 * o.M)
        dL = self._blocks(o.dK, dom * o.C + om * o.dC, 2.0 * om * dom * o.M + om**2 * o.dM)
        return L, dL

    def _linear_pair(self, gamma):
        g, L, dL = self._lin_cache
        if g != gamma:
            L, dL = self._direct_pair(gamma)
            self._lin_cache = (gamma, L, dL)
        return L, dL

    def _direct_speed(self, gamma):
        """Odd basis, from the operators at gamma: (L blocks, their gamma-derivative, F, dF/dgamma, Omega,
        dOmega/dgamma); the L blocks are the diagonal blocks (n_h, 2N, 2N), one per harmonic (the harmonics
        decouple in L; the block formulas of :meth:`_blocks`)."""
        o = self.model.operators_at(float(gamma))
        om, dom = o.Omega, o.dOmega
        Lb = self._diagonal_blocks(o.K, om * o.C, om**2 * o.M)
        dLb = self._diagonal_blocks(o.dK, dom * o.C + om * o.dC, 2.0 * om * dom * o.M + om**2 * o.dM)
        F, dF = (np.zeros((self.nc, self.N)) for _ in range(2))
        F[self._c1], F[self._c1 + 1] = 2.0 * o.f.real, -2.0 * o.f.imag
        dF[self._c1], dF[self._c1 + 1] = 2.0 * o.df.real, -2.0 * o.df.imag
        return [Lb, dLb, F.ravel(), dF.ravel(), np.array(om), np.array(dom)]

    def _speed_polynomial(self):
        """The speed dependence as quadratics in gamma, Q(gamma) = Q_0 + gamma Q_1 + gamma^2 Q_2 (K quadratic, C and
        Omega linear, M constant, f proportional to Omega^2: eqs. 5, 6, 16 via
        :meth:`beltvib.solvers.galerkin.GalerkinModel.operators`), so that no operator is re-formed per step:
        Q_0 = Q(0), Q_1 = Q'(0), Q_2 = (Q'(1) - Q'(0)) / 2, checked against the operators at two speeds;
        False if the check fails (the operators are then formed at every speed)."""
        z, one = self._direct_speed(0.0), self._direct_speed(1.0)
        # (value, derivative) index pairs: L blocks (0, 1), F (2, 3), Omega (4, 5)
        poly = []
        for v, d in ((0, 1), (2, 3), (4, 5)):
            poly.append((z[v], z[d], 0.5 * (one[d] - z[d])))
        for g in (0.3719, 0.8123):
            ref = self._direct_speed(g)
            for (v, d), (q0, q1, q2) in zip(((0, 1), (2, 3), (4, 5)), poly):
                scale = max(float(np.max(np.abs(ref[v]))), float(np.max(np.abs(ref[d]))), 1e-300)
                if (np.max(np.abs(q0 + g * q1 + g * g * q2 - ref[v])) > 1e-12 * scale
                        or np.max(np.abs(q1 + 2.0 * g * q2 - ref[d])) > 1e-12 * scale):
                    return False
        return poly

    def _speed(self, gamma):
        """Odd basis: (L blocks, dL blocks, F, dF, Omega, dOmega) at gamma (F, dF without the homotopy scale),
        from the quadratics of :meth:`_speed_polynomial` (or the operators), cached for the last speed."""
        g, out = self._speed_cache
        if g != gamma:
            if self._poly is None:
                self._poly = self._speed_polynomial()
            if self._poly:                    # the three quadratics in one array: the same operations per entry
                if self._poly_flat is None:
                    self._poly_flat = [np.concatenate([np.ravel(c[k]) for c in self._poly]) for k in range(3)]
                q0, q1, q2 = self._poly_flat
                shape, nl = self._poly[0][0].shape, self._poly[0][0].size
                v, dv, fmax = speed_quadratic(q0, q1, q2, gamma, (nl, q0.size - 1))   # one pass, numpy's bits
                out = [v[:nl].reshape(shape), dv[:nl].reshape(shape), v[nl:-1], dv[nl:-1], float(v[-1]),
                       float(dv[-1])]
            else:
                out = self._direct_speed(gamma)
                out[4], out[5] = float(out[4]), float(out[5])
                fmax = float(np.abs(out[2]).max())
            self._speed_cache = (gamma, out)
            self._speed_fmax = max(float(fmax), 1e-300)               # max |F| (without the homotopy scale)
        return out

    def _diagonal_blocks(self, a, b, c):
        """The diagonal blocks [[a - h^2 c, h b], [-h b, a - h^2 c]] of kron(I, a) + kron(D_theta, b) +
        kron(D_theta^2, c), one per harmonic h of a basis without the constant term: (n_h, 2N, 2N)."""
        N, h = self.N, self._h
        diag = a[None] - (h * h)[:, None, None] * c[None]
        off = h[:, None, None] * b[None]
        out = np.empty((h.size, 2 * N, 2 * N))
        out[:, :N, :N] = diag
        out[:, N:, N:] = diag
        out[:, :N, N:] = off
        out[:, N:, :N] = -off
        return out

    def linear(self, gamma):
        """The linear part L(gamma) of the residual, (size, size) (cached for the last speed)."""
        return self._linear_pair(gamma)[0]

    def force(self, gamma, derivative=False):
        """The harmonic-balance forcing F(gamma) (or dF/dgamma): f on cos(theta), sin(theta) (cached per speed)."""
        if not self._has_const:                                   # odd basis: from the quadratics in gamma
            out = self._speed(gamma)[3 if derivative else 2]
            return out if self.force_scale == 1.0 else self.force_scale * out
        key = (gamma, derivative, self.force_scale)
        hit = self._force_cache.get(key)
        if hit is not None:
            return hit
        o = self.ops(gamma)
        fv = self.force_scale * (o.df if derivative else o.f)
        out = np.zeros((self.nc, self.N))
        out[self._c1], out[self._c1 + 1] = 2.0 * fv.real, -2.0 * fv.imag    # F = 2 Re f cos(theta) - 2 Im f sin(theta)
        out = out.ravel()
        if len(self._force_cache) > 8:
            self._force_cache.clear()
        self._force_cache[key] = out
        return out

    def samples(self, x, gamma):
        """(q, q') of the orbit x at the AFT phases :attr:`theta`, (ns, N) each."""
        X = x.reshape(self.nc, self.N)
        om = self._speed(gamma)[4] if not self._has_const else self.ops(gamma).Omega
        return self.E @ X, om * (self.dE @ X)

    def residual(self, x, gamma, jacobian=True):
        """R (size,), and if asked dR/dx (size, size) and dR/dgamma (size,) (the last call is memoised)."""
        x = np.asarray(x)
        if jacobian:
            g, xm, out = self._memo
            if g == gamma and xm is not None and self.force_scale == out[3] and xm.shape == x.shape \
                    and xm.tobytes() == x.tobytes():
                return out[:3]
        if self._has_const:                                       # full basis: the dense L
            L, dL = self._linear_pair(gamma)
            o = self.ops(gamma)
            om, dom = o.Omega, o.dOmega
            F = self.force(gamma)
            dF = self.force(gamma, derivative=True) if jacobian else F
            Lb, dLb = L[None], dL[None]
        else:                                                     # odd basis: L block-diagonal in the harmonics
            Lb, dLb, F, dF, om, dom = self._speed(gamma)
            if self.force_scale != 1.0:
                F, dF = self.force_scale * F, self.force_scale * dF
        if self._plan is not None:                                # the compiled AFT (beltvib.solvers.aft)
            R, J, Rg = balance(self._plan, x, Lb, dLb, F, dF, om, dom, jacobian)
        else:
            R, J, Rg = self._residual_model(x, gamma, jacobian, Lb, dLb, F, dF, om, dom)
        if not jacobian:
            return R
        self._memo = (gamma, np.array(x, copy=True), (R, J, Rg, self.force_scale))
        return R, J, Rg

    def _residual_model(self, x, gamma, jacobian, Lb, dLb, F, dF, om, dom):
        """:meth:`residual` from the model's restoring force (:meth:`nonlinear`): the models and laws that
        :mod:`beltvib.solvers.aft` does not compile (quasi-static, material law, total slope)."""
        X = x.reshape(self.nc, self.N)
        if self._has_const:
            Lx = Lb[0] @ x
        else:
            xb = x.reshape(Lb.shape[0], -1, 1)
            Lx = (Lb @ xb).ravel()
        dEX = self.dE @ X
        q, qd = self.E @ X, om * dEX
        r, jq, jqd = self.nonlinear(q, qd, gamma, jacobian)
        R = Lx + (self.P @ r).ravel() - F
        if not jacobian:
            return R, None, None
        J = self._project(jq, jqd, om)
        if self._has_const:
            J += Lb[0]
            dLx = dLb[0] @ x
        else:
            Jf = J.reshape(-1)
            Jf[self._diag_index] += Lb.reshape(-1)
            dLx = (dLb @ xb).ravel()
        dqd = dom * dEX                                           # d q'/d gamma at the samples
        Rg = dLx + (self.P @ np.einsum("mjn,mn->mj", jqd, dqd)).ravel() - dF
        rg = self.model.restoring_dgamma_samples(q)               # material Kelvin law: r depends on gamma
        rs = self.nonlinear_dgamma(q, qd, gamma, r)              # slope "total": the chord rate grows with Omega
        if rs is not None:
            rg = rs if rg is None else rg + rs
        if rg is not None:
            Rg = Rg + (self.P @ rg).ravel()
        return R, J, Rg

    def linear_solution(self, gamma):
        """The linear (r omitted) steady state: L(gamma) x = F(gamma)."""
        return np.linalg.solve(self.linear(gamma), self.force(gamma))

    def force_norm(self, gamma):
        """max |F(gamma)| (floored at 1e-300), cached for the last speed and forcing scale."""
        if not self._has_const and self.force_scale == 1.0:        # odd basis: from the speed quadratics' pass
            self._speed(gamma)
            return self._speed_fmax
        key = (gamma, self.force_scale)
        if self._norm_cache[0] != key:
            self._norm_cache = (key, max(float(np.abs(self.force(gamma)).max()), 1e-300))
        return self._norm_cache[1]

    # stability
    def hill_exponents(self, x, gamma, J=None):
        """The 2N Floquet exponents of the orbit x by Hill's method (Krack & Gross 2019, ch. 5).

        With z = e^{lambda tau} u(tau), u T-periodic, the variational equation
        M z'' + (C + dr/dq') z' + (K + dr/dq) z = 0 balanced on the harmonics 0..H is the quadratic
        eigenvalue problem (J + lambda Delta_1 + lambda^2 Delta_2) u = 0 with J = dR/dX (the
        harmonic-balance Jacobian), Delta_1 = I (x) C + 2 Omega D_theta (x) M + P (dr/dq') E and
        Delta_2 = I (x) M, solved through its companion form.  When the orbit has only odd harmonics
        (the restoring force is odd, so a symmetric orbit stays so) its sample Jacobians have only even
        harmonics and the problem splits into the even- and the odd-harmonic perturbations: two
        problems of half the size (checked: the coupling must vanish to round-off, else the full one
        is solved).  Of the 2N (2H + 1) eigenvalues the 2N with the smallest |Im lambda| are the
        physical exponents by the symmetry criterion (Lazarus & Thomas 2010; Krack & Gross 2019, sec. 5.2):
        each exponent recurs shifted by i k Omega with its eigenvector shifted by k harmonics, and the
        physical copy is the one whose eigenvector, written in e^{i k theta}, is centred on k = 0 (the
        smallest |mean harmonic index|; ties by the smallest |Im lambda|, the imaginary-part
        criterion, which alone fails for modes above H Omega / 2 at low H).
        Returns the exponents (2N,) complex; the multipliers are exp(lambda T).

        In the odd basis the perturbations still have all harmonics 0..H (a symmetry-breaking perturbation
        is even): the problem is solved on the full basis, with the orbit embedded there.
        """
        if self.basis != "full":
            if self._full_balance is None:
                self._full_balance = HarmonicBalanceSystem(self.model, self.H, self.nt, "full")
            fb = self._full_balance
            return fb.hill_exponents(self.to_full(x).ravel(), gamma)
        o = self.ops(gamma)
        q, qd = self.samples(x, gamma)
        jq, jqd = self.jacobians(q, qd, gamma)
        if J is None:
            J = self.linear(gamma) + self._project(jq, jqd, o.Omega)
        d1 = self._blocks(o.C, 2.0 * o.Omega * o.M, np.zeros_like(o.M)) + self._project(jqd, None, 0.0)
        N, nc, n = self.N, self.nc, self.size
        minv = np.linalg.inv(o.M)                                 # Delta_2^{-1} = I (x) M^{-1}
        X = x.reshape(nc, N)
        scale = max(float(np.max(np.abs(X))), 1e-300)
        p, ne = self._hill_perm, self._hill_n_even
        Jp, Dp = J[p][:, p], d1[p][:, p]
        groups = [(0, n)]
        if self.H >= 1 and float(np.max(np.abs(X[self._even_c]))) <= 1e-12 * scale:
            off = max(float(np.max(np.abs(Jp[:ne, ne:]))), float(np.max(np.abs(Jp[ne:, :ne]))),
                      float(np.max(np.abs(Dp[:ne, ne:]))), float(np.max(np.abs(Dp[ne:, :ne]))))
            if off <= 1e-10 * max(float(np.max(np.abs(J))), 1e-300):
                groups = [(0, ne), (ne, n)]
        lam, centre = [], []
        kp = self._hill_k[p]                                      # harmonic h >= 0 of each (permuted) unknown
        part = self._hill_part[p]                                 # 0: constant, 1: cos, 2: sin
        for a, b in groups:
            m = b - a
            mi = np.kron(np.eye(m // N), minv)
            comp = np.zeros((2 * m, 2 * m))
            comp[:m, m:] = np.eye(m)
            comp[m:, :m] = -mi @ Jp[a:b, a:b]
            comp[m:, m:] = -mi @ Dp[a:b, a:b]
            w, v = np.linalg.eig(comp)
            lam.append(w)
            centre.append(self._mean_harmonic(v[:m], kp[a:b], part[a:b]))
        lam, centre = np.concatenate(lam), np.concatenate(centre)
        order = np.lexsort((np.abs(lam.imag), np.round(np.abs(centre), 6)))
        return lam[order[:2 * N]]

    @staticmethod
    def _mean_harmonic(u, k, part):
        """Mean harmonic index sum_k k |c_k|^2 / sum_k |c_k|^2 of each eigenvector (columns of u) written as
        sum_k c_k e^{i k theta}: c_{+-h} = (u_cos -+ i u_sin) / 2 (the symmetry criterion)."""
        cos_rows, sin_rows = np.flatnonzero(part == 1), np.flatnonzero(part == 2)
        uc, us = u[cos_rows], u[sin_rows]
        h = k[cos_rows][:, None]
        plus, minus = np.abs(uc - 1j * us) ** 2 / 4.0, np.abs(uc + 1j * us) ** 2 / 4.0
        zero = np.abs(u[part == 0]) ** 2
        total = zero.sum(axis=0) + plus.sum(axis=0) + minus.sum(axis=0)
        return np.sum(h * (plus - minus), axis=0) / np.maximum(total, 1e-300)

    def multipliers(self, x, gamma, stability, h_omega, J=None):
        """Floquet multipliers (2N,) by Hill's method ("hill") or the monodromy matrix ("floquet")."""
        if stability == "hill":
            return np.exp(self.hill_exponents(x, gamma, J) * (2.0 * np.pi / self.ops(gamma).Omega))
        return self.floquet_multipliers(x, gamma, h_omega)

    def _blocks_many(self, X, gammas, K, C, minv, om, theta, owner, e=None, de=None, out=None):
        """[B_1, B_2] (S, N, 2N) at the phases theta (S,) of the orbits X[owner] (X: (n, nc, N); K, C (n, N, N) and
        om (n,) their operators, minv (n, N, N) the inverse mass matrices or None for M = I); ``e``, ``de``: the
        basis and its theta-derivative at theta if known; ``out``: where to write the blocks.  One model call for
        all samples when r does not depend on gamma or the phase (the paper's law, slope "w")."""
        N = self.N
        if e is None:
            e = self._basis(theta)                                        # (S, nc)
            de = e @ self.Dth
        Xs = X[owner]
        q = np.einsum("sc,scn->sn", e, Xs)
        qd = om[owner, None] * np.einsum("sc,scn->sn", de, Xs)
        if self.model.kelvin != "material" and self.model.slope == "w":
            jq, jqd = self.model.restoring_samples(q, qd, None, None, jacobian=True)[1:]
        else:
            jq, jqd = np.empty((theta.size, N, N)), np.empty((theta.size, N, N))
            for i, g in enumerate(gammas):
                sel = np.flatnonzero(owner == i)
                if sel.size:
                    jq[sel], jqd[sel] = self.jacobians(q[sel], qd[sel], g, theta[sel])
        b = np.empty((theta.size, N, 2 * N)) if out is None or minv is not None else out
        np.add(K[owner], jq, out=b[:, :, :N])
        np.negative(b[:, :, :N], out=b[:, :, :N])
        np.add(C[owner], jqd, out=b[:, :, N:])
        np.negative(b[:, :, N:], out=b[:, :, N:])
        if minv is not None:
            b = np.matmul(minv[owner], b, out=out)
        return b

    def floquet_multipliers_many(self, xs, gammas, h_omega, budget: int = 1 << 18):
        """:meth:`floquet_multipliers` of many orbits xs (n, size) at the speeds gammas (n,) at once: (n, 2N).

        The same step rule, stage phases and step formula per orbit, batched over the orbits: the rates in one
        eigenvalue call, the RK4 step matrices of all orbits in one call, the ordered products in one binary
        tree (each orbit's steps padded with identities, I S = S exactly, so each product is associated as
        :func:`beltvib.numerics.monodromy.ordered_product` does), chunked to about ``budget`` matrix entries."""
        xs = np.asarray(xs, dtype=float)
        gammas = np.asarray(gammas, dtype=float)
        n_pts, N = xs.shape[0], self.N
        n2 = 2 * N
        out = np.empty((n_pts, n2), dtype=complex)
        if n_pts == 0:
            return out
        X = xs.reshape(n_pts, self.nc, N)
        check_gamma(gammas, "gammas")
        if np.any(gammas <= 0):
            raise ValueError(f"gammas = {gammas!r} is not allowed; allowed: 0 < gamma < 1 (forced belt)")
        ops = [self.model.operators_at(float(g)) for g in gammas]     # validated above: the same closed forms
        om = np.array([o.Omega for o in ops])
        period = 2.0 * np.pi / om
        K, C = np.stack([o.K for o in ops]), np.stack([o.C for o in ops])
        eye = np.eye(N)
        minv = None if all(np.array_equal(o.M, eye) for o in ops) else np.stack([np.linalg.inv(o.M) for o in ops])
        symmetric = self.basis == "odd"
        # the rates: max |eig A| at the AFT samples (the step rule of beltvib.numerics.monodromy)
        ns = self.theta.size
        rate = np.empty(n_pts)
        per = max(1, budget // (ns * n2 * n2))
        for c0 in range(0, n_pts, per):
            idx = np.arange(c0, min(n_pts, c0 + per))
            owner = np.repeat(np.arange(idx.size), ns)
            a = np.zeros((owner.size, n2, n2))
            a[:, :N, N:] = eye
            self._blocks_many(X[idx], gammas[idx], K[idx], C[idx], None if minv is None else minv[idx], om[idx],
                              np.tile(self.theta, idx.size), owner, np.tile(self.E, (idx.size, 1)),
                              np.tile(self.dE, (idx.size, 1)), out=a[:, N:])
            rate[idx] = np.max(np.abs(np.linalg.eigvals(a)).reshape(idx.size, -1), axis=1)
        steps = steps_per_period(period, rate, h_omega, multiple=1)
        half = symmetric & (steps % 2 == 0)
        m = np.where(half, steps // 2, steps)                           # RK4 steps actually formed
        order = np.argsort(m, kind="stable")                            # similar lengths share a chunk
        c0 = 0
        while c0 < n_pts:
            c1 = c0 + 1
            while c1 < n_pts and (c1 - c0 + 1) * int(m[order[c1]]) * n2 * n2 * 3 <= budget:
                c1 += 1
            idx = order[c0:c1]
            c0 = c1
            # phases pi j / n per orbit: j = 0..2m (full basis), 0..min(2m, n) (odd basis, then j -> j - n past n)
            n_ph = np.where(symmetric, np.minimum(2 * m[idx], steps[idx]), 2 * m[idx]) + 1
            owner = np.repeat(np.arange(idx.size), n_ph)
            start = np.concatenate([[0], np.cumsum(n_ph)[:-1]])
            jj = np.arange(owner.size) - start[owner]
            theta = np.pi * jj / steps[idx][owner]
            b = self._blocks_many(X[idx], gammas[idx], K[idx], C[idx], None if minv is None else minv[idx], om[idx],
                                  theta, owner)
            sown = np.repeat(np.arange(idx.size), m[idx])                # owner of each step
            k = np.arange(sown.size) - np.concatenate([[0], np.cumsum(m[idx])[:-1]])[sown]
            nn = steps[idx][sown]

            def at(j):
                j = np.where(symmetric & (j > nn), j - nn, j)
                return b[start[sown] + j]

            h = period[idx][sown] / nn
            mid = at(2 * k + 1)                                          # A_2 = A_3: the same half-step phase
            st = rk4_step_matrices_second_order(at(2 * k), mid, mid, at(2 * k + 2), h)
            L = int(m[idx].max())
            if np.all(m[idx] == L):                                     # no padding: the steps in orbit order
                pad = st.reshape(idx.size, L, n2, n2)
            else:
                pad = np.empty((idx.size, L, n2, n2))
                pad[sown, k] = st
                pad[np.arange(L)[None, :] >= m[idx][:, None]] = np.eye(n2)
            while pad.shape[1] > 1:                                     # the tree of ordered_product, per orbit
                n_up = pad.shape[1] // 2
                up = np.empty((idx.size, n_up + pad.shape[1] % 2, n2, n2))
                np.matmul(pad[:, 1:2 * n_up:2], pad[:, 0:2 * n_up:2], out=up[:, :n_up])
                if pad.shape[1] % 2:                                    # an odd count: the last one moves up
                    up[:, -1] = pad[:, -1]
                pad = up
            mu = np.linalg.eigvals(pad[:, 0])
            out[idx] = np.where(half[idx, None], mu * mu, mu)
        return out

    # outputs
    def amplitudes(self, x):
        """(midspan amplitude max_tau |v(1/2)|, max_{xi,tau} |v|, harmonic amplitudes of v(1/2) (H,))."""
        mid, peak, harm = self.amplitudes_many(np.asarray(x)[None])
        return float(mid[0]), float(peak[0]), harm[0]

    def amplitudes_many(self, xs):
        """:meth:`amplitudes` of many states xs (n, size) at once: (mid (n,), peak (n,), harm (n, H))."""
        n = xs.shape[0]
        X = xs.reshape(n, self.nc, self.N)
        # |v| is the same at theta and theta + pi in the odd basis (half-wave antisymmetry): half the phases
        n_fine = _N_FINE // 2 if self.basis == "odd" else _N_FINE
        theta = 2.0 * np.pi * np.arange(n_fine) / _N_FINE
        m = self.model
        basis = self._basis(theta)                                # (n_fine, nc)
        cmid = X @ m.midspan_basis                                # midspan value of each coefficient (n, nc)
        mid = cmid @ basis.T                                      # v(1/2, theta) (n, n_fine)
        harm = np.zeros((n, self.H))
        ci = self._cos
        harm[:, self._harm_c[ci] - 1] = np.hypot(cmid[:, ci], cmid[:, ci + 1])
        # refine the sampled maximum of |v(1/2, theta)| by Newton on its derivative (the series is exact)
        c1, c2 = cmid @ self.Dth.T, cmid @ (self.Dth @ self.Dth).T
        th = theta[np.argmax(np.abs(mid), axis=1)]
        live = np.ones(n, dtype=bool)
        for _ in range(4):
            e = self._basis(th)                                   # (n, nc)
            d2 = np.sum(e * c2, axis=1)
            live &= d2 != 0.0
            step = np.divide(np.sum(e * c1, axis=1), d2, out=np.zeros(n), where=live)
            th = th - step
        refined = np.abs(np.sum(self._basis(th) * cmid, axis=1))
        amp = np.maximum(np.max(np.abs(mid), axis=1), refined)
        peak = np.empty(n)
        V = X @ m.grid_basis.T                                    # each coefficient on the xi grid (n, nc, n_xi)
        buf = np.empty((min(n, 16), n_fine, V.shape[2]))          # one cache-sized buffer, reused
        for i0 in range(0, n, 16):                               # max over (theta, xi), 16 states at a time
            k = min(16, n - i0)
            v = np.matmul(basis, V[i0:i0 + k], out=buf[:k])       # v(xi, theta) (k, n_fine, n_xi)
            np.abs(v, out=v)
            peak[i0:i0 + k] = np.max(v.reshape(k, -1), axis=1)
        return amp, peak, harm

    def step_matrices(self, x, gamma, h_omega):
        """The RK4 step matrices of the variational equation z' = A(tau) z, A = [[0, I], [B_1, B_2]],
        B_1 = -M^{-1}(K + dr/dq), B_2 = -M^{-1}(C + dr/dq'), along the orbit x over one period (the step rule and
        formula of :mod:`beltvib.numerics.monodromy`), or over the first half period when that suffices.
        Returns (steps, half).

        Odd basis (a half-wave antisymmetric orbit): A(theta + pi) = A(theta) (the sample Jacobians are even in
        (q, q')), so A is needed at the phases of the first half period only, and with an even step count the
        second half of the steps repeats the first: Phi_T = Phi_{T/2}^2 (``half``).

        Parameters
        ----------
        x : ndarray (size,)
            The orbit's coefficients in this basis.
        gamma : float
            The speed.
        h_omega : float
            Step control of :func:`beltvib.numerics.monodromy.steps_per_period`.

        Returns
        -------
        steps : ndarray (m, 2N, 2N)
            The step matrices in time order (their ordered product is the monodromy matrix, or its half period).
        half : bool
            True if ``steps`` cover half the period (the monodromy matrix is then the product squared).
        """
        N, o = self.N, self.ops(gamma)
        om = o.Omega
        minv = None if np.array_equal(o.M, np.eye(N)) else np.linalg.inv(o.M)
        X = x.reshape(self.nc, self.N)
        dX = self.Dth @ X

        def blocks(theta):                                    # [B_1, B_2] at the phases theta, (k, N, 2N)
            e = self._basis(theta)
            jq, jqd = self.jacobians(e @ X, om * (e @ dX), gamma, theta)
            b = np.empty((theta.size, N, 2 * N))
            np.negative(o.K + jq, out=b[:, :, :N])
            np.negative(o.C + jqd, out=b[:, :, N:])
            return b if minv is None else minv @ b

        # one step rule (beltvib.numerics.monodromy) with the largest |eigenvalue| of A at the AFT samples as the rate
        # (in the odd basis the samples cover half the period: A(theta + pi) = A(theta), the same maximum)
        b = blocks(self.theta)
        a = np.zeros((b.shape[0], 2 * N, 2 * N))
        a[:, :N, N:] = np.eye(N)
        a[:, N:] = b
        lam = float(np.max(np.abs(np.linalg.eigvals(a))))
        period = 2.0 * np.pi / om
        n = steps_per_period(period, lam, h_omega, multiple=1)
        h = period / n
        # stage phases on the half-step grid pi j / n: step k uses j = 2k, 2k + 1, 2k + 2
        symmetric = self.basis == "odd"
        half = symmetric and n % 2 == 0
        m = n // 2 if half else n
        j = np.arange(2 * m + 1)
        if symmetric:                                         # phases pi j / n, j = 0..n; beyond: j - n (shift by pi)
            b = blocks(np.pi * np.arange(min(2 * m, n) + 1) / n)
            j = np.where(j > n, j - n, j)
        else:
            b = blocks(np.pi * j / n)
        k = np.arange(m)
        return rk4_step_matrices_second_order(b[j[2 * k]], b[j[2 * k + 1]], b[j[2 * k + 1]], b[j[2 * k + 2]], h), half

    def monodromy(self, x, gamma, h_omega):
        """Monodromy matrix of the variational equation along the orbit x (RK4, batched, tree product)."""
        steps, half = self.step_matrices(x, gamma, h_omega)
        phi = ordered_product(steps)
        return phi @ phi if half else phi

    def floquet_multipliers(self, x, gamma, h_omega):
        """Eigenvalues of the monodromy matrix; with a half-period product Phi_{T/2}, those of Phi_{T/2} squared."""
        steps, half = self.step_matrices(x, gamma, h_omega)
        mu = np.linalg.eigvals(ordered_product(steps))
        return mu * mu if half else mu

    def state(self, x, gamma):
        """(q, q') at tau = 0 (the phase of the forcing used by :mod:`beltvib.solvers.simulate`)."""
        X = x.reshape(self.nc, self.N)
        om = self.ops(gamma).Omega
        e0 = self._basis(np.zeros(1))
        return np.concatenate([(e0 @ X)[0], om * (e0 @ self.Dth @ X)[0]])


# ---------------------------------------------------------------------------------------------- results
@dataclass(frozen=True)
class PeriodicState:
    """A harmonic-balance periodic state at one speed.

    Attributes
    ----------
    gamma : float
    coefficients : (2H + 1, N) Fourier coefficients [X_0, X_1c, X_1s, ..., X_Hc, X_Hs] of q(theta), theta = Omega tau
    y0 : (2N,) state (q, q') at tau = 0
    midspan_amplitude : max_tau |v(1/2, tau)| (256 phase samples)
    max_amplitude : max_{xi, tau} |v| (201-point xi grid of the Galerkin model)
    midspan_harmonics : (H,) amplitudes of the harmonics h Omega of v(1/2, tau)
    floquet_multipliers : (2N,) Floquet multipliers (Hill's method, or the eigenvalues of the monodromy matrix)
    floquet_max : max |mu|
    stable : floquet_max <= 1 + floquet_tol
    residual : max |R| / max |F| at the solution
    converged : Newton reached ``tol``
    iterations : Newton iterations
    """

    gamma: float
    coefficients: np.ndarray
    y0: np.ndarray
    midspan_amplitude: float
    max_amplitude: float
    midspan_harmonics: np.ndarray
    floquet_multipliers: np.ndarray
    floquet_max: float
    stable: bool
    residual: float
    converged: bool
    iterations: int


@dataclass(frozen=True)
class HarmonicBalanceCurve(BranchResult):
    """The response curve of the Galerkin model by harmonic balance and continuation.

    Points are listed branch by branch, each branch in arclength order.  A
    :class:`~beltvib.numerics.branch.BranchResult`: ``amplitudes`` is ``midspan_amplitude`` (midspan w), ``folds``
    the located folds, ``levels`` the (N, H) computed.

    Attributes
    ----------
    gamma : (n,) speeds
    midspan_amplitude : (n,) max_tau |v(1/2, tau)|
    max_amplitude : (n,) max_{xi, tau} |v(xi, tau)|
    stable : (n,) bool, Floquet stability
    floquet_max : (n,) max |Floquet multiplier| (NaN where not computed: ``stability_points``)
    branch : (n,) int, branch index (0, 1, ...)
    is_fold : (n,) bool, the point is a located fold
    tangent_gamma : (n,) gamma-component of the unit tangent (scaled coordinates); changes sign at folds
    residual : (n,) max |R| / max |F|
    midspan_harmonics : (n, H) amplitudes of the harmonics h Omega of v(1/2, tau)
    coefficients : (n, 2H + 1, N) Fourier coefficients of q
    folds : (m,) gamma of each fold, in the order met
    fold_amplitude : (m,) midspan amplitude at each fold
    fold_branch : (m,) branch of each fold
    converged : bool, every traced branch left the speed span (False: see ``messages``)
    messages : tuple of str, why a branch stopped early (empty when complete)
    notes : tuple of str, seeds at which no periodic state was found (skipped; a seed is only a
        starting point, e.g. at a speed where the low-amplitude state does not exist)
    params, gamma_span, n_modes, harmonics, model, viscous, n_time, slope, linear_damping : what produced it
    basis : "odd" (the odd harmonics 1, 3, ..., the default) or "full" (0..H) (the coefficients are always
        given in the full layout, zeros for the harmonics not balanced)
    even_harmonics : with ``check_even=True``, the largest even-harmonic content max |X_even| / max |X| left
        after a full-basis Newton from each point with its even harmonics perturbed (round-off size: the
        symmetric orbit is isolated in the full basis); NaN when not checked
    levels : the (N, H) computed when :func:`continuation` chose them (its default; empty when they were given)
    last_change : {"peak", "lower", "upper"}: the relative changes of the peak and of the primary folds between
        the last two ``levels`` (empty when the levels were given)
    levels_agree : the last two ``levels`` agreed by :data:`LEVEL_RTOL` (False: the levels ran out, the curve
        is the finest computed, not converged); None when the levels were given
    stability_points : "changes" (``floquet_max`` NaN where the multipliers were not computed, ``stable`` there
        inherited from the neighbouring checked points: :func:`continuation`) or "every"
    """

    gamma: np.ndarray
    midspan_amplitude: np.ndarray
    max_amplitude: np.ndarray
    stable: np.ndarray
    floquet_max: np.ndarray
    branch: np.ndarray
    is_fold: np.ndarray
    tangent_gamma: np.ndarray
    residual: np.ndarray
    midspan_harmonics: np.ndarray
    coefficients: np.ndarray
    folds: np.ndarray
    fold_amplitude: np.ndarray
    fold_branch: np.ndarray
    converged: bool
    messages: tuple
    notes: tuple
    params: BeltParameters
    gamma_span: tuple
    n_modes: int
    harmonics: int
    model: str
    viscous: str
    n_time: int
    n_seeds: int = 0
    basis: str = "full"
    even_harmonics: float = float("nan")
    slope: str = "w"
    linear_damping: float = 0.0
    timing: dict = field(default_factory=dict, repr=False, compare=False)
    levels: tuple = ()
    last_change: dict = field(default_factory=dict)
    levels_agree: bool | None = None
    stability_points: str = "every"

    amplitude_quantity = "midspan w: max_tau |w(1/2, tau)|"

    @property
    def problem(self) -> BeltProblem:
        """The :class:`~beltvib.model.problem.BeltProblem` this curve solves."""
        return BeltProblem(self.params, model=self.model, viscous=self.viscous, slope=self.slope,
                           linear_damping=self.linear_damping)

    @property
    def n_branches(self):
        return int(self.branch.max()) + 1 if self.branch.size else 0

    def segments(self, quantity: str = "midspan"):
        """Runs of constant stability along each branch, sharing their end points: a list of
        (gamma, value, stable) with value the midspan (``"midspan"``) or peak (``"peak"``) amplitude."""
        check_choice("quantity", quantity, ("midspan", "peak"))
        values = self.midspan_amplitude if quantity == "midspan" else self.max_amplitude
        out = []
        for b in range(self.n_branches):
            idx = np.flatnonzero(self.branch == b)
            start = 0
            for i in range(1, idx.size + 1):
                if i == idx.size or self.stable[idx[i]] != self.stable[idx[start]]:
                    stop = min(i + 1, idx.size)
                    sel = idx[start:stop]
                    out.append((self.gamma[sel], values[sel], bool(self.stable[idx[start]])))
                    start = i
        return out

    def to_csv(self, path_or_file):
        """One row per point (fixed float format, deterministic bytes); folds flagged in ``is_fold``."""
        p = self.params
        lo, hi = self.gamma_span
        cols = {"branch": self.branch, "gamma": self.gamma, "midspan_amplitude": self.midspan_amplitude,
                "max_amplitude": self.max_amplitude, "stable": self.stable, "floquet_max": self.floquet_max,
                "is_fold": self.is_fold, "tangent_gamma": self.tangent_gamma, "residual": self.residual}
        cols.update({f"midspan_H{h + 1}": self.midspan_harmonics[:, h] for h in range(self.harmonics)})
        # the header keeps its historical token complete= for the success flag (``converged``)
        head = (f"beltvib harmonic balance: model={self.model} viscous={self.viscous} n_modes={self.n_modes} "
                f"harmonics={self.harmonics} n_time={self.n_time} gamma_span=({lo!r}, {hi!r}) Ee={p.Ee!r} "
                f"Ev={p.Ev!r} e1={p.e1!r} r1={p.r1!r} forcing_convention={p.forcing_convention} "
                f"complete={int(self.converged)} folds={' '.join(_CSV_FORMAT % g for g in self.folds)}")
        conv = []
        if self.levels:
            conv = [f"levels {' '.join(f'({n}, {h})' for n, h in self.levels)} refined until two agree "
                    f"(rtol {LEVEL_RTOL:g}): {'agreed' if self.levels_agree else 'NOT converged'}; last change "
                    + " ".join(f"{k}={v:.3e}" for k, v in self.last_change.items())]
        write_csv(path_or_file, cols, float_format=_CSV_FORMAT, nonfinite="nan",
                  comments=[head, *conv, *self._stability_note(), *self.messages, *self.notes])

    def _stability_note(self):
        """The CSV comment of a sampled stability (empty for stability_points="every" or without stability)."""
        fm = np.asarray(self.floquet_max, dtype=float)
        if self.stability_points == "every" or not np.any(np.isnan(fm)) or np.all(np.isnan(fm)):
            return []                       # every point computed (an undamped belt), or none: the CSV as before
        return [f"floquet_max computed at {int(np.sum(~np.isnan(fm)))} of {fm.size} points (stability_points="
                "'changes'); nan: the stable flag inherited from the neighbouring computed points"]


# ---------------------------------------------------------------------------------------------- solvers
def _norm(bal):
    """Residual measure of the continuation: max |R| / max |F| (F the forcing at that speed)."""
    return lambda R, g: float(np.abs(R).max()) / bal.force_norm(g)


def _newton_fixed(bal, x, gamma, tol, max_iter):
    """Newton at fixed gamma with backtracking; returns (x, converged, iterations, scaled residual)."""
    return _cont.newton_iterate(bal.residual, x, gamma, tol, max_iter, _norm(bal))


def _block_scale(n_modes, floor, has_const=True):
    """Scale of the unknowns at a point, per harmonic block (X_0, (X_1c, X_1s), ..., all modes together):
    the norm of that block, floored at ``floor`` times the norm of x.  A small super-harmonic that
    changes quickly near its resonance is then resolved like the fundamental (and the corrector cannot
    jump to a nearby branch that differs mainly in that harmonic).  ``has_const``: the first block is X_0
    (the full basis); the odd basis has only (cos, sin) pairs."""
    k = 1 if has_const else 0

    def scale(x):                                 # np.linalg.norm's operations, without its per-call dispatch
        x = np.asarray(x, dtype=float)
        X = x.reshape(-1, n_modes)
        total = max(float(np.sqrt(x.dot(x))), 1e-14)
        P = X[k:].reshape(-1, 2 * n_modes)
        pairs = np.repeat(np.sqrt(np.add.reduce(P * P, axis=1)), 2)
        h = np.concatenate([[np.linalg.norm(X[0])], pairs]) if has_const else pairs
        return np.repeat(np.maximum(h, floor * total), n_modes)
    return scale


def _unit_tangent_gamma(scale, gamma_scale, t):
    """gamma-component of the unit tangent in the scaled coordinates, from an unscaled direction t."""
    u = np.empty(t.size)
    np.divide(t[:-1], scale, out=u[:-1])
    u[-1] = t[-1] / gamma_scale
    return float(u[-1] / np.sqrt(u.dot(u)))                    # np.linalg.norm of a real vector: sqrt(u . u)


@dataclass
class _Point:
    x: np.ndarray
    gamma: float
    t: np.ndarray            # tangent (unscaled direction: (dx, dgamma))
    fold: bool = False
    det: float = float("nan")    # sign of det dR/dX (recorded for stability_points="changes")


def _points(path):
    det = path.det_sign if path.det_sign is not None else np.full(path.g.size, np.nan)
    return [_Point(x, float(g), t, bool(f), float(d))
            for x, g, t, f, d in zip(path.x, path.g, path.tangent, path.is_fold, det)]


class _Opts:
    def __init__(self, **kw):
        self.__dict__.update(kw)


def _trace(bal, x0, g0, direction, opts, span):
    """Continue from a converged point towards increasing (+1) or decreasing (-1) gamma until the curve
    leaves ``span`` (:func:`beltvib.numerics.continuation.follow`).  Returns (Path, message or None)."""
    lo, hi = span
    o = opts.options
    path = _cont.follow(bal.residual, x0, g0, span, direction=direction, options=o,
                        scale=_block_scale(bal.N, o.block_floor, bal._has_const), norm=_norm(bal), g_bounds=(0.0, 1.0),
                        record_det=opts.record_det)
    if path.converged:
        return path, None
    g_last = path.g[-1] if path.g.size else g0
    if path.status == "ds_min":
        msg = (f"step size fell below ds_min = {o.ds_min:g} at gamma = {g_last:.6f} "
               f"(midspan amplitude {bal.amplitudes(path.x[-1])[0]:.4e}): corrector did not converge")
    elif path.status == "max_steps":
        msg = (f"max_steps = {o.max_steps} continuation steps exhausted at gamma = {g_last:.6f} "
               f"before the branch left the span [{lo:g}, {hi:g}]")
    else:
        msg = f"continuation stopped at gamma = {g_last:.6f}: " + "; ".join(path.messages)
    return path, msg


def _resonance_speeds(r1, span, n_modes, harmonics):
    """Speeds in ``span`` where h Omega = omega_k, h = 1..harmonics, k = 1..n_modes (closed form,
    :func:`beltvib.studies.analysis.resonance_speeds_in`)."""
    return resonance_speeds_in(r1, span, n_modes, harmonics)


def _seed_solution(bal, g, tol):
    """Newton at a seed speed from the linear response; if that fails, a homotopy in the forcing
    amplitude (1/64 ... 1, steps halved on failure).  Returns (x, residual) or (None, residual)."""
    x, ok, _, res = _newton_fixed(bal, bal.linear_solution(g), g, tol, 40)
    if ok:
        return x, res
    lam, step, x = 1.0 / 64.0, None, None
    try:
        bal.force_scale = lam
        x, ok, _, res = _newton_fixed(bal, bal.linear_solution(g), g, tol, 40)
        if not ok:
            return None, res
        step = lam
        for _ in range(64):
            if lam >= 1.0:
                return x, res
            new = min(1.0, lam + step)
            bal.force_scale = new
            x_try, ok, _, res = _newton_fixed(bal, x * (new / lam), g, tol, 20)
            if ok:
                x, lam, step = x_try, new, 2.0 * step
            else:
                step *= 0.25
                if step < 1e-6:
                    return None, res
        return None, res
    finally:
        bal.force_scale = 1.0


def _given_seeds(seed_states, span, harmonics, n_modes):
    """[(gamma, directions, coefficients (2H + 1, N))] from the pairs (gamma, coefficients of any level) of
    ``seed_states``: coefficients cut or padded with zeros to (harmonics, n_modes); ValueError otherwise."""
    allowed = ("a sequence of (gamma, coefficients) pairs, gamma inside gamma_span, coefficients of shape "
               "(2H' + 1, N'), H', N' >= 1")
    try:
        pairs = [(g, c) for g, c in seed_states]
    except (TypeError, ValueError):
        raise ValueError(f"seed_states = {seed_states!r} is not allowed; allowed: {allowed}") from None
    if not pairs:
        raise ValueError(f"seed_states = {seed_states!r} is not allowed; allowed: {allowed} (at least one)")
    out = []
    for g, c in pairs:
        g = float(check_gamma(g, "seed_states gamma")) if np.ndim(g) == 0 else None
        x = check_finite("seed_states coefficients", c, allowed)
        if g is None or not span[0] <= g <= span[1] or x.ndim != 2 or x.shape[0] % 2 == 0 or x.shape[0] < 3:
            raise ValueError(f"seed_states = {seed_states!r} is not allowed; allowed: {allowed}")
        X = np.zeros((2 * harmonics + 1, n_modes))
        h, n = min(x.shape[0], X.shape[0]), min(x.shape[1], n_modes)
        X[:h, :n] = x[:h, :n]
        out.append((g, (-1, +1), X))
    return out


_SIGNATURE_RATIO = 0.95   # the signature follows the multipliers within this factor of max |mu|


def _collision_signature(mu):
    """The order by argument of the multipliers in the closed upper half plane ranked by modulus (and their count):
    it changes where two multipliers pass each other in argument (a collision off the real axis: a Neimark-Sacker
    or combination instability) or a pair reaches the real axis (at -1: period doubling; at +1: a fold), and
    where two moduli swap (no loss of stability: a needless check only)."""
    a = np.abs(mu)
    keep = (mu.imag >= 0) & (a >= _SIGNATURE_RATIO * a.max())
    ang = np.angle(mu[keep])[np.argsort(-a[keep], kind="stable")]
    return tuple(np.argsort(ang, kind="stable").tolist())


def sampled_stability(fmax_of, branch, fold, sign_tg, det, threshold):
    """max |mu| where stability can change along traced branches, and the stability flags of all points.

    The rule of ``stability_points="changes"`` of :func:`continuation`.  Checked first: the first and the last point
    of each branch, every :data:`STABILITY_SAFEGUARD`-th point, the located folds, and both points of each step
    where the sign of the tangent's gamma-component (a fold) or of det dR/dX (a fold or a branch point) changes.
    Then, between consecutive checked points of a branch: where the flags or the multipliers' signatures differ,
    the middle point is checked (bisection, until the change lies between neighbours); where they agree but
    max |mu| at either end lies within :data:`STABILITY_NEAR` of the threshold, every point between; where the
    max |mu| nearer the threshold lies closer to it than :data:`STABILITY_STEP` times the change of max |mu|
    between them, the middle point (bisection: a point between may pass its ends by about the change across the
    gap, as where two multiplier pairs collide for one point and leave the ends with equal signatures).  The
    points between two checked points with one flag inherit it.

    Parameters
    ----------
    fmax_of : callable
        ``fmax_of(idx)`` -> (max |mu| at the points idx (k,), a list of k hashable signatures of their multipliers).
    branch : ndarray (n,) of int
        The branch of each point; a branch's points are consecutive.
    fold : ndarray (n,) of bool
        The located folds.
    sign_tg, det : ndarray (n,)
        The sign of the tangent's gamma-component and of det dR/dX at each point (NaN: unknown).
    threshold : float
        A point is stable where max |mu| <= threshold.

    Returns
    -------
    fmax : ndarray (n,)
        max |mu| at the checked points, NaN elsewhere.
    stable : ndarray (n,) of bool
        The stability flags of all points.
    """
    n = branch.size
    fmax = np.full(n, np.nan)
    sig = [None] * n
    done = np.zeros(n, bool)
    todo = fold.copy()
    starts = np.flatnonzero(np.r_[True, branch[1:] != branch[:-1]])
    ends = np.r_[starts[1:], n]
    for a, e in zip(starts, ends):
        todo[a:e:STABILITY_SAFEGUARD] = True
        todo[e - 1] = True
    # a sign that changes (or is unknown: NaN != NaN) between neighbours of one branch
    change = (branch[1:] == branch[:-1]) & ((sign_tg[1:] != sign_tg[:-1]) | (det[1:] != det[:-1]))
    todo[:-1] |= change
    todo[1:] |= change
    while True:
        idx = np.flatnonzero(todo & ~done)
        if idx.size == 0:
            break
        fmax[idx], s = fmax_of(idx)
        for k, v in zip(idx, s):
            sig[k] = v
        done[idx] = True
        todo[:] = False
        for a, e in zip(starts, ends):
            c = a + np.flatnonzero(done[a:e])
            for i, j in zip(c[:-1], c[1:]):
                if j - i < 2:
                    continue
                if (fmax[i] <= threshold) != (fmax[j] <= threshold) or sig[i] != sig[j]:
                    todo[(i + j) // 2] = True
                elif abs(fmax[i] - threshold) < STABILITY_NEAR or abs(fmax[j] - threshold) < STABILITY_NEAR:
                    todo[i + 1:j] = True
                elif (min(abs(fmax[i] - threshold), abs(fmax[j] - threshold))
                      < STABILITY_STEP * abs(fmax[i] - fmax[j])):
                    todo[(i + j) // 2] = True
    checked = fmax <= threshold
    stable = checked.copy()
    for a, e in zip(starts, ends):
        last = None
        for k in range(a, e):
            if done[k]:
                last = checked[k]
            else:
                stable[k] = last
    return fmax, stable


def _on_branch(x, g, branches, rel):
    """True if (x, g) lies (to ``rel``) on a traced branch (linear interpolation between its points)."""
    for pts in branches:
        for p, q in zip(pts[:-1], pts[1:]):
            if (p.gamma - g) * (q.gamma - g) <= 0 and p.gamma != q.gamma:
                w = (g - p.gamma) / (q.gamma - p.gamma)
                xi = p.x + w * (q.x - p.x)
                if np.linalg.norm(x - xi) <= rel * max(np.linalg.norm(x), 1e-300):
                    return True
    return False


def even_harmonic_content(system, xs, gammas, tol):
    """Largest even-harmonic content a full-basis Newton leaves from symmetric orbits perturbed off symmetry.

    From each orbit its even harmonics are perturbed by 1e-4 max |X| (a fixed pattern) and Newton is run on the
    full basis (0..H) of the same level: the result is round-off size if each symmetric orbit is isolated in the
    full basis (no symmetry-breaking branch through it).  The check of ``continuation(..., check_even=True)``.

    Parameters
    ----------
    system : HarmonicBalanceSystem
        The level (its model, H and AFT phases) and the basis of ``xs``.
    xs : sequence of ndarray (size,)
        The orbits' coefficients in the basis of ``system``.
    gammas : sequence of float
        Their speeds.
    tol : float
        Newton tolerance (max |R| / max |F|).

    Returns
    -------
    float
        max over the orbits of max |X_even| / max |X| after Newton; inf if Newton fails at one of them.
    """
    bal = system
    full = HarmonicBalanceSystem(bal.model, bal.H, bal.nt, "full")
    even_rows = np.flatnonzero(full._even_c)
    pattern = np.cos(1.0 + np.arange(even_rows.size * bal.N)).reshape(even_rows.size, bal.N)
    worst = 0.0
    for x, g in zip(xs, gammas):
        X = bal.to_full(x).copy()
        scale = float(np.max(np.abs(X)))
        X[even_rows] += 1e-4 * scale * pattern
        y, ok, _, _ = _newton_fixed(full, X.ravel(), g, tol, 30)
        Y = y.reshape(X.shape)
        worst = max(worst, float(np.max(np.abs(Y[even_rows]))) / scale if ok else float("inf"))
    return worst


# ---------------------------------------------------------------------------------------------- validation
def _check_common(n_modes, harmonics, n_time, tol):
    """The levels N, H, the AFT samples and the Newton tolerance of a harmonic-balance solver."""
    n_modes = check_mode_number(n_modes, name="n_modes")
    if n_modes > 256:
        raise ValueError(f"n_modes = {n_modes!r} is outside the allowed range 1 <= n_modes <= 256")
    harmonics = check_mode_number(harmonics, name="harmonics")
    if harmonics > 64:
        raise ValueError(f"harmonics = {harmonics!r} is outside the allowed range 1 <= harmonics <= 64")
    if n_time is None:
        n_time = 4 * harmonics + 2
    n_time = check_mode_number(n_time, name="n_time")
    if n_time < 4 * harmonics + 1:
        raise ValueError(f"n_time = {n_time!r} is outside the allowed range n_time >= 4 harmonics + 1 = "
                         f"{4 * harmonics + 1} (the cubic restoring force would alias into the balanced harmonics)")
    tol = float(check_positive("tol", tol))
    if tol >= 1e-3:
        raise ValueError(f"tol = {tol!r} is outside the allowed range 0 < tol < 1e-3")
    return n_modes, harmonics, n_time


def _level_summary(curve):
    """Peak (all branches) and the primary fold pair of a curve (:mod:`beltvib.numerics.readout`; stability inferred
    where the levels were computed without it)."""
    from ..numerics import readout

    pair = readout.fold_pair(curve)
    return {"peak": readout.peak(curve).value, "lower": pair.lower, "upper": pair.upper}


def _converged_continuation(problem, gamma_span, n_modes, harmonics, stability, options, **kw):
    """:func:`continuation` refined over :data:`LEVELS` (or over the missing one of N, H) until two agree."""
    import dataclasses
    import time

    from ..numerics import readout

    check_choice("stability", stability, STABILITY_METHODS + ("none",))
    on_failure = options.on_failure
    quiet = options.replace(on_failure="warn")
    if n_modes is None and harmonics is None:
        levels = LEVELS
    elif n_modes is None:
        levels = tuple((n, harmonics) for n, _ in LEVELS)
    else:
        levels = tuple((n_modes, h) for _, h in LEVELS)
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ContinuationWarning)
        ref = readout.converged_reference(
            lambda lv: continuation(problem, gamma_span, n_modes=lv[0], harmonics=lv[1], stability="none",
                                    options=quiet, **kw),
            levels, _level_summary, {q: LEVEL_RTOL for q in ("peak", "lower", "upper")})
    N, H = ref.level
    if stability != "none":
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", ContinuationWarning)
            curve = continuation(problem, gamma_span, n_modes=N, harmonics=H, stability=stability, options=quiet,
                                 **kw)
    else:
        curve = ref.value
    timing = dict(curve.timing, levels_s=time.perf_counter() - t0)
    curve = dataclasses.replace(curve, levels=ref.levels, last_change=dict(ref.last_change),
                                levels_agree=bool(ref.converged), timing=timing)
    if not curve.converged:
        text = "harmonic-balance continuation incomplete: " + "; ".join(curve.messages)
        if on_failure == "raise":
            raise ContinuationError(text, curve)
        warnings.warn(text, ContinuationWarning, stacklevel=3)
    return curve


# ---------------------------------------------------------------------------------------------- public API
def periodic_state(problem: BeltProblem | BeltParameters, gamma, n_modes: int = 8, harmonics: int = 3, *, x0=None,
                   n_time: int | None = None, tol: float = 1e-10, max_iter: int = 30, h_omega: float = 0.5,
                   floquet_tol: float = 1e-6, stability: str = "floquet", basis: str = "odd") -> PeriodicState:
    """Harmonic-balance periodic state of the Galerkin model at one speed (Newton, Floquet stability).

    Parameters
    ----------
    problem : BeltProblem or BeltParameters
        The belt and its model (:class:`beltvib.model.problem.BeltProblem`; bare parameters: the full model).
    gamma : float
        Transport speed, 0 < gamma < 1.
    n_modes, harmonics : int
        Sine modes N of the Galerkin model; harmonics H (0..H are balanced).
    x0 : array_like (2H + 1, N), optional
        Initial Fourier coefficients (full layout); default the linear response (r omitted).  In the odd
        basis its even harmonics are dropped.
    n_time : int, optional
        AFT phase samples, >= 4H + 1 (default 4H + 2, exact for the cubic force).
    tol : float
        Newton tolerance on max |R| / max |F|.
    max_iter : int
        Newton iterations.
    h_omega, floquet_tol : float
        RK4 step control h |lambda|_max <= h_omega of the monodromy; stable if max |mu| <= 1 + floquet_tol.
    stability : {"floquet", "hill", "none"}
        Floquet multipliers from the monodromy matrix of the variational equation integrated along the
        orbit (RK4, default) or from the harmonic-balance Jacobian (Hill's method); "none" skips them
        (``floquet_multipliers`` and ``floquet_max`` NaN, ``stable`` False).
    basis : {"odd", "full"}
        Balance the odd harmonics 1, 3, ..., <= H only (default: the forced orbit of this symmetric system, whose
        restoring force is odd) or all harmonics 0..H (a state that breaks the symmetry).

    Returns
    -------
    PeriodicState
        ``converged`` is False (and a :class:`ContinuationWarning` is emitted) if Newton failed.

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range).
    """
    problem = as_problem(problem)
    n_modes, harmonics, n_time = _check_common(n_modes, harmonics, n_time, tol)
    _cont.ContinuationOptions(h_omega=h_omega, floquet_tol=floquet_tol)     # their checks
    if np.ndim(gamma) != 0:
        raise ValueError(f"gamma = {gamma!r} is not allowed; allowed: a scalar 0 < gamma < 1")
    g = float(check_gamma(gamma))
    if g <= 0:
        raise ValueError(f"gamma = {gamma!r} is outside the allowed range 0 < gamma < 1 (forced belt)")
    max_iter = check_mode_number(max_iter, name="max_iter")
    check_choice("stability", stability, STABILITY_METHODS + ("none",))
    check_choice("basis", basis, BASES)
    bal = HarmonicBalanceSystem(GalerkinModel.from_problem(problem, g, n_modes), harmonics, n_time, basis)
    if x0 is None:
        x = bal.linear_solution(g)
    else:
        x = check_finite("x0", x0, f"finite Fourier coefficients of shape ({2 * harmonics + 1}, {n_modes})")
        if x.shape != (2 * harmonics + 1, n_modes):
            raise ValueError(f"x0 has shape {x.shape}; allowed: ({2 * harmonics + 1}, {n_modes})")
        x = bal.from_full(x)
    x, ok, its, res = _newton_fixed(bal, x, g, tol, max_iter)
    if not ok:
        warnings.warn(f"harmonic balance at gamma = {g:.6f}: Newton did not converge in {max_iter} iterations "
                      f"(residual {res:.3e} > tol = {tol:g})", ContinuationWarning, stacklevel=2)
    mid, peak, harm = bal.amplitudes(x)
    if stability == "none":   # no multipliers: floquet_max NaN, stable False (as continuation's "none")
        mu, fmax = np.full(2 * bal.model.n_modes, np.nan), float("nan")
    else:
        mu = bal.multipliers(x, g, stability, h_omega)
        fmax = float(np.max(np.abs(mu)))
    return PeriodicState(gamma=g, coefficients=bal.to_full(x), y0=bal.state(x, g),
                         midspan_amplitude=mid, max_amplitude=peak, midspan_harmonics=harm,
                         floquet_multipliers=mu, floquet_max=fmax, stable=bool(fmax <= 1.0 + floquet_tol),
                         residual=res, converged=bool(ok), iterations=its)


def continuation(problem: BeltProblem | BeltParameters, gamma_span=(0.1, 0.4), n_modes: int | None = None,
                 harmonics: int | None = None, *, options: _cont.ContinuationOptions | None = None,
                 stability: str = "floquet", stability_points: str = "changes", basis: str = "odd",
                 n_time: int | None = None, check_even: bool = False, seed_states=None) -> HarmonicBalanceCurve:
    """The whole response curve of the Galerkin model over a speed span: harmonic balance + continuation.

    Parameters
    ----------
    problem : BeltProblem or BeltParameters
        The belt and its model (:class:`beltvib.model.problem.BeltProblem`: parameters, stress model, viscous term,
        slope, linear damping); bare parameters stand for the full model of the paper's belt.
    gamma_span : (float, float)
        Speed span (lo, hi), 0 < lo < hi < 1.  Branches are followed until they leave it.
    n_modes : int, optional
        Sine modes N of the Galerkin model (:class:`beltvib.solvers.galerkin.GalerkinModel`).
    harmonics : int, optional
        Number H of harmonics (0..H are balanced).  Without ``n_modes`` and ``harmonics`` the result is
        converged: the levels :data:`LEVELS` are computed in order until two successive ones agree by
        :data:`LEVEL_RTOL` (relative changes of the peak and of both folds of the primary resonance,
        :mod:`beltvib.numerics.readout`); the finer one is returned, with ``levels`` and ``last_change`` recorded on the
        result.  With one of the two given, only the other is refined (N over 8, 12, 16, ...; H over the odd
        5, 7, 9, ...).  Explicit levels compute that one curve (faster, not converged).
    n_time : int, optional
        AFT phase samples per period, >= 4H + 1 (default 4H + 2).
    options : ContinuationOptions, optional
        Steps, tolerances (``tol``: Newton on max |R| / max |F|, 0 < tol < 1e-3), the speed scale ``g_scale``, the
        harmonic blocks' ``block_floor``, the monodromy's ``h_omega`` and ``floquet_tol``, and ``on_failure``
        (:class:`beltvib.numerics.continuation.ContinuationOptions`; default ``ContinuationOptions()``).  A
        branch that stops early: :class:`ContinuationWarning` and a partial result flagged ``converged = False``
        (``on_failure="warn"``), or :class:`ContinuationError` carrying that result (``"raise"``).
    stability : {"floquet", "hill", "none"}
        Floquet multipliers from the monodromy matrix integrated along each orbit (RK4, ``h_omega``,
        default) or from the harmonic-balance Jacobian (Hill's method; its verdict changes exactly at
        the folds of the truncation); "none" skips them (``floquet_max`` NaN, ``stable`` False: for
        convergence studies of the peak and folds, which do not need them).
    basis : {"odd", "full"}
        Balance the odd harmonics 1, 3, ..., <= H only (default; half the unknowns, the same curve: the even
        harmonics of the full basis stay zero to round-off) or all harmonics 0..H.
    check_even : bool
        Odd basis only: re-solve every point on the full basis from its even harmonics perturbed and report
        the even content left (``even_harmonics``); a symmetry-breaking bifurcation would show there.  Costs
        about one full-basis Newton per point.
    seed_states : sequence of (float, array_like), optional
        Start the branches from these states instead of the default seeds: pairs (gamma, coefficients), the
        coefficients in the full layout (2H' + 1, N') of any level (e.g. a state of a coarser curve), cut or padded
        with zeros to this level, then Newton at that speed; each converged seed is continued both ways until its
        branch leaves the span.  One branch of a curve at a finer level then costs one branch, not every branch
        the default seeds find (an undamped belt has one per super-harmonic resonance).  A seed on which Newton
        fails is skipped and listed in ``notes``.  Only with explicit ``n_modes`` and ``harmonics``.
    stability_points : {"changes", "every"}
        Compute the Floquet multipliers only where stability can change, the other points inheriting the flag of
        their computed neighbours (default; ``floquet_max`` NaN there), or at every point.  The points computed: the
        ends of each branch, every :data:`STABILITY_SAFEGUARD`-th point, the folds, both sides of a sign change of
        the tangent's gamma-component or of det dR/dX, and by bisection where two computed neighbours disagree or
        lie within :data:`STABILITY_NEAR` of the threshold or closer to it than :data:`STABILITY_STEP` times the
        change of max |mu| between them; an undamped belt computes every point.

    Returns
    -------
    HarmonicBalanceCurve
        Partial (``converged = False``, the reasons in ``messages``) if a branch stopped early.

    Raises
    ------
    ValueError
        If an input is outside its allowed range (the message names it, its value and the range), or
        ``seed_states`` is given without both ``n_modes`` and ``harmonics``.
    ContinuationError
        With ``options.on_failure="raise"``, if a branch stops early; the partial result is its ``.result``.

    Examples
    --------
    >>> from beltvib import BeltParameters
    >>> from beltvib.solvers.harmonic_balance import continuation
    >>> curve = continuation(BeltParameters(Ee=400.0, Ev=25.0), (0.15, 0.3), n_modes=4, harmonics=1)
    >>> curve.converged, len(curve.folds)
    (True, 2)

    Converged in (N, H) (``curve.levels`` and ``curve.last_change`` say how):

    >>> curve = continuation(BeltParameters(Ee=400.0, Ev=25.0), (0.15, 0.3))   # doctest: +SKIP
    """
    import time

    if seed_states is not None and (n_modes is None or harmonics is None):
        raise ValueError("seed_states is not allowed without n_modes and harmonics; allowed: seed_states with "
                         "an explicit level (a seed belongs to one branch of one level: refine level by level, each "
                         "seeded by the previous level's state)")
    problem = as_problem(problem)
    o = _cont.check_continuation_options(options)
    if n_modes is None or harmonics is None:
        return _converged_continuation(problem, gamma_span, n_modes, harmonics, stability=stability, options=o,
                                       n_time=n_time, basis=basis, check_even=check_even,
                                       stability_points=stability_points)
    t_start = time.perf_counter()
    params = problem.params
    n_modes, harmonics, n_time = _check_common(n_modes, harmonics, n_time, o.tol)
    tol, h_omega, floquet_tol, on_failure = o.tol, o.h_omega, o.floquet_tol, o.on_failure
    lo, hi = check_speed_span(gamma_span)
    check_choice("stability", stability, STABILITY_METHODS + ("none",))
    check_choice("stability_points", stability_points, STABILITY_POINTS)
    check_choice("basis", basis, BASES)
    if not isinstance(check_even, (bool, np.bool_)):
        raise ValueError(f"check_even = {check_even!r} is not allowed; allowed: True or False")
    # an undamped belt is only neutrally stable: its flags change at every collision of multipliers on the unit
    # circle, which no cheap indicator sees (one-point stable intervals inside unstable ones): every point
    undamped = problem.undamped
    opts = _Opts(options=o, record_det=stability != "none" and stability_points == "changes" and not undamped)

    bal = HarmonicBalanceSystem(GalerkinModel.from_problem(problem, lo, n_modes), harmonics, n_time, basis)

    # seeds: the span ends and midway between consecutive linear (primary and super-harmonic) resonances
    if seed_states is None:
        res_speeds = _resonance_speeds(params.r1, (lo, hi), n_modes, harmonics)
        middle = [(0.5 * (a + b), (-1, +1), None) for a, b in zip(res_speeds[:-1], res_speeds[1:])]
        seeds = [(lo, (+1,), None)] + middle + [(hi, (-1,), None)]
    else:
        seeds = _given_seeds(seed_states, (lo, hi), harmonics, n_modes)
    branches, messages, notes = [], [], []
    for g0, directions, given in seeds:
        if given is None:
            x0, res = _seed_solution(bal, g0, tol)
        else:
            x0, ok, _, res = _newton_fixed(bal, bal.from_full(given), g0, tol, 40)
            x0 = x0 if ok else None
        if x0 is None:
            notes.append(f"seed at gamma = {g0:.6f}: no periodic state found from the "
                         + ("linear response or by the forcing homotopy" if given is None else "given state")
                         + f" (residual {res:.3e} > tol = {tol:g}); seed skipped")
            continue
        if _on_branch(x0, g0, branches, 0.05):
            continue
        parts = []
        for d in directions:
            path, msg = _trace(bal, x0, g0, d, opts, (lo, hi))
            if msg is not None:
                messages.append(msg)
            parts.append(_points(path))
        if len(parts) == 2:        # join: reverse the decreasing-gamma part, drop the duplicated seed
            down = parts[0][::-1]
            for p in down:
                p.t = -p.t
            pts = down[:-1] + parts[1]
        else:
            pts = parts[0]
        branches.append(pts)
    t_cont = time.perf_counter() - t_start

    # outputs: amplitudes at every point, Floquet multipliers at every point or where stability can change
    rows = []
    block_scale = _block_scale(bal.N, o.block_floor, bal._has_const)
    all_x = [p.x for pts in branches for p in pts]
    all_g = [p.gamma for pts in branches for p in pts]
    amps = bal.amplitudes_many(np.stack(all_x)) if all_x else None
    i = -1
    for b, pts in enumerate(branches):
        for p in pts:
            i += 1
            mid, peak, harm = float(amps[0][i]), float(amps[1][i]), amps[2][i]
            # (Hill's method on the full basis took R with its Jacobian: the same bytes as before)
            R = (bal.residual(p.x, p.gamma)[0] if stability == "hill" and basis == "full" else
                 bal.residual(p.x, p.gamma, jacobian=False))
            res = float(np.max(np.abs(R))) / bal.force_norm(p.gamma)
            tg = _unit_tangent_gamma(block_scale(p.x), o.g_scale, p.t)
            rows.append((b, p.gamma, mid, peak, float("nan"), bool(p.fold), tg, res, harm, p.x))
    stable_all = None
    if stability != "none" and all_x:
        X, G = np.stack(all_x), np.array(all_g)

        def multipliers_of(idx):
            """The multipliers (len(idx), 2N) at the points idx: the monodromies batched (the same numbers as point
            by point), or Hill's method point by point (on the full basis with the Jacobian of the balance)."""
            if stability == "floquet":
                return bal.floquet_multipliers_many(X[idx], G[idx], h_omega)
            out = []
            for j in idx:
                J = bal.residual(X[j], G[j])[1] if basis == "full" else None
                out.append(bal.multipliers(X[j], G[j], stability, h_omega, J))
            return np.array(out).reshape(len(idx), -1)

        def fmax_of(idx):
            mu = multipliers_of(idx)
            return np.max(np.abs(mu), axis=1), [_collision_signature(m) for m in mu]

        if stability_points == "every" or undamped:
            fmax_all = np.max(np.abs(multipliers_of(np.arange(G.size))), axis=1)
        else:
            sign_tg = np.sign([r[6] for r in rows])
            det = np.array([p.det for pts in branches for p in pts])
            fmax_all, stable_all = sampled_stability(fmax_of, np.array([r[0] for r in rows]),
                                                 np.array([r[5] for r in rows]), sign_tg, det, 1.0 + floquet_tol)
        rows = [r[:4] + (float(f),) + r[5:] for r, f in zip(rows, fmax_all)]
    n = len(rows)
    H = harmonics
    gam = np.array([r[1] for r in rows]) if n else np.empty(0)
    mid = np.array([r[2] for r in rows]) if n else np.empty(0)
    fold_mask = np.array([r[5] for r in rows], dtype=bool) if n else np.empty(0, bool)
    fmax = np.array([r[4] for r in rows]) if n else np.empty(0)
    stable = fmax <= 1.0 + floquet_tol if stability == "none" or not n or stable_all is None else stable_all
    br = np.array([r[0] for r in rows], dtype=int) if n else np.empty(0, int)
    if not branches:
        messages.append("no seed converged: " + "; ".join(notes))
    complete = not messages
    if messages:
        text = "harmonic-balance continuation incomplete: " + "; ".join(messages)
    result = HarmonicBalanceCurve(
        gamma=gam, midspan_amplitude=mid, max_amplitude=np.array([r[3] for r in rows]) if n else np.empty(0),
        stable=stable, floquet_max=fmax, branch=br, is_fold=fold_mask, stability_points=stability_points,
        tangent_gamma=np.array([r[6] for r in rows]) if n else np.empty(0),
        residual=np.array([r[7] for r in rows]) if n else np.empty(0),
        midspan_harmonics=np.stack([r[8] for r in rows]) if n else np.empty((0, H)),
        coefficients=bal.to_full(np.stack([r[9] for r in rows])) if n else
        np.empty((0, 2 * H + 1, n_modes)),
        folds=gam[fold_mask], fold_amplitude=mid[fold_mask], fold_branch=br[fold_mask], converged=complete,
        messages=tuple(messages), notes=tuple(notes), params=params, gamma_span=(lo, hi), n_modes=n_modes, harmonics=H,
        model=problem.model, viscous=problem.viscous, n_time=n_time, n_seeds=len(seeds), basis=basis,
        slope=problem.slope, linear_damping=problem.linear_damping,
        even_harmonics=even_harmonic_content(bal, all_x, [p.gamma for pts in branches for p in pts], tol)
        if check_even and basis == "odd" and all_x else float("nan"),
        timing={"continuation_s": t_cont, "total_s": time.perf_counter() - t_start})
    if messages:
        if on_failure == "raise":
            raise ContinuationError(text, result)
        warnings.warn(text, ContinuationWarning, stacklevel=2)
    return result
