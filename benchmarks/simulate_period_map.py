"""Benchmark of the DNS kernel, beltvib.solvers.simulate.period_map, against the step-by-step path it replaced, in one
run.

The baseline is the previous ``period_map`` (kept verbatim below): per RK4 stage it called the model's
restoring force for one sample and, with the monodromy, formed the 2N x 2N matrix A and the RK4 step matrix of
the variational equation at every step.  The new one fuses the linear terms and the slopes at the quadrature
nodes into one product per stage, and forms the monodromy from the stored stage states afterwards, all
Jacobians in one batch.  Same scheme, same step count: the script prints the largest relative difference of
the end states and monodromy matrices (rounding only), then the time ratio per case, then one sweep
(Fig. 4's parameters, N = 16, h_omega = 1 as the DNS chapter) with each kernel.
Run:  .venv/bin/python benchmarks/simulate_period_map.py
"""
import time
from dataclasses import replace

import numpy as np

from beltvib import BeltParameters
from beltvib.solvers import simulate
from beltvib.solvers.galerkin import GalerkinModel
from beltvib.numerics.monodromy import rk4_step_matrices
from beltvib.model.problem import BeltProblem
from beltvib.solvers.simulate import ShootingOptions, n_steps_for, period_map, steady_state, sweep


def baseline_period_map(model, y0, n_steps, monodromy=True, store=False, n_periods=1):
    """The previous beltvib.solvers.simulate.period_map (step by step, one sample per call)."""
    n = model.n_modes
    y0 = np.asarray(y0, dtype=float)
    h = model.period / n_steps
    tau_half = 0.5 * h * np.arange(2 * n_steps + 1)
    force = model.external_force(tau_half)
    chord = None if model.slope == "w" else np.stack(model.chord_at(model.Omega * tau_half), axis=1)[:, :, None]
    gd_t = (model.gyroscopic + model.damping).T
    gd = model.gyroscopic + model.damping
    kd = np.diag(model.stiffness).copy()
    kmat = model.stiffness
    eye_n = np.eye(n)

    def acc(i, q, v):
        r = model.restoring_samples(q[None], v[None], chord=None if chord is None else chord[i])[0]
        return force[i] - v @ gd_t - kd * q - r

    def a_var(i, q, v):
        c = None if chord is None else chord[i]
        r, jq, jqd = model.restoring_samples(q[None], v[None], chord=c, jacobian=True)
        r = r[0]
        a = force[i] - v @ gd_t - kd * q - r
        amat = np.zeros((2 * n, 2 * n))
        amat[:n, n:] = eye_n
        amat[n:, :n] = -(kmat + jq[0])
        amat[n:, n:] = -(gd + jqd[0])
        return a, amat

    q, v = y0[:n].copy(), y0[n:].copy()
    samples = np.empty((n_steps, 2 * n)) if store else None
    if monodromy:
        phi = np.eye(2 * n)
        for s in range(n_steps):
            if store:
                samples[s, :n], samples[s, n:] = q, v
            i = 2 * s
            a1, m1 = a_var(i, q, v)
            q2, v2 = q + 0.5 * h * v, v + 0.5 * h * a1
            a2, m2 = a_var(i + 1, q2, v2)
            q3, v3 = q + 0.5 * h * v2, v + 0.5 * h * a2
            a3, m3 = a_var(i + 1, q3, v3)
            q4, v4 = q + h * v3, v + h * a3
            a4, m4 = a_var(i + 2, q4, v4)
            q = q + h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4)
            v = v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
            phi = rk4_step_matrices(m1, m2, m3, m4, h) @ phi
        return np.concatenate([q, v]), phi, samples
    for period in range(n_periods):
        last = period == n_periods - 1
        for s in range(n_steps):
            if store and last:
                samples[s, :n], samples[s, n:] = q, v
            i = 2 * s
            a1 = acc(i, q, v)
            q2, v2 = q + 0.5 * h * v, v + 0.5 * h * a1
            a2 = acc(i + 1, q2, v2)
            q3, v3 = q + 0.5 * h * v2, v + 0.5 * h * a2
            a3 = acc(i + 1, q3, v3)
            q4, v4 = q + h * v3, v + h * a3
            a4 = acc(i + 2, q4, v4)
            q = q + h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4)
            v = v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return np.concatenate([q, v]), None, samples


def best_of(f, repeat=3):
    best = np.inf
    for _ in range(repeat):
        t0 = time.process_time()
        out = f()
        best = min(best, time.process_time() - t0)
    return best, out


def main():
    base = BeltParameters(Ee=400.0, Ev=25.0)
    cases = [("full, N=16", base, 16),
             ("full, N=16, Ev=0", replace(base, Ev=0.0), 16),
             ("quasi-static derived, N=16", BeltProblem(base, model="quasi-static"), 16),
             ("quasi-static paper, N=16", BeltProblem(base, model="quasi-static", viscous="paper"), 16),
             ("full, total slope, N=16", BeltProblem(base, slope="total"), 16),
             ("full, material law, N=8", replace(base, kelvin="material"), 8),
             ("full, N=32", base, 32)]
    print(f"{'case':32s} {'mono':>5s} {'baseline s':>11s} {'new s':>8s} {'ratio':>6s} {'max rel diff':>13s}")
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
            print(f"{label:32s} {str(mono):>5s} {t_old:11.4f} {t_new:8.4f} {t_old / t_new:6.1f} {d:13.1e}")
    # one sweep of the DNS chapter's kind, each kernel (the module's period_map swapped for the baseline)
    g = np.round(np.arange(0.2, 0.26 + 1e-9, 0.0025), 6)
    t0 = time.process_time()
    new = sweep(base, g, direction="up", n_modes=16, options=ShootingOptions(h_omega=1.0), refine=3, progress=False)
    t_new = time.process_time() - t0
    simulate.period_map = baseline_period_map
    try:
        t0 = time.process_time()
        old = sweep(base, g, direction="up", n_modes=16, options=ShootingOptions(h_omega=1.0), refine=3,
                    progress=False)
        t_old = time.process_time() - t0
    finally:
        simulate.period_map = period_map
    same = np.array_equal(old.gamma, new.gamma) and np.array_equal(old.converged, new.converged)
    d = np.nanmax(np.abs(new.midspan_amplitude / old.midspan_amplitude - 1)) if same else float("nan")
    print(f"sweep up, N=16, {g.size} speeds (+{new.gamma.size - g.size} refined): baseline {t_old:.1f} s CPU, new "
          f"{t_new:.1f} s, ratio {t_old / t_new:.1f}; same speeds and verdicts: {same}, max rel. diff. of the "
          f"midspan amplitudes {d:.1e}")


if __name__ == "__main__":
    main()
