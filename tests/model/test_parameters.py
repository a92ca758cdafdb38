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
    from beltvib.model.parameters import check_params

    p = BeltParameters(Ee=1.0)
    assert check_params(p) is p
    with pytest.raises(ValueError, match=r"params = \{'Ee': 1\} is not allowed; allowed: a BeltParameters instance"):
        check_params({"Ee": 1})


def test_paper_defaults_live_in_belt_parameters():
    from beltvib.theory.coefficients import forcing

    p = BeltParameters.paper(400.0, 25.0)
    assert (p.e1, p.r1) == (BeltParameters.E1_PAPER, BeltParameters.R1_PAPER) == (BeltParameters(Ee=1.0).e1,
                                                                                 BeltParameters(Ee=1.0).r1)
    q = BeltParameters.paper(400.0, e1=0.001, r1=None, forcing_convention="printed")
    assert (q.e1, q.r1, q.forcing_convention) == (0.001, BeltParameters.R1_PAPER, "printed")
    assert forcing(1, 0.2) == forcing(1, 0.2, e1=p.e1, r1=p.r1)
    with pytest.raises(ValueError, match="r1"):
        BeltParameters.paper(400.0, r1=-1.0)


def test_one_set_of_model_choices():
    from beltvib.model import parameters
    from beltvib.solvers.galerkin import GalerkinModel

    assert parameters.MODELS == ("full", "quasi-static") and parameters.VISCOUS_CHOICES == ("derived", "paper")
    with pytest.raises(ValueError, match="viscous = 'printed'"):
        GalerkinModel(BeltParameters(Ee=1.0), 0.2, n_modes=2, viscous="printed")


# --- strict types (issue #13.4, API half): numpy would read "400" as 400.0, True as 1.0, None as nan ---------

@pytest.mark.parametrize("field", ["Ee", "Ev", "e1", "r1"])
@pytest.mark.parametrize("value", ["400", "1e3", "nan", True, False, np.bool_(True), None, 1 + 2j, b"1"])
def test_belt_parameters_reject_strings_booleans_none(field, value):
    with pytest.raises(ValueError) as err:
        BeltParameters(**{"Ee": 400.0, field: value})
    msg = str(err.value)
    assert msg.startswith(f"{field} = {value!r}") and "is not allowed; allowed:" in msg, msg
    assert (f"{field} >= 0" if field != "r1" else "r1 > 0") in msg, msg   # the allowed range


@pytest.mark.parametrize("value", ["0.2", True, None, [0.2, "0.3"], [0.2, None], [True, 0.3],
                                   np.array(["0.2"]), np.array([True]), np.array([0.2, None], dtype=object)])
def test_gamma_rejects_non_numbers_with_its_name_and_range(value):
    from beltvib.model.parameters import check_gamma

    for call in (lambda: check_gamma(value), lambda: omega(1, value), lambda: forcing(1, value),
                 lambda: response(BeltParameters(Ee=1), value)):
        with pytest.raises(ValueError, match=r"^gamma = .* is not allowed; allowed: 0 <= gamma < 1"):
            call()


def test_numpy_numbers_are_accepted():
    p = BeltParameters(Ee=np.float32(400.0), Ev=np.int64(25), e1=np.float64(1e-3), r1=np.array(0.07))
    assert (p.Ee, p.Ev, p.e1, p.r1) == (400.0, 25.0, 1e-3, 0.07) and type(p.Ee) is float
    from fractions import Fraction

    assert BeltParameters(Ee=Fraction(1, 2)).Ee == 0.5
    np.testing.assert_array_equal(forcing(1, np.array([0.1, 0.2], dtype=np.float32)),
                                  forcing(1, np.array([0.1, 0.2], dtype=np.float32).astype(float)))
    assert omega(np.int64(2), np.float64(0.0)) == pytest.approx(2 * np.pi)


def test_none_is_reported_as_none_not_nan():
    with pytest.raises(ValueError, match=r"^Ev = None is not allowed"):
        BeltParameters(Ee=1.0, Ev=None)


@pytest.mark.parametrize("k", [1e20, 10**4 + 1, 2**63, float(10**5)])
def test_absurd_mode_numbers_are_errors_with_the_cap(k):
    from beltvib.model.parameters import MAX_MODE_NUMBER

    with pytest.raises(ValueError,
                       match=rf"k = .* is not allowed; allowed: a positive integer 1 <= k <= {MAX_MODE_NUMBER}"):
        omega(k, 0.2)
    with pytest.raises(ValueError, match="k = "):
        response(BeltParameters(Ee=1.0), 0.2, k=k)
    assert omega(10**4, 0.0) == pytest.approx(10**4 * np.pi)   # the cap itself is allowed


@pytest.mark.parametrize("call, name", [
    (lambda: coefficients(1, 0.2, method="quadrature", n_quadrature=0), "n_quadrature = 0"),
    (lambda: coefficients(1, 0.2, method="quadrature", n_quadrature=1e20), "n_quadrature = 1e+20"),
    (lambda: forcing(1, 0.2, method="quadrature", n_quadrature=True), "n_quadrature = True"),
])
def test_counts_are_positive_and_bounded(call, name):
    with pytest.raises(ValueError, match=name.replace("+", r"\+")):
        call()


def test_check_conventions_one_rule_for_every_study():
    from beltvib.model.parameters import check_conventions

    assert check_conventions(("printed", "derived")) == ["printed", "derived"]
    assert check_conventions(["derived"]) == ["derived"]
    assert check_conventions(("derived", "printed"), "conventions", every=True) == ["derived", "printed"]
    for bad in ("derived", [], ["derived", "derived"], ["measured"]):
        with pytest.raises(ValueError, match="forcing_conventions = "):
            check_conventions(bad)
    with pytest.raises(ValueError, match=r"conventions = \('derived',\) is not allowed; allowed: both of"):
        check_conventions(("derived",), "conventions", every=True)


def test_options_or_default_takes_an_instance_or_none_only():
    from beltvib.model.parameters import options_or_default
    from beltvib.numerics.continuation import ContinuationOptions
    from beltvib.solvers.simulate import ShootingOptions

    assert options_or_default(None, ShootingOptions) == ShootingOptions()
    o = ContinuationOptions(ds_max=0.05)
    assert options_or_default(o, ContinuationOptions) is o
    with pytest.raises(ValueError, match="opts = .*ContinuationOptions instance or None"):
        options_or_default({"ds_max": 0.05}, ContinuationOptions, "opts")
    with pytest.raises(ValueError, match="ShootingOptions"):
        options_or_default(o, ShootingOptions)
