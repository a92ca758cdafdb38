"""Harmonic balance: Floquet multipliers where stability can change against every point, IN ONE PROCESS, and
both against the linear-algebra floor of 1000 Newton steps (issue #23 item 9); today's package and a baseline
commit against the same floor IN THE SAME RUN.

1. Speed.  One curve of Fig. 4 (Ee = 400, Ev = 25, gamma in [0.1, 0.4]) at N = 8, H = 3 and (``--big``)
   N = 16, H = 9, computed by :func:`beltvib.solvers.harmonic_balance.continuation` with ``stability_points="every"``
   (the multipliers of every point: the path before) and ``"changes"`` (the default), interleaved, the best
   CPU time of one core (OPENBLAS_NUM_THREADS=1) of ``--repeat`` kept.  The floor: 1000 solves of the corrector's
   bordered Newton system (n + 1 unknowns, n = N (H + 1) in the odd basis), the matrix taken at the curve's
   peak, timed the same way: the linear algebra of 1000 Newton steps, nothing else.  Printed: the times, the
   ratio every / changes, each time / floor (goals 7.5x at N = 8, H = 3 and 2.5x at N = 16, H = 9).  The floor
   is given at the size the continuation solves (odd basis) and at the size of the full basis, N (2H + 1) + 1
   unknowns (issue #23 does not say which system its floor solved; the full-basis one is the closer to its 16.1x).
   Baseline (``--baseline SHA``, default :data:`BASELINE`; ``--baseline none`` skips it): today's package and the
   package of that commit (``git archive SHA beltvib`` into a temporary folder), each in fresh subprocesses
   (OPENBLAS_NUM_THREADS=1, the default ``continuation``, best CPU of ``--repeat``, interleaved), against the floor
   of this run: printed today / floor, baseline / floor, baseline / today, and the agreement of the two curves
   (points, fold speeds, peak, stability flags, floquet_max where both computed it).
2. Identity.  On each curve timed, and on the curves of ``--replay DIR`` (calls recorded from the book's
   notebooks, see below): the stability flags of the two paths (must be identical), max |d floquet_max| at the
   points "changes" computed (the batched monodromies of another set of orbits: a few ulps), how many points
   it computed, and that every other array of the curve is identical.

Recording the book's curves: ``BELTVIB_HB_RECORD=/tmp/rec PYTHONPATH=benchmarks/hb_stability_record
.venv/bin/python -m bookrun harmonic_balance`` appends every
``continuation`` call with stability and explicit levels (including the final level of a converged-by-default
call) to ``/tmp/rec/<pid>.pkl``; then ``benchmarks/hb_stability.py --replay /tmp/rec``.

Usage:  .venv/bin/python benchmarks/hb_stability.py [--big] [--repeat 3] [--replay DIR] [--baseline SHA|none]
"""
import argparse
import glob
import json
import os
import pickle
import subprocess
import sys
import tempfile
import time
import warnings

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np  # noqa: E402

from beltvib import BeltParameters  # noqa: E402
from beltvib.solvers.galerkin import GalerkinModel  # noqa: E402
from beltvib.solvers.harmonic_balance import HarmonicBalanceSystem, continuation  # noqa: E402

GOALS = {(8, 3): 7.5, (16, 9): 2.5}
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BASELINE = "b1b84e6"    # main before the compiled AFT assembly (branch hbjit)

_CHILD = r"""
import json, sys, time, warnings
import numpy as np
from beltvib import BeltParameters
from beltvib.solvers.harmonic_balance import continuation
Ee, Ev, N, H, repeat = float(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
p = BeltParameters(Ee=Ee, Ev=Ev)
continuation(p, (0.2, 0.21), n_modes=2, harmonics=1)                  # warm-up (imports, caches)
best = None
for _ in range(repeat):
    c = time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cv = continuation(p, (0.1, 0.4), n_modes=N, harmonics=H)
    c = time.process_time() - c
    best = c if best is None else min(best, c)
print(json.dumps({"cpu": best, "gamma": cv.gamma.tolist(), "folds": cv.folds.tolist(), "stable": cv.stable.tolist(),
                  "peak": float(np.max(cv.midspan_amplitude)),
                  "floquet_max": np.nan_to_num(cv.floquet_max, nan=-1.0).tolist()}))
"""
_SAME = ("gamma", "midspan_amplitude", "max_amplitude", "branch", "is_fold", "tangent_gamma", "residual",
         "midspan_harmonics", "coefficients", "folds")


def _cpu(fn):
    c = time.process_time()
    out = fn()
    return time.process_time() - c, out


def floor(curve, repeat, basis=None):
    """CPU s of 1000 solves of the bordered Newton system at the curve's peak (best of ``repeat``), in the curve's
    basis or in ``basis`` ("full": the N (2H + 1) unknowns of all harmonics 0..H)."""
    basis = basis or curve.basis
    p = curve.params
    i = int(np.argmax(curve.midspan_amplitude))
    g = float(curve.gamma[i])
    model = GalerkinModel.from_problem(curve.problem, g, curve.n_modes)
    bal = HarmonicBalanceSystem(model, curve.harmonics, curve.n_time, basis)
    x = bal.from_full(curve.coefficients[i])
    R, J, Rg = bal.residual(x, g)
    t = np.linalg.solve(np.vstack([np.hstack([J, Rg[:, None]]), np.ones((1, J.shape[1] + 1))]),
                        np.r_[np.zeros(J.shape[0]), 1.0])
    A = np.vstack([np.hstack([J, Rg[:, None]]), t[None] / np.linalg.norm(t)])
    rhs = -np.r_[R, 0.0]
    best = np.inf
    for _ in range(repeat):
        c = time.process_time()
        for _ in range(1000):
            np.linalg.solve(A, rhs)
        best = min(best, time.process_time() - c)
    return best, A.shape[0]


def compare(every, changes):
    """(flags identical, differing flags, max |d floquet_max| at the computed points, computed, other arrays same)."""
    done = ~np.isnan(changes.floquet_max)
    same_flags = bool(np.array_equal(every.stable, changes.stable))
    n_diff = int(np.sum(every.stable != changes.stable)) if every.stable.shape == changes.stable.shape else -1
    dmax = float(np.max(np.abs(every.floquet_max[done] - changes.floquet_max[done]))) if done.any() else 0.0
    others = all(np.array_equal(getattr(every, f), getattr(changes, f)) for f in _SAME)
    return same_flags, n_diff, dmax, int(done.sum()), others


def _child(pythonpath, args, N, H):
    env = dict(os.environ, PYTHONPATH=pythonpath, OPENBLAS_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", _CHILD, str(args.Ee), str(args.Ev), str(N), str(H), "1"], env=env,
                         capture_output=True, text=True, check=True, cwd=tempfile.gettempdir())
    return json.loads(out.stdout.strip().splitlines()[-1])


def _agree(a, b):
    """Points, folds, peak, flags and floquet_max (where both computed it) of curve a against curve b."""
    if len(a["gamma"]) != len(b["gamma"]):
        return f"{len(a['gamma'])} vs {len(b['gamma'])} points"
    dg = float(np.max(np.abs(np.subtract(a["gamma"], b["gamma"]))))
    df = (float(np.max(np.abs(np.subtract(a["folds"], b["folds"])) / np.abs(b["folds"])))
          if len(a["folds"]) == len(b["folds"]) and a["folds"] else float("nan"))
    flags = int(np.sum(np.array(a["stable"]) != np.array(b["stable"])))
    fa, fb = np.array(a["floquet_max"]), np.array(b["floquet_max"])
    both = (fa >= 0) & (fb >= 0)
    dfm = float(np.max(np.abs(fa[both] - fb[both]))) if both.any() else 0.0
    return (f"same {len(a['gamma'])} points (max |d gamma| {dg:.1e}), folds rel. d {df:.1e}, peak rel. d "
            f"{abs(a['peak'] / b['peak'] - 1.0):.1e}, {flags} stability flags differ; floquet_max at "
            f"{int(np.sum(fa >= 0))} vs {int(np.sum(fb >= 0))} points, max |d| {dfm:.1e} at the {int(both.sum())} "
            "both computed")


def against_baseline(args, N, H, fl, fl_full, tmp, sha):
    """Today's package and the baseline's, fresh subprocesses, interleaved, against this run's floor."""
    best = {}
    for _ in range(args.repeat):
        for name, path in (("today", ROOT), (f"baseline {sha}", tmp)):
            r = _child(path, args, N, H)
            if name not in best or r["cpu"] < best[name]["cpu"]:
                best[name] = r
    today, base = best["today"], best[f"baseline {sha}"]
    goal = GOALS.get((N, H))
    print(f"   subprocesses (default continuation, best of {args.repeat}); goal {goal:g}x" if goal else "")
    for name, r in best.items():
        print(f"   {name:18s} {r['cpu']:7.3f} s = {r['cpu'] / fl:5.1f}x the odd floor, {r['cpu'] / fl_full:5.1f}x "
              f"the full floor")
    print(f"   baseline / today = {base['cpu'] / today['cpu']:.2f}x; today against baseline: {_agree(today, base)}")


def speed(args):
    cases = [(8, 3)] + ([(16, 9)] if args.big else [])
    p = BeltParameters(Ee=args.Ee, Ev=args.Ev)
    with tempfile.TemporaryDirectory() as tmp:
        sha = None
        if args.baseline != "none":
            sha = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", args.baseline], capture_output=True,
                                 text=True, check=True).stdout.strip()
            arch = subprocess.run(["git", "-C", ROOT, "archive", args.baseline, "beltvib"], capture_output=True,
                                  check=True)
            subprocess.run(["tar", "-x", "-C", tmp], input=arch.stdout, check=True)
        _speed(args, cases, p, tmp if sha else None, sha)


def _speed(args, cases, p, tmp, sha):
    continuation(p, (0.2, 0.21), n_modes=2, harmonics=1)                 # warm-up (imports, caches)
    for N, H in cases:
        best = {}
        for _ in range(args.repeat):                                      # interleaved: a load change hits both
            for mode in ("every", "changes"):
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    cpu, cv = _cpu(lambda: continuation(p, (0.1, 0.4), n_modes=N, harmonics=H,
                                                        stability_points=mode))
                if mode not in best or cpu < best[mode][0]:
                    best[mode] = (cpu, cv)
        fl, size = floor(best["every"][1], args.repeat)
        fl_full, size_full = floor(best["every"][1], args.repeat, "full")
        (te, ce), (tc, cc) = best["every"], best["changes"]
        same, n_diff, dmax, done, others = compare(ce, cc)
        goal = GOALS.get((N, H))
        print(f"N = {N}, H = {H}: {ce.gamma.size} points, {ce.folds.size} folds (best of {args.repeat}, CPU s of "
              f"one core)")
        print(f"   floor: 1000 solves of the bordered system, odd basis ({size} unknowns) {fl:7.3f} s; "
              f"full basis ({size_full} unknowns) {fl_full:7.3f} s")
        for name, t in (("every", te), ("changes", tc)):
            print(f"   stability_points={name!r:10s} {t:7.3f} s = {t / fl:5.1f}x the odd floor, "
                  f"{t / fl_full:5.1f}x the full floor" + (f" (goal {goal:g}x)" if goal else ""))
        print(f"   every / changes = {te / tc:.2f}x")
        print(f"   multipliers at {done} of {cc.gamma.size} points; stability flags "
              f"{'identical' if same else f'DIFFER at {n_diff} points'}; max |d floquet_max| there {dmax:.1e}; "
              f"other arrays {'identical' if others else 'DIFFER'}")
        if tmp is not None:
            against_baseline(args, N, H, fl, fl_full, tmp, sha)


def replay(args):
    calls = []
    for path in sorted(glob.glob(os.path.join(args.replay, "*.pkl"))):
        with open(path, "rb") as fh:
            while True:
                try:
                    calls.append(pickle.load(fh))
                except EOFError:
                    break
    seen, unique = set(), []
    for c in calls:
        key = repr(c)
        if key not in seen:
            seen.add(key)
            unique.append(c)
    print(f"replay: {len(unique)} distinct recorded curves ({len(calls)} calls) from {args.replay}")
    bad = 0
    t_every = t_changes = 0.0
    for params, span, N, H, kw in unique:
        kw = {k: v for k, v in kw.items() if k != "stability_points"}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            te, a = _cpu(lambda: continuation(params, span, n_modes=N, harmonics=H, stability_points="every", **kw))
            tc, b = _cpu(lambda: continuation(params, span, n_modes=N, harmonics=H, stability_points="changes",
                                              **kw))
        t_every, t_changes = t_every + te, t_changes + tc
        same, n_diff, dmax, done, others = compare(a, b)
        bad += not (same and others)
        flips = int(np.sum((a.stable[1:] != a.stable[:-1]) & (a.branch[1:] == a.branch[:-1])))
        extra = {k: v for k, v in kw.items() if k not in ("stability",)}
        bp = getattr(params, "params", params)          # a BeltProblem or bare BeltParameters was recorded
        print(f"   Ee={bp.Ee:g} Ev={bp.Ev:g} {bp.forcing_convention} span={span} N={N} H={H} {extra}: "
              f"{a.gamma.size} pts, {a.folds.size} folds, {flips} flips; computed {done}; flags "
              f"{'identical' if same else f'DIFFER at {n_diff}'}; |d fmax| {dmax:.1e}; others "
              f"{'same' if others else 'DIFFER'}; {te:.2f} s -> {tc:.2f} s")
    print(f"replay: {len(unique) - bad} of {len(unique)} curves identical; CPU every {t_every:.1f} s, changes "
          f"{t_changes:.1f} s ({t_every / max(t_changes, 1e-9):.2f}x)")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--big", action="store_true", help="also N = 16, H = 9")
    ap.add_argument("--repeat", type=int, default=3, help="interleaved repetitions (best CPU kept)")
    ap.add_argument("--replay", metavar="DIR", help="also compare the recorded curves in DIR/*.pkl")
    ap.add_argument("--baseline", default=BASELINE, help=f"commit timed against today in subprocesses (default "
                    f"{BASELINE}; 'none': skip)")
    ap.add_argument("--Ee", type=float, default=400.0)
    ap.add_argument("--Ev", type=float, default=25.0)
    args = ap.parse_args()
    print(f"case: Ee = {args.Ee:g}, Ev = {args.Ev:g}, gamma in [0.1, 0.4]")
    speed(args)
    if args.replay:
        replay(args)


if __name__ == "__main__":
    main()
