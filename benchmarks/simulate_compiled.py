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
from beltvib.solvers.simulate import ShootingOptions, steady_state

from period_map_compare import compare_cases, compare_sweep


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


def main():
    base = BeltParameters(Ee=400.0, Ev=25.0)
    t0 = time.process_time()
    steady_state(base, 0.15, 4, options=ShootingOptions(h_omega=1.0))
    print(f"first call (Numba compilation, or loading its cache): {time.process_time() - t0:.2f} s CPU")
    compare_cases(baseline_period_map, [("full, N=16", base, 16), ("full, N=16, Ev=0", replace(base, Ev=0.0), 16),
                                        ("full, N=32", base, 32)], repeat=5)
    compare_sweep(baseline_period_map, base)


if __name__ == "__main__":
    main()
