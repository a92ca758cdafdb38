"""Harmonic-balance continuation of one full response curve against the DNS sweep of the same curve, in one run.

Case: Fig. 4 parameters (Ee = 400, Ev = 25 by default), Galerkin model with N = 8 sine modes, gamma in
[0.1, 0.4].  The harmonic balance (H = 3) traces the whole curve, stable and unstable branches and folds,
with Floquet stability at every point: aim < 10 s.  The reference is what one would do without it: a
speed sweep up (simulate.sweep: shooting + Newton on the period map, RK4, h omega_max <= 0.5, each speed
starting from the previous one), which finds only the stable states its path lands on.  The script prints
both times, the time per computed state, the ratio, and the agreement: at every sweep speed, the DNS
amplitude against the nearest stable HB state at exactly that speed (Newton from the curve), and the jumps of the sweep against the HB
folds.

Usage:  .venv/bin/python benchmarks/harmonic_balance.py [--n-speeds 16] [--Ev 25] [--harmonics 3] [--repeat 1]
"""
import argparse
import os
import time
import warnings

# small dense matrices: BLAS threads only contend for the cores of a shared machine (set before numpy loads;
# it applies to both methods compared here)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np  # noqa: E402

from beltvib import BeltParameters  # noqa: E402
from beltvib.analysis import hb_states_at  # noqa: E402
from beltvib.harmonic_balance import continuation  # noqa: E402
from beltvib.simulate import sweep  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n-speeds", type=int, default=16, help="speeds of the DNS sweep (default 16)")
    ap.add_argument("--Ev", type=float, default=25.0)
    ap.add_argument("--Ee", type=float, default=400.0)
    ap.add_argument("--harmonics", type=int, default=3)
    ap.add_argument("--n-modes", type=int, default=8)
    ap.add_argument("--repeat", type=int, default=1, help="HB repetitions (best time reported)")
    args = ap.parse_args()
    params = BeltParameters(Ee=args.Ee, Ev=args.Ev)
    span = (0.1, 0.4)

    times = []
    for _ in range(max(1, args.repeat)):
        t0 = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            curve = continuation(params, span, n_modes=args.n_modes, harmonics=args.harmonics)
        times.append(time.perf_counter() - t0)
    t_hb = min(times)

    gam = np.linspace(span[0], span[1], args.n_speeds)
    t0 = time.perf_counter()
    dns = sweep(params, gam, direction="up", n_modes=args.n_modes, progress=False)
    t_dns = time.perf_counter() - t0

    diffs, where = [], []
    for g, a, ok in zip(dns.gamma, dns.midspan_amplitude, dns.converged):
        cand = np.array([st.midspan_amplitude for st in hb_states_at(curve, float(g)) if st.stable])
        if ok and cand.size:
            diffs.append(np.min(np.abs(cand - a)) / a)
            where.append(g)
    diffs = np.array(diffs)
    # a jump down of the sweep up: the amplitude falls by more than half between consecutive speeds
    a = dns.midspan_amplitude
    jumps = [f"({dns.gamma[i]:.3f}, {dns.gamma[i + 1]:.3f})" for i in range(a.size - 1) if a[i + 1] < 0.5 * a[i]]

    print(f"case: Ee = {args.Ee:g}, Ev = {args.Ev:g}, N = {args.n_modes}, gamma in [{span[0]:g}, {span[1]:g}]")
    print(f"harmonic balance (H = {args.harmonics}): {t_hb:6.2f} s for {curve.gamma.size} states on "
          f"{curve.n_branches} branch(es), stable and unstable, {curve.folds.size} folds "
          f"({' '.join(f'{f:.5f}' for f in curve.folds)}), converged = {curve.converged}"
          f"{' (warnings: ' + str(len(caught)) + ')' if caught else ''}")
    print(f"   continuation {curve.timing['continuation_s']:.2f} s, Floquet + outputs "
          f"{curve.timing['total_s'] - curve.timing['continuation_s']:.2f} s; "
          f"{1e3 * t_hb / curve.gamma.size:.2f} ms per state")
    print(f"DNS sweep up ({args.n_speeds} speeds): {t_dns:6.2f} s, {1e3 * t_dns / args.n_speeds:.1f} ms per state, "
          f"{int(dns.converged.sum())}/{dns.gamma.size} converged, jump down between {', '.join(jumps) or 'none'}")
    print(f"ratio DNS / HB: whole run {t_dns / t_hb:.1f}x, per state {t_dns / args.n_speeds / (t_hb / curve.gamma.size):.0f}x")
    if diffs.size:
        print(f"agreement: max relative difference |DNS - nearest stable HB| / DNS over {diffs.size} speeds = "
              f"{diffs.max():.2e} at gamma = {where[int(np.argmax(diffs))]:.3f} (median {np.median(diffs):.2e}); the "
              f"difference is the H = {args.harmonics} truncation plus the RK4 error of the DNS")
    print(f"aim: HB curve < 10 s -> {'met' if t_hb < 10 else 'NOT met'}")


if __name__ == "__main__":
    main()
