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
    assert pk.stable_only and grid < pk.value < grid * (1 + 1e-3)
    assert (pk.value, pk.gamma) == largest_stable(c)                  # the one located read-out of the book
    none = replace(c, stable=np.zeros_like(np.asarray(c.stable)))
    assert np.isnan(damping.stable_peak(none).value)


@pytest.mark.parametrize("kw, name", [(dict(laws=("material", "partial")), "laws"), (dict(Ev_values=(25.0, 50.0)),
                                                                                        "Ev_values"),
                                      (dict(agree_factor=1.0), "agree_factor"), (dict(mm_M_levels=(2, 1)),
                                                                                 "mm_M_levels"),
                                      (dict(mm_M_levels=(1,)), "mm_M_levels"),
                                      (dict(hb_levels=[(8, 5)]), "hb_levels"), (dict(hb_levels=[8, 5]), "hb_levels"),
                                      (dict(hb_levels=[(8, 5), (0, 7)]), "hb_levels"),
                                      (dict(ms_grid_levels=(2001, 1001)), "ms_grid_levels"),
                                      (dict(ms_grid_levels=(2001,)), "ms_grid_levels"),
                                      (dict(hb_ref_span=(0.3, 0.2)), "hb_ref_span"),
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


def test_the_levels_default_to_the_package_ladders():
    from beltvib.solvers.harmonic_balance import LEVELS
    from beltvib.theory.multimode import check_M_levels

    s = damping.MaterialLawSettings()
    assert s.hb_levels == LEVELS and s.mm_M_levels == check_M_levels(None, 1)
    s = damping.MaterialLawSettings(hb_levels=[[8, 5], [12, 7]], mm_M_levels=[1, 3], ms_grid_levels=[11, 21])
    assert s.hb_levels == ((8, 5), (12, 7)) and s.mm_M_levels == (1, 3) and s.ms_grid_levels == (11, 21)


def _readouts(pp, pm, lower=0.23, upper=(0.24, 0.24)):
    return {"partial": {"peak": pp, "lower": lower, "upper": upper[0]},
            "material": {"peak": pm, "lower": lower, "upper": upper[1]}}


def test_drop_summary_reads_both_laws_and_the_drop():
    out = damping.drop_summary(_readouts(2.0, 1.9, lower=float("nan")))
    assert out["drop"] == pytest.approx(5.0, rel=1e-12)
    assert out["peak_partial"] == 2.0 and out["peak_material"] == 1.9 and out["upper_material"] == 0.24
    assert np.isnan(out["lower_partial"]) and set(out) == {f"{q}_{law}" for q in damping.READOUTS
                                                           for law in damping.LAWS} | {"drop"}
    for bad in ({"partial": _readouts(2.0, 1.9)["partial"]}, _readouts(0.0, 1.9), _readouts(2.0, float("nan")),
                {"partial": {"peak": 2.0}, "material": {"peak": 1.9}}, [1.0]):
        with pytest.raises(ValueError, match="readouts"):
            damping.drop_summary(bad)


#: constructed read-outs per level: the paper's law converges (relative change < 1e-3) from level 2 to 3, the
#: material law only from 3 to 4
_PEAKS = {1: (1.0, 0.95), 2: (0.99, 0.94), 3: (0.9895, 0.936), 4: (0.98945, 0.9358), 5: (0.9894, 0.9357)}


def test_refine_drop_stops_where_both_laws_agree_and_records_the_drop_change_in_points():
    seen = []

    def compute(level):
        seen.append(level)
        return f"curves {level}", _readouts(*_PEAKS[level])

    ref = damping.refine_drop(compute, (1, 2, 3, 4, 5), 1e-3)
    assert ref.converged and ref.level == 4 and ref.levels == (1, 2, 3, 4) and seen == [1, 2, 3, 4]
    assert ref.value[0] == "curves 4"
    drop = [100 * (1 - pm / pp) for pp, pm in (_PEAKS[3], _PEAKS[4])]
    assert ref.summary["drop"] == pytest.approx(drop[1], rel=1e-12)
    assert ref.last_change["drop"] == pytest.approx(abs(drop[1] - drop[0]), rel=1e-9)     # points, not relative
    assert ref.last_change["peak_material"] == pytest.approx(1 - 0.9358 / 0.936, rel=1e-9)
    short = damping.refine_drop(compute, (1, 2), 1e-3)
    assert not short.converged and short.level == 2


def test_refine_drop_waits_for_the_folds_too():
    folds = {1: (0.24, 0.241), 2: (0.24, 0.2435), 3: (0.24, 0.2435)}      # material upper fold moves 1.0e-2, then 0
    ref = damping.refine_drop(lambda lv: (None, _readouts(1.0, 0.97, upper=folds[lv])), (1, 2, 3), 1e-3)
    assert ref.level == 3 and ref.last_change["upper_material"] == 0.0 and ref.last_change["drop"] == 0.0


@pytest.mark.parametrize("kw, name", [(dict(rtol=0.0), "rtol"), (dict(rtol=0.2), "rtol"), (dict(rtol="1e-3"), "rtol"),
                                      (dict(compute=3), "compute"), (dict(levels=(1,)), "levels")])
def test_refine_drop_rejects_bad_inputs(kw, name):
    args = dict(compute=lambda lv: (None, _readouts(*_PEAKS[lv])), levels=(1, 2), rtol=1e-3) | kw
    with pytest.raises(ValueError, match=name):
        damping.refine_drop(**args)


@pytest.mark.parametrize("words, key", [(("agrees", "agrees"), "agrees"), (("agrees", "differs"), "differs"),
                                        (("undecided", "differs"), "differs"), (("agrees", "undecided"), "open"),
                                        (("agrees partly", "agrees"), "open"), (("undecided", "undecided"), "open")])
def test_resonance_verdict_needs_both_forcings_to_agree(words, key):
    assert damping.resonance_verdict(*words) == damping.RESONANCE_SENTENCES[key]


def test_resonance_verdict_rejects_other_words():
    with pytest.raises(ValueError, match="word_other"):
        damping.resonance_verdict("agrees", "reproduced")
