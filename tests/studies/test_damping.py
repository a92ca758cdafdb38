"""beltvib.studies.damping: the maximum-amplitude reductions of Figs. 4-6."""
import numpy as np
import pytest

from beltvib import BeltParameters, response
from beltvib.numerics.readout import judged
from beltvib.studies.damping import damping_step, reductions

G = np.linspace(0.1, 0.4, 301)


def _max_stable(p, gamma, **kw):
    """The largest stable amplitude on the grid, then on a grid 2000 times finer between the grid maximum's
    neighbours (an independent route to the located maximum)."""
    c = response(p, gamma, **kw)
    top = np.nanmax(np.where(c.stable, c.amplitude, np.nan), axis=1)
    i = int(np.nanargmax(top))
    if 0 < i < gamma.size - 1:
        c = response(p, np.linspace(gamma[i - 1], gamma[i + 1], 4001), **kw)
    return float(np.nanmax(np.where(c.stable, c.amplitude, np.nan)))


def test_reductions_against_the_largest_stable_amplitudes():
    base = BeltParameters.paper(400.0)
    red = reductions(base, [0.0, 25.0, 50.0], G)
    top = {Ev: _max_stable(BeltParameters.paper(400.0, Ev), G) for Ev in (0.0, 25.0, 50.0)}
    assert red == pytest.approx([100 * (1 - top[25.0] / top[0.0]), 100 * (1 - top[50.0] / top[0.0])], rel=1e-9)
    assert 0 < red[0] < red[1] < 100               # more damping, lower peak


def test_reductions_keep_the_other_fields_and_take_a_reference():
    base = BeltParameters.paper(800.0, forcing_convention="printed")
    red = reductions(base, [0.0, 25.0], G, reference_Ev=0.1)
    p = dict(Ee=800.0, forcing_convention="printed")
    expected = 100 * (1 - _max_stable(BeltParameters.paper(Ev=25.0, **p), G)
                      / _max_stable(BeltParameters.paper(Ev=0.1, **p), G))
    assert red == pytest.approx([expected], rel=1e-12)
    q = reductions(base, [0.0, 25.0], G, model="quasi-static", viscous="paper")
    assert q != pytest.approx(reductions(base, [0.0, 25.0], G))


@pytest.mark.parametrize("kw, name", [(dict(Ev_values=[25.0]), "Ev_values"), (dict(Ev_values=[0.0, -1.0]), "Ev_values"),
                                      (dict(reference_Ev=-2.0), "reference_Ev"), (dict(params=400.0), "params")])
def test_reductions_reject(kw, name):
    args = dict(params=BeltParameters.paper(400.0), Ev_values=[0.0, 25.0], gamma=G)
    args.update(kw)
    with pytest.raises(ValueError, match=name):
        reductions(**args)


def test_damping_step_cancels_the_reference_and_carries_the_maxima_resolutions():
    # two reductions against one reference: the step is the ratio of the damped maxima, whatever the reference
    for ref in (0.02, 0.05):
        a, b = 0.0141, 0.0115
        by_reductions = damping_step(100 * a / ref, 100 * b / ref)[0]
        assert by_reductions == pytest.approx(damping_step(a, b)[0], rel=1e-12)
    step, spread = damping_step(1.0, 0.8, (0.002, 0.001))
    assert step == pytest.approx(20.0) and spread == pytest.approx(80.0 * 0.003)
    assert damping_step(1.0, 0.8, (0.0, float("inf")))[1] == float("inf")
    # the verdict on it moves with its number across the tolerance, and stays undecided within its spread
    assert judged(20.0, 21.0, 1.5, spread) == "reproduced" and judged(20.0, 23.0, 1.5, spread) == "differs"
    assert judged(20.0, 21.6, 1.5, 0.5) == "undecided"
    for kw in (dict(lighter=0.0), dict(heavier=float("nan")), dict(lighter=True), dict(heavier="1"),
               dict(resolutions=(0.1,)), dict(resolutions=(-0.1, 0.0))):
        args = dict(lighter=1.0, heavier=0.5) | kw
        with pytest.raises(ValueError, match=next(iter(kw))):
            damping_step(**args)
