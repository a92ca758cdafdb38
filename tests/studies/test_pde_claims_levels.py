"""The spreads over the truncation levels and the convergence read-outs of beltvib.studies.pde_claims (the chapter "The
paper judged by the PDE"), on constructed inputs: a number's range over the levels, the content of a state per
harmonic and mode, the monotone sequences, the like-for-like guard, and the references' table."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from beltvib.numerics.readout import Peak
from beltvib.studies import pde_claims
from beltvib.studies.pde_verdicts import content_decay, harmonic_content, level_spread, monotone, reduction_spread

NAN = float("nan")


def test_level_spread_is_the_range_over_the_levels_plus_what_the_other_inputs_add():
    assert level_spread([0.70, 0.80, NAN, 0.72]) == pytest.approx(0.10)
    assert level_spread([0.70, 0.80], 0.05) == pytest.approx(0.15)
    assert level_spread([0.70, NAN]) == float("inf")                  # one level with a value: never refined
    assert level_spread([0.70, 0.80], float("inf")) == float("inf")   # an input never refined
    with pytest.raises(ValueError, match="extra"):
        level_spread([0.70, 0.80], -0.01)


def test_reduction_spread_is_infinite_where_the_damped_maximum_was_never_refined():
    assert reduction_spread([61.0, 69.0], float("inf")) == float("inf")
    assert reduction_spread([61.0, 69.0], 0.01) == pytest.approx(8.0 + 0.39)


def _state(content):
    """Coefficients (2H + 1, N) whose amplitude of mode n in harmonic h is content[h - 1][n - 1], split 3:4 between
    the cosine and the sine (a 3-4-5 triangle)."""
    A = np.asarray(content, float)
    X = np.zeros((2 * A.shape[0] + 1, A.shape[1]))
    X[1::2], X[2::2] = 0.6 * A, -0.8 * A
    X[0] = 7.0                                                   # the mean holds no harmonic content
    return X


def test_harmonic_content_per_harmonic_and_mode():
    A = [[2.0, 0.1, 0.0], [0.0, 0.0, 0.0], [0.0, 0.3, 0.5]]
    np.testing.assert_allclose(harmonic_content(_state(A)), A, atol=1e-15)
    with pytest.raises(ValueError, match="coefficients"):
        harmonic_content(np.zeros((4, 3)))                       # not 2H + 1 rows
    with pytest.raises(ValueError, match="coefficients"):
        harmonic_content(np.full((3, 2), np.nan))


def test_content_decay_over_harmonics_and_over_modes():
    X = _state([[2.0, 0.1, 0.0], [0.0, 0.0, 0.0], [0.0, 0.3, 0.5]])
    np.testing.assert_allclose(content_decay(X), [1.0, 0.0, 0.25])           # per harmonic: the largest mode
    np.testing.assert_allclose(content_decay(X, over="mode"), [1.0, 0.15, 0.25])
    with pytest.raises(ValueError, match="over"):
        content_decay(X, over="level")
    with pytest.raises(ValueError, match="fundamental"):
        content_decay(_state([[0.0, 1.0], [0.0, 0.5]]))


def test_monotone_sequences_over_the_levels():
    assert monotone([0.04538, 0.04427, 0.04009, NAN]) == -1      # falls (a level without a state skipped)
    assert monotone([0.0364, 0.0390]) == 1
    assert monotone([0.03, 0.03]) == 1                           # constant: never falls
    assert monotone([0.04055, 0.03640, 0.03899]) == 0            # falls, then rises: no side bounded
    with pytest.raises(ValueError, match="values"):
        monotone([0.03, NAN])


def _ref(levels, alphas):
    return SimpleNamespace(levels=tuple(levels), summaries=tuple({"alpha": a} for a in alphas))


def test_a_refinement_is_compared_only_where_it_holds_its_level_curves_maximum():
    levels, pk = [(12, 7), (16, 9)], Peak(0.0454, 0.4, 1, 10, True, False)
    assert pde_claims.holds_level_peak(_ref(levels, [0.04540, 0.0443]), pk, (12, 7), (0.26, 0.4), 1e-3)
    # another branch at the level curve's own level: its levels say nothing of this maximum
    assert not pde_claims.holds_level_peak(_ref(levels, [0.0337, 0.0296]), pk, (12, 7), (0.26, 0.4), 1e-3)
    # the maximum below the refined span
    low = Peak(0.0454, 0.2, 1, 10, False, False)
    assert not pde_claims.holds_level_peak(_ref(levels, [0.04540, 0.0443]), low, (12, 7), (0.26, 0.4), 1e-3)
    # the level curve's level not among the refined ones: nothing to check it against
    assert pde_claims.holds_level_peak(_ref([(16, 9), (20, 11)], [0.0443, 0.0401]), pk, (12, 7), (0.26, 0.4), 1e-3)
    with pytest.raises(ValueError, match="tol"):
        pde_claims.holds_level_peak(_ref(levels, [0.0454, 0.0443]), pk, (12, 7), (0.26, 0.4), 0.0)


def test_references_table_says_monotone_and_range():
    levels = [(12, 7), (16, 9), (20, 11)]
    refs = {(400.0, "derived"): _ref(levels, [0.050, 0.045, 0.040]),
            (400.0, "printed"): _ref(levels, [0.050, 0.040, 0.045]),
            ("qs", "derived"): _ref(levels, [0.050, NAN, NAN])}
    res = pde_claims.PaperByThePDE({}, {}, {}, {}, {}, {}, [], [], [], {}, {}, {}, {}, {"paper_Ee": 400.0}, refs=refs)
    lines = pde_claims.references_table(res).splitlines()
    assert lines[2] == "| $E_e$ = 400, derived | 0.05000 | 0.04500 | 0.04000 | falls | 25.0 |"
    assert lines[3].endswith("| no | 25.0 |")
    assert lines[4] == "| quasi-static, $E_e$ = 400, derived | 0.05000 | - | - | - | - |"


def _content_result(with_damped=True):
    h = np.arange(1, 18)
    conv = {"level": (32, 17), "forcing": "derived", "gamma_lo": 0.3, "gamma_max": 0.4, "gamma_d": 0.241,
            "u_end": np.where(h % 2, 0.02, 0.0), "u_lo": np.where(h % 2, 0.01, 0.0),
            "u_end_mode": np.full(32, 0.02), "u_lo_mode": np.full(32, 0.01)}
    if with_damped:
        conv |= {"d": np.where(h % 2, h ** -3.5, 0.0), "d_mode": np.arange(1, 33) ** -3.0}
    return pde_claims.PaperByThePDE({}, {}, {}, {}, {}, {}, [], [], [], {}, {}, {}, {},
                                    {"paper_Ee": 400.0, "Ev_all": [0.0, 25.0, 50.0]}, convergence=conv)


def test_content_figure_draws_what_its_caption_names(tmp_path):
    from beltvib.figures import pde as figures
    from beltvib.io.plotting import caption_style_problems, read_drawn_styles

    cap = figures.content_figure(_content_result(), tmp_path / "c.png")
    drawn = read_drawn_styles(tmp_path / "c.png")
    assert {"solid", "dashed"} <= set(drawn) and caption_style_problems(cap, drawn) == []
    assert "N = 32, H = 17" in cap
    with pytest.raises(ValueError, match="result"):
        figures.content_figure(_content_result(with_damped=False), tmp_path / "d.png")
