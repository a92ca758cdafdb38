"""Benchmark of the compiled first-order slow-flow residual (beltvib.theory.cubic_flow, Numba) against the numpy
residual it replaced, in one run.

The baseline is the previous ``SlowFlow._residual`` (kept below): the cubic terms summed into the equations and the
Jacobian by products with one-hot incidence matrices.  The script prints, per truncation M, the largest difference of
(R, dR/dx, dR/dgamma) (rounding only) and the time ratio of one call, then one first-order curve (M converged, the
reach chapter's kind) computed with each residual: its CPU and the largest change of its peak and folds.
Run:  .venv/bin/python benchmarks/slow_flow_compiled.py
"""
import time

import numpy as np

from beltvib.model.parameters import BeltParameters
from beltvib.numerics import readout
from beltvib.theory import multimode as mm


def baseline_residual(self, x, g, jacobian):
    """The previous SlowFlow._residual (numpy, incidence matrices)."""
    m = self.m
    if not hasattr(self, "_bench_to_dz"):
        st, G = self.st, self.st.g_idx.shape[0]
        E = np.zeros((3 * G, m * 2 * m), dtype=complex)
        for r in range(3):
            E[r * G + np.arange(G), st.g_target * 2 * m + st.g_idx[:, r]] = 1.0
        self._bench_to_dz, self._bench_diag = E, np.arange(m) * (2 * m) + np.arange(m)
    B = x[:m] + 1j * x[m:]
    sigma, fk, c = self.coeffs(g)
    Z = np.concatenate([B, np.conj(B)])
    z0, z1, z2 = Z[self._i0], Z[self._i1], Z[self._i2]
    z01 = z0 * z1
    mono = z01 * z2
    if not jacobian:
        F = self._lin * sigma * B + (c * mono) @ self._to_eq
        F[0] += fk
        return np.concatenate([F.real, F.imag])
    dsig, dfk, dc = self.dcoeffs(g)
    both = np.stack([c * mono, dc * mono]) @ self._to_eq
    F = self._lin * sigma * B + both[0]
    F[0] += fk
    dF = self._lin * dsig * B + both[1]
    dF[0] += dfk
    dZ = (np.concatenate([c * z1 * z2, c * z0 * z2, c * z01]) @ self._bench_to_dz).reshape(m, 2 * m)
    dZ.ravel()[self._bench_diag] += self._lin * sigma
    a, b = dZ[:, :m], dZ[:, m:]
    dFx, dFy = a + b, 1j * (a - b)
    J = np.empty((2 * m, 2 * m))
    J[:m, :m], J[:m, m:], J[m:, :m], J[m:, m:] = dFx.real, dFy.real, dFx.imag, dFy.imag
    return np.concatenate([F.real, F.imag]), J, np.concatenate([dF.real, dF.imag])


def main():
    p = BeltParameters.paper(400.0, Ev=25.0)
    print(f"{'M':>2s} {'G':>4s} {'baseline us':>12s} {'compiled us':>12s} {'ratio':>6s} {'max rel diff':>13s}")
    for M in (1, 3, 5, 7):
        sf = mm.SlowFlow(p, 1, M, "full", "derived")
        x = 0.01 * np.random.default_rng(1).standard_normal(2 * sf.m)
        new = sf._residual(x, 0.23, True)
        old = baseline_residual(sf, x, 0.23, True)
        d = max(np.max(np.abs(a - b)) / np.max(np.abs(b)) for a, b in zip(new, old))
        times = []
        for f in (lambda i: baseline_residual(sf, x, 0.23 + 1e-9 * i, True), lambda i: sf._residual(x, 0.23 + 1e-9 * i,
                                                                                                    True)):
            t0 = time.process_time()
            for i in range(3000):
                f(i)
            times.append((time.process_time() - t0) / 3000 * 1e6)
        G = sf.st.g_idx.shape[0]
        print(f"{M:2d} {G:4d} {times[0]:12.1f} {times[1]:12.1f} {times[0] / times[1]:6.1f} {d:13.1e}")
    span = (0.2, 0.3)
    t0 = time.process_time()
    new = mm.continuation(BeltParameters.paper(400.0, Ev=25.0), span, n_gamma=41)
    t_new = time.process_time() - t0
    compiled = mm.SlowFlow._residual
    mm.SlowFlow._residual = baseline_residual
    try:
        t0 = time.process_time()
        old = mm.continuation(BeltParameters.paper(400.0, Ev=25.0), span, n_gamma=41)
        t_old = time.process_time() - t0
    finally:
        mm.SlowFlow._residual = compiled
    a, b = readout.peak_and_folds(new), readout.peak_and_folds(old)
    ch = max(abs(a[k] - b[k]) / abs(b[k]) for k in a if np.isfinite(b[k]) and b[k] != 0)
    print(f"order-1 curve, 400/25 derived, M converged ({new.levels}), span {span}: baseline {t_old:.2f} s CPU, "
          f"compiled {t_new:.2f} s, ratio {t_old / t_new:.1f}; largest relative change of its peak and folds {ch:.1e}")


if __name__ == "__main__":
    main()
