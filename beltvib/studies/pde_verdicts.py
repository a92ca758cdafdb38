"""The verdicts of the chapter "The paper judged by the PDE" from their numbers, and the read-outs they rest on.

* :func:`claim_word`: the reproduction word of a claim tested case by case (``readout.share_verdict``), "undecided"
  where undecided cases could change it; :func:`ordered_claim` for an ordering claim, :func:`claim_from_words` from
  the cases' words (:func:`beltvib.numerics.readout.judged`); :func:`reductions_sentence`: the Fig. 4 verdicts as
  one clause.
* :func:`level_spread`, :func:`reduction_spread`: a number's spread over the truncation levels computed, beyond
  which a verdict is decided; :func:`harmonic_content`, :func:`content_decay` and :func:`monotone`: why the undamped
  references do not converge (the content of a state per harmonic and mode, the sequences over the levels).
* :func:`two_regime_verdict`: "close off resonance, different at resonance" (Fig. 3) from two distances.
* :func:`fold_claim`, :func:`stable_states_claim`, :func:`reached_from_below`: Fig. 2's critical speeds (and the jump
  speeds), its stable and unstable states and its jump by the PDE, each case decided only beyond its resolution;
  :func:`sweep_gap` and :func:`fold_legs` their read-outs of a curve.
* :func:`fig2_structure`: the four statements the paper reads off Fig. 2, tested on a single-mode curve;
  :func:`ms_folds` the folds of a multiple-scales curve.

The study that computes the numbers is :func:`beltvib.studies.pde_claims.paper_by_the_pde`.
"""
from __future__ import annotations

import numpy as np

from ..model.parameters import check_gamma, check_mode_number, check_positive, reject
from ..numerics.readout import as_branches, decided, folds as hb_folds, judged, share_verdict, sweeps, verdict
from ..numerics.readout import response_folds as _folds           # the fold read-out of a ResponseCurve

__all__ = ["claim_word", "ordered_claim", "claim_from_words", "reductions_sentence", "level_spread", "reduction_spread",
           "harmonic_content", "content_decay", "monotone", "two_regime_verdict", "fold_claim", "stable_states_claim",
           "reached_from_below", "sweep_gap", "fold_legs", "ms_folds", "fig2_structure", "JUDGED_WORDS"]

#: the words of :func:`beltvib.numerics.readout.judged` (the reproduction vocabulary), which :func:`claim_from_words`
#: and :func:`reductions_sentence` read
JUDGED_WORDS = ("reproduced", "differs", "undecided")


# ---------------------------------------------------------------------------------------------- verdict words
def claim_word(flags, decided=None) -> str:
    """The reproduction word of a claim tested case by case: "reproduced" when every case holds, "differs" when
    none does, "partly" in between (:func:`beltvib.numerics.readout.share_verdict`); "undecided" when some cases are
    not decided (their margin within the resolution of their numbers) and deciding them could change the word (the
    decided cases all hold, or all fail, or there are none).

    Parameters
    ----------
    flags : sequence of bool, at least one
    decided : sequence of bool, one per flag, optional
        Whether each case is decided (default: all).

    Returns
    -------
    str
    """
    flags = [bool(f) for f in flags]
    if not flags:
        raise reject("flags", "[]", "at least one case")
    known = [True] * len(flags) if decided is None else [bool(d) for d in decided]
    if len(known) != len(flags):
        raise reject("decided", repr(decided), f"one bool per flag ({len(flags)})")
    held = [f for f, k in zip(flags, known) if k]
    if len(held) < len(flags) and len(set(held)) < 2:          # an undecided case could still change the word
        return "undecided"
    return share_verdict(sum(held), len(held), words="reproduction")


def ordered_claim(cases) -> str:
    """The reproduction word of an ordering claim tested case by case (:func:`claim_word`): a case holds when every
    one of its differences is > 0, and is decided when every difference exceeds its spread
    (:func:`beltvib.numerics.readout.decided` against 0) or one that fails does.

    Parameters
    ----------
    cases : sequence of sequences of (difference, spread) pairs, spread >= 0 or inf (never refined)

    Returns
    -------
    str
    """
    cases = [list(c) for c in cases]
    if not cases or any(not c for c in cases):
        raise reject("cases", repr(cases), "at least one case of at least one (difference, spread) pair")
    holds, known = [], []
    for c in cases:
        h = [float(d) > 0 for d, _ in c]
        k = [bool(decided(float(d), 0.0, float(sp))) for d, sp in c]
        holds.append(all(h))
        known.append(all(k) or any(ki and not hi for hi, ki in zip(h, k)))
    return claim_word(holds, known)


def claim_from_words(words) -> str:
    """The reproduction word of a claim from its cases' words ("reproduced", "differs", "undecided", e.g. of
    :func:`beltvib.numerics.readout.judged`), by :func:`claim_word`."""
    words = list(words)
    if not words or any(w not in JUDGED_WORDS for w in words):
        raise reject("words", repr(words), "one or more of 'reproduced', 'differs', 'undecided'")
    return claim_word([w == "reproduced" for w in words], [w != "undecided" for w in words])


def reductions_sentence(words, paper_pct) -> str:
    """The PDE's verdicts on the Fig. 4 reductions as one clause (plain text), its verb from the words: "differ from"
    the paper's numbers when every case differs, "agree with" them when every case is reproduced, "are judged
    against" them otherwise; the word of every case follows (forcing, then E_v), so that no case is summed up by
    another's word.

    Parameters
    ----------
    words : mapping (convention, E_v) -> "reproduced", "differs" or "undecided"
        (:func:`~beltvib.numerics.readout.judged`), at least one.
    paper_pct : mapping E_v -> the paper's reduction (%), one for every E_v of ``words``

    Returns
    -------
    str
    """
    words = dict(words)
    if not words or any(w not in JUDGED_WORDS for w in words.values()):
        raise reject("words", repr(words), "a mapping (convention, E_v) -> one of "
                     + ", ".join(map(repr, JUDGED_WORDS)))
    ev = sorted({float(k[1]) for k in words})
    paper = {float(k): float(v) for k, v in dict(paper_pct).items()}
    if any(e not in paper or not np.isfinite(paper[e]) for e in ev):
        raise reject("paper_pct", repr(paper_pct), f"a finite reduction (%) for every E_v of words ({ev})")
    target = " and ".join(f"{paper[e]:.1f} %" for e in ev)
    kinds = set(words.values())
    verb = ("differ from" if kinds == {"differs"} else "agree with" if kinds == {"reproduced"}
            else "are judged against")
    convs = list(dict.fromkeys(k[0] for k in words))
    cases = "; ".join(f"{c} forcing: " + ", ".join(f"{words[k]} (Eᵥ = {k[1]:g})" for k in words if k[0] == c)
                      for c in convs)
    return (f"the Fig. 4 reductions by the PDE {verb} the paper's {target}, each verdict decided only beyond its "
            f"spread over the truncation levels computed ({cases})")


def level_spread(by_level, extra=0.0) -> float:
    """The spread of a number over the truncation levels computed: the range of its finite values (NaN: no state at
    that level), plus ``extra`` (what inputs known at fewer levels add, e.g. a damped maximum's resolution); inf where
    fewer than two levels have a value (never refined).

    Parameters
    ----------
    by_level : sequence of float
        The number at each level computed, like for like (each value from states of one level).
    extra : float >= 0 or inf

    Returns
    -------
    float
    """
    if isinstance(extra, (bool, str)) or np.ndim(extra) or not float(extra) >= 0:
        raise reject("extra", repr(extra), "a number >= 0 (inf: an input never refined)")
    vals = [float(v) for v in by_level if np.isfinite(v)]
    if len(vals) < 2:
        return float("inf")
    return max(vals) - min(vals) + float(extra)


def reduction_spread(by_level, damped_resolution) -> float:
    """The spread of a reduction (percentage points) over the truncation levels computed: the range of the reduction
    over its undamped references at each level, plus the largest change ``(100 - reduction) * damped_resolution``
    that the damped maximum's relative resolution makes over that range (:func:`level_spread`); inf where the
    reference has fewer than two levels (never refined) or the damped maximum was never refined (inf resolution).

    Parameters
    ----------
    by_level : sequence of float
        The reduction (%) with the undamped reference of each level computed (NaN: no state at that level).
    damped_resolution : float >= 0 or inf
        The relative change of the damped maximum from one level to the next.

    Returns
    -------
    float
    """
    if isinstance(damped_resolution, (bool, str)) or not float(damped_resolution) >= 0:
        raise reject("damped_resolution", repr(damped_resolution), "a number >= 0")
    vals = [float(v) for v in by_level if np.isfinite(v)]
    if len(vals) < 2:
        return float("inf")
    return level_spread(vals, abs(100.0 - min(vals)) * float(damped_resolution))


def harmonic_content(coefficients) -> np.ndarray:
    """The amplitude of each sine mode n in each harmonic h Omega of one harmonic-balance state,
    sqrt(X_hc[n]^2 + X_hs[n]^2).

    Parameters
    ----------
    coefficients : array_like, shape (2H + 1, N)
        [X_0, X_1c, X_1s, ..., X_Hc, X_Hs] (:class:`beltvib.solvers.harmonic_balance.HarmonicBalanceCurve` layout).

    Returns
    -------
    ndarray, shape (H, N): row h - 1, column n - 1
    """
    X = np.asarray(coefficients, float)
    if X.ndim != 2 or X.shape[0] < 3 or X.shape[0] % 2 == 0 or X.shape[1] < 1 or not np.all(np.isfinite(X)):
        raise reject("coefficients", f"an array of shape {X.shape}", "finite coefficients of shape (2H + 1, N), H >= 1")
    return np.hypot(X[1::2], X[2::2])


def content_decay(coefficients, over: str = "harmonic") -> np.ndarray:
    """How the content of a harmonic-balance state falls with the harmonic (``over="harmonic"``: for each h, the
    largest amplitude over the modes) or with the mode (``"mode"``: for each n, the largest over the harmonics),
    relative to the fundamental's amplitude of mode 1 (:func:`harmonic_content`).

    Parameters
    ----------
    coefficients : array_like, shape (2H + 1, N)
    over : {"harmonic", "mode"}

    Returns
    -------
    ndarray, shape (H,) or (N,)
    """
    if over not in ("harmonic", "mode"):
        raise reject("over", repr(over), "'harmonic' or 'mode'")
    A = harmonic_content(coefficients)
    if not A[0, 0] > 0:
        raise reject("coefficients", f"a fundamental of mode 1 of {A[0, 0]!r}", "a state with a fundamental > 0")
    return (A.max(axis=1) if over == "harmonic" else A.max(axis=0)) / A[0, 0]


def monotone(values) -> int:
    """+1 where the finite ``values`` never fall, -1 where they never rise (constant: +1), 0 where they do both (a
    sequence over refinement levels that does both bounds its limit from neither side)."""
    v = np.array([float(x) for x in values if np.isfinite(x)])
    if v.size < 2:
        raise reject("values", repr(list(values)), "at least two finite values")
    d = np.diff(v)
    return 1 if np.all(d >= 0) else (-1 if np.all(d <= 0) else 0)


def two_regime_verdict(off, top, tolerance, top_spread=0.0) -> str:
    """The word of "close off resonance, different at resonance" (Fig. 3): "reproduced" when the relative
    distance ``off`` off resonance is within ``tolerance`` and the ratio ``top`` at the maximum differs from 1 by
    more (both by :func:`beltvib.numerics.readout.verdict`), else "differs"; "undecided" where the margin of ``top``
    is within ``top_spread`` (its spread over the levels computed, inf where it was never refined) and the word
    rests on it.

    Parameters
    ----------
    off : float >= 0, the relative distance of the two models off resonance
    top : float > 0, the ratio of their maxima
    tolerance : float > 0
    top_spread : float >= 0 or inf

    Returns
    -------
    str
    """
    off_word = verdict(1.0 + float(off), 1.0, tolerance)         # close off resonance: within the tolerance
    if off_word != "agrees":
        return "differs"
    top_word = judged(float(top), 1.0, tolerance, top_spread, words="agreement")   # different at resonance
    return {"differs": "reproduced", "agrees": "differs"}.get(top_word, "undecided")


def _check_numbers(name, values, allowed, ok):
    try:
        vals = [float(v) for v in values if not isinstance(v, (bool, str, np.bool_))]
    except (TypeError, ValueError):
        raise reject(name, repr(values), allowed) from None
    if not vals or len(vals) != len(list(values)) or not all(ok(v) for v in vals):
        raise reject(name, repr(values), allowed)
    return vals


def fold_claim(theory, pde, tolerance, resolution) -> str:
    """The reproduction word of "the theory's fold speeds lie within ``tolerance`` of the PDE's", case by case
    (:func:`claim_word`): a case holds where |theory - pde| <= tolerance and is decided where its margin exceeds
    ``resolution`` (:func:`beltvib.numerics.readout.decided`; the largest change of a fold to the next level).

    Parameters
    ----------
    theory, pde : sequences of float, one per case, the same length (NaN: no such fold; the case fails, decided)
    tolerance : float > 0, in gamma
    resolution : float >= 0 or inf

    Returns
    -------
    str
    """
    th = _check_numbers("theory", theory, "speeds, at least one (NaN: no such fold, a case that fails)",
                        lambda v: not v > 1)
    pd = _check_numbers("pde", pde, f"speeds, one per theory value ({len(th)})", lambda v: not v > 1)
    if len(pd) != len(th):
        raise reject("pde", repr(pde), f"one speed per theory value ({len(th)})")
    check_positive("tolerance", tolerance)
    if isinstance(resolution, (bool, str)) or np.ndim(resolution) or not float(resolution) >= 0:
        raise reject("resolution", repr(resolution), "a number >= 0 (inf: not refined)")
    d = [abs(t - p) for t, p in zip(th, pd)]
    return claim_word([x <= tolerance for x in d], [bool(decided(x, tolerance, float(resolution))) for x in d])


def stable_states_claim(loss, gamma_max, spread, legs_ok) -> str:
    """Fig. 2's "in the multi-valued response the intermediate state is unstable, the other two stable" by the PDE,
    one case per curve (:func:`claim_word`): the fold's legs as stated (``legs_ok``: the upper leg of the primary
    fold unstable, the lower one stable, by Floquet) and the large state stable up to ``gamma_max``, i.e. the
    largest stable state (where the large state loses its stability, ``loss``) at the end of the range. A case
    failing on its legs is decided; else it is decided where |loss - gamma_max| exceeds ``spread`` (its change
    between levels, inf where not refined), or where the largest stable state sits at the end at both levels
    (loss >= gamma_max, spread 0).

    Parameters
    ----------
    loss, spread : sequences of float, one per case (spread >= 0 or inf)
    gamma_max : float, the end of the range
    legs_ok : sequence of bool, one per case

    Returns
    -------
    str
    """
    lo = _check_numbers("loss", loss, "speeds 0 < gamma < 1, at least one", lambda v: 0 < v < 1)
    sp = _check_numbers("spread", spread, f"one number >= 0 per loss ({len(lo)})", lambda v: v >= 0)
    legs = [bool(v) for v in legs_ok]
    if not len(sp) == len(legs) == len(lo):
        raise reject("spread", repr(spread), f"spread and legs_ok one per loss ({len(lo)})")
    check_gamma(gamma_max, "gamma_max")
    holds = [lg and v >= gamma_max for lg, v in zip(legs, lo)]
    known = [not lg or (v >= gamma_max and s == 0) or bool(decided(v - gamma_max, 0.0, s))
             for lg, v, s in zip(legs, lo, sp)]
    return claim_word(holds, known)


def reached_from_below(gap, spread, tolerance) -> str:
    """Fig. 2's "the maximum amplitude is attainable only when approached from a lower speed" by the PDE, one case
    per curve (:func:`ordered_claim`): the largest stable amplitude of the sweep down falls short of the sweep up's
    by the relative ``gap`` = 1 - down / up (1 where the sweep down reaches no stable state); a case holds where
    the gap exceeds ``tolerance`` (a peak's tolerance) and is decided where gap - tolerance exceeds ``spread`` (the
    gap's change between levels, inf where not refined).

    Parameters
    ----------
    gap, spread : sequences of float, one per case (spread >= 0 or inf)
    tolerance : float > 0, relative

    Returns
    -------
    str
    """
    gp = _check_numbers("gap", gap, "relative gaps <= 1, at least one (NaN: no sweep; the case fails, decided)",
                        lambda v: not v > 1)
    sp = _check_numbers("spread", spread, f"one number >= 0 per gap ({len(gp)})", lambda v: v >= 0)
    if len(sp) != len(gp):
        raise reject("spread", repr(spread), f"one number >= 0 per gap ({len(gp)})")
    check_positive("tolerance", tolerance)
    return ordered_claim([[(g - float(tolerance), s)] for g, s in zip(gp, sp)])


def sweep_gap(curve) -> float:
    """The relative gap 1 - down / up between the largest stable amplitudes of the sweeps down and up of a curve
    (:func:`beltvib.numerics.readout.sweeps`; 1 where the sweep down reaches no stable state, NaN where the sweep up
    has none to start from)."""
    up, down = sweeps(curve)
    if not np.isfinite(up.peak) or up.peak <= 0:
        return float("nan")                                       # no stable state to start the sweep up from
    return 1.0 - (float(down.peak) / float(up.peak) if np.isfinite(down.peak) else 0.0)


def fold_legs(curve, gamma, k: int = 3) -> bool:
    """Whether the lower fold of ``curve`` nearest ``gamma`` has, over ``k`` points of each leg, its upper leg (the
    intermediate state) unstable and its lower leg stable (the curve's stability flags, e.g. Floquet)."""
    check_mode_number(k, "k")
    fs = [f for f in hb_folds(curve) if f.kind == -1]
    if not fs:
        raise reject("curve", "a curve without a lower fold", "a curve with a lower fold (kind -1)")
    f = min(fs, key=lambda f: abs(f.gamma - float(gamma)))
    b = as_branches(curve)
    idx = b.indices(f.branch)
    p = int(np.flatnonzero(idx == f.index)[0])
    one, other = idx[p + 1:p + 1 + k], idx[max(p - k, 0):p]
    if not one.size or not other.size:
        return False                                              # a fold at a branch end: no leg to read
    upper, lower = (one, other) if b.amplitude[one].mean() > b.amplitude[other].mean() else (other, one)
    return bool((~b.stable[upper]).all() and b.stable[lower].all())


def ms_folds(curve):
    """The folds of a multiple-scales ResponseCurve, in increasing speed
    (:func:`beltvib.numerics.readout.response_folds`'s read-out: the speeds where the number of roots changes)."""
    return sorted(f.gamma for f in _folds(curve))


def fig2_structure(curve) -> dict:
    """The four statements of section 4 about Fig. 2, tested on one undamped multiple-scales curve.

    Parameters
    ----------
    curve : ResponseCurve
        With ``n_roots``, ``amplitude`` and ``stable`` on a speed grid.

    Returns
    -------
    dict
        ``structure`` (one state below a critical speed, three above it, one fold), ``middle`` (the intermediate
        state unstable, the others stable), ``jump`` (the large state continues the single branch from below:
        reached only from lower speeds), bools.
    """
    nr = np.asarray(curve.n_roots)
    if nr.ndim != 1 or nr.size < 2:
        raise reject("curve", f"n_roots of shape {nr.shape}", "a curve of at least two speeds")
    first = int(np.argmax(nr == 3)) if (nr == 3).any() else nr.size
    three = nr == 3
    structure = bool((nr[:first] == 1).all() and (nr[first:] == 3).all() and len(ms_folds(curve)) == 1)
    middle = bool((~curve.stable[three, 1]).all() and curve.stable[three][:, [0, 2]].all()
                  and curve.stable[nr == 1, 0].all())
    jump = bool(0 < first < nr.size and abs(curve.amplitude[first - 1, 0] - curve.amplitude[first, 2])
                < abs(curve.amplitude[first - 1, 0] - curve.amplitude[first, 0]))
    return {"structure": structure, "middle": middle, "jump": jump}
