"""The read-outs and verdict words of beltvib.studies.pde_claims (the chapter "The paper judged by the PDE" and the
report's verdicts on Figs. 2-6), on cheap inputs: each word shown to change when its numbers cross the tolerance."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from beltvib import BeltParameters, response
from beltvib.figures import pde as figures
from beltvib.studies import pde_claims
from beltvib.studies.pde_claims import bracket_verdict, claim_word, fig2_structure, two_regime_verdict

GAMMA = np.linspace(0.1, 0.4, 301)


def test_claim_word_counts_the_cases():
    assert claim_word([True, True, True]) == "reproduced"
    assert claim_word([True, False, True]) == "partly"
    assert claim_word([False, False]) == "differs"
    with pytest.raises(ValueError, match="flags"):
        claim_word([])


def test_bracket_verdict_needs_both_ends():
    assert bracket_verdict(40.0, 41.0, 40.3, 1.5) == "reproduced"
    assert bracket_verdict(50.0, 60.0, 40.3, 1.5) == "differs"
    assert bracket_verdict(40.0, 45.0, 40.3, 1.5) == "undecided"          # one end within, the other not
    with pytest.raises(ValueError, match="lo"):
        bracket_verdict(45.0, 40.0, 40.3, 1.5)


def test_two_regime_verdict_close_off_resonance_different_at_it():
    assert two_regime_verdict(1e-4, 1.2, 0.01) == "reproduced"
    assert two_regime_verdict(0.05, 1.2, 0.01) == "differs"               # not close off resonance
    assert two_regime_verdict(1e-4, 1.005, 0.01) == "differs"             # not different at resonance


def test_fig2_structure_of_an_undamped_curve_and_its_failures():
    c = response(BeltParameters(Ee=400.0, Ev=0.0), GAMMA)
    assert fig2_structure(c) == {"structure": True, "middle": True, "jump": True}
    damped = response(BeltParameters(Ee=400.0, Ev=25.0), GAMMA)          # single valued again above the upper fold
    assert not fig2_structure(damped)["structure"]
    flipped = replace(c, stable=~np.asarray(c.stable))                    # the intermediate state stable
    assert not fig2_structure(flipped)["middle"]
    with pytest.raises(ValueError, match="curve"):
        fig2_structure(response(BeltParameters(Ee=400.0, Ev=0.0), [0.2]))


def test_ms_folds_in_increasing_speed():
    f = pde_claims.ms_folds(response(BeltParameters(Ee=400.0, Ev=25.0), GAMMA))
    assert len(f) == 2 and f[0] < f[1]


@pytest.mark.parametrize("kw, name", [(dict(paper_Ee=500.0), "paper_Ee"),
                                      (dict(paper_reductions=(40.3,)), "paper_Ee"),
                                      (dict(end_span=(0.26, 0.35)), "end_span"), (dict(level=(12,)), "level"),
                                      (dict(fold_tol=0.0), "fold_tol"),
                                      (dict(gamma_max_values=(0.5,)), "gamma_max_values"),
                                      (dict(tip_lo=1.0), "tip_lo"), (dict(n_gamma_ms=0), "n_gamma_ms"),
                                      (dict(check_Ev=(-1.0,)), "check_Ev")])
def test_study_rejects_bad_parameters_before_computing(kw, name):
    with pytest.raises(ValueError, match=name):
        pde_claims.PaperByThePDESettings(**kw)
    with pytest.raises(ValueError, match="PaperByThePDESettings"):
        pde_claims.paper_by_the_pde(kw)


def test_tables_and_figures_reject_other_objects(tmp_path):
    with pytest.raises(ValueError, match="PaperByThePDE"):
        figures.write_tables(object(), tmp_path)
    with pytest.raises(ValueError, match="PaperByThePDE"):
        figures.figs4to6(object(), tmp_path / "f.png")


def test_jump_table_says_beyond_the_range():
    rows = [dict(Ee=400.0, convention="derived", Ev=25.0, ms_lower=0.2301, ms_upper=float("nan"), pde_lower=0.2302,
                 pde_upper=0.262, lower_verdict="agrees", upper_verdict="differs")]
    res = pde_claims.PaperByThePDE({}, {}, {}, {}, {}, [], [], rows, {}, {}, {}, {}, {"gamma_max": 0.4})
    table = pde_claims.jump_table(res)
    assert "beyond 0.4" in table and "0.2301 / 0.2302" in table and "| differs |" in table


def test_report_words_follow_their_cases():
    ms = {(Ee, conv, 0.0): response(BeltParameters(Ee=Ee, Ev=0.0, forcing_convention=conv), GAMMA)
          for Ee in (400.0, 1000.0) for conv in pde_claims.CONV}
    G = {"pde_fig3_ms_verdict_derived": "reproduced", "pde_fig3_ms_verdict_printed": "reproduced",
         "pde_claim_Ee_ms": "partly", "pde_claim_red_falls_ms": "reproduced"}
    rows = [{"ms_verdict": "reproduced"}, {"ms_verdict": "differs"}]
    w = pde_claims.report_words(ms, [400.0, 1000.0], G, rows)
    assert (w["pde_rep_structure"], w["pde_rep_fig2"], w["pde_rep_fig4"], w["pde_rep_fig56"]) == \
        ("reproduced", "reproduced", "partly", "partly")
    assert w["pde_rep_Ee_smaller"] == "reproduced" and w["pde_rep_Ee_smaller_pct"] == 100.0
    # the same words turn when their cases fail
    w = pde_claims.report_words(ms, [1000.0, 400.0], dict(G, pde_fig3_ms_verdict_printed="differs"),
                                 [{"ms_verdict": "differs"}] * 2)
    assert (w["pde_rep_Ee_smaller"], w["pde_rep_fig3"], w["pde_rep_fig4"]) != ("reproduced", "reproduced", "partly")
    assert w["pde_rep_fig4"] == "differs" and w["pde_rep_fig3"] == "differs"
    assert w["pde_rep_Ee_smaller"] in ("partly", "differs") and w["pde_rep_fig2"] != "reproduced"
