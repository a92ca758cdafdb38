"""stability_points="changes" against "every" on a set of curves: every stability flag must agree (issue #23).

The curves: E_e = 400, 800, 1000 x E_v = 0, 25, 50 x both forcing conventions x (N, H) = (8, 5), (12, 7) over the
paper's span gamma in [0.1, 0.4] (the levels of harmonic_balance.md and paper_by_the_pde.md; E_v = 0 at (8, 5) only:
an undamped belt computes every point under both settings, one code path), plus the primary
tips over [0.2, 0.3] at (16, 9) (paper_by_the_pde.md's check level) and the full span at (8, 3) for E_e = 400, 1000,
E_v = 25.  Printed per curve: points, points whose multipliers "changes" computed, flags that differ, CPU of both;
at the end the totals.  Exit status 1 if any flag differs.

Usage:  .venv/bin/python benchmarks/hb_stability_agreement.py [--quick]
"""
import argparse
import os
import sys
import time
import warnings

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np  # noqa: E402

from beltvib import BeltParameters  # noqa: E402
from beltvib.solvers.harmonic_balance import continuation  # noqa: E402


def cases(quick=False):
    out = []
    for Ee in (400.0, 800.0, 1000.0):
        for Ev in (0.0, 25.0, 50.0):
            for fc in ("derived", "printed"):
                for lv in ((8, 5),) if quick or not Ev else ((8, 5), (12, 7)):
                    out.append((Ee, Ev, fc, (0.1, 0.4), lv))
    if not quick:
        for Ee in (400.0, 1000.0):
            for fc in ("derived", "printed"):
                out.append((Ee, 25.0, fc, (0.2, 0.3), (16, 9)))
                out.append((Ee, 25.0, fc, (0.1, 0.4), (8, 3)))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="only (8, 5)")
    args = ap.parse_args()
    bad = n_pts = n_done = 0
    t_every = t_changes = 0.0
    for Ee, Ev, fc, span, (N, H) in cases(args.quick):
        p = BeltParameters(Ee=Ee, Ev=Ev, forcing_convention=fc)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t0 = time.process_time()
            every = continuation(p, span, n_modes=N, harmonics=H, stability_points="every")
            t1 = time.process_time()
            changes = continuation(p, span, n_modes=N, harmonics=H, stability_points="changes")
            t2 = time.process_time()
        t_every, t_changes = t_every + t1 - t0, t_changes + t2 - t1
        same_shape = every.stable.shape == changes.stable.shape
        diff = np.flatnonzero(every.stable != changes.stable) if same_shape else np.array([-1])
        done = int(np.sum(~np.isnan(changes.floquet_max)))
        bad += diff.size
        n_pts, n_done = n_pts + every.gamma.size, n_done + done
        where = "" if not diff.size else f" AT gamma {np.round(every.gamma[diff], 5).tolist()}"
        print(f"Ee={Ee:g} Ev={Ev:g} {fc:8s} {span} N={N} H={H}: {every.gamma.size} points, {done} computed, "
              f"{diff.size} flags differ{where}; CPU every {t1 - t0:.2f} s, changes {t2 - t1:.2f} s", flush=True)
    print(f"total: {n_pts} points, multipliers at {n_done} ({n_done / max(n_pts, 1):.1%}); {bad} flags differ; "
          f"CPU every {t_every:.1f} s, changes {t_changes:.1f} s")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
