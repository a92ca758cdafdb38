"""Recorder for benchmarks/hb_stability.py --replay (not imported by the package or the tests).

On PYTHONPATH with BELTVIB_HB_RECORD=DIR set, every harmonic_balance.continuation call with stability and explicit
(n_modes, harmonics) in this interpreter (and in the notebook kernels and Dask workers it starts, which inherit the
environment) is appended to DIR/<pid>.pkl as (params, gamma_span, n_modes, harmonics, keyword arguments).
"""
import os
import pickle

if os.environ.get("BELTVIB_HB_RECORD"):
    import beltvib.solvers.harmonic_balance as _hb

    _original = _hb.continuation

    def continuation(params, gamma_span=(0.1, 0.4), n_modes=None, harmonics=None, **kw):
        if n_modes is not None and harmonics is not None and kw.get("stability", "floquet") != "none":
            os.makedirs(os.environ["BELTVIB_HB_RECORD"], exist_ok=True)
            with open(os.path.join(os.environ["BELTVIB_HB_RECORD"], f"{os.getpid()}.pkl"), "ab") as fh:
                pickle.dump((params, tuple(gamma_span), n_modes, harmonics, kw), fh)
        return _original(params, gamma_span, n_modes, harmonics, **kw)

    continuation.__doc__ = _original.__doc__
    _hb.continuation = continuation
