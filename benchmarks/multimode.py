"""Multi-mode multiple scales (beltvib.multimode) against harmonic balance of the same case, in one run.

Case: Fig. 4 parameters (Ee = 400, Ev = 25 by default, derived forcing), gamma in [0.1, 0.4], full model.
The multi-mode theory traces every branch with folds and slow-flow stability at a resolution of 301
speeds (``n_gamma = 301``: the continuation step moves gamma by at most 0.001) for M = 0, 1, 2 (aim: well
under a second each, setup included).  The reference is the harmonic-balance continuation of the same
curve (Galerkin model, N sine modes, H harmonics; N = 8, H = 3 by default, which takes seconds; the
validation uses N = 16, H = 9).  The script prints each time (best of ``--repeat``), the number of points,
the ratio to harmonic balance, and the peak midspan amplitude and fold speeds of each, so that the speed-up
is read next to the agreement.  ``--order2`` adds the second-order theory (``order=2``) for M = 0, 1 on the
resonance span (0.2, 0.28), n_gamma = 31, with its time and its ratio to harmonic balance of the same span (it is
not fast: every evaluation is a time-domain pass with v_1 on 2 x 32 modes, and the Jacobian is a batch of them).

Usage:  .venv/bin/python benchmarks/multimode.py [--Ev 25] [--n-modes 8] [--harmonics 3] [--repeat 3] [--order2]
"""
import argparse
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np  # noqa: E402

from beltvib import BeltParameters  # noqa: E402
from beltvib import harmonic_balance, multimode  # noqa: E402


def best_time(fn, repeat):
    """(best wall time, best CPU time of this process, result): on a shared machine the CPU time is the
    steadier of the two."""
    best, best_cpu, out = np.inf, np.inf, None
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        out = fn()
        best, best_cpu = min(best, time.perf_counter() - t), min(best_cpu, time.process_time() - c)
    return best, best_cpu, out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--Ee", type=float, default=400.0)
    ap.add_argument("--Ev", type=float, default=25.0)
    ap.add_argument("--n-modes", type=int, default=8)
    ap.add_argument("--harmonics", type=int, default=3)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--order2", action="store_true", help="also time the second-order theory (order=2)")
    a = ap.parse_args()
    params = BeltParameters(Ee=a.Ee, Ev=a.Ev)
    t_hb, cpu_hb, hb = best_time(lambda: harmonic_balance.continuation(params, (0.1, 0.4), n_modes=a.n_modes,
                                                               harmonics=a.harmonics), 1)
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"harmonic balance N = {a.n_modes}, H = {a.harmonics}: {t_hb:8.3f} s (CPU {cpu_hb:.3f} s)  "
          f"{hb.gamma.size:5d} points  "
          f"peak {np.max(hb.midspan_amplitude):.5e}  folds {' '.join('%.5f' % f for f in np.sort(hb.folds))}")
    for M in (0, 1, 2):
        t, cpu, c = best_time(lambda: multimode.continuation(params, (0.1, 0.4), M=M, n_gamma=301), a.repeat)
        print(f"multimode M = {M} (modes {c.modes}), n_gamma = 301: {t:8.3f} s (CPU {cpu:.3f} s)  "
              f"{c.gamma.size:5d} points  "
              f"peak {np.max(c.midspan_amplitude):.5e}  folds {' '.join('%.5f' % f for f in np.sort(c.folds))}  "
              f"HB / multimode time ratio {t_hb / t:7.1f} (CPU {cpu_hb / cpu:7.1f})")
    if not a.order2:
        return
    span = (0.2, 0.28)
    t_hb2, cpu_hb2, hb2 = best_time(lambda: harmonic_balance.continuation(params, span, n_modes=a.n_modes,
                                                                  harmonics=a.harmonics), 1)
    print(f"harmonic balance on {span}: {t_hb2:8.3f} s (CPU {cpu_hb2:.3f} s)")
    for M in (0, 1):
        t, cpu, c = best_time(lambda: multimode.continuation(params, span, M=M, n_gamma=31, order=2), 1)
        print(f"multimode order 2, M = {M}, n_gamma = 31 on {span}: {t:8.3f} s (CPU {cpu:.3f} s)  "
              f"{c.gamma.size:5d} points  peak {np.max(c.midspan_amplitude):.5e}  "
              f"HB / multimode time ratio {t_hb2 / t:7.2f} (CPU {cpu_hb2 / cpu:7.2f})")


if __name__ == "__main__":
    main()
