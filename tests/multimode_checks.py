"""A check shared by the multi-mode tests of two modules (theory/test_multimode.py, solvers/test_material_law.py)."""
import numpy as np

from beltvib import response
from beltvib.theory import multimode as mm


def assert_M0_matches_response(params, speeds, model, viscous, phase=False):
    """The M = 0 multi-mode steady states equal the single-mode response() at each speed: the same number of
    states, amplitudes within 1e-10, the same stability (and, with ``phase``, B_k's phase is -theta)."""
    for g in speeds:
        s = mm.steady_states(params, g, M=0, model=model, viscous=viscous)
        r = response(params, [g], model=model, viscous=viscous)
        ok = ~np.isnan(r.amplitude[0])
        order = np.argsort(s.amplitudes[:, 0])
        alpha = 2.0 * s.amplitudes[order, 0]
        assert alpha.size == ok.sum()
        np.testing.assert_allclose(alpha, r.amplitude[0][ok], rtol=1e-10, atol=0)
        np.testing.assert_array_equal(s.stable[order], r.stable[0][ok])
        if phase:   # B_k = (alpha / 2) e^{i beta} with beta = -theta of response (derived phase)
            np.testing.assert_allclose(np.exp(1j * np.angle(s.B[order, 0])), np.exp(-1j * r.phase[0][ok]),
                                       atol=1e-9)
