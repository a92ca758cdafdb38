"""beltvib.studies.validation: the DNS-vs-multiple-scales comparisons of the validation_dns chapter."""
import numpy as np
import pytest

from beltvib import BeltParameters, response
from beltvib.solvers.simulate import ShootingOptions, SweepResult
from beltvib.studies.validation import (comparison_row, failed_near_jumps, match_folds, largest_stable_state,
                                        relative_difference, shape_residual, steady_harmonic, fold_speeds,
                                        format_bracket, markdown_table, matched_ratio, multiple_scales_values,
                                        speed_grid, stable_peak, sweep_jump, sweep_pair, sweep_peak)

P = BeltParameters.paper(400.0, 25.0)


def fake_sweep(gamma, amp, converged=None, direction="up", params=P):
    gamma, amp = np.asarray(gamma, float), np.asarray(amp, float)
    n = gamma.size
    conv = np.ones(n, bool) if converged is None else np.asarray(converged, bool)
    z = np.zeros(n)
    return SweepResult(gamma=gamma, midspan_amplitude=amp, max_amplitude=amp, converged=conv, stable=conv,
                       floquet_max=z, residual=z, window_change=z, midspan_harmonics=np.zeros((n, 8)),
                       modal_amplitude=np.zeros((n, 2)), states=np.zeros((n, 4)), newton_iterations=z,
                       direction=direction, params=params, n_modes=2, model="full", viscous="derived", h_omega=1.0)


@pytest.fixture(scope="module")
def curve():
    return response(P, np.linspace(0.1, 0.4, 601))


def test_speed_grid_includes_both_ends_and_rounds():
    g = speed_grid(0.1, 0.4, 0.01)
    assert g.size == 31 and g[0] == 0.1 and g[-1] == 0.4
    assert np.all(g == np.round(g, 6))
    assert np.allclose(np.diff(g), 0.01)
    assert speed_grid(0.22, 0.26, 0.0025).size == 17


@pytest.mark.parametrize("lo, hi, step, name", [(0.3, 0.2, 0.01, "lo/hi"), (0.0, 0.2, 0.01, "lo/hi"),
                                                (0.1, 1.2, 0.01, "lo/hi"), (0.1, 0.2, 0.0, "step"),
                                                (0.1, 0.2, -0.01, "step")])
def test_speed_grid_rejects(lo, hi, step, name):
    with pytest.raises(ValueError, match=name):
        speed_grid(lo, hi, step)


def test_sweep_peak_skips_unconverged_states():
    r = fake_sweep([0.1, 0.2, 0.3, 0.4], [1.0, 5.0, 9.0, 2.0], converged=[True, True, False, True])
    assert sweep_peak(r) == (5.0, 0.2)
    with pytest.raises(ValueError, match="result"):
        sweep_peak(fake_sweep([0.1, 0.2], [1.0, 2.0], converged=[False, False]))
    with pytest.raises(ValueError, match="result"):
        sweep_peak(np.zeros(3))


def test_sweep_jump_picks_the_largest_jump_of_its_kind():
    up = fake_sweep([0.20, 0.21, 0.22, 0.23, 0.24, 0.25], [1.0, 3.0, 6.0, 10.0, 0.5, 0.4])
    j = sweep_jump(up, "down")
    assert j == (0.23, 0.24, 10.0, 0.5)
    assert sweep_jump(up, "up") == (0.20, 0.21, 1.0, 3.0)          # 1 -> 3 (3 > 2); 3 -> 6 is not > 2
    assert sweep_jump(fake_sweep([0.1, 0.2], [1.0, 1.5]), "down") is None
    with pytest.raises(ValueError, match="kind"):
        sweep_jump(up, "sideways")


def test_format_bracket_low_speed_first():
    assert format_bracket((0.2425, 0.24, 1.0, 0.1)) == "0.2400-0.2425"
    assert format_bracket((0.24, 0.2425, 1.0, 0.1)) == "0.2400-0.2425"
    assert format_bracket(None) == "none"
    with pytest.raises(ValueError, match="jump"):
        format_bracket((float("nan"), 0.2))


def test_stable_peak_is_the_largest_stable_midspan_value(curve):
    a, g = stable_peak(curve)
    # midspan value of mode 1: alpha |psi_1(1/2)| = sqrt(2) alpha (eq. 64), independently of response_values
    alpha = np.where(curve.stable, curve.amplitude, np.nan)
    i = int(np.nanargmax(np.nanmax(alpha, axis=1)))
    # located between the grid speeds: at least the grid's largest, at a speed between its neighbours, and the
    # largest on a grid 2000 times finer there (an independent route)
    assert a >= np.sqrt(2.0) * np.nanmax(alpha[i]) and curve.gamma[i - 1] < g < curve.gamma[i + 1]
    fine = response(P, np.linspace(curve.gamma[i - 1], curve.gamma[i + 1], 4001))
    top = np.nanmax(np.where(fine.stable, fine.amplitude, np.nan))
    assert a == pytest.approx(np.sqrt(2.0) * top, rel=1e-9)
    assert stable_peak(curve, "alpha")[0] == pytest.approx(top, rel=1e-9)
    with pytest.raises(ValueError, match="quantity"):
        stable_peak(curve, "energy")


def test_fold_speeds_bracket_the_three_root_band(curve):
    lo, hi = fold_speeds(curve)
    assert 0.1 < lo < hi < 0.4
    n_roots = np.sum(np.isfinite(curve.amplitude), axis=1)
    inside = (curve.gamma > lo + 1e-3) & (curve.gamma < hi - 1e-3)
    outside = (curve.gamma < lo - 1e-3) | (curve.gamma > hi + 1e-3)
    assert np.all(n_roots[inside] == 3) and np.all(n_roots[outside] == 1)
    lin = response(BeltParameters.paper(0.0), np.linspace(0.1, 0.4, 61))    # linear: one root, no fold
    assert all(np.isnan(fold_speeds(lin)))
    with pytest.raises(ValueError, match="curve"):
        fold_speeds([0.1, 0.2])


def test_matched_ratio_against_the_nearest_stable_root():
    r = fake_sweep([0.1, 0.2, 0.3], [1.0, 4.0, 2.0])
    values = np.array([[2.0, np.nan, np.nan], [1.0, 3.0, 5.0], [1.0, 1.5, 2.5]])
    stable = np.array([[True, False, False], [True, False, True], [False, False, False]])
    out = matched_ratio(r, values, stable)
    assert out[0] == pytest.approx(0.5)
    assert out[1] == pytest.approx(4.0 / 5.0)          # 5 is nearer in log than 1; 3 is unstable
    assert np.isnan(out[2])                            # no stable root
    with pytest.raises(ValueError, match="values/stable"):
        matched_ratio(r, values[:2], stable[:2])


def test_comparison_row_measures_a_known_error(curve):
    # a "DNS" that is the multiple-scales upper stable branch times 1.1: every error is +10 %
    # on the curve's speeds and the speed of its located peak, so that the "DNS" peak is 1.1 times the located one
    g = np.sort(np.append(curve.gamma, stable_peak(curve)[1]))
    vals, stable = multiple_scales_values(P, g)
    top = np.nanmax(np.where(stable, vals, np.nan), axis=1)
    up = fake_sweep(g, 1.1 * top)
    row = comparison_row("test", P, {"up": up}, curve, off_resonance_gammas=[0.15, 0.3])
    assert row["peak error"] == pytest.approx(0.1, rel=1e-9)
    assert row["error at 0.15"] == pytest.approx(0.1, rel=1e-9)
    assert row["error at 0.30"] == pytest.approx(0.1, rel=1e-9)
    assert row["DNS jump up (down sweep)"] is None                     # not swept
    jd = row["DNS jump down (up sweep)"]                               # a bracket of numbers (lo, hi), not text
    assert len(jd) == 2 and all(isinstance(g, float) for g in jd) and (jd[0] <= jd[1] or np.isnan(jd[0]))
    lo, hi = fold_speeds(curve)
    assert (row["MS lower fold"], row["MS upper fold"]) == (lo, hi)
    assert row["MS at gamma"] == row["at gamma"]
    with pytest.raises(ValueError, match="sweeps"):
        comparison_row("test", P, {"down": up}, curve)
    with pytest.raises(ValueError, match="off_resonance_gammas"):
        comparison_row("test", P, {"up": up}, curve, off_resonance_gammas=[1.5])


def test_comparison_row_unvisited_speed_is_nan(curve):
    up = fake_sweep([0.2, 0.25, 0.3], [1e-3, 1e-2, 1e-3])
    row = comparison_row("test", P, {"up": up}, curve, off_resonance_gammas=[0.3, 0.35])
    assert np.isfinite(row["error at 0.30"]) and np.isnan(row["error at 0.35"])


def test_failed_near_jumps_counts_only_those_next_to_a_jump():
    r = fake_sweep([0.20, 0.21, 0.22, 0.23, 0.30], [1.0, 10.0, 0.5, 0.4, 0.3],
                   converged=[True, True, True, False, False])
    # jumps: 1 -> 10 (up), 10 -> 0.5 (down); 0.23 is next to them, 0.30 is not
    assert failed_near_jumps([r], 0.02) == 1
    assert failed_near_jumps([r], 0.2) == 2
    with pytest.raises(ValueError, match="margin"):
        failed_near_jumps([r], 0.0)


def test_markdown_table():
    md = markdown_table([{"E_v": 25.0, "err": 0.1234, "case": "a", "x": float("nan")}],
                        {"E_v": "{:g}", "err": "{:+.1%}"})
    head, rule, line = md.splitlines()
    assert head.count("|") == 5 and rule == "|---|---|---|---|"
    assert line == "| 25 | +12.3% | a | n/a |"
    # a "|" in a header or a cell would split it: escaped in text, \\vert in math; indices as Unicode
    md = markdown_table([{"|c_1(MS) - c_1| / |c_1|": 0.5, "case": "$|A_k|$ at |x|"}], {})
    head, rule, line = md.splitlines()
    assert head == r"| \|c₁(MS) - c₁\| / \|c₁\| | case |", head
    assert line == r"| 0.5 | $\vert A_k\vert $ at \|x\| |", line
    with pytest.raises(ValueError, match="rows"):
        markdown_table([])


def test_sweep_pair_runs_each_direction_and_checks_them():
    g = [0.15, 0.16]
    out = sweep_pair(P, g, n_modes=2, refine=0, options=ShootingOptions(h_omega=1.0))
    assert list(out) == ["up", "down"]
    assert out["up"].direction == "up" and out["down"].direction == "down"
    assert np.array_equal(out["up"].gamma, g) and np.array_equal(out["down"].gamma, g[::-1])
    assert list(sweep_pair(P, g, directions=("up",), n_modes=2, refine=0)) == ["up"]
    for bad in ("up", (), ("up", "up"), ("left",)):
        with pytest.raises(ValueError, match="directions"):
            sweep_pair(P, g, directions=bad, n_modes=2)


def test_match_folds_pairs_nearest_first_and_returns_the_rest():
    matched, rest = match_folds([0.22, 0.25], [0.2505, 0.2189, 0.30, 0.221])
    assert matched == [0.221, 0.2505]           # 0.221 is nearer 0.22 than 0.2189
    assert rest == [0.2189, 0.30]
    matched, rest = match_folds([0.22, 0.25, 0.3], [0.24])
    assert matched[1] == 0.24 and np.isnan(matched[0]) and np.isnan(matched[2]) and rest == []
    assert match_folds([], [0.2]) == ([], [0.2])
    with pytest.raises(ValueError, match="candidates"):
        match_folds([0.2], [1.5])


def test_largest_stable_state_is_the_top_stable_root(curve):
    lo, hi = fold_speeds(curve)
    i = int(np.argmin(np.abs(curve.gamma - 0.5 * (lo + hi))))     # three roots: the middle one is unstable
    a, th = largest_stable_state(P, float(curve.gamma[i]))
    amp = np.where(curve.stable[i], curve.amplitude[i], np.nan)
    j = int(np.nanargmax(amp))
    assert a == pytest.approx(curve.amplitude[i, j], rel=1e-12) and th == pytest.approx(curve.phase[i, j], rel=1e-12)
    assert np.sum(np.isfinite(curve.amplitude[i])) == 3 and a == pytest.approx(np.nanmax(curve.amplitude[i]))
    with pytest.raises(ValueError, match="gamma"):
        largest_stable_state(P, [0.2, 0.3])


def test_shape_residual_ignores_amplitude_and_phase():
    x = np.linspace(0, 1, 51)
    ref = np.sin(np.pi * x)
    assert shape_residual(ref, (2.0 - 3.0j) * ref) == pytest.approx(0.0, abs=1e-14)
    r = shape_residual(ref, np.sin(3 * np.pi * x))       # orthogonal: nothing of ref is explained
    assert r == pytest.approx(1.0, rel=1e-9)
    with pytest.raises(ValueError, match="ref/trial"):
        shape_residual(ref, ref[:10])
    with pytest.raises(ValueError, match="ref/trial"):
        shape_residual(ref, 0 * ref)


def test_relative_difference():
    assert relative_difference([1.0, 2.1], [1.0, 2.0]) == pytest.approx(0.05)
    assert relative_difference([1.0, 2.0], [1.0, 2.0]) == 0.0
    with pytest.raises(ValueError, match="b"):
        relative_difference([1.0], [0.0])


def test_steady_harmonic_recovers_the_amplitude_of_a_known_orbit():
    # a stand-in steady state: v = 2 Re(c e^{i Omega tau}) phi_1(xi) + 0.1 cos(3 Omega tau) phi_2(xi)
    from types import SimpleNamespace
    from beltvib.solvers.galerkin import sine_basis

    class Model:
        Omega = 3.0
        def displacement(self, q, xi):
            return q @ sine_basis(2, xi).T

    tau = np.arange(64) * 2 * np.pi / Model.Omega / 64
    c = 0.2 - 0.1j
    q = np.column_stack([2 * np.real(c * np.exp(1j * Model.Omega * tau)), 0.1 * np.cos(3 * Model.Omega * tau)])
    ss = SimpleNamespace(model=Model(), q=q, tau=tau)
    xi = np.linspace(0, 1, 11)
    assert np.allclose(steady_harmonic(ss, 1, xi), c * sine_basis(2, xi)[:, 0])
    assert np.allclose(steady_harmonic(ss, 3, xi), 0.05 * sine_basis(2, xi)[:, 1])
    assert np.allclose(steady_harmonic(ss, 2, xi), 0.0)
    with pytest.raises(ValueError, match="xi"):
        steady_harmonic(ss, 1, [0.5, 1.5])
    with pytest.raises(ValueError, match="state"):
        steady_harmonic(np.zeros(2), 1, xi)


def test_located_sweep_peak_between_grid_speeds():
    """The DNS peak at its speed: between the sweep's speeds, above the grid's largest state, and nearer to the peak
    of a sweep ten times finer than the grid's largest state is (a read-out at a grid speed fails this)."""
    from beltvib.solvers.simulate import sweep
    from beltvib.studies.validation import located_sweep_peak

    p = BeltParameters(Ee=400.0, Ev=25.0)
    kw = dict(n_modes=4, options=ShootingOptions(h_omega=1.0), refine=0)
    coarse = sweep(p, np.round(np.arange(0.225, 0.2451, 0.004), 6), **kw)
    fine = sweep(p, np.round(np.arange(0.225, 0.2451, 0.0004), 6), **kw)
    a_grid, g_grid = sweep_peak(coarse)
    a_fine, g_fine = sweep_peak(fine)
    a, g, n = located_sweep_peak(coarse)
    assert n > 0 and a >= a_grid and abs(g - g_grid) > 1e-4
    assert abs(a / a_fine - 1) < 0.2 * abs(a_grid / a_fine - 1)
    assert abs(g - g_fine) < 5e-4
    row = comparison_row("test", p, {"up": coarse}, response(p, np.linspace(0.2, 0.26, 601)), locate_peak=True)
    assert row["DNS peak"] == pytest.approx(a) and row["DNS peak on the grid"] == a_grid
    with pytest.raises(ValueError, match="xatol"):
        located_sweep_peak(coarse, xatol=0.5)
    with pytest.raises(ValueError, match="locate_peak"):
        comparison_row("test", p, {"up": coarse}, response(p, np.linspace(0.2, 0.26, 61)), locate_peak="yes")


def test_stable_peak_refuses_a_curve_without_stable_states(curve):
    import dataclasses

    with pytest.raises(ValueError, match="^curve = "):
        stable_peak(dataclasses.replace(curve, stable=np.zeros_like(np.asarray(curve.stable))))
