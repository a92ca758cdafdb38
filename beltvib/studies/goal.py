"""The accuracy goal of a theory against a converged reference: peak within 1 %, both folds within 0.002.

A theory's response curve is read out like its reference (:mod:`beltvib.numerics.readout`: the primary fold pair,
loop and super-harmonic folds passed by; the peak over all branches, located at its speed) and the goal verdict is
a word of :func:`beltvib.numerics.readout.verdict` ("met", "not met"), or "undecided" where a margin it rests on is
within the reference's resolution (:func:`beltvib.numerics.readout.decided`).
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ..numerics import readout
from ..numerics.continuation import check_continuation_options

#: the goal: the peak (relative) and both folds (in gamma) within these of the reference
GOAL = {"peak": 0.01, "lower": 0.002, "upper": 0.002}
QUANTITIES = ("peak", "lower", "upper")


def _check_quantities(name, d):
    if not isinstance(d, dict) or not set(QUANTITIES) <= set(d):
        raise ValueError(f"{name} = {d!r} is not allowed; allowed: a dict with the keys {', '.join(QUANTITIES)}")
    for q in QUANTITIES:
        v = d[q]
        if isinstance(v, (bool, str)) or np.ndim(v) != 0:
            raise ValueError(f"{name}[{q!r}] = {v!r} is not allowed; allowed: a real number")


def summary(curve) -> dict:
    """Peak (over all branches, located at its speed) and the primary fold pair of a response curve.

    Parameters
    ----------
    curve : a result accepted by :func:`beltvib.numerics.readout.as_branches`

    Returns
    -------
    dict
        {"peak", "lower", "upper"}: the largest midspan amplitude and the speeds of the lower and upper fold
        (NaN where the curve has no such fold).
    """
    return readout.peak_and_folds(curve)


def differences(curve, reference: dict) -> dict:
    """A theory curve against the reference's :func:`summary`: peak (relative), lower and upper fold (in gamma).

    A curve whose upper branch does not end on its span (no upper fold) has no peak either: the largest amplitude
    there is the end of the span, not a maximum.

    Parameters
    ----------
    curve : a result accepted by :func:`beltvib.numerics.readout.as_branches`
    reference : dict
        {"peak", "lower", "upper"} of the reference (:func:`summary`), peak > 0.

    Returns
    -------
    dict
        "peak", "lower", "upper": theory minus reference (peak relative); "stable_peak": the largest amplitude of a
        stable state relative to the reference peak (what a sweep reaches; below "peak" when an unstable loop rises
        above the stable branch); "value", "lower_fold", "upper_fold": the theory's own numbers; "n_folds": its
        number of folds (2 for the clean resonance).
    """
    _check_quantities("reference", reference)
    if not float(reference["peak"]) > 0:
        raise ValueError(f"reference['peak'] = {reference['peak']!r} is not allowed; allowed: > 0")
    pair = readout.fold_pair(curve)
    lo, hi = float(pair.lower), float(pair.upper)
    nan = float("nan")
    pk = readout.peak(curve).value if np.isfinite(hi) else nan
    stable_pk = readout.peak(curve, stable_only=True).value if np.isfinite(pk) else nan
    ref_pk = float(reference["peak"])
    return dict(peak=pk / ref_pk - 1, lower=lo - float(reference["lower"]), upper=hi - float(reference["upper"]),
                stable_peak=stable_pk / ref_pk - 1, value=pk, lower_fold=lo, upper_fold=hi, n_folds=int(pair.n_folds))


@dataclass(frozen=True)
class GoalVerdict:
    """The goal verdict of one curve.

    Attributes
    ----------
    met : every quantity within its limit (and no spurious fold where that is required)
    decided : the reference's resolution decides it (no margin it rests on within the resolution)
    word : "met" or "not met" where decided, else "undecided"
    """

    met: bool
    decided: bool
    word: str


def goal_verdict(diffs: dict, resolution: dict, limits: dict | None = None, clean: bool = True) -> GoalVerdict:
    """Whether a theory meets the goal against a reference resolved to ``resolution``.

    Each quantity earns :func:`beltvib.numerics.readout.verdict` (words "goal") of |difference| against its limit.
    Met when every quantity is "met"; decided when every margin ||difference| - limit| exceeds the reference's
    resolution of that quantity.  Not met when a quantity is missing (no upper fold: no peak either) or the curve
    is not ``clean`` (e.g. further folds that the reference does not have), whatever the reference; otherwise
    decided when at least one quantity is "not met" by more than the resolution.

    Parameters
    ----------
    diffs : dict
        {"peak", "lower", "upper"}: theory minus reference (:func:`differences`).
    resolution : dict
        {"peak", "lower", "upper"} >= 0: how far the reference may be from its limit (e.g. the change between its
        last two levels).
    limits : dict, optional
        {"peak", "lower", "upper"} > 0 (default :data:`GOAL`).
    clean : bool
        False: the curve fails the goal for a reason beyond the three numbers (decided).

    Returns
    -------
    GoalVerdict
    """
    limits = dict(GOAL) if limits is None else limits
    _check_quantities("diffs", diffs)
    _check_quantities("resolution", resolution)
    _check_quantities("limits", limits)
    for q in QUANTITIES:
        if not float(resolution[q]) >= 0:
            raise ValueError(f"resolution[{q!r}] = {resolution[q]!r} is not allowed; allowed: >= 0 (inf allowed)")
        if not (np.isfinite(float(limits[q])) and float(limits[q]) > 0):
            raise ValueError(f"limits[{q!r}] = {limits[q]!r} is not allowed; allowed: a finite number > 0")
    if not isinstance(clean, (bool, np.bool_)):
        raise ValueError(f"clean = {clean!r} is not allowed; allowed: True or False")
    if not clean or any(not np.isfinite(float(diffs[q])) for q in QUANTITIES):
        return GoalVerdict(False, True, "not met")
    words = {q: readout.verdict(float(diffs[q]), 0.0, float(limits[q]), relative=False, words="goal")
             for q in QUANTITIES}
    dec = {q: readout.decided(float(diffs[q]), float(limits[q]), float(resolution[q])) for q in QUANTITIES}
    if all(w == "met" for w in words.values()):
        met, decided = True, all(dec.values())
    else:
        met, decided = False, any(words[q] == "not met" and dec[q] for q in QUANTITIES)
    return GoalVerdict(met, decided, ("met" if met else "not met") if decided else "undecided")


# ---------------------------------------------------------------------------------------------- local levels
#: :func:`local_level`: the half width in gamma of each window (doubled once where a feature lies too near an edge)
LOCAL_HALF_WIDTH = 0.002
#: a feature (fold, peak) must lie at least this fraction of the half width inside its window's edges
_EDGE_FRACTION = 0.25


@dataclass(frozen=True)
class LocalLevel:
    """One level of harmonic balance computed near the peak and the primary folds only (:func:`local_level`).

    Attributes
    ----------
    curve : HarmonicBalanceCurve, the branches of every window in one curve (``gamma_span`` the full span; its
        ``notes`` name the windows), or the whole curve where the windows did not hold their features
    summary : dict, {"peak", "lower", "upper"} as :func:`summary` of the whole curve at this level
    windows : tuple of (lo, hi), the spans computed (the full span alone where it fell back)
    local : bool, the windows sufficed (False: the whole span was computed)
    """

    curve: object
    summary: dict
    windows: tuple
    local: bool


def _feature_points(coarse, coarse_summary):
    """{"lower"/"upper"/"peak": (gamma, index)} of the coarse curve: its located folds at the summary's fold speeds
    (the nearest fold point of that kind) and its peak."""
    pk = readout.peak(coarse)
    out = {"peak": (float(pk.gamma), int(pk.index))}
    fl = readout.folds(coarse)
    for name, kind in (("lower", -1), ("upper", +1)):
        cand = [f for f in fl if f.kind == kind]
        if not cand:
            return None
        f = min(cand, key=lambda f: abs(f.gamma - float(coarse_summary[name])))
        out[name] = (float(f.gamma), int(f.index))
    return out


def _windows(span, points, half_width):
    """The windows around the coarse lower fold and around the coarse peak and upper fold (merged where they
    overlap, clipped to the span), each with the features it must hold: [((lo, hi), {name: (gamma, index)})]."""
    lo_f, up_f, pk = points["lower"][0], points["upper"][0], points["peak"][0]
    want = [((lo_f - half_width, lo_f + half_width), {"lower": points["lower"]}),
            ((min(pk, up_f) - half_width, max(pk, up_f) + half_width),
             {"upper": points["upper"], "peak": points["peak"]})]
    want.sort(key=lambda w: w[0][0])
    out = []
    for (a, b), feats in want:
        a, b = max(a, span[0]), min(b, span[1])
        if out and a <= out[-1][0][1]:
            (a0, b0), f0 = out[-1]
            out[-1] = ((a0, max(b0, b)), {**f0, **feats})
        else:
            out.append(((a, b), feats))
    return out


def _seeds(coarse, window, feats):
    """Coarse states (gamma, coefficients) inside the window on both sides of each feature along its branch: the
    farthest inside along the branch (a fold moves from one level to the next; a state near the window's edge
    still has a neighbour on the finer level)."""
    g = np.asarray(coarse.gamma, float)
    a, b = window
    out = []
    for _, i in feats.values():
        idx = np.flatnonzero(coarse.branch == coarse.branch[i])
        j = int(np.searchsorted(idx, i))
        for step in (-1, 1):
            pick, k = None, j + step
            while 0 <= k < idx.size and a < g[idx[k]] < b:
                pick, k = idx[k], k + step
            if pick is not None:
                out.append((float(g[pick]), coarse.coefficients[pick]))
    return out


def _join(curves, span, note):
    """The branches of several curves of one level as one curve (branches renumbered, ``note`` added)."""
    from dataclasses import replace

    first = curves[0]
    offs = np.cumsum([0] + [c.n_branches for c in curves[:-1]])
    cat = lambda f: np.concatenate([getattr(c, f) for c in curves])
    return replace(first, gamma=cat("gamma"), midspan_amplitude=cat("midspan_amplitude"),
                   max_amplitude=cat("max_amplitude"), stable=cat("stable"), floquet_max=cat("floquet_max"),
                   branch=np.concatenate([c.branch + o for c, o in zip(curves, offs)]), is_fold=cat("is_fold"),
                   tangent_gamma=cat("tangent_gamma"), residual=cat("residual"),
                   midspan_harmonics=cat("midspan_harmonics"), coefficients=cat("coefficients"), folds=cat("folds"),
                   fold_amplitude=cat("fold_amplitude"),
                   fold_branch=np.concatenate([c.fold_branch + o for c, o in zip(curves, offs)]),
                   converged=all(c.converged for c in curves), messages=sum((c.messages for c in curves), ()),
                   notes=(note,) + sum((c.notes for c in curves), ()), gamma_span=tuple(span),
                   n_seeds=sum(c.n_seeds for c in curves))


def local_read(curves, windows, half_width):
    """The summary read from the window curves, or None where a feature is missing or too near a window's edge:
    each fold the located fold of its kind nearest the coarse one, the peak the largest amplitude of its window."""
    out = {}
    margin = _EDGE_FRACTION * half_width
    for c, ((a, b), feats) in zip(curves, windows):
        if not c.converged or c.gamma.size < 3:
            return None
        inside = lambda x: a + margin <= x <= b - margin
        fl = readout.folds(c)
        for name, kind in (("lower", -1), ("upper", +1)):
            if name in feats:
                cand = [f for f in fl if f.kind == kind]
                if not cand:
                    return None
                f = min(cand, key=lambda f: abs(f.gamma - feats[name][0]))
                if not inside(f.gamma):
                    return None
                out[name] = float(f.gamma)
        if "peak" in feats:
            pk = readout.peak(c)
            if pk.at_end or not inside(pk.gamma):
                return None
            out["peak"] = float(pk.value)
    return out if set(out) == set(QUANTITIES) else None


def local_level(params, gamma_span, coarse, coarse_summary: dict, n_modes: int, harmonics: int,
                half_width: float = LOCAL_HALF_WIDTH, **kw) -> LocalLevel:
    """One finer level of harmonic balance near the peak and the primary folds only, seeded from a coarser level.

    The peak and the primary fold pair of a resonance (:func:`summary`) move little from one level (N, H) to the
    next, so the finer level is continued only on windows of +-``half_width`` in gamma around the coarse lower
    fold and around the coarse peak and upper fold (merged where they overlap), each started from the coarse
    states there (``seed_states`` of :func:`beltvib.solvers.harmonic_balance.continuation`).  Each fold is the
    located fold of its kind nearest the coarse one, the peak the largest amplitude of its window: the numbers
    :func:`summary` reads from the whole curve.  Where a window does not hold its feature at least a quarter of
    ``half_width`` inside its edges (or a branch stops early), the windows are doubled once, then the whole span
    is computed (``local`` False).

    Parameters
    ----------
    params : BeltParameters
    gamma_span : (float, float)
        The whole span (the windows are clipped to it).
    coarse : HarmonicBalanceCurve
        The coarser level (a whole curve, or the ``curve`` of a :class:`LocalLevel`).
    coarse_summary : dict
        Its {"peak", "lower", "upper"} (:func:`summary`, or the ``summary`` of a :class:`LocalLevel`).
    n_modes, harmonics : int
        The finer level.
    half_width : float
        Half width of each window in gamma, 0 < half_width < 0.1.
    **kw
        Passed to :func:`beltvib.solvers.harmonic_balance.continuation` (e.g. ``options``, ``stability``).

    Returns
    -------
    LocalLevel
    """
    from ..solvers.harmonic_balance import ContinuationWarning, continuation

    _check_quantities("coarse_summary", coarse_summary)
    if np.ndim(half_width) or isinstance(half_width, (bool, str)) or not 0 < float(half_width) < 0.1:
        raise ValueError(f"half_width = {half_width!r} is not allowed; allowed: 0 < half_width < 0.1")
    if not all(hasattr(coarse, f) for f in ("gamma", "branch", "coefficients", "is_fold")):
        raise ValueError(f"coarse = {type(coarse).__name__} is not allowed; allowed: a HarmonicBalanceCurve")
    if not all(np.isfinite(float(coarse_summary[q])) for q in QUANTITIES):
        w = ()
    else:
        w = (float(half_width), 2.0 * float(half_width))
    span = tuple(float(v) for v in gamma_span)
    points = _feature_points(coarse, coarse_summary) if w else None
    for hw in w if points else ():
        windows = _windows(span, points, hw)
        seeds = [_seeds(coarse, win, feats) for win, feats in windows]
        if not all(seeds):
            continue
        with warnings.catch_warnings():     # a window that fails is an attempt: wider windows, then the span
            warnings.simplefilter("ignore", ContinuationWarning)
            quiet = {**kw, "options": check_continuation_options(kw.get("options")).replace(on_failure="warn")}
            curves = [continuation(params, win, n_modes=n_modes, harmonics=harmonics, seed_states=s, **quiet)
                      for (win, _), s in zip(windows, seeds)]
        read = local_read(curves, windows, hw)
        if read is not None:
            spans = tuple(win for win, _ in windows)
            note = (f"computed near the peak and the primary folds only, on gamma in "
                    + ", ".join(f"[{a:.6f}, {b:.6f}]" for a, b in spans)
                    + f", seeded from the level (N, H) = ({coarse.n_modes}, {coarse.harmonics})")
            return LocalLevel(_join(curves, span, note), read, spans, True)
    whole = continuation(params, span, n_modes=n_modes, harmonics=harmonics, **kw)
    return LocalLevel(whole, summary(whole), (span,), False)
