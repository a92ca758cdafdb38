"""Whether the folds of the 800/25, M = 2 order-2 curve (22 in gamma in [0.233, 0.247], 7041 points at n_gamma = 301)
are the second-order flow's own or an artefact of its table or of the step control; prints the evidence in one run.

* steps: the continuation's scaled steps against its largest (are the points the curve's length or rejected steps?),
  and the curve again with the largest step doubled, halved and quartered (n_gamma = 151, 601, 1201);
* table: the curve through tables of 64 and 128 Chebyshev nodes (the default converges at 32);
* modes: v_1 on 40 and 60 modes per sign (default 32);
* roots: at gamma = 0.2355 the curve's crossings polished by Newton on the exact per-speed flow (SecondOrderFlow),
  and an independent search (Newton from 3000 random states on the table, the roots checked on the exact flow).

Each line gives the fold count and the largest change of the folds (nearest fold when the counts differ).

Usage:  .venv/bin/python benchmarks/order2_tangle.py [steps] [table] [modes] [roots]
"""
import os, sys, time
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np
from beltvib import BeltParameters
from beltvib.theory import multimode as mm
from beltvib.theory.response import response
from beltvib.numerics.continuation import newton

p = BeltParameters(Ee=800.0, Ev=25.0)
span = (0.21752865036985983, 0.3199318697032144)
which = sys.argv[1:] or ["steps", "table", "modes", "roots"]
base = mm.continuation(p, span, M=2, n_gamma=301, order=2)
f0 = np.sort(base.folds)
print(f"base: {base.gamma.size} points, {f0.size} folds in [{f0[0]:.5f}, {f0[-1]:.5f}], converged {base.converged}, "
      f"max residual {base.residual.max():.1e}")

# scaled step lengths (the continuation's metric) against ds_max
single = response(p, np.linspace(*span, 301), k=1).amplitude
amp = max(0.5 * float(np.nanmax(single)), 1e-12)
X = np.c_[base.B.real, base.B.imag]
ds = np.hypot(np.linalg.norm(np.diff(X, axis=0), axis=1) / amp, np.diff(base.gamma) / 0.1)
ds_max = (span[1] - span[0]) / 300 / 0.1
print(f"scaled steps: ds_max {ds_max:.3e}; median {np.median(ds):.3e}; share within 1% of ds_max "
      f"{np.mean(ds > 0.99 * ds_max):.3f}; share below ds_max/4 {np.mean(ds < 0.25 * ds_max):.3f}; "
      f"total arclength / ds_max {ds.sum() / ds_max:.0f}")


def match(a, b):
    """largest distance from each fold of a to the nearest of b, and back"""
    a, b = np.sort(a), np.sort(b)
    d = np.abs(a[:, None] - b[None])
    return max(np.max(np.min(d, axis=1)), np.max(np.min(d, axis=0)))


def report(label, c, t):
    f = np.sort(c.folds)
    same = f.size == f0.size
    d = np.max(np.abs(f - f0)) if same else match(f, f0)
    pk = abs(np.max(c.midspan_amplitude) / np.max(base.midspan_amplitude) - 1)
    print(f"{label}: {c.gamma.size} points, {f.size} folds, largest fold change {d:.2e}"
          f"{'' if same else ' (nearest-fold distance)'}, peak change {pk:.1e}, converged {c.converged}, {t:.1f} s"
          + ("" if c.converged else f" ({c.messages[0].split(' at g')[0]}: the folds met twice by a second seed)"),
          flush=True)


if "steps" in which:
    for n in (151, 601, 1201):
        t = time.process_time()
        c = mm.continuation(p, span, M=2, n_gamma=n, order=2)
        report(f"n_gamma = {n} (ds_max x {300 / (n - 1):.2f})", c, time.process_time() - t)

if "table" in which:
    Orig = mm.TabulatedSecondOrderFlow
    for nodes in ((64,), (128,)):
        class Fine(Orig):
            def __init__(self, exact, domain, node_counts=nodes):
                super().__init__(exact, domain, node_counts)
        mm.TabulatedSecondOrderFlow = Fine
        try:
            t = time.process_time()
            c = mm.continuation(p, span, M=2, n_gamma=301, order=2)
        finally:
            mm.TabulatedSecondOrderFlow = Orig
        report(f"table of {nodes[0]} nodes (default 32)", c, time.process_time() - t)

if "modes" in which:
    for nm in (40, 60):
        t = time.process_time()
        c = mm.continuation(p, span, M=2, n_gamma=301, order=2, n_modes=nm)
        report(f"v_1 on n_modes = {nm} (default {base.n_modes})", c, time.process_time() - t)

if "roots" in which:
    exact = mm.SecondOrderFlow(p, 1, 2, "full", "derived")
    g = 0.2355
    # the curve's crossings of gamma = g, each polished by Newton on the exact (per-speed) flow
    G = base.gamma
    cross = []
    for i in np.flatnonzero((G[:-1] - g) * (G[1:] - g) <= 0):
        w = (g - G[i]) / (G[i + 1] - G[i])
        x0 = X[i] + w * (X[i + 1] - X[i])
        x, ok, _ = newton(exact.residual, x0, g, tol=1e-11, norm=exact.norm)
        cross.append((x, ok, exact.norm(exact.residual(x, g, False), g), np.max(np.abs(x - x0)) / np.max(np.abs(x))))
    xs = np.array([c[0] for c in cross])
    print(f"gamma = {g}: the curve crosses {len(cross)} times; Newton on the exact flow converges from all: "
          f"{all(c[1] for c in cross)}; largest exact residual {max(c[2] for c in cross):.1e}; largest move from the "
          f"interpolated crossing {max(c[3] for c in cross):.1e} relative")
    dist = np.max(np.abs(xs[:, None] - xs[None]), axis=-1) + np.eye(len(xs)) * 1e9
    print(f"  distinct: smallest distance between two crossings {dist.min() / np.max(np.abs(xs)):.2e} of the size; "
          f"midspan amplitudes {np.round(np.sort(exact.midspan(xs, np.full(len(xs), g))), 5)}")
    # independent: Newton from random starts (the table: fast), roots polished and checked on the exact flow
    tab = mm.TabulatedSecondOrderFlow(exact, (span[0] - 1e-3, span[1] + 1e-3))
    rng = np.random.default_rng(0)
    roots = []
    n_start = 3000
    scale = np.max(np.abs(xs), axis=0)
    for _ in range(n_start):
        x0 = scale * rng.uniform(-1.5, 1.5, 6) * (rng.random(6) ** 2)
        x, ok, _ = newton(tab.residual, x0, g, tol=1e-11, max_iter=60, norm=tab.norm)
        if ok and not any(np.max(np.abs(x - r)) < 1e-7 * np.max(np.abs(x)) for r in roots):
            roots.append(x)
    roots = np.array(roots)
    on_curve = [np.min(np.max(np.abs(xs - r), axis=1)) < 1e-6 * np.max(np.abs(r)) for r in roots]
    res = [exact.norm(exact.residual(r, g, False), g) for r in roots]
    print(f"  {n_start} random Newton starts: {len(roots)} distinct roots (exact residual <= {max(res):.1e}), "
          f"{sum(on_curve)} of them crossings of the curve; crossings found by the search "
          f"{sum(np.min(np.max(np.abs(roots - x), axis=1)) < 1e-6 * np.max(np.abs(x)) for x in xs)} of {len(xs)}")
    off = [r for r, o in zip(roots, on_curve) if not o]
    if off:
        print("  roots off the curve (midspan):", np.round(tab.midspan(np.array(off), np.full(len(off), g)), 5))
