"""Multi-mode multiple scales (beltvib.theory.multimode) against harmonic balance of the same case, in one run.

Case: Fig. 4 parameters (Ee = 400, Ev = 25 by default, derived forcing), gamma in [0.1, 0.4], full model.
The multi-mode theory traces every branch with folds and slow-flow stability at a resolution of 301
speeds (``n_gamma = 301``: the continuation step moves gamma by at most 0.001) for M = 0, 1, 2 (aim: well
under a second each, setup included).  The reference is the harmonic-balance continuation of the same
curve (Galerkin model, N sine modes, H harmonics; N = 8, H = 3 by default, which takes seconds; the
validation uses N = 16, H = 9).  The script prints each time (best of ``--repeat``), the number of points,
the ratio to harmonic balance, and the peak midspan amplitude and fold speeds of each, so that the speed-up
is read next to the agreement.

``--order2`` adds the second-order theory (``order=2``, eq. 37'') at ``--n-gamma2`` speeds (default 301) for M = 1, 2
and the cases Ee/Ev = 400/25 and 800/25 (derived forcing) on the multi-mode chapter's span of each case (the
single-mode folds - 0.02 to + 0.01): the package's route (the flow tabulated in gamma, "table") against the exact
per-speed evaluation it replaced (``multimode._continuation(..., tabulate=False)``, "exact", the baseline), printing
both CPU times, their ratio, the table's own setup time and node count, the points of each, the largest change of the
peak and of the folds between the two, and the first-order curve of the same case for scale (time per point).  With
``--fd`` the exact route also runs with the first version's central-difference Jacobian (:func:`fd_jacobian` below,
the older baseline kept here; slow).  A harmonic-balance curve of the same case and span (N = 16, H = 9, stability
"none": the chapter's converged level at 400/25) gives the ratio to the method the theory approximates (``--no-hb``
skips it).  Each order-2 curve is also timed with the continuation's opt-in quadratic predictor
(``ContinuationOptions(predictor="quadratic")``), with the changes of its read-out peak and folds.  First it times the
case of issue 23 item 9 (Ee/Ev = --Ee/--Ev on (0.1, 0.4), M = 1, n_gamma = 26) the same ways.
``benchmarks/order2_compiled.py`` times the four order-2 curves alone against a baseline commit's package.

Usage:  .venv/bin/python benchmarks/multimode.py [--Ev 25] [--n-modes 8] [--harmonics 3] [--repeat 3]
                                                  [--order2 [--n-gamma2 301] [--fd] [--no-hb]]
"""
import argparse
import contextlib
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np  # noqa: E402

from beltvib import BeltParameters  # noqa: E402
from beltvib.numerics import readout  # noqa: E402
from beltvib.solvers import harmonic_balance
from beltvib.theory import multimode  # noqa: E402


def fd_residual(flow, x, g, speed_derivative=True):
    """The first version's second-order Jacobian, the baseline of the exact one: (R, dR/dx, dR/dgamma) of
    ``flow`` (a ``multimode.SecondOrderFlow``) at the real state ``x``, central differences in x (4m + 1 states),
    dR/dgamma one-sided (None with ``speed_derivative=False``)."""
    m = flow.m
    h = 1e-5 * max(float(np.max(np.abs(x))), 1e-12)
    X = np.vstack([x, x + h * np.eye(2 * m), x - h * np.eye(2 * m)])
    F, _ = flow.evaluate(X[:, :m] + 1j * X[:, m:], g)
    R = np.concatenate([F.real, F.imag], axis=1)
    J = (R[1:2 * m + 1] - R[2 * m + 1:]).T / (2.0 * h)
    if not speed_derivative:
        return R[0], J, None
    hg = 1e-6 if g + 1e-6 < 1.0 else -1e-6
    dg = (flow.evaluate((x[:m] + 1j * x[m:])[None], g + hg)[0][0] - F[0]) / hg
    return R[0], J, np.concatenate([dg.real, dg.imag])


@contextlib.contextmanager
def fd_jacobian():
    """Within the block, the second-order flow's Jacobians are :func:`fd_residual`'s (the residual is unchanged)."""
    cls = multimode.SecondOrderFlow
    exact = cls._residual

    def _residual(self, x, g, jacobian, speed_derivative=True):
        return fd_residual(self, x, g, speed_derivative) if jacobian else exact(self, x, g, jacobian)

    cls._residual = _residual
    try:
        yield
    finally:
        cls._residual = exact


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
    ap.add_argument("--n-gamma2", type=int, default=301, help="speeds of the order-2 curves")
    ap.add_argument("--fd", action="store_true", help="also the finite-difference baseline of order 2 (slow)")
    ap.add_argument("--no-hb", action="store_true", help="skip the harmonic-balance reference of order 2")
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
    def table_against_exact(label, p_, span_, M_, n_):
        """The tabulated route against the exact one on one case: times, ratio, agreement; (cpu_table, curve)."""
        exact = multimode.SecondOrderFlow(p_, 1, M_, "full", "derived")
        step = 2.0 * (span_[1] - span_[0]) / (n_ - 1)   # the domain of multimode._continuation
        t0 = time.process_time()
        nodes = multimode.TabulatedSecondOrderFlow(exact, (max(span_[0] - step, 0.0),
                                                            min(span_[1] + step, 0.5 * (1.0 + span_[1])))).n_nodes
        setup = time.process_time() - t0
        _, cpu, c = best_time(lambda: multimode.continuation(p_, span_, M=M_, n_gamma=n_, order=2), a.repeat)
        _, cpu_x, cx = best_time(lambda: multimode._continuation(p_, span_, M=M_, n_gamma=n_, order=2, tabulate=False),
                                 1)
        _, cpu_1, c1 = best_time(lambda: multimode.continuation(p_, span_, M=M_, n_gamma=n_), a.repeat)
        _, cpu_q, cq = best_time(lambda: multimode._continuation(p_, span_, M=M_, n_gamma=n_, order=2,
                                                                  predictor="quadratic"), a.repeat)
        same = c.folds.size == cx.folds.size
        d_fold = float(np.max(np.abs(np.sort(c.folds) - np.sort(cx.folds)))) if same and c.folds.size else np.nan
        d_peak = abs(np.max(c.midspan_amplitude) / np.max(cx.midspan_amplitude) - 1)
        print(f"{label}order 2, M = {M_}, n_gamma = {n_}: table {cpu:7.3f} s CPU (its setup {setup:.3f} s, {nodes} "
              f"nodes), exact {cpu_x:8.3f} s, exact / table {cpu_x / cpu:6.1f}; points {c.gamma.size} / {cx.gamma.size}"
              f"; peak change {d_peak:.1e}, largest fold change {d_fold:.1e}"
              + ("" if same else f" (fold counts {c.folds.size} vs {cx.folds.size})")
              + f"; order 1: {cpu_1:.3f} s, {c1.gamma.size} points ({1e6 * cpu_1 / c1.gamma.size:.0f} us per point, "
              f"order 2 {1e6 * cpu / c.gamma.size:.0f})")
        pk, pq = readout.peak(c), readout.peak(cq)
        fq = (float(np.max(np.abs(np.sort(cq.folds) - np.sort(c.folds)))) if cq.folds.size == c.folds.size
              and c.folds.size else np.nan)
        print(f"{label}  with predictor='quadratic' (opt-in): {cpu_q:7.3f} s CPU, table / quadratic "
              f"{cpu / cpu_q:5.2f}, exact / quadratic {cpu_x / cpu_q:6.1f}; points {cq.gamma.size}; read-out peak "
              f"change {abs(pq.value / pk.value - 1):.1e} (at gamma {abs(pq.gamma - pk.gamma):.1e}), largest fold "
              f"change {fq:.1e}"
              + ("" if cq.folds.size == c.folds.size else f" (fold counts {cq.folds.size} vs {c.folds.size})"))
        if a.fd:
            with fd_jacobian():
                _, cpu_fd, c_fd = best_time(lambda: multimode._continuation(p_, span_, M=M_, n_gamma=n_, order=2,
                                                                            tabulate=False), 1)
            print(f"{label}  exact with the finite-difference Jacobian: {cpu_fd:8.3f} s CPU, {c_fd.gamma.size} points, "
                  f"fd / table {cpu_fd / cpu:6.1f}")
        return cpu, c

    # the case of issue 23 item 9: Fig. 4 parameters on (0.1, 0.4), M = 1, n_gamma = 26
    table_against_exact("(0.1, 0.4): ", params, (0.1, 0.4), 1, 26)
    for Ee in (400.0, 800.0):
        p2 = BeltParameters(Ee=Ee, Ev=a.Ev)
        lo0, hi0 = np.sort(multimode.continuation(p2, (0.1, 0.4), M=0, n_gamma=601).folds)[[0, -1]]
        span = (float(lo0) - 0.02, float(hi0) + 0.01)
        print(f"Ee = {Ee:g}, Ev = {a.Ev:g} on ({span[0]:.4f}, {span[1]:.4f}):")
        cpu_hb2 = np.nan
        if not a.no_hb:
            _, cpu_hb2, hb2 = best_time(lambda: harmonic_balance.continuation(p2, span, n_modes=16, harmonics=9,
                                                                              stability="none"), 1)
            print(f"  harmonic balance N = 16, H = 9: {cpu_hb2:8.3f} s CPU  peak {np.max(hb2.midspan_amplitude):.5e}  "
                  f"folds {' '.join('%.5f' % f for f in np.sort(hb2.folds))}")
        for M in (1, 2):
            cpu, c = table_against_exact("  ", p2, span, M, a.n_gamma2)
            print(f"    peak {np.max(c.midspan_amplitude):.6e}, {c.folds.size} folds"
                  + ("" if a.no_hb else f"; HB / order 2 CPU ratio {cpu_hb2 / cpu:7.2f}"))

if __name__ == "__main__":
    main()
