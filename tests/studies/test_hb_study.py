"""beltvib.studies.hb and beltvib.figures.hb: the harmonic_balance chapter's study, its read-outs and files."""
from __future__ import annotations

import math

import pytest

from beltvib.figures import hb as hb_figures
from beltvib.numerics import readout
from beltvib.studies import goal, hb, reference

NAN = float("nan")
SMALL = dict(Ee=400.0, Ev_values=[0.0, 25.0], e1=None, r1=None, forcing_conventions=["derived", "printed"],
             gamma_min=0.2, gamma_max=0.3, n_modes=4, harmonics=3, model="full", n_dns=3,
             dns_resonance_span={"derived": [0.22, 0.25], "printed": [0.23, 0.26]}, n_dns_resonance=2,
             n_gamma_ms=301, non_resonant_fraction=0.1, convergence_pairs=[[4, 1], [4, 3]],
             convergence_span={"derived": [0.225, 0.25], "printed": [0.235, 0.265]}, Ev_convergence=25.0,
             convergence_rtol=1e-3, convergence_tol=1e-4, mode2_span=[0.36, 0.42], Ev_mode2=25.0, kelvin="partial")


@pytest.mark.parametrize("name, value", [
    ("forcing_conventions", "derived"), ("forcing_conventions", ["derived", "derived"]),
    ("convergence_span", {"derived": [0.225, 0.25]}), ("mode2_span", [0.42, 0.36]), ("n_modes", 0),
    ("convergence_pairs", [[4, 0]]), ("convergence_tol", 0.0), ("model", "membrane"), ("Ev_values", [-1.0]),
    ("dns_resonance_span", {"derived": [0.22, 1.5], "printed": [0.23, 0.26]}),
    ("undamped_directions", ["down"]), ("undamped_directions", "up"), ("undamped_directions", ["up", "up"]),
    ("undamped_refine", -1), ("undamped_refine", True)])
def test_settings_reject_with_the_parameters_name(name, value):
    with pytest.raises(ValueError, match=name):
        hb.HbSettings(**{**SMALL, name: value})


def test_fold_words_every_outcome():
    assert hb.fold_words([0.01, 0.02], [0.1, 0.2]) == {"side": "at higher speed", "peak": "overestimates"}
    assert hb.fold_words([-0.01, -0.02], [-0.1, -0.2]) == {"side": "at lower speed", "peak": "underestimates"}
    assert hb.fold_words([-0.01, 0.02], [-0.1, 0.2]) == {"side": "on either side", "peak": "misses"}
    with pytest.raises(ValueError, match="upper_shifts"):
        hb.fold_words([NAN], [0.1])


def _entry(peak, upper=0.25, lower=0.23):
    return dict(peak=peak, upper=upper, lower=lower, lost=upper, h3=0.01)


def test_convergence_rows_choose_the_first_converged_pair():
    study = {("derived", 8, 3): _entry(1.0), ("derived", 8, 5): _entry(1.0001), ("derived", 12, 3): _entry(1.0002),
             ("derived", 8, 7): _entry(1.0001), ("derived", 12, 5): _entry(1.0001)}
    rows, chosen = hb.convergence_rows(study, [(8, 3), (8, 5), (12, 3)], ["derived"], 1e-3, 1e-4)
    assert chosen["derived"] == (8, 3) and rows[0]["converged"] == 1
    assert math.isnan(rows[2]["change_N4_peak_rel"]) and rows[2]["converged"] == 0   # (16, 3) not computed
    study[("derived", 8, 5)] = _entry(1.01)                           # H -> H + 2 moves the peak by 1 %
    rows, chosen = hb.convergence_rows(study, [(8, 3), (8, 5), (12, 3)], ["derived"], 1e-3, 1e-4)
    assert rows[0]["converged"] == 0 and chosen["derived"] is None
    study[("derived", 8, 5)] = _entry(1.0001, upper=0.2505)           # a fold moves by 5e-4 > tol
    assert hb.convergence_rows(study, [(8, 3)], ["derived"], 1e-3, 1e-4)[1]["derived"] is None
    with pytest.raises(ValueError, match="study"):
        hb.convergence_rows(study, [(16, 9)], ["derived"], 1e-3, 1e-4)


def test_dns_deviation_summarises_the_rows():
    rows = [dict(rel_diff_hb=0.001, rel_diff_ms=0.05, non_resonant=1, same_stability=1),
            dict(rel_diff_hb=0.003, rel_diff_ms=0.20, non_resonant=0, same_stability=0),
            dict(rel_diff_hb=0.002, rel_diff_ms=0.10, non_resonant=1, same_stability=1)]
    v = hb.dns_deviation(rows)
    assert (v["hb"], v["hb_med"], v["ms"], v["ms_nonres"], v["same"], v["n"]) == (0.003, 0.002, 0.2, 0.1, 2, 3)
    with pytest.raises(ValueError, match="rows"):
        hb.dns_deviation([])


def test_lead_text_quotes_both_forcings():
    summary = {(fc, 25.0): dict(f_ms=[0.23, 0.26], f_hb=[0.2301, 0.25], peak_ms=1.1, peak_hb=1.0) for fc in
               ("derived", "printed")}
    dev = {(fc, 25.0): dict(ms_nonres=0.12) for fc in ("derived", "printed")}
    words = {fc: dict(peak="overestimates") for fc in ("derived", "printed")}
    text = hb.lead_text(summary, dev, words, [25.0], [25.0], ["derived", "printed"])
    assert "+10.0 %" in text and "0.0001 [0.0001]" in text and "0.0100 [0.0100]" in text and "12.0 % [12.0 %]" in text
    assert "(converged in $(N, H)$)" in text
    loose = hb.lead_text(summary, dev, words, [25.0], [25.0], ["derived", "printed"], converged=False)
    assert "(at the finest $(N, H)$ computed, not converged)" in loose and "(converged in" not in loose
    with pytest.raises(ValueError, match="converged"):
        hb.lead_text(summary, dev, words, [25.0], [25.0], ["derived", "printed"], converged=(25.0, {"derived": 7.8}))


@pytest.mark.slow
def test_small_study_glues_the_cited_keys_and_writes_its_files(tmp_path, caption_fits):
    s = hb.HbSettings(**SMALL, undamped_directions=["up"], undamped_refine=0)
    st = hb.hb_study(s)
    # the undamped belt swept as the settings say, the damped ones both ways
    assert set(st.data["dns"]["derived", 0.0]) == {"up"} and set(st.data["dns"]["derived", 25.0]) == {"up", "down"}
    up = st.data["dns"]["derived", 0.0]["up"]
    assert st.glue["hb_u_converged"] == f"{int(up.converged.sum())}/{up.gamma.size}"
    # the table's DNS maximum is over the converged states of the up sweep (a failed Newton's iterate is no state)
    rows = [r for kind, rows, _ in [st.files["folds_and_peaks.csv"]] for r in rows]
    for r in rows:
        res = st.data["dns"][r["forcing"], float(r["Ev"])]["up"]
        assert r["dns_peak"] == float(res.midspan_amplitude[res.converged].max())
    # the damped belt's peak and folds are harmonic balance converged by the package's rule, the undamped one's the
    # drawn curve's at the chapter's level (not refined), each read by the read-out layer; multiple scales' peak
    # is its largest stable value located at its speed
    for r in rows:
        conv, Ev = r["forcing"], float(r["Ev"])
        if Ev > 0:
            ref = reference.hb_reference(s.belt(conv, Ev), (s.gamma_min, s.gamma_max))
            read, level = ref.summary, ref.levels[-1]
            assert r["hb_converged"] == int(ref.converged) == 1 and r["hb_refined"] == 1
        else:
            read, level = goal.summary(st.data["hb"][conv, Ev]), (s.n_modes, s.harmonics)
            assert r["hb_converged"] == 0 and r["hb_refined"] == 0
        assert (r["hb_N"], r["hb_H"]) == tuple(level) and r["hb_peak"] == read["peak"]
        if Ev > 0:
            assert r["hb_fold_lo"] == read["lower"] and r["hb_fold_hi"] == read["upper"]
        else:      # the fold nearest the multiple-scales one (the sweeps' lower fold is a super-harmonic one here)
            folds = sorted(st.data["hb"][conv, Ev].folds)
            assert r["hb_fold_lo"] == min(folds, key=lambda g: abs(g - r["ms_fold_lo"]))
        assert r["ms_peak"] == readout.response_peak(st.data["ms"][conv, Ev], "midspan")[0]
    damped = next(r for r in rows if r["forcing"] == "derived" and float(r["Ev"]) == 25.0)
    assert st.glue["hb_ref_level_25"] == f"({damped['hb_N']}, {damped['hb_H']})"       # converged: no qualifier
    assert st.glue["hb_ref_level_0"].endswith(", not refined")
    for key in ("hb_conv_H", "hb_conv_N_printed", "hb_conv_vs_rule_peak", "hb_conv_rule_level", "hb_conv_spread",
                "hb_dns_ms_nonres",
                "hb_peak_diff_25", "hb_peak_diff_25_printed", "hb_upper_fold_hb_25", "hb_upper_fold_ms_25_printed",
                "hb_ref_level_25", "hb_ref_levels_printed", "hb_level_peak_err", "hb_level_upper_err_printed",
                "hb_lower_fold_dmax", "hb_mode2_folds_hb", "hb_mode2_folds_ms", "hb_superharmonic_speeds",
                "hb_undamped_folds", "hb_lead"):
        assert key in st.glue
    assert st.glue["hb_conv_criterion"] in ("satisfied", "not satisfied by any pair of the study")
    glued, figures = hb_figures.save_study(st, s, str(tmp_path))
    assert len(figures) == 6 and glued["hb_caption_printed"]
    for key, path in figures.items():           # each caption names only what its figure draws
        caption_fits(path, glued[key.replace("_fig", "_caption")])
    # the branches drawn by hand (each (N, H) of the convergence study) are in the figure's line-style key
    assert {"stable", "solid"} <= set(caption_fits(figures["hb_conv_fig"], glued["hb_conv_caption"]))
    for name in ("folds_and_peaks.csv", "dns_vs_hb_vs_ms.csv", "convergence_in_N_H.csv", "dns_agreement_printed.md"):
        assert (tmp_path / name).exists()
