"""beltvib.studies.multimode (the multi-mode chapter's study) and beltvib.figures.multimode: validation, the
Galerkin frequencies, DNS fold location, and one cheap chapter on a coarse grid."""
import dataclasses

import numpy as np
import pytest

from beltvib import BeltParameters
from beltvib.figures import multimode as figures
from beltvib.studies import multimode as study

CHEAP = dict(cases=[[400.0, 50.0, "derived"]], e1=0.00083, r1=0.0733, model="full",
             M_values=[0, 1], M_limit=2, M_rule=False, n_gamma=41, n_gamma_check=61,
             hb_levels=[[8, 5], [12, 7]], hb_peak_tol=1e-3, hb_fold_tol=2e-4, hb_peak_tol_decide=2e-4,
             hb_fold_tol_decide=2e-5, hb_decide_extra=1, hb_margin=0.01, ms_top=0.7, goal_peak=0.01, goal_fold=0.002,
             extras=True, overlay_case=0, dns_modes=8, dns_per_forcing=True, dns_check_extra=4, dns_folds=True,
             dns_fold_bracket=0.001, dns_fold_tol=2e-4, backbone=True, backbone_Ee=[400.0], backbone_mu=[0.05, 0.2],
             backbone_ratio=1.2, goal_backbone=0.02, backbone_M=1, galerkin_N=[8, 16], order2_M=[1], n_gamma2=11,
             order2_extra_M=2, order2_extra_cases=[], order2_check_case=0, n_gamma2_check=16)


def test_galerkin_frequencies_approach_the_string_from_above():
    g = 0.2
    exact = np.pi * (1 - g * g) * np.arange(1, 9)
    w8, w32 = study.galerkin_frequencies(g, 8), study.galerkin_frequencies(g, 32)[:8]
    assert np.all(w8 >= exact * (1 - 1e-12)) and np.all(w32 >= exact * (1 - 1e-12))
    assert np.all(np.abs(w32 - exact)[[2, 4, 6]] < np.abs(w8 - exact)[[2, 4, 6]])   # more modes: closer
    # at gamma = 0 the model is exact
    assert np.allclose(study.galerkin_frequencies(0.0, 6), np.pi * np.arange(1, 7), rtol=1e-12)


def test_galerkin_detuning_glue():
    g_res, curves, G = study.galerkin_detuning(0.0733, [8, 16])
    assert set(curves) == {8, 16} and np.all(curves[16][1] > 0)
    assert G["mm_detune_3_16"] == pytest.approx(100 * curves[16][1][1]) and np.isnan(G["mm_detune_9_32"])


@pytest.mark.parametrize("change, name", [
    (dict(cases=[]), "cases"), (dict(cases=[[400.0, 0.0, "derived"]]), "Ev"),
    (dict(cases=[[400.0, 25.0, "other"]]), "forcing_convention"), (dict(hb_levels=[[8, 5]]), "hb_levels"),
    (dict(hb_peak_tol=0.5), "hb_peak_tol"), (dict(M_rule=1), "M_rule"), (dict(overlay_case=5), "overlay_case"),
    (dict(backbone_mu=[1.5]), "backbone_mu"), (dict(backbone_ratio=2.0), "backbone_ratio"),
    (dict(order2_extra_cases=[7]), "order2_extra_cases"), (dict(ms_top=0.2), "ms_top"),
])
def test_settings_validation_names_parameter(change, name):
    with pytest.raises(ValueError) as e:
        study.Settings(**{**CHEAP, **change})
    assert str(e.value).startswith(name + " ") and "allowed" in str(e.value)


@pytest.mark.parametrize("call, name", [
    (lambda: study.galerkin_frequencies(1.0, 8), "gamma"), (lambda: study.galerkin_frequencies(0.2, 0), "n_modes"),
    (lambda: study.goal_table("settings"), "settings"), (lambda: study.backbone_study({}), "settings"),
    (lambda: study.overlay_dns("table"), "table"), (lambda: study.missing_keys(1, True), "extras"),
    (lambda: figures.detuning_figure(2.0, {8: ([1], [0.1])}), "g_res"),
    (lambda: figures.detuning_figure(0.2, {}), "curves"), (lambda: figures.overlay_figure(None, []), "table"),
])
def test_validation_names_parameter(call, name):
    with pytest.raises(ValueError) as e:
        call()
    assert str(e.value).startswith(name + " ") and "allowed" in str(e.value)


def test_missing_keys_placeholders():
    out = study.missing_keys(False, False)
    assert out["mm_detune_fig"] is None and isinstance(out["mm2x_table"], study.Markdown)
    assert out["mm_backbone_verdict"].startswith("n/a") and np.isnan(out["mm_dns_n"])
    assert study.missing_keys(True, True) == {}


def test_value_range():
    assert study.value_range([0.1, np.nan, 0.3], ".1f") == "0.1 to 0.3"
    assert study.value_range([0.1, 0.1001], ".1f") == "0.1"
    assert study.value_range([np.nan], ".1f") == "n/a"


def test_cheap_chapter(tmp_path, caption_fits):
    """The whole chapter on a coarse grid (the M rule, ~5 min at this resolution, is left to the book's run)."""
    s = study.Settings(**CHEAP)
    t = study.goal_table(s)
    assert len(t.results) == 1 and t.Ms == [0, 1, 2]
    assert len(t.rows) == 3 + 1                                # M = 0, 1, 2 and order 2 at M = 1
    assert {"hb_case0.csv", "mm_case0_M2.csv", "mm2_case0_M1.csv"} <= set(t.curves)
    G = t.glue
    assert G["mm_n_cases"] == 1 and G["mm_n_verdicts"] == 4
    words = [r["goal"] for r in t.rows]
    assert set(words) <= {"met", "not met", "undecided"}
    assert G["mm_n_met"] == sum(1 for r in t.results if r["met"])
    assert isinstance(G["mm_table_peak"], study.Markdown)
    assert G["mm_M_rule_text"].startswith("not applied") and G["mm_M_inf_range"] == "2"
    # DNS on one case per forcing (here the one case): both folds bracketed near HB of the same model
    dns = [r["dns"] for r in t.results]
    assert all(d is not None and d["converged"] for d in dns)
    for d in dns:
        for q in ("lower", "upper"):
            assert abs(d[q] - d["hb_" + q]) < 2 * CHEAP["dns_fold_tol"] + 1e-3
    ov = study.overlay_dns(t, 0, 8)
    assert ov["glue"]["mm_dns_n"] >= 1 and ov["glue"]["mm_dns_hb_max"] < 1.0
    path, text = figures.overlay_figure(t, ov["points"], 0, 41, 8, path=tmp_path / "o.png")
    assert (tmp_path / "o.png").stat().st_size > 1000 and "DNS" in text
    assert {"stable", "squares", "circles"} <= set(caption_fits(path, text))   # MS branches in the style key
    path, text = figures.detuning_figure(0.25, {8: ([1, 3, 5], [1e-3, 1e-2, 2e-2])}, path=str(tmp_path / "d.png"))
    assert "stable" not in caption_fits(path, text)
    bb = study.backbone_study(dataclasses.replace(s, backbone_M=0))
    assert len(bb["rows"]) == 2 and bb["glue"]["mm_backbone_verdict"] in ("met", "not met", "partly met")


def test_dns_fold_outside_bracket_is_nan():
    """A fold guess far from the HB fold is not bracketed: NaN (the bisection needs the branch kept inside)."""
    from beltvib.solvers.harmonic_balance import continuation
    p = BeltParameters(Ee=400.0, Ev=50.0, e1=0.00083, r1=0.0733)
    ref = continuation(p, (0.2, 0.3), n_modes=8, harmonics=5)
    g, n = study.dns_fold(p, ref, 0.29, "upper", 8, bracket=0.001, tol=2e-4)
    assert np.isnan(g)


def test_cheap_chapter_converges_M_by_the_rule_on_every_case(monkeypatch):
    """With M_rule, every case's converged-in-M first order is the M where the package's rule stops (here capped at
    M = 3 by a smaller MAX_MODE, to stay cheap), and the chapter's M_inf numbers are that curve's, not M_limit's."""
    from beltvib.studies import goal
    from beltvib.studies.multimode import value_range

    monkeypatch.setattr(study.multimode, "MAX_MODE", 7)
    t = study.goal_table(study.Settings(**{**CHEAP, "M_rule": True, "extras": False}))
    r, G = t.results[0], t.glue
    assert r["M_inf"] == 3 and r["mm_inf"].M == 3 and G["mm_M_inf_range"] == "3"
    assert G["mm_M_rule_text"].startswith("applied to every case from M = 2 on")
    peak = goal.differences(r["mm_inf"], r["ref_s"])["peak"]
    assert G["mm_Minf_peak_range"] == value_range([peak], "+.2%")
    assert G["mm_Minf_peak_range"] != value_range([r["diffs"][2]["peak"]], "+.2%")      # not M_limit's
