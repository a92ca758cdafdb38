"""The common form of a branch result: the names every response curve of beltvib answers to.

Every result that holds steady states along the transport speed (harmonic balance, the DNS sweep, the single-mode
and the multi-mode theory) derives from :class:`BranchResult`. It gives them one set of names beside their own
fields: ``speeds``, ``amplitudes`` (with ``amplitude_quantity`` saying which quantity), ``stability``, ``folds``,
``converged``, ``levels``, ``to_csv(path)`` and ``summary()``.
"""
from __future__ import annotations

import abc
from typing import ClassVar

import numpy as np

from . import readout

__all__ = ["BranchResult", "REQUIRED", "SUMMARY_KEYS"]

#: the names every branch result has (the base gives ``speeds``, ``amplitudes``, ``stability``, ``summary``)
REQUIRED = ("speeds", "amplitudes", "stability", "folds", "converged", "levels", "to_csv", "summary")
#: the keys of :meth:`BranchResult.summary`
SUMMARY_KEYS = ("quantity", "n_points", "peak", "peak_gamma", "peak_at_end", "lower_fold", "upper_fold", "folds",
                "converged", "levels")


def _defines(cls, name):
    """``name`` is an attribute, method or (dataclass) field annotation of ``cls`` or of a class it derives from."""
    return any(name in vars(k) or name in vars(k).get("__annotations__", {}) for k in cls.__mro__)


class BranchResult(abc.ABC):
    """The common interface of a response curve (a mixin for the frozen result dataclasses).

    Attributes
    ----------
    speeds : (n,) ndarray
        The transport speed gamma of each point (the class's ``gamma``).
    amplitudes : ndarray
        The amplitude of each point, of the quantity named by ``amplitude_quantity``; the shape of ``stability``.
    amplitude_quantity : str
        Which quantity ``amplitudes`` holds, e.g. "midspan w" (max_tau |w(1/2, tau)|, the Galerkin displacement
        w at midspan) or "alpha_k" (the modal amplitude of the single-mode theory).
    stability : ndarray of bool
        The stability of each point (the class's ``stable``).
    folds : (m,) ndarray
        The speeds of the folds, in the order the class lists them (each class says how they are found).
    converged : bool or None
        The success flag of the computation; None where the class has none.  ``SweepResult`` keeps its per-speed
        flags under this name (:meth:`summary` reads them as "every speed converged").
    levels : tuple
        The refinement levels computed ((N, H) of harmonic balance, M of the multi-mode theory); ``()`` where the
        curve was computed at one level (given, or a class with no refinement).

    Notes
    -----
    A subclass names the quantity (``amplitude_quantity``) and the field holding it (``_amplitude_field``) and
    defines ``folds``, ``converged``, ``levels`` (fields or properties) and ``to_csv``; a class that lacks one of
    :data:`REQUIRED` is refused when it is defined (TypeError).  :meth:`summary` reads the points by
    :func:`beltvib.numerics.readout.peak` and :func:`~beltvib.numerics.readout.fold_pair`; a subclass whose points
    are not branches in arclength order overrides ``_readout_points`` (and ``_fold_speeds``).
    """

    amplitude_quantity: ClassVar[str] = ""
    _amplitude_field: ClassVar[str] = "midspan_amplitude"

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        missing = [name for name in REQUIRED if not _defines(cls, name)]
        if missing or not cls.amplitude_quantity:
            raise TypeError(f"{cls.__name__} is not a complete BranchResult: it lacks "
                            f"{', '.join(missing) or 'amplitude_quantity'}")

    @property
    def speeds(self) -> np.ndarray:
        """(n,) the transport speed gamma of each point."""
        return np.asarray(self.gamma, dtype=float)

    @property
    def amplitudes(self) -> np.ndarray:
        """The amplitude of each point (the quantity of ``amplitude_quantity``)."""
        return np.asarray(getattr(self, self._amplitude_field), dtype=float)

    @property
    def stability(self) -> np.ndarray:
        """The stability of each point (bool, the shape of ``amplitudes``)."""
        return np.asarray(self.stable, dtype=bool)

    @abc.abstractmethod
    def to_csv(self, path_or_file):
        """Write the curve as CSV (fixed float format, deterministic bytes)."""

    def _readout_points(self):
        """What the read-outs of :mod:`beltvib.numerics.readout` take: the curve itself (gamma, branch, is_fold)."""
        return self

    def _fold_speeds(self):
        """(lower, upper): the primary fold pair (:func:`beltvib.numerics.readout.fold_pair`)."""
        pair = readout.fold_pair(self._readout_points(), amplitude=self._amplitude_field)
        return float(pair.lower), float(pair.upper)

    def _success(self):
        return None if self.converged is None else bool(self.converged)

    def summary(self) -> dict:
        """The curve in a few numbers.

        Returns
        -------
        dict
            ``quantity`` (``amplitude_quantity``), ``n_points``, ``peak``, ``peak_gamma``, ``peak_at_end`` (the
            largest amplitude over all points, :func:`beltvib.numerics.readout.peak`), ``lower_fold``,
            ``upper_fold`` (the primary fold pair, NaN where there is none), ``folds`` (tuple of every fold speed,
            ``folds``), ``converged`` (bool or None) and ``levels`` (tuple).
        """
        points = self._readout_points()
        kw = {} if isinstance(points, readout.Branches) else {"amplitude": self._amplitude_field}
        pk = readout.peak(points, **kw)
        lower, upper = self._fold_speeds()
        return {"quantity": self.amplitude_quantity, "n_points": int(np.size(self.speeds)),
                "peak": float(pk.value), "peak_gamma": float(pk.gamma), "peak_at_end": bool(pk.at_end),
                "lower_fold": lower, "upper_fold": upper, "folds": tuple(float(g) for g in self.folds),
                "converged": self._success(), "levels": tuple(self.levels)}
