"""Input validation: every bad value raises ValueError naming the parameter, its value and the range."""
import dataclasses
import math

import numpy as np
import pytest

from beltvib import BeltParameters, coefficients, forcing, mode_shape, omega, response


@pytest.mark.parametrize("field,value", [("Ee", -1.0), ("Ev", -0.1), ("e1", -1e-3), ("r1", 0.0), ("r1", -2.0),
                                         ("Ee", math.nan), ("Ev", math.inf), ("e1", math.nan), ("r1", math.inf)])
def test_belt_parameters_reject(field, value):
    kwargs = {"Ee": 400.0, field: value}
    with pytest.raises(ValueError) as err:
        BeltParameters(**kwargs)
    msg = str(err.value)
    assert field in msg and (repr(value) in msg or str(value) in msg)


def test_belt_parameters_frozen_and_defaults():
    p = BeltParameters(Ee=400)
    assert (p.Ee, p.Ev, p.e1, p.r1, p.forcing_convention) == (400.0, 0.0, 0.00083, 0.0733, "derived")
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.Ee = 1.0  # frozen
    with pytest.raises(ValueError, match="forcing_convention"):
        BeltParameters(Ee=1, forcing_convention="guess")


@pytest.mark.parametrize("gamma", [-0.1, 1.0, 1.5, math.nan, math.inf, [0.2, 1.2]])
def test_gamma_range(gamma):
    for call in (lambda: omega(1, gamma), lambda: coefficients(1, gamma), lambda: forcing(1, gamma),
                 lambda: response(BeltParameters(Ee=1), gamma)):
        with pytest.raises(ValueError, match=r"gamma.*0 <= gamma < 1"):
            call()


@pytest.mark.parametrize("k", [0, -1, 1.5, "1", None, True, math.nan])
def test_mode_number(k):
    with pytest.raises(ValueError, match=r"k = .*positive integer"):
        omega(k, 0.2)
    with pytest.raises(ValueError, match="positive integer"):
        coefficients(k, 0.2)


def test_integral_float_mode_number_is_accepted():
    assert omega(2.0, 0.0) == pytest.approx(2 * np.pi)


def test_choices_and_forcing_inputs():
    with pytest.raises(ValueError, match="model"):
        coefficients(1, 0.2, model="quasistatic")
    with pytest.raises(ValueError, match="method"):
        coefficients(1, 0.2, method="exact")
    with pytest.raises(ValueError, match="e1"):
        forcing(1, 0.2, e1=-1.0)
    with pytest.raises(ValueError, match="r1"):
        forcing(1, 0.2, r1=0.0)
    with pytest.raises(ValueError, match="derivative"):
        mode_shape(1, 0.2, 0.5, derivative=3)
    with pytest.raises(ValueError, match="xi"):
        mode_shape(1, 0.2, math.nan)
    with pytest.raises(ValueError, match="params"):
        response({"Ee": 1}, 0.2)


def test_check_params_is_the_one_params_check():
    from beltvib.parameters import check_params

    p = BeltParameters(Ee=1.0)
    assert check_params(p) is p
    with pytest.raises(ValueError, match=r"params = \{'Ee': 1\} is not allowed; allowed: a BeltParameters instance"):
        check_params({"Ee": 1})


def test_paper_defaults_live_in_belt_parameters():
    from beltvib.coefficients import forcing

    p = BeltParameters.paper(400.0, 25.0)
    assert (p.e1, p.r1) == (BeltParameters.E1_PAPER, BeltParameters.R1_PAPER) == (BeltParameters(Ee=1.0).e1,
                                                                                 BeltParameters(Ee=1.0).r1)
    q = BeltParameters.paper(400.0, e1=0.001, r1=None, forcing_convention="printed")
    assert (q.e1, q.r1, q.forcing_convention) == (0.001, BeltParameters.R1_PAPER, "printed")
    assert forcing(1, 0.2) == forcing(1, 0.2, e1=p.e1, r1=p.r1)
    with pytest.raises(ValueError, match="r1"):
        BeltParameters.paper(400.0, r1=-1.0)


def test_one_set_of_model_choices():
    from beltvib import parameters
    from beltvib.galerkin import GalerkinModel

    assert parameters.MODELS == ("full", "quasi-static") and parameters.VISCOUS_CHOICES == ("derived", "paper")
    with pytest.raises(ValueError, match="viscous = 'printed'"):
        GalerkinModel(BeltParameters(Ee=1.0), 0.2, n_modes=2, viscous="printed")
