"""Benchmark of beltvib.solvers.simulate against a plain solve_ivp reference, in one run.

1. One steady state, N = 8, gamma = 0.22 (Fig. 4 parameters, Ee = 400, Ev = 25): aim < 1 s.
2. A 25-speed sweep up and then down, N = 16, gamma in [0.1, 0.4] (no jump refinement: exactly 25 speeds
   each way): aim >= 10x faster than the reference.

The reference solves the same problem the straightforward way: the same Newton iteration on the period map,
but each period map is ``scipy.integrate.solve_ivp`` (RK45, rtol = 1e-10, atol = 1e-14) on the state and
its variational equations, with a right-hand side that evaluates the weak-form integrals by numpy's
trapezoid on a fixed grid at every call (vectorised numpy, but no precomputed products, no cached forcing).
Equal accuracy: both stop at the same Newton tolerance, and the script prints the largest relative difference of
the midspan amplitudes.  The reference runs on a 5-speed window approaching the resonance peak (the full sweep
would take ~15 min on this machine), compared with our sweep of the same speeds; ``--full`` runs it on all 25.
Run:  .venv/bin/python benchmarks/simulate.py  [--full]
"""
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

from beltvib import BeltParameters
from beltvib.solvers.galerkin import GalerkinModel, sine_basis
from beltvib.solvers.simulate import _linear_guess, steady_state, sweep

PARAMS = BeltParameters(Ee=400.0, Ev=25.0)


def reference_period_map(params, gamma, n, y0):
    """Plain: solve_ivp on (y, Phi) with a straightforward right-hand side."""
    m = GalerkinModel(params, gamma, n_modes=n)
    xi = np.linspace(0.0, 1.0, 2 * n + 3)
    dphi = sine_basis(n, xi, derivative=1)
    G, K, f, om = m.gyroscopic, m.stiffness, m.forcing, m.Omega
    ee, ev = params.Ee, params.Ev

    def rhs(t, z):
        q, v = z[:n], z[n:2 * n]
        phi = z[2 * n:].reshape(2 * n, 2 * n)
        u, ud = dphi @ q, dphi @ v
        sigma = 0.5 * ee * u**2 + ev * u * ud
        r = np.trapezoid((sigma * u)[:, None] * dphi, xi, axis=0)
        pp = dphi[:, :, None] * dphi[:, None, :]
        jq = np.trapezoid((1.5 * ee * u**2 + 2 * ev * u * ud)[:, None, None] * pp, xi, axis=0)
        jqd = np.trapezoid((ev * u**2)[:, None, None] * pp, xi, axis=0)
        force = 2 * np.real(f * np.exp(1j * om * t))
        a = force - G @ v - K @ q - r
        jac = np.block([[np.zeros((n, n)), np.eye(n)], [-(K + jq), -(G + jqd)]])
        return np.concatenate([v, a, (jac @ phi).ravel()])

    z0 = np.concatenate([y0, np.eye(2 * n).ravel()])
    sol = solve_ivp(rhs, (0.0, m.period), z0, method="RK45", rtol=1e-10, atol=1e-14)
    zT = sol.y[:, -1]
    return m, zT[:2 * n], zT[2 * n:].reshape(2 * n, 2 * n)


def reference_sweep(params, gammas, n, rtol=1e-9, max_iter=30):
    amps, conv, y = [], [], None
    for g in gammas:
        m0 = GalerkinModel(params, g, n_modes=n)
        y = _linear_guess(m0) if y is None else y
        w = np.concatenate([np.ones(n), np.full(n, 1 / m0.Omega)])
        ok = False
        for _ in range(max_iter):
            m, yT, phi = reference_period_map(params, g, n, y)
            res = yT - y
            if np.linalg.norm(res * w) < rtol * np.linalg.norm(y * w):
                ok = True
                break
            dy = np.linalg.solve(phi - np.eye(2 * n), -res)
            lim = 0.5 * np.linalg.norm(y * w)
            if np.linalg.norm(dy * w) > lim:
                dy *= lim / np.linalg.norm(dy * w)
            y = y + dy
        # amplitude from a dense trajectory of one period
        t = np.linspace(0, m.period, 1025)[:-1]
        sol = solve_ivp(lambda tt, z: m.rhs(tt, z), (0, m.period), y, t_eval=t, method="RK45", rtol=1e-10, atol=1e-14)
        amps.append(np.max(np.abs(m.midspan(sol.y[:n].T))))
        conv.append(ok)
    return np.array(amps), np.array(conv)


def main(full=False):
    # 1. one steady state, N = 8
    t0 = time.perf_counter()
    st = steady_state(PARAMS, 0.22, n_modes=8)
    t_one = time.perf_counter() - t0
    print(f"one steady state N=8 gamma=0.22: {t_one:.3f} s (aim < 1 s), converged={st.converged}, "
          f"midspan amplitude {st.midspan_amplitude:.6e}")

    # 2. sweep up and down, 25 speeds, N = 16
    g = np.linspace(0.1, 0.4, 25)
    t0 = time.perf_counter()
    up = sweep(PARAMS, g, direction="up", n_modes=16, progress=False, refine=0)
    down = sweep(PARAMS, g, direction="down", n_modes=16, progress=False, refine=0)
    t_sweep = time.perf_counter() - t0
    print(f"sweep up+down, 25 speeds, N=16: {t_sweep:.2f} s ({t_sweep / 50:.3f} s per speed), "
          f"all converged={bool(up.converged.all() and down.converged.all())}")

    # reference: the same up sweep on a 5-speed window approaching the resonance peak (single-valued there)
    # (all 25 with --full),
    # against our sweep of exactly the same speeds (both start cold at the first one)
    sub = g if full else g[6:11]
    t0 = time.perf_counter()
    ours_sub = sweep(PARAMS, sub, direction="up", n_modes=16, progress=False, refine=0)
    t_ours = time.perf_counter() - t0
    t0 = time.perf_counter()
    ref_amp, ref_ok = reference_sweep(PARAMS, sub, 16)
    t_ref = time.perf_counter() - t0
    diff = np.max(np.abs(ref_amp - ours_sub.midspan_amplitude) / ours_sub.midspan_amplitude)
    print(f"same {sub.size} speeds (gamma {sub[0]:.4f} .. {sub[-1]:.4f}): beltvib {t_ours:.2f} s, "
          f"reference (solve_ivp RK45 rtol 1e-10, plain RHS) {t_ref:.2f} s")
    print(f"speed-up: {t_ref / t_ours:.1f}x (aim >= 10x); estimated reference time for the 50-speed sweep: "
          f"{t_ref / sub.size * 50:.0f} s; max relative difference of midspan amplitudes: {diff:.2e} "
          f"(converged: beltvib {bool(ours_sub.converged.all())}, reference {bool(ref_ok.all())})")

if __name__ == "__main__":
    main(full="--full" in sys.argv)
