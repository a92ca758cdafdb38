"""The validity map's points, the map now against the map before, IN ONE PROCESS: CPU, ratio, read-out differences.

Now (:func:`beltvib.studies.maps.point_summary` defaults): the refined reference (N + 4, H + 2) only on windows
around the coarse level's peak and folds (``ref_level="local"``, :func:`beltvib.studies.goal.local_level`), the
multi-mode theory at ``maps.MM_N_GAMMA`` = 151 speeds with 2 seeds.  Before (the naive baseline): the refined
reference on the whole span, the multi-mode theory at 301 points with 5 seeds (``ref_level="whole"``).  The book's
parameters (span (0.15, 0.4), from (16, 9) refined by the rule, M converged).  Printed per point: CPU s of one core
(OPENBLAS_NUM_THREADS=1) of each and their ratio, and the largest difference of any column of the three rows
(relative for the peak, absolute otherwise: ``ref_change_peak`` is itself relative); at the end the sums and the
ratio.  With ``--mm-levels`` the multi-mode theory's convergence in its resolution (n_gamma 151, 301, 601) at
the points.

Usage:  .venv/bin/python benchmarks/maps_cost.py [--points book|few] [--mm-levels]
(``book``: the 12 points of the book's grid, ~4 min; ``few`` (default): 3 of them, ~1.5 min)
"""
import argparse
import itertools
import os
import time
import warnings

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np  # noqa: E402

from beltvib import BeltParameters  # noqa: E402
from beltvib.studies import maps  # noqa: E402
from beltvib.theory import multimode  # noqa: E402

BOOK = list(itertools.product((400.0, 1000.0), (25.0, 100.0), (0.25, 1.0, 2.0)))
FEW = [(400.0, 25.0, 1.0), (1000.0, 25.0, 1.0), (1000.0, 100.0, 2.0)]
KW = dict(gamma_span=(0.15, 0.4), hb_modes=16, hb_harmonics=9, mm_order=None, n_gamma=601, hb_refine=(4, 2))
NUMBERS = ("peak", "peak_gamma", "fold_upper", "fold_lower", "peak_error", "fold_upper_error", "fold_lower_error",
           "ref_change_peak", "ref_change_fold_upper", "ref_change_fold_lower", "mm_last_change")
FLAGS = ("mm_order", "ref_meets_tol", "peak_resolved", "fold_upper_resolved", "fold_lower_resolved", "converged")


def cpu(f, *a, **kw):
    t0 = time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = f(*a, **kw)
    return out, time.process_time() - t0


def differences(new, old):
    """The largest difference per column over the rows of one point, and the flags that differ."""
    d, flags = {}, []
    for a, b in zip(new, old):
        for c in NUMBERS:
            x, y = float(a[c]), float(b[c])
            if np.isnan(x) and np.isnan(y) or x == y:
                v = 0.0
            elif c == "peak":
                v = abs(x / y - 1.0)
            else:
                v = abs(x - y)
            d[c] = max(d.get(c, 0.0), v)
        flags += [f"{a['method']}:{c}" for c in FLAGS if a[c] != b[c]]
    return d, flags


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", choices=("book", "few"), default="few")
    ap.add_argument("--mm-levels", action="store_true")
    args = ap.parse_args()
    points = BOOK if args.points == "book" else FEW
    t_new = t_old = 0.0
    worst = {}
    print(f"{'Ee':>6s} {'Ev':>5s} {'scale':>5s} {'before s':>9s} {'now s':>7s} {'ratio':>6s}  largest differences")
    for Ee, Ev, s in points:
        old, to = cpu(maps.point_summary, Ee, Ev, s, ref_level="whole", **KW)
        new, tn = cpu(maps.point_summary, Ee, Ev, s, **KW)
        t_old, t_new = t_old + to, t_new + tn
        d, flags = differences(new, old)
        for c, v in d.items():
            worst[c] = max(worst.get(c, 0.0), v)
        big = ", ".join(f"{c} {v:.1e}" for c, v in d.items() if v > 0)
        print(f"{Ee:6g} {Ev:5g} {s:5g} {to:9.2f} {tn:7.2f} {tn / to:6.2f}  {big or 'none'}"
              + (f"; flags differ: {flags}" if flags else ""), flush=True)
    print(f"sum: before {t_old:.1f} s, now {t_new:.1f} s, ratio {t_new / t_old:.2f}")
    print("largest differences over the points: " + ", ".join(f"{c} {v:.1e}" for c, v in worst.items()))
    if args.mm_levels:
        print("multi-mode theory (M converged), its resolution n_gamma: peak, folds, M, last change")
        for Ee, Ev, s in points:
            p = BeltParameters(Ee=Ee, Ev=Ev, e1=s * BeltParameters.E1_PAPER)
            for n in (151, 301, 601):
                c, t = cpu(multimode.continuation, p, KW["gamma_span"], k=1, n_gamma=n, n_seeds=maps.MM_N_SEEDS)
                pk, _, up, low = maps.curve_summary(c, KW["gamma_span"])
                print(f"  {Ee:6g} {Ev:5g} {s:5g} n_gamma {n:3d}: peak {pk:.9e} upper {up:.9e} lower {low:.9e} "
                      f"M {c.M} last {max(c.last_change.values()):.6e} ({t:.1f} s)", flush=True)


if __name__ == "__main__":
    main()
