"""theory.multimode caches the cubic coefficients at the Chebyshev nodes by truncation (not by E_e, E_v, e_1 or the
forcing convention): a flow built from the cache that another belt filled is, bit for bit, the flow a fresh process
computes, and so is a curve; another Kelvin law is not served the first one's tables."""
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from beltvib import BeltParameters
from beltvib.theory import multimode as mm

A = dict(Ee=400.0, Ev=25.0, e1=0.00083, r1=0.0733, forcing_convention="derived")
B = dict(Ee=1000.0, Ev=50.0, e1=0.0001, r1=0.0733, forcing_convention="printed")
C = dict(B, kelvin="material")
CURVE = dict(Ee=800.0, Ev=25.0, e1=0.00083, r1=0.0733, forcing_convention="derived")
SPEEDS = (0.13, 0.2345, 0.31)


def flow_numbers(params, model):
    """Every number of the first-order flow (M = 2) at three speeds: coefficients, their derivatives, F and its
    Jacobians at a fixed state, as one complex array."""
    flow = mm.SlowFlow(BeltParameters(**params), 1, 2, model, "derived")
    x = 0.003 * np.cos(1.0 + np.arange(2 * flow.m))
    out = []
    for g in SPEEDS:
        for sigma, fk, c in (flow.coeffs(g), flow.dcoeffs(g)):
            out.append(np.r_[sigma, fk, c])
        out.extend(np.ravel(a) for a in flow.residual(x, g))
    return np.concatenate(out).astype(complex)


def curve_numbers(params):
    c = mm.continuation(BeltParameters(**params), (0.2, 0.3), M=1, n_gamma=21)
    return np.concatenate([c.gamma, c.midspan_amplitude])


def _in_a_fresh_process(tmp_path, call):
    """``call`` (an expression of this module's functions) evaluated by a new interpreter: no table cached."""
    out = tmp_path / "fresh.npy"
    code = (f"import sys, numpy as np; sys.path.insert(0, {str(pathlib.Path(__file__).parent)!r}); "
            f"import test_multimode_tables as t; np.save({str(out)!r}, eval({call!r}, vars(t)))")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=300)
    return np.load(out)


@pytest.mark.parametrize("model", ["full", "quasi-static"])
def test_cached_tables_bit_identical(model, tmp_path):
    flow_numbers(A, model)                               # fills the cache for M = 2 (if no test did) ...
    warm_b = flow_numbers(B, model)                      # ... which another belt and forcing convention reuse
    warm_c = flow_numbers(C, model)                      # another Kelvin law: other tables
    fresh = _in_a_fresh_process(tmp_path, f"np.stack([flow_numbers({B!r}, {model!r}), "
                                          f"flow_numbers({C!r}, {model!r})])")
    assert warm_b.tobytes() == fresh[0].tobytes()
    assert warm_c.tobytes() == fresh[1].tobytes()
    assert np.max(np.abs(warm_b - warm_c)) > 1e-6 * np.max(np.abs(warm_b))     # the Kelvin law matters


def test_curve_with_cache_equals_curve_without(tmp_path):
    curve_numbers(dict(Ee=400.0, Ev=50.0, e1=0.0004, r1=0.0733))
    warm = curve_numbers(CURVE)
    fresh = _in_a_fresh_process(tmp_path, f"curve_numbers({CURVE!r})")
    assert warm.tobytes() == fresh.tobytes()
