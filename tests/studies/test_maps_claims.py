"""The validity-maps page's read-out (beltvib.studies.maps: goal_claims, claims_table, convergence_table, map_glue,
worst_resolved) on a hand-made map: each verdict shown to turn when an error crosses the goal."""
from __future__ import annotations

import numpy as np
import pytest

from beltvib.studies import maps

NAN = float("nan")


def _map(single_peak=(0.004, 0.006), change=1e-5, multi_peak=(0.001, 0.002)):
    """A 1 x 1 x 2 grid (E_e 400, E_v 25, scales 1 and 2): errors of the single- and multi-mode theories given."""
    cols = {c: [] for c in maps.COLUMNS}
    for k, scale in enumerate((1.0, 2.0)):
        for method in maps.METHODS:
            err = {"ms-single": (single_peak[k], 0.01, 0.001), "ms-multi": (multi_peak[k], 0.001, 0.0005),
                   "hb": (0.0, 0.0, 0.0)}[method]
            row = dict(Ee=400.0, Ev=25.0, forcing_scale=scale, e1=1.0, r1=1.0, method=method, n_modes=16,
                       harmonics=9, mm_order=2 if method == "ms-multi" else 0, peak=0.02, peak_gamma=0.25,
                       fold_upper=0.26, fold_lower=0.23, peak_error=err[0], fold_upper_error=err[1],
                       fold_lower_error=err[2], converged=True, ref_change_peak=change, ref_change_fold_upper=change,
                       ref_change_fold_lower=change, ref_meets_tol=change < 1e-4,
                       mm_last_change=1e-4 if method == "ms-multi" else NAN)
            for q in maps.QUANTITIES:
                row[f"{q}_resolved"] = bool(maps.resolved(row[f"{q}_error"], change))
            for c in maps.COLUMNS:
                cols[c].append(row[c])
    cols = {c: np.array(v) for c, v in cols.items()}
    return maps.ValidityMap(cols, (400.0,), (25.0,), (1.0, 2.0), (0.15, 0.4), 16, 9, None, 601)


def _words(vm):
    return {(c["method"], c["column"]): c["verdict"] for c in maps.goal_claims(vm)}


def test_goal_verdicts_turn_with_the_errors():
    w = _words(_map())
    assert w["ms-single", "peak_error"] == "met" and w["ms-single", "fold_upper_error"] == "not met"
    assert w["ms-multi", "fold_upper_error"] == "met"
    assert _words(_map(single_peak=(0.004, 0.02)))["ms-single", "peak_error"] == "partly met"
    assert _words(_map(single_peak=(0.02, 0.03)))["ms-single", "peak_error"] == "not met"


def test_an_error_the_reference_cannot_place_is_undecided():
    vm = _map(single_peak=(0.0099, 0.0101), change=1e-3)       # margins of 1e-4 against a resolution of 2e-3
    assert _words(vm)["ms-single", "peak_error"] == "undecided"
    assert np.isnan(maps.worst_resolved(vm, "ms-multi", "fold_lower_error"))   # 5e-4 < 2 x 1e-3: not resolved


def test_tables_have_no_raw_booleans_and_glue_has_the_page_keys():
    vm = _map()
    for text in (maps.claims_table(maps.goal_claims(vm)), maps.convergence_table(vm)):
        assert "True" not in text and "False" not in text
    assert "| yes |" in maps.convergence_table(vm)
    G = maps.map_glue(vm)
    assert G["n_points"] == 2 and G["n_meet"] == 2 and G["goal_single_peak_error"] == "met"
    assert G["fig4_single_peak_error"] == pytest.approx(0.004) and G["fig4_on_grid"] == "a point of this grid"
    assert G["worst_single_peak_error"] == pytest.approx(0.006)
    from beltvib.studies.goal import GOAL
    assert (G["goal_peak_pct"], G["goal_fold"]) == (100 * GOAL["peak"], GOAL["lower"])   # the page's goal, glued
    G2 = maps.map_glue(vm, goal={"peak": 0.02, "lower": 0.003, "upper": 0.004})
    assert (G2["goal_peak_pct"], G2["goal_fold"]) == (2.0, 0.004)


def test_page_functions_reject_other_objects():
    for f in (maps.goal_claims, maps.convergence_table, maps.map_glue):
        with pytest.raises(ValueError, match="ValidityMap"):
            f(object())
    with pytest.raises(ValueError, match="goal"):
        maps.goal_claims(_map(), goal={"peak": 0.0, "upper": 1.0, "lower": 1.0})
