import os

import matplotlib

matplotlib.use("Agg")
os.environ.setdefault("CI", os.environ.get("CI", ""))


import numpy as np  # noqa: E402
import pytest  # noqa: E402


@pytest.fixture
def hb_from_multimode():
    """Harmonic balance seeded by a multi-mode state: ``solve(params, gamma, modes, B, N, H)`` projects
    v = sum_j 2 Re(psi_j B_j e^{i j theta}) (k = 1: mode j at harmonic j) on N sine modes, runs
    :func:`beltvib.harmonic_balance.periodic_state` with H harmonics from it and returns the converged state (with
    ``seed=True`` also the seed coefficients)."""
    from beltvib.harmonic_balance import periodic_state
    from beltvib.modes import gauss_legendre, mode_shape

    def solve(params, gamma, modes, B, N, H, n_quadrature=64, seed=False):
        xi, w = gauss_legendre(n_quadrature)
        S = np.sqrt(2) * np.sin(np.outer(np.arange(1, N + 1), np.pi * xi))
        X = np.zeros((2 * H + 1, N))
        for j, b in zip(modes, B):
            a = (S * w) @ mode_shape(j, gamma, xi) * b
            X[2 * j - 1], X[2 * j] = 2 * a.real, -2 * a.imag
        state = periodic_state(params, gamma, n_modes=N, harmonics=H, x0=X)
        assert state.converged
        return (state, X) if seed else state

    return solve
