"""The order-2 table's construction (``multimode.table_coefficients`` at its Chebyshev nodes), its feedback terms by the
linearity of the local flux (the default for the full model) against the field-by-field evaluation on the xi grid
(``local=False``, the baseline), in one run.

Per truncation M: the best CPU time of ``--repeat`` evaluations at 8 speeds of the reach's span of the case
Ee/Ev = 800/25 (derived forcing, the reach's forcing scale 1/16), their ratio, and the largest difference of the two
(relative to the largest coefficient of each degree).

Usage:  .venv/bin/python benchmarks/order2_table.py [--M 4 6 8] [--repeat 2]
"""
import argparse
import os
import time

os.environ["OPENBLAS_NUM_THREADS"] = "1"
import numpy as np  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--M", type=int, nargs="+", default=[4, 6, 8])
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    from beltvib.studies import reach
    from beltvib.theory import multimode as mm

    p = reach.scaled_params(800.0, 25.0, "derived", 0.0625)
    speeds = np.linspace(0.205, 0.25, 8)
    print(f"{'M':>3} {'monomials':>9} {'field-by-field s':>16} {'local s':>8} {'ratio':>6} {'max diff':>9}")
    for M in args.M:
        flow = mm.SecondOrderFlow(p, 1, M, "full", "derived")
        best, vals = {}, {}
        for local in (False, True):
            mm.table_coefficients(flow, float(speeds[0]), local=local)           # warm-up
            t_best = np.inf
            for _ in range(args.repeat):
                t = time.process_time()
                vals[local] = [mm.table_coefficients(flow, float(g), local=local) for g in speeds]
                t_best = min(t_best, time.process_time() - t)
            best[local] = t_best
        diff = 0.0
        for a, b in zip(vals[True], vals[False]):
            for got, ref, degree in ((a.coef, b.coef, a.degree),
                                     (a.mid, b.mid, a.mid_degree)):
                for d in np.unique(degree):
                    sel = degree == d
                    size = float(np.max(np.abs(ref[sel])))
                    if size > 0:   # (a degree absent from the case: all zero in both)
                        diff = max(diff, float(np.max(np.abs(got[sel] - ref[sel]))) / size)
        ratio = best[False] / best[True]
        print(f"{M:>3} {vals[True][0].coef.size:>9} {best[False]:>16.3f} {best[True]:>8.3f} {ratio:>6.1f} "
              f"{diff:>9.1e}")


if __name__ == "__main__":
    main()
