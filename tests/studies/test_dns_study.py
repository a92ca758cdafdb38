"""beltvib.studies.dns and beltvib.figures.dns: the validation_dns chapter's study, its read-outs and files."""
from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from beltvib.figures import dns as dns_figures
from beltvib.studies import dns
from beltvib.studies.validation import bracket_text, jump_bracket

NAN = float("nan")
SMALL = dict(Ee=400.0, Ev_values=[25.0, 50.0], e1=None, r1=None, forcing_conventions=["derived"], n_modes=4,
             h_omega=1.0, gamma_min=0.2, gamma_max=0.3, gamma_step=0.02, fold_spans={"derived": [0.22, 0.26]},
             fold_step=0.01, refine=1, n_gamma_theory=201, quasi_static_Ev=[25.0, 50.0],
             qs_spans={"derived": [0.22, 0.26]}, forcing_scale=0.1, zoom_spans={"derived": [0.21, 0.23]},
             zoom_step=0.01, convergence_modes=[2, 4], convergence_gammas=[0.2, 0.22, 0.24], h_omega_fine=0.5,
             off_resonance_gammas=[0.2, 0.22, 0.3], approach_span=[0.2, 0.23], harmonic_orders=[1, 3],
             max_mode_listed=6, total_slope_spans={"derived": [0.22, 0.26]}, kelvin="partial", peak_tol=0.01,
             fold_tol=0.002)


@pytest.mark.parametrize("name, value", [
    ("forcing_conventions", "derived"), ("forcing_conventions", ["derived", "derived"]),
    ("forcing_conventions", ["measured"]), ("fold_spans", {"printed": [0.22, 0.26]}),
    ("qs_spans", {"derived": [0.27, 0.26]}), ("Ev_values", [25.0]), ("peak_tol", 0.5), ("fold_tol", 1),
    ("gamma_step", 0.0), ("n_modes", 0), ("approach_span", [0.2, 1.5]), ("Ee", -1.0)])
def test_settings_reject_with_the_parameters_name(name, value):
    with pytest.raises(ValueError, match=name):
        dns.DnsSettings(**{**SMALL, name: value})


def test_settings_take_the_papers_pulley():
    s = dns.DnsSettings(**SMALL)
    assert s.e1 == s.base.e1 > 0 and s.r1 == s.base.r1 > 0


def test_jump_brackets_are_numbers_and_their_text():
    assert jump_bracket((0.2425, 0.24, 1.0, 0.1)) == (0.24, 0.2425)     # low speed first, either direction
    assert all(math.isnan(g) for g in jump_bracket(None))
    assert bracket_text((0.24, 0.2425)) == "0.2400-0.2425"
    assert bracket_text((NAN, NAN)) == "none" and bracket_text(None) == "not swept"
    for bad in ((0.25, 0.24), (0.24, NAN), (0.2,), "0.24-0.25"):
        with pytest.raises(ValueError, match="bracket"):
            bracket_text(bad)
    with pytest.raises(ValueError, match="jump"):
        jump_bracket((NAN, 0.2))


def test_fold_distance_is_the_farther_end():
    assert dns.fold_distance([(0.24, 0.2425), (0.25, 0.2525)], [0.2410, 0.2530]) == pytest.approx(0.003)
    assert math.isnan(dns.fold_distance([(NAN, NAN), None], [0.24, 0.25]))


def test_qs_winner_and_shrink_word_both_ways():
    assert dns.qs_winner([1.05, 1.04], [1.049, 1.041]) == "derived"
    assert dns.qs_winner([1.001, 1.04], [1.049, 1.041]) == "paper's"      # one E_v closer to no difference
    with pytest.raises(ValueError, match="r_dns"):
        dns.qs_winner([1.0], [1.0, 1.1])
    assert dns.shrink_word(-0.01, -0.05) == "shrinks" and dns.shrink_word(0.06, -0.05) == "grows"
    with pytest.raises(ValueError, match="small_error"):
        dns.shrink_word(NAN, 0.1)


def test_forcing_verdicts_names_the_changed_ones():
    keys = {"verdict_peak_25": "agrees", "verdict_peak_50": "differs", "verdict_lower_fold": "agrees",
            "verdict_upper_fold": "differs", "qs_winner": "derived", "small_err_word": "shrinks"}
    glued = {**keys, **{k + "_printed": v for k, v in keys.items()}}
    n, sentence = dns.forcing_verdicts(glued, ["derived", "printed"], [25.0, 50.0])
    assert n == 6 and sentence.startswith("none changes")
    glued["qs_winner_printed"] = "paper's"
    n, sentence = dns.forcing_verdicts(glued, ["derived", "printed"], [25.0, 50.0])
    assert sentence.startswith("1 change")
    assert "quasi-static projection (derived: derived, printed: paper's)" in sentence
    del glued["small_err_word_printed"]
    with pytest.raises(ValueError, match="glued"):
        dns.forcing_verdicts(glued, ["derived", "printed"], [25.0, 50.0])


def test_comparison_tables_split_the_brackets():
    row = {"case": "c", "DNS peak": 1.0, "at gamma": 0.24, "MS peak": 1.1, "MS at gamma": 0.245, "peak error": -0.09,
           "DNS jump down (up sweep)": (0.24, 0.2425), "MS upper fold": 0.25, "DNS jump up (down sweep)": None,
           "MS lower fold": 0.23, "error at 0.20": 0.1}
    text = dns.comparison_tables([row], {})
    assert "| 0.2400 | 0.2425 |" in text and "| - | not swept |" in text and "error at 0.20" in text
    assert dns.error_table_rows([row])[0]["DNS jump down (up sweep)"] == "0.2400-0.2425"


def test_resonance_rows_lie_in_the_range():
    rows = dns.resonance_rows(0.0625, 0.1, 0.4, [1, 3], 6)
    assert rows and all(0.1 < r["speed gamma where p Omega = omega_n"] < 0.4 for r in rows)
    assert {r["p"] for r in rows} <= {1, 3}
    with pytest.raises(ValueError, match="max_mode"):
        dns.resonance_rows(0.0625, 0.1, 0.4, [1], 0)


def test_projection_check_confirms_the_derived_coefficient():
    s = dns.DnsSettings(**SMALL)
    out = dns.projection_check(s.base, n_modes=20, n_points=120)
    assert out["qs_proj_derived_err"] < 1e-4 and out["qs_proj_paper_err"] < 1e-4   # reduced grid
    assert abs(out["qs_proj_paper_vs_derived"]) > 0.01           # the two projections differ
    ratio = dns.viscous_ratio([0.1, 0.4])
    assert ratio.shape == (2,) and np.all(ratio > 1)


@pytest.fixture(scope="module")
def small_study():
    s = dns.DnsSettings(**SMALL)
    return s, dns.dns_study(s, "derived")


@pytest.mark.slow
def test_small_study_glues_the_cited_keys_and_writes_its_files(small_study, tmp_path, caption_fits):
    s, st = small_study
    g = st.glue
    for key in ("lower_fold_dist", "peak_err_25", "jd_25", "ju_25", "verdict_lower_fold", "verdict_upper_fold",
                "qs_winner", "ts_jump_w", "belt_V_lo", "mc_coef_err", "n_solved"):
        assert key in g
    rows = st.data["rows"]
    assert g["jd_25"] == bracket_text(rows[0]["DNS jump down (up sweep)"])
    assert isinstance(rows[0]["DNS jump down (up sweep)"][0], float)       # numbers, not text
    assert g["verdict_lower_fold"] == ("agrees" if g["lower_fold_dist"] <= s.fold_tol else "differs")
    glued, figures = dns_figures.save_study(st, s, str(tmp_path))
    assert glued["fig_full_caption"] and all((tmp_path / p.split("/")[-1]).exists() for p in figures.values())
    for key, path in figures.items():           # each caption names only what its figure draws
        caption_fits(path, glued[f"{key}_caption"])
    assert "reference" in caption_fits(figures["fig_harm"], glued["fig_harm_caption"])
    with open(tmp_path / "error_table.csv") as fh:
        table = list(csv.DictReader(r for r in fh if not r.startswith("#")))
    assert table[0]["DNS jump down (up sweep)"] == g["jd_25"]
    with pytest.raises(ValueError, match="forcing"):
        dns.dns_study(s, "printed")


def test_projection_word_flips_at_its_tolerance():
    tol = dns.QS_PROJECTION_TOL
    ratio = 1 + 0.5 * tol * np.ones(4)
    assert dns.projection_word(ratio) == "agrees"
    ratio[2] = 1 + 2 * tol                                    # one speed beyond the tolerance decides
    assert dns.projection_word(ratio) == "differs"
    ratio[2] = 1 - 2 * tol                                    # on either side
    assert dns.projection_word(ratio) == "differs"
    for bad in ([], [[1.0, 1.0]], [1.0, np.nan]):
        with pytest.raises(ValueError, match="ratio"):
            dns.projection_word(bad)


def test_viscous_ratio_figure_glues_the_study_word(tmp_path):
    from beltvib.figures.dns import save_viscous_ratio

    g = np.linspace(0.1, 0.4, 4)
    ratio = 1 + 0.5 * dns.QS_PROJECTION_TOL * np.ones(4)
    ratio[2] = 1 + 2 * dns.QS_PROJECTION_TOL
    glued = save_viscous_ratio(g, ratio, str(tmp_path))[0]
    assert glued["qs_projection_word"] == dns.projection_word(ratio) == "differs"
    assert (tmp_path / "qs_viscous_ratio.csv").exists()
