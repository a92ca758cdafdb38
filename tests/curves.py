"""Constructed response curves for the read-out tests (numerics/test_readout.py, studies/test_goal.py)."""
import numpy as np

from beltvib.numerics import readout

SPAN = (0.1, 0.4)


def duffing_branch(k=3.0, F=1.0, c=0.5, n=400, g0=0.25, scale=0.004, a_scale=0.01):
    """One hardening resonance as one branch in arclength order: (sigma - k a^2)^2 + c^2 = (F/a)^2, sigma = the
    detuning; gamma = g0 + scale sigma, clipped to the span by the amplitude range; stability exact (the middle
    branch, between the folds, unstable)."""
    a_max = F / c
    a_lo = F / np.hypot(c, (SPAN[1] - g0) / scale)       # where the lower branch reaches the span's end
    a_lo2 = F / np.hypot(c, (g0 - SPAN[0]) / scale)
    a1 = np.geomspace(a_lo2, a_max, n)[:-1]
    a2 = np.geomspace(a_max, a_lo, n)
    s1 = k * a1 ** 2 - np.sqrt(np.maximum(F ** 2 / a1 ** 2 - c ** 2, 0))
    s2 = k * a2 ** 2 + np.sqrt(np.maximum(F ** 2 / a2 ** 2 - c ** 2, 0))
    sig, amp = np.r_[s1, s2], np.r_[a1, a2]
    g = g0 + scale * sig
    keep = (g >= SPAN[0]) & (g <= SPAN[1])
    g, amp = g[keep], amp[keep]
    # exact stability of the saddle-node structure: unstable between the two turning points of gamma
    d = np.diff(g)
    turns = np.flatnonzero(d[:-1] * d[1:] < 0) + 1
    stable = np.ones(g.size, bool)
    if turns.size >= 2:
        stable[turns[0] + 1:turns[1]] = False
    return g, amp * a_scale, stable


def loop_curve():
    """The 4-fold pattern of the M = 1 theory at E_e = 1000, E_v = 25: a loop on the middle branch, whose gamma-min
    fold has the second-highest amplitude of the four folds."""
    up = (np.linspace(0.10, 0.295, 80), np.linspace(0.001, 0.0174, 80))
    mid1 = (np.linspace(0.295, 0.251, 40)[1:], np.linspace(0.0174, 0.0093, 40)[1:])
    mid2 = (np.linspace(0.251, 0.2533, 10)[1:], np.linspace(0.0093, 0.0083, 10)[1:])
    mid3 = (np.linspace(0.2533, 0.2394, 30)[1:], np.linspace(0.0083, 0.0044, 30)[1:])
    low = (np.linspace(0.2394, 0.4, 60)[1:], np.linspace(0.0044, 0.0008, 60)[1:])
    g = np.concatenate([p[0] for p in (up, mid1, mid2, mid3, low)])
    a = np.concatenate([p[1] for p in (up, mid1, mid2, mid3, low)])
    st = np.ones(g.size, bool)
    st[80:80 + 39 + 9 + 29] = False
    st[80 + 39 + 5:80 + 39 + 9] = True          # a stable piece on the loop, as in the multi-mode curve
    return [(g, a, st)]


# wrong read-outs, kept to show that the tests fail on them
def second_highest_fold(branches):
    """The maps' old rule: the upper fold the highest-amplitude fold on the peak's branch, the lower fold the
    second-highest fold on that branch."""
    fl = readout.folds(branches)
    c = readout.as_branches(branches)
    b = int(c.branch[np.argmax(c.amplitude)])
    mine = sorted((f for f in fl if f.branch == b), key=lambda f: -f.amplitude)
    return (mine[1].gamma if len(mine) > 1 else np.nan), (mine[0].gamma if mine else np.nan)


def lowest_highest_fold(branches):
    """The multi-mode notebook's old rule for theory curves: the lowest and the highest fold on the span."""
    g = sorted(f.gamma for f in readout.folds(branches))
    return (g[0], g[-1]) if len(g) >= 2 else (np.nan, np.nan)
