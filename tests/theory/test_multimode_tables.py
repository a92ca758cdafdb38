"""theory.multimode caches the cubic coefficients at the Chebyshev nodes by truncation (not by E_e, E_v, e_1): the
cached tables are the arrays a fresh computation gives, bit for bit, and a flow built from them is identical."""
import numpy as np
import pytest

from beltvib import BeltParameters
from beltvib.theory import multimode as mm


def _fresh(params, M, **kw):
    saved = dict(mm._NODE_TABLES)
    mm._NODE_TABLES.clear()
    try:
        return mm.SlowFlow(params, 1, M, kw.get("model", "full"), "derived")
    finally:
        mm._NODE_TABLES.clear()
        mm._NODE_TABLES.update(saved)


@pytest.mark.parametrize("model", ["full", "quasi-static"])
def test_cached_tables_bit_identical(model):
    a = BeltParameters(Ee=400.0, Ev=25.0, e1=0.00083, r1=0.0733, forcing_convention="derived")
    b = BeltParameters(Ee=1000.0, Ev=50.0, e1=0.0001, r1=0.0733, forcing_convention="printed")
    c = BeltParameters(Ee=1000.0, Ev=50.0, e1=0.0001, r1=0.0733, forcing_convention="printed", kelvin="material")
    mm._NODE_TABLES.clear()                              # (other tests may have filled it)
    mm.SlowFlow(a, 1, 2, model, "derived")             # fills the cache for M = 2 ...
    n = len(mm._NODE_TABLES)
    fb = mm.SlowFlow(b, 1, 2, model, "derived")        # ... which another belt and forcing reuse
    assert len(mm._NODE_TABLES) == n
    fc = mm.SlowFlow(c, 1, 2, model, "derived")        # another Kelvin law: its own tables
    assert len(mm._NODE_TABLES) == n + 1
    for cached, p in ((fb, b), (fc, c)):
        fresh = _fresh(p, 2, model=model)
        assert cached._coef.tobytes() == fresh._coef.tobytes()
        assert cached._dcoef.tobytes() == fresh._dcoef.tobytes()
    # the cached arrays are those of a direct evaluation, and read-only
    for key, ((el, vi), tests) in mm._NODE_TABLES.items():
        if key[0] == mm.resonant_set(1, 2) and key[1] == model and key[4] == "partial":
            nodes = np.frombuffer(key[5])
            el2, vi2 = mm._tensor_arrays(mm._get_structure(key[0]), nodes, model, "derived", key[3], "partial")
            assert el.tobytes() == el2.tobytes() and vi.tobytes() == vi2.tobytes()
            assert not el.flags.writeable and not tests[0][1][0].flags.writeable


def test_curve_with_cache_equals_curve_without():
    p = BeltParameters(Ee=800.0, Ev=25.0, e1=0.00083, r1=0.0733, forcing_convention="derived")
    mm._NODE_TABLES.clear()
    mm.continuation(BeltParameters(Ee=400.0, Ev=50.0, e1=0.0004, r1=0.0733), (0.2, 0.3), M=1, n_gamma=21)
    warm = mm.continuation(p, (0.2, 0.3), M=1, n_gamma=21)
    mm._NODE_TABLES.clear()
    cold = mm.continuation(p, (0.2, 0.3), M=1, n_gamma=21)
    assert warm.gamma.tobytes() == cold.gamma.tobytes()
    assert warm.midspan_amplitude.tobytes() == cold.midspan_amplitude.tobytes()
