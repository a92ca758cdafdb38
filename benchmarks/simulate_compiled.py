"""Benchmark of the compiled RK4 period map (beltvib.solvers.stages, Numba) against the fused Python loop it replaced,
in one run.

The baseline is the previous ``period_map`` for the full model with the paper's Kelvin law (kept below): the same RK4
scheme and the same fused stage function (one product y @ b per stage, then the cubic stress), written as numpy
operations called from a Python loop.  The compiled loop runs the same sums in a fixed order (explicit loops, no BLAS),
so the states differ by rounding only; the script prints that difference, the time ratio of one period (with and
without the monodromy matrix, which stays numpy), and one sweep of the DNS chapter's kind with each.
Run:  .venv/bin/python benchmarks/simulate_compiled.py
"""
import time
from dataclasses import replace

import numpy as np

from beltvib import BeltParameters
from beltvib.solvers import simulate
from beltvib.solvers.simulate import ShootingOptions, n_steps_for, period_map, steady_state, sweep


def _fused_python_stage(model, force):
    """The previous GalerkinModel.stage_function for the full model, paper's Kelvin law, slope of w (verbatim)."""
    n = model.n_modes
    lin = model.linear_operator()
    ee, ev = float(model.params.Ee), float(model.params.Ev)
    arrays = model.stage_arrays(force)          # the same b and w the compiled stage uses
    b, w = arrays.b, arrays.w
    nq = w.shape[0]
    assert np.array_equal(b[:, 2 * nq:], lin) and ee != 0.0
    if ev:
        def k(i, y):
            z = y @ b
            u = z[:nq]
            t = z[nq:2 * nq] + u
            t *= u
            t *= u
            return np.concatenate((y[n:], force[i] - z[2 * nq:] - t @ w))
    else:
        def k(i, y):
            z = y @ b
            u = z[:nq]
            t = u * u
            t *= u
            return np.concatenate((y[n:], force[i] - z[2 * nq:] - t @ w))
    return k


def baseline_period_map(model, y0, n_steps, monodromy=True, store=False, n_periods=1):
    """The previous beltvib.solvers.simulate.period_map: the fused Python stage function in the package's Python RK4
    loop (the one the models without compiled stages still run)."""
    y0 = np.asarray(y0, dtype=float)
    h = model.period / n_steps
    force = model.external_force(0.5 * h * np.arange(2 * n_steps + 1))
    y, samples, stages = simulate._rk4_python(_fused_python_stage(model, force), y0, n_steps, h, n_periods, store,
                                              monodromy)
    phi = simulate._monodromy(model, stages, None, h) if monodromy else None
    return y, phi, samples


def best_of(f, repeat=5):
    best = np.inf
    for _ in range(repeat):
        t0 = time.process_time()
        out = f()
        best = min(best, time.process_time() - t0)
    return best, out


def main():
    base = BeltParameters(Ee=400.0, Ev=25.0)
    t0 = time.process_time()
    steady_state(base, 0.15, 4, options=ShootingOptions(h_omega=1.0))
    print(f"first call (Numba compilation, or loading its cache): {time.process_time() - t0:.2f} s CPU")
    cases = [("full, N=16", base, 16), ("full, N=16, Ev=0", replace(base, Ev=0.0), 16), ("full, N=32", base, 32)]
    print(f"{'case':20s} {'mono':>5s} {'baseline s':>11s} {'compiled s':>11s} {'ratio':>6s} {'max rel diff':>13s}")
    for label, p, n in cases:
        st = steady_state(p, 0.235, n, options=ShootingOptions(h_omega=1.0))     # a resonant orbit (large amplitude)
        m = st.model
        ns = n_steps_for(m, 1.0)
        for mono in (False, True):
            t_old, (y_old, phi_old, _) = best_of(lambda: baseline_period_map(m, st.y0, ns, monodromy=mono))
            t_new, (y_new, phi_new, _) = best_of(lambda: period_map(m, st.y0, ns, monodromy=mono))
            d = np.max(np.abs(y_new - y_old)) / np.max(np.abs(y_old))
            if mono:
                d = max(d, np.max(np.abs(phi_new - phi_old)) / np.max(np.abs(phi_old)))
            print(f"{label:20s} {str(mono):>5s} {t_old:11.4f} {t_new:11.4f} {t_old / t_new:6.1f} {d:13.1e}")
    g = np.round(np.arange(0.2, 0.26 + 1e-9, 0.0025), 6)
    kw = dict(direction="up", n_modes=16, options=ShootingOptions(h_omega=1.0), refine=3, progress=False)
    t0 = time.process_time()
    new = sweep(base, g, **kw)
    t_new = time.process_time() - t0
    simulate.period_map = baseline_period_map
    try:
        t0 = time.process_time()
        old = sweep(base, g, **kw)
        t_old = time.process_time() - t0
    finally:
        simulate.period_map = period_map
    same = np.array_equal(old.gamma, new.gamma) and np.array_equal(old.converged, new.converged)
    d = np.nanmax(np.abs(new.midspan_amplitude / old.midspan_amplitude - 1)) if same else float("nan")
    print(f"sweep up, N=16, {g.size} speeds (+{new.gamma.size - g.size} refined): baseline {t_old:.1f} s CPU, "
          f"compiled {t_new:.1f} s, ratio {t_old / t_new:.1f}; same speeds and verdicts: {same}, max rel. diff. of "
          f"the midspan amplitudes {d:.1e}")


if __name__ == "__main__":
    main()
