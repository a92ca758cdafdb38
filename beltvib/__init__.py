"""beltvib: non-linear forced vibration of viscoelastic moving belts (multiple scales, eqs. 1-72).

Reproducible-research code for *Non-linear vibrations of viscoelastic moving belts, Part II:
forced vibration analysis* (J. Sound Vib., 1998).
"""
from ._version import __version__
from .theory.coefficients import Coefficients, coefficients, forcing
from .model.excitation import excitation_frequency, forcing_shape
from .model.modes import mode_shape, omega
from .model.parameters import BeltParameters
from .model.problem import BeltProblem
from .theory.response import ResponseCurve, response, solve_cubic

__all__ = ["BeltParameters", "BeltProblem", "Coefficients", "ResponseCurve", "coefficients", "excitation_frequency",
           "forcing", "forcing_shape", "mode_shape", "omega", "response", "solve_cubic"]
