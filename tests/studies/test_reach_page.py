"""The reach page's study functions (beltvib.studies.reach: slope_study, reach_table, slope_words, scaled_params) and
its figure (beltvib.figures.reach): validation, constructed verdicts, and one cheap slope study."""
import numpy as np
import pytest

from beltvib import BeltParameters
from beltvib.figures import reach as reach_figures
from beltvib.studies import reach, reference


def test_slope_words_constructed():
    assert reach.slope_words([0.65, 0.69], 2 / 3, 0.15) == ("agrees", "none differs")
    assert reach.slope_words([1.32, 1.68], 4 / 3, 0.15) == ("agrees at some detunings, differs at others",
                                                             "where it differs, larger: the error falls faster")
    assert reach.slope_words([1.0, 1.3], 4 / 3, 0.15)[1].startswith("where it differs, smaller")
    assert reach.slope_words([0.2], 2 / 3, 0.15) == ("differs", "where it differs, smaller in some fits: the error "
                                                                "falls slower than the order claims")


def test_scaled_params_scales_the_eccentricity_only():
    p = reach.scaled_params(400.0, 25.0, "printed", 0.25)
    assert p.e1 == BeltParameters.E1_PAPER * 0.25 and p.r1 == BeltParameters.R1_PAPER
    assert p.forcing_convention == "printed" and (p.Ee, p.Ev) == (400.0, 25.0)


@pytest.mark.parametrize("call, name", [
    (lambda: reach.slope_words([], 2 / 3, 0.1), "slopes"),
    (lambda: reach.slope_words([np.nan], 2 / 3, 0.1), "slopes"),
    (lambda: reach.slope_words([0.6], 2 / 3, 1.5), "tol"),
    (lambda: reach.scaled_params(400.0, 25.0, "derived", 0.0), "scale"),
    (lambda: reach.SlopeSettings(conventions=("derived",)), "conventions"),
    (lambda: reach.SlopeSettings(Ev=0.0), "Ev"),
    (lambda: reach.SlopeSettings(scales=(0.25, 1.0)), "scales"),
    (lambda: reach.SlopeSettings(scales=(1.0,)), "scales"),
    (lambda: reach.SlopeSettings(slope_tol=2.0), "slope_tol"),
    (lambda: reach.SlopeSettings(deltas=(3.0,)), "delta"),
    (lambda: reach.slope_study({"Ee": 400.0}), "settings"),
    (lambda: reach.reach_table(cases=((400.0, 25.0, "none"),)), "forcing_convention"),
    (lambda: reach.reach_table(scales=(0.0,)), "reach_scales"),
    (lambda: reach.reach_table(order2_scales=(20.0,)), "order2_scales"),
    (lambda: reach.reach_table(n_gamma=0), "n_gamma"),
    (lambda: reach_figures.slopes_figure("study"), "study"),
])
def test_validation_names_parameter_value_and_range(call, name):
    with pytest.raises(ValueError) as e:
        call()
    msg = str(e.value)
    assert msg.startswith(name + " ") and "allowed" in msg


@pytest.fixture(scope="module")
def cheap_study():
    return reach.slope_study(reach.SlopeSettings(deltas=(-0.1,), scales=(1.0, 0.25), hb_levels=((24, 9), (32, 11)),
                                                M_levels=(2, 3)))


def test_cheap_slope_study_and_figure(tmp_path, cheap_study):
    st = cheap_study
    assert set(st.points) == {(c, -0.1, s) for c in ("derived", "printed") for s in (1.0, 0.25)} | \
        {(c, 0.0, "cancel") for c in ("derived", "printed")}
    assert len(st.rows) == 4 and len(st.cancel_rows) == 2
    # the glued word is the verdict on the fitted exponents
    o1 = [f.slope for (c, d, q), f in st.fits.items() if q == "order1"]
    assert st.glue["reach_slope_o1_word"] == reach.slope_words(o1, 2 / 3, 0.15)[0]
    assert st.glue["reach_slope_o1_lo"] == min(o1) and st.glue["reach_slope_o1_hi"] == max(o1)
    assert st.glue["reach_n_points"] == 4 and st.glue["reach_hidden_of"] == 2
    assert all(k in st.tables for k in ("reach_points_table", "reach_points_errors", "reach_cancel_table"))
    path, text = reach_figures.slopes_figure(st, tmp_path / "slopes.png")
    assert (tmp_path / "slopes.png").stat().st_size > 1000 and "Eₑ = 400" in text


# ------------------------------------------------------------------------- the reach table over all cases
def test_upward_until_failure_stops_after_the_first_failure_from_below():
    calls = []

    def judge(s):
        calls.append(s)
        return s <= 0.25, f"row {s:g}"

    done = reach.upward_until_failure([1.0, 0.0625, 0.25, 4.0], judge)
    # from the smallest up, the first failure (s = 1) judged, the larger scale (4) never computed
    assert calls == [0.0625, 0.25, 1.0] and list(done) == calls
    assert done[1.0] == (False, "row 1") and done[0.25] == (True, "row 0.25")
    # the answer of the scales judged is that of all of them: the skipped scales cannot change it
    met = np.array([m for m, _ in done.values()])
    assert reach.largest_meeting(list(done), met) == reach.largest_meeting([1.0, 0.0625, 0.25, 4.0],
                                                                            np.array([False, True, True, True]))
    # a failure at the smallest scale: nothing else computed, the answer "not met"
    calls.clear()
    done = reach.upward_until_failure([1.0, 0.25, 0.0625], lambda s: (calls.append(s) or False, None))
    assert calls == [0.0625] and np.isnan(reach.largest_meeting(list(done), np.array([False])))


def test_hb_reference_resolution_is_the_last_change_with_folds_in_gamma():
    h = reference.HBReference(summary={"peak": 0.01, "lower": 0.2, "upper": 0.25}, levels=((8, 5), (12, 7)),
                          last_change={"peak": 1e-3, "lower": 2e-4, "upper": 4e-4}, converged=True, n_folds=2,
                          local=(False, False))
    r = h.resolution()
    assert r["peak"] == 1e-3                       # relative, as the goal's peak
    assert r["lower"] == pytest.approx(4e-5) and r["upper"] == pytest.approx(1e-4)   # relative x gamma


def test_hb_reference_local_levels_reproduce_the_whole_curves():
    # a cheap case (E_v = 50, small forcing): converged at (12, 7) by the package's rule; with whole = 1 the second
    # level is computed on windows only and must read the same peak and folds as the whole curve
    from beltvib.solvers import harmonic_balance as hb
    p = reach.scaled_params(400.0, 50.0, "derived", 0.25)
    span = (0.2146, 0.2411)
    h = reference.hb_reference(p, span, whole=1)
    assert h.local[0] is False and h.local[1] is True and h.converged
    full = hb.continuation(p, span, stability="none")
    assert h.levels == tuple(full.levels)
    from beltvib.studies import goal
    s = goal.summary(full)
    # the peak located between other continuation points: the same to far below the criterion (1e-3)
    assert h.summary["peak"] == pytest.approx(s["peak"], rel=1e-4)
    assert h.summary["lower"] == pytest.approx(s["lower"], abs=1e-6)
    assert h.summary["upper"] == pytest.approx(s["upper"], abs=1e-6)
    assert h.n_folds == 2


def test_local_half_width_is_the_factor_times_the_largest_move_within_bounds():
    from beltvib.studies import goal
    prev, last = [0.2250, 0.2220, 0.2260], [0.2249, 0.22199, 0.22597]      # the peak moved most: 1e-4
    assert reference.local_half_width(prev, last) == pytest.approx(reference.LOCAL_MOVE_FACTOR * 1e-4)
    assert reference.local_half_width(prev, last, factor=2.0) == pytest.approx(2e-4)
    # settled features: the floor; large moves: the package's window (the first local level's)
    assert reference.local_half_width(last, last) == reference.LOCAL_MIN_HALF_WIDTH
    assert reference.local_half_width([0.22, 0.21, 0.23], [0.23, 0.21, 0.23]) == goal.LOCAL_HALF_WIDTH
    # a missing feature (NaN) at either level: the widest
    assert reference.local_half_width([np.nan, 0.222, 0.226], last) == goal.LOCAL_HALF_WIDTH


def test_hb_reference_narrowed_windows_reproduce_the_whole_curves():
    # E_v = 50 at the smallest scale converges at (16, 9): with whole = 1 the third level's windows are narrowed
    # from the move between the first two, and read the peak and folds of the whole converged curve
    from beltvib.solvers import harmonic_balance as hb
    from beltvib.studies import goal
    p = reach.scaled_params(400.0, 50.0, "derived", 0.0625)
    span = (0.2113, 0.2368)
    h = reference.hb_reference(p, span, whole=1, predictor="euler")     # the whole curves' predictor: comparable
    full = hb.continuation(p, span, stability="none")
    assert h.levels == tuple(full.levels) and len(h.levels) >= 3 and h.converged and all(h.local[1:])
    assert np.isnan(h.half_widths[0]) and h.half_widths[1] == goal.LOCAL_HALF_WIDTH
    assert reference.LOCAL_MIN_HALF_WIDTH <= h.half_widths[2] < goal.LOCAL_HALF_WIDTH
    s = goal.summary(full)
    assert h.summary["peak"] == pytest.approx(s["peak"], rel=1e-4)
    assert h.summary["lower"] == pytest.approx(s["lower"], abs=1e-6)
    assert h.summary["upper"] == pytest.approx(s["upper"], abs=1e-6)
    assert h.last_change["peak"] == pytest.approx(full.last_change["peak"], rel=1e-2)
    # the default (quadratic) predictor on the windows: other continuation points, the same read-out to far below
    # the criterion (1e-3): the located peak within 1e-4 relative, its last change within 5e-5
    q = reference.hb_reference(p, span, whole=1)
    assert q.levels == h.levels and q.converged
    assert q.summary["peak"] == pytest.approx(h.summary["peak"], rel=1e-4)
    assert q.summary["lower"] == pytest.approx(h.summary["lower"], abs=1e-6)
    assert q.summary["upper"] == pytest.approx(h.summary["upper"], abs=1e-6)
    assert abs(q.last_change["peak"] - h.last_change["peak"]) < 5e-5


def test_reach_table_marks_a_reference_not_converged_and_decides_nothing_on_it(monkeypatch):
    # the levels run out before two agree (a tolerance no level meets): the table says so, and no verdict on the
    # numbers is stronger than "undecided"
    real = reach.hb_reference
    monkeypatch.setattr(reach, "hb_reference", lambda p, span: real(p, span, levels=((8, 5), (12, 7)), rtol=1e-9))
    t = reach.reach_table(cases=((400.0, 50.0, "derived"),), scales=(0.25, 0.0625), order2_scales=(0.0625,),
                          down_scales=(), order2_M=1)
    row = t.rows[0]
    assert row["HB (N, H)"] == "(12, 7) not converged" and len(t.rows) == 1        # stopped at the smallest scale
    assert row["order 1 goal"] == "undecided" and row["order 2 goal"] == "undecided"
    assert "order 1 undecided at s = 0.0625; order 2 (M = 1) undecided at s = 0.0625" in t.glue["reach_best"]
    assert t.glue["reach_summary"].endswith("order 2 (M = 1) in none; undecided at every computed scale in "
                                            "400/50 (derived)")
    assert "undecided at the smallest scale in 400/50 (derived)" in t.glue["reach_summary"]
    assert t.glue["reach_o1_never"] == 0 and t.glue["reach_hb_converged"].startswith("0 of 1 references converged")


@pytest.mark.parametrize("call, name", [
    (lambda: reach.upward_until_failure([1.0, 1.0], lambda s: (True, None)), "scales"),
    (lambda: reach.upward_until_failure([1.0, -0.5], lambda s: (True, None)), "scales"),
    (lambda: reach.upward_until_failure([1.0], "judge"), "judge"),
    (lambda: reach.upward_until_failure([1.0], lambda s: (1, None)), "judge(1.0)"),
    (lambda: reach.downward_until_met([0.5, 0.5], lambda s: (True, None)), "scales"),
    (lambda: reach.downward_until_met([0.5], None), "judge"),
    (lambda: reach.downward_until_met([0.5], lambda s: ("yes", None)), "judge(0.5)"),
    (lambda: reach.reach_table(scales=(1.0, 0.0625), down_scales=(0.0625,)), "down_scales"),
    (lambda: reach.reach_table(down_scales=(0.01, -0.001)), "down_scales"),
    (lambda: reach.reach_table(down_scales=(0.01, 0.01)), "down_scales"),
    (lambda: reach.reach_table(slope_tol=0.0), "slope_tol"),
    (lambda: reach.reach_table(order2_M=(2, 1)), "order2_M"),
    (lambda: reach.reach_table(order2_M=(3,)), "order2_M"),
    (lambda: reach.reach_table(order2_M=(1, 2.5)), "order2_M"),
    (lambda: reach.reach_table(order2_M=(1, 99)), "order2_M"),
    (lambda: reference.hb_reference(BeltParameters.paper(400.0, 25.0), (0.2, 0.3), predictor="cubic"), "predictor"),
    (lambda: reach.slope_words([0.6], 2 / 3, 0.1, among=""), "among"),
    (lambda: reach.law_check([], 0.0, {}, {}, {}, 0.01, 0.15), "s0"),
    (lambda: reach.law_check([], 0.0625, {}, {}, {}, 0.0, 0.15), "limit"),
    (lambda: reach.law_check([], 0.0625, {}, {}, {}, 0.01, 1.5), "tol"),
    (lambda: reach.law_check([], 0.0625, [], {}, {}, 0.01, 0.15), "below"),
    (lambda: reach.law_check([(1.0, 1.0, "derived")], 0.0625, {(1.0, 1.0, "derived"): [0.01]}, {}, {}, 0.01, 0.15),
     "cases"),
    (lambda: reference.hb_reference(BeltParameters.paper(400.0, 25.0), (0.3, 0.2)), "gamma_span"),
    (lambda: reference.hb_reference(BeltParameters.paper(400.0, 25.0), (0.2, 0.3), levels=((8, 5),)), "levels"),
    (lambda: reference.hb_reference(BeltParameters.paper(400.0, 25.0), (0.2, 0.3), rtol=0.5), "rtol"),
    (lambda: reference.hb_reference(BeltParameters.paper(400.0, 25.0), (0.2, 0.3), whole=0), "whole"),
    (lambda: reference.hb_reference(BeltParameters.paper(400.0, 25.0), (0.2, 0.3), half_width=0.5), "half_width"),
    (lambda: reference.local_half_width([0.2, 0.2, 0.2], [0.2, 0.2, 0.2], factor=1.0), "factor"),
    (lambda: reference.local_half_width([0.2, 0.2, 0.2], [0.2, 0.2, 0.2], minimum=0.05, maximum=0.01), "minimum"),
    (lambda: reference.local_half_width([0.2, 0.2, 0.2], [0.2, 0.2, 0.2], maximum=0.5), "maximum"),
    (lambda: reference.local_half_width([0.2, 0.2], [0.2, 0.2, 0.2]), "previous"),
    (lambda: reference.local_half_width([0.2, 0.2, 0.2], "x"), "last"),
])
def test_reach_table_helpers_validate(call, name):
    with pytest.raises(ValueError) as e:
        call()
    msg = str(e.value)
    assert msg.startswith(name + " ") and "allowed" in msg


@pytest.fixture(scope="module")
def cheap_table():
    # one cheap case (E_v = 50 meets the goal at both small scales), order 2 converged in M over M <= 4: about 9 s
    return reach.reach_table(cases=((400.0, 50.0, "derived"),), scales=(0.25, 0.0625), order2_scales=(0.0625,),
                             order2_M=(1, 2, 3, 4))


def test_cheap_reach_table_rows_and_answer(cheap_table):
    t = cheap_table
    assert [r["s"] for r in t.rows] == ["0.0625", "0.25"]          # from the smallest scale up
    met1 = [r["order 1 goal"] == "met" for r in t.rows]
    b1, b2 = t.best[400.0, 50.0, "derived"]
    # the glued answer is the largest scale from which down every computed one meets (not the largest that meets)
    assert b1 == reach.largest_meeting([0.0625, 0.25], np.array(met1))
    met2 = [r["order 2 goal"] == "met" for r in t.rows]
    # order 2 goes up from its scale while it meets: computed at 0.25 exactly when it met at 0.0625
    assert (t.rows[1]["order 2 goal"] != "not computed") == met2[0]
    assert b2 == reach.largest_meeting([0.0625, 0.25][:1 + met2[0]], np.array(met2[:1 + met2[0]]))
    assert t.glue["reach_o2_up_n"] == int(met2[0]) and t.glue["reach_o2_M"] == "M refined up to 4"
    # M converged over the levels given: the level reached is in the row, with how many converged
    assert t.rows[0]["order 2 M"].split()[0] in ("2", "3", "4")
    n2 = 1 + met2[0]
    assert t.glue["reach_o2_M_needed"].startswith(f"order 2 converged in M at ") and f"of {n2} case-scales" in \
        t.glue["reach_o2_M_needed"]
    e1 = [float(r["order 1 peak"].rstrip("%")) for r in t.rows[:n2]]
    e2 = [float(r["order 2 peak"].rstrip("%")) for r in t.rows[:n2]]
    closer = sum(abs(b) < abs(a) for a, b in zip(e1, e2))
    assert t.glue["reach_o2_closer_n"] == closer and t.glue["reach_o2_vs_o1"].endswith(f"at {closer} of {n2}")
    assert t.glue["reach_n_cases"] == 1 and t.glue["reach_skipped_n"] == (0 if all(met1) else 1 - met1[0])
    assert t.glue["reach_o1_never"] == (0 if met1[0] else 1)
    assert "Eₑ = 400, Eᵥ = 50 (derived): order 1 " in t.glue["reach_best"]
    # the report's summary names the case under its answer, stated as what the computed scales make it: s = 0.25
    # is the largest computed, so a meeting there is a lower bound, not a bracket
    assert (("from s = 0.25 down in 400/50 (derived) (nothing larger computed)" in t.glue["reach_summary"])
            == (b1 == 0.25))
    a2 = reach.answer_text(b2, [(float(r["s"]), r["order 2 goal"]) for r in t.rows if r["order 2 goal"] !=
                                "not computed"]) if np.isfinite(b2) else None
    assert (f"order 2 (M refined up to 4) in 400/50 (derived) ({a2})" in t.glue["reach_summary"]) \
        == bool(np.isfinite(b2))
    assert b2 != 0.25 or a2 == "s ≥ 0.25 (nothing larger computed)"


def test_every_reach_key_of_the_book_is_glued(cheap_study, cheap_table):
    """Every reach key the page and the report read is one the run glues (a renamed or dropped key fails here, not
    only in the -W build)."""
    import pathlib
    import re
    st = cheap_study
    glued = set(st.glue) | set(st.tables) | set(cheap_table.glue) | set(cheap_table.tables) | {
        "reach_slopes_fig", "reach_slopes_caption", "reach_time", "reach_slope_time", "reach_reach_time"}
    root = pathlib.Path(__file__).resolve().parents[2]
    page = (root / "notebooks" / "reach.md").read_text()
    used = set(re.findall(r"\{glue(?::[a-z]+)?\}`(reach_[A-Za-z0-9_]+)", page))
    used |= set(re.findall(r"```\{glue:(?:md|figure)\} (reach_[A-Za-z0-9_]+)", page))
    for other in sorted((root / "book").glob("*.md")) + sorted((root / "notebooks").glob("*.md")):
        used |= set(re.findall(r"/book/generated/reach\.ipynb::(reach_[A-Za-z0-9_]+)", other.read_text()))
    assert used and used - glued == set()


def test_crossing_scale_is_the_power_law_carried_from_the_scale():
    s = reach.crossing_scale(0.0625, -0.03, 0.01, reach.ORDER_SLOPES[1])
    assert s == pytest.approx(0.0625 * (0.01 / 0.03) ** 1.5, rel=1e-14)
    # the error falls like s^(2/3): at the estimate it is the limit
    assert 0.03 * (s / 0.0625) ** (2 / 3) == pytest.approx(0.01, rel=1e-12)
    assert reach.crossing_scale(0.0625, 0.005, 0.01, 2 / 3) > 0.0625     # already within: a larger scale
    for bad, name in (((0.0, 0.02, 0.01, 2 / 3), "scale"), ((0.0625, 0.0, 0.01, 2 / 3), "error"),
                      ((0.0625, 0.02, 0.0, 2 / 3), "limit"), ((0.0625, 0.02, 0.01, 0.0), "slope")):
        with pytest.raises(ValueError, match=name):
            reach.crossing_scale(*bad)


def test_downward_until_met_stops_at_the_first_meeting_from_above():
    calls = []

    def judge(s):
        calls.append(s)
        return s <= 0.01, f"row {s:g}"

    done = reach.downward_until_met([0.001, 0.0156, 0.004, 0.03], judge)
    # from the largest down, the first that meets (0.004) judged, the smaller one (0.001) never computed
    assert calls == [0.03, 0.0156, 0.004] and list(done) == [0.004, 0.0156, 0.03]     # returned ascending
    assert done[0.004] == (True, "row 0.004") and done[0.03][0] is False
    # the answer of the scales judged: the first meeting one, every computed one above it failing
    assert reach.largest_meeting(list(done), np.array([m for m, _ in done.values()])) == 0.004
    # none meets: every scale judged, the answer NaN
    calls.clear()
    done = reach.downward_until_met([0.01, 0.001], lambda s: (calls.append(s) or False, None))
    assert calls == [0.01, 0.001] and np.isnan(reach.largest_meeting(list(done), np.array([False, False])))


def test_slope_words_names_what_the_fits_are_taken_at():
    assert reach.slope_words([0.52, 0.61], 2 / 3, 0.1, among="scales")[0] == "agrees at some scales, differs at others"
    assert reach.slope_words([0.52, 0.61], 2 / 3, 0.1)[0] == "agrees at some detunings, differs at others"


def test_law_check_places_the_estimate_against_the_computed_crossing():
    """The s^(2/3) law carried from s0 against the computed scales: its estimate above the computed crossing (the
    law promises a reach the computation does not confirm), within the bracket, or below it."""
    s0, lim = 0.0625, 0.01
    c_above, c_within, c_below = (800.0, 25.0, "printed"), (400.0, 25.0, "printed"), (1.0, 1.0, "derived")
    peak1 = {c_above + (s0,): -0.024, c_above + (1 / 64,): -0.011, c_above + (1 / 256,): -0.005,   # est 0.0168
             c_within + (s0,): -0.0112, c_within + (1 / 64,): -0.0055,                               # est 0.053
             c_below + (s0,): -0.04, c_below + (1 / 64,): -0.009}                                    # est 0.0078
    best = {c_above: (1 / 256, np.nan), c_within: (1 / 64, np.nan), c_below: (1 / 64, np.nan),
            (5.0, 5.0, "printed"): (s0, np.nan)}                       # met at s0: not descended, not checked
    below = {c_above: [1 / 64, 1 / 256], c_within: [1 / 64], c_below: [1 / 64], (5.0, 5.0, "printed"): []}
    G = reach.law_check(list(best), s0, below, peak1, best, lim, 0.15)
    assert (G["reach_law_n"], G["reach_law_above_n"], G["reach_law_within_n"], G["reach_law_below_n"]) == (3, 1, 1, 1)
    assert "in 1 of 3 cases (800/25 (printed))" in G["reach_law_text"]
    # the exponents between successive computed scales and the computed over predicted errors
    p = [np.log(0.024 / 0.011) / np.log(4), np.log(0.011 / 0.005) / np.log(4), np.log(0.0112 / 0.0055) / np.log(4),
         np.log(0.04 / 0.009) / np.log(4)]
    assert G["reach_law_slope_lo"] == pytest.approx(min(p)) and G["reach_law_slope_hi"] == pytest.approx(max(p))
    assert G["reach_law_slope_word"] == reach.slope_words(p, 2 / 3, 0.15, "scales")[0]
    r = [0.011 / (0.024 * 4 ** (-2 / 3)), 0.005 / (0.024 * 16 ** (-2 / 3)), 0.0055 / (0.0112 * 4 ** (-2 / 3)),
         0.009 / (0.04 * 4 ** (-2 / 3))]
    assert G["reach_law_ratio_lo"] == pytest.approx(min(r)) and G["reach_law_ratio_hi"] == pytest.approx(max(r))
    # nothing descended: nothing tested, said so
    G0 = reach.law_check([(5.0, 5.0, "printed")], s0, below, peak1, best, lim, 0.15)
    assert G0["reach_law_n"] == 0 and G0["reach_law_text"] == "no case was computed below s = 0.0625"
    assert G0["reach_law_slope_word"] == "not tested" and np.isnan(G0["reach_law_ratio_lo"])


@pytest.fixture(scope="module")
def failing_table():
    # 400/25 printed fails order 1's peak at s = 0.0625 in the book's run (folds within the goal) and meets at 1/64
    return reach.reach_table(cases=((400.0, 25.0, "printed"),), scales=(0.0625,), order2_scales=(0.0625,),
                             down_scales=(0.015625, 0.00390625), order2_M=1)


def test_a_case_failing_at_its_smallest_scale_gets_its_smaller_scales_computed(failing_table):
    t = failing_table
    assert [r["s"] for r in t.rows] == ["0.015625", "0.0625"]       # 1/256 not computed: 1/64 meets
    assert t.rows[1]["order 1 goal"] == "not met" and t.rows[0]["order 1 goal"] == "met"
    assert t.rows[0]["HB (N, H)"] != "" and "not converged" not in t.rows[0]["HB (N, H)"]   # its own reference
    assert t.best[400.0, 25.0, "printed"][0] == 0.015625
    # met at 1/64, computed and not met at 1/16: a bracket
    assert "Eₑ = 400, Eᵥ = 25 (printed): order 1 s in [0.015625, 0.0625);" in t.glue["reach_best"]
    # order 2 fails at 0.0625 (the book's run), so it is computed on order 1's descent, against the same reference
    assert t.rows[1]["order 2 goal"] == "not met" and t.rows[0]["order 2 goal"] in ("met", "not met")
    assert t.rows[0]["order 2 peak"] != "not computed" and t.glue["reach_o2_down_n"] == 1
    b2 = t.best[400.0, 25.0, "printed"][1]
    cell = ("s in [0.015625, 0.0625)" if t.rows[0]["order 2 goal"] == "met"
            else "not met at any computed scale (s = 0.0625, 0.015625)")
    assert (b2 == 0.015625) == (t.rows[0]["order 2 goal"] == "met")
    assert f"| 400 | 25 | printed | s in [0.015625, 0.0625) | {cell} |" in t.tables["reach_best_table"]
    assert "from s = 0.015625 down in 400/25 (printed)" in t.glue["reach_summary"]
    assert t.glue["reach_down_n"] == 1 and t.glue["reach_down_computed_n"] == 1
    # computed, so not extrapolated; the law carried from 0.0625 tested against the computed 1/64
    assert t.glue["reach_o1_estimate_n"] == 0 and t.glue["reach_o1_estimate"] == "none"
    assert t.glue["reach_o1_estimate_text"].startswith("nowhere")
    e0, e1 = (float(r["order 1 peak"].rstrip("%")) / 100 for r in (t.rows[1], t.rows[0]))
    assert t.glue["reach_law_n"] == 1
    assert t.glue["reach_law_ratio_lo"] == pytest.approx(abs(e1) / (abs(e0) * 4 ** (-2 / 3)), rel=2e-2)
    assert t.glue["reach_law_slope_lo"] == pytest.approx(np.log(e0 / e1) / np.log(4), abs=2e-2)


def test_an_estimate_only_where_nothing_smaller_is_computed():
    # the same case without the descent: not met down to the smallest computed scale, the law carried from there
    t = reach.reach_table(cases=((400.0, 25.0, "printed"),), scales=(0.0625,), order2_scales=(1.0,), down_scales=(),
                          order2_M=1)
    row = t.rows[0]
    assert len(t.rows) == 1 and row["order 1 goal"] == "not met" and t.glue["reach_o1_estimate_n"] == 1
    err = float(row["order 1 peak"].rstrip("%")) / 100
    assert t.glue["reach_o1_est_lo"] == t.glue["reach_o1_est_hi"] == pytest.approx(
        reach.crossing_scale(0.0625, err, 0.01, 2 / 3), rel=1e-2)   # the row rounds the error to 0.01 %
    assert t.glue["reach_o1_est_lo"] < 0.0625
    assert "400/25 (printed) from s = 0.0625: s ≈" in t.glue["reach_o1_estimate"]
    assert "not met at any computed scale (down to s = 0.0625: peak" in t.glue["reach_best"]
    assert t.glue["reach_law_n"] == 0 and t.glue["reach_o1_estimate_text"].startswith("in 1 case not met")


def test_a_case_meeting_at_its_smallest_scale_gets_no_smaller_scale(cheap_table):
    # 400/50 derived meets at s = 0.0625 in the book's run: the descent (default 1/64, 1/256) computes nothing
    assert cheap_table.rows[0]["s"] == "0.0625" and cheap_table.rows[0]["order 1 goal"] == "met"
    assert min(float(r["s"]) for r in cheap_table.rows) == 0.0625
    assert cheap_table.glue["reach_down_n"] == 0 and cheap_table.glue["reach_law_n"] == 0


def test_no_estimate_where_order_1_meets(cheap_table):
    met_smallest = cheap_table.rows[0]["order 1 goal"] == "met"
    assert (cheap_table.glue["reach_o1_estimate"] == "none") == met_smallest


def test_with_truncation_widens_the_resolution_by_the_last_change_in_M():
    from beltvib.studies import goal

    res = {"peak": 1e-4, "lower": 2e-5, "upper": np.inf}
    sm = {"peak": 0.007, "lower": 0.2, "upper": 0.25}
    out = reach.with_truncation(res, {"peak": 3e-3, "lower": 1e-4, "upper": 2e-4}, sm)
    assert out["peak"] == pytest.approx(1e-4 + 3e-3) and out["lower"] == pytest.approx(2e-5 + 0.2 * 1e-4)
    assert out["upper"] == np.inf
    assert reach.with_truncation(res, {"peak": np.nan}, sm)["lower"] == np.inf      # unknown change: unknown
    # a peak error 0.8 % is met against a 1e-4 resolution, undecided once the theory moved 0.3 % with M
    d = {"peak": 0.008, "lower": 0.0, "upper": 0.0}
    tight = {"peak": 1e-4, "lower": 1e-5, "upper": 1e-5}
    assert goal.goal_verdict(d, tight).word == "met"
    assert goal.goal_verdict(d, reach.with_truncation(tight, {"peak": 3e-3, "lower": 0.0, "upper": 0.0}, sm)).word \
        == "undecided"


@pytest.mark.parametrize("call", [
    lambda: reach.with_truncation({"peak": -1.0, "lower": 0.0, "upper": 0.0}, {}, {"peak": 1, "lower": 1, "upper": 1}),
    lambda: reach.with_truncation({"peak": 0.0}, {}, {"peak": 1, "lower": 1, "upper": 1}),
    lambda: reach.with_truncation({"peak": 0.0, "lower": 0.0, "upper": 0.0}, {}, {"peak": 1}),
])
def test_with_truncation_validates(call):
    with pytest.raises(ValueError, match="allowed"):
        call()


def test_the_descent_follows_order_1_even_where_order_2_meets():
    # 400/25 printed: order 1 fails at s = 0.0625 (the book's run) while order 2 with M <= 4 may meet there; the
    # descent is order 1's (its largest meeting scale), order 2 is computed on it only while it has not met
    t = reach.reach_table(cases=((400.0, 25.0, "printed"),), scales=(0.0625,), order2_scales=(0.0625,),
                          down_scales=(0.015625,), order2_M=(1, 2, 3, 4))
    assert [r["s"] for r in t.rows] == ["0.015625", "0.0625"] and t.rows[1]["order 1 goal"] == "not met"
    met2 = t.rows[1]["order 2 goal"] == "met"
    assert (t.rows[0]["order 2 goal"] == "not computed") == met2
    assert t.rows[0]["order 1 goal"] == "met" and t.best[400.0, 25.0, "printed"][0] == 0.015625


def test_reach_verdict_allows_for_the_theorys_own_last_change_in_M(monkeypatch):
    # order 1 (M converged) whose last change in M were 20 % of the peak: no verdict on its numbers is stronger than
    # "undecided", however well HB is converged (a verdict read against the reference's resolution alone meets here)
    import dataclasses

    from beltvib.theory import multimode

    real, real_next = multimode.continuation, reach.next_in_M
    calls = []

    def wide(params, span, M=1, **kw):
        c = real(params, span, M=M, **kw)
        return dataclasses.replace(c, last_change={"peak": 0.2, "lower": 0.0, "upper": 0.0}) if M is None else c

    def wide_next(curve, run, M):           # every refinement in M is as wide: refining cannot decide
        calls.append(M)
        return dataclasses.replace(real_next(curve, run, M), last_change={"peak": 0.2, "lower": 0.0, "upper": 0.0})

    monkeypatch.setattr(multimode, "continuation", wide)
    monkeypatch.setattr(reach, "next_in_M", wide_next)
    t = reach.reach_table(cases=((400.0, 50.0, "derived"),), scales=(0.0625,), order2_scales=(0.0625,),
                          down_scales=(), order2_M=1)
    row = t.rows[0]
    assert abs(float(row["order 1 peak"].rstrip("%"))) < 1.0          # within the goal's 1 % on its numbers
    assert row["order 1 goal"] == "undecided" and t.glue["reach_o1_last_max"] == 0.2
    # refined by DECIDE_EXTRA_LEVELS further levels of M, one at a time, then (M's cap reached) HB by DECIDE_HB_EXTRA
    # further levels, and still open: the page says so, with the caps
    L = int(row["order 1 M"].split()[0])
    assert calls == [L - 1, L] and reach.DECIDE_EXTRA_LEVELS == 2 and reach.DECIDE_HB_EXTRA == 2
    assert "(past " in row["HB (N, H)"]
    assert t.glue["reach_refined_text"].startswith("1 verdict left open") and "0 decided, 1 still undecided" in \
        t.glue["reach_refined_text"]
    assert t.glue["reach_undecided_text"].startswith("order 1 at 400/50 (derived) s = 0.0625: peak ")
    assert t.glue["reach_undecided_text"].endswith("(at the caps: 2 further HB and 2 further M levels)")


def test_reach_refines_M_where_the_theorys_truncation_alone_leaves_the_verdict_open(monkeypatch):
    # the rule's last change in M made 20 % of the peak; one level further it is the real one: decided there
    import dataclasses

    from beltvib.theory import multimode

    real = multimode.continuation

    def wide(params, span, M=1, **kw):
        c = real(params, span, M=M, **kw)
        return dataclasses.replace(c, last_change={"peak": 0.2, "lower": 0.0, "upper": 0.0}) if M is None else c

    plain = reach.reach_table(cases=((400.0, 50.0, "derived"),), scales=(0.0625,), order2_scales=(0.0625,),
                              down_scales=(), order2_M=1).rows[0]
    monkeypatch.setattr(multimode, "continuation", wide)
    t = reach.reach_table(cases=((400.0, 50.0, "derived"),), scales=(0.0625,), order2_scales=(0.0625,),
                          down_scales=(), order2_M=1)
    row = t.rows[0]
    assert row["order 1 goal"] == plain["order 1 goal"] == "met"
    assert int(row["order 1 M"].split()[0]) == int(plain["order 1 M"].split()[0]) + 1   # one level beyond
    assert row["HB (N, H)"] == plain["HB (N, H)"]           # the truncation's part was the larger: HB not refined
    assert "1 decided, 0 still undecided" in t.glue["reach_refined_text"]


def test_reach_summary_names_an_undecided_next_scale_above_the_answer(monkeypatch):
    # order 1 meets at s = 1/16; at s = 1/4 its last change in M is made 20 % of the peak: the answer stays 1/16,
    # and the summary says that the next scale up is undecided, not failed
    import dataclasses

    from beltvib import BeltParameters
    from beltvib.theory import multimode

    real = multimode.continuation

    def wide(params, span, M=1, **kw):
        c = real(params, span, M=M, **kw)
        if not isinstance(M, int) and params.e1 > 0.1 * BeltParameters.E1_PAPER:
            return dataclasses.replace(c, last_change={"peak": 0.2, "lower": 0.0, "upper": 0.0})
        return c

    real_next = reach.next_in_M

    def wide_next(curve, run, M):           # refining in M cannot decide (called at s = 1/4 only: 1/16 is decided)
        return dataclasses.replace(real_next(curve, run, M), last_change={"peak": 0.2, "lower": 0.0, "upper": 0.0})

    monkeypatch.setattr(multimode, "continuation", wide)
    monkeypatch.setattr(reach, "next_in_M", wide_next)
    t = reach.reach_table(cases=((400.0, 50.0, "derived"),), scales=(0.25, 0.0625), order2_scales=(0.0625,),
                          down_scales=(), order2_M=1)
    assert [r["order 1 goal"] for r in t.rows] == ["met", "undecided"]
    assert t.best[400.0, 50.0, "derived"][0] == 0.0625
    assert "undecided at the next scale up in 400/50 (derived) at s = 0.25 (Eₑ/Eᵥ" in t.glue["reach_summary"]
    assert "order 1 s ≥ 0.0625 (undecided at s = 0.25)" in t.glue["reach_best"]       # a lower bound only
