"""beltvib.io.plotting: branch tracing, fold detection, line styles, captions, deterministic files, no import side
effects."""
from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass

import numpy as np
import pytest

from beltvib import BeltParameters, response
from beltvib.io.plotting import caption, describe_parameters, plot_response, save_figure
from beltvib.numerics.readout import response_branches as branches
from beltvib.numerics.readout import response_folds as folds
from beltvib.numerics.readout import response_values


@dataclass
class _Curve:   # a hand-made curve with a known fold between gamma = 0.2 and 0.3
    gamma: np.ndarray
    amplitude: np.ndarray
    stable: np.ndarray
    k: int = 1


def _s_curve():
    nan = np.nan
    gamma = np.array([0.0, 0.1, 0.2, 0.3, 0.4])
    amp = np.array([[1.0, nan, nan], [2.0, nan, nan], [3.0, nan, nan], [0.5, 3.2, 3.5], [0.4, 3.6, 4.0]])
    stable = np.array([[1, 0, 0], [1, 0, 0], [1, 0, 0], [1, 0, 1], [1, 0, 1]], dtype=bool)
    return _Curve(gamma, amp, stable)


def test_import_has_no_side_effects():
    # MPLBACKEND fixed, so that reading rcParams does not itself resolve the backend through pyplot
    code = ("import sys, matplotlib; before = dict(matplotlib.rcParams); import beltvib, beltvib.io.plotting; "
            "assert 'matplotlib.pyplot' not in sys.modules; assert dict(matplotlib.rcParams) == before; print('ok')")
    env = {**os.environ, "MPLBACKEND": "Agg"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    assert out.stdout.strip() == "ok"


def test_branches_follow_the_outer_roots_through_a_fold():
    brs = branches(_s_curve())
    # the single root below the fold continues into the upper branch, not the middle one
    upper = [b for b in brs if b.gamma[0] == 0.0][0]
    np.testing.assert_array_equal(upper.value, [1.0, 2.0, 3.0, 3.5, 4.0])
    middle = [b for b in brs if b.gamma[0] == 0.3 and not b.stable.any()][0]
    np.testing.assert_array_equal(middle.value, [3.2, 3.6])
    assert sum(b.gamma.size for b in brs) == np.isfinite(_s_curve().amplitude).sum()


def test_fold_jump_goes_from_the_vanishing_branch_to_the_survivor():
    (f,) = folds(_s_curve())
    assert f.gamma == 0.3 and f.from_value == 0.5 and f.to_value == 3.5 and f.middle_value == 3.2


def test_stable_solid_unstable_dashed_on_a_real_curve():
    curve = response(BeltParameters(Ee=400.0, Ev=25.0), np.linspace(0.1, 0.4, 121))
    fig = plot_response(curve, label="Ev = 25")
    ax = fig.axes[0]
    solid = [ln for ln in ax.get_lines() if ln.get_linestyle() == "-" and ln.get_xdata().size > 0]
    dashed = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--" and ln.get_xdata().size > 1]
    assert solid and dashed
    unstable = curve.amplitude[~curve.stable & np.isfinite(curve.amplitude)]
    dashed_y = np.concatenate([ln.get_ydata() for ln in dashed])
    assert set(np.round(unstable, 15)) <= set(np.round(dashed_y, 15))
    assert len(folds(curve)) == 2   # damping: a jump up and a jump down
    assert len(ax.texts) == 2       # one arrow annotation per fold
    assert ax.get_legend().get_texts()[0].get_text() == "Ev = 25"


def test_quantity_scales_alpha_by_the_mode_shape():
    curve = response(BeltParameters(Ee=400.0), [0.2])
    a = response_values(curve, "alpha")
    np.testing.assert_allclose(response_values(curve, "peak"), np.sqrt(2) * a, rtol=1e-6)
    np.testing.assert_allclose(response_values(curve, "midspan"), np.sqrt(2) * a, rtol=1e-12)


@pytest.mark.parametrize("k", [2, 3])
def test_quantity_scales_alpha_by_the_mode_shape_of_mode_k(k):
    """|psi_k| = sqrt(2) |sin(k pi xi)|: the peak factor is sqrt(2) for every k (at xi = 1 / 2k), the midspan
    factor sqrt(2) |sin(k pi / 2)| is 0 for k = 2 (a node) and sqrt(2) for k = 3."""
    curve = response(BeltParameters(Ee=400.0), [0.35, 0.4], k=k)
    a = response_values(curve, "alpha")
    assert np.isfinite(a[:, 0]).all() and curve.k == k
    np.testing.assert_allclose(response_values(curve, "peak"), np.sqrt(2) * a, rtol=1e-6)
    midspan = np.sqrt(2) * abs(np.sin(k * np.pi / 2))
    np.testing.assert_allclose(response_values(curve, "midspan"), midspan * a, rtol=1e-12, atol=1e-15 * np.nanmax(a))
    # the factor of the mode actually plotted: mode 1's factors would be sqrt(2) at midspan
    assert (k == 2) == bool(np.all(response_values(curve, "midspan")[:, 0] < 1e-12 * a[:, 0]))


@pytest.mark.parametrize("suffix", [".png", ".svg"])
def test_saving_is_deterministic(tmp_path, suffix):
    curve = response(BeltParameters(Ee=400.0), np.linspace(0.1, 0.4, 31))
    paths = []
    for i in range(2):
        fig = plot_response(curve, label="x")
        paths.append(save_figure(fig, tmp_path / f"f{i}{suffix}"))
    data = [open(p, "rb").read() for p in paths]
    assert data[0] == data[1]
    if suffix == ".png":
        assert b"Software" not in data[0] and b"matplotlib" not in data[0].lower()
    else:
        assert b"<dc:date>" not in data[0]


def test_caption_lists_every_parameter():
    p = BeltParameters(Ee=400.0, Ev=25.0, e1=0.00083, r1=0.0733, forcing_convention="printed")
    text = caption("Fig. 4", p, np.linspace(0.1, 0.4, 301), legend=True, k=1, model="full")
    for piece in ("Eₑ = 400", "Eᵥ = 25", "e₁ = 0.00083", "r₁ = 0.0733", "'printed'", "γ in [0.1, 0.4] (301 points)",
                  "k = 1", "model = full", "Solid: stable, dashed: unstable"):
        assert piece in text, piece
    # by default the key is the figure's (line_style_key), not the caption's
    assert "Solid" not in caption("Fig. 4", p, k=1)
    assert "_" not in text   # plain text for a caption: no TeX subscripts a reader would see raw
    assert describe_parameters() == ""
    assert describe_parameters(Ev_values="0, 25") == "Eᵥ = 0, 25"


def test_caption_without_line_legend_for_a_figure_without_branches():
    text = caption("Bar chart", None, None, legend=False, k=1)
    assert text == "Bar chart. Parameters: k = 1." and "Solid" not in text
    with pytest.raises(ValueError, match="legend"):
        caption("x", legend="no")


def test_a_row_of_three_panels_is_stacked_and_fonts_fit_the_page_width(tmp_path):
    from beltvib.io.plotting import MIN_TEXT_PX, PAGE_WIDTH_PX, STACK_COLUMNS, new_figure

    fig, axes = new_figure(1, STACK_COLUMNS, figsize=(12.0, 3.6))
    assert axes.shape == (STACK_COLUMNS,)
    assert fig.get_figwidth() == pytest.approx(6.4) and fig.get_figheight() == pytest.approx(3.4 * STACK_COLUMNS)
    tops = [a.get_position().y0 for a in axes]
    assert tops == sorted(tops, reverse=True)          # one above the other
    fig2, axes2 = new_figure(1, 2, figsize=(9.0, 3.6))   # two panels stay side by side
    assert axes2.shape == (2,) and fig2.get_figwidth() == pytest.approx(9.0)
    axes2[0].plot([0, 1], [0, 1], label="a")
    axes2[0].legend(fontsize=5)
    save_figure(fig2, tmp_path / "two.png")
    floor = MIN_TEXT_PX * 9.0 * 72 / PAGE_WIDTH_PX
    sizes = [t.get_fontsize() for t in axes2[0].get_legend().get_texts()]
    assert sizes and min(sizes) == pytest.approx(floor)
    assert min(t.get_fontsize() for t in axes2[0].get_xticklabels() if t.get_text()) >= floor - 1e-9
    with pytest.raises(ValueError, match="ncols"):
        new_figure(1, 0)


@pytest.mark.parametrize("call, name", [
    (lambda c: plot_response(c, quantity="energy"), "quantity"),
    (lambda c: plot_response(c, linestyle=":"), "linestyle"),
    (lambda c: plot_response(c, label=3), "label"),
    (lambda c: plot_response(object()), "curve"),
    (lambda c: caption(1), "text"),
    (lambda c: describe_parameters(params={"Ee": 1}), "params"),
    (lambda c: save_figure(plot_response(c), "x.jpg"), "suffix"),
])
def test_invalid_input_names_the_parameter(call, name):
    curve = response(BeltParameters(Ee=400.0), [0.2, 0.3])
    with pytest.raises(ValueError, match=name):
        call(curve)


def test_plot_hb_curve_solid_stable_dashed_unstable_and_folds():
    from beltvib.solvers.harmonic_balance import continuation
    from beltvib.io.plotting import plot_hb_curve

    curve = continuation(BeltParameters(Ee=400.0, Ev=25.0), (0.2, 0.26), n_modes=3, harmonics=1)
    fig = plot_hb_curve(curve)
    ax = fig.axes[0]
    styles = [line.get_linestyle() for line in ax.lines]
    assert styles.count("-") >= 2 and styles.count("--") >= 1
    markers = [line for line in ax.lines if line.get_marker() == "o"]
    assert len(markers) == 1 and np.allclose(markers[0].get_xdata(), curve.folds)
    with pytest.raises(ValueError, match="quantity"):
        plot_hb_curve(curve, quantity="alpha")


def test_segments_share_end_points_and_count_exactly():
    """Runs of constant stability: stable, unstable, stable; each run ends on the first point of the next."""
    from beltvib.io.plotting import stability_segments
    from beltvib.numerics.readout import RootBranch as Branch

    g = np.linspace(0.0, 1.0, 9)
    st = np.array([1, 1, 1, 0, 0, 0, 1, 1, 1], dtype=bool)
    runs = stability_segments(Branch(gamma=g, value=g**2, stable=st))
    assert [r[2] for r in runs] == [True, False, True]
    assert [r[0].size for r in runs] == [4, 4, 3]
    assert sum(r[0].size for r in runs) == g.size + len(runs) - 1
    for a, b in zip(runs, runs[1:]):
        assert a[0][-1] == b[0][0] and a[1][-1] == b[1][0]
    (one,) = stability_segments(Branch(gamma=g[:3], value=g[:3], stable=st[:3]))
    np.testing.assert_array_equal(one[0], g[:3])


def test_plain_symbols_replaces_whole_names_only():
    from beltvib.io.plotting import plain_symbols
    assert plain_symbols("E_e = 400, E_v = 25, gamma in [0.1, 0.4], h_omega = 1") == \
        "Eₑ = 400, Eᵥ = 25, γ in [0.1, 0.4], h ωₘₐₓ = 1"
    assert plain_symbols("gammas E_value omega_1 Omega") == "gammas E_value ω₁ Ω"
    # indices as Unicode sub- and superscripts; one without a Unicode form is left as it is
    assert plain_symbols("|mu| < 0.05 omega_k, gamma_max, m_2k^v, |c_1|, v_1, psi_3k") == \
        "|μ| < 0.05 ωₖ, γₘₐₓ, m₂ₖᵛ, |c₁|, v₁, ψ₃ₖ"
    assert plain_symbols("x_b gamma_shape n_gamma_ms a^2") == "x_b gamma_shape n_gamma_ms a²"
    # math is MathJax's: left as it is
    assert plain_symbols(r"gamma, $\gamma_k$ and $|A_k|$, E_v") == r"γ, $\gamma_k$ and $|A_k|$, Eᵥ"
    with pytest.raises(ValueError, match="text"):
        plain_symbols(3)


def _key_texts(fig):
    from beltvib.io.plotting import line_style_key
    leg = line_style_key(fig)
    return None if leg is None else [t.get_text() for t in leg.get_texts()]


def test_the_line_style_key_is_in_the_figure_and_lists_only_what_it_shows(tmp_path):
    """Solid / dashed / dotted in the figure's own key, for the styles drawn: a figure read alone keeps its key."""
    from beltvib.io.plotting import new_figure

    damped = response(BeltParameters(Ee=400.0, Ev=25.0), np.linspace(0.1, 0.4, 121))
    fig = plot_response(damped, label="Ev = 25")
    assert _key_texts(fig) == ["stable", "unstable", "jump at a fold"]
    save_figure(fig, tmp_path / "a.png")
    assert len(fig.legends) == 1          # save_figure adds the key once, however often it is called
    # no jumps drawn: no jump entry; a range below the resonance (one stable state): the stable entry alone
    assert _key_texts(plot_response(damped, label="x", jumps=False)) == ["stable", "unstable"]
    below = response(BeltParameters(Ee=400.0, Ev=25.0), np.linspace(0.1, 0.15, 11))
    assert _key_texts(plot_response(below, label="x")) == ["stable"]
    # a figure without response branches (a bar chart, a detuning plot) gets no key
    fig2, ax2 = new_figure()
    ax2.plot([0, 1], [0, 1], "--", label="a dashed line of another meaning")
    assert _key_texts(fig2) is None
    save_figure(fig2, tmp_path / "b.png")
    assert fig2.legends == []
    fig3 = plot_response(damped, label="x")
    save_figure(fig3, tmp_path / "c.png", key=False)
    assert fig3.legends == []
    with pytest.raises(ValueError, match="key"):
        save_figure(fig3, tmp_path / "c.png", key="yes")


def test_reference_line_has_a_legend_entry():
    from beltvib.io.plotting import new_figure, reference_line

    fig, ax = new_figure()
    ax.plot([0, 1], [30, 60], label="computed")
    line = reference_line(ax, 40.3, "the paper's value")
    assert line.get_ydata()[0] == 40.3 and line.get_linestyle() == "-."
    vline = reference_line(ax, 0.25, "resonance", axis="x", color="C1")
    assert vline.get_xdata()[0] == 0.25
    assert [t.get_text() for t in ax.legend().get_texts()] == ["computed", "the paper's value", "resonance"]
    for kwargs, name in (({"axis": "z"}, "axis"), ({"label": ""}, "label"), ({"value": float("nan")}, "value")):
        args = {"value": 1.0, "label": "x", **kwargs}
        with pytest.raises(ValueError, match=name):
            reference_line(ax, **args)


def test_png_at_200_dpi_and_one_symbol_for_the_displacement(tmp_path):
    from PIL import Image

    from beltvib.io.plotting import DPI, MIDSPAN_LABEL, PEAK_LABEL, SPEED_LABEL

    curve = response(BeltParameters(Ee=400.0), np.linspace(0.1, 0.4, 31))
    fig = plot_response(curve, label="x", quantity="midspan")
    path = save_figure(fig, tmp_path / "f.png")
    with Image.open(path) as im:
        assert DPI >= 200 and im.size[0] == round(fig.get_figwidth() * DPI)
    ax = fig.axes[0]
    assert ax.get_xlabel() == SPEED_LABEL == r"transport speed $\gamma$"
    assert "$w$" in ax.get_ylabel() and "v(" not in ax.get_ylabel() and "|v|" not in ax.get_ylabel()
    assert "w(" in MIDSPAN_LABEL and "|w|" in PEAK_LABEL
    assert "$w$" in plot_response(curve, quantity="peak").axes[0].get_ylabel()


def test_a_png_records_what_it_draws_and_a_caption_is_checked_against_it(tmp_path):
    """Issue 22.9: a caption may name only styles its figure draws; the record travels with the PNG."""
    from beltvib.io.plotting import (LINE_STYLE_LEGEND, caption_style_problems, drawn_styles, new_figure,
                                     read_drawn_styles, reference_line)

    damped = response(BeltParameters(Ee=400.0, Ev=25.0), np.linspace(0.1, 0.4, 121))
    fig = plot_response(damped, label="Ev = 25")
    reference_line(fig.axes[0], 0.01, "the paper's value")
    fig.axes[0].axvspan(0.2, 0.25, color="0.9")
    drawn = drawn_styles(fig)
    assert {"solid", "dashed", "dotted", "dash-dotted", "shaded", "stable", "unstable", "jump", "reference"} \
        == set(drawn)
    path = save_figure(fig, tmp_path / "a.png")
    assert read_drawn_styles(path) == drawn
    assert caption_style_problems(LINE_STYLE_LEGEND + " Dash-dotted: the paper's value; shaded: resonant.", drawn) == []
    # a caption naming what the figure does not draw fails, one problem per style
    wrong = caption_style_problems("Open circles: folds; red triangles: DNS; hatched: unresolved.", drawn)
    assert len(wrong) == 3 and "'circles'" in wrong[0] and "'triangles'" in wrong[1] and "'hatched'" in wrong[2]
    # a detuning plot (markers and a solid line): the stability key would be a caption key for nothing drawn
    fig2, ax2 = new_figure()
    ax2.semilogy([1, 3, 5], [1e-3, 1e-2, 1e-1], "o-", label="N = 8")
    ax2.plot([], [], "--", label="a legend proxy is not drawn")
    assert drawn_styles(fig2) == ("circles", "solid")
    assert [p.split("'")[1] for p in caption_style_problems(LINE_STYLE_LEGEND, drawn_styles(fig2))] == \
        ["dotted", "dashed"]
    assert "dash-dotted" not in " ".join(caption_style_problems("dashed and dotted", ("dash-dotted",)))
    assert read_drawn_styles(save_figure(fig2, tmp_path / "b.png", key=False)) == ("circles", "solid")
    for call, name in ((lambda: caption_style_problems(3, ()), "text"), (lambda: caption_style_problems("x", "solid"),
                       "drawn"), (lambda: drawn_styles(object()), "fig"),
                       (lambda: read_drawn_styles(tmp_path / "none.png"), "path")):
        with pytest.raises(ValueError, match=name):
            call()
