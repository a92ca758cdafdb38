"""The problem every Galerkin solver solves: the belt's parameters and the model's choices, validated once.

A :class:`BeltProblem` says *what* is solved (the belt, the stress model, the viscous term, the slope the stress
is taken from, an added linear damping); the solvers' own options say *how* (levels N and H, step sizes,
tolerances: :class:`beltvib.numerics.continuation.ContinuationOptions`).  Every solver of
:mod:`beltvib.solvers` takes a problem first; a bare :class:`~beltvib.model.parameters.BeltParameters` is accepted
there too and stands for ``BeltProblem(params)`` (the paper's full model).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .parameters import MODELS, VISCOUS_CHOICES, BeltParameters, check_choice, check_nonnegative

__all__ = ["BeltProblem", "SLOPES", "as_problem"]

#: The slope the stress is taken from: ``"w"`` the slope of w only (the paper's N(w)), ``"total"`` the belt's total
#: slope V_xi = w_xi + s(tau) (the book: "How the solvers work").
SLOPES = ("w", "total")


@dataclass(frozen=True)
class BeltProblem:
    """A belt and the model of it that a solver discretises (frozen, validated when made).

    Parameters
    ----------
    params : BeltParameters
        E_e, E_v, e_1, r_1, the forcing convention and the Kelvin law.
    model : {"full", "quasi-static"}
        Local Kelvin stress (eqs. 11, 15) or the span-averaged (quasi-static stretch) stress.
    viscous : {"derived", "paper"}
        Quasi-static viscous term (ignored by the full model): the true rate of the averaged strain, or the model
        that makes the paper's reuse of (3 E_e + 2 i omega_k E_v) exact.
    slope : {"w", "total"}
        Stress from the slope of w only (the paper's N(w), default) or from the belt's total slope
        V_xi = w_xi + s(tau).
    linear_damping : float
        c >= 0 of an added linear damping term c v_tau (0 = the paper's belt).

    Raises
    ------
    ValueError
        If a field is outside its allowed range, or the choices do not combine (``slope="total"`` with the
        material Kelvin law or with the quasi-static ``viscous="paper"`` model); the message names the field,
        its value and the allowed range.

    Examples
    --------
    >>> from beltvib import BeltParameters
    >>> from beltvib.model.problem import BeltProblem
    >>> problem = BeltProblem(BeltParameters(Ee=400.0, Ev=25.0), model="quasi-static")
    >>> problem.replace(model="full").model
    'full'
    """

    params: BeltParameters
    model: str = "full"
    viscous: str = "derived"
    slope: str = "w"
    linear_damping: float = 0.0

    def __post_init__(self):
        if not isinstance(self.params, BeltParameters):
            raise ValueError(f"params = {self.params!r} is not allowed; allowed: a BeltParameters instance")
        check_choice("model", self.model, MODELS)
        check_choice("viscous", self.viscous, VISCOUS_CHOICES)
        check_choice("slope", self.slope, SLOPES)
        if self.slope == "total" and self.params.kelvin == "material":
            raise ValueError("slope = 'total' is not allowed with kelvin = 'material'; allowed: slope = 'total' with "
                             "the paper's Kelvin law (kelvin = 'partial'), or slope = 'w' with either law")
        if self.slope == "total" and self.model == "quasi-static" and self.viscous == "paper":
            raise ValueError("slope = 'total' is not allowed with model = 'quasi-static', viscous = 'paper'; "
                             "allowed: slope = 'total' with the full model or the quasi-static viscous = 'derived' "
                             "model")
        if np.ndim(self.linear_damping) != 0 or isinstance(self.linear_damping, (bool, np.bool_)):
            raise ValueError(f"linear_damping = {self.linear_damping!r} is not allowed; allowed: a scalar >= 0")
        object.__setattr__(self, "linear_damping", float(check_nonnegative("linear_damping", self.linear_damping)))

    def replace(self, **changes) -> "BeltProblem":
        """A copy with the given fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    @property
    def kelvin(self) -> str:
        """The Kelvin law of the belt (``params.kelvin``)."""
        return self.params.kelvin

    @property
    def forcing_convention(self) -> str:
        """The forcing convention of the belt (``params.forcing_convention``)."""
        return self.params.forcing_convention

    @property
    def undamped(self) -> bool:
        """True for a belt without any damping (E_v = 0 and no linear damping): only neutrally stable."""
        return self.params.Ev == 0 and self.linear_damping == 0


def as_problem(problem, name: str = "problem") -> BeltProblem:
    """The :class:`BeltProblem` given, or ``BeltProblem(params)`` for bare :class:`BeltParameters`.

    Parameters
    ----------
    problem : BeltProblem or BeltParameters
    name : str
        The argument's name in the error message.

    Returns
    -------
    BeltProblem

    Raises
    ------
    ValueError
        If ``problem`` is neither.
    """
    if isinstance(problem, BeltProblem):
        return problem
    if isinstance(problem, BeltParameters):
        return BeltProblem(problem)
    raise ValueError(f"{name} = {problem!r} is not allowed; allowed: a BeltProblem or a BeltParameters instance")
