"""The study functions and figures behind the chapters of sec. 2-4 (Figs. 2-6, equations, coefficients, v_1):
small grids, each verdict shown to fail on a wrong outcome, each input check on a bad value."""
from __future__ import annotations

import numpy as np
import pytest

from beltvib import BeltParameters, forcing, response
from beltvib.figures import correction as correction_figures
from beltvib.figures import paper as figures
from beltvib.solvers.galerkin import gyroscopic_matrix
from beltvib.studies import paper
from beltvib.studies.correction import CorrectionSettings, correction_study, denominator_table
from beltvib.studies.damping import ViscoelasticSettings, reduction_table, reductions, viscoelastic_study
from beltvib.studies.equations import (coefficient_study, galerkin_frequencies, kelvin_expansion,
                                       nondimensional_residual, operator_checks, quadrature_operators)


@pytest.fixture(scope="module")
def fig2():
    return paper.fig2_study(paper.Fig2Settings([400.0, 1000.0], n_gamma=61, n_gamma_discretized=11, n_theta=8, n_xi=24))


def test_fig2_first_order_detuning_reproduces_multiple_scales(fig2, tmp_path, caption_fits):
    assert fig2.glue["fig2_identical"] == "reproduced" and fig2.glue["fig2_identical_printed"] == "reproduced"
    assert fig2.glue["fig2_e1"] == BeltParameters.E1_PAPER and fig2.glue["fig2_r1"] == BeltParameters.R1_PAPER
    assert fig2.glue["fig2_exact_max"] > fig2.glue["fig2_exact_res"]      # exact detuning: worst off resonance
    images, captions = figures.fig2(fig2, directory=tmp_path)
    more, more_captions = figures.fig2_difference(fig2, directory=tmp_path)
    assert set(images) == {"fig2", "fig2_printed"} and set(more) == {"fig2_diff", "fig2_diff_printed"}
    assert all((tmp_path / f"{name}.png").exists() for name in ("fig2", "fig2_difference_printed"))
    assert "forcing printed" in captions["fig2_caption_printed"]
    for key, path in {**images, **more}.items():    # each caption names only what its figure draws
        caption_fits(path, {**captions, **more_captions}[key.replace("fig2", "fig2_caption").replace(
            "fig2_caption_diff", "fig2_diff_caption")])


def test_fig2_claims_fail_on_a_wrong_outcome():
    gamma = np.linspace(0.1, 0.4, 61)
    soft, stiff = (response(BeltParameters.paper(Ee), gamma, model="quasi-static") for Ee in (400.0, 1000.0))
    assert paper.fig2_claims([soft, stiff], [400.0, 1000.0])["larger E_e, smaller response"] == "holds"
    # the same curves said to be in the other order: a larger E_e would give a larger response
    assert paper.fig2_claims([stiff, soft], [400.0, 1000.0])["larger E_e, smaller response"] == "does not hold"


@pytest.mark.parametrize("kw,needle", [({"forcing_conventions": ["derived", "derived"]}, "forcing_conventions"),
                                       ({"gamma_min": 0.0}, "gamma_min = 0.0"), ({"near_tol": 0.0}, "near_tol"),
                                       ({"n_gamma_discretized": 0}, "n_gamma_discretized"),
                                       ({"n_theta": 0}, "n_theta"), ({"kelvin": "other"}, "kelvin")])
def test_fig2_rejects_bad_inputs(kw, needle):
    with pytest.raises(ValueError, match=needle):
        paper.Fig2Settings([400.0], **kw)
    with pytest.raises(ValueError, match="Ee_values"):
        paper.Fig2Settings([])
    with pytest.raises(ValueError, match="Fig2Settings"):
        paper.fig2_study(paper.Fig3Settings([400.0]))


def test_fig3_verdict_and_its_failure(tmp_path, caption_fits):
    s = paper.fig3_study(paper.Fig3Settings([400.0], n_gamma=61), directory=tmp_path)
    assert s.glue["fig3_verdict"] == "reproduced" and (tmp_path / "fig3_Ee400_full_printed.csv").exists()
    # a tolerance of 1000 %: the models no longer "differ" at the end of the range, the verdict fails
    assert paper.fig3_study(paper.Fig3Settings([400.0], n_gamma=61, close_tol=10.0)).glue["fig3_verdict"] == "differs"
    images, captions = figures.fig3(s, directory=tmp_path)
    assert set(images) == {"fig3", "fig3_printed"} and "forcing convention = derived" in captions["fig3_caption"]
    caption_fits(images["fig3_printed"], captions["fig3_caption_printed"])
    with pytest.raises(ValueError, match="close_tol"):
        paper.Fig3Settings([400.0], close_tol=-1.0)
    with pytest.raises(ValueError, match="quantity"):
        paper.Fig3Settings([400.0], quantity="energy")
    with pytest.raises(ValueError, match="Fig3Settings"):
        paper.fig3_study([400.0])
    with pytest.raises(ValueError, match="Fig3Study"):
        figures.fig3(object())


@pytest.fixture(scope="module")
def fig4():
    return viscoelastic_study(ViscoelasticSettings(400.0, n_gamma=61, gamma_max_values=[0.39, 0.4],
                                                   n_gamma_values=[61]))


def test_viscoelastic_study_reductions_and_prose(fig4, tmp_path, caption_fits):
    belt = BeltParameters.paper(400.0)
    red = reductions(belt, [0.0, 25.0, 50.0], fig4.gamma)
    assert fig4.glue["red_derived_25"] == pytest.approx(red[0], abs=1e-12)
    assert fig4.glue["diff_derived_25"] == pytest.approx(red[0] - fig4.paper[25.0], abs=1e-12)
    assert "paper (%)" in reduction_table(fig4) and "40.3" in fig4.markdown["visco_lead"]
    other = viscoelastic_study(ViscoelasticSettings(800.0, n_gamma=61, gamma_max_values=[0.4], n_gamma_values=[61],
                                                    figure_number=5, explained_on="fig4_viscoelastic_Ee400"))
    assert other.paper == {} and "paper (%)" not in reduction_table(other)
    assert "{doc}`Fig. 4 <fig4_viscoelastic_Ee400>`" in other.markdown["visco_intro"]
    assert figures.viscoelastic(fig4, directory=tmp_path)[0]["visco_fig"].endswith("fig4.png")
    assert figures.sensitivity(other, directory=tmp_path)[0]["visco_sens_fig"].endswith("fig5_sensitivity.png")
    (img,), (text,) = (d.values() for d in figures.viscoelastic(fig4, directory=tmp_path))
    assert "reference" in caption_fits(img, text) and "dash-dotted" in text    # the paper's 40.3 / 55.6 % drawn
    for study in (fig4, other):
        (img,), (text,) = (d.values() for d in figures.sensitivity(study, directory=tmp_path))
        caption_fits(img, text)


@pytest.mark.parametrize("kw,needle", [({"paper_reductions": [40.3]}, "paper_reductions"),
                                       ({"Ev_values": [0.0]}, "Ev_values"), ({"gamma_max": 0.05}, "gamma_max"),
                                       ({"forcing_convention": "both"}, "forcing_convention"),
                                       ({"figure_number": 0}, "figure_number"), ({"model": "rigid"}, "model"),
                                       ({"Ee_alternatives": [-1.0]}, "Ee_alternatives")])
def test_viscoelastic_study_rejects_bad_inputs(kw, needle):
    with pytest.raises(ValueError, match=needle):
        ViscoelasticSettings(400.0, **kw)
    with pytest.raises(ValueError, match="ViscoelasticSettings"):
        viscoelastic_study({"Ee": 400.0})
    with pytest.raises(ValueError, match="ViscoelasticStudy"):
        reduction_table(object())


def test_operators_by_quadrature_match_the_galerkin_closed_form():
    M, G, K = quadrature_operators(0.3, n_basis=8, n_quadrature=64)
    assert np.max(np.abs(M - np.eye(8))) < 1e-12
    assert np.max(np.abs(G - gyroscopic_matrix(0.3, 8))) < 1e-9
    rows, comp = operator_checks([0.0, 0.5], 1.5, n_basis=8, n_quadrature=64, n_modes_compared=2)
    assert rows[0][3] > 0 > rows[-1][3] and np.isnan(rows[-1][5])   # K definite below, indefinite above gamma = 1
    assert max(max(c[1:]) for c in comp) < 1e-2
    with pytest.raises(ValueError, match="gamma_supercritical"):
        operator_checks([0.3], 0.9)
    with pytest.raises(ValueError, match="n_modes_compared"):
        operator_checks([0.3], 1.5, n_basis=4, n_modes_compared=3)
    with pytest.raises(ValueError, match="M, G, K"):
        galerkin_frequencies(M, G, K[:2])


def test_sympy_checks_of_section_2():
    assert nondimensional_residual() == "0"
    kx = kelvin_expansion()
    assert kx["flux"] == "0" and kx["fixed"] == "0" and "E_{e}" in kx["printed_latex"]


def test_coefficient_study(tmp_path, caption_fits):
    s = coefficient_study([1], n_gamma=12, n_quadrature=48, directory=tmp_path)
    g = s.gamma[s.gamma > 0]
    ratio = np.mean(np.abs(forcing(1, g, BeltParameters.E1_PAPER, BeltParameters.R1_PAPER, convention="printed"))
                    / np.abs(forcing(1, g, BeltParameters.E1_PAPER, BeltParameters.R1_PAPER)))
    assert s.glue["ms_f_ratio"] == pytest.approx(ratio, rel=1e-12) and s.glue["ms_cf_quad_max"] < 1e-8
    assert s.glue["errata_n"] == len(s.errata) and (tmp_path / "errata_table.md").exists()
    assert figures.coefficients(s, directory=tmp_path)[0]["ms_fig"].endswith("coefficients.png")
    caption_fits(*(next(iter(d.values())) for d in figures.coefficients(s, directory=tmp_path)))
    with pytest.raises(ValueError, match="gamma_max"):
        coefficient_study([1], gamma_min=0.5, gamma_max=0.4)


def test_correction_study_small(tmp_path, caption_fits):
    s = correction_study(CorrectionSettings(Ev_values=[25.0], n_modes=12, n_modes_convergence=[6, 12], n_xi=41,
                                            n_gamma=3, n_modes_sweep=6, n_denominators=4, dns=False),
                         directory=tmp_path)
    assert s.glue["singular_n"] == "3" and "singular (3:1)" in denominator_table(s)
    assert s.glue["err_h1_N"] < s.glue["err_printed_min"]        # the corrected sums converge, the printed do not
    assert "pending" in s.markdown["dns_text"] and correction_figures.dns_shape(s) is None
    assert correction_figures.shape(s, directory=tmp_path).endswith("shape.png")
    # the captions of the chapter (in its template) name only what the figures draw
    from conftest import glue_figure_captions

    texts = glue_figure_captions("first_order_correction.md")
    for key, draw in (("fig_conv", correction_figures.convergence), ("fig_shape", correction_figures.shape),
                      ("fig_size", correction_figures.size)):
        caption_fits(draw(s, directory=tmp_path), texts[key])
    assert (tmp_path / "correction_size.csv").exists() and not (tmp_path / "dns_comparison.csv").exists()
    with pytest.raises(ValueError, match="gamma_max"):
        CorrectionSettings(gamma_min=0.3, gamma_max=0.2)
    for name, value in (("n_denominators", 0), ("dns", "yes"), ("model", "rigid"), ("k", 1.5)):
        with pytest.raises(ValueError, match=name):
            CorrectionSettings(**{name: value})
    with pytest.raises(ValueError, match="CorrectionSettings"):
        correction_study(dict(Ee=400.0))
    with pytest.raises(ValueError, match="CorrectionStudy"):
        denominator_table(object())
