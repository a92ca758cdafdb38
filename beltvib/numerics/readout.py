"""The read-out layer: what a response curve says, read one way for every chapter, map and test.

A continued response curve (:class:`~beltvib.solvers.harmonic_balance.HarmonicBalanceCurve`,
:class:`~beltvib.theory.multimode.MultimodeCurve`, or branches of (gamma, amplitude, stable) points given in arclength
order) is read out here:

* :func:`folds`: every turning point of gamma along each branch (the located folds, or the extrema of gamma
  refined by a parabola in arclength).
* :func:`sweeps` and :func:`jump_speeds`: quasi-static sweeps up and down the span over stable states (a sweep
  follows its branch while the speed moves its way and the state stays stable; where the branch turns back or
  loses stability it jumps to the stable state of another part of the curve at that speed, on the side where
  the branch turned).  The jump speeds are those of the largest jumps (ratio of amplitudes).
* :func:`fold_pair`: the pair of folds bounding the hysteresis of the primary resonance: where the sweep down
  jumps up (lower) and where the sweep up jumps down (upper).  Loop folds and super-harmonic folds, which the
  sweeps pass by, are not in it; a curve whose upper branch leaves the span has no upper fold (NaN).
* :func:`peak`: the largest amplitude over all branches or over stable states, located at its speed by a local
  fit (a parabola in gamma where the branch is monotone around it, else a parabola in arclength), with a flag
  when it sits on an end of the span.
* :func:`response_folds`, :func:`response_peak`: the folds and the largest stable value of a multiple-scales
  :class:`~beltvib.theory.response.ResponseCurve` (roots of the cubic on a speed grid), both located between the
  grid speeds, so that every grid and every page reads the same number.
* :func:`relative_change`, :func:`absolute_change`, :func:`changes`, :func:`agree`: relative (or absolute) changes
  between two read-outs and the criterion "every change below its tolerance".
* :func:`converged_reference`: refine a computation over levels until two successive levels agree; the value,
  the levels computed and the last change.  The same rule picks a truncation M of the multi-mode theory
  (:func:`beltvib.theory.multimode.continuation` with ``M=None``) and the (N, H) of harmonic balance
  (:func:`beltvib.solvers.harmonic_balance.continuation` without levels).
* :func:`verdict`: the word a number earns against its reference and tolerance ("reproduced", "partly",
  "differs", "agrees", "met", "not met", ...); :func:`decided`: whether a reference resolves that verdict;
  :func:`judged`: the word where it does, "undecided" where it does not.

Stability: where a curve carries none (``stability="none"`` of harmonic balance: ``stable`` all False and
``floquet_max`` NaN), it is inferred from the folds (the saddle-node rule for hardening folds, as the belt's
are: stability changes at each fold, and the middle branch of an S, between the other two in amplitude, is the
unstable one); a Neimark-Sacker or period-doubling point would escape it.  Where a curve has located folds
(``is_fold``) only those count: a reversal of gamma between two continuation steps that was not located is a
wiggle of the continuation (a thin super-harmonic S crossed in one step), passed by.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from ..model.parameters import reject, check_choice

__all__ = ["Branches", "Fold", "FoldPair", "Jump", "Sweep", "Peak", "ConvergedReference", "as_branches", "folds",
           "sweeps", "jump_speeds", "fold_pair", "peak", "largest_at", "relative_change", "absolute_change", "changes",
           "agree", "converged_reference", "verdict", "share_verdict", "worst_verdict", "decided", "judged",
           "VOCABULARIES", "peak_and_folds", "QUANTITIES", "RootBranch", "RootFold", "response_values",
           "response_branches", "response_folds", "response_peak", "captured", "captured_mask"]


# ---------------------------------------------------------------------------------------------- the curve
@dataclass(frozen=True)
class Branches:
    """Points of a response curve, branch by branch in arclength order.

    Attributes
    ----------
    gamma, amplitude : (n,) speeds and amplitudes
    stable : (n,) bool (inferred when the curve had no stability, ``stability_inferred``)
    branch : (n,) int, branch index
    is_fold : (n,) bool, the point is a located fold (False everywhere for given points: folds are then found
        as turning points of gamma)
    span : (lo, hi), the speed span (the curve's ``gamma_span``, else its smallest and largest speed)
    """

    gamma: np.ndarray
    amplitude: np.ndarray
    stable: np.ndarray
    branch: np.ndarray
    is_fold: np.ndarray
    span: tuple
    stability_inferred: bool = False

    def indices(self, b):
        return np.flatnonzero(self.branch == b)

    def flags(self, idx):
        """The located-fold flags of the points ``idx`` of a branch, None if the curve has no located folds."""
        return self.is_fold[idx] if np.any(self.is_fold) else None

    @property
    def n_branches(self):
        return int(self.branch.max()) + 1 if self.branch.size else 0


def _turning(g, i):
    """+1 if gamma has a maximum at the interior index i of the branch g, -1 a minimum, 0 neither."""
    if i <= 0 or i >= g.size - 1:
        return 0
    a, b = g[i] - g[i - 1], g[i + 1] - g[i]
    if a > 0 and b < 0 or (a == 0 and b < 0 and i > 1 and g[i - 1] > g[i - 2]):
        return 1
    if a < 0 and b > 0 or (a == 0 and b > 0 and i > 1 and g[i - 1] < g[i - 2]):
        return -1
    return 0


def _is_turn(g, flags, j):
    """Local index j of a branch is a fold: a located fold where the curve has located folds (``flags`` not None:
    an unlocated reversal of gamma is then a wiggle of the continuation, e.g. a thin super-harmonic S crossed in one
    step), else a turning point of gamma."""
    if flags is not None:
        return int(np.sign(g[j] - g[j - 1]) or np.sign(g[j] - g[j + 1])) if flags[j] and 0 < j < g.size - 1 else 0
    return _turning(g, j)


def _infer_stability(gamma, amplitude, branch, is_fold):
    """Stability from the folds alone (saddle-node rule, hardening folds): it changes at every fold, and at a
    fold where gamma is largest the side of larger amplitude is the stable one, where gamma is smallest the side of
    smaller amplitude (the middle branch of an S lies between the other two)."""
    stable = np.ones(gamma.size, bool)
    flagged = bool(np.any(is_fold))
    for b in np.unique(branch):
        idx = np.flatnonzero(branch == b)
        g, a = gamma[idx], amplitude[idx]
        flags = is_fold[idx] if flagged else None
        turns = [(j, _is_turn(g, flags, j)) for j in range(1, idx.size - 1)]
        turns = [(j, k) for j, k in turns if k]
        s = True
        if turns:
            # each fold says which side is stable, hence the stability of the branch's first segment; the folds vote,
            # weighted by how far apart in amplitude their two sides are (a thin super-harmonic S hardly counts)
            vote = 0.0
            for n, (j, k) in enumerate(turns):
                before = bool(a[j - 1] > a[j + 1]) if k > 0 else bool(a[j - 1] < a[j + 1])
                first = before if n % 2 == 0 else not before
                vote += (1.0 if first else -1.0) * abs(a[j - 1] - a[j + 1]) / max(abs(a[j]), 1e-300)
            s = vote >= 0
        at = {j for j, _ in turns}
        for j in range(idx.size):
            stable[idx[j]] = s
            if j in at:
                s = not s
                stable[idx[j]] = True       # a fold point bounds both sides: the stable one counts it
    return stable


def as_branches(curve, amplitude: str = "midspan_amplitude", stable=None) -> Branches:
    """The points of ``curve`` as :class:`Branches`.

    Parameters
    ----------
    curve : HarmonicBalanceCurve, MultimodeCurve, Branches, or a sequence of branches
        A result object with ``gamma``, the ``amplitude`` attribute, ``stable``, ``branch`` (and ``is_fold``,
        ``gamma_span`` if it has them), or a sequence of branches, each a tuple (gamma, amplitude[, stable]) of
        1-d arrays of one length in arclength order.
    amplitude : str
        The attribute read as the amplitude of a result object (default ``"midspan_amplitude"``).
    stable : array of bool, optional
        Overrides the curve's stability; ``"infer"`` infers it from the folds (see the module notes).

    Returns
    -------
    Branches
    """
    if isinstance(curve, Branches):
        return curve
    if hasattr(curve, "gamma") and hasattr(curve, "branch"):
        if not hasattr(curve, amplitude):
            raise reject("amplitude", repr(amplitude), f"an attribute of {type(curve).__name__}")
        g = np.asarray(curve.gamma, float)
        a = np.asarray(getattr(curve, amplitude), float)
        br = np.asarray(curve.branch, int)
        fo = np.asarray(getattr(curve, "is_fold", np.zeros(g.size, bool)), bool)
        st = np.asarray(getattr(curve, "stable", np.ones(g.size, bool)), bool)
        fmax = getattr(curve, "floquet_max", None)
        no_stability = fmax is not None and np.size(fmax) and np.all(np.isnan(np.asarray(fmax, float)))
        span = tuple(float(v) for v in getattr(curve, "gamma_span", (np.min(g), np.max(g)) if g.size else (0, 0)))
    else:
        try:
            parts = [tuple(np.asarray(x) for x in b) for b in curve]
        except TypeError:
            raise reject("curve", repr(type(curve).__name__), "a response-curve result or a sequence of "
                          "(gamma, amplitude[, stable]) branches") from None
        if not parts or any(len(p) not in (2, 3) or p[0].ndim != 1 or any(x.shape != p[0].shape for x in p)
                            for p in parts):
            raise reject("curve", "branches of unequal or missing arrays",
                          "a non-empty sequence of (gamma, amplitude[, stable]) 1-d arrays of one length")
        g = np.concatenate([p[0].astype(float) for p in parts])
        a = np.concatenate([p[1].astype(float) for p in parts])
        br = np.concatenate([np.full(p[0].size, i) for i, p in enumerate(parts)])
        no_stability = any(len(p) == 2 for p in parts)
        st = np.concatenate([p[2].astype(bool) if len(p) == 3 else np.ones(p[0].size, bool) for p in parts])
        fo = np.zeros(g.size, bool)
        span = (float(np.min(g)), float(np.max(g))) if g.size else (0.0, 0.0)
    if not (g.shape == a.shape == br.shape == st.shape == fo.shape) or g.ndim != 1:
        raise reject("curve", f"arrays of shapes {g.shape}, {a.shape}, {st.shape}", "1-d arrays of one length")
    if g.size and not (np.all(np.isfinite(g)) and np.all(np.isfinite(a))):
        raise reject("curve", "non-finite speeds or amplitudes", "finite gamma and amplitude")
    inferred = False
    if isinstance(stable, str):
        if stable != "infer":
            raise reject("stable", repr(stable), '"infer" or an array of bool')
        st, inferred = _infer_stability(g, a, br, fo), True
    elif stable is not None:
        s = np.asarray(stable, bool)
        if s.shape != g.shape:
            raise reject("stable", f"an array of shape {s.shape}", f"an array of shape {g.shape}")
        st = s
    elif no_stability:
        st, inferred = _infer_stability(g, a, br, fo), True
    return Branches(gamma=g, amplitude=a, stable=st, branch=br, is_fold=fo, span=span, stability_inferred=inferred)


# ---------------------------------------------------------------------------------------------- folds
@dataclass(frozen=True)
class Fold:
    """A turning point of gamma along a branch.

    Attributes
    ----------
    gamma, amplitude : where it is (refined by a parabola in arclength unless it is a located fold point)
    branch, index : the branch and the index (into the curve's arrays) of the point nearest to it
    kind : +1 where gamma has a maximum along the branch (a branch that rises in gamma turns back: the upper
        fold of a hardening resonance), -1 a minimum (its lower fold)
    """

    gamma: float
    amplitude: float
    branch: int
    index: int
    kind: int


def _arclength(g, a):
    """Chord lengths along a branch in (gamma, log amplitude), a parametrization for the local fits."""
    la = np.log(np.maximum(np.abs(a), 1e-300))
    span_a = max(float(np.ptp(la)), 1e-12)
    span_g = max(float(np.ptp(g)), 1e-12)
    return np.r_[0.0, np.cumsum(np.hypot(np.diff(g) / span_g, np.diff(la) / span_a))]


def _vertex(s, y, j):
    """The parameter of the vertex of the parabola y(s) through j-1, j, j+1, clipped to [s[j-1], s[j+1]]."""
    s0, s1, s2 = s[j - 1:j + 2]
    y0, y1, y2 = y[j - 1:j + 2]
    d = (s0 - s1) * (s0 - s2) * (s1 - s2)
    if d == 0:
        return s1
    c2 = (s2 * (y1 - y0) + s1 * (y0 - y2) + s0 * (y2 - y1)) / d
    c1 = (s2 ** 2 * (y0 - y1) + s1 ** 2 * (y2 - y0) + s0 ** 2 * (y1 - y2)) / d
    if c2 == 0:
        return s1
    return float(np.clip(-c1 / (2 * c2), s0, s2))


def _quad(s, y, j, x):
    """The parabola through j-1, j, j+1 of y(s) at x (Lagrange form)."""
    s0, s1, s2 = s[j - 1:j + 2]
    y0, y1, y2 = y[j - 1:j + 2]
    return float(y0 * (x - s1) * (x - s2) / ((s0 - s1) * (s0 - s2)) + y1 * (x - s0) * (x - s2) / ((s1 - s0) * (s1 - s2))
                 + y2 * (x - s0) * (x - s1) / ((s2 - s0) * (s2 - s1)))


def _fold_at(c, b, idx, j, kind):
    g, a = c.gamma[idx], c.amplitude[idx]
    if c.is_fold[idx[j]]:
        return Fold(float(g[j]), float(a[j]), int(b), int(idx[j]), int(kind))
    s = _arclength(g, a)
    if s[j - 1] == s[j] or s[j] == s[j + 1]:
        return Fold(float(g[j]), float(a[j]), int(b), int(idx[j]), int(kind))
    x = _vertex(s, g, j)
    gf = _quad(s, g, j, x)
    if kind * (gf - g[j]) < 0:
        gf, x = float(g[j]), s[j]
    return Fold(float(gf), float(_quad(s, a, j, x)), int(b), int(idx[j]), int(kind))


def _branch_folds(c, b):
    idx = c.indices(b)
    g, flags = c.gamma[idx], c.flags(idx)
    out = []
    for j in range(1, idx.size - 1):
        k = _is_turn(g, flags, j)
        if k:
            out.append(_fold_at(c, b, idx, j, k))
    return out


def folds(curve, **kw):
    """Every fold of a curve, in branch and arclength order: its located folds where it has them (a reversal of
    gamma between two steps that the continuation did not locate is a wiggle, not a fold), else the turning points
    of gamma along each branch.

    Parameters
    ----------
    curve : as :func:`as_branches` (``kw`` go there)

    Returns
    -------
    tuple of Fold
    """
    c = as_branches(curve, **kw)
    return tuple(f for b in range(c.n_branches) for f in _branch_folds(c, b))


# ---------------------------------------------------------------------------------------------- sweeps
@dataclass(frozen=True)
class Jump:
    """A jump of a quasi-static sweep.

    Attributes
    ----------
    gamma : the speed of the jump
    amplitude_before, amplitude_after : the state left and the state reached (NaN: no stable state there)
    at_fold : the branch turned back there (else it lost stability)
    fold_gamma : the fold that ends the branch the sweep was on: the turning point itself, or, after a loss
        of stability, the next turning point along the branch (NaN if the branch leaves the span first)
    """

    gamma: float
    amplitude_before: float
    amplitude_after: float
    at_fold: bool
    fold_gamma: float

    @property
    def ratio(self):
        """max / min of the two amplitudes (inf when no state was reached)."""
        lo, hi = sorted((abs(self.amplitude_before), abs(self.amplitude_after)))
        return float("inf") if not np.isfinite(self.amplitude_after) or lo == 0 else hi / lo

    @property
    def down(self):
        return bool(self.amplitude_after < self.amplitude_before)


@dataclass(frozen=True)
class Sweep:
    """A quasi-static sweep over the stable states of a curve: its direction, jumps and largest amplitude."""

    direction: str
    jumps: tuple
    peak: float
    peak_gamma: float
    stranded: bool = False          # the sweep ended at its last jump: the branch ended with no stable state to reach

    def main_jump(self, down: bool):
        """The largest jump down (``down=True``) or up, by amplitude ratio; None if there is none.  A sweep that
        ends where its branch ends, with no stable state to jump to (a theory with no stable state over part of the
        span), ends at the hysteresis of its direction: that last jump counts as the largest of the sweep's own
        direction (down for the sweep up, up for the sweep down)."""
        js = [j for j in self.jumps if j.down == down and np.isfinite(j.amplitude_after)]
        if self.stranded and down == (self.direction == "up"):
            return self.jumps[-1]
        return max(js, key=lambda j: j.ratio) if js else None


def _land(c, g_f, a_f, exclude, side, sign=0.0, gap=0.0):
    """The stable state of the curve at speed g_f nearest in log amplitude to a_f, on the side ``side`` (+1
    above, -1 below, 0 either; the other side if none lies on it), off the segments ``exclude`` (indices into
    the arrays: segment i joins i and i + 1).  If there is none at g_f, the first stable segment that starts
    within ``gap`` ahead (in the direction ``sign``) of g_f (a continuation leaves small gaps between the pieces
    it traced).  Returns (segment i, amplitude, speed) or None."""
    g, a, s, br = c.gamma, c.amplitude, c.stable, c.branch
    ok = (br[:-1] == br[1:]) & s[:-1] & s[1:]
    if exclude:
        ok[np.fromiter(exclude, int)] = False
    lo, hi = np.minimum(g[:-1], g[1:]), np.maximum(g[:-1], g[1:])
    i = np.flatnonzero(ok & (lo <= g_f) & (hi >= g_f))
    if i.size == 0:
        if not sign or gap <= 0:
            return None
        start = lo if sign > 0 else hi
        ahead = sign * (start - g_f)
        i = np.flatnonzero(ok & (ahead > 0) & (ahead <= gap))
        if i.size == 0:
            return None
        g_f = float(start[i[np.argmin(ahead[i])]])
        i = np.flatnonzero(ok & (lo <= g_f) & (hi >= g_f))
    d = g[i + 1] - g[i]
    w = np.where(d != 0, (g_f - g[i]) / np.where(d != 0, d, 1.0), 0.0)
    amp = a[i] + w * (a[i + 1] - a[i])
    dist = np.abs(np.log(np.maximum(amp, 1e-300) / max(a_f, 1e-300))) if a_f > 0 else amp
    if side and a_f > 0:
        on_side = side * (amp - a_f) > 0
        if np.any(on_side):
            dist = np.where(on_side, dist, np.inf)
    k = int(np.argmin(dist))
    return int(i[k]), float(amp[k]), float(g_f)


def _next_turn(c, idx, j, step):
    """Speed of the next fold along a branch from local index j in direction step (NaN if the branch ends)."""
    g, flags = c.gamma[idx], c.flags(idx)
    while 0 < j < idx.size - 1:
        k = _is_turn(g, flags, j)
        if k:
            return _fold_at(c, int(c.branch[idx[j]]), idx, j, k).gamma
        j += step
    return float("nan")


def _leg(idx, a, b):
    """The segments (global indices) joining the local points a..b of a branch (either order, clipped)."""
    lo, hi = max(min(a, b), 0), min(max(a, b), idx.size - 1)
    return set(idx[lo:hi].tolist())


#: a sweep at the end of a branch piece looks this far ahead (in gamma) for the next piece
_GAP = 2e-3


def _sweep(c, direction):
    up = direction == "up"
    sign = 1.0 if up else -1.0
    g, a, s = c.gamma, c.amplitude, c.stable
    g0 = float(np.min(g) if up else np.max(g))
    start = _land(c, g0, 0.0, (), 0)
    if start is None:
        return Sweep(direction, (), float("nan"), float("nan"))
    seg, amp, _ = start
    jumps, best, best_g = [], amp, g0
    for _ in range(4 * g.size + 10):
        b = c.branch[seg]
        idx = c.indices(b)
        flags = c.flags(idx)
        loc = seg - idx[0]                   # the local segment loc joins local points loc, loc + 1
        step = 1 if sign * (g[idx[loc + 1]] - g[idx[loc]]) > 0 else -1
        j = loc + 1 if step > 0 else loc     # the local point ahead
        first = j - step                     # the leg's first point: its segments are not landed on again
        ghost = False
        while True:
            p = idx[j]
            if ghost and s[p]:
                ghost = False
            if not s[p] and not ghost:        # lost stability between the last point and this one
                jp = j - step
                gj, aj = float(g[idx[jp]]), float(a[idx[jp]])
                land = _land(c, gj, aj, _leg(idx, first, j), 0, sign, _GAP)
                jumps.append(Jump(gj, aj, land[1] if land else float("nan"), False, _next_turn(c, idx, j, step)))
                if land is not None:
                    break
                ghost = True                  # no stable state elsewhere: the sweep stays by this branch until it
                #                               is stable again (an instability interval, not a jump)
            if a[p] > best and not ghost:
                best, best_g = float(a[p]), float(g[p])
            nxt = j + step
            if nxt < 0 or nxt >= idx.size:    # the branch piece ends: the next piece, if one starts near
                land = _land(c, float(g[p]), float(a[p]), _leg(idx, first, j), 0, sign, _GAP)
                if land is not None and abs(np.log(max(land[1], 1e-300) / max(a[p], 1e-300))) > np.log(1.05):
                    jumps.append(Jump(float(g[p]), float(a[p]), land[1], False, float("nan")))
                break
            if sign * (g[idx[nxt]] - g[p]) <= 0:  # the branch turns back at p
                fold = _is_turn(c.gamma[idx], flags, j) if flags is not None else 1
                if fold:
                    f = _fold_at(c, int(b), idx, j, _turning(c.gamma[idx], j) or int(sign)) if 0 < j < idx.size - 1 \
                        else Fold(float(g[p]), float(a[p]), int(b), int(p), int(sign))
                    land = _land(c, float(g[p]), float(a[p]), _leg(idx, first, nxt), 1 if a[idx[nxt]] > a[p] else -1,
                                 sign, _GAP)
                    jumps.append(Jump(float(g[p]), float(a[p]), land[1] if land else float("nan"), True, f.gamma))
                    if land is None:
                        return Sweep(direction, tuple(jumps), best, best_g, stranded=True)
                else:                         # a wiggle of the continuation: the nearest state past it
                    land = _land(c, float(g[p]), float(a[p]), _leg(idx, first, nxt), 0, sign, _GAP)
                break
            j = nxt
        if land is None:
            return Sweep(direction, tuple(jumps), best, best_g)
        seg, amp, g_land = land
        if amp > best:
            best, best_g = amp, g_land
    return Sweep(direction, tuple(jumps), best, best_g)


def sweeps(curve, **kw):
    """The quasi-static sweeps up and down a curve over its stable states (see the module notes).

    Parameters
    ----------
    curve : as :func:`as_branches` (``kw`` go there)

    Returns
    -------
    (Sweep, Sweep)
        The sweep up (from the smallest stable state at the lowest speed) and down (from the smallest at the
        highest speed).
    """
    c = as_branches(curve, **kw)
    if c.gamma.size < 2:
        raise reject("curve", f"a curve of {c.gamma.size} points", "a curve of two points or more")
    return _sweep(c, "up"), _sweep(c, "down")


def jump_speeds(curve, **kw):
    """(gamma_up, gamma_down): the speed of the largest jump up of the sweep down and of the largest jump down of
    the sweep up (NaN where that sweep does not jump); the hysteresis interval of the primary resonance.

    Parameters
    ----------
    curve : as :func:`as_branches` (``kw`` go there)
    """
    up, down = sweeps(curve, **kw)
    ju, jd = down.main_jump(down=False), up.main_jump(down=True)
    return (ju.gamma if ju else float("nan")), (jd.gamma if jd else float("nan"))


@dataclass(frozen=True)
class FoldPair:
    """The folds bounding the hysteresis of the primary resonance.

    Attributes
    ----------
    lower, upper : their speeds (NaN where the sweep does not jump: e.g. the upper branch leaves the span)
    lower_amplitude, upper_amplitude : the amplitude of the state that jumps there
    n_folds : how many folds the curve has in all (2 for a clean resonance; loops and super-harmonic
        resonances add more)
    """

    lower: float
    upper: float
    lower_amplitude: float
    upper_amplitude: float
    n_folds: int

    def __iter__(self):
        return iter((self.lower, self.upper))


def fold_pair(curve, **kw) -> FoldPair:
    """The pair of folds bounding the hysteresis of the primary resonance.

    The upper fold ends the branch on which the sweep up makes its largest jump down, the lower fold the branch
    on which the sweep down makes its largest jump up (:func:`sweeps`).  Folds of loops and of super-harmonic
    resonances are passed by (the sweep jumps there, by less) and are not in the pair, unlike the
    "second-highest fold on the peak's branch".

    Parameters
    ----------
    curve : as :func:`as_branches` (``kw`` go there)

    Returns
    -------
    FoldPair
    """
    c = as_branches(curve, **kw)
    n = sum(len(_branch_folds(c, b)) for b in range(c.n_branches))
    if c.gamma.size < 2:
        return FoldPair(float("nan"), float("nan"), float("nan"), float("nan"), n)
    up, down = _sweep(c, "up"), _sweep(c, "down")
    jd, ju = up.main_jump(down=True), down.main_jump(down=False)
    nan = float("nan")
    return FoldPair(lower=ju.fold_gamma if ju else nan, upper=jd.fold_gamma if jd else nan,
                    lower_amplitude=ju.amplitude_before if ju else nan,
                    upper_amplitude=jd.amplitude_before if jd else nan, n_folds=n)


# ---------------------------------------------------------------------------------------------- peak
@dataclass(frozen=True)
class Peak:
    """The largest amplitude of a curve.

    Attributes
    ----------
    value, gamma : the maximum and its speed, located by a local fit
    branch, index : the point of the curve nearest to it
    at_end : it sits on an end of the span (the curve still rises there: a maximum of the range, not a peak)
    stable_only : read over stable states only
    """

    value: float
    gamma: float
    branch: int
    index: int
    at_end: bool
    stable_only: bool


def peak(curve, stable_only: bool = False, end_tol: float = 1e-9, **kw) -> Peak:
    """The largest amplitude of a curve over all branches (``stable_only=False``) or over its stable states,
    located at its speed.

    The largest point is refined by the parabola through it and its two neighbours on the same branch (those
    neighbours stable too, with ``stable_only``): in gamma where the branch is monotone there (the maximum of a
    smooth branch), in arclength where it turns (a maximum next to a fold); the refined value is never below the
    largest point.  A maximum within ``end_tol`` of an end of the span is flagged ``at_end`` and not refined.

    Parameters
    ----------
    curve : as :func:`as_branches` (``kw`` go there)
    stable_only : bool
    end_tol : float
        Distance in gamma from an end of the span within which a maximum counts as at the end.

    Returns
    -------
    Peak
    """
    if not isinstance(stable_only, (bool, np.bool_)):
        raise reject("stable_only", repr(stable_only), "True or False")
    if np.ndim(end_tol) or not 0 <= float(end_tol) < 0.1:
        raise reject("end_tol", repr(end_tol), "0 <= end_tol < 0.1")
    c = as_branches(curve, **kw)
    ok = c.stable if stable_only else np.ones(c.gamma.size, bool)
    nan = float("nan")
    if not np.any(ok):
        return Peak(nan, nan, -1, -1, False, bool(stable_only))
    i = int(np.argmax(np.where(ok, c.amplitude, -np.inf)))
    b = int(c.branch[i])
    value, gam = float(c.amplitude[i]), float(c.gamma[i])
    lo, hi = c.span
    at_end = min(abs(gam - lo), abs(gam - hi)) <= end_tol
    idx = c.indices(b)
    j = i - idx[0]
    if not at_end and 0 < j < idx.size - 1 and ok[idx[j - 1]] and ok[idx[j + 1]]:
        g, a = c.gamma[idx], c.amplitude[idx]
        if (g[j - 1] - g[j]) * (g[j + 1] - g[j]) < 0:          # monotone in gamma: parabola in gamma
            x = _vertex(g, a, j)
            v = _quad(g, a, j, x)
        else:                                                  # it turns here: parabola in arclength
            s = _arclength(g, a)
            if s[j - 1] < s[j] < s[j + 1]:
                x = _vertex(s, a, j)
                v, x = _quad(s, a, j, x), _quad(s, g, j, x)
            else:
                v, x = value, gam
        if v > value:
            value, gam = float(v), float(x)
    return Peak(value, gam, b, i, bool(at_end), bool(stable_only))


def peak_and_folds(curve, **kw) -> dict:
    """The peak (:func:`peak`, over all branches) and the primary fold pair (:func:`fold_pair`) of a curve.

    Parameters
    ----------
    curve : as :func:`as_branches` (``kw`` go there)

    Returns
    -------
    dict
        {"peak", "lower", "upper"}: the largest amplitude and the speeds of the lower and upper fold (floats; NaN where
        the curve has no such fold).
    """
    pair = fold_pair(curve, **kw)
    return {"peak": peak(curve, **kw).value, "lower": float(pair.lower), "upper": float(pair.upper)}


def largest_at(curve, gamma, **kw) -> float:
    """The largest amplitude of a curve at the speed ``gamma``, over all its branches and stabilities.

    Each branch is interpolated linearly between the two points that bracket ``gamma`` (every crossing of a
    branch counts: a branch that turns back crosses a speed more than once).

    Parameters
    ----------
    curve : as :func:`as_branches` (``kw`` go there)
    gamma : float
        The speed, finite.

    Returns
    -------
    float
        The largest interpolated amplitude, NaN where no branch reaches ``gamma``.
    """
    if np.ndim(gamma) or not np.isfinite(float(gamma)):
        raise reject("gamma", repr(gamma), "a finite number")
    g0 = float(gamma)
    c = as_branches(curve, **kw)
    best = float("nan")
    for b in range(c.n_branches):
        idx = c.indices(b)
        g, a = c.gamma[idx], c.amplitude[idx]
        for j in np.flatnonzero((g[:-1] - g0) * (g[1:] - g0) <= 0):
            if g[j + 1] == g[j]:
                v = max(a[j], a[j + 1])
            else:
                v = a[j] + (g0 - g[j]) / (g[j + 1] - g[j]) * (a[j + 1] - a[j])
            best = float(v) if not np.isfinite(best) else max(best, float(v))
    return best


# ---------------------------------------------------------------------------------------------- convergence
def relative_change(new, old) -> float:
    """|new / old - 1| (|new - old| where old is 0); 0 where both are NaN (the quantity exists at neither), inf
    where one is (it exists at one level only)."""
    new, old = float(new), float(old)
    if np.isnan(new) and np.isnan(old):
        return 0.0
    if np.isnan(new) or np.isnan(old):
        return float("inf")
    return abs(new - old) if old == 0 else abs(new / old - 1.0)


def absolute_change(new, old) -> float:
    """|new - old|; 0 where both are NaN (the quantity exists at neither), inf where one is (as
    :func:`relative_change`)."""
    new, old = float(new), float(old)
    if np.isnan(new) and np.isnan(old):
        return 0.0
    if np.isnan(new) or np.isnan(old):
        return float("inf")
    return abs(new - old)


def _check_tolerances(tolerances):
    if not isinstance(tolerances, dict) or not tolerances:
        raise reject("tolerances", repr(tolerances), "a non-empty dict {quantity: tolerance > 0}")
    for k, v in tolerances.items():
        if isinstance(v, (bool, str)) or np.ndim(v) or not np.isfinite(float(v)) or float(v) <= 0:
            raise reject(f"tolerances[{k!r}]", repr(v), "a finite number > 0")
    return {k: float(v) for k, v in tolerances.items()}


def changes(new: dict, old: dict, absolute=()) -> dict:
    """{quantity: change} from the read-out ``old`` to ``new`` (dicts of numbers with the same keys): relative
    (:func:`relative_change`) except for the quantities named in ``absolute`` (|new - old|)."""
    if not isinstance(new, dict) or not isinstance(old, dict) or set(new) != set(old):
        raise reject("new/old", f"{new!r}/{old!r}"[:80], "two dicts with the same keys")
    return {k: (absolute_change if k in absolute else relative_change)(new[k], old[k]) for k in new}


def agree(change: dict, tolerances: dict) -> bool:
    """Every quantity of ``tolerances`` changed by less than its tolerance (strictly)."""
    tol = _check_tolerances(tolerances)
    return all(change[k] < t for k, t in tol.items())


@dataclass(frozen=True)
class ConvergedReference:
    """A computation refined over levels until two successive levels agree.

    Attributes
    ----------
    value : the result of the last level computed (the finer of the pair that agreed)
    summary : its read-out (dict)
    levels : the levels computed, in order
    summaries : the read-out per level
    changes : per successive pair of levels, {quantity: change}
    last_change : the last of ``changes`` ({} with one level)
    converged : two successive levels agreed (else the levels ran out: ``value`` is the finest, not converged)
    tolerances, absolute : the criterion (quantities in ``absolute`` by |new - old|, the others relative)
    """

    value: object
    summary: dict
    levels: tuple
    summaries: tuple
    changes: tuple
    last_change: dict
    converged: bool
    tolerances: dict
    absolute: tuple = field(default=())

    @property
    def level(self):
        return self.levels[-1]


def converged_reference(compute, levels, summarize, tolerances, absolute=(), stop: bool = True) -> ConvergedReference:
    """Refine ``compute`` over ``levels`` until two successive levels agree: the converged reference.

    Parameters
    ----------
    compute : callable
        ``compute(level)`` -> a result.
    levels : sequence
        The levels in refinement order (at least two), e.g. ((8, 5), (12, 7), ...) or M = 0, 1, 2, ...
    summarize : callable
        ``summarize(result)`` -> dict {quantity: number} (e.g. peak, lower and upper fold).
    tolerances : dict
        {quantity: tolerance}: the levels agree when every one of these changes by less than its tolerance.
    absolute : sequence of str
        Quantities compared by |new - old| (e.g. fold speeds in gamma); the others relatively.
    stop : bool
        Stop at the first pair that agrees (default); False computes every level.

    Returns
    -------
    ConvergedReference
    """
    if not callable(compute) or not callable(summarize):
        raise reject("compute/summarize", f"{compute!r}/{summarize!r}", "two callables")
    levels = tuple(levels)
    if len(levels) < 2:
        raise reject("levels", repr(levels), "at least two levels")
    tol = _check_tolerances(tolerances)
    absolute = tuple(absolute)
    results, summaries, ch, converged = [], [], [], False
    for lev in levels:
        results.append(compute(lev))
        summaries.append(dict(summarize(results[-1])))
        if len(results) > 1:
            ch.append(changes(summaries[-1], summaries[-2], absolute))
            if not set(tol) <= set(ch[-1]):
                raise reject("tolerances", repr(sorted(tol)), f"quantities of the summary {sorted(ch[-1])}")
            if all(ch[-1][k] < t for k, t in tol.items()):
                converged = True
                if stop:
                    break
            # keep only the last result in memory
            results[-2] = None
    return ConvergedReference(value=results[-1], summary=summaries[-1], levels=levels[:len(summaries)],
                              summaries=tuple(summaries), changes=tuple(ch), last_change=ch[-1] if ch else {},
                              converged=converged, tolerances=tol, absolute=absolute)


# ---------------------------------------------------------------------------------------------- verdicts
#: the words of :func:`verdict`: (within the tolerance, within the partial tolerance, beyond it)
VOCABULARIES = {
    "agreement": ("agrees", "agrees partly", "differs"),
    "reproduction": ("reproduced", "partly", "differs"),
    "goal": ("met", "partly met", "not met"),
    "resolution": ("resolved", "partly resolved", "not resolved"),
    "capture": ("captured", "partly captured", "missed"),
    "convergence": ("converged", "partly converged", "not converged"),
    "premise": ("holds", "holds partly", "fails"),
}


def verdict(value, reference, tolerance, relative: bool = True, partial=None, words: str = "agreement") -> str:
    """The word a number earns against its reference.

    The distance is |value / reference - 1| (``relative=True``) or |value - reference|; within ``tolerance``
    the first word of the vocabulary ``words`` (:data:`VOCABULARIES`: "agrees", "reproduced", "met"), within
    ``partial`` (> tolerance, optional) the second ("agrees partly", "partly", "partly met"), beyond both the
    last ("differs", "not met").  ``words="resolution"`` inverts the sense: a distance *above* the tolerance is
    "resolved" (an error larger than the reference's own change).  A non-finite value or reference earns the
    last word ("not resolved" for resolution).

    Parameters
    ----------
    value, reference : float
    tolerance : float > 0
    relative : bool
    partial : float, optional
        A second, wider tolerance for the middle word.
    words : {"agreement", "reproduction", "goal", "resolution"}

    Returns
    -------
    str

    Examples
    --------
    >>> verdict(1.005, 1.0, 0.01)
    'agrees'
    >>> verdict(0.0021, 0.0, 0.002, relative=False, words="goal")
    'not met'
    """
    if words not in VOCABULARIES:
        raise reject("words", repr(words), f"one of {', '.join(map(repr, VOCABULARIES))}")
    for name, v in (("value", value), ("reference", reference)):
        if isinstance(v, (bool, str)) or np.ndim(v) != 0:
            raise reject(name, repr(v), "a real number")
    if isinstance(tolerance, (bool, str)) or np.ndim(tolerance) or not float(tolerance) > 0 \
            or not np.isfinite(float(tolerance)):
        raise reject("tolerance", repr(tolerance), "a finite number > 0")
    if partial is not None and (isinstance(partial, (bool, str)) or np.ndim(partial)
                                or not float(tolerance) < float(partial) < np.inf):
        raise reject("partial", repr(partial), f"None or a finite number > tolerance = {tolerance!r}")
    if not isinstance(relative, (bool, np.bool_)):
        raise reject("relative", repr(relative), "True or False")
    first, middle, last = VOCABULARIES[words]
    value, reference = float(value), float(reference)
    if not (np.isfinite(value) and np.isfinite(reference)):
        return last
    if relative and reference == 0:
        raise reject("reference", "0", "a reference != 0 with relative=True")
    d = abs(value / reference - 1.0) if relative else abs(value - reference)
    if words == "resolution":
        return first if d > tolerance else last
    if d <= tolerance:
        return first
    if partial is not None and d <= partial:
        return middle
    return last


def share_verdict(n: int, total: int, words: str = "goal") -> str:
    """The word a count earns: the first word of ``words`` when all ``total`` cases pass, the last when none
    does, the middle one ("partly met", "agrees partly", "partly") in between.

    Parameters
    ----------
    n, total : int
        Cases that pass and cases in all, 0 <= n <= total, total >= 1.
    words : as :func:`verdict`

    Examples
    --------
    >>> share_verdict(3, 12)
    'partly met'
    """
    if words not in VOCABULARIES:
        raise reject("words", repr(words), f"one of {', '.join(map(repr, VOCABULARIES))}")
    for name, v in (("n", n), ("total", total)):
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
            raise reject(name, repr(v), "an integer")
    if not 1 <= total or not 0 <= n <= total:
        raise reject("n", f"{n!r} of total = {total!r}", "0 <= n <= total, total >= 1")
    first, middle, last = VOCABULARIES[words]
    return first if n == total else (last if n == 0 else middle)


def worst_verdict(*words_given, words: str = "agreement") -> str:
    """The worst of several words of one vocabulary (last worse than middle worse than first).

    Examples
    --------
    >>> worst_verdict("agrees", "agrees partly")
    'agrees partly'
    """
    if words not in VOCABULARIES:
        raise reject("words", repr(words), f"one of {', '.join(map(repr, VOCABULARIES))}")
    vocab = VOCABULARIES[words]
    if not words_given or any(w not in vocab for w in words_given):
        raise reject("words_given", repr(words_given), f"one or more of {vocab}")
    return vocab[max(vocab.index(w) for w in words_given)]


def decided(difference, limit, resolution) -> bool:
    """Whether a reference resolved to ``resolution`` decides the verdict "|difference| <= limit": the margin
    ||difference| - limit| exceeds the resolution (element-wise; NaN differences are decided: no such quantity)."""
    d = np.abs(np.asarray(difference, float))
    with np.errstate(invalid="ignore"):
        out = np.isnan(d) | (np.abs(d - float(limit)) > np.asarray(resolution, float))
    return bool(out) if out.ndim == 0 else out


def judged(value, reference, tolerance, spread, words: str = "reproduction") -> str:
    """The word of ``value`` against ``reference`` within the absolute ``tolerance``
    (:func:`verdict`) where the margin ||value - reference| - tolerance| exceeds ``spread``
    (:func:`decided`; the spread of ``value`` over the levels computed, inf where it was
    never refined), else "undecided".

    Parameters
    ----------
    value, reference : float
    tolerance : float > 0
    spread : float >= 0 or inf
    words : a vocabulary of :func:`verdict`

    Returns
    -------
    str
    """
    if isinstance(spread, (bool, str)) or np.ndim(spread) or not float(spread) >= 0:
        raise reject("spread", repr(spread), "a number >= 0 (inf: not refined)")
    if isinstance(tolerance, (bool, str)) or np.ndim(tolerance) or not 0 < float(tolerance) < np.inf:
        raise reject("tolerance", repr(tolerance), "a finite number > 0")
    if not decided(float(value) - float(reference), tolerance, float(spread)):
        return "undecided"
    return verdict(value, reference, tolerance, relative=False, words=words)


def captured(reference, theory, tolerance) -> int:
    """How many of the ``reference`` speeds (e.g. the folds of a converged curve) the ``theory`` captures: those
    with a ``theory`` speed within ``tolerance`` of them (the count of :func:`captured_mask`).

    Parameters
    ----------
    reference, theory : sequence of float
        Speeds, finite; either may be empty.
    tolerance : float > 0

    Returns
    -------
    int

    Examples
    --------
    >>> captured([0.2834, 0.3418], [0.2830], 0.002)
    1
    """
    return int(np.sum(captured_mask(reference, theory, tolerance)))


def captured_mask(reference, theory, tolerance) -> np.ndarray:
    """For each ``reference`` speed, whether a ``theory`` speed lies within ``tolerance`` of it (:func:`captured`).

    Returns
    -------
    numpy.ndarray of bool, one per reference speed
    """
    if isinstance(tolerance, (bool, str)) or np.ndim(tolerance) or not 0 < float(tolerance) < np.inf:
        raise reject("tolerance", repr(tolerance), "a finite number > 0")
    ref, th = (np.asarray(list(x), float).ravel() for x in (reference, theory))
    for name, v in (("reference", ref), ("theory", th)):
        if not np.all(np.isfinite(v)):
            raise reject(name, repr(v.tolist()), "finite speeds")
    if not th.size:
        return np.zeros(ref.size, bool)
    return np.array([np.min(np.abs(th - g)) <= float(tolerance) for g in ref], bool)


# ---------------------------------------------------------------------------------------------- roots of (44)
#: the quantities of a multiple-scales curve: alpha_k, or alpha_k |psi_k| at midspan or at its peak (eq. 64)
QUANTITIES = ("alpha", "midspan", "peak")


@dataclass(frozen=True)
class RootBranch:
    """One continuous branch of steady states: speeds, values, stability (arrays of equal length)."""

    gamma: np.ndarray
    value: np.ndarray
    stable: np.ndarray


@dataclass(frozen=True)
class RootFold:
    """A saddle-node and the jump it causes.

    ``gamma`` is the last speed where the vanishing pair of branches still exists: the grid speed, or, for a curve
    that can be evaluated at other speeds (``curve.at``, :func:`response_folds`), that speed located between the
    two grid speeds to about 1e-12; ``from_value`` the stable member of that pair (where the state leaves),
    ``to_value`` the surviving branch (where it lands), ``middle_value`` the unstable member of the pair, all at
    ``gamma``.
    """

    gamma: float
    from_value: float
    to_value: float
    middle_value: float = float("nan")


def _curve_arrays(curve):
    for name in ("gamma", "amplitude", "stable"):
        if not hasattr(curve, name):
            raise ValueError(f"curve = {type(curve).__name__} is not allowed; allowed: a beltvib.ResponseCurve "
                             "(attributes gamma, amplitude, stable)")
    gamma = np.asarray(curve.gamma, dtype=float).ravel()
    amp = np.asarray(curve.amplitude, dtype=float)
    stable = np.asarray(curve.stable, dtype=bool)
    if amp.shape != (gamma.size, 3) or stable.shape != amp.shape:
        raise ValueError(f"curve.amplitude shape = {amp.shape} is not allowed; allowed: ({gamma.size}, 3) "
                         "matching curve.gamma and curve.stable")
    if gamma.size > 1 and np.any(np.diff(gamma) <= 0):
        raise ValueError("curve.gamma is not allowed to be unsorted; allowed: strictly increasing speeds")
    return gamma, amp, stable


def response_values(curve, quantity: str = "alpha"):
    """The plotted values of ``curve``: alpha_k, or alpha_k |psi_k| at midspan / at the peak (eq. 64)."""
    from ..model.modes import mode_shape

    check_choice("quantity", quantity, QUANTITIES)
    _, amp, _ = _curve_arrays(curve)
    if quantity == "alpha":
        return amp
    k = int(getattr(curve, "k", 1))
    if quantity == "midspan":
        factor = float(np.abs(mode_shape(k, 0.0, 0.5)))
    else:  # |psi_k(xi)| = sqrt(2) |sin(k pi xi)| does not depend on gamma; its peak is sqrt(2)
        factor = float(np.max(np.abs(mode_shape(k, 0.0, np.linspace(0.0, 1.0, 2001)))))
    return amp * factor


_PEAK_ROUNDS = 6        # nested sub-grids locating the largest stable value between the grid speeds ...
_PEAK_SUBGRID = 32      # ... of this many speeds each


def _stable_max(curve, quantity):
    """(n,) the largest stable value of ``quantity`` at each speed of a curve, NaN where none is stable."""
    _, _, stable = _curve_arrays(curve)
    v = np.where(stable, response_values(curve, quantity), np.nan)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)          # all-NaN rows
        return np.nanmax(v, axis=1)


def response_peak(curve, quantity: str = "alpha", locate: bool = True):
    """(value, gamma): the largest stable value of ``quantity`` (:func:`response_values`) of a multiple-scales curve,
    and its speed (the first, if several).

    With ``locate`` (default) and a curve that can be evaluated at other speeds (a method ``at(gamma)``, as
    :class:`beltvib.theory.response.ResponseCurve` has), a maximum between the ends of the grid is located between
    its two neighbouring grid speeds on :data:`_PEAK_ROUNDS` nested sub-grids of :data:`_PEAK_SUBGRID` speeds, so that
    every grid gives the same value (the top of a bent peak, just before its upper fold); otherwise, and with
    ``locate=False``, it is the maximum over the grid speeds. ``ValueError`` for a curve without a stable state."""
    if not isinstance(locate, (bool, np.bool_)):
        raise ValueError(f"locate = {locate!r} is not allowed; allowed: True or False")
    gamma, amp, stable = _curve_arrays(curve)
    if not np.any(stable & np.isfinite(amp)):
        raise ValueError("curve = a curve without stable states is not allowed; allowed: a curve with at least one "
                         "stable state")
    row = _stable_max(curve, quantity)
    i = int(np.nanargmax(row))
    best, where = float(row[i]), float(gamma[i])
    at = getattr(curve, "at", None) if locate else None
    if not callable(at) or i in (0, gamma.size - 1):
        return best, where
    lo, hi = float(gamma[i - 1]), float(gamma[i + 1])
    for _ in range(_PEAK_ROUNDS):
        sub = np.linspace(lo, hi, _PEAK_SUBGRID)
        c = at(sub)
        if c is None:
            break
        vals = _stable_max(c, quantity)
        if not np.any(np.isfinite(vals)):
            break
        j = int(np.nanargmax(vals))
        if vals[j] > best:
            best, where = float(vals[j]), float(sub[j])
        lo, hi = float(sub[max(j - 1, 0)]), float(sub[min(j + 1, sub.size - 1)])
    return best, where


def _trace(gamma, values, stable):
    """Link the roots at consecutive speeds into branches (index order if the count is unchanged,
    else nearest value); returns a list of [indices, values, stable] lists."""
    open_branches = {}   # root column at the previous speed -> branch
    out = []
    prev_cols = []
    for i in range(gamma.size):
        cols = [j for j in range(3) if np.isfinite(values[i, j])]
        links = {}
        if prev_cols and len(cols) == len(prev_cols):
            links = dict(zip(cols, prev_cols))
        elif prev_cols and cols:
            # counts differ: the lonely root continues the nearest of the others (relative distance)
            few, many = (cols, prev_cols) if len(cols) < len(prev_cols) else (prev_cols, cols)
            few_vals = values[i, few] if few is cols else values[i - 1, few]
            many_vals = values[i - 1, many] if few is cols else values[i, many]
            # at a fold the middle (unstable) root belongs to the pair that is born or dies there,
            # so a lone root continues one of the outer roots
            cand = [0, len(many) - 1] if len(many) == 3 and len(few) == 1 else list(range(len(many)))
            for a, va in zip(few, few_vals):
                rel = np.abs(np.log(np.maximum(many_vals[cand], 1e-300) / max(va, 1e-300)))
                b = many[cand[int(np.argmin(rel))]]
                if few is cols:
                    links[a] = b
                else:
                    links[b] = a
        new_open = {}
        for j in cols:
            if j in links and links[j] in open_branches:
                br = open_branches[links[j]]
            else:
                br = [[], [], []]
                out.append(br)
            br[0].append(i)
            br[1].append(values[i, j])
            br[2].append(bool(stable[i, j]))
            new_open[j] = br
        open_branches = new_open
        prev_cols = cols
    return out


def response_branches(curve, quantity: str = "alpha"):
    """The steady states of ``curve`` linked into continuous :class:`RootBranch` objects."""
    gamma, _, stable = _curve_arrays(curve)
    values = response_values(curve, quantity)
    return [RootBranch(gamma=gamma[np.array(ix)], value=np.array(v), stable=np.array(s))
            for ix, v, s in _trace(gamma, values, stable)]


#: :func:`response_folds`: the rounds of sub-grids (each of ``_FOLD_SUBGRID`` speeds) that locate a fold between
#: two grid speeds; 5 rounds of 32 narrow the bracket by 33^5 (a grid step of 1e-3 to 3e-11, of 1e-4 to 3e-12)
_FOLD_ROUNDS = 5
_FOLD_SUBGRID = 32


def _locate_fold(at, quantity, g3, g1, three, lone):
    """The fold between the speeds g3 (three roots) and g1 (one root) located on sub-grids evaluated by ``at``:
    (gamma on the three-root side, its three values, the lone value on the other side)."""
    for _ in range(_FOLD_ROUNDS):
        sub = np.linspace(min(g3, g1), max(g3, g1), _FOLD_SUBGRID + 2)[1:-1]
        c = at(sub)
        if c is None:
            break
        vals = response_values(c, quantity)
        if g3 > g1:                                 # ordered from the three-root end
            sub, vals = sub[::-1], vals[::-1]
        n = np.sum(np.isfinite(vals), axis=1)
        # the first speed from the three-root end with fewer than three: the fold lies before it
        k = int(np.argmax(n != 3)) if np.any(n != 3) else sub.size
        if k < sub.size and n[k] != 1:
            break                                   # not a clean 3 -> 1 change on the sub-grid: keep the bracket
        if k > 0:
            g3, three = float(sub[k - 1]), vals[k - 1]
        if k < sub.size:
            g1, lone = float(sub[k]), vals[k][np.isfinite(vals[k])][0]
    return g3, three, lone


def response_folds(curve, quantity: str = "alpha", locate: bool = True):
    """The folds of ``curve`` (where the number of steady states changes between 1 and 3) as :class:`RootFold`.

    Where the curve can be evaluated at other speeds (a method ``at(gamma)`` returning a curve of the same kind, or
    None; :class:`beltvib.theory.response.ResponseCurve` has one) and ``locate`` is true, each fold is located
    between its two grid speeds on :data:`_FOLD_ROUNDS` nested sub-grids, so that every page reads the same fold
    speed whatever its grid; otherwise (``locate=False``: a comparison with a curve read on the same grid) it is the
    grid speed on the three-root side."""
    if not isinstance(locate, (bool, np.bool_)):
        raise ValueError(f"locate = {locate!r} is not allowed; allowed: True or False")
    gamma, _, stable = _curve_arrays(curve)
    values = response_values(curve, quantity)
    count = np.sum(np.isfinite(values), axis=1)
    at = getattr(curve, "at", None) if locate else None
    out = []
    for i in range(gamma.size - 1):
        if {int(count[i]), int(count[i + 1])} != {1, 3}:
            continue
        j3, j1 = (i, i + 1) if count[i] == 3 else (i + 1, i)
        three, lone = values[j3], values[j1][np.isfinite(values[j1])][0]
        g3 = float(gamma[j3])
        if callable(at):
            g3, three, lone = _locate_fold(at, quantity, g3, float(gamma[j1]), three, lone)
        # the survivor is the extreme root nearest the lone root; the other two merge at the fold
        ends = [0, 2]
        rel = [abs(np.log(three[e] / lone)) if three[e] > 0 and lone > 0 else abs(three[e] - lone) for e in ends]
        survivor = ends[int(np.argmin(rel))]
        vanishing = 2 - survivor
        out.append(RootFold(gamma=g3, from_value=float(three[vanishing]),
                        to_value=float(three[survivor]), middle_value=float(three[1])))
    return out
