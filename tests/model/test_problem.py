"""beltvib.model.problem: the problem every Galerkin solver solves, validated once."""
import dataclasses

import pytest

from beltvib import BeltParameters
from beltvib.model.problem import BeltProblem, as_problem

P = BeltParameters(Ee=400.0, Ev=25.0)


def test_defaults_are_the_papers_model_and_the_fields_are_frozen():
    pr = BeltProblem(P)
    assert (pr.model, pr.viscous, pr.slope, pr.linear_damping) == ("full", "derived", "w", 0.0)
    assert pr.kelvin == "partial" and pr.forcing_convention == "derived" and not pr.undamped
    assert BeltProblem(BeltParameters(Ee=400.0)).undamped
    assert not BeltProblem(BeltParameters(Ee=400.0), linear_damping=0.1).undamped
    with pytest.raises(dataclasses.FrozenInstanceError):
        pr.model = "quasi-static"
    assert pr.replace(model="quasi-static").model == "quasi-static" and pr.model == "full"
    assert isinstance(BeltProblem(P, linear_damping=1).linear_damping, float)


@pytest.mark.parametrize("kwargs, name", [
    (dict(params={"Ee": 400.0}), "params"), (dict(model="linear"), "model"), (dict(viscous="x"), "viscous"),
    (dict(slope="both"), "slope"), (dict(linear_damping=-0.1), "linear_damping"),
    (dict(linear_damping=[0.1]), "linear_damping"), (dict(linear_damping=True), "linear_damping"),
    (dict(params=BeltParameters(Ee=1.0, kelvin="material"), slope="total"), "slope"),
    (dict(model="quasi-static", viscous="paper", slope="total"), "slope"),
])
def test_invalid_fields_are_named(kwargs, name):
    args = dict(params=P)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        BeltProblem(**args)
    with pytest.raises(ValueError, match=name):
        BeltProblem(P).replace(**kwargs)


def test_as_problem_wraps_bare_parameters_only():
    pr = BeltProblem(P, model="quasi-static")
    assert as_problem(pr) is pr
    assert as_problem(P) == BeltProblem(P)
    with pytest.raises(ValueError, match="problem"):
        as_problem("belt")


def test_solvers_record_the_problem_they_solved():
    from beltvib.solvers import harmonic_balance as hb
    pr = BeltProblem(P, model="quasi-static", linear_damping=0.01)
    curve = hb.continuation(pr, (0.2, 0.22), n_modes=2, harmonics=1, stability="none")
    assert curve.problem == pr
    assert hb.continuation(P, (0.2, 0.22), n_modes=2, harmonics=1, stability="none").problem == BeltProblem(P)
