"""The order-2 table of the reach's curves, before and after its bit-identical rework, in one run.

What the reach's table spends in ``multimode.continuation(..., order=2)`` outside the continuation itself: the
polynomial table's coefficients at its Chebyshev nodes (``multimode._table_values``, the feedback terms by
``_feedback_local``) and the construction of each ``SecondOrderFlow`` (the weights of v_1, ``base_fac``).  The
baseline (kept here, not in the package) is the term-by-term layout they replaced: K of each equation as three
products, its column swap for every pair, the rows of each block and its fields of v_1 gathered per block, one
``np.add.at`` per block, the fields of v_1 on the xi grid computed but unused, the unit fluxes repeated per harmonic,
and the weights of v_1 recomputed by ``bvp.modal_factors`` for every flow.  The new layout does the same
floating-point operations on the same operands (every product the same BLAS call), so the results must be equal bit
for bit: the script checks it with ``==`` and fails otherwise.

Case: Ee/Ev = 800/25, derived forcing, the reach's forcing scale 1/16 (where order 2 needs M = 8), at ``--speeds``
speeds of its span.  Per truncation M: the best CPU time of ``--repeat`` evaluations of the table at those speeds,
old and new, their ratio; then the construction of the flows of one curve's M levels (1..max M), old and new.
``--curve`` adds one whole order-2 curve of the reach (M refined over 1..10, 26 speeds) through the old and the new
functions, its CPU time and the identity of every number of the curve.

Usage:  .venv/bin/python benchmarks/reach_table_cost.py [--M 5 8] [--speeds 16] [--repeat 2] [--curve]
"""
import argparse
import os
import time

os.environ["OPENBLAS_NUM_THREADS"] = "1"
import numpy as np  # noqa: E402

from beltvib.model.modes import omega  # noqa: E402
from beltvib.studies import goal, reach  # noqa: E402
from beltvib.theory import multimode as mm  # noqa: E402
from beltvib.theory.bvp import modal_factors  # noqa: E402


# ---------------------------------------------------------------------------------------------- the baseline
def old_table_values(flow, st, g, local=None):
    """``multimode._table_values`` as it was (term by term)."""
    if local is None:
        local = flow.model == "full"
    o = mm._Ops(flow, g)
    W = o.Omega
    mat = flow.kelvin == "material"
    h0, h1 = flow.h0, flow.h1
    xs = np.concatenate([o.pR, np.conj(o.pR)])
    xxs = np.concatenate([o.qR, np.conj(o.qR)]) if mat else None
    rs = (1j * W * np.r_[h0, -h0])[:, None] * xs + (g * xxs if mat else 0.0)

    def comp(rows):
        return mm._Strain(xs[rows][None], rs[rows][None], None if xxs is None else xxs[rows][None])

    n2 = o.p.shape[0]
    gam = np.zeros((st.idx3.shape[0], n2), dtype=complex)
    for ih, grp in enumerate(st.groups):
        if grp.size:
            t = st.idx3[grp]
            T = flow._trilinear(comp(t[:, 0]), comp(t[:, 1]), comp(t[:, 2]), h1[ih:ih + 1], W, g)[0]
            gam[grp] = -(T @ o.pw.T) * st.mult3[grp][:, None]
    coef = np.zeros(st.n_mono, dtype=complex)
    coef[st.mu_fk] = o.fk
    coef[st.first_mu] = gam[st.first_t, flow.r_index[st.first_j]]
    D = np.concatenate([gam * o.fac[st.ih3], (o.fac[0] * o.fproj)[None]])
    ux = D @ o.p
    uxx = D @ o.q if mat else None
    ur = (1j * W * np.r_[h1[st.ih3], 1])[:, None] * ux + (g * uxx if mat else 0.0)
    if local:
        nx = o.p.shape[1]
        one, zero = np.ones((1, 1, nx), dtype=complex), np.zeros((1, 1, nx), dtype=complex)
        a, b = comp(st.pairs[:, 0]), comp(st.pairs[:, 1])
        unit = [flow._trilinear(a, b, mm._Strain(*u, zero if mat else None), h0, W, g)
                for u in ((one, zero), (zero, one))]
    for j, terms in enumerate(st.terms):
        if terms is None:
            continue
        if local:
            old_feedback_local(flow, o, st, j, D, unit, coef)
            continue
        p_, sig, t, mu = terms
        conj = (sig < 0)[:, None]

        def field(u):
            return None if u is None else np.where(conj, np.conj(u[t]), u[t])[None]

        ab = st.pairs[p_]
        T = flow._trilinear(comp(ab[:, 0]), comp(ab[:, 1]), mm._Strain(field(ux), field(ur), field(uxx)),
                            h0[j:j + 1], W, g)[0]
        np.add.at(coef, mu, -3.0 * st.mult2[p_] * (T @ o.pwR[j]))
    mid = np.zeros(st.mid_h.size, dtype=complex)
    for ih, grp in enumerate(st.groups):
        if grp.size:
            mid[st.mid_mu3[ih]] = (gam[grp] * o.fac[ih]) @ o.mid
    mid[st.mid_mu0] = (o.fac[0] * o.fproj) @ o.mid
    mid[st.mid_mu1] = o.midR
    return coef, mid


def old_feedback_local(flow, o, st, j, D, unit, coef):
    """``multimode._feedback_local`` as it was (one equation, block by block)."""
    W, g = o.Omega, o.g
    mat = flow.kelvin == "material"
    h = np.r_[flow.h1[st.ih3], 1]
    alpha, beta = unit[0][j] * o.pwR[j], unit[1][j] * o.pwR[j]
    Kpos = (alpha @ o.p.T, beta @ o.p.T, beta @ o.q.T if mat else None)
    n = o.p.shape[0] // 2
    swap = np.r_[n:2 * n, 0:n]
    K = {1: Kpos, -1: tuple(None if k_ is None else k_[:, swap] for k_ in Kpos)}
    for sign, t, pairs, mu in st.blocks[j]:
        Ka, Kb, Kq = K[sign]
        rate = 1j * W * h[t[0]]
        Kp = Ka[pairs] + (rate if sign > 0 else np.conj(rate)) * Kb[pairs]
        if mat:
            Kp += g * Kq[pairs]
        Dt = D[t] if sign > 0 else np.conj(D[t])
        V = (Dt @ Kp.T) * (-3.0 * st.mult2[pairs])[None, :]
        np.add.at(coef, mu.ravel(), V.ravel())


def old_base_factors(k, N, h1):
    """The weights of v_1 as ``SecondOrderFlow`` computed them for every flow."""
    n_abs = np.arange(1, N + 1)
    signed = np.r_[n_abs, -n_abs]
    base = np.empty((len(h1), 2 * N))
    for i, h in enumerate(h1):
        W = h * k * float(omega(1, 0.0))
        with np.errstate(divide="ignore"):
            base[i] = modal_factors(signed, W, 0.0) * float(omega(1, 0.0))
        base[i, signed == h * k] = 0.0
    return base


# ---------------------------------------------------------------------------------------------- timing
def best_of(repeat, fn):
    best, out = np.inf, None
    for _ in range(repeat):
        t = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t)
    return best, out


def same(a, b):
    return len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b))


def curve_numbers(c):
    return [np.asarray(getattr(c, q)) for q in ("gamma", "midspan_amplitude", "B", "stable", "residual", "folds",
                                                 "fold_amplitude", "branch", "is_fold")] + [
        np.array(list(c.last_change.values())), np.array(c.levels)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--M", type=int, nargs="+", default=[5, 8])
    ap.add_argument("--speeds", type=int, default=16)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--curve", action="store_true")
    args = ap.parse_args()
    p = reach.scaled_params(800.0, 25.0, "derived", 0.0625)
    c0 = mm.continuation(p, (0.2, 0.36), M=1, n_gamma=81)          # the reach's span of the case
    sm0 = goal.summary(c0)
    span = (round(sm0["lower"] - 0.01, 4), round(min(sm0["upper"] + 0.015, 0.37), 4))
    speeds = [float(g) for g in np.linspace(*span, args.speeds)]
    ok = True
    print(f"case 800/25 derived, s = 1/16, span {span}, {len(speeds)} speeds")
    print(f"{'M':>3} {'monomials':>9} {'old s':>8} {'new s':>8} {'ratio':>6} {'identical':>9}")
    for M in args.M:
        flow = mm.SecondOrderFlow(p, 1, M, "full", "derived")
        st = mm._table_structure(flow.h0, flow.h1)
        mm._table_values(flow, st, speeds[0])                          # warm-up (the structure's layout)
        t_old, old = best_of(args.repeat, lambda: [old_table_values(flow, st, g) for g in speeds])
        t_new, new = best_of(args.repeat, lambda: [mm._table_values(flow, st, g) for g in speeds])
        eq = all(same(a, b) for a, b in zip(old, new))
        ok &= eq
        print(f"{M:>3} {st.n_mono:>9} {t_old:>8.3f} {t_new:>8.3f} {t_old / t_new:>6.2f} {str(eq):>9}")
    top = max(args.M)
    flows = [(M, mm._default_v1_modes(1, M), np.arange(1, 3 * (2 * M + 1) + 1, 2)) for M in range(1, top + 1)]
    t_old, old = best_of(1, lambda: [old_base_factors(1, N, h1) for _, N, h1 in flows])
    mm._BASE_FACTORS.clear()
    t_new, new = best_of(1, lambda: [mm._base_factors(1, N, h1) for _, N, h1 in flows])
    t_hit, hit = best_of(1, lambda: [mm._base_factors(1, N, h1) for _, N, h1 in flows])
    eq = same(old, new) and same(old, hit)
    ok &= eq
    print(f"weights of v_1 of the flows M = 1..{top}: recomputed {t_old:.3f} s, first {t_new:.3f} s, shared "
          f"{t_hit:.4f} s (the reach's later curves), ratio {t_old / max(t_hit, 1e-6):.0f}, identical {eq}")
    if args.curve:
        run = lambda: mm.continuation(p, span, M=list(range(1, 11)), order=2, n_gamma=26)   # noqa: E731
        new_tv, new_bf = mm._table_values, mm._base_factors
        try:
            mm._table_values, mm._base_factors = old_table_values, old_base_factors
            t_old, c_old = best_of(1, run)
        finally:
            mm._table_values, mm._base_factors = new_tv, new_bf
        mm._BASE_FACTORS.clear()
        t_new, c_new = best_of(1, run)
        eq = same(curve_numbers(c_old), curve_numbers(c_new))
        ok &= eq
        print(f"order-2 curve (M refined to {c_new.levels[-1]}): old {t_old:.2f} s, new {t_new:.2f} s, ratio "
              f"{t_old / t_new:.2f}, identical {eq}")
    if not ok:
        raise SystemExit("the new layout changed a number")


if __name__ == "__main__":
    main()
