"""beltvib.numerics.branch.BranchResult: one form for every branch result (small curves of each class).

Every response-curve class answers to the same names (speeds, amplitudes, stability, folds, converged, levels,
to_csv, summary), and to_csv and summary agree with its own fields; a curve class that does not derive from the
base, or a subclass that lacks a name, fails here.
"""
import dataclasses
import importlib
import io
import pkgutil

import numpy as np
import pytest

import beltvib
from beltvib import BeltParameters, response
from beltvib.numerics import readout
from beltvib.numerics.branch import REQUIRED, SUMMARY_KEYS, BranchResult
from beltvib.solvers import harmonic_balance as hb
from beltvib.solvers.simulate import SweepResult, sweep
from beltvib.theory import multimode as mm
from beltvib.theory.response import ResponseCurve

P = BeltParameters(Ee=400.0, Ev=25.0)
#: read-out views of a result (what beltvib.numerics.readout reads), not results of a computation
NOT_RESULTS = {"beltvib.numerics.readout.Branches", "beltvib.numerics.readout.RootBranch"}


@pytest.fixture(scope="module")
def curves():
    return {
        "hb": hb.continuation(P, (0.2, 0.26), n_modes=4, harmonics=3),
        "multimode": mm.continuation(P, (0.2, 0.3), M=1, n_gamma=41),
        "sweep_up": sweep(P, [0.22, 0.23, 0.24, 0.245, 0.25], n_modes=2, progress=False, refine=0),
        "sweep_down": sweep(P, [0.25, 0.24, 0.235, 0.23, 0.22], direction="down", n_modes=2, progress=False,
                            refine=0),
        "response": response(P, np.linspace(0.2, 0.3, 101)),
    }


def _curve_classes():
    """Every dataclass of the package whose ``gamma`` is an array of speeds with a ``stable`` beside it."""
    out = []
    for mod in pkgutil.walk_packages(beltvib.__path__, "beltvib."):
        if mod.name.endswith("__main__") or mod.name.startswith(("beltvib.figures", "beltvib.cli")):
            continue
        m = importlib.import_module(mod.name)
        for obj in vars(m).values():
            if not (isinstance(obj, type) and obj.__module__ == m.__name__ and dataclasses.is_dataclass(obj)):
                continue
            fields = {f.name: str(f.type) for f in dataclasses.fields(obj)}
            if "ndarray" in fields.get("gamma", "") and "stable" in fields:
                out.append(obj)
    return out


def test_every_curve_class_derives_from_the_base():
    found = {f"{c.__module__}.{c.__qualname__}": c for c in _curve_classes()}
    assert {"beltvib.solvers.harmonic_balance.HarmonicBalanceCurve", "beltvib.theory.multimode.MultimodeCurve",
            "beltvib.solvers.simulate.SweepResult", "beltvib.theory.response.ResponseCurve"} <= set(found)
    missing = [name for name, c in found.items() if name not in NOT_RESULTS and not issubclass(c, BranchResult)]
    assert not missing, f"branch results that do not derive from BranchResult: {missing}"


def test_a_subclass_without_a_required_name_is_refused():
    with pytest.raises(TypeError, match="lacks folds, converged, levels"):
        class Half(BranchResult):   # noqa: F841
            amplitude_quantity = "midspan w"

            def to_csv(self, path_or_file):
                pass
    with pytest.raises(TypeError, match="amplitude_quantity"):
        class Nameless(BranchResult):   # noqa: F841
            folds = converged = levels = None

            def to_csv(self, path_or_file):
                pass


@pytest.mark.parametrize("name", ["hb", "multimode", "sweep_up", "sweep_down", "response"])
def test_the_common_names(curves, name):
    c = curves[name]
    assert isinstance(c, BranchResult) and all(hasattr(c, n) for n in REQUIRED)
    n = c.speeds.size
    assert c.speeds.shape == (n,) and n > 3 and np.array_equal(c.speeds, c.gamma)
    assert c.stability.dtype == bool and c.amplitudes.shape == c.stability.shape and c.amplitudes.shape[0] == n
    assert isinstance(c.amplitude_quantity, str) and c.amplitude_quantity
    assert c.folds.ndim == 1 and c.folds.dtype == float
    assert isinstance(c.levels, tuple)
    if isinstance(c, SweepResult):
        assert c.converged.shape == (n,)            # the per-speed flags
    else:
        assert c.converged in (True, False, None)
    if isinstance(c, ResponseCurve):
        np.testing.assert_array_equal(c.amplitudes, c.amplitude)
        assert c.amplitude_quantity == "alpha_k"
    else:
        np.testing.assert_array_equal(c.amplitudes, c.midspan_amplitude)
        assert c.amplitude_quantity.startswith("midspan w")


@pytest.mark.parametrize("name", ["hb", "multimode", "sweep_up", "sweep_down", "response"])
def test_summary_agrees_with_the_fields(curves, name):
    c = curves[name]
    s = c.summary()
    assert tuple(s) == SUMMARY_KEYS
    assert s["quantity"] == c.amplitude_quantity and s["n_points"] == c.speeds.size
    assert s["folds"] == tuple(float(g) for g in c.folds) and s["levels"] == tuple(c.levels)
    conv = bool(np.all(c.converged)) if isinstance(c, SweepResult) else c.converged
    assert s["converged"] is conv
    top = float(np.nanmax(c.amplitudes))
    assert top <= s["peak"] <= 1.02 * top                    # the largest point, refined by a local parabola
    i = np.unravel_index(np.nanargmax(c.amplitudes), c.amplitudes.shape)[0]
    assert abs(s["peak_gamma"] - c.speeds[i]) <= 0.01
    if isinstance(c, (hb.HarmonicBalanceCurve, mm.MultimodeCurve)):
        pair = readout.fold_pair(c)
        assert (s["lower_fold"], s["upper_fold"]) == (pair.lower, pair.upper)
        assert s["peak"] == readout.peak(c).value
        assert {s["lower_fold"], s["upper_fold"]} <= set(s["folds"]) and s["converged"] is True
    elif isinstance(c, ResponseCurve):
        assert (s["lower_fold"], s["upper_fold"]) == (min(s["folds"]), max(s["folds"])) and len(s["folds"]) == 2
    else:   # a sweep: the fold before its jump, on the side the sweep runs to
        assert len(s["folds"]) == 1
        side = "upper_fold" if c.direction == "up" else "lower_fold"
        other = "lower_fold" if c.direction == "up" else "upper_fold"
        assert s[side] == s["folds"][0] and np.isnan(s[other])
    # both hysteresis folds of this belt lie in 0.23 < gamma < 0.26 under every theory
    for key in ("lower_fold", "upper_fold"):
        assert np.isnan(s[key]) or 0.23 < s[key] < 0.26


@pytest.mark.parametrize("name", ["hb", "multimode", "sweep_up", "response"])
def test_to_csv_agrees_with_the_fields(curves, name, tmp_path):
    c = curves[name]
    path = tmp_path / "curve.csv"
    c.to_csv(path)
    buf = io.StringIO()
    c.to_csv(buf)
    assert path.read_text() == buf.getvalue()                 # a path or a file, the same bytes
    rows = [line for line in path.read_text().splitlines() if not line.startswith("#")]
    data = np.genfromtxt(rows, delimiter=",", names=True)
    np.testing.assert_allclose(data["gamma"], c.speeds, rtol=1e-12)
    if isinstance(c, ResponseCurve):
        amp = np.stack([data[f"alpha_{j}"] for j in (1, 2, 3)], axis=1)
        stable = np.stack([data[f"stable_{j}"] for j in (1, 2, 3)], axis=1)
    else:
        amp, stable = data["midspan_amplitude"], data["stable"]
    np.testing.assert_allclose(amp, c.amplitudes, rtol=1e-12)
    np.testing.assert_array_equal(stable.astype(bool), c.stability)
