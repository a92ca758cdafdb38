"""The read-outs and verdict words of beltvib.studies.pde_verdicts and pde_claims (the chapter "The paper judged
by the PDE" and the report's verdicts on Figs. 2-6), on cheap inputs: each word shown to change when its numbers
cross the tolerance."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from beltvib import BeltParameters, response
from beltvib.figures import pde as figures
from beltvib.numerics.readout import judged, peak, relative_change
from beltvib.studies.projection import modal_branches, within
from beltvib.studies import pde_claims, pde_verdicts
from beltvib.studies.pde_verdicts import (claim_from_words, claim_word, fig2_structure, ordered_claim,
                                          reduction_spread, reductions_sentence, two_regime_verdict)

GAMMA = np.linspace(0.1, 0.4, 301)


def test_claim_word_counts_the_cases():
    assert claim_word([True, True, True]) == "reproduced"
    assert claim_word([True, False, True]) == "partly"
    assert claim_word([False, False]) == "differs"
    with pytest.raises(ValueError, match="flags"):
        claim_word([])


def test_claim_word_is_undecided_where_an_undecided_case_could_change_it():
    assert claim_word([True, True, True], [True, True, False]) == "undecided"     # all decided hold: reproduced?
    assert claim_word([True, True, True], [True, True, True]) == "reproduced"
    assert claim_word([False, False], [True, False]) == "undecided"               # differs or partly
    assert claim_word([False, False], [True, True]) == "differs"
    assert claim_word([True, False, True], [True, True, False]) == "partly"       # partly whatever the third is
    assert claim_word([True, False], [False, False]) == "undecided"
    with pytest.raises(ValueError, match="decided"):
        claim_word([True, False], [True])


def test_reductions_sentence_takes_its_verb_from_every_case():
    paper = {25.0: 40.3, 50.0: 55.6}

    def sentence(printed_25):
        # each word from judged(): the printed E_v = 25 reduction moved across the tolerance and the spread
        values = {("derived", 25.0): 69.2, ("derived", 50.0): 74.5, ("printed", 25.0): printed_25,
                  ("printed", 50.0): 70.4}
        return reductions_sentence({k: judged(v, paper[k[1]], 1.5, 8.0) for k, v in values.items()}, paper)
    far = sentence(63.7)
    assert far.startswith("the Fig. 4 reductions by the PDE differ from the paper's 40.3 % and 55.6 %")
    assert "printed forcing: differs (Eᵥ = 25), differs (Eᵥ = 50)" in far
    near = sentence(41.1)                        # within the tolerance but not beyond the spread: undecided
    assert "are judged against the paper's" in near and "differ from" not in near
    assert "printed forcing: undecided (Eᵥ = 25), differs (Eᵥ = 50)" in near
    assert "derived forcing: differs (Eᵥ = 25), differs (Eᵥ = 50)" in near
    agree = reductions_sentence({("printed", 25.0): judged(40.5, 40.3, 1.5, 0.5)}, paper)
    assert "agree with the paper's 40.3 %," in agree and "55.6" not in agree
    with pytest.raises(ValueError, match="words"):
        reductions_sentence({("printed", 25.0): "partly"}, paper)
    with pytest.raises(ValueError, match="words"):
        reductions_sentence({}, paper)
    with pytest.raises(ValueError, match="paper_pct"):
        reductions_sentence({("printed", 75.0): "differs"}, paper)


def test_reduction_spread_is_the_range_over_the_levels_plus_the_damped_resolution():
    assert reduction_spread([61.0, 69.0, float("nan"), 63.0], 0.02) == pytest.approx(8.0 + 39.0 * 0.02)
    assert reduction_spread([61.0, 69.0], 0.0) == pytest.approx(8.0)
    assert reduction_spread([63.0], 0.02) == float("inf")                # one level: never refined
    assert reduction_spread([63.0, float("nan")], 0.02) == float("inf")
    with pytest.raises(ValueError, match="damped_resolution"):
        reduction_spread([61.0, 69.0], -0.1)


def test_ordered_claim_the_reduction_falls_with_Ee():
    # the reductions at E_e = 400, 800, 1000 with their spreads: a step counts where it exceeds the two spreads
    def falls(reds, spreads):
        return ordered_claim([[(a - b, sa + sb) for a, b, sa, sb in zip(reds, reds[1:], spreads, spreads[1:])]])
    assert falls([69.1, 57.1, 52.1], [8.7, float("inf"), float("inf")]) == "undecided"   # 800, 1000 never refined
    assert falls([69.1, 57.1, 52.1], [8.7, 2.0, 2.0]) == "reproduced"
    assert falls([69.1, 57.1, 55.0], [8.7, 2.0, 2.0]) == "undecided"                     # the last step within 4
    assert falls([69.1, 57.1, 62.0], [8.7, 2.0, 2.0]) == "differs"                       # it rises beyond 4
    assert falls([69.1, 57.1, 62.0], [8.7, float("inf"), float("inf")]) == "undecided"
    assert falls([69.1, 75.0, 74.0], [1.0, 1.0, float("inf")]) == "differs"        # one step rises, decided
    with pytest.raises(ValueError, match="cases"):
        ordered_claim([[]])


def test_ordered_claim_damping_reduces_more_with_more_damping():
    # one case: d25 / d50 - 1 against twice the damped resolution, the two reductions against their spreads
    def damping(gap, red25, red50, spread):
        return ordered_claim([[(gap, 0.036), (red25, spread), (red50, spread)]])
    assert damping(0.2, 76.6, 80.6, 8.5) == "reproduced"
    assert damping(0.02, 76.6, 80.6, 8.5) == "undecided"          # the damped maxima within their resolution
    assert damping(-0.2, 76.6, 80.6, 8.5) == "differs"            # more damping, larger maximum, decided
    assert damping(0.2, 76.6, 80.6, float("inf")) == "undecided"  # the reference never refined
    assert damping(0.2, 5.0, 80.6, 8.5) == "undecided"            # a reduction within its spread
    assert damping(0.2, -20.0, 80.6, 8.5) == "differs"
    assert damping(-0.2, 76.6, 80.6, float("inf")) == "differs"   # fails on the damped maxima, whatever the reference


def test_ordered_claim_damped_maxima_against_Ee_step_by_step():
    # each step in E_e a case of one relative change against the resolution (1.8 %)
    def trend(changes, res=0.018):
        return ordered_claim([[(v, res)] for v in changes])
    assert trend([-0.05, -0.02, -0.03]) == "differs"
    assert trend([-0.05, -0.01, -0.03]) == "undecided"            # one step within the resolution
    assert trend([-0.05, 0.02, -0.03]) == "partly"
    assert trend([0.05, 0.02, 0.03]) == "reproduced"
    assert trend([0.05, 0.02, 0.03], res=0.0) == "reproduced"
    assert trend([0.05, 0.01, 0.03]) == "undecided"


def test_claim_from_words_equal_reduction_at_equal_ratio():
    # the reductions at E_v / E_e = 25/400 and 50/800, alike within 1.5 points beyond the two spreads
    words = [judged(76.6, 73.1, 1.5, 8.5 + s) for s in (float("inf"), float("inf"))]
    assert claim_from_words(words) == "undecided"
    assert claim_from_words([judged(76.6, 73.1, 1.5, 1.0), judged(69.1, 64.5, 1.5, 1.0)]) == "differs"
    assert claim_from_words([judged(76.6, 76.0, 1.5, 0.1), judged(69.1, 69.0, 1.5, 0.1)]) == "reproduced"
    assert claim_from_words([judged(76.6, 76.0, 1.5, 0.1), judged(69.1, 64.5, 1.5, 1.0)]) == "partly"
    with pytest.raises(ValueError, match="words"):
        claim_from_words(["agrees"])


def test_two_regime_verdict_close_off_resonance_different_at_it():
    assert two_regime_verdict(1e-4, 1.2, 0.01) == "reproduced"
    assert two_regime_verdict(0.05, 1.2, 0.01) == "differs"               # not close off resonance
    assert two_regime_verdict(1e-4, 1.005, 0.01) == "differs"             # not different at resonance
    # the ratio at the maximum known only to its spread over the levels (inf: never refined)
    assert two_regime_verdict(1e-4, 1.2, 0.01, float("inf")) == "undecided"
    assert two_regime_verdict(1e-4, 1.2, 0.01, 0.1) == "reproduced"
    assert two_regime_verdict(1e-4, 1.2, 0.01, 0.3) == "undecided"
    assert two_regime_verdict(0.05, 1.2, 0.01, float("inf")) == "differs"  # not close off resonance, whatever the top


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
    f = pde_verdicts.ms_folds(response(BeltParameters(Ee=400.0, Ev=25.0), GAMMA))
    assert len(f) == 2 and f[0] < f[1]


@pytest.mark.parametrize("kw, name", [(dict(paper_Ee=500.0), "paper_Ee"),
                                      (dict(paper_reductions=(40.3,)), "paper_Ee"),
                                      (dict(end_span=(0.26, 0.35)), "end_span"), (dict(level=(12,)), "level"),
                                      (dict(fold_tol=0.0), "fold_tol"),
                                      (dict(gamma_max_values=(0.5,)), "gamma_max_values"),
                                      (dict(tip_lo=1.0), "tip_lo"), (dict(n_gamma_ms=0), "n_gamma_ms"),
                                      (dict(check_Ev=(-1.0,)), "check_Ev"),
                                      (dict(tip_levels=((12, 7),)), "tip_levels"),
                                      (dict(tip_levels=((12, 7), (16, 0))), "tip_levels")])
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
                 pde_upper=0.262, lower_verdict="agrees", upper_verdict="differs", pde_N=16, pde_H=9)]
    res = pde_claims.PaperByThePDE({}, {}, {}, {}, {}, {}, [], [], rows, {}, {}, {}, {}, {"gamma_max": 0.4})
    table = pde_claims.jump_table(res)
    assert "beyond 0.4" in table and "0.2301 / 0.2302" in table and "| differs |" in table and "| (16, 9) |" in table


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


def _cheap_settings():
    """The chapter's study at low truncation levels (a few CPU seconds): the wiring, not the numbers."""
    return pde_claims.PaperByThePDESettings(Ee_values=(400.0, 1000.0), n_gamma_ms=301, level=(6, 3),
                                            check_level=(8, 3), end_levels=((6, 3), (8, 3)), check_Ee=(400.0,),
                                            tip_levels=((6, 3), (8, 3)))


@pytest.fixture(scope="module")
def cheap_study():
    return pde_claims.paper_by_the_pde(_cheap_settings())


def test_every_pde_key_of_the_book_is_glued(cheap_study):
    """Every key the page and the report read is one the run glues (a renamed or dropped key fails here)."""
    import pathlib
    import re
    glued = set(cheap_study.glue) | set(cheap_study.markdown) | {"pde_fig", "pde_fig_caption", "pde_fig3_fig",
                                                                 "pde_fig3_caption", "pde_content_fig",
                                                                 "pde_content_caption"}
    root = pathlib.Path(__file__).resolve().parents[2]
    page = (root / "notebooks" / "paper_by_the_pde.md").read_text()
    used = set(re.findall(r"\{glue(?::[a-z]+)?\}`(pde_[A-Za-z0-9_]+)", page))
    used |= set(re.findall(r"```\{glue:(?:md|figure)\} (pde_[A-Za-z0-9_]+)", page))
    for other in sorted((root / "book").glob("*.md")) + sorted((root / "notebooks").glob("*.md")):
        used |= set(re.findall(r"/book/generated/paper_by_the_pde\.ipynb::(pde_[A-Za-z0-9_]+)", other.read_text()))
    assert used and used - glued == set()


def test_fig4_verdicts_are_judged_against_the_spread_over_the_levels(cheap_study, monkeypatch):
    res, G = cheap_study, cheap_study.glue
    for r in res.rows:
        by_level = [100 * (1 - r["damped_alpha"] / sm["alpha"]) for sm in res.end_ref[r["convention"]].summaries]
        assert r["pde_lo_pct"] == pytest.approx(min(by_level + [r["pde_pct"]]))
        assert r["pde_spread_pp"] >= r["pde_hi_pct"] - r["pde_lo_pct"]
        assert r["pde_verdict"] == judged(r["pde_end_pct"], r["paper_pct"], 1.5, r["pde_spread_pp"])
        # the damped maximum is the refined tip's finest level, its resolution its own last change, not another
        # case's (read here from the two finest curves of its reference)
        key = (400.0, r["convention"], r["Ev"])
        tip = res.tips[key]
        last, prev = (peak(within(modal_branches(c), max(0.2, c.gamma_span[0]), min(0.4, c.gamma_span[1]))).value
                      for c in (tip.tail[-1][0], tip.tail[-2][0]))
        assert r["damped_alpha"] == pytest.approx(last, rel=1e-12) and (r["damped_N"], r["damped_H"]) == (8, 3)
        assert r["damped_last_change"] == pytest.approx(relative_change(last, prev), rel=1e-9)
        assert r["pde_spread_pp"] == pytest.approx(reduction_spread(by_level + [r["pde_pct"]],
                                                                    relative_change(last, prev)))
    assert G["pde_n_judged"] == G["pde_n_judged_decided"] + G["pde_n_judged_undecided"]
    # the E_e = 1000 damped maxima are not refined here (check_Ee = (400,)): every claim comparing the belts'
    # reductions rests on them
    assert G["pde_claim_red_falls_pde"] == "undecided" and G["pde_claim_red_falls_n_pde"] == "0 of 4"
    # Fig. 3: the full / quasi-static ratio read at each level like for like, its spread the range of those ratios
    for conv in pde_claims.CONV:
        full, qs = res.refs[400.0, conv], res.refs["qs", conv]
        ratios = [G[f"pde_fig3_pde_top_{conv}"]] + [a["alpha"] / b["alpha"]
                                                     for a, b in zip(full.summaries, qs.summaries)]
        first_same = abs(qs.summaries[0]["alpha"] * G[f"pde_fig3_pde_top_{conv}"] / full.summaries[0]["alpha"] - 1)
        spread = pde_verdicts.level_spread(ratios) if first_same < 1e-3 else float("inf")
        assert G[f"pde_fig3_top_spread_{conv}"] == pytest.approx(spread)
        assert G[f"pde_fig3_verdict_{conv}"] == two_regime_verdict(G[f"pde_fig3_pde_off_{conv}"],
                                                                   G[f"pde_fig3_pde_top_{conv}"], 0.01, spread)
    # a spread wider than every margin leaves the Fig. 4 verdicts and the damping claim undecided
    monkeypatch.setattr(pde_claims, "reduction_spread", lambda *a, **k: 1e3)
    wide = pde_claims.paper_by_the_pde(_cheap_settings())
    assert {r["pde_verdict"] for r in wide.rows} == {"undecided"} != {r["pde_verdict"] for r in res.rows}
    assert wide.glue["pde_claim_damping_pde"] == "undecided" and wide.glue["pde_claim_damping_n_pde"] == "0 of 4"
    assert wide.glue["pde_n_judged_decided"] < G["pde_n_judged_decided"]


def test_fold_claim_critical_speeds_and_jump_speeds():
    # the critical speeds of Fig. 2 (MS against PDE), tolerance 0.002, the folds resolved to 3e-6
    assert pde_verdicts.fold_claim([0.2335, 0.2430], [0.2330, 0.2416], 0.002, 3e-6) == "reproduced"
    assert pde_verdicts.fold_claim([0.2335, 0.2533], [0.2330, 0.2504], 0.002, 3e-6) == "partly"
    assert pde_verdicts.fold_claim([0.2335, 0.2533], [0.2315 - 0.0001, 0.2504], 0.002, 3e-6) == "differs"
    # a margin within the resolution: undecided where it could change the word
    assert pde_verdicts.fold_claim([0.2335, 0.2430], [0.2330, 0.2416], 0.002, 1e-3) == "undecided"
    assert pde_verdicts.fold_claim([0.2335, float("nan")], [0.2330, 0.2416], 0.002, 3e-6) == "partly"  # no fold
    with pytest.raises(ValueError, match="pde"):
        pde_verdicts.fold_claim([0.2335, 0.2430], [0.2330], 0.002, 3e-6)
    with pytest.raises(ValueError, match="resolution"):
        pde_verdicts.fold_claim([0.2335], [0.2330], 0.002, -1.0)
    with pytest.raises(ValueError, match="tolerance"):
        pde_verdicts.fold_claim([0.2335], [0.2330], 0.0, 0.0)


def test_stable_states_claim_the_large_state_over_the_range():
    # the large state loses its stability at 0.233 (derived) and 0.243 (printed), the range ends at 0.4
    assert pde_verdicts.stable_states_claim([0.233, 0.243], 0.4, [0.001, 0.0136], [True, True]) == "differs"
    assert pde_verdicts.stable_states_claim([0.4, 0.4], 0.4, [0.0, 0.0], [True, True]) == "reproduced"
    assert pde_verdicts.stable_states_claim([0.4, 0.243], 0.4, [0.0, 0.0136], [True, True]) == "partly"
    assert pde_verdicts.stable_states_claim([0.4, 0.395], 0.4, [0.0, 0.01], [True, True]) == "undecided"
    # the fold's legs not as stated: that case fails, whatever the large state's spread
    assert pde_verdicts.stable_states_claim([0.4, 0.4], 0.4, [0.0, float("inf")], [True, False]) == "partly"
    with pytest.raises(ValueError, match="spread"):
        pde_verdicts.stable_states_claim([0.233, 0.243], 0.4, [0.001], [True, True])
    with pytest.raises(ValueError, match="loss"):
        pde_verdicts.stable_states_claim([1.5], 0.4, [0.0], [True])


def test_reached_from_below_the_sweep_down_short_of_the_maximum():
    # at (16, 9) the gap is 0 (derived) and 39 % (printed), changed by 0 and 16 points from (12, 7)
    assert pde_verdicts.reached_from_below([0.0, 0.39], [0.0, 0.16], 0.01) == "partly"
    assert pde_verdicts.reached_from_below([0.02, 0.39], [0.0, 0.16], 0.01) == "reproduced"
    assert pde_verdicts.reached_from_below([0.0, 0.005], [0.0, 0.0], 0.01) == "differs"
    assert pde_verdicts.reached_from_below([0.0, 0.39], [0.0, 0.5], 0.01) == "undecided"   # differs or partly
    assert pde_verdicts.reached_from_below([float("nan"), 0.39], [0.0, 0.16], 0.01) == "partly"   # no sweep: fails
    with pytest.raises(ValueError, match="gap"):
        pde_verdicts.reached_from_below([1.5], [0.0], 0.01)
    with pytest.raises(ValueError, match="spread"):
        pde_verdicts.reached_from_below([0.3, 0.3], [0.0], 0.01)


def _s_curve(upper_stable_to=0.3, middle_stable=False):
    """A hardening S in points, in arclength order: the large state up to its fold at 0.3, the intermediate one back
    to the lower fold at 0.2, the small one on to 0.3."""
    g1, g2, g3 = np.linspace(0.1, 0.3, 41), np.linspace(0.3, 0.2, 21)[1:], np.linspace(0.2, 0.3, 21)[1:]
    a1, a2, a3 = 1.0 + 10 * (g1 - 0.1), np.linspace(3.0, 1.2, 21)[1:], np.linspace(1.0, 0.5, 21)[1:]
    s1, s2, s3 = g1 <= upper_stable_to, np.full(g2.size, middle_stable), np.ones(g3.size, bool)
    return [(np.concatenate([g1, g2, g3]), np.concatenate([a1, a2, a3]), np.concatenate([s1, s2, s3]))]


def test_fold_legs_and_sweep_gap_on_a_constructed_s():
    assert pde_verdicts.fold_legs(_s_curve(), 0.2)
    assert not pde_verdicts.fold_legs(_s_curve(middle_stable=True), 0.2)      # the intermediate state stable
    # the sweep up reaches 3.0 at the upper fold, the sweep down lands on the large state at the lower fold (2.0,
    # to one grid step of 0.005 in gamma: 0.05 in amplitude)
    assert pde_verdicts.sweep_gap(_s_curve()) == pytest.approx(1 - 2.0 / 3.0, abs=0.05 / 3.0 + 1e-9)
    # the large state unstable above the lower fold: the sweep down's jump up lands on its top, no gap
    assert pde_verdicts.sweep_gap(_s_curve(upper_stable_to=0.2)) == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(ValueError, match="curve"):
        pde_verdicts.fold_legs([(np.linspace(0.1, 0.3, 5), np.linspace(1, 2, 5), np.ones(5, bool))], 0.2)


def test_fig2_and_jump_words_of_the_study_are_those_of_their_numbers(cheap_study):
    """The glued words of Fig. 2's claims and of the lower folds are the verdict functions of the glued numbers."""
    G, conv = cheap_study.glue, pde_claims.CONV
    rows = cheap_study.jump_rows
    assert G["pde_jump_lower_word"] == pde_verdicts.fold_claim([r["ms_lower"] for r in rows],
                                                             [r["pde_lower"] for r in rows], G["pde_fold_tol"],
                                                             G["pde_fold_resolution"])
    assert G["pde_fold_resolution"] >= max(r["last_lower_shift"] for r in rows if np.isfinite(r["last_lower_shift"]))
    legs = G["pde_fig2_legs"] == "reproduced"
    assert G["pde_fig2_middle"] == pde_verdicts.stable_states_claim(
        [G[f"pde_fig2_loss_{c}"] for c in conv], 0.4, [G[f"pde_fig2_loss_spread_{c}"] for c in conv], [legs] * 2) \
        or G["pde_fig2_legs"] == "partly"
    assert G["pde_fig2_jump"] == pde_verdicts.reached_from_below([G[f"pde_fig2_gap_pct_{c}"] / 100 for c in conv],
                                                               [G[f"pde_fig2_gap_spread_pct_{c}"] / 100 for c in conv],
                                                               G["pde_peak_tol_pct"] / 100)
    assert G["pde_fig2_critical_verdict"] in ("reproduced", "partly", "differs", "undecided")


def test_the_step_of_the_study_is_its_damped_maxima_and_its_word(cheap_study):
    """The step between the damped curves of Fig. 4: the paper's from its two reductions, the PDE's from the damped
    maxima of the rows (their resolutions the rows' last changes), each word readout.judged of its numbers."""
    res, G = cheap_study, cheap_study.glue
    assert [r["convention"] for r in res.step_rows] == list(pde_claims.CONV)
    p25, p50 = (next(r["paper_pct"] for r in res.rows if r["Ev"] == ev) for ev in (25.0, 50.0))
    assert G["pde_step_paper"] == pytest.approx(100 * (1 - (100 - p50) / (100 - p25)))
    for s in res.step_rows:
        a, b = (next(r for r in res.rows if r["convention"] == s["convention"] and r["Ev"] == ev)
                for ev in (25.0, 50.0))
        assert s["pde_pct"] == pytest.approx(100 * (1 - b["damped_alpha"] / a["damped_alpha"]), rel=1e-12)
        assert s["pde_spread_pp"] == pytest.approx((100 - s["pde_pct"]) * (a["damped_last_change"]
                                                                           + b["damped_last_change"]))
        assert s["ms_pct"] == pytest.approx(100 * (1 - (100 - b["ms_pct"]) / (100 - a["ms_pct"])), rel=1e-12)
        assert s["pde_verdict"] == judged(s["pde_pct"], G["pde_step_paper"], 1.5, s["pde_spread_pp"])
        assert G[f"pde_step_pde_verdict_{s['convention']}"] == s["pde_verdict"]
    table = pde_claims.step_table(res)
    assert table.count("\n") == 1 + len(res.step_rows) and "25 to 50" in table
