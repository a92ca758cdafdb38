"""Harmonic balance: this implementation against the baseline (a fixed commit) IN THE SAME RUN, and against
the DNS sweep of the same curve.

1. Speed (issue #14 item 3).  One curve N = 8, H = 3, gamma in [0.1, 0.4] (Fig. 4, Ee = 400, Ev = 25), with
   folds and stability, and a converged curve N = 16, H = 9 (``--big``): each timed in a fresh subprocess,
   once with today's package and once with the baseline commit extracted by ``git archive <sha> beltvib``
   into a temporary folder (PYTHONPATH), wall-clock AND CPU time (the machine may be shared: the CPU time
   is the fairer number), best of ``--repeat``.  Printed: both times, their ratio, the goals (N = 8, H = 3
   under 0.5 s; N = 16, H = 9 under 5 s) and the agreement of the fold speeds of the two implementations.
2. Reference without harmonic balance: a DNS sweep up (simulate.sweep: shooting + Newton on the period
   map), which finds only the stable states its path lands on; amplitudes against the nearest stable HB
   state at the same speed.

Usage:  .venv/bin/python benchmarks/harmonic_balance.py [--baseline SHA] [--big] [--repeat 1] [--no-dns]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import warnings

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BASELINE = "e43bdab"     # main before the hb-speed work (monodromy stability, kron-built Jacobians)

_CHILD = r"""
import json, sys, time, warnings
from beltvib import BeltParameters
from beltvib.harmonic_balance import continuation
Ee, Ev, N, H, repeat = float(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
p = BeltParameters(Ee=Ee, Ev=Ev)
continuation(p, (0.2, 0.21), n_modes=2, harmonics=1)              # warm-up (imports, caches)
best = None
for _ in range(repeat):
    w, c = time.perf_counter(), time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cv = continuation(p, (0.1, 0.4), n_modes=N, harmonics=H)
    w, c = time.perf_counter() - w, time.process_time() - c
    if best is None or c < best[1]:
        best = (w, c)
print(json.dumps({"wall": best[0], "cpu": best[1], "points": int(cv.gamma.size), "folds": [float(f) for f in cv.folds],
                  "converged": bool(cv.converged), "n_stable": int(cv.stable.sum())}))
"""


def _time(pythonpath, Ee, Ev, N, H, repeat):
    env = dict(os.environ, PYTHONPATH=pythonpath, OPENBLAS_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", _CHILD, str(Ee), str(Ev), str(N), str(H), str(repeat)],
                         env=env, capture_output=True, text=True, check=True, cwd=tempfile.gettempdir())
    return json.loads(out.stdout.strip().splitlines()[-1])


def speed(args):
    cases = [(8, 3, 0.5)] + ([(16, 9, 5.0)] if args.big else [])
    with tempfile.TemporaryDirectory() as tmp:
        arch = subprocess.run(["git", "-C", ROOT, "archive", args.baseline, "beltvib"], capture_output=True, check=True)
        subprocess.run(["tar", "-x", "-C", tmp], input=arch.stdout, check=True)
        for N, H, goal in cases:
            new = _time(ROOT, args.Ee, args.Ev, N, H, args.repeat)
            old = _time(tmp, args.Ee, args.Ev, N, H, args.repeat)
            dfold = (np.max(np.abs(np.subtract(new["folds"], old["folds"]))) if len(new["folds"]) == len(old["folds"])
                     else float("nan"))
            print(f"N = {N}, H = {H}: today {new['cpu']:.2f} s CPU ({new['wall']:.2f} s wall, {new['points']} points, "
                  f"{new['n_stable']} stable); baseline {args.baseline} {old['cpu']:.2f} s CPU ({old['wall']:.2f} s wall, "
                  f"{old['points']} points, {old['n_stable']} stable)")
            print(f"   ratio baseline / today: CPU {old['cpu'] / new['cpu']:.1f}x, wall {old['wall'] / new['wall']:.1f}x; "
                  f"folds {len(new['folds'])} vs {len(old['folds'])}, max |difference| {dfold:.2e}; goal < {goal:g} s "
                  f"(CPU) -> {'met' if new['cpu'] < goal else 'NOT met'}")


def dns(args):
    from beltvib import BeltParameters
    from beltvib.analysis import hb_states_at
    from beltvib.harmonic_balance import continuation
    from beltvib.simulate import sweep

    params = BeltParameters(Ee=args.Ee, Ev=args.Ev)
    span = (0.1, 0.4)
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        curve = continuation(params, span, n_modes=8, harmonics=3)
    t_hb = time.perf_counter() - t0
    gam = np.linspace(span[0], span[1], args.n_speeds)
    t0 = time.perf_counter()
    sw = sweep(params, gam, direction="up", n_modes=8, progress=False)
    t_dns = time.perf_counter() - t0
    diffs, where = [], []
    for g, a, ok in zip(sw.gamma, sw.midspan_amplitude, sw.converged):
        cand = np.array([st.midspan_amplitude for st in hb_states_at(curve, float(g)) if st.stable])
        if ok and cand.size:
            diffs.append(np.min(np.abs(cand - a)) / a)
            where.append(g)
    diffs = np.array(diffs)
    print(f"DNS sweep up ({args.n_speeds} speeds): {t_dns:6.2f} s wall against HB {t_hb:.2f} s wall "
          f"({curve.gamma.size} states, {curve.folds.size} folds{', warnings: ' + str(len(caught)) if caught else ''}); "
          f"per state DNS / HB {t_dns / args.n_speeds / (t_hb / curve.gamma.size):.0f}x")
    if diffs.size:
        print(f"agreement: max |DNS - nearest stable HB| / DNS over {diffs.size} speeds = {diffs.max():.2e} at gamma = "
              f"{where[int(np.argmax(diffs))]:.3f} (median {np.median(diffs):.2e}; H = 3 truncation + RK4 error)")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--baseline", default=BASELINE, help=f"commit of the baseline (default {BASELINE})")
    ap.add_argument("--big", action="store_true", help="also N = 16, H = 9 (the baseline takes ~40 s CPU)")
    ap.add_argument("--repeat", type=int, default=1, help="repetitions per timing (best CPU time kept)")
    ap.add_argument("--no-dns", action="store_true", help="skip the DNS comparison")
    ap.add_argument("--n-speeds", type=int, default=16)
    ap.add_argument("--Ee", type=float, default=400.0)
    ap.add_argument("--Ev", type=float, default=25.0)
    args = ap.parse_args()
    print(f"case: Ee = {args.Ee:g}, Ev = {args.Ev:g}, gamma in [0.1, 0.4]")
    speed(args)
    if not args.no_dns:
        dns(args)


if __name__ == "__main__":
    main()
