"""Validity maps: where first-order multiple scales can be trusted, against converged harmonic balance.

A grid of belts (E_e, E_v, forcing scale s: e_1 = s e_1^paper) is computed point by point, each point a Dask task.
At every point three curves over the speed span are read the same way, as the *peak* (largest midspan amplitude
max_tau |w(1/2, tau)|) and the two *fold speeds* of the primary resonance (``fold_upper``, the jump down of a sweep
up; ``fold_lower``, the jump up of a sweep down; :func:`beltvib.numerics.readout.fold_pair`):

* ``ms-single``: single-mode multiple scales, the cubic (44) (:func:`beltvib.theory.response.response`);
* ``ms-multi``: the multi-mode slow flow (37') over {1, 3, ..., 2M + 1}
  (:func:`beltvib.theory.multimode.continuation`), M = ``mm_order`` or converged in M at every point;
* ``hb``: harmonic balance of the Galerkin model at (N, H) = :data:`HB_DEFAULT`, the reference.

The reference is computed again at (N, H) + :data:`HB_REFINE` near its peak and folds; its change (``ref_change_*``)
estimates its error, ``ref_meets_tol`` says whether all three changes are below :data:`REF_TOL`, and a theory's
error (``peak_error`` relative, ``fold_*_error`` in gamma) is *resolved* (``*_resolved``) where it exceeds
:data:`RESOLVE_FACTOR` times that change (:func:`resolved`).  Why twice, and how the curves are read, is in the
book, "How the solvers work", section "Validity maps".  With E_v = 0 (or a peak on the span's boundary) there is no
peak and no upper fold inside the span: both are NaN; a curve without folds has NaN fold speeds.

Main entry points
-----------------
:func:`validity_map` -> :class:`ValidityMap`
    the whole grid of a :class:`MapSettings` (the axes, the span, the reference's (N, H) and its refinement);
    ``scheduler="serial"`` (this process), ``"local"`` (a :class:`distributed.LocalCluster`,
    closed afterwards) or a scheduler's address.  Where the caller occupies the cluster's only thread (a task on a
    worker, or ``own_worker``), the map is computed serially with a warning.  Results are put in grid order, so the
    table (:meth:`ValidityMap.to_csv`) has the same bytes however it ran.  The module reads no environment variable.
:func:`point_summary`
    one grid point, serially (what each task runs).
"""
from __future__ import annotations

import functools
import itertools
import os
import warnings
from dataclasses import dataclass

import numpy as np

from ..model.parameters import BeltParameters, check_choice, check_mode_number, check_speed_span, reject
from ..io.tables import write_csv
from ..numerics import readout
from ..numerics.readout import converged_reference

__all__ = ["MapSettings", "validity_map", "point_summary", "ValidityMap", "METHODS", "COLUMNS", "QUANTITIES",
           "HB_DEFAULT", "HB_REFINE", "REF_TOL", "RESOLVE_FACTOR",
           "resolved", "REF_LEVELS", "MM_N_GAMMA", "MM_N_SEEDS", "curve_summary", "local_cluster"]

METHODS = ("ms-single", "ms-multi", "hb")
_CSV_FORMAT = "%.9e"       # below the Newton tolerance of the solvers: the same bytes from any process
QUANTITIES = ("peak", "fold_upper", "fold_lower")
COLUMNS = ("Ee", "Ev", "forcing_scale", "e1", "r1", "method", "n_modes", "harmonics", "mm_order",
           "peak", "peak_gamma", "fold_upper", "fold_lower", "peak_error", "fold_upper_error",
           "fold_lower_error", "converged", "ref_change_peak", "ref_change_fold_upper", "ref_change_fold_lower",
           "ref_meets_tol", "peak_resolved", "fold_upper_resolved", "fold_lower_resolved", "mm_last_change")
#: The book's reference: harmonic balance at (N, H) = (16, 9), its change checked against (20, 11) at every point.
HB_DEFAULT = (16, 9)
HB_REFINE = (4, 2)
REF_TOL = 1e-4
#: at most this many levels beyond (N + dN, H + dH) where the reference's change is not yet below ref_tol
HB_EXTRA = 2
#: how the refined reference is computed (:func:`point_summary`): near the coarse features only, or the whole span
REF_LEVELS = ("local", "whole")
#: the multi-mode continuation's resolution in the maps (its largest step moves gamma by span / (MM_N_GAMMA - 1))
MM_N_GAMMA = 151
#: its seed speeds (the span's ends: the primary branch starts at the lower end, as with 5 seeds)
MM_N_SEEDS = 2
#: a theory's error counts as resolved where it exceeds this many times the reference's change (:func:`resolved`)
RESOLVE_FACTOR = 2.0


# ---------------------------------------------------------------------------------------------- summaries
def _refine_max(f, a, b):
    """Maximum of a smooth f on [a, b] (bounded Brent, to 1e-12 in gamma); (f_max, x)."""
    from scipy.optimize import minimize_scalar

    r = minimize_scalar(lambda x: -f(x), bounds=(a, b), method="bounded", options={"xatol": 1e-12})
    return float(-r.fun), float(r.x)


def curve_summary(curve, span, hint=float("nan")):
    """(peak, peak_gamma, fold_upper, fold_lower) of a continued curve (HB or multi-mode), see the module: the
    peak over all branches and the fold pair of the primary resonance, read by :mod:`beltvib.numerics.readout`.

    Parameters
    ----------
    curve : HarmonicBalanceCurve or MultimodeCurve
    span : (float, float)
        The speed span the curve was computed on.
    hint : float
        A speed near the peak (an undamped belt's), or NaN.

    Returns
    -------
    (float, float, float, float)
        NaN where a quantity is not found (an empty curve: all four).
    """
    from ..numerics import readout

    nan = float("nan")
    if np.asarray(curve.gamma).size == 0:
        return nan, nan, nan, nan
    c = readout.as_branches(curve)
    pk = readout.peak(c, end_tol=1e-12 * max(1.0, span[1]))
    if pk.at_end:                                              # no peak inside the span (E_v = 0)
        fl = np.asarray(curve.folds, float)
        if fl.size == 0 or not np.isfinite(hint):
            return nan, nan, nan, nan
        return nan, nan, nan, float(fl[np.argmin(np.abs(fl - hint))])
    pair = readout.fold_pair(c)
    return pk.value, pk.gamma, pair.upper, pair.lower


def _ms_single(params, span, n_gamma):
    """Peak and folds of single-mode multiple scales (eq. 44) in midspan amplitude."""
    from ..model.modes import mode_shape
    from ..theory.response import response

    nan = float("nan")
    lo, hi = span
    g = np.linspace(lo, hi, n_gamma)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        c = response(params, g)

        def n_roots(x):
            return int(response(params, [x]).n_roots[0])

        def at(x):
            return response(params, [x]).amplitude[0] * abs(complex(mode_shape(1, x, 0.5)))

        shape = np.abs(np.asarray(mode_shape(1, g, 0.5), dtype=complex))
        amp = c.amplitude * shape[:, None]
        nr = c.n_roots
        folds = []                                            # (gamma, amplitude of the merging pair, upper?)
        for k in np.flatnonzero((nr[:-1] == 1) != (nr[1:] == 1)):
            a, b = float(g[k]), float(g[k + 1])
            one_a = nr[k] == 1
            for _ in range(60):
                m = 0.5 * (a + b)
                if (n_roots(m) == 1) == one_a:
                    a = m
                else:
                    b = m
                if b - a < 1e-13:
                    break
            three = b if one_a else a                          # the three-root side
            r = at(three)
            upper = (r[2] - r[1]) < (r[1] - r[0])
            folds.append((0.5 * (a + b), float(r[2] if upper else r[0]), bool(upper)))
        ups = [f for f in folds if f[2]]
        lows = [x for x in folds if not x[2]]
        top = np.nanmax(amp, axis=1)                            # the largest root at each speed
        i = int(np.nanargmax(top))
        if i == 0 or i == g.size - 1:                          # the maximum on the span boundary (E_v = 0)
            return nan, nan, nan, (max(lows, key=lambda t: t[1])[0] if lows else nan)
        peak, pg = _refine_max(lambda x: float(np.nanmax(at(x))), float(g[i - 1]), float(g[i + 1]))
        if ups:
            f = max(ups, key=lambda t: t[1])
            if f[1] >= peak:
                peak, pg = f[1], f[0]
            return peak, pg, f[0], (max(lows, key=lambda t: t[1])[0] if lows else nan)
        return peak, pg, nan, (max(lows, key=lambda t: t[1])[0] if lows else nan)


def resolved(error, change, factor: float = None):
    """Is a theory's error resolved by the reference?  ``|error| > factor * change``, both finite (element-wise).

    ``change`` is the reference's own change under refinement (``ref_change_*``), ``factor`` (default
    :data:`RESOLVE_FACTOR` = 2) turns it into the reference's distance to the converged limit: where the
    changes fall by q ~ 0.5 per level, that distance is change / (1 - q), about twice the change (the module
    notes).  An error within it, a missing error (NaN: no such quantity) or an unknown change (inf: the
    quantity exists at one level only) is not resolved.
    """
    factor = RESOLVE_FACTOR if factor is None else factor
    if isinstance(factor, (bool, str)) or np.ndim(factor) or not 1.0 <= float(factor) < np.inf:
        raise ValueError(f"factor = {factor!r} is not allowed; allowed: a finite number >= 1")
    e = np.abs(np.asarray(error, dtype=float))
    c = np.asarray(change, dtype=float)
    with np.errstate(invalid="ignore"):
        return np.isfinite(e) & np.isfinite(c) & (e > float(factor) * c)


def _hb_curve(params, span, N, H):
    from ..solvers import harmonic_balance

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return harmonic_balance.continuation(params, span, n_modes=N, harmonics=H,
                                             stability="none")       # peak and folds need no stability


def _fine_summary(params, span, coarse, coarse_read, N, H, hint, ref_level):
    """((peak, peak_gamma, fold_upper, fold_lower), curve) of the refined reference (N, H): on the whole span
    (``ref_level`` "whole"), or (``"local"``) only on windows around the coarse peak and folds, seeded from the
    coarse curve (:func:`beltvib.studies.goal.local_level`; the whole span where the windows do not hold their
    features or the coarse curve lacks one: undamped belts, curves without folds)."""
    from .goal import local_level

    nan = float("nan")
    if ref_level == "local" and all(np.isfinite(v) for v in (coarse_read[0], coarse_read[2], coarse_read[3])):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            loc = local_level(params, span, coarse, {"peak": coarse_read[0], "upper": coarse_read[2],
                                                     "lower": coarse_read[3]}, N, H, stability="none")
        if loc.local:
            return (loc.summary["peak"], nan, loc.summary["upper"], loc.summary["lower"]), loc.curve
        return curve_summary(loc.curve, span, hint), loc.curve
    curve = _hb_curve(params, span, N, H)
    return curve_summary(curve, span, hint), curve


def point_summary(Ee, Ev, forcing_scale, gamma_span=(0.1, 0.4), hb_modes: int = HB_DEFAULT[0],
                  hb_harmonics: int = HB_DEFAULT[1], mm_order: int | None = None, n_gamma: int = 601,
                  hb_refine=HB_REFINE, ref_tol: float = REF_TOL, *, ref_level: str = "local",
                  hb_extra: int = HB_EXTRA):
    """The three methods at one belt: a tuple of row dicts (one per method, ``COLUMNS`` as keys).

    The reference is harmonic balance refined by the package's rule: from (N, H) = (``hb_modes``, ``hb_harmonics``)
    in steps of ``hb_refine`` = (dN, dH) until two successive levels agree (all three changes below ``ref_tol``), at
    most ``hb_extra`` levels beyond (N + dN, H + dH); the finest level computed is the reference (its (N, H) on the
    "hb" row), and its last change (``ref_change_peak`` relative, ``ref_change_fold_upper`` and
    ``ref_change_fold_lower`` absolute in gamma; 0 where the quantity is missing at both levels, inf where at one
    only) is stored on every row of the point, with ``ref_meets_tol`` (the criterion met) and, per row,
    ``<quantity>_resolved`` = :func:`resolved` (error, change).
    ``mm_order`` None (the default): the multi-mode theory converged in M (:func:`beltvib.theory.multimode.continuation`
    without M: M = 1, 2, ... until two agree by :data:`beltvib.theory.multimode.M_RTOL`); the M taken is the row's
    ``mm_order`` and the largest relative change of its peak and folds against M - 1 its ``mm_last_change``
    (NaN on the other rows and for a given M).

    ``ref_level``: "local" (default) computes the refined reference only near the coarse peak and folds
    (:func:`beltvib.studies.goal.local_level`), "whole" on the whole span (the map before; the baseline of
    ``benchmarks/maps_cost.py``, which also restores the multi-mode theory's former 301-point step and 5 seeds).
    The multi-mode continuation runs at :data:`MM_N_GAMMA` speeds with :data:`MM_N_SEEDS` seeds ("local"), or at the
    former 301 speeds with 5 seeds ("whole").

    Serial and unchecked beyond BeltParameters (it is what each task of :func:`validity_map` runs; the
    grid is validated there).
    """
    from ..theory import multimode

    e1 = float(forcing_scale) * BeltParameters.E1_PAPER
    params = BeltParameters(Ee=float(Ee), Ev=float(Ev), e1=e1)
    span = tuple(float(v) for v in gamma_span)
    single = _ms_single(params, span, n_gamma)
    hint = single[3]                                          # pairs the lower fold of an undamped curve
    check_choice("ref_level", ref_level, REF_LEVELS)
    mm_n_gamma = MM_N_GAMMA if ref_level == "local" else 301
    if isinstance(hb_extra, (bool, np.bool_)) or not isinstance(hb_extra, (int, np.integer)) or hb_extra < 0:
        raise ValueError(f"hb_extra = {hb_extra!r} is not allowed; allowed: an integer >= 0")
    coarse = _hb_curve(params, span, hb_modes, hb_harmonics)
    # the reference refined by the package's rule (readout.converged_reference) until two successive levels agree
    # (peak relative, folds in gamma), hb_extra levels more at most beyond the first refinement; each level near the
    # features of the one before (ref_level "local")
    levels = [(hb_modes + i * hb_refine[0], hb_harmonics + i * hb_refine[1]) for i in range(2 + int(hb_extra))]
    last = [(curve_summary(coarse, span, hint), coarse)]      # the finest level so far: (summary, curve)

    def compute(level):
        if level != levels[0]:
            last[0] = _fine_summary(params, span, last[0][1], last[0][0], *level, hint, ref_level)
        return last[0]

    ref_hb = converged_reference(compute, levels, lambda r: dict(zip(("peak", "fold_upper", "fold_lower"),
                                                                     (r[0][0], r[0][2], r[0][3]))),
                                 {q: ref_tol for q in QUANTITIES}, absolute=("fold_upper", "fold_lower"))
    (fine, curve), change, (N_, H_) = ref_hb.value, ref_hb.last_change, ref_hb.levels[-1]
    hb = (fine, bool(coarse.converged and curve.converged))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mm = multimode.continuation(params, span, k=1, M=mm_order, n_gamma=mm_n_gamma,
                                    n_seeds=MM_N_SEEDS if ref_level == "local" else 5)
    mm_change = max(mm.last_change.values()) if mm.last_change else float("nan")
    out = {
        "hb": hb,
        "ms-multi": (curve_summary(mm, span, hint), bool(mm.converged)),
        "ms-single": (single, True),
    }
    ref = out["hb"][0]
    meets = bool(ref_hb.converged)
    rows = []
    for method in METHODS:
        (peak, pg, up, low), ok = out[method]
        row = {"Ee": float(Ee), "Ev": float(Ev), "forcing_scale": float(forcing_scale), "e1": e1,
               "r1": params.r1, "method": method, "n_modes": N_ if method == "hb" else 0,
               "harmonics": H_ if method == "hb" else 0,
               "mm_order": mm.M if method == "ms-multi" else 0, "peak": peak, "peak_gamma": pg,
               "fold_upper": up, "fold_lower": low, "peak_error": (peak - ref[0]) / ref[0],
               "fold_upper_error": up - ref[2], "fold_lower_error": low - ref[3], "converged": ok,
               "ref_meets_tol": meets, "mm_last_change": mm_change if method == "ms-multi" else float("nan")}
        for q in QUANTITIES:
            row[f"ref_change_{q}"] = change[q]
            row[f"{q}_resolved"] = bool(resolved(row[f"{q}_error"], change[q]))
        rows.append({name: row[name] for name in COLUMNS})
    return tuple(rows)


# ---------------------------------------------------------------------------------------------- result
@dataclass(frozen=True)
class ValidityMap:
    """The tidy table of a validity map: one row per grid point and method (columns ``COLUMNS``).

    Attributes
    ----------
    columns : dict name -> (n_rows,) array, in ``COLUMNS`` order; rows in grid order (E_e slowest,
        then E_v, then the forcing scale), methods in ``METHODS`` order within a point
    Ee, Ev, forcing_scale : the grid axes
    gamma_span, hb_modes, hb_harmonics, mm_order, n_gamma, hb_refine, ref_tol, hb_extra : what produced it
    """

    columns: dict
    Ee: tuple
    Ev: tuple
    forcing_scale: tuple
    gamma_span: tuple
    hb_modes: int
    hb_harmonics: int
    mm_order: int | None
    n_gamma: int
    hb_refine: tuple = HB_REFINE
    ref_tol: float = REF_TOL
    hb_extra: int = HB_EXTRA

    def select(self, method: str, column: str):
        """The values of ``column`` for ``method`` as an array (len(Ee), len(Ev), len(forcing_scale))."""
        check_choice("method", method, METHODS)
        check_choice("column", column, COLUMNS)
        mask = self.columns["method"] == method
        return np.asarray(self.columns[column][mask]).reshape(len(self.Ee), len(self.Ev), len(self.forcing_scale))

    def to_csv(self, path_or_file):
        """Fixed float format: the same bytes whatever the worker count."""
        head = (f"beltvib validity map: gamma_span=({self.gamma_span[0]!r}, {self.gamma_span[1]!r}) "
                f"hb_modes={self.hb_modes} hb_harmonics={self.hb_harmonics} "
                f"mm_order={'converged' if self.mm_order is None else self.mm_order} "
                f"n_gamma={self.n_gamma} hb_refine=({self.hb_refine[0]}, {self.hb_refine[1]}) "
                f"ref_tol={self.ref_tol!r} hb_extra={self.hb_extra} ref_level=local mm_n_gamma={MM_N_GAMMA} "
                f"mm_n_seeds={MM_N_SEEDS}; errors against hb at its finest level (the hb row's n_modes, harmonics), "
                f"refined in steps of ({self.hb_refine[0]}, {self.hb_refine[1]}) until two levels agree by ref_tol: "
                f"peak relative, folds absolute in gamma; ref_change_*: that level against the one before")
        return write_csv(path_or_file, self.columns, comments=[head], float_format=_CSV_FORMAT, nonfinite="python")


# ---------------------------------------------------------------------------------------------- grid
def _axis(name, values, lo, hi, lo_open):
    from ..model.parameters import bad_type

    why = bad_type(values)      # numpy reads "400" as 400.0 and True as 1.0
    if why is not None:
        raise ValueError(f"{name} = {why} is not allowed; allowed: a 1-D sequence of numbers")
    try:
        a = np.atleast_1d(np.asarray(values, dtype=float))
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {values!r} is not allowed; allowed: a 1-D sequence of numbers") from None
    rng = f"{'' if lo_open else '='}"
    if a.ndim != 1 or a.size == 0 or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} = {values!r} is not allowed; allowed: a non-empty 1-D sequence of finite numbers")
    bad = a[(a <= lo) | (a > hi)] if lo_open else a[(a < lo) | (a > hi)]
    if bad.size:
        raise ValueError(f"{name} = {values!r} is outside the allowed range {lo:g} <{rng} {name} <= {hi:g} "
                         f"(offending value {bad[0]!r})")
    if np.unique(a).size != a.size:
        raise ValueError(f"{name} = {values!r} is not allowed; allowed: distinct values")
    return tuple(float(v) for v in a)


@dataclass(frozen=True)
class MapSettings:
    """What a validity map computes (the grid and the methods' resolution), checked on construction
    (``ValueError`` naming the parameter, its value and the allowed range); the axes become tuples of floats.

    Parameters
    ----------
    Ee : sequence of float
        0 < E_e <= 1e5.
    Ev : sequence of float
        0 <= E_v <= 1e5 (E_v = 0: no peak inside a bounded span, the peak and upper fold are NaN).
    forcing_scale : sequence of float
        e_1 = forcing_scale * e_1^paper, 0 < forcing_scale <= 100.
    gamma_span : (float, float)
        Speed span of every curve, 0 < lo < hi < 1.
    hb_modes, hb_harmonics : int
        The harmonic-balance reference (N, H), default ``HB_DEFAULT`` = (16, 9).
    mm_order : int, optional
        M of the multi-mode theory, resonant set {1, 3, ..., 2M + 1}, 0 <= M <= 8; None (default): converged in M
        at every point (the row's ``mm_order`` is the M taken, ``mm_last_change`` its last change).
    n_gamma : int
        Speed grid of the single-mode theory (>= 11).
    hb_refine : (int, int)
        (dN, dH) >= 0, not both 0: the step of the reference's refinement at every point; its last change is stored
        (``ref_change_*``) and is the resolution of the map there (``*_resolved``).
    ref_tol : float
        Criterion on the reference's change, 0 < ref_tol < 1 (``ref_meets_tol``: all three changes below it).
    hb_extra : int
        Levels beyond the first refinement at most, >= 0 (default ``HB_EXTRA``), where the change is not below
        ``ref_tol``: the reference is refined by the package's rule until two levels agree or these run out.
    """
    Ee: tuple
    Ev: tuple
    forcing_scale: tuple
    gamma_span: tuple = (0.1, 0.4)
    hb_modes: int = HB_DEFAULT[0]
    hb_harmonics: int = HB_DEFAULT[1]
    mm_order: int | None = None
    n_gamma: int = 601
    hb_refine: tuple = HB_REFINE
    ref_tol: float = REF_TOL
    hb_extra: int = HB_EXTRA

    def __post_init__(self):
        set_ = functools.partial(object.__setattr__, self)
        set_("Ee", _axis("Ee", self.Ee, 0.0, 1e5, True))
        set_("Ev", _axis("Ev", self.Ev, 0.0, 1e5, False))
        set_("forcing_scale", _axis("forcing_scale", self.forcing_scale, 0.0, 100.0, True))
        set_("gamma_span", check_speed_span(self.gamma_span))
        set_("hb_modes", check_mode_number(self.hb_modes, name="hb_modes"))
        set_("hb_harmonics", check_mode_number(self.hb_harmonics, name="hb_harmonics"))
        mm_order = self.mm_order
        if mm_order is not None:
            if isinstance(mm_order, (bool, np.bool_)) or not float(mm_order).is_integer() or not 0 <= mm_order <= 8:
                raise ValueError(f"mm_order = {mm_order!r} is outside the allowed range 0 <= mm_order <= 8 (an "
                                 "integer) or None (converged in M)")
            set_("mm_order", int(mm_order))
        set_("hb_refine", _check_refine(self.hb_refine))
        ref_tol = self.ref_tol
        if np.ndim(ref_tol) != 0 or isinstance(ref_tol, (bool, str)) or not 0.0 < float(ref_tol) < 1.0:
            raise ValueError(f"ref_tol = {ref_tol!r} is outside the allowed range 0 < ref_tol < 1")
        set_("ref_tol", float(ref_tol))
        if isinstance(self.hb_extra, (bool, np.bool_)) or not float(self.hb_extra).is_integer() \
                or not 0 <= self.hb_extra <= 8:
            raise ValueError(f"hb_extra = {self.hb_extra!r} is outside the allowed range 0 <= hb_extra <= 8 (an "
                             "integer)")
        set_("hb_extra", int(self.hb_extra))
        n_gamma = check_mode_number(self.n_gamma, name="n_gamma")
        if n_gamma < 11:
            raise ValueError(f"n_gamma = {n_gamma!r} is outside the allowed range n_gamma >= 11")
        set_("n_gamma", n_gamma)


def validity_map(settings: MapSettings, scheduler: str = "local", n_workers: int | None = None, *,
                 own_worker: str | None = None) -> ValidityMap:
    """The validity map over the grid Ee x Ev x forcing_scale of ``settings``, one Dask task per grid point.

    Parameters
    ----------
    settings : MapSettings
        The grid and the methods' resolution.
    scheduler : str
        "serial" (this process), "local" (a LocalCluster, the default) or a Dask scheduler address.  The book's
        notebook passes :func:`bookrun.kernel.resolve_scheduler` (the cluster named for the build, or serially
        inside a build).
    n_workers : int, optional
        Workers of the LocalCluster (default: one per core), each single-threaded; unused otherwise.
    own_worker : str, optional
        The address of a Dask worker whose only thread the caller occupies (a kernel started on a worker:
        :func:`bookrun.kernel.kernel_worker`); a task running on a worker is recognised without it.  If it is
        the cluster's only thread, the map is computed serially, with a RuntimeWarning.

    Returns
    -------
    ValidityMap
    """
    if not isinstance(settings, MapSettings):
        raise reject("settings", repr(type(settings).__name__), "a MapSettings")
    s = settings
    Ee, Ev, forcing_scale, span, hb_modes, hb_harmonics = (s.Ee, s.Ev, s.forcing_scale, s.gamma_span, s.hb_modes,
                                                           s.hb_harmonics)
    mm_order, hb_refine, ref_tol, n_gamma, hb_extra = s.mm_order, s.hb_refine, s.ref_tol, s.n_gamma, s.hb_extra
    if n_workers is not None:
        n_workers = check_mode_number(n_workers, name="n_workers")
    if not isinstance(scheduler, str) or not scheduler.strip():
        raise ValueError(f"scheduler = {scheduler!r} is not allowed; allowed: 'serial', 'local' or an address "
                         "such as 'tcp://host:8786'")
    if own_worker is not None and (not isinstance(own_worker, str) or not own_worker.strip()):
        raise ValueError(f"own_worker = {own_worker!r} is not allowed; allowed: None or a worker address")

    grid = list(itertools.product(Ee, Ev, forcing_scale))
    kw = dict(gamma_span=span, hb_modes=hb_modes, hb_harmonics=hb_harmonics, mm_order=mm_order, n_gamma=n_gamma,
              hb_refine=hb_refine, ref_tol=ref_tol, hb_extra=hb_extra)
    results = None if scheduler == "serial" else _on_dask(grid, kw, scheduler, n_workers, own_worker)
    if results is None:   # serial, or a cluster whose only free thread is the one this call occupies
        results = [point_summary(a, b, c, **kw) for a, b, c in grid]
    rows = [r for res in results for r in res]
    cols = {name: np.array([r[name] for r in rows]) for name in COLUMNS}
    return ValidityMap(columns=cols, Ee=Ee, Ev=Ev, forcing_scale=forcing_scale, gamma_span=span, hb_modes=hb_modes,
                       hb_harmonics=hb_harmonics, mm_order=mm_order, n_gamma=n_gamma, hb_refine=hb_refine,
                       ref_tol=ref_tol, hb_extra=hb_extra)


def _check_refine(hb_refine):
    msg = (f"hb_refine = {hb_refine!r} is not allowed; allowed: a pair (dN, dH) of integers 0 <= dN, dH <= 64, "
           "not both 0")
    try:
        dn, dh = hb_refine
        pair = tuple(float(v) for v in (dn, dh))
    except (TypeError, ValueError):
        raise ValueError(msg) from None
    if any(isinstance(v, (bool, np.bool_)) for v in (dn, dh)) \
            or not all(v.is_integer() and 0 <= v <= 64 for v in pair) or pair == (0.0, 0.0):
        raise ValueError(msg)
    return int(pair[0]), int(pair[1])


def local_cluster(n_workers):
    """A ``dask.distributed.LocalCluster`` of ``n_workers`` single-threaded worker processes, quiet, without the
    dashboard (used by :func:`validity_map` with ``scheduler="local"``).

    ``dashboard_address=None`` does not do it in distributed 2026.11: the scheduler's HTTP server still binds
    port 8787 (or warns "Port 8787 is already in use" and takes another; dask/distributed#7207, #8136).  A free
    port on the loopback interface ("127.0.0.1:0", what distributed's own tests use, ":0", but not on every
    interface) and ``dashboard=False`` for the scheduler (no dashboard application on that server).
    """
    import logging

    from distributed import LocalCluster

    logging.getLogger("distributed").setLevel(logging.ERROR)
    return LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address="127.0.0.1:0",
                        scheduler_kwargs={"dashboard": False}, worker_dashboard_address=None,
                        silence_logs=logging.ERROR)


def _own_worker(given):
    """The address of the Dask worker whose thread this code occupies: a task running on a worker, else ``given``
    (the caller's, e.g. a kernel started on a worker), else None."""
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError, AttributeError):   # ValueError: not inside a worker's task
        pass
    return given


def _on_dask(grid, kw, address, n_workers, own_worker=None):
    """Run ``point_summary`` over the grid on Dask (``address``: a scheduler, or "local"); results in grid order."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")      # inherited by the local workers
    from distributed import Client

    a, b, c = (list(v) for v in zip(*grid))
    if address != "local":
        with Client(address) as client:
            own = _own_worker(own_worker)
            threads = client.nthreads()
            if own is not None and own in threads and sum(threads.values()) - 1 < 1:
                warnings.warn(f"validity_map runs serially: the Dask cluster at {address} has no free worker thread "
                              f"(this code occupies its only one, on {own}; its tasks would wait for it forever)",
                              RuntimeWarning, stacklevel=3)
                return None
            futures = client.map(point_summary, a, b, c, pure=False, **kw)
            return client.gather(futures)
    with local_cluster(n_workers or os.cpu_count() or 1) as cluster, Client(cluster) as client:
        futures = client.map(point_summary, a, b, c, pure=False, **kw)
        return client.gather(futures)


# ---------------------------------------------------------------------------------------------- the page's read-out
#: the maps' error columns and their names on the page
ERROR_COLUMNS = (("peak_error", "peak (relative)"), ("fold_upper_error", "upper fold (γ)"),
                 ("fold_lower_error", "lower fold (γ)"))
_GOAL_KEY = {"peak_error": "peak", "fold_upper_error": "upper", "fold_lower_error": "lower"}


def _check_map(vm):
    if not isinstance(vm, ValidityMap):
        raise ValueError(f"vm = {type(vm).__name__} is not allowed; allowed: a ValidityMap (validity_map)")


def worst_resolved(vm, method: str, column: str) -> float:
    """The largest |error| of ``method`` in ``column`` among the resolved cells (error above RESOLVE_FACTOR x the
    reference's change); NaN if none is resolved."""
    _check_map(vm)
    Z = np.abs(vm.select(method, column))
    R = vm.select(method, column.replace("_error", "_resolved")).astype(bool)
    return float(np.max(Z[R])) if np.any(R) else float("nan")


def goal_claims(vm, goal=None) -> list:
    """Where each theory can be trusted on the map's grid: for every method and error column, the cells with a
    value, those within the accuracy goal (:data:`beltvib.studies.goal.GOAL`: peak 1 % relative, folds 0.002 in
    gamma), those whose side of the goal the reference decides (:func:`beltvib.numerics.readout.decided`, with
    RESOLVE_FACTOR x the reference's change as its resolution), the largest resolved error, and the word of
    :func:`beltvib.numerics.readout.share_verdict` ("met", "partly met", "not met") on the decided cells.

    Parameters
    ----------
    vm : ValidityMap
    goal : dict {"peak", "upper", "lower"} -> tolerance > 0, optional (default GOAL)

    Returns
    -------
    list of dict
        One per (method, column): method, column, n_values, n_within, n_decided, n_decided_within, worst,
        verdict ("undecided" when no cell is decided).
    """
    from .goal import GOAL
    from ..numerics.readout import decided, share_verdict

    _check_map(vm)
    goal = dict(GOAL) if goal is None else dict(goal)
    for key in ("peak", "upper", "lower"):
        v = goal.get(key)
        if isinstance(v, (bool, str)) or v is None or np.ndim(v) or not 0 < float(v) < np.inf:
            raise ValueError(f"goal[{key!r}] = {v!r} is not allowed; allowed: a finite number > 0")
    out = []
    for method in ("ms-single", "ms-multi"):
        for col, _ in ERROR_COLUMNS:
            e = np.abs(vm.select(method, col)).ravel()
            chg = vm.select(method, "ref_change_" + col.replace("_error", "")).ravel()
            has = np.isfinite(e)
            lim = goal[_GOAL_KEY[col]]
            within = has & (e <= lim)
            dec = has & np.asarray(decided(np.where(has, e, 0.0), lim, RESOLVE_FACTOR * chg), bool) & np.isfinite(chg)
            n_dec, n_dec_in = int(np.sum(dec)), int(np.sum(dec & within))
            out.append(dict(method=method, column=col, n_values=int(np.sum(has)), n_within=int(np.sum(within)),
                            n_decided=n_dec, n_decided_within=n_dec_in, worst=worst_resolved(vm, method, col),
                            verdict=share_verdict(n_dec_in, n_dec, words="goal") if n_dec else "undecided"))
    return out


def claims_table(claims) -> str:
    """The rows of :func:`goal_claims` as a Markdown table (no raw booleans)."""
    names = dict(ERROR_COLUMNS)
    lines = ["| theory | quantity | cells with a value | within the goal | decided by the reference "
             "| largest resolved error | verdict |", "|---|---|---|---|---|---|---|"]
    for c in claims:
        worst = f"{c['worst']:.1e}" if np.isfinite(c["worst"]) else "none resolved"
        lines.append(f"| {c['method'].replace('ms-', '')}-mode | {names[c['column']]} | {c['n_values']} "
                     f"| {c['n_within']} | {c['n_decided']} ({c['n_decided_within']} within) | {worst} "
                     f"| **{c['verdict']}** |")
    return "\n".join(lines)


def convergence_table(vm) -> str:
    """The reference's level at every grid point and its last change (to that level from the one before), as a
    Markdown table ("yes"/"no" for the criterion ref_tol)."""
    _check_map(vm)
    chg = {q: vm.select("hb", f"ref_change_{q}") for q in QUANTITIES}
    meets = vm.select("hb", "ref_meets_tol").astype(bool)
    NN, HH = vm.select("hb", "n_modes").astype(int), vm.select("hb", "harmonics").astype(int)
    lines = ["| $E_e$ | $E_v$ | scale | $(N, H)$ | peak | upper fold | lower fold | meets the criterion |",
             "|---|---|---|---|---|---|---|---|"]
    for i, Ee in enumerate(vm.Ee):
        for j, Ev in enumerate(vm.Ev):
            for k, s in enumerate(vm.forcing_scale):
                lines.append(f"| {Ee:g} | {Ev:g} | {s:g} | ({NN[i, j, k]}, {HH[i, j, k]}) | "
                             + " | ".join(f"{chg[q][i, j, k]:.1e}" for q in QUANTITIES)
                             + f" | {'yes' if meets[i, j, k] else 'no'} |")
    return "\n".join(lines)


def map_glue(vm, goal=None) -> dict:
    """The validity-maps page's glued values: the reference's convergence (n_meet, worst_change_*), the resolved
    counts, the largest resolved errors (worst_<single|multi>_<column>), the goal verdicts
    (goal_<single|multi>_<column>)
    and the Fig. 4 case's errors where it is a grid point (fig4_<single|multi>_<column>, else NaN).

    Parameters
    ----------
    vm : ValidityMap
    goal : as :func:`goal_claims`

    Returns
    -------
    dict
    """
    from ..theory.multimode import M_RTOL

    _check_map(vm)
    G = {"n_points": len(vm.Ee) * len(vm.Ev) * len(vm.forcing_scale), "hb_N": vm.hb_modes, "hb_H": vm.hb_harmonics,
         "hb_N2": vm.hb_modes + vm.hb_refine[0], "hb_H2": vm.hb_harmonics + vm.hb_refine[1],
         "hb_dN": vm.hb_refine[0], "hb_dH": vm.hb_refine[1], "hb_extra": vm.hb_extra,
         "resolve_factor": RESOLVE_FACTOR}
    NN = vm.select("hb", "n_modes").astype(int)
    G["hb_N_reached"] = f"{NN.min()}" if NN.min() == NN.max() else f"{NN.min()} to {NN.max()}"
    G["hb_N_max"] = int(vm.hb_modes + (1 + vm.hb_extra) * vm.hb_refine[0])
    M_taken = vm.select("ms-multi", "mm_order").astype(int)
    if vm.mm_order is None:
        G["mm_M"] = (f"converged at every point (M = 1, 2, ... until the peak and both folds change by less than "
                     f"{M_RTOL:g}, relative, from M - 1 to M): M = {M_taken.min()} to {M_taken.max()}, the last "
                     f"change at most {np.nanmax(vm.select('ms-multi', 'mm_last_change')):.1e}")
    else:
        G["mm_M"] = f"{vm.mm_order}"
    G["mm_top"] = f"{2 * M_taken.max() + 1}"
    G["n_hb_partial"] = int(np.sum(~vm.select("hb", "converged").astype(bool)))
    chg = {q: vm.select("hb", f"ref_change_{q}") for q in QUANTITIES}
    G["n_meet"] = int(np.sum(vm.select("hb", "ref_meets_tol").astype(bool)))
    e_tol = float(np.log10(vm.ref_tol))
    sup = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
    G["ref_tol_text"] = "10" + str(int(e_tol)).translate(sup) if e_tol.is_integer() else f"{vm.ref_tol:g}"
    for q, tag in zip(QUANTITIES, ("peak", "up", "low")):
        Z = np.where(np.isfinite(chg[q]), chg[q], -1.0)        # the largest finite change (inf: one level only)
        i, j, k = np.unravel_index(int(np.argmax(Z)), Z.shape)
        G[f"worst_change_{tag}"] = float(Z[i, j, k])
        G[f"worst_change_{tag}_at"] = f"Eₑ = {vm.Ee[i]:g}, Eᵥ = {vm.Ev[j]:g}, scale {vm.forcing_scale[k]:g}"
    G["n_change_inf"] = int(sum(np.sum(np.isinf(chg[q])) for q in QUANTITIES))
    fig4 = 400.0 in vm.Ee and 25.0 in vm.Ev and 1.0 in vm.forcing_scale
    for m in ("ms-single", "ms-multi"):
        tag = m.replace("ms-", "")
        G[f"n_resolved_{tag}"] = int(sum(np.sum(vm.select(m, f"{q}_resolved")) for q in QUANTITIES))
        for col, _ in ERROR_COLUMNS:
            G[f"worst_{tag}_{col}"] = worst_resolved(vm, m, col)
            G[f"fig4_{tag}_{col}"] = (float(abs(vm.select(m, col)[vm.Ee.index(400.0), vm.Ev.index(25.0),
                                                              vm.forcing_scale.index(1.0)])) if fig4 else float("nan"))
    for c in goal_claims(vm, goal):
        G[f"goal_{c['method'].replace('ms-', '')}_{c['column']}"] = c["verdict"]
    from .goal import GOAL
    used = dict(GOAL) if goal is None else dict(goal)
    G["goal_peak_pct"], G["goal_fold"] = 100 * used["peak"], max(used["lower"], used["upper"])
    G["fig4_on_grid"] = "a point of this grid" if fig4 else "not a point of this grid"
    return G
