"""Issue 10 item 5: off resonance, multiple scales keeps the exact psi_k coefficient; its error is the omitted modes."""
import numpy as np
import pytest

from beltvib import BeltParameters, excitation_frequency, forcing_shape, response
from beltvib.theory.bvp import direct_response, modal_coordinate, modal_weight, signed_frequency, signed_mode
from beltvib.model.modes import gauss_legendre


@pytest.mark.parametrize("gamma", [0.1, 0.15, 0.3, 0.39])
@pytest.mark.parametrize("conv", ["derived", "printed"])
def test_multiple_scales_psi_k_coefficient_is_the_exact_one(gamma, conv):
    p = BeltParameters.paper(0.0, 0.0, forcing_convention=conv)
    W = float(excitation_frequency(gamma, p.r1))
    f = lambda x: forcing_shape(x, gamma, p.e1, p.r1, conv)   # noqa: E731
    c1 = modal_coordinate(f, W, gamma, 1)
    # the modal formula (independent of the direct solve)
    xg, wg = gauss_legendre(120)
    proj = np.sum(wg * f(xg) * np.conj(signed_mode(1, gamma, xg)))
    assert c1 == pytest.approx(proj / (modal_weight(1, gamma) * (signed_frequency(1, gamma) - W)), rel=1e-12)
    # first-order multiple scales at E_e = E_v = 0: v0 = (alpha/2) e^{-i theta} psi_1 (eq. 64)
    c = response(p, [gamma])
    i = int(np.nanargmax(c.amplitude[0]))
    ms = 0.5 * c.amplitude[0, i] * np.exp(-1j * c.phase[0, i])
    assert abs(ms - c1) <= 1e-13 * abs(c1)
    # the error is the omitted modes, mostly psi_{-1}: adding it removes most of the midspan error
    exact = abs(direct_response(f, W, gamma, [0.5])[0])
    one = abs(c1 * signed_mode(1, gamma, [0.5])[0])
    cm1 = modal_coordinate(f, W, gamma, -1)
    two = abs(c1 * signed_mode(1, gamma, [0.5])[0] + cm1 * signed_mode(-1, gamma, [0.5])[0])
    if gamma < 0.35:     # near 0.39 the second mode resonates (psi_{+-2} vanish at midspan; psi_{+-3} then matter)
        assert abs(two - exact) < 0.35 * abs(one - exact)


def test_modal_coordinate_validates():
    with pytest.raises(ValueError, match="n"):
        modal_coordinate(lambda x: 0 * x + 1.0, 3.0, 0.2, 0)
    with pytest.raises(ValueError, match="gamma"):
        modal_coordinate(lambda x: 0 * x + 1.0, 3.0, 1.2, 1)
