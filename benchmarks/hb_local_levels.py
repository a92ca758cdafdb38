"""Harmonic balance levels near the peak and the folds only (:func:`beltvib.studies.goal.local_level`) against the
whole curve, IN ONE PROCESS: the multi-mode chapter's reference ladder of one case.

The case: E_e = 1000, E_v = 25 (``--forcing derived`` or ``printed``), the span of the multi-mode chapter (0.02
below the single-mode lower fold to ``hb_margin`` = 0.01 past the converged-in-M upper fold, M = 7).  The ladder
(12, 7), (16, 9), ... up to ``--top`` is computed once over the whole span at every level (the path before), and
once with the levels after the second on windows seeded from the level before (the chapter now).  Printed per
level: CPU s of one core (OPENBLAS_NUM_THREADS=1) of each, their ratio, the points, whether the windows sufficed,
and the differences of the read-out (peak relative, folds in gamma); at the end the sums over the local levels.

Usage:  .venv/bin/python benchmarks/hb_local_levels.py [--forcing derived] [--top 24]   (--top 32: ~2 min)
"""
import argparse
import os
import time
import warnings

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np  # noqa: E402

from beltvib import BeltParameters  # noqa: E402
from beltvib.numerics import readout  # noqa: E402
from beltvib.solvers.harmonic_balance import continuation  # noqa: E402
from beltvib.studies import goal  # noqa: E402
from beltvib.theory import multimode  # noqa: E402

LADDER = ((12, 7), (16, 9), (20, 11), (24, 13), (28, 15), (32, 17))


def chapter_span(p):
    """The span of the multi-mode chapter's HB references (notebooks/multimode.md)."""
    single = multimode.continuation(p, (0.1, 0.4), M=0, n_gamma=301)
    if single.folds.size < 2:
        single = multimode.continuation(p, (0.1, 0.7), M=0, n_gamma=301)
    span_ms = (float(np.min(single.folds)) - 0.02,
               float(np.max(single.folds)) + 0.01 if single.folds.size >= 2 else 0.7)
    upper = readout.fold_pair(multimode.continuation(p, span_ms, M=7, n_gamma=301)).upper
    return span_ms[0], min(span_ms[1], upper + 0.01)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--forcing", choices=("derived", "printed"), default="derived")
    ap.add_argument("--top", type=int, default=24, help="N of the finest level (12, 16, ..., 32)")
    args = ap.parse_args()
    p = BeltParameters(Ee=1000.0, Ev=25.0, e1=0.00083, r1=0.0733, forcing_convention=args.forcing)
    span = chapter_span(p)
    levels = [lv for lv in LADDER if lv[0] <= args.top]
    print(f"case: Ee = 1000, Ev = 25 ({args.forcing}), span ({span[0]:.6f}, {span[1]:.6f}); CPU s of one core")
    prev, tot_whole, tot_local = None, 0.0, 0.0
    for k, (N, H) in enumerate(levels):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            c = time.process_time()
            whole = continuation(p, span, n_modes=N, harmonics=H, stability="none")
            t_whole = time.process_time() - c
            s_whole = goal.summary(whole)
            if k < 2:
                prev = (whole, s_whole)
                print(f"({N}, {H}): whole span {t_whole:6.2f} s, {whole.gamma.size} points (computed whole in both)")
                continue
            c = time.process_time()
            lv = goal.local_level(p, span, *prev, N, H, stability="none")
            t_local = time.process_time() - c
        prev = (lv.curve, lv.summary)
        tot_whole, tot_local = tot_whole + t_whole, tot_local + t_local
        d = {q: lv.summary[q] - s_whole[q] for q in goal.QUANTITIES}
        print(f"({N}, {H}): whole span {t_whole:6.2f} s, {whole.gamma.size} points; local {t_local:6.2f} s, "
              f"{lv.curve.gamma.size} points ({'windows' if lv.local else 'FELL BACK to the span'}): "
              f"{t_whole / t_local:.1f}x; peak {d['peak'] / s_whole['peak']:+.1e} (relative), lower fold "
              f"{d['lower']:+.1e}, upper fold {d['upper']:+.1e}")
    if tot_local:
        print(f"levels after the second: whole span {tot_whole:.1f} s, local {tot_local:.1f} s "
              f"({tot_whole / tot_local:.1f}x)")


if __name__ == "__main__":
    main()
