"""The order-2 table's layout (its feedback terms over all equations at once, the weights of v_1 shared by the flows
of one truncation, the first-order flow's last speed derivative kept) moves numbers, not arithmetic: the public
results (table_coefficients, a whole order-2 curve) equal, bit for bit, those of the straightforward block-by-block
evaluation it replaced (the reference below, put in the place of the layout's feedback and weights for the
comparison)."""
from types import SimpleNamespace

import numpy as np
import pytest

from beltvib import BeltParameters
from beltvib.model.modes import omega
from beltvib.theory import multimode as mm
from beltvib.theory.bvp import modal_factors


def feedback_by_blocks(flow, o, st, D, unit, coef):
    """The feedback terms equation by equation and block by block: K of the equation as three products, its columns
    swapped for sign -1, each block's rows of K and fields of v_1 gathered, one ``np.add.at`` per block."""
    W, g = o.Omega, o.g
    mat = flow.kelvin == "material"
    h = np.r_[flow.h1[st.ih3], 1]
    n = o.p.shape[0] // 2
    swap = np.r_[n:2 * n, 0:n]
    for j, blocks in enumerate(st.blocks):
        if not blocks:
            continue
        alpha, beta = unit[0] * o.pwR[j], unit[1] * o.pwR[j]
        Kpos = (alpha @ o.p.T, beta @ o.p.T, beta @ o.q.T if mat else None)
        K = {1: Kpos, -1: tuple(None if k_ is None else k_[:, swap] for k_ in Kpos)}
        for sign, t, pairs, mu in blocks:
            Ka, Kb, Kq = K[sign]
            rate = 1j * W * h[t[0]]
            Kp = Ka[pairs] + (rate if sign > 0 else np.conj(rate)) * Kb[pairs]
            if mat:
                Kp += g * Kq[pairs]
            Dt = D[t] if sign > 0 else np.conj(D[t])
            V = (Dt @ Kp.T) * (-3.0 * st.mult2[pairs])[None, :]
            np.add.at(coef, mu.ravel(), V.ravel())


def base_by_flow(flow):
    """The weights of v_1 as each flow computed them."""
    base = np.empty((flow.h1.size, 2 * flow.n_modes))
    for i, h in enumerate(flow.h1):
        W = h * flow.k * float(omega(1, 0.0))
        with np.errstate(divide="ignore"):
            base[i] = modal_factors(flow.signed, W, 0.0) * float(omega(1, 0.0))
        base[i, flow.signed == h * flow.k] = 0.0
    return base


@pytest.mark.parametrize("kelvin", ["partial", "material"])
@pytest.mark.parametrize("M", [0, 1, 3])
def test_table_coefficients_are_the_block_by_block_ones(monkeypatch, kelvin, M):
    """The table's coefficients at two speeds (off its nodes) with the feedback of the layout and with the
    block-by-block reference in its place (the same operands: the table's own operators and fields of v_1)."""
    flow = mm.SecondOrderFlow(BeltParameters(Ee=800.0, Ev=25.0, kelvin=kelvin), 1, M, "full", "derived")
    speeds = (0.2137, 0.31)
    fast = [mm.table_coefficients(flow, g) for g in speeds]
    monkeypatch.setattr(mm, "_feedback_local", feedback_by_blocks)
    slow = [mm.table_coefficients(flow, g) for g in speeds]
    for a, b in zip(fast, slow):
        assert a.coef.tobytes() == b.coef.tobytes() and a.mid.tobytes() == b.mid.tobytes()
        assert np.all(a.coef[a.feedback] != 0)


def test_order2_curve_is_the_block_by_block_curve(monkeypatch):
    """A whole order-2 curve (M refined over 1, 2, 3) through the layout and through the block-by-block feedback with
    the weights of v_1 recomputed for each flow: every number equal."""
    p = BeltParameters(Ee=800.0, Ev=25.0, e1=0.00083 / 16, forcing_convention="derived")
    run = lambda: mm.continuation(p, (0.2, 0.24), M=[1, 2, 3], order=2, n_gamma=8)   # noqa: E731
    fast = run()
    monkeypatch.setattr(mm, "_feedback_local", feedback_by_blocks)
    monkeypatch.setattr(mm, "_base_factors", lambda k, N, h1: base_by_flow(SimpleNamespace(
        h1=h1, n_modes=N, k=k, signed=np.r_[np.arange(1, N + 1), -np.arange(1, N + 1)])))
    slow = run()
    assert fast.levels == slow.levels and fast.levels_agree == slow.levels_agree
    for q in ("gamma", "midspan_amplitude", "B", "stable", "residual", "folds", "fold_amplitude", "branch"):
        assert np.asarray(getattr(fast, q)).tobytes() == np.asarray(getattr(slow, q)).tobytes(), q
    assert fast.last_change == slow.last_change


def test_weights_of_v1_shared_and_equal_to_each_flows_own():
    a = mm.SecondOrderFlow(BeltParameters(Ee=400.0, Ev=25.0), 1, 2, "full", "derived")
    b = mm.SecondOrderFlow(BeltParameters(Ee=1000.0, Ev=50.0, kelvin="material"), 1, 2, "quasi-static", "paper")
    assert a.base_fac is b.base_fac and not a.base_fac.flags.writeable
    assert a.base_fac.tobytes() == base_by_flow(a).tobytes()
    c = mm.SecondOrderFlow(BeltParameters(Ee=400.0, Ev=25.0), 1, 2, "full", "derived", v1_harmonics=11)
    assert c.base_fac.shape[0] == c.h1.size and c.base_fac.tobytes() == base_by_flow(c).tobytes()


def test_kept_speed_derivative_is_a_fresh_one():
    """dcoeffs at the speed it last gave is the same numbers; a new coupling (the lift's homotopy) is not served the
    last one's."""
    p = BeltParameters(Ee=800.0, Ev=25.0)
    flow = mm.SlowFlow(p, 1, 2, "full", "derived")
    first = [np.r_[v] for v in flow.dcoeffs(0.23)]
    again = [np.r_[v] for v in flow.dcoeffs(0.23)]
    flow.coupling = 0.5
    half = [np.r_[v] for v in flow.dcoeffs(0.23)]
    fresh = mm.SlowFlow(p, 1, 2, "full", "derived")
    fresh.coupling = 0.5
    assert all(x.tobytes() == y.tobytes() for x, y in zip(first, again))
    assert all(x.tobytes() == y.tobytes() for x, y in zip(half, (np.r_[v] for v in fresh.dcoeffs(0.23))))
    assert not np.array_equal(first[2], half[2])
