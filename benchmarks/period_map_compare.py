"""The comparison both period-map benchmarks run (simulate_period_map.py, simulate_compiled.py): a baseline
``period_map`` against the package's, per case and over one sweep of the DNS chapter's kind, in one run.

Not a benchmark of its own: run alone it only says so.
"""
import time

import numpy as np

from beltvib import BeltParameters
from beltvib.solvers import simulate
from beltvib.solvers.simulate import ShootingOptions, n_steps_for, period_map, steady_state, sweep


def best_of(f, repeat=3):
    """(the smallest CPU time of ``repeat`` calls of f, the last result)."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.process_time()
        out = f()
        best = min(best, time.process_time() - t0)
    return best, out


def compare_cases(baseline, cases, repeat=3):
    """Per case (label, parameters or problem, N): one period at a resonant orbit (gamma = 0.235, h_omega = 1) with
    and without the monodromy, the baseline against the package's ``period_map``: both times, their ratio and the
    largest relative difference of the end state (and of the monodromy matrix)."""
    width = max(len(label) for label, _, _ in cases)
    print(f"{'case':{width}s} {'mono':>5s} {'baseline s':>11s} {'new s':>8s} {'ratio':>6s} {'max rel diff':>13s}")
    for label, p, n in cases:
        st = steady_state(p, 0.235, n, options=ShootingOptions(h_omega=1.0))     # a resonant orbit (large amplitude)
        m = st.model
        ns = n_steps_for(m, 1.0)
        for mono in (False, True):
            t_old, (y_old, phi_old, _) = best_of(lambda: baseline(m, st.y0, ns, monodromy=mono), repeat)
            t_new, (y_new, phi_new, _) = best_of(lambda: period_map(m, st.y0, ns, monodromy=mono), repeat)
            d = np.max(np.abs(y_new - y_old)) / np.max(np.abs(y_old))
            if mono:
                d = max(d, np.max(np.abs(phi_new - phi_old)) / np.max(np.abs(phi_old)))
            print(f"{label:{width}s} {str(mono):>5s} {t_old:11.4f} {t_new:8.4f} {t_old / t_new:6.1f} {d:13.1e}")


def compare_sweep(baseline, params=None):
    """One up sweep (Fig. 4's parameters by default, N = 16, gamma 0.2-0.26 by 0.0025, refined 3 times) with the
    package's ``period_map`` and with the baseline swapped in: times, ratio, whether the speeds and convergence
    verdicts agree and the largest relative difference of the midspan amplitudes."""
    params = BeltParameters(Ee=400.0, Ev=25.0) if params is None else params
    g = np.round(np.arange(0.2, 0.26 + 1e-9, 0.0025), 6)
    kw = dict(direction="up", n_modes=16, options=ShootingOptions(h_omega=1.0), refine=3, progress=False)
    t0 = time.process_time()
    new = sweep(params, g, **kw)
    t_new = time.process_time() - t0
    simulate.period_map = baseline
    try:
        t0 = time.process_time()
        old = sweep(params, g, **kw)
        t_old = time.process_time() - t0
    finally:
        simulate.period_map = period_map
    same = np.array_equal(old.gamma, new.gamma) and np.array_equal(old.converged, new.converged)
    d = np.nanmax(np.abs(new.midspan_amplitude / old.midspan_amplitude - 1)) if same else float("nan")
    print(f"sweep up, N=16, {g.size} speeds (+{new.gamma.size - g.size} refined): baseline {t_old:.1f} s CPU, new "
          f"{t_new:.1f} s, ratio {t_old / t_new:.1f}; same speeds and verdicts: {same}, max rel. diff. of the "
          f"midspan amplitudes {d:.1e}")


if __name__ == "__main__":
    print("period_map_compare: the shared part of simulate_period_map.py and simulate_compiled.py (nothing to run)")
