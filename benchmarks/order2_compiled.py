"""The second-order multi-mode curves of issue 23 item 9 against a baseline commit's package, in one run.

The four curves of ``benchmarks/multimode.py --order2``: ``multimode.continuation(..., order=2)`` (the flow tabulated
in gamma) at 301 speeds for M = 1, 2 and Ee/Ev = 400/25, 800/25 (derived forcing), each on the multi-mode chapter's
span of its case (the single-mode folds - 0.02 to + 0.01).  The goal: each under 2 s of CPU, table included.

The baseline is the package of a commit (default b1b84e6, the tabulated flow's residual in numpy, before
``beltvib.theory.polynomial_flow``), extracted with ``git archive`` into a temporary folder and timed in a
subprocess on the same curves; this process times the working tree's package.  Both take the best CPU time of
``--repeat`` calls in each of ``--rounds`` rounds (baseline, then the package, in turn: a shared machine's load
falls on both), single-threaded BLAS.  Printed per curve: points, CPU of each, their ratio, microseconds per point,
the table's own setup, the goal's verdict, and the agreement of the two curves (points, folds, peak).

Usage:  .venv/bin/python benchmarks/order2_compiled.py [--baseline b1b84e6] [--repeat 3] [--rounds 2]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ["OPENBLAS_NUM_THREADS"] = "1"
import numpy as np  # noqa: E402

GOAL_S = 2.0
CASES = [(400.0, 1), (400.0, 2), (800.0, 1), (800.0, 2)]
ROOT = Path(__file__).resolve().parents[1]


def curves(repeat):
    """{case: (best CPU s, table setup CPU s, points, sorted folds, peak)} with the importable beltvib."""
    from beltvib import BeltParameters
    from beltvib.theory import multimode

    def span_of(p):
        lo0, hi0 = np.sort(multimode.continuation(p, (0.1, 0.4), M=0, n_gamma=601).folds)[[0, -1]]
        return float(lo0) - 0.02, float(hi0) + 0.01

    out = {}
    multimode.continuation(BeltParameters(Ee=400.0, Ev=25.0), (0.2, 0.26), M=1, n_gamma=26, order=2)   # warm-up
    for Ee, M in CASES:
        p = BeltParameters(Ee=Ee, Ev=25.0)
        span = span_of(p)
        best = np.inf
        for _ in range(repeat):
            t = time.process_time()
            c = multimode.continuation(p, span, M=M, n_gamma=301, order=2)
            best = min(best, time.process_time() - t)
        step = 2.0 * (span[1] - span[0]) / 300                      # the table's domain in multimode._continuation
        exact = multimode.SecondOrderFlow(p, 1, M, "full", "derived")
        t = time.process_time()
        domain = (max(span[0] - step, 0.0), min(span[1] + step, 0.5 * (1.0 + span[1])))
        multimode.TabulatedSecondOrderFlow(exact, domain)
        setup = time.process_time() - t
        out[f"{Ee:g}/{M}"] = (best, setup, int(c.gamma.size), np.sort(c.folds).tolist(),
                              float(np.max(c.midspan_amplitude)))
    return out


def baseline(rev, repeat):
    """:func:`curves` in a subprocess importing the package of commit ``rev``."""
    with tempfile.TemporaryDirectory() as tmp:
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "beltvib"], capture_output=True, check=True)
        subprocess.run(["tar", "-x", "-C", tmp], input=archive.stdout, check=True)
        env = dict(os.environ, PYTHONPATH=tmp, NUMBA_CACHE_DIR=str(Path(tmp) / "numba"))
        run = subprocess.run([sys.executable, __file__, "--worker", "--repeat", str(repeat)], env=env,
                             capture_output=True, text=True, check=True)
    return json.loads(run.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--baseline", default="b1b84e6", help="commit of the baseline package")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        print(json.dumps(curves(a.repeat)))
        return
    import beltvib
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; package {Path(beltvib.__file__).parent}, "
          f"baseline {a.baseline}")
    old = new = None
    for _ in range(a.rounds):
        o, n = baseline(a.baseline, a.repeat), json.loads(json.dumps(curves(a.repeat)))
        old = o if old is None else {k: [min(old[k][0], o[k][0])] + o[k][1:] for k in o}
        new = n if new is None else {k: [min(new[k][0], n[k][0])] + n[k][1:] for k in n}
    met = 0
    for Ee, M in CASES:
        k = f"{Ee:g}/{M}"
        (t0, s0, n0, f0, p0), (t1, s1, n1, f1, p1) = old[k], new[k]
        same = len(f0) == len(f1)
        df = max(abs(u - v) for u, v in zip(f0, f1)) if same and f0 else float("nan")
        met += t1 < GOAL_S
        print(f"Ee/Ev = {Ee:g}/25, M = {M}, order 2, n_gamma = 301: {n1} points; CPU {t1:.3f} s (table setup {s1:.3f}) "
              f"against {t0:.3f} s (setup {s0:.3f}) at {a.baseline}: baseline / now {t0 / t1:5.2f}; "
              f"{1e6 * t1 / n1:.0f} us per point (was {1e6 * t0 / n0:.0f}); goal {GOAL_S:g} s "
              f"{'met' if t1 < GOAL_S else 'NOT met'} (baseline {'met' if t0 < GOAL_S else 'not met'}); "
              f"points {n1} / {n0}, {len(f1)} folds, largest fold change {df:.1e}"
              + ("" if same else f" (fold counts {len(f1)} vs {len(f0)})") + f", peak change {abs(p1 / p0 - 1):.1e}")
    total0, total1 = (sum(d[k][0] for k in d) for d in (old, new))
    print(f"the four curves: {total1:.3f} s CPU against {total0:.3f} s (baseline / now {total0 / total1:.2f}); "
          f"goal met by {met} of 4")


if __name__ == "__main__":
    main()
