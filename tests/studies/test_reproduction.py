"""CI reproduction checks: compute the figure data of the paper's sections with the templates' own parameters
(small parameter sets) and compare it with the golden CSV files in tests/reference/, and our Fig. 4 reductions
with the paper's.

Each case calls the study function its template calls (``beltvib.studies``: the function that writes the run's
CSV files), with the template's default parameters (read from its ``parameters`` cell by
:func:`bookrun.templates.template_parameters`) and the case's overrides, into a temporary folder.  No notebook is
executed here: ``make book`` executes every template (a template that raises fails the build), and the runner
is tested on throwaway templates (``tests/bookrun/test_runs.py``).  A test run only compares, it never writes a golden
file.  Regenerate them (after a deliberate change of the numbers, say why in the commit) with ``make references``
(``tests/regenerate_references.py``: the cases of ``CASES`` computed the same way, their ``GOLDEN`` files copied).

Tolerances
----------
* Multiple-scales curves (closed-form cubic + two Newton steps): relative 1e-9.  The arithmetic is
  deterministic; what differs between machines is libm/BLAS rounding, ~1e-15 relative, amplified at most by
  the conditioning of the cubic near a fold (~1e-12 at the grid speeds used).  Any change of a formula moves
  the amplitudes by far more than 1e-6.
* Discretize-first route (bracketing + Brent, rtol 1e-13, quadrature sums): relative 1e-8, for the same
  reason plus the root-finder's stopping rule.
* NaN patterns (number of steady states) and stability flags: exact; none of the grid speeds lies within
  rounding of a fold.
* Reductions (percent): absolute 1e-6 percentage points against the golden values.
* Against the paper (Fig. 4, E_e = 400, 0.1 <= gamma <= 0.4): PAPER_TOLERANCE_PP = 1.5 percentage points.
  The paper gives its reductions to 0.1 % and not its grid; its range is read off the axis of Fig. 4.  Near
  gamma_max = 0.4 the reduction changes by about 1.3-1.5 points per 0.01 of gamma_max (the sensitivity table
  of the Fig. 4 chapter), so 1.5 points is what an uncertainty of about 0.01 in the range end allows; the
  grid contributes < 0.5 points.  With the forcing of eq. (5) as printed our reductions must lie within it;
  with the forcing derived from the boundary motion (2) they lie far outside it, which the reproduction
  report explains (the undamped maximum is set by the backbone, the damped maxima by the force).
"""
from __future__ import annotations

import csv
import dataclasses
import importlib
import inspect
import typing
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest

from beltvib.model.printed import FIG4_EV, FIG4_REDUCTIONS_PCT
from bookrun.runs import REPO_ROOT
from bookrun.templates import template_parameters

pytestmark = pytest.mark.slow

# the golden files: tests/reference/ (the first folder above this file that holds one; a copy run in a scratch
# folder beside its own reference/ finds that one)
REFERENCE = next(d / "reference" for d in Path(__file__).resolve().parents if (d / "reference").is_dir())
NOTEBOOKS = REPO_ROOT / "notebooks"

PAPER_REDUCTIONS = dict(zip(FIG4_EV, FIG4_REDUCTIONS_PCT))   # sec. 4, Fig. 4 (E_e = 400): the paper's values
PAPER_TOLERANCE_PP = 1.5                      # see the module docstring

class Case(NamedTuple):
    """One reproduction case: a template, the study function it calls (``module:function``), overrides."""
    name: str
    template: Path
    study: str
    overrides: dict


CASES = [
    Case("eom", NOTEBOOKS / "equations_of_motion.md", "beltvib.studies.equations:eom_study", {}),
    Case("ms", NOTEBOOKS / "multiple_scales.md", "beltvib.studies.equations:coefficient_study",
         {"k_values": [1, 2], "n_gamma": 24}),
    Case("fig2", NOTEBOOKS / "fig2_moon_wickert.md", "beltvib.studies.paper:fig2_study",
         {"Ee_values": [400.0], "n_gamma": 61, "n_gamma_discretized": 31}),
    Case("fig3", NOTEBOOKS / "fig3_full_vs_quasistatic.md", "beltvib.studies.paper:fig3_study",
         {"Ee_values": [400.0, 1000.0], "n_gamma": 61}),
    Case("fig4", NOTEBOOKS / "viscoelastic_damping.md", "beltvib.studies.damping:viscoelastic_study",
         {"Ee": 400.0, "gamma_max_values": [0.39, 0.4, 0.41], "n_gamma_values": [301]}),
]


def study_function(case: Case):
    """The function ``module:function`` of the case."""
    module, name = case.study.split(":")
    return getattr(importlib.import_module(module), name)


def settings_class(fn):
    """The settings dataclass a study function takes as its first parameter ``settings`` (None: it takes the
    template's parameters as keywords)."""
    first = next(iter(inspect.signature(fn).parameters))
    return typing.get_type_hints(fn)[first] if first == "settings" else None


def study_arguments(case: Case) -> dict:
    """The keyword arguments of the case's study (or of its settings class): the template's parameters (defaults
    and overrides) it takes.

    Every override must be a template parameter, and every parameter of the study function (but ``directory``), or
    every field of its settings, must be one too, so a renamed parameter fails here rather than silently falling
    back to a default.
    """
    fn = study_function(case)
    params = template_parameters(case.template)
    unknown = set(case.overrides) - set(params)
    assert not unknown, f"{case.name}: overrides {sorted(unknown)} are not parameters of {case.template.name}"
    params.update(case.overrides)
    cls = settings_class(fn)
    takes = ([f.name for f in dataclasses.fields(cls)] if cls is not None
             else [p for p in inspect.signature(fn).parameters if p != "directory"])
    missing = [p for p in takes if p not in params]
    assert not missing, f"{case.name}: {case.study} takes {missing}, which {case.template.name} does not define"
    return {p: params[p] for p in takes}


def compute(case: Case, directory: Path):
    """Run the case's study into ``directory`` (created), as the template does (building its settings object
    from the template's parameters where it takes one)."""
    directory.mkdir(parents=True, exist_ok=True)
    fn, args = study_function(case), study_arguments(case)
    cls = settings_class(fn)
    if cls is not None:
        return fn(cls(**args), directory=str(directory))
    return fn(**args, directory=str(directory))


# golden CSV files: (run, file in the run's working directory, kind)
GOLDEN = [
    ("fig2", "fig2_Ee400_multiple_scales.csv", "curve"),
    ("fig2", "fig2_Ee400_discretized_exact.csv", "discretized"),
    ("fig2", "fig2_Ee400_discretized_expanded.csv", "discretized"),
    ("fig3", "fig3_Ee400_full.csv", "curve"),
    ("fig3", "fig3_Ee1000_quasi-static.csv", "curve"),
    ("fig4", "fig4_Ev0.csv", "curve"),
    ("fig4", "fig4_Ev25.csv", "curve"),
    ("fig4", "fig4_Ev50.csv", "curve"),
    ("fig4", "reductions.csv", "table"),
    ("fig4", "sensitivity.csv", "table"),
]
RTOL = {"curve": 1e-9, "discretized": 1e-8}


@pytest.fixture(scope="module")
def executed(tmp_path_factory):
    out = tmp_path_factory.mktemp("cases")
    for case in CASES:
        compute(case, out / case.name)
    return out


def _read_curve(path):
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    gamma = np.array([float(r["gamma"]) for r in rows])
    amp = np.array([[float(r[f"alpha_{j}"]) for j in (1, 2, 3)] for r in rows])
    stable = np.array([[r[f"stable_{j}"] == "1" for j in (1, 2, 3)] for r in rows])
    return gamma, amp, stable


def _read_table(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _float(v):
    try:
        return float(v)
    except ValueError:
        return None


@pytest.mark.parametrize("run,name,kind", GOLDEN)
def test_figure_data_matches_reference(executed, run, name, kind):
    produced = executed / run / name
    assert produced.is_file(), f"{run} did not write {name}"
    golden = REFERENCE / f"{run}__{name}"
    assert golden.is_file(), f"missing golden file {golden} (regenerate: `make references`)"
    if kind == "table":
        new, ref = _read_table(produced), _read_table(golden)
        assert [list(r) for r in new] == [list(r) for r in ref]
        for rn, rr in zip(new, ref):
            for key in rr:
                a, b = _float(rn[key]), _float(rr[key])
                if b is None or np.isnan(b):
                    assert rn[key] == rr[key] or (a is not None and np.isnan(a)), (key, rn[key], rr[key])
                elif key.endswith("_pct") or key.endswith("_pp"):
                    assert abs(a - b) <= 1e-6, (key, a, b)
                else:
                    assert a == pytest.approx(b, rel=1e-8, abs=1e-14), (key, a, b)
        return
    g1, a1, s1 = _read_curve(produced)
    g0, a0, s0 = _read_curve(golden)
    np.testing.assert_array_equal(g1, g0)
    np.testing.assert_array_equal(np.isnan(a1), np.isnan(a0), err_msg="number of steady states changed")
    np.testing.assert_allclose(a1, a0, rtol=RTOL[kind], atol=0, equal_nan=True)
    np.testing.assert_array_equal(s1, s0, err_msg="stability verdicts changed")


def _fig4_rows(executed, convention):
    rows = [r for r in _read_table(executed / "fig4" / "reductions.csv")
            if r["convention"] == convention and r["model"] == "full"]
    return {float(r["Ev"]): float(r["reduction_pct"]) for r in rows}


def test_fig4_reductions_match_paper_with_printed_forcing(executed):
    ours = _fig4_rows(executed, "printed")
    for Ev, stated in PAPER_REDUCTIONS.items():
        assert abs(ours[Ev] - stated) <= PAPER_TOLERANCE_PP, (
            f"E_v = {Ev}: {ours[Ev]:.2f} % against the paper's {stated} % (tolerance {PAPER_TOLERANCE_PP} points)")


def test_fig4_reductions_with_derived_forcing_differ_as_the_report_says(executed):
    # the report states that the derived forcing gives larger reductions than the paper, beyond the tolerance
    ours = _fig4_rows(executed, "derived")
    for Ev, stated in PAPER_REDUCTIONS.items():
        assert ours[Ev] - stated > PAPER_TOLERANCE_PP, (Ev, ours[Ev], stated)


def test_fig4_undamped_maximum_sits_at_the_end_of_the_range(executed):
    rows = _read_table(executed / "fig4" / "reductions.csv")
    gmax = max(float(r["ref_gamma_at_max"]) for r in rows)
    assert all(float(r["ref_gamma_at_max"]) == gmax for r in rows)
    assert gmax == pytest.approx(0.4)
    # and the reductions then follow the range end: strictly increasing in gamma_max
    sens = [r for r in _read_table(executed / "fig4" / "sensitivity.csv") if r["varied"] == "gamma_max"]
    for conv in ("derived", "printed"):
        red = [float(r["reduction_Ev25_pct"]) for r in sens if r["convention"] == conv]
        assert np.all(np.diff(red) > 0), red


def test_fig2_routes_identical_with_first_order_detuning(executed):
    rows = _read_table(executed / "fig2" / "fig2_agreement.csv")
    exp = [r for r in rows if r["detuning"] == "expanded"]
    exact = [r for r in rows if r["detuning"] == "exact"]
    for r in exp:
        assert float(r["max_rel_diff"]) < 1e-10
        assert int(r["same_count"]) == int(r["speeds"]) == int(r["same_stability"])
    for r in exact:   # exact detuning: close near resonance, not over the range
        assert float(r["max_rel_diff_resonant"]) < 0.05
        assert float(r["max_rel_diff"]) > 0.1


@pytest.mark.parametrize("suffix", ["", "_printed"])   # the derived forcing (unsuffixed files) and the printed one
def test_fig3_models_agree_off_resonance_only(executed, suffix):
    _, af, _ = _read_curve(executed / "fig3" / f"fig3_Ee400_full{suffix}.csv")
    _, aq, _ = _read_curve(executed / "fig3" / f"fig3_Ee400_quasi-static{suffix}.csv")
    assert abs(af[0, 0] / aq[0, 0] - 1) < 1e-3          # gamma = 0.1: far below resonance
    assert np.nanmax(af[-1]) / np.nanmax(aq[-1]) < 0.9   # gamma = 0.4: upper branches differ


def test_fig2_and_fig3_computed_under_both_forcings(executed):
    rows = _read_table(executed / "fig2" / "fig2_agreement.csv")
    assert {r["forcing"] for r in rows} == {"derived", "printed"}
    # the printed forcing is twice the derived one: its response is larger off resonance, not the same curve
    for run, name in (("fig2", "fig2_Ee400_multiple_scales"), ("fig3", "fig3_Ee400_full")):
        _, ad, _ = _read_curve(executed / run / f"{name}.csv")
        _, ap, _ = _read_curve(executed / run / f"{name}_printed.csv")
        assert ap[0, 0] / ad[0, 0] > 1.5, (run, ap[0, 0], ad[0, 0])


def test_section2_and_section3_checks(executed):
    freq = _read_table(executed / "eom" / "frequencies.csv")
    assert max(float(v) for r in freq for k, v in r.items() if k != "gamma") < 1e-2
    coef = _read_table(executed / "ms" / "coefficients_check.csv")
    for r in coef:
        assert float(r["m2k_closed_vs_quad"]) < 1e-12
        assert float(r["m2k_closed_vs_printed"]) < 1e-12
    errata = _read_table(executed / "ms" / "errata.csv")
    verdicts = {r["equation"]: r["verdict"] for r in errata}
    assert verdicts["(15)"] == "typo" and verdicts["(35)"] == "correct"
