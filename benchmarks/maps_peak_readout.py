"""The maps' peak read-out against a very fine continuation: is the peak's change under refinement the read-out?

For each case (E_e, E_v, forcing scale; span (0.15, 0.4) of the validity maps) and each (N, H), the harmonic-balance
curve is traced twice (without stability): with the continuation's default step (``ds_max`` = 0.3, what the maps
use) and with a very fine one (``--fine-ds``, default 0.01: ten times more points; its largest traced point and
its parabola agree to ~1e-8).  The peak of the default curve is read three ways, each against the fine curve's
peak (relative):

* (a) the largest traced point;
* (b) the maps' read-out (:func:`beltvib.studies.maps.curve_summary`: the parabola in gamma through the three points
  around it when the branch is monotone in gamma there, else (a));
* (c) a read-out that does not depend on the parametrization: the parabola in the arclength (chord length of
  (gamma / 0.1, amplitude / its maximum), the continuation's own scaling) through the same three points.

Then the change of the peak between consecutive (N, H) (the maps' ``ref_change_peak``) by each read-out and on
the fine curves: if the fine change and (b)'s agree, the change is the harmonic balance's, not the read-out's.

Usage:  .venv/bin/python benchmarks/maps_peak_readout.py [--case 400 25 0.25 --case 400 25 1 ...]
            [--levels 16,9 20,11] [--fine-ds 0.01]
"""
import argparse
import os
import time
import warnings

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np  # noqa: E402

SPAN = (0.15, 0.4)


def arclength_parabola(gamma, amp, branch, gamma_scale=0.1):
    """Vertex of the parabola in chord length through the three points around the largest one (c)."""
    i = int(np.argmax(amp))
    sel = np.flatnonzero(branch == branch[i])
    j = int(np.flatnonzero(sel == i)[0])
    g, a = gamma[sel], amp[sel]
    if j == 0 or j == sel.size - 1:
        return float(a[j])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(g) / gamma_scale, np.diff(a) / a[j]))])
    k = slice(j - 1, j + 2)
    c2, c1, c0 = np.polyfit(s[k] - s[j], a[k], 2)
    return float(c0 - c1 ** 2 / (4 * c2)) if c2 < 0 else float(a[j])


def main():
    from beltvib import BeltParameters
    from beltvib.studies import maps
    from beltvib.numerics.continuation import ContinuationOptions
    from beltvib.solvers.harmonic_balance import continuation

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", nargs=3, type=float, action="append", metavar=("EE", "EV", "SCALE"))
    ap.add_argument("--levels", nargs="+", default=["16,9", "20,11"])
    ap.add_argument("--fine-ds", type=float, default=0.01)
    args = ap.parse_args()
    cases = args.case or [(400.0, 25.0, 0.25), (400.0, 25.0, 1.0)]
    levels = [tuple(int(v) for v in lv.split(",")) for lv in args.levels]
    for Ee, Ev, scale in cases:
        p = BeltParameters(Ee=Ee, Ev=Ev, e1=scale * BeltParameters.E1_PAPER)
        print(f"E_e = {Ee:g}, E_v = {Ev:g}, scale {scale:g}, span {SPAN}")
        peaks = []
        for N, H in levels:
            curves = {}
            for label, ds in (("default", 0.3), ("fine", args.fine_ds)):
                t0 = time.process_time()
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    c = continuation(p, SPAN, n_modes=N, harmonics=H, stability="none",
                                     options=ContinuationOptions(ds_max=ds, ds=min(0.01, ds), max_steps=20000))
                curves[label] = (c, time.process_time() - t0)
            c, t_def = curves["default"]
            f, t_fine = curves["fine"]
            fine = max(float(np.max(f.midspan_amplitude)),
                       maps.curve_summary(f, SPAN)[0])
            ra = float(np.max(c.midspan_amplitude))
            rb = maps.curve_summary(c, SPAN)[0]
            rc = arclength_parabola(c.gamma, c.midspan_amplitude, c.branch)
            peaks.append((fine, ra, rb, rc))
            print(f"  ({N}, {H}): fine peak {fine:.10e} ({f.gamma.size} points, {t_fine:.1f} s); default curve "
                  f"({c.gamma.size} points, {t_def:.1f} s) read as (a) largest point {ra / fine - 1:+.1e}, "
                  f"(b) maps' parabola in gamma {rb / fine - 1:+.1e}, (c) parabola in arclength {rc / fine - 1:+.1e}")
        for (N0, H0), (N1, H1), p0, p1 in zip(levels[:-1], levels[1:], peaks[:-1], peaks[1:]):
            ch = [abs(p0[k] / p1[k] - 1.0) for k in range(4)]
            print(f"  change ({N0}, {H0}) -> ({N1}, {H1}): fine {ch[0]:.2e}; read as (a) {ch[1]:.2e}, (b) {ch[2]:.2e}, "
                  f"(c) {ch[3]:.2e}")


if __name__ == "__main__":
    main()
