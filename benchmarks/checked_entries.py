"""The cost of the input checks: each checked public function of the formulas against its ``*_unchecked`` twin.

The slow flows call the closed forms once per speed and state (``theory.multimode`` with a scalar speed,
``theory.response`` with the whole grid), after their own entry points validated the inputs; this measures what
the checks would add there.  Usage: python benchmarks/checked_entries.py [--number 2000] [--repeat 5]
"""
import argparse
import timeit

import numpy as np

from beltvib import BeltParameters
from beltvib.model import excitation, modes
from beltvib.theory import coefficients as co


def cases(gamma):
    """{name: (checked call, unchecked call)} at the speed(s) ``gamma``."""
    p = BeltParameters.paper(400.0)
    e1, r1, xi0 = p.e1, p.r1, np.float64(0.0)
    return {
        "omega": (lambda: modes.omega(1, gamma), lambda: modes.omega_unchecked(1, gamma)),
        "forcing_shape": (lambda: excitation.forcing_shape(xi0, gamma, e1, r1, "derived"),
                          lambda: excitation.forcing_shape_unchecked(xi0, gamma, e1, r1, "derived")),
        "coefficients": (lambda: co.coefficients(1, gamma, "full", viscous="derived"),
                         lambda: co.coefficients_unchecked(1, gamma, "full", "derived")),
        "forcing": (lambda: co.forcing(1, gamma, e1, r1, convention="derived"),
                    lambda: co.forcing_unchecked(1, gamma, e1, r1, "derived")),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--number", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    for label, gamma in (("one speed", np.float64(0.25)), ("3001 speeds", np.linspace(0.1, 0.4, 3001))):
        print(f"{label}: microseconds per call (best of {a.repeat} x {a.number})")
        for name, (checked, unchecked) in cases(gamma).items():
            t = [min(timeit.repeat(f, number=a.number, repeat=a.repeat)) / a.number * 1e6 for f in (checked, unchecked)]
            print(f"  {name:15s} checked {t[0]:9.2f}  unchecked {t[1]:9.2f}  checks {t[0] - t[1]:9.2f} "
                  f"({t[0] / t[1]:5.1f} x)")


if __name__ == "__main__":
    main()
