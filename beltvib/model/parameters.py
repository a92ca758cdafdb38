"""Belt parameters and every input range check of the package.

All public functions validate their inputs through the helpers here, so an invalid value always
raises the same kind of message: ``ValueError`` naming the parameter, its value and the allowed
range.
"""
from __future__ import annotations

import numbers
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

__all__ = [
    "BeltParameters",
    "FORCING_CONVENTIONS",
    "MODELS",
    "VISCOUS_CHOICES",
    "KELVIN_LAWS",
    "check_gamma",
    "check_mode_number",
    "check_nonnegative",
    "check_positive",
    "check_real",
    "check_choice",
    "check_conventions",
    "check_finite",
    "check_params",
    "check_speed_span",
    "options_or_default",
    "reject",
    "bad_type",
    "MAX_MODE_NUMBER",
    "MAX_COUNT",
]

#: ``"derived"``: f_0 derived from the boundary motion (2), V(1, t) = e_1 sin(Omega t);
#: ``"printed"``: eq. (5) exactly as printed (twice the derived amplitude, see the errata).
FORCING_CONVENTIONS = ("derived", "printed")

#: The stress model of every solver: ``"full"`` local Kelvin stress (eqs. 11, 15), ``"quasi-static"``
#: span-averaged stretch (eq. 57).
MODELS = ("full", "quasi-static")

#: The quasi-static viscous term of every solver: ``"derived"`` the true rate of the averaged strain
#: (m_2k^v = -1/2 |int psi_k'^2|^2), ``"paper"`` the paper's reuse of m_2k in (3 E_e + 2 i omega_k E_v).
VISCOUS_CHOICES = ("derived", "paper")

#: The Kelvin law of every solver (issue #11): ``"partial"`` the paper's E = E_e + E_v d/dtau (eq. 12), the
#: rate of the strain at a fixed point of the span; ``"material"`` E = E_e + E_v (d/dtau + gamma d/dxi), the
#: rate of the strain of a material particle moving through the span (Mockensturm & Guo 2005).
KELVIN_LAWS = ("partial", "material")


def _describe(arr, bad=None) -> str:
    """The offending value: the scalar itself, or the first offending entry of an array and its index."""
    arr = np.asarray(arr)
    if arr.ndim == 0:
        return repr(arr.item())
    where = np.argwhere(bad if bad is not None else np.ones(arr.shape, bool))
    idx = tuple(int(i) for i in where[0])
    return f"{arr[idx].item()!r} (entry {idx if len(idx) > 1 else idx[0]} of an array of shape {arr.shape})"


def reject(name, desc, allowed) -> ValueError:
    """The package's one form of an input error: ``ValueError("name = desc is not allowed; allowed: allowed")``.

    Parameters
    ----------
    name : str
        The parameter.
    desc : str
        Its value as shown (e.g. ``repr(value)``).
    allowed : str
        The allowed range or choices.

    Returns
    -------
    ValueError
        To be raised by the caller.
    """
    return ValueError(f"{name} = {desc} is not allowed; allowed: {allowed}")


def bad_type(value):
    """Why ``value`` is not a real number (or an array of them), as text, or None if it is one.

    Strings (also numeric ones such as "400"), booleans, None, complex numbers and arrays of such
    are not numbers here: numpy would quietly read "400" as 400.0, True as 1.0 and None as nan.
    """
    if value is None:
        return "None"
    if isinstance(value, (str, bytes)):
        return f"{value!r} (a {type(value).__name__}, not a number)"
    if isinstance(value, (bool, np.bool_)):
        return f"{value!r} (a boolean, not a number)"
    if isinstance(value, (list, tuple)):
        for i, entry in enumerate(value):
            why = bad_type(entry)
            if why is not None:
                return f"{why} (entry {i} of {type(value).__name__} {value!r})"
        return None
    if isinstance(value, numbers.Number):
        return None if isinstance(value, numbers.Real) else f"{value!r} (not a real number)"
    kind = getattr(getattr(value, "dtype", None), "kind", None)
    if kind is None:
        return None            # left to the conversion below
    if kind in "iuf":
        return None
    if kind == "O":
        for entry in np.asarray(value).flat:
            why = bad_type(entry)
            if why is not None:
                return f"{why} (in an object array of shape {np.shape(value)})"
        return None
    return f"{value!r} (an array of dtype {np.asarray(value).dtype}, not of real numbers)"


def check_real(name: str, value, allowed: str) -> float:
    """``value`` as a float: a finite real scalar (not a bool or a string), else a ValueError naming ``name``, its
    value and ``allowed`` (the range the caller checks next)."""
    if isinstance(value, (bool, np.bool_, str)) or np.ndim(value) != 0:
        raise ValueError(f"{name} = {value!r} is not allowed; allowed: {allowed}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} is not allowed; allowed: {allowed}") from None
    if not np.isfinite(v):
        raise ValueError(f"{name} = {value!r} is not allowed; allowed: {allowed}")
    return v


def check_finite(name: str, value, allowed: str = "a finite real number"):
    """Return ``value`` as a float array; raise if any entry is not a finite real number.

    Strings (also numeric strings like "400"), booleans, None and complex values are rejected
    (numpy would read them as 400.0, 1.0 and nan); numpy numeric scalars and arrays are accepted.
    """
    why = bad_type(value)
    if why is not None:
        raise reject(name, why, allowed)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise reject(name, repr(value), allowed) from None
    finite = np.isfinite(arr)
    if not np.all(finite):
        raise reject(name, _describe(arr, ~finite), allowed)
    return arr


def check_gamma(gamma, name: str = "gamma"):
    """Non-dimensional transport speed, 0 <= gamma < 1 (subcritical; eq. 10 scaling)."""
    allowed = "0 <= gamma < 1 (subcritical transport speeds)"
    arr = check_finite(name, gamma, allowed)
    bad = (arr < 0) | (arr >= 1)
    if np.any(bad):
        raise reject(name, _describe(arr, bad), allowed)
    return arr


#: Largest mode number accepted (k, n, n_modes).  The string model (10) needs a wavelength 2 / k much
#: longer than the belt is thick, and a mode k needs about k quadrature nodes or Galerkin modes: at
#: k = 10**4 that is already 10**4 nodes per inner product and (k pi)^4 ~ 1e18 in m_2k (eq. 35).
#: An integral but absurd float such as k = 1e20 is an error, not int(1e20).
MAX_MODE_NUMBER = 10**4
#: Largest count of anything else (nodes, steps, iterations, samples): beyond it an array or a loop
#: of that length does not fit in memory or time; 1e20 passed as a count is a typo.
MAX_COUNT = 10**8
_MODE_NUMBER_NAMES = ("k", "n", "n_modes")


def check_mode_number(k, name: str = "k", maximum: int | None = None) -> int:
    """Mode number (or any count), a positive integer 1 <= k <= ``maximum``.

    ``maximum`` defaults to :data:`MAX_MODE_NUMBER` for mode numbers (``name`` k, n or n_modes) and
    to :data:`MAX_COUNT` for other counts (n_quadrature, max_iter, ...).  Integral floats (2.0) are
    accepted; booleans, strings, None and non-integral or absurd values (1.5, 1e20) are not.
    """
    if maximum is None:
        maximum = MAX_MODE_NUMBER if name in _MODE_NUMBER_NAMES else MAX_COUNT
    allowed = f"a positive integer 1 <= {name} <= {maximum}"
    if isinstance(k, (bool, np.bool_)):
        raise ValueError(f"{name} = {k!r} is not allowed; allowed: {allowed}")
    if not isinstance(k, numbers.Integral):
        if isinstance(k, numbers.Real) and np.isfinite(k) and float(k).is_integer() and 1 <= k <= maximum:
            return int(k)
        raise ValueError(f"{name} = {k!r} is not allowed; allowed: {allowed}")
    if not 1 <= k <= maximum:
        raise ValueError(f"{name} = {k!r} is not allowed; allowed: {allowed}")
    return int(k)


def check_nonnegative(name: str, value):
    """A finite real number >= 0 (scalar or array)."""
    allowed = f"{name} >= 0 and finite"
    arr = check_finite(name, value, allowed)
    if np.any(arr < 0):
        raise reject(name, _describe(arr, arr < 0), allowed)
    return arr


def options_or_default(options, cls, name: str = "options"):
    """``options`` if it is an instance of the frozen options class ``cls``, ``cls()`` (its defaults) for None;
    else ValueError naming ``name``."""
    if options is None:
        return cls()
    if not isinstance(options, cls):
        raise reject(name, repr(options), f"a {cls.__name__} instance or None")
    return options


def check_positive(name: str, value):
    """A finite real number > 0 (scalar or array)."""
    allowed = f"{name} > 0 and finite"
    arr = check_finite(name, value, allowed)
    if np.any(arr <= 0):
        raise reject(name, _describe(arr, arr <= 0), allowed)
    return arr


def check_choice(name: str, value, choices):
    """One of a fixed set of strings."""
    if value not in choices:
        raise ValueError(f"{name} = {value!r} is not allowed; allowed: one of {', '.join(map(repr, choices))}")
    return value


def check_conventions(conventions, name: str = "forcing_conventions", every: bool = False) -> list:
    """The forcing conventions a study computes, checked.

    Parameters
    ----------
    conventions : sequence of str
        Distinct values of :data:`FORCING_CONVENTIONS`, at least one (a list or tuple, not a string).
    name : str
        The parameter's name in the error message.
    every : bool
        Require every convention of :data:`FORCING_CONVENTIONS` (in any order).

    Returns
    -------
    list of str
        ``conventions`` as a list, in the order given.

    Raises
    ------
    ValueError
        Naming ``name``, the value and what is allowed.
    """
    if isinstance(conventions, str) or not conventions or len(set(conventions)) != len(conventions):
        raise reject(name, repr(conventions), f"a non-empty list of distinct values of {FORCING_CONVENTIONS}")
    for conv in conventions:
        check_choice(name, conv, FORCING_CONVENTIONS)
    if every and set(conventions) != set(FORCING_CONVENTIONS):
        raise reject(name, repr(conventions), f"both of {FORCING_CONVENTIONS}")
    return list(conventions)


@dataclass(frozen=True)
class BeltParameters:
    """Non-dimensional parameters of the Kelvin-viscoelastic belt (eqs. 6, 12-14).

    Parameters
    ----------
    Ee : float
        Elastic non-linearity parameter E_e = E_0 A / T (eq. 13), >= 0.
    Ev : float
        Viscous parameter E_v = eta sqrt(A / (rho T L^2)) (eq. 14), >= 0.
    e1 : float
        Eccentricity of the right pulley over the span length, >= 0.
    r1 : float
        Radius of the right pulley over the span length, > 0; the excitation frequency is
        Omega = gamma / r1 (eq. 6, no slip).
    forcing_convention : {"derived", "printed"}
        Amplitude of the eccentricity forcing: derived from the boundary motion (2), or eq. (5)
        as printed (twice as large). See the errata chapter.
    kelvin : {"partial", "material"}
        The Kelvin law: the paper's partial time derivative of the strain (eq. 12, the default) or the
        material derivative d/dtau + gamma d/dxi (:data:`KELVIN_LAWS`); every model of the package
        follows it (see the ``material_law`` chapter).
    """

    #: The paper's pulley eccentricity and radius over the span length (Figs. 2-6; sec. 4 swaps them in
    #: its text, the errata chapter says why these are right).  The only place they are typed.
    E1_PAPER: ClassVar[float] = 0.00083
    R1_PAPER: ClassVar[float] = 0.0733

    Ee: float
    Ev: float = 0.0
    e1: float = E1_PAPER
    r1: float = R1_PAPER
    forcing_convention: str = "derived"
    kelvin: str = "partial"

    @classmethod
    def paper(cls, Ee, Ev=0.0, e1=None, r1=None, forcing_convention: str = "derived",
              kelvin: str = "partial") -> "BeltParameters":
        """The paper's belt with E_e, E_v given; ``e1``/``r1`` None (e.g. from a notebook's parameters
        cell or the CLI) take :attr:`E1_PAPER` / :attr:`R1_PAPER`."""
        return cls(Ee=Ee, Ev=Ev, e1=cls.E1_PAPER if e1 is None else e1, r1=cls.R1_PAPER if r1 is None else r1,
                   forcing_convention=forcing_convention, kelvin=kelvin)

    def __post_init__(self):
        for name in ("Ee", "Ev", "e1"):
            value = getattr(self, name)
            if np.ndim(value) != 0:
                raise ValueError(f"{name} = {value!r} is not allowed; allowed: a scalar {name} >= 0")
            object.__setattr__(self, name, float(check_nonnegative(name, value)))
        if np.ndim(self.r1) != 0:
            raise ValueError(f"r1 = {self.r1!r} is not allowed; allowed: a scalar r1 > 0")
        object.__setattr__(self, "r1", float(check_positive("r1", self.r1)))
        check_choice("forcing_convention", self.forcing_convention, FORCING_CONVENTIONS)
        check_choice("kelvin", self.kelvin, KELVIN_LAWS)


def check_speed_span(gamma_span, name: str = "gamma_span") -> tuple:
    """A span of forced speeds (lo, hi), 0 < lo < hi < 1, as two floats.

    Parameters
    ----------
    gamma_span : (float, float)
    name : str
        The parameter's name in the error message.

    Returns
    -------
    (float, float)

    Raises
    ------
    ValueError
        If ``gamma_span`` is not two numbers with 0 < lo < hi < 1 (the message names it).
    """
    try:
        lo, hi = (float(v) for v in gamma_span)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {gamma_span!r} is not allowed; allowed: two speeds (lo, hi) with "
                         "0 < lo < hi < 1") from None
    check_gamma([lo, hi], name=name)
    if not 0.0 < lo < hi:
        raise ValueError(f"{name} = {gamma_span!r} is not allowed; allowed: 0 < lo < hi < 1")
    return lo, hi


def check_params(params, name: str = "params") -> BeltParameters:
    """A :class:`BeltParameters` instance (the ranges of its fields are checked when it is made)."""
    if not isinstance(params, BeltParameters):
        raise reject(name, repr(params), "a BeltParameters instance")
    return params
