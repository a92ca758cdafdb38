"""Pseudo-arclength continuation of R(x, g) = 0 in a scalar parameter g, with fold location.

General: nothing here knows about belts.  The caller supplies ``residual(x, g) -> (R, dR/dx, dR/dg)``
with x a real vector of size n, R of size n, and g a scalar.  Used by :mod:`beltvib.solvers.harmonic_balance`
(x = Fourier coefficients, g = gamma) and meant for the multi-mode slow flow as well.

Method (Seydel, *Practical Bifurcation and Stability Analysis*, Springer 2010, ch. 4)
------------------------------------------------------------------------------------
Scaled coordinates y = (x / s_x, g / s_g): ``scale(x) -> s_x`` (n,) is re-evaluated at every accepted
point (default: ones) and ``g_scale`` is s_g (default 1).  A caller whose unknowns have very different
sizes (harmonic blocks, say) measures each block relative to its own size.

* Tangent t from [dR/dy; t_k^T] t = [0; 1], normalised and oriented along the previous tangent.
* Euler predictor y_k + ds t (or, with ``predictor="quadratic"``, plus the last step's curvature), Newton corrector
  on R = 0 and t . (y - y_k) = ds.
* Step control: a step is rejected and ds halved when the corrector needs more than ``max_newton``
  iterations or fails, or when the tangent turns by more than ``max_angle`` (rad); after an easy step
  (<= 2 iterations) ds grows by 1.5 up to ``ds_max``, after a hard one (>= max_newton - 1) it halves.
* Folds: where the g-component of the tangent changes sign; each is refined by a secant iteration in
  the arclength (until |t_g| < ``fold_tol``) and inserted into the path, flagged in ``is_fold``.
* The path ends when it leaves ``g_span`` (its last point is corrected onto the span boundary) or
  returns to its start (a closed curve).  It fails, without raising, when ds falls below ``ds_min`` or
  ``max_steps`` are used up: ``converged`` is False and ``messages`` says why and where.

``norm(R, g) -> float`` is the residual measure compared with ``tol`` (default max |R|); a caller
whose residual has a natural size (a forcing amplitude) divides by it there.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..model.parameters import options_or_default
from .monodromy import check_h_omega

__all__ = ["follow", "newton", "newton_iterate", "Path", "STATUSES", "ContinuationOptions", "FAILURE_MODES",
           "check_continuation_options", "PREDICTORS"]

#: ``Path.status``: left the span, closed on itself, stopped by the callback, step below ds_min,
#: max_steps used up, start point not converged, a singular linear system.
STATUSES = ("left_span", "closed", "callback", "ds_min", "max_steps", "start", "singular")


@dataclass(frozen=True)
class Path:
    """A continued solution curve, points in arclength order.

    Attributes
    ----------
    x : (m, n) states
    g : (m,) parameter values
    is_fold : (m,) bool, the point is a located fold (t_g = 0)
    tangent : (m, n + 1) unit tangent at each point, unscaled direction (dx, dg) (not normalised in
        the unscaled coordinates; only its direction and the sign of its last entry mean something)
    converged : bool, the path ended regularly (left the span, closed, or stopped by the callback)
    messages : tuple of str, why it stopped early (empty when converged)
    status : one of :data:`STATUSES`
    n_steps : continuation steps taken
    det_sign : (m,) sign of det dR/dx at each point (``record_det=True``; NaN otherwise): it changes where a
        real eigenvalue of dR/dx crosses zero (folds, branch points)
    """

    x: np.ndarray
    g: np.ndarray
    is_fold: np.ndarray
    tangent: np.ndarray
    converged: bool
    messages: tuple
    status: str = "left_span"
    n_steps: int = 0
    det_sign: np.ndarray | None = None

    @property
    def folds(self):
        """(g, x) of the located folds, in the order met."""
        return self.g[self.is_fold], self.x[self.is_fold]


def _max_abs(R, g):
    return float(np.max(np.abs(R))) if np.size(R) else 0.0


try:    # numpy's own LAPACK solver (np.linalg.solve without its per-call checks): the same routine, the same bits
    from numpy.linalg import _umath_linalg

    _SOLVE1 = _umath_linalg.solve1
    _SLOGDET = _umath_linalg.slogdet
except (ImportError, AttributeError):   # pragma: no cover - another numpy layout
    _SOLVE1 = _SLOGDET = None


def _solve(A, b, quiet=False):
    """``np.linalg.solve(A, b)`` for a real square A and a vector b, with the same result bit for bit and the same
    LinAlgError on a singular A, at a fraction of its call overhead (the continuation's systems are small);
    ``quiet``: the caller already ignores floating-point errors (``np.errstate``)."""
    if _SOLVE1 is not None:
        if quiet:
            r = _SOLVE1(A, b, signature="dd->d")
        else:
            with np.errstate(all="ignore"):
                r = _SOLVE1(A, b, signature="dd->d")
        if math.isfinite(r.dot(r)):
            return r
    return np.linalg.solve(A, b)       # a singular A (LinAlgError), non-finite input, or no fast path


def _sign_det(J):
    """The sign of det J, ``np.linalg.slogdet(J)[0]`` of a real square J as a float (the same LAPACK routine,
    without its per-call checks)."""
    if _SLOGDET is not None and J.dtype == np.float64:
        return float(_SLOGDET(J, signature="d->dd")[0])
    return float(np.linalg.slogdet(J)[0])


def _norm2(v):
    """The Euclidean norm of a real vector, as ``np.linalg.norm`` computes it (sqrt of v . v)."""
    return math.sqrt(v.dot(v))


def _sign(v):
    """``np.sign`` of a float, as a float (NaN for NaN)."""
    return 1.0 if v > 0 else -1.0 if v < 0 else 0.0 if v == 0 else math.nan


def newton_iterate(residual, x, g, tol, max_iter, norm):
    """Newton at fixed g with backtracking (up to 8 halvings of the step), without input checks.

    The iteration of :func:`newton` for callers that have validated their inputs once (a solver's inner loop).

    Parameters
    ----------
    residual : callable (x, g) -> (R (n,), dR/dx (n, n), dR/dg (n,))
    x : ndarray (n,)
        Initial guess (float).
    g : float
        The parameter.
    tol : float
        Convergence when ``norm(R, g) < tol``.
    max_iter : int
        Newton iterations.
    norm : callable (R, g) -> float
        Residual measure.

    Returns
    -------
    (x, converged, iterations, residual)
        Never raises on non-convergence: ``converged`` is False and x the last iterate.
    """
    R, J, _ = residual(x, g)
    res = norm(R, g)
    for it in range(1, max_iter + 1):
        if res < tol:
            return x, True, it - 1, res
        try:
            dx = np.linalg.solve(J, -R)
        except np.linalg.LinAlgError:
            return x, False, it, res
        lam = 1.0
        for _ in range(8):
            x_try = x + lam * dx
            with np.errstate(all="ignore"):
                R_try, J_try, _ = residual(x_try, g)
            res_try = norm(R_try, g)
            if np.isfinite(res_try) and res_try < res:
                break
            lam *= 0.5
        else:
            return x, False, it, res
        x, R, J, res = x_try, R_try, J_try, res_try
    return x, res < tol, max_iter, res


def newton(residual, x0, g, tol=1e-10, max_iter=30, *, norm=None):
    """Solve R(x, g) = 0 at fixed g by Newton with backtracking.

    Parameters
    ----------
    residual : callable (x, g) -> (R (n,), dR/dx (n, n), dR/dg (n,))
    x0 : array_like (n,)
        Initial guess.
    g : float
        The parameter.
    tol : float
        Convergence when ``norm(R, g) < tol`` (default norm: max |R|).
    max_iter : int
        Newton iterations.

    Returns
    -------
    (x, converged, n_iter)
        Never raises on non-convergence: ``converged`` is False and x the last iterate.
    """
    x0 = _check_x(x0)
    g = _check_scalar("g", g)
    tol = _check_positive("tol", tol)
    max_iter = _check_count("max_iter", max_iter)
    x, ok, its, _ = newton_iterate(residual, x0, g, tol, max_iter, norm or _max_abs)
    return x, bool(ok), its


# ---------------------------------------------------------------------------------------------- internals
# The loop below is written for small systems (the slow flows have 2 to 6 unknowns), where numpy's per-call overhead,
# not arithmetic, is the cost: buffers are reused, scalars stay Python floats, and every floating-point operation is
# the one of the plain form (x / s_x, the norm as sqrt(t . t), the same LAPACK solver), so that the sequence of
# points does not depend on these economies.
class _Frame:
    """Scaled coordinates y = (x / sx, g / sg) at one point; ``sxg`` = (sx, sg)."""

    def __init__(self, sx, sg):
        self.sx = sx
        self.sg = sg
        self.sxg = np.empty(sx.size + 1)
        self.sxg[:-1] = sx
        self.sxg[-1] = sg

    def to_y(self, x, g):
        y = np.empty(x.size + 1)
        np.divide(x, self.sx, out=y[:-1])
        y[-1] = g / self.sg
        return y

    def from_y(self, y):
        return y[:-1] * self.sx, float(y[-1]) * self.sg

    def tangent(self, t_unscaled):
        """Unit tangent in scaled coordinates of the unscaled direction (dx, dg) (an (n + 1,) array)."""
        t = t_unscaled / self.sxg
        return t / _norm2(t)

    def unscaled(self, t):
        return t * self.sxg


class _Problem:
    def __init__(self, residual, scale, g_scale, norm, tol, max_newton, g_bounds, n, record_det=False):
        self.record_det = record_det
        self.last_sign = float("nan")          # sign of det dR/dx at the last tangent (record_det)
        self.residual = residual
        self.scale = scale
        self.g_scale = g_scale
        self.norm = norm
        self.tol = tol
        self.max_newton = max_newton
        self.g_bounds = g_bounds
        self.n = n
        # the bordered matrix [[J s_x, Rg s_g], [row]] and the right-hand side, refilled for every solve
        self._A = np.empty((n + 1, n + 1))
        self._AJ, self._Ag, self._Arow = self._A[:n, :n], self._A[:n, n], self._A[n]
        self._rhs = np.empty(n + 1)
        self._rhs_R = self._rhs[:n]
        self._e = np.zeros(n + 1)
        self._e[n] = 1.0

    def frame(self, x):
        sx = np.ones(x.size) if self.scale is None else np.asarray(self.scale(x), dtype=float)
        return _Frame(sx, self.g_scale)

    def _bordered(self, J, Rg, frame, row):
        np.multiply(J, frame.sx, out=self._AJ)
        np.multiply(Rg, frame.sg, out=self._Ag)
        self._Arow[...] = row
        return self._A

    def tangent(self, x, g, frame, orient):
        """Unit tangent in scaled coordinates, oriented along ``orient`` (unscaled (dx, dg) direction, (n + 1,))."""
        _, J, Rg = self.residual(x, g)
        if self.record_det:
            self.last_sign = _sign_det(J)
        o = frame.tangent(orient)
        t = _solve(self._bordered(J, Rg, frame, o), self._e)
        t /= _norm2(t)
        return t if t @ o >= 0 else -t

    def corrector(self, y_pred, t, y_base, ds, frame, max_iter):
        """Newton on R = 0 and t . (y - y_base) = ds from y_pred; (x, g, ok, iterations)."""
        lo, hi = self.g_bounds
        residual, norm, tol, rhs, rhs_R = self.residual, self.norm, self.tol, self._rhs, self._rhs_R
        y = y_pred
        with np.errstate(all="ignore"):
            for it in range(1, max_iter + 1):
                x, g = frame.from_y(y)
                if not (lo < g < hi):
                    return x, g, False, it
                R, J, Rg = residual(x, g)
                res = norm(R, g)
                if not math.isfinite(res):
                    return x, g, False, it
                if res < tol:
                    return x, g, True, it - 1
                A = self._bordered(J, Rg, frame, t)
                rhs_R[...] = R
                rhs[-1] = t @ (y - y_base) - ds
                np.negative(rhs, out=rhs)
                try:
                    y = y + _solve(A, rhs, quiet=True)
                except np.linalg.LinAlgError:
                    return x, g, False, it
            x, g = frame.from_y(y)
            if not (lo < g < hi):
                return x, g, False, max_iter
            res = norm(residual(x, g)[0], g)
        return x, g, bool(res < tol), max_iter


def _locate_fold(prob, cur_x, cur_g, cur_t, ds, frame, fold_tol, fold_iterations):
    """Secant iteration in the arclength s in (0, ds) for the zero of the g-component of the tangent."""
    t = frame.tangent(cur_t)
    y = frame.to_y(cur_x, cur_g)

    def at(s):
        x, g, ok, _ = prob.corrector(y + s * t, t, y, s, frame, prob.max_newton)
        if not ok:
            return None
        return x, g, prob.tangent(x, g, frame, cur_t), prob.last_sign

    a, fa = 0.0, t[-1]
    rb = at(ds)
    if rb is None:
        return None
    b, fb = ds, rb[2][-1]
    best = rb
    for _ in range(fold_iterations):
        if fb == fa:
            break
        s = b - fb * (b - a) / (fb - fa)
        if not (0.0 < s < ds):
            s = 0.5 * (a + b)
        r = at(s)
        if r is None:
            return None
        fs = r[2][-1]
        best = r
        if abs(fs) < fold_tol:
            break
        if np.sign(fs) == np.sign(fa):
            a, fa = s, fs
        else:
            b, fb = s, fs
    x, g, tn, sign = best
    return x, g, frame.unscaled(tn), sign


def _trace(prob, x0, g0, direction, span, ds, ds_min, ds_max, max_steps, max_angle, locate_folds,
           fold_tol, fold_iterations, callback, quadratic=False):
    """The continuation loop; returns (points [(x, g, t, fold)], status, message or None, steps)."""
    lo, hi = span
    cos_max = float(np.cos(max_angle))
    frame = prob.frame(x0)
    _, J, Rg = prob.residual(x0, g0)
    dxdg = np.linalg.solve(J, -Rg)
    orient = np.empty(x0.size + 1)
    orient[:-1] = direction * dxdg
    orient[-1] = float(direction)
    t = prob.tangent(x0, g0, frame, orient)
    pts = [(x0, g0, frame.unscaled(t), False, prob.last_sign)]
    y_start = f0 = y0 = None
    last = None                                 # (unscaled tangent, ds) at the start of the last accepted step
    for step in range(max_steps):
        cx, cg, ct = pts[-1][:3]
        frame = prob.frame(cx)
        t = frame.tangent(ct)
        y = frame.to_y(cx, cg)
        bend = None if last is None else (t - frame.tangent(last[0])) / last[1]   # d t / ds over the last step
        while True:
            y_pred = y + ds * t if bend is None else y + ds * t + (0.5 * ds * ds) * bend
            x, g, ok, its = prob.corrector(y_pred, t, y, ds, frame, prob.max_newton)
            if ok:
                t_new = prob.tangent(x, g, frame, frame.unscaled(t))
                if t_new @ t >= cos_max or ds <= ds_min:
                    break
            ds *= 0.5
            if ds < ds_min:
                return pts, "ds_min", (f"step size fell below ds_min = {ds_min:g} at g = {cg:.6f}: "
                                       "corrector did not converge"), step
        new = (x, g, frame.unscaled(t_new), False, prob.last_sign)
        if quadratic:
            last = (ct, ds)
        if not lo <= g <= hi:                   # left the span: end exactly on the boundary
            g_end = hi if g > hi else lo
            w = (g_end - cg) / (g - cg)
            xe, okk, _, _ = newton_iterate(prob.residual, cx + w * (x - cx), g_end, prob.tol, prob.max_newton + 4,
                                           prob.norm)
            if okk:
                fe = prob.frame(xe)
                te = prob.tangent(xe, g_end, fe, new[2])
                pts.append((xe, g_end, fe.unscaled(te), False, prob.last_sign))
            return pts, "left_span", None, step + 1
        tg, cg_t = float(new[2][-1]), float(ct[-1])
        if locate_folds and _sign(tg) != _sign(cg_t) and cg_t != 0:
            fp = _locate_fold(prob, cx, cg, ct, ds, frame, fold_tol, fold_iterations)
            if fp is not None:
                pts.append((fp[0], fp[1], fp[2], True, fp[3]))
        pts.append(new)
        if callback is not None and callback(x, g):
            return pts, "callback", None, step + 1
        # a closed curve returns to its start
        if y_start is None:
            y_start = (pts[0][0], pts[0][1])
        elif len(pts) > 8:
            if f0 is None:                      # the start point's frame and scaled coordinates, once
                f0 = prob.frame(pts[0][0])
                y0 = f0.to_y(*y_start)
            # the norm >= its g-component (to rounding): only a point that close in g can have returned
            if abs(g / f0.sg - float(y0[-1])) <= 0.5 * ds * (1.0 + 1e-12) and _norm2(f0.to_y(x, g) - y0) < 0.5 * ds:
                return pts, "closed", None, step + 1
        if its <= 2:
            ds = min(1.5 * ds, ds_max)
        elif its >= prob.max_newton - 1:
            ds = max(0.5 * ds, ds_min)
    return pts, "max_steps", (f"max_steps = {max_steps} continuation steps exhausted at g = {pts[-1][1]:.6f} "
                              f"before the path left the span [{lo:g}, {hi:g}]"), max_steps


# ---------------------------------------------------------------------------------------------- checks
#: What a solver does with a branch that stops early: warn and return the partial result, or raise.
FAILURE_MODES = ("warn", "raise")
#: ``ContinuationOptions.predictor``: the tangent step, or the tangent step with the last step's curvature.
PREDICTORS = ("euler", "quadratic")


@dataclass(frozen=True)
class ContinuationOptions:
    """How a solution curve is followed: steps, tolerances, fold location, stability control (frozen, validated).

    One object for :func:`follow` and for the solvers built on it
    (:func:`beltvib.solvers.harmonic_balance.continuation`); change a field with :meth:`replace`, e.g.
    ``ContinuationOptions().replace(ds_max=0.05)``.  The defaults are those of the harmonic balance.

    Parameters
    ----------
    ds, ds_min, ds_max : float
        Initial, smallest and largest pseudo-arclength step in the scaled coordinates (x / scale(x), g / g_scale),
        ds_min <= ds <= ds_max.  Where the curve turns, the steps are limited by ``max_angle`` (and the corrector);
        ``ds_max`` bounds them on the straight parts.
    max_steps : int
        Continuation steps (per branch direction).
    tol : float
        Convergence of Newton and corrector: ``norm(R, g) < tol`` (the harmonic balance: max |R| / max |F|).
    max_newton : int
        Corrector iterations before a step is rejected.
    max_angle : float
        Largest turn (rad) of the tangent in one step, 0 < max_angle < pi/2.
    g_scale : float
        Scale of the parameter g (the speed gamma): a relative change of the state of 1 weighs as much as a change
        of g by ``g_scale``.
    locate_folds : bool
        Refine and insert the folds (sign changes of t_g) to |t_g| < ``fold_tol``.
    fold_tol : float
        Tolerance on the g-component of the unit tangent at a located fold.
    fold_iterations : int
        Secant iterations per fold.
    start_newton : int
        Newton iterations for the start point.
    block_floor : float
        Harmonic balance: each harmonic is measured relative to its own size, floored at ``block_floor`` times the
        size of the whole state, so that a small harmonic that changes quickly near its own resonance is resolved.
    h_omega : float
        Stability along the curve: RK4 step control h |lambda|_max <= h_omega of the monodromy, 0 < h_omega <= 2.
    floquet_tol : float
        Stability along the curve: stable if max |mu| <= 1 + floquet_tol.
    predictor : {"euler", "quadratic"}
        The corrector's first guess: the tangent step y_k + ds t_k ("euler"), or with the curvature of the last step
        added, y_k + ds t_k + ds^2 / (2 ds_(k-1)) (t_k - t_(k-1)) ("quadratic": on a curve sampled finely, the corrector
        then converges in fewer iterations; the points are the same to the corrector's tolerance, ``t . (y - y_k) =
        ds`` fixes each).
    on_failure : {"warn", "raise"}
        A solver's branch that stops early: a warning and a partial result flagged ``converged = False``, or an
        exception carrying that result (:func:`follow` itself never raises for it).

    Raises
    ------
    ValueError
        If a field is outside its allowed range (the message names it, its value and the range).
    """

    ds: float = 0.01
    ds_min: float = 1e-7
    ds_max: float = 0.3
    max_steps: int = 2000
    tol: float = 1e-10
    max_newton: int = 6
    max_angle: float = 0.25
    g_scale: float = 0.1
    locate_folds: bool = True
    fold_tol: float = 1e-7
    fold_iterations: int = 12
    start_newton: int = 40
    block_floor: float = 1e-2
    h_omega: float = 0.5
    floquet_tol: float = 1e-6
    on_failure: str = "warn"
    predictor: str = "euler"

    def __post_init__(self):
        for name in ("ds", "ds_min", "ds_max", "tol", "max_angle", "g_scale", "fold_tol", "block_floor",
                     "floquet_tol"):
            object.__setattr__(self, name, _check_positive(name, getattr(self, name)))
        for name in ("max_steps", "max_newton", "fold_iterations", "start_newton"):
            object.__setattr__(self, name, _check_count(name, getattr(self, name)))
        if not self.ds_min <= self.ds <= self.ds_max:
            raise ValueError(f"ds = {self.ds!r} is not allowed; allowed: ds_min = {self.ds_min!r} <= ds <= "
                             f"ds_max = {self.ds_max!r}")
        if self.max_angle >= np.pi / 2:
            raise ValueError(f"max_angle = {self.max_angle!r} is outside the allowed range 0 < max_angle < pi/2")
        object.__setattr__(self, "h_omega", check_h_omega(self.h_omega))
        if not isinstance(self.locate_folds, (bool, np.bool_)):
            raise ValueError(f"locate_folds = {self.locate_folds!r} is not allowed; allowed: True or False")
        object.__setattr__(self, "locate_folds", bool(self.locate_folds))
        if not isinstance(self.on_failure, str) or self.on_failure not in FAILURE_MODES:
            raise ValueError(f"on_failure = {self.on_failure!r} is not allowed; allowed: one of {FAILURE_MODES}")
        if not isinstance(self.predictor, str) or self.predictor not in PREDICTORS:
            raise ValueError(f"predictor = {self.predictor!r} is not allowed; allowed: one of {PREDICTORS}")

    def replace(self, **changes) -> "ContinuationOptions":
        """A copy with the given fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


def check_continuation_options(options, name: str = "options") -> ContinuationOptions:
    """``options`` if it is a :class:`ContinuationOptions`, the defaults for None; else ValueError naming it."""
    return options_or_default(options, ContinuationOptions, name)


def _check_x(x0):
    try:
        x = np.array(x0, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"x0 = {x0!r} is not allowed; allowed: a real vector") from None
    if x.size == 0 or not np.all(np.isfinite(x)):
        raise ValueError(f"x0 = {x0!r} is not allowed; allowed: a non-empty finite real vector")
    return x


def _check_scalar(name, value):
    if np.ndim(value) != 0 or isinstance(value, (bool, np.bool_, str)):
        raise ValueError(f"{name} = {value!r} is not allowed; allowed: a finite real scalar")
    v = float(value)
    if not np.isfinite(v):
        raise ValueError(f"{name} = {value!r} is not allowed; allowed: a finite real scalar")
    return v


def _check_positive(name, value):
    v = _check_scalar(name, value)
    if v <= 0:
        raise ValueError(f"{name} = {value!r} is outside the allowed range {name} > 0")
    return v


def _check_count(name, value):
    if isinstance(value, (bool, np.bool_)) or not float(value).is_integer() or value < 1:
        raise ValueError(f"{name} = {value!r} is not allowed; allowed: a positive integer")
    return int(value)


# ---------------------------------------------------------------------------------------------- public
def follow(residual, x0, g0, g_span, *, direction=+1, options: ContinuationOptions | None = None, scale=None,
           norm=None, g_bounds=(-np.inf, np.inf), callback=None, record_det=False) -> Path:
    """Follow the solution curve of R(x, g) = 0 from (x0, g0) until it leaves ``g_span``.

    Parameters
    ----------
    residual : callable (x, g) -> (R (n,), dR/dx (n, n), dR/dg (n,))
    x0 : array_like (n,)
        Start state; corrected by Newton at g0 first (no change if it already solves R = 0).
    g0 : float
        Start parameter, inside ``g_span``.
    g_span : (float, float)
        The path is followed until g leaves [lo, hi]; its last point then lies on the boundary.
    direction : {+1, -1}
        Start towards increasing (+1) or decreasing (-1) g.
    options : ContinuationOptions, optional
        Steps (``ds``, ``ds_min``, ``ds_max``, ``max_steps``, ``max_angle``), tolerances (``tol``, ``max_newton``,
        ``start_newton``), the scale ``g_scale`` of g and the fold location (``locate_folds``, ``fold_tol``,
        ``fold_iterations``); default ``ContinuationOptions()``.
    scale : callable x -> (n,) positive array, optional
        Scale of each unknown at a point (default 1); ``options.g_scale`` scales g.
    norm : callable (R, g) -> float, optional
        Residual measure (default max |R|).
    g_bounds : (float, float)
        Open interval outside which the residual must not be evaluated (a corrector iterate leaving
        it counts as a failed step), e.g. (0, 1) for a subcritical speed.
    callback : callable (x, g) -> bool, optional
        Called at every accepted point; True stops the path (``status = "callback"``, converged).
    record_det : bool
        Record the sign of det dR/dx at every point (``Path.det_sign``; one LU factorization per tangent).

    Returns
    -------
    Path
        ``converged`` False and a message (no exception) when the path stopped early.
    """
    x0 = _check_x(x0)
    g0 = _check_scalar("g0", g0)
    try:
        lo, hi = (float(v) for v in g_span)
    except (TypeError, ValueError):
        raise ValueError(f"g_span = {g_span!r} is not allowed; allowed: two numbers lo < hi") from None
    if not lo < hi:
        raise ValueError(f"g_span = {g_span!r} is not allowed; allowed: lo < hi")
    if not lo <= g0 <= hi:
        raise ValueError(f"g0 = {g0!r} is outside the allowed range g_span = [{lo:g}, {hi:g}]")
    if direction not in (1, -1):
        raise ValueError(f"direction = {direction!r} is not allowed; allowed: +1 or -1")
    o = check_continuation_options(options)
    norm = norm or _max_abs
    if not isinstance(record_det, (bool, np.bool_)):
        raise ValueError(f"record_det = {record_det!r} is not allowed; allowed: True or False")
    prob = _Problem(residual, scale, o.g_scale, norm, o.tol, o.max_newton, tuple(g_bounds), x0.size,
                    bool(record_det))
    n = x0.size

    x, ok, _, res = newton_iterate(residual, x0, g0, prob.tol, o.start_newton, norm)
    if not ok:
        return Path(x=np.empty((0, n)), g=np.empty(0), is_fold=np.empty(0, bool), tangent=np.empty((0, n + 1)),
                    converged=False, status="start",
                    messages=(f"start point not converged at g = {g0:.6f} (residual {res:.3e} >= tol = "
                              f"{o.tol:g})",))
    try:
        pts, status, msg, steps = _trace(prob, x, g0, direction, (lo, hi), o.ds, o.ds_min, o.ds_max, o.max_steps,
                                         o.max_angle, o.locate_folds, o.fold_tol, o.fold_iterations, callback,
                                         o.predictor == "quadratic")
    except np.linalg.LinAlgError as exc:    # a singular tangent system (e.g. a branch point)
        return Path(x=x[None], g=np.array([g0]), is_fold=np.zeros(1, bool), tangent=np.full((1, n + 1), np.nan),
                    converged=False, status="singular", messages=(f"singular tangent system near g = {g0:.6f}: {exc}",))
    return Path(x=np.stack([p[0] for p in pts]), g=np.array([p[1] for p in pts]),
                is_fold=np.array([p[3] for p in pts], dtype=bool), tangent=np.stack([p[2] for p in pts]),
                det_sign=np.array([p[4] for p in pts], dtype=float),
                converged=msg is None, messages=() if msg is None else (msg,), status=status, n_steps=steps)
