"""Direct numerical simulation against multiple scales: the comparisons of the ``validation_dns`` chapter.

A DNS sweep (:class:`~beltvib.solvers.simulate.SweepResult`) gives one steady state per speed; a multiple-scales
curve (:class:`~beltvib.theory.response.ResponseCurve`) gives up to three roots alpha_k of the frequency-response
equation (44) per speed, of which the midspan amplitude is alpha_k |psi_k(1/2)| = sqrt(2) alpha_k (eq. 64).
The functions here put the two side by side:

* :func:`speed_grid`: the speeds lo, lo + step, ..., hi of a sweep, rounded to 6 decimals.
* :func:`sweep_pair`: the DNS sweeps of one belt up and down a speed grid (:func:`beltvib.solvers.simulate.sweep`).
* :func:`sweep_peak`, :func:`stable_peak`: the largest converged DNS amplitude, the largest stable
  multiple-scales amplitude, each with its speed; :func:`located_sweep_peak`: the DNS peak located at its speed
  between the sweep's speeds (DNS solves), not at a grid speed.
* :func:`sweep_jump`, :func:`fold_speeds`, :func:`format_bracket`: the jumps of a sweep (the DNS's
  folds; :func:`jump_bracket` as numbers (lo, hi), :func:`bracket_text` as text) and the folds of the
  multiple-scales curve (where the number of roots of (44) changes 1 <-> 3).
* :func:`matched_ratio`: DNS / multiple scales at each DNS speed, against the stable root nearest (in log).
* :func:`comparison_row`: one row of the chapter's error table (peak, folds, errors off resonance).
* :func:`match_folds`: each fold of one curve paired with the nearest unused fold of another (multiple
  scales against harmonic balance), and the folds left over.
* :func:`failed_near_jumps`: how many non-converged DNS speeds sit next to a jump.
* :func:`largest_stable_state`: (alpha_k, theta_k) of the largest stable root of (44) at one speed.
* :func:`steady_harmonic`, :func:`shape_residual`, :func:`relative_difference`: the h-th harmonic of a DNS
  steady state along the span, how far a shape is from a multiple of another, and max |a - b| / max |b|
  (the first-order correction against DNS and against the direct solve).
* :func:`markdown_table`: rows of dicts as a Markdown table (the symbols as letters).

Public functions validate their arguments (``ValueError`` naming the parameter); the helpers they call
are unchecked.
"""
from __future__ import annotations

import numpy as np

from ..model.parameters import reject, check_choice, check_gamma, check_params, check_positive
from ..model.problem import BeltProblem
from ..io.plotting import plain_symbols
from ..numerics.readout import response_folds as folds
from ..numerics.readout import response_peak, response_values
from ..theory.response import response
from ..solvers.simulate import sweep

__all__ = ["speed_grid", "sweep_pair", "sweep_peak", "located_sweep_peak", "stable_peak", "sweep_jump", "fold_speeds",
           "format_bracket", "jump_bracket", "bracket_text", "matched_ratio", "multiple_scales_values",
           "comparison_row", "failed_near_jumps",
           "match_folds", "largest_stable_state", "steady_harmonic", "shape_residual", "relative_difference",
           "markdown_table", "JUMP_KINDS", "JUMP_RATIO"]

#: the kinds of jump of :func:`sweep_jump`: "down" (of an up sweep past the upper fold), "up" (of a down sweep
#: past the lower fold)
JUMP_KINDS = ("down", "up")
#: a jump is a change of the midspan amplitude by more than this factor between consecutive converged speeds
JUMP_RATIO = 2.0
_DIRECTIONS = ("up", "down")


def _check_has(obj, name, attrs, allowed):
    """``obj`` if it has every attribute of ``attrs`` (duck typing), else ValueError naming ``name``."""
    if not all(hasattr(obj, a) for a in attrs):
        raise reject(name, repr(type(obj).__name__), allowed)
    return obj


def _check_sweep(result, name="result"):
    return _check_has(result, name, ("gamma", "midspan_amplitude", "converged", "jumps"),
                      "a beltvib.solvers.simulate.SweepResult")


def _check_curve(curve, name="curve"):
    return _check_has(curve, name, ("gamma", "amplitude", "stable"), "a beltvib.theory.response.ResponseCurve")


def speed_grid(lo, hi, step):
    """The speeds lo, lo + step, ... up to hi (included when on the grid), rounded to 6 decimals.

    ``0 < lo < hi < 1`` (eq. 6 needs gamma < 1) and ``step > 0``."""
    check_gamma([lo, hi], "lo/hi")
    if not 0 < lo < hi:
        raise ValueError(f"lo/hi = {(lo, hi)!r} is not allowed; allowed: 0 < lo < hi < 1")
    check_positive("step", step)
    return np.round(np.arange(lo, hi + 0.5 * step, step), 6)


def sweep_pair(problem, gamma, directions=("up", "down"), **options) -> dict:
    """{direction: SweepResult}: DNS sweeps of ``problem`` (a BeltProblem or BeltParameters) over the speeds
    ``gamma`` in each of ``directions`` ("up", "down"), each continuing its steady state from speed to speed;
    ``options`` go to :func:`beltvib.solvers.simulate.sweep` (n_modes, options, refine, ...), which checks them."""
    if isinstance(directions, str) or not directions or not set(directions) <= set(_DIRECTIONS) \
            or len(set(directions)) != len(directions):
        raise reject("directions", repr(directions), 'distinct entries of ("up", "down"), at least one')
    return {d: sweep(problem, gamma, direction=d, **options) for d in directions}


def _sweep_peak(result):
    i = int(np.nanargmax(np.where(result.converged, result.midspan_amplitude, np.nan)))
    return float(result.midspan_amplitude[i]), float(result.gamma[i])


def sweep_peak(result):
    """(amplitude, gamma): the largest midspan amplitude of the converged states of a DNS sweep and its speed."""
    _check_sweep(result)
    if not np.any(np.asarray(result.converged)):
        raise reject("result", "a sweep without converged states", "a sweep with at least one converged state")
    return _sweep_peak(result)


def _located_sweep_peak(result, xatol, options):
    from scipy.optimize import minimize_scalar

    from ..solvers.simulate import ShootingOptions, steady_state

    conv = np.flatnonzero(result.converged)
    amp = np.where(result.converged, result.midspan_amplitude, -np.inf)
    i = int(np.argmax(amp))
    k = int(np.flatnonzero(conv == i)[0])
    g_i, a_i = float(result.gamma[i]), float(result.midspan_amplitude[i])
    near = [float(result.gamma[conv[j]]) for j in (k - 1, k + 1) if 0 <= j < conv.size]
    lo, hi = min(near + [g_i]), max(near + [g_i])
    if hi - lo <= xatol:
        return a_i, g_i, 0
    seeds = [(g_i, np.asarray(result.states[i]), a_i)]           # states on the peak's branch
    problem = BeltProblem(result.params, model=result.model, viscous=result.viscous,
                          slope=getattr(result, "slope", "w"))
    shooting = ShootingOptions(h_omega=result.h_omega) if options is None else options
    n = 0

    def minus_amplitude(g):
        nonlocal n
        y0 = min(seeds, key=lambda t: abs(t[0] - g))[1]
        st = steady_state(problem, float(g), result.n_modes, y0=y0, options=shooting)
        n += 1
        if not st.converged:
            return 0.0
        a = float(st.midspan_amplitude)
        if a > a_i / JUMP_RATIO:                                    # still on the peak's branch
            seeds.append((float(g), np.asarray(st.y0), a))
        return -a

    minimize_scalar(minus_amplitude, bounds=(lo, hi), method="bounded", options={"xatol": xatol})
    g_best, _, a_best = max(seeds, key=lambda t: t[2])
    return float(a_best), float(g_best), n


def located_sweep_peak(result, xatol: float = 2e-5, options=None):
    """(amplitude, gamma, solves): the largest midspan amplitude of the branch a DNS sweep peaks on, at its speed.

    The largest converged state of the sweep (:func:`sweep_peak`) lies on a grid speed; the peak lies between
    its converged neighbours.  There it is located by bounded Brent (``scipy.optimize.minimize_scalar``, to
    ``xatol`` in gamma) on DNS steady states (:func:`beltvib.solvers.simulate.steady_state` with the sweep's n_modes,
    model, viscous, slope and ``options``), each started from the state nearest in speed found on the peak's branch;
    a state that leaves that branch (past its fold: an amplitude down by more than :data:`JUMP_RATIO`) counts only
    as a smaller value.

    Parameters
    ----------
    result : SweepResult
        A sweep with at least one converged state and its ``states``.
    xatol : float
        Tolerance of the peak's speed, 0 < xatol < 0.01.
    options : ShootingOptions, optional
        Of the DNS solves (default: the defaults with the sweep's ``h_omega``).

    Returns
    -------
    (float, float, int)
        The peak amplitude, its speed and the number of DNS solves it took.
    """
    _check_sweep(result)
    _check_has(result, "result", ("states", "params", "n_modes", "model", "viscous", "h_omega"),
               "a beltvib.solvers.simulate.SweepResult")
    if not np.any(np.asarray(result.converged)):
        raise reject("result", "a sweep without converged states", "a sweep with at least one converged state")
    if np.ndim(xatol) or isinstance(xatol, (bool, str)) or not 0 < float(xatol) < 0.01:
        raise reject("xatol", repr(xatol), "0 < xatol < 0.01")
    return _located_sweep_peak(result, float(xatol), options)


def stable_peak(curve, quantity: str = "midspan"):
    """(value, gamma): the largest stable multiple-scales value of ``curve`` (``quantity`` of
    :func:`beltvib.numerics.readout.response_values`: alpha_k, or alpha_k |psi_k| at midspan or at its peak, eq. 64)
    and its speed, located between the grid speeds (:func:`beltvib.numerics.readout.response_peak`, which refuses a
    curve without a stable state)."""
    _check_curve(curve)
    return response_peak(curve, quantity)


def _sweep_jump(result, kind):
    js = [j for j in result.jumps(JUMP_RATIO) if (j[3] < j[2]) == (kind == "down")]
    return max(js, key=lambda j: max(j[2], j[3]) / min(j[2], j[3])) if js else None


def sweep_jump(result, kind: str):
    """The largest jump ``kind`` ("down": the amplitude falls, "up": it rises) of a DNS sweep, as
    (gamma_before, gamma_after, amplitude_before, amplitude_after) in the order visited; None if there is none.
    Jumps are changes by more than :data:`JUMP_RATIO` between consecutive converged speeds
    (:meth:`~beltvib.solvers.simulate.SweepResult.jumps`); the largest is the one of largest ratio."""
    _check_sweep(result)
    check_choice("kind", kind, JUMP_KINDS)
    return _sweep_jump(result, kind)


def _fold_speeds(curve, quantity="midspan"):
    fl = sorted(f.gamma for f in folds(curve, quantity))
    return (fl[0], fl[-1]) if len(fl) >= 2 else (float("nan"), float("nan"))


def fold_speeds(curve, quantity: str = "midspan"):
    """(lower, upper): the speeds of the lowest and highest fold of a multiple-scales curve (where the number
    of real roots of (44) changes between 1 and 3, :func:`beltvib.numerics.readout.response_folds`); (nan, nan)
    with fewer than two folds."""
    _check_curve(curve)
    check_choice("quantity", quantity, ("alpha", "midspan", "peak"))
    return _fold_speeds(curve, quantity)


def format_bracket(jump) -> str:
    """A jump (as :func:`sweep_jump` returns it) as the speed bracket "0.2400-0.2425", low speed first
    whatever the sweep direction; "none" for None."""
    if not jump:
        return "none"
    if len(jump) < 2 or not all(np.isfinite(float(g)) for g in jump[:2]):
        raise reject("jump", repr(jump), "None or (gamma_before, gamma_after, ...) with finite speeds")
    return "{:.4f}-{:.4f}".format(*sorted(jump[:2]))


def jump_bracket(jump):
    """(lo, hi): the speeds of a jump (as :func:`sweep_jump` returns it), low first whatever the sweep
    direction; (nan, nan) for None (no jump)."""
    if not jump:
        return (float("nan"), float("nan"))
    if len(jump) < 2 or not all(np.isfinite(float(g)) for g in jump[:2]):
        raise reject("jump", repr(jump), "None or (gamma_before, gamma_after, ...) with finite speeds")
    lo, hi = sorted(float(g) for g in jump[:2])
    return (lo, hi)


def bracket_text(bracket) -> str:
    """A jump bracket (lo, hi) of :func:`jump_bracket` as "0.2400-0.2425" (the text of :func:`format_bracket`);
    "none" for (nan, nan), "not swept" for None."""
    if bracket is None:
        return "not swept"
    if isinstance(bracket, str) or len(bracket) != 2:
        raise reject("bracket", repr(bracket), "None or (lo, hi)")
    lo, hi = (float(g) for g in bracket)
    if np.isnan(lo) and np.isnan(hi):
        return "none"
    if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
        raise reject("bracket", repr(bracket), "(lo, hi) with finite lo <= hi, (nan, nan) or None")
    return f"{lo:.4f}-{hi:.4f}"


def _matched_ratio(result, values, stable):
    out = np.full(result.gamma.size, np.nan)
    for i, a in enumerate(result.midspan_amplitude):
        cand = np.where(stable[i] & np.isfinite(values[i]), values[i], np.nan)
        if np.all(np.isnan(cand)):
            continue
        j = np.nanargmin(np.abs(np.log(cand / a)))
        out[i] = a / cand[j]
    return out


def matched_ratio(result, values, stable):
    """DNS / multiple scales at each speed of a DNS sweep: its midspan amplitude over the stable
    multiple-scales value nearest to it in log (the branch the sweep is on); nan where no root is stable.

    ``values``, ``stable``: (n, 3) multiple-scales midspan values and stability at the sweep's n speeds
    (:func:`multiple_scales_values`)."""
    _check_sweep(result)
    values, stable = np.asarray(values, float), np.asarray(stable, bool)
    n = np.asarray(result.gamma).size
    if values.ndim != 2 or values.shape[0] != n or stable.shape != values.shape:
        raise reject("values/stable", f"shapes {values.shape}/{stable.shape}",
                      f"two arrays of the same shape (n, m) with n = {n} speeds of the sweep")
    return _matched_ratio(result, values, stable)


def multiple_scales_values(params, gamma, k: int = 1, model: str = "full", viscous: str = "derived",
                           quantity: str = "midspan"):
    """(values, stable): the multiple-scales ``quantity`` of mode k at the speeds ``gamma`` (roots of (44),
    eq. 64 for the midspan value) and their stability, each (n, 3); the input of :func:`matched_ratio`."""
    c = response(params, gamma, k=k, model=model, viscous=viscous)
    return response_values(c, quantity), c.stable


def comparison_row(label: str, params, sweeps, curve, off_resonance_gammas=(), model: str = "full",
                   viscous: str = "derived", locate_peak: bool = False) -> dict:
    """One row of the DNS-vs-multiple-scales error table.

    ``sweeps``: {"up": SweepResult[, "down": SweepResult]} of ``params``; ``curve``: the multiple-scales
    ResponseCurve of the same belt. The row holds the DNS and multiple-scales peaks (midspan, eq. 64) and
    their speeds, the peak error DNS / MS - 1, the DNS jump brackets (lo, hi) of :func:`jump_bracket` (numbers;
    (nan, nan) for no jump, None for the down sweep if not swept; :func:`bracket_text` writes them) against the
    multiple-scales folds, and
    at each speed of ``off_resonance_gammas`` that the up sweep visited the error DNS / MS - 1 against the
    largest root of (44) there (nan if the sweep did not visit it).  ``locate_peak=True``: the DNS peak at its
    speed (:func:`located_sweep_peak`, DNS solves between the sweep's speeds), not at the sweep's largest grid
    speed; the row then also holds "DNS peak on the grid" and its speed."""
    if not isinstance(label, str):
        raise reject("label", repr(label), "a string")
    check_params(params)
    if not isinstance(sweeps, dict) or "up" not in sweeps or not set(sweeps) <= {"up", "down"}:
        raise reject("sweeps", repr(sweeps), 'a dict {"up": SweepResult} or {"up": ..., "down": ...}')
    for d, r in sweeps.items():
        _check_sweep(r, f"sweeps[{d!r}]")
    _check_curve(curve)
    off = list(off_resonance_gammas)
    if off:
        check_gamma(off, "off_resonance_gammas")
    if not isinstance(locate_peak, (bool, np.bool_)):
        raise reject("locate_peak", repr(locate_peak), "True or False")
    up, down = sweeps["up"], sweeps.get("down")
    a_grid, g_grid = _sweep_peak(up)
    a_dns, g_dns = _located_sweep_peak(up, 2e-5, None)[:2] if locate_peak else (a_grid, g_grid)
    a_ms, g_ms = response_peak(curve, "midspan")
    lo, hi = _fold_speeds(curve)
    j_down, j_up = _sweep_jump(up, "down"), (_sweep_jump(down, "up") if down is not None else None)
    row = {"case": label, "DNS peak": a_dns, "at gamma": g_dns, "MS peak": a_ms, "MS at gamma": g_ms,
           "peak error": a_dns / a_ms - 1,
           "DNS jump down (up sweep)": jump_bracket(j_down), "MS upper fold": hi,
           "DNS jump up (down sweep)": jump_bracket(j_up) if down is not None else None, "MS lower fold": lo}
    if locate_peak:
        row.update({"DNS peak on the grid": a_grid, "at grid gamma": g_grid})
    for g in off:       # off resonance: one root; a DNS speed at g (else not computed)
        i = int(np.argmin(np.abs(up.gamma - g)))
        if abs(up.gamma[i] - g) > 1e-9:
            row[f"error at {g:.2f}"] = float("nan")
            continue
        vals, _ = multiple_scales_values(params, [up.gamma[i]], model=model, viscous=viscous)
        row[f"error at {g:.2f}"] = float(up.midspan_amplitude[i] / np.nanmax(vals[0]) - 1)
    return row


def failed_near_jumps(results, margin) -> int:
    """How many non-converged speeds of the sweeps ``results`` lie within ``margin`` of one of that sweep's
    jumps (the states a sweep misses next to a fold)."""
    check_positive("margin", margin)
    n = 0
    for k, r in enumerate(results):
        _check_sweep(r, f"results[{k}]")
        js = r.jumps(JUMP_RATIO)
        for i in np.flatnonzero(~np.asarray(r.converged)):
            n += any(min(j[0], j[1]) - margin <= r.gamma[i] <= max(j[0], j[1]) + margin for j in js)
    return n


def match_folds(reference, candidates):
    """(matched, rest): pair each fold speed of ``reference`` with the nearest unused one of ``candidates``
    (greedy, closest pairs first); ``matched[i]`` is the partner of ``reference[i]`` (nan if none is left),
    ``rest`` the candidates nobody took, in their order. E.g. the folds of a multiple-scales curve against
    those of a harmonic-balance curve, whose extra folds (super-harmonic resonances) end up in ``rest``."""
    ref = [float(g) for g in check_gamma(np.atleast_1d(np.asarray(reference, float)), "reference")] \
        if len(reference) else []
    free = [float(g) for g in check_gamma(np.atleast_1d(np.asarray(candidates, float)), "candidates")] \
        if len(candidates) else []
    pairs = {}
    for _, i, j in sorted((abs(a - b), i, j) for i, a in enumerate(ref) for j, b in enumerate(free)):
        if i not in pairs and j not in pairs.values():
            pairs[i] = j
    matched = [free[pairs[i]] if i in pairs else float("nan") for i in range(len(ref))]
    rest = [g for j, g in enumerate(free) if j not in pairs.values()]
    return matched, rest


def largest_stable_state(params, gamma, k: int = 1, model: str = "full", viscous: str = "derived"):
    """(alpha, theta): amplitude and phase of the largest stable steady state of mode k at one speed (the
    roots of the frequency-response equation (44) with the phase (45); beltvib.theory.response). ``ValueError``
    naming ``gamma`` if no root is stable there."""
    if np.ndim(gamma) != 0:
        raise reject("gamma", repr(gamma), "one speed 0 <= gamma < 1")
    c = response(params, [gamma], k=k, model=model, viscous=viscous)
    amp = np.where(c.stable[0], c.amplitude[0], np.nan)
    if np.all(np.isnan(amp)):
        raise reject("gamma", repr(gamma), "a speed with a stable steady state")
    j = int(np.nanargmax(amp))
    return float(c.amplitude[0, j]), float(c.phase[0, j])


def steady_harmonic(state, h: int, xi):
    """c_h(xi) = <v(xi, tau) e^{-i h Omega tau}>_tau: the complex amplitude of the h-th harmonic of a DNS
    steady state (:class:`beltvib.solvers.simulate.SteadyState`) at the points ``xi`` of the span (v = 2 Re sum_h c_h
    e^{i h Omega tau}, so 2 |c_h| is the amplitude of that harmonic)."""
    _check_has(state, "state", ("model", "q", "tau"), "a beltvib.solvers.simulate.SteadyState")
    from ..model.parameters import check_mode_number
    h = check_mode_number(h, "h")
    xi = np.asarray(xi, float)
    if xi.ndim != 1 or np.any(~np.isfinite(xi)) or np.any((xi < 0) | (xi > 1)):
        raise reject("xi", "an array outside [0, 1]" if xi.ndim == 1 else repr(xi), "a 1-d array in 0 <= xi <= 1")
    v = state.model.displacement(state.q, xi)
    return np.mean(v * np.exp(-1j * h * state.model.Omega * state.tau)[:, None], axis=0)


def _as_profiles(name_a, a, name_b, b):
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape or a.size == 0:
        raise reject(f"{name_a}/{name_b}", f"shapes {a.shape}/{b.shape}", "two non-empty arrays of the same shape")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise reject(f"{name_a}/{name_b}", "arrays with non-finite entries", "finite arrays")
    return a, b


def shape_residual(ref, trial) -> float:
    """max |ref - s trial| / max |ref| with s the least-squares (complex) factor: how far the shape ``ref`` is
    from a multiple of ``trial`` (0: the same shape, whatever the amplitude and phase)."""
    ref, trial = _as_profiles("ref", ref, "trial", trial)
    if not np.any(trial) or not np.any(ref):
        raise reject("ref/trial", "a zero profile", "profiles that are not identically zero")
    s = np.vdot(trial, ref) / np.vdot(trial, trial)
    return float(np.max(np.abs(ref - s * trial)) / np.max(np.abs(ref)))


def relative_difference(a, b) -> float:
    """max |a - b| / max |b| (b the reference, not identically zero)."""
    a, b = _as_profiles("a", a, "b", b)
    if not np.any(b):
        raise reject("b", "an identically zero reference", "a reference that is not identically zero")
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def _table_cell(text: str) -> str:
    """``text`` safe in a Markdown table cell: a ``|`` would end the cell, so it is escaped (``\\|``) in
    text and written ``\\vert`` in math (``$...$``)."""
    parts = text.split("$")
    return "$".join(p.replace("|", r"\vert ") if i % 2 else p.replace("|", r"\|") for i, p in enumerate(parts))


def markdown_table(rows, formats=None) -> str:
    """Rows (dicts with the same keys) as a Markdown table: strings as they are, non-finite floats as "n/a"
    (not computed), other values through ``formats[key]`` (a str.format pattern, default "{}"); symbols as
    letters (:func:`beltvib.io.plotting.plain_symbols`); a ``|`` in a header or cell is escaped."""
    if not isinstance(rows, (list, tuple)) or not rows or not all(isinstance(r, dict) for r in rows):
        raise reject("rows", repr(rows)[:60], "a non-empty list of dicts")
    formats = {} if formats is None else formats
    if not isinstance(formats, dict):
        raise reject("formats", repr(formats), "a dict {column: format pattern}")
    keys = list(rows[0])
    lines = ["| " + " | ".join(_table_cell(plain_symbols(k)) for k in keys) + " |", "|" + "---|" * len(keys)]
    for r in rows:
        lines.append("| " + " | ".join("n/a" if isinstance(r[k], float) and not np.isfinite(r[k])
                                       else _table_cell(plain_symbols(r[k])) if isinstance(r[k], str)
                                       else formats.get(k, "{}").format(r[k]) for k in keys) + " |")
    return "\n".join(lines)
