"""Golden data of the verdicts of the DNS, harmonic-balance and first-order-correction chapters (issue 10 item 7).

Each case recomputes, at reduced size (fewer modes and speeds than the chapters, seconds each), the numbers the
verdicts rest on, under BOTH forcings ("derived" from the end motion (2), and (5) "printed"), and compares
them with our own earlier outputs in ``tests/reference/verdicts_*.csv`` (never the paper's numbers).
A test run only compares, it never writes a reference (issue #20: with a variable set, these tests could not
fail and overwrote their references).  Regenerate after a deliberate change of the numbers (say why in the
commit) with ``make references`` (``tests/regenerate_references.py``, which calls these functions with
:func:`compare` replaced by a writer).

Tolerances (stated per column below, ``TOL``):

* DNS amplitudes (shooting, Newton to a scaled residual 1e-9 at speeds away from folds): relative 1e-6;
  Floquet multipliers: absolute 1e-5 (the monodromy matrix is taken at the last full Newton step);
  a jump bracket: exact grid speeds (1e-9), a move of one refined step (6e-4 in gamma) fails.
* Harmonic balance (tolerance 1e-10, folds located to 1e-7): peaks relative 1e-7, folds absolute 1e-6.
* Multiple scales and the first-order correction (closed forms and modal sums): relative 1e-9.
* Coefficient ratios m_2k^v(paper) / m_2k^v(derived): relative 1e-10.
A verdict moves by far more: the peak error of multiple scales against DNS is several per cent, the
distance of the jump from the fold 0.01 in gamma, the total-slope effect 1e-3 to 1e-2 relative.
"""
from __future__ import annotations

import csv
import os
import warnings
from pathlib import Path

import numpy as np
import pytest

from beltvib import BeltParameters, excitation_frequency, forcing_shape, response
from beltvib.theory.bvp import direct_response, modal_coordinate, signed_mode
from beltvib.theory.coefficients import coefficients
from beltvib.theory.correction import first_order_correction
from beltvib.numerics.readout import response_folds as ms_folds
from beltvib.numerics.readout import response_values
from beltvib.model.problem import BeltProblem
from beltvib.solvers.simulate import ShootingOptions

pytestmark = pytest.mark.slow

# the golden files: tests/reference/ (the first folder above this file that holds one; a copy run in a scratch
# folder beside its own reference/ finds that one)
REFERENCE = next(d / "reference" for d in Path(__file__).resolve().parents if (d / "reference").is_dir())
FORCINGS = ("derived", "printed")
DNS_GAMMAS = (0.1, 0.15, 0.2, 0.3)

TOL = {  # column -> (kind, tolerance)
    "midspan": ("rel", 1e-6), "belt_midspan": ("rel", 1e-6), "h3_over_h1": ("rel", 1e-5),
    "floquet_max": ("abs", 1e-5), "total_slope_midspan": ("rel", 1e-6), "total_slope_change": ("abs", 1e-6),
    "jump_before": ("abs", 1e-9), "jump_after": ("abs", 1e-9), "dns_peak": ("rel", 1e-6),
    "hb_peak": ("rel", 1e-7), "hb_peak_gamma": ("abs", 1e-5), "hb_fold_lo": ("abs", 1e-6), "hb_fold_hi": ("abs", 1e-6),
    "hb_total_peak": ("rel", 1e-7), "hb_total_fold_hi": ("abs", 1e-6),
    "ms_peak": ("rel", 1e-9), "ms_fold_lo": ("abs", 1e-9), "ms_fold_hi": ("abs", 1e-9),
    "rel_v1_1": ("rel", 1e-9), "rel_v1_3_fast": ("rel", 1e-9), "rel_v1_3_forced": ("rel", 1e-9),
    "secular_rate": ("rel", 1e-9), "ratio": ("rel", 1e-10),
    "exact_midspan": ("rel", 1e-9), "single_mode_midspan": ("rel", 1e-9), "with_psi_minus_k": ("rel", 1e-9),
}


def belt(conv, Ev=25.0, Ee=400.0):
    return BeltParameters.paper(Ee, Ev, forcing_convention=conv)


def compare(name, rows):
    """Compare the rows with tests/reference/verdicts_<name>.csv (only compare: see the module notes)."""
    path = REFERENCE / f"verdicts_{name}.csv"
    keys = list(rows[0])
    assert path.is_file(), f"{path} is missing: regenerate it with `make references` (tests/regenerate_references.py)"
    with open(path, newline="") as fh:
        ref = list(csv.DictReader(fh))
    assert len(ref) == len(rows), f"{name}: {len(rows)} rows against {len(ref)} in the reference"
    for got, want in zip(rows, ref):
        assert list(want) == keys
        for k, v in got.items():
            if k not in TOL:
                assert str(v) == want[k], f"{name}: {k} = {v!r} against {want[k]!r}"
                continue
            kind, tol = TOL[k]
            w = float(want[k])
            if np.isnan(w):
                assert np.isnan(v), f"{name}: {k} = {v!r} against nan"
                continue
            err = abs(v - w) / (abs(w) if kind == "rel" else 1.0)
            assert err <= tol, f"{name} {got}: {k} = {v!r} against {w!r} ({kind} error {err:.2e} > {tol:g})"


@pytest.mark.parametrize("conv", FORCINGS)
def test_dns_steady_states(conv):
    from beltvib.solvers.simulate import steady_state
    rows = []
    for g in DNS_GAMMAS:
        st = steady_state(belt(conv), g, n_modes=8, options=ShootingOptions(h_omega=1.0))
        assert st.converged
        tot = steady_state(BeltProblem(belt(conv), slope="total"), g, n_modes=8, y0=st.y0,
                           options=ShootingOptions(h_omega=1.0))
        assert tot.converged
        rows.append({"forcing": conv, "gamma": f"{g:g}", "midspan": st.midspan_amplitude,
                     "belt_midspan": st.belt_midspan_amplitude,
                     "h3_over_h1": float(st.midspan_harmonics[2] / st.midspan_harmonics[0]),
                     "floquet_max": st.floquet_max, "total_slope_midspan": tot.midspan_amplitude,
                     "total_slope_change": tot.midspan_amplitude / st.midspan_amplitude - 1.0})
    compare(f"dns_{conv}", rows)


@pytest.mark.parametrize("conv", FORCINGS)
def test_dns_jump_down_and_peak(conv):
    """The up sweep through the tip of the resonance: where it leaves the resonant branch, and its peak."""
    from beltvib.solvers.simulate import sweep
    grid = np.round(np.arange(0.225, 0.2651, 0.005), 6) if conv == "derived" else \
        np.round(np.arange(0.225, 0.3001, 0.005), 6)
    res = sweep(belt(conv), grid, n_modes=8, refine=3, options=ShootingOptions(h_omega=1.0))
    down = [j for j in res.jumps(2.0) if j[3] < j[2]]
    assert down, "the up sweep must jump down"
    j = max(down, key=lambda j: j[2] / j[3])
    ok = res.converged
    rows = [{"forcing": conv, "jump_before": j[0], "jump_after": j[1],
             "dns_peak": float(np.max(res.midspan_amplitude[ok]))}]
    compare(f"dns_jump_{conv}", rows)


@pytest.mark.parametrize("conv", FORCINGS)
def test_harmonic_balance_peak_and_folds(conv):
    from beltvib.solvers.harmonic_balance import ContinuationWarning, continuation
    span = (0.2, 0.27) if conv == "derived" else (0.2, 0.3)
    rows = []
    with warnings.catch_warnings():
        warnings.simplefilter("error", ContinuationWarning)
        for Ev in (25.0, 50.0):
            c = continuation(belt(conv, Ev), span, n_modes=4, harmonics=5)
            t = continuation(BeltProblem(belt(conv, Ev), slope="total"), span, n_modes=4, harmonics=5)
            i = int(np.argmax(c.midspan_amplitude))
            f, ft = np.sort(c.folds), np.sort(t.folds)
            assert f.size == 2 and ft.size == 2
            rows.append({"forcing": conv, "Ev": f"{Ev:g}", "hb_peak": float(c.midspan_amplitude[i]),
                         "hb_peak_gamma": float(c.gamma[i]), "hb_fold_lo": float(f[0]), "hb_fold_hi": float(f[1]),
                         "hb_total_peak": float(np.max(t.midspan_amplitude)), "hb_total_fold_hi": float(ft[1])})
    compare(f"hb_{conv}", rows)


@pytest.mark.parametrize("conv", FORCINGS)
def test_multiple_scales_peak_and_folds(conv):
    rows = []
    for Ev in (25.0, 50.0):
        c = response(belt(conv, Ev), np.linspace(0.2, 0.3, 2001))
        v = np.where(c.stable, response_values(c, "midspan"), np.nan)
        fl = sorted(f.gamma for f in ms_folds(c, "midspan"))
        rows.append({"forcing": conv, "Ev": f"{Ev:g}", "ms_peak": float(np.nanmax(v)), "ms_fold_lo": float(fl[0]),
                     "ms_fold_hi": float(fl[-1])})
    compare(f"ms_{conv}", rows)


@pytest.mark.parametrize("conv", FORCINGS)
def test_first_order_correction_sizes(conv):
    rows = []
    for Ev in (25.0, 50.0):
        p = belt(conv, Ev)
        c = response(p, [0.23])
        j = int(np.nanargmax(np.where(c.stable[0], c.amplitude[0], np.nan)))
        a, th = float(c.amplitude[0, j]), float(c.phase[0, j])
        fast = first_order_correction(p, 0.23, a, th, n_modes=24)
        forced = first_order_correction(p, 0.23, a, th, n_modes=24, third_harmonic="forced")
        v0 = np.abs(fast.v0).max()
        rows.append({"forcing": conv, "Ev": f"{Ev:g}", "rel_v1_1": float(np.abs(fast.v1_1).max() / v0),
                     "rel_v1_3_fast": float(np.abs(fast.v1_3).max() / v0),
                     "rel_v1_3_forced": float(np.abs(forced.v1_3).max() / v0), "secular_rate": fast.secular_rate})
    compare(f"correction_{conv}", rows)


def test_quasi_static_viscous_ratio():
    rows = []
    for g in np.round(np.arange(0.1, 0.4001, 0.05), 6):
        d = coefficients(1, float(g), model="quasi-static", viscous="derived").m2k_viscous
        p = coefficients(1, float(g), model="quasi-static", viscous="paper").m2k_viscous
        rows.append({"gamma": f"{g:g}", "ratio": float(np.real(p / d))})
    compare("qs_viscous_ratio", rows)


@pytest.mark.parametrize("conv", FORCINGS)
def test_off_resonance_linear_error(conv):
    p = BeltParameters.paper(0.0, 0.0, forcing_convention=conv)
    rows = []
    for g in (0.1, 0.15, 0.3):
        W = float(excitation_frequency(g, p.r1))
        f = lambda x, g=g: forcing_shape(x, g, p.e1, p.r1, conv)   # noqa: E731
        c1, cm = modal_coordinate(f, W, g, 1), modal_coordinate(f, W, g, -1)
        s1, sm = signed_mode(1, g, [0.5])[0], signed_mode(-1, g, [0.5])[0]
        rows.append({"forcing": conv, "gamma": f"{g:g}",
                     "exact_midspan": float(abs(direct_response(f, W, g, [0.5])[0])),
                     "single_mode_midspan": float(abs(c1 * s1)), "with_psi_minus_k": float(abs(c1 * s1 + cm * sm))})
    compare(f"offresonance_{conv}", rows)


def test_a_test_run_never_writes_a_reference(tmp_path):
    """Issue #20: with BELTVIB_REGENERATE_REFERENCE=1 the golden tests could not fail and overwrote their references.

    This module is run (one case, a reference made wrong on purpose, in a copy beside a copied reference folder) with
    that variable set: the case must fail and the reference keep its bytes.  Neither golden module has a write path.
    """
    import subprocess
    import sys

    for module in ("test_reproduction.py", "test_verdicts_golden.py"):
        source = (Path(__file__).parent / module).read_text().split("def test_a_test_run_never_writes_a_reference")[0]
        for word in ("BELTVIB_REGENERATE_REFERENCE", "copyfile", 'open(path, "w"', "write_text", "write_bytes"):
            assert word not in source, f"{module} holds {word!r}: a test run must not write a reference"
    (tmp_path / "reference").mkdir()
    ref = tmp_path / "reference" / "verdicts_qs_viscous_ratio.csv"
    lines = (REFERENCE / ref.name).read_text().splitlines(keepends=True)
    lines[1] = lines[1].split(",")[0] + ",2.000000000000e+00\n"    # a wrong ratio
    ref.write_text("".join(lines))
    before = ref.read_bytes()
    (tmp_path / "test_copy.py").write_text(Path(__file__).read_text())
    env = {**os.environ, "BELTVIB_REGENERATE_REFERENCE": "1"}
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "test_copy.py", "-k",
                        "test_quasi_static_viscous_ratio"], cwd=tmp_path, env=env, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 1 and "1 failed" in r.stdout, r.stdout + r.stderr
    assert ref.read_bytes() == before
