"""Convergence of harmonic balance in (N, H) and its cost: the facts behind the converged references.

For each case (E_e, E_v, forcing scale) the peak and both fold speeds of the primary resonance (the rules
of :mod:`beltvib.studies.maps`, :func:`beltvib.studies.maps.curve_summary`) at a sequence of (N, H), the changes
between consecutive levels and the CPU time of each curve (one core, OPENBLAS_NUM_THREADS=1; the curves
without stability; ``--stability-timing``: the last level once more with it), printed as they come.  Two
criteria are reported: the maps' (peak and folds
change by < 1e-4) and the multi-mode chapter's (peak < 1e-3 relative, folds < 2e-4).

Spans: ``--span multimode`` uses the span of the multi-mode chapter (issue #9): the single-mode folds
(multimode M = 0) minus 0.02 and plus 0.01; ``--span maps`` the validity maps' (0.15, 0.4).

Usage:  .venv/bin/python benchmarks/harmonic_balance_convergence.py --case 800 25 1 --case 1000 25 1 \
            --levels 12,7 16,9 20,11 24,13 28,15 32,17 [--span multimode|maps] [--doubling]
``--doubling`` compares each level (N, H) with (2N, 2H + 1) instead of the next level.
"""
import argparse
import os
import sys
import time
import warnings

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np  # noqa: E402

CRITERIA = (("maps", 1e-4, 1e-4), ("multimode chapter", 1e-3, 2e-4))


def span_of(params, kind):
    if kind == "maps":
        return (0.15, 0.4)
    from beltvib.theory import multimode
    single = multimode.continuation(params, (0.1, 0.4), M=0)
    lo, hi = np.sort(single.folds)[[0, -1]]
    return (float(lo) - 0.02, float(hi) + 0.01)


def main():
    from beltvib import BeltParameters
    from beltvib.solvers.harmonic_balance import continuation
    from beltvib.numerics.readout import absolute_change, relative_change
    from beltvib.studies.maps import curve_summary

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--case", nargs=3, type=float, action="append", metavar=("EE", "EV", "SCALE"), required=True)
    ap.add_argument("--levels", nargs="+", default=["12,7", "16,9", "20,11", "24,13"])
    ap.add_argument("--span", choices=("multimode", "maps"), default="multimode")
    ap.add_argument("--doubling", action="store_true")
    ap.add_argument("--forcing", default="derived")
    ap.add_argument("--stability-timing", action="store_true", help="time the last level with stability too")
    args = ap.parse_args()
    levels = [tuple(int(v) for v in s.split(",")) for s in args.levels]
    for Ee, Ev, sc in args.case:
        p = BeltParameters(Ee=Ee, Ev=Ev, e1=sc * BeltParameters.E1_PAPER, forcing_convention=args.forcing)
        span = span_of(p, args.span)
        print(f"\nE_e = {Ee:g}, E_v = {Ev:g}, forcing scale {sc:g} ({args.forcing}), span ({span[0]:.4f}, {span[1]:.4f})",
              flush=True)
        pairs = [(lv, (2 * lv[0], 2 * lv[1] + 1)) for lv in levels] if args.doubling else [tuple(levels)]
        done = {}
        for seq in pairs:
            prev = None
            for lv in seq:
                if lv not in done:
                    t0 = time.process_time()
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        c = continuation(p, span, n_modes=lv[0], harmonics=lv[1], stability="none")
                    s = curve_summary(c, span)
                    done[lv] = (s, time.process_time() - t0, c)
                    print(f"  (N, H) = ({lv[0]:2d}, {lv[1]:2d}): peak {s[0]:.7e} at gamma {s[1]:.5f}, upper fold "
                          f"{s[2]:.6f}, lower fold {s[3]:.6f}; {done[lv][1]:6.1f} s CPU (no stability), "
                          f"{c.gamma.size} points, curve converged {c.converged}", flush=True)
                if prev is not None:
                    a, b = done[prev][0], done[lv][0]
                    ch = (relative_change(a[0], b[0]), absolute_change(a[2], b[2]), absolute_change(a[3], b[3]))
                    verdict = ", ".join(f"{name} {'met' if ch[0] < pt and ch[1] < ft and ch[2] < ft else 'NOT met'}"
                                        for name, pt, ft in CRITERIA)
                    print(f"  {prev} -> {lv}: peak {ch[0]:.1e} (relative), upper fold {ch[1]:.1e}, lower fold "
                          f"{ch[2]:.1e}; {verdict}", flush=True)
                prev = lv
        if args.stability_timing:
            lv = levels[-1]
            t0 = time.process_time()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                c = continuation(p, span, n_modes=lv[0], harmonics=lv[1])
            print(f"  ({lv[0]}, {lv[1]}) with stability: {time.process_time() - t0:.1f} s CPU, {int(c.stable.sum())} of "
                  f"{c.gamma.size} points stable", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
