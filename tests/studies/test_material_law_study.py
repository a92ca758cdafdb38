"""The study of the chapter "The Kelvin law with the material derivative" (beltvib.studies.material_law.material_law and
its helpers), on cheap inputs."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from beltvib import BeltParameters, response
from beltvib.figures import material as figures
from beltvib.studies import material_law as damping
from beltvib.studies.analysis import largest_stable


def test_damping_ratio_grows_like_gamma_squared_at_low_speed():
    g = np.array([1e-3, 0.02])
    # the expansions of the closed forms (the chapter): 1 + 7/3 gamma^2 (full), 1 + 2 gamma^2 (quasi-static)
    assert np.allclose(damping.damping_ratio(1, g), 1 + 7 / 3 * g**2, rtol=1e-5)
    assert np.allclose(damping.damping_ratio(1, g, "quasi-static", "derived"), 1 + 2 * g**2, rtol=1e-5)
    assert not np.allclose(damping.damping_ratio(1, np.array([0.5])), 1 + 7 / 3 * 0.25, rtol=1e-3)


def test_m2k_gamma_symbolic_matches_the_closed_forms():
    err = damping.m2k_gamma_check(1, (0.2, 0.6))
    assert set(err) == {"full", "quasi-static"}
    assert max(v[0] for v in err.values()) < 1e-10 and max(v[1] for v in err.values()) < 1e-6


def test_stable_peak_refines_the_grid_maximum_and_skips_unstable_states():
    c = response(BeltParameters(Ee=400.0, Ev=25.0), np.linspace(0.2, 0.3, 201))
    pk, (grid, _) = damping.stable_peak(c), largest_stable(c, locate=False)
    assert pk.stable_only and grid <= pk.value < grid * (1 + 1e-3)
    none = replace(c, stable=np.zeros_like(np.asarray(c.stable)))
    assert np.isnan(damping.stable_peak(none).value)


@pytest.mark.parametrize("kw, name", [(dict(laws=("material", "partial")), "laws"), (dict(Ev_values=(25.0, 50.0)),
                                                                                        "Ev_values"),
                                      (dict(agree_factor=1.0), "agree_factor"), (dict(mm_M_values=(2, 1)),
                                                                                 "mm_M_values"),
                                      (dict(hb_check_span=(0.3, 0.2)), "hb_check_span"),
                                      (dict(dns_between_folds="yes"), "dns_between_folds"),
                                      (dict(dns_offsets=[float("nan")]), "dns_offsets")])
def test_material_law_rejects_bad_parameters(kw, name):
    with pytest.raises(ValueError, match=name):
        damping.MaterialLawSettings(**kw)
    with pytest.raises(ValueError, match="MaterialLawSettings"):
        damping.material_law(kw)


def test_the_page_functions_reject_other_objects(tmp_path):
    with pytest.raises(ValueError, match="MaterialLaw"):
        damping.reduction_table(object())
    for f in (figures.damping_ratio_figure, figures.figs_both_laws, figures.validation_figure):
        with pytest.raises(ValueError, match="MaterialLaw"):
            f(object(), tmp_path / "x.png")
    with pytest.raises(ValueError, match="MaterialLaw"):
        figures.write_tables(object(), tmp_path)
