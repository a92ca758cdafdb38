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
from dataclasses import replace

import numpy as np

from beltvib import BeltParameters
from beltvib.model.problem import BeltProblem
from beltvib.numerics.monodromy import rk4_step_matrices

from period_map_compare import compare_cases, compare_sweep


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


def main():
    base = BeltParameters(Ee=400.0, Ev=25.0)
    compare_cases(baseline_period_map, [
        ("full, N=16", base, 16),
        ("full, N=16, Ev=0", replace(base, Ev=0.0), 16),
        ("quasi-static derived, N=16", BeltProblem(base, model="quasi-static"), 16),
        ("quasi-static paper, N=16", BeltProblem(base, model="quasi-static", viscous="paper"), 16),
        ("full, total slope, N=16", BeltProblem(base, slope="total"), 16),
        ("full, material law, N=8", replace(base, kelvin="material"), 8),
        ("full, N=32", base, 32)])
    # one sweep of the DNS chapter's kind, each kernel (the module's period_map swapped for the baseline)
    compare_sweep(baseline_period_map, base)


if __name__ == "__main__":
    main()
