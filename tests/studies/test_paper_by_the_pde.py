"""The verdicts of the chapter "The paper judged by the PDE" (notebooks/paper_by_the_pde.md), recomputed at reduced
cost with the package: each test holds a verdict to the margin the chapter states, so it fails if the numbers cross it.

* Fig. 4 (E_e = 400, printed forcing, the errata's reading of the paper): the PDE's reduction for E_v = 25 lies more
  than the report's tolerance (1.5 percentage points, tests/studies/test_reproduction.py) above the paper's 40.3 % at
  every level of the undamped reference computed here, while the single-mode theory lies within it.
* Figs. 5-6: under the same E_v the PDE's damped midspan maximum at E_e = 1000 lies below that at E_e = 400, by more
  than the change of either from (12, 7) to (16, 9): the paper's "the amplitude increases as E_e increases" fails.
* The modal read-out: the PDE's alpha_1 at the damped peak lies below the single-mode alpha_1 (multiple scales
  overestimates the peak in the paper's own quantity).
"""
from __future__ import annotations

import numpy as np
import pytest

from beltvib import BeltParameters, response
from beltvib.studies.analysis import hb_states_at
from beltvib.studies.damping import reductions
from beltvib.solvers.harmonic_balance import continuation
from beltvib.studies.projection import modal_branches
from beltvib.model.printed import FIG4_REDUCTIONS_PCT
from beltvib.numerics.readout import peak
from beltvib.numerics.continuation import ContinuationOptions

pytestmark = pytest.mark.slow

PAPER_25 = FIG4_REDUCTIONS_PCT[0]   # sec. 4, Fig. 4, E_v = 25: the paper's stated reduction (compared with)
TOLERANCE_PP = 1.5       # the report's tolerance on the Fig. 4 reductions


def _backbone_end(p, levels, seed_gamma=0.26):
    """alpha_1 at gamma = 0.4 of the undamped backbone at each level, seeded as the chapter does."""
    coarse = continuation(p, (0.1, 0.4), n_modes=4, harmonics=3, stability="none")
    x = max(hb_states_at(coarse, seed_gamma), key=lambda s: s.midspan_amplitude).coefficients
    out = []
    for N, H in levels:
        c = continuation(p, (seed_gamma, 0.4), n_modes=N, harmonics=H, stability="none",
                         seed_states=[(seed_gamma, x)], options=ContinuationOptions(on_failure="raise"))
        x = c.coefficients[int(np.argmin(np.abs(c.gamma - seed_gamma)))]
        pk = peak(modal_branches(c))
        assert pk.at_end                                  # the undamped maximum sits at the end of the range
        out.append(pk.value)
    return out


def test_fig4_reduction_by_the_pde_differs_from_the_paper_where_the_single_mode_theory_reproduces_it():
    p0 = BeltParameters(Ee=400.0, Ev=0.0, forcing_convention="printed")
    p25 = BeltParameters(Ee=400.0, Ev=25.0, forcing_convention="printed")
    damped = peak(modal_branches(continuation(p25, (0.2, 0.3), n_modes=12, harmonics=7, stability="none"))).value
    refs = _backbone_end(p0, [(12, 7), (16, 9), (20, 11)])
    pde = [100.0 * (1.0 - damped / r) for r in refs]
    assert min(pde) - PAPER_25 > TOLERANCE_PP, pde
    ms = reductions(p0, [0.0, 25.0], np.linspace(0.1, 0.4, 3001))[0]
    assert abs(ms - PAPER_25) <= TOLERANCE_PP, ms
    # the PDE's undamped reference lies far above the single-mode backbone at every level
    ms_ref = float(np.nanmax(response(p0, [0.4]).amplitude))
    assert min(refs) > 1.2 * ms_ref, (refs, ms_ref)


def test_damped_maxima_of_the_pde_fall_with_Ee_beyond_the_truncation_change():
    peaks = {}
    for Ee in (400.0, 1000.0):
        p = BeltParameters(Ee=Ee, Ev=25.0)
        for N, H in ((12, 7), (16, 9)):
            c = continuation(p, (0.22, 0.28), n_modes=N, harmonics=H, stability="none")
            peaks[Ee, N] = peak(c).value
    resolution = max(abs(peaks[Ee, 16] / peaks[Ee, 12] - 1.0) for Ee in (400.0, 1000.0))
    drop = 1.0 - peaks[1000.0, 16] / peaks[400.0, 16]
    assert drop > 2.0 * resolution, (drop, resolution)
    # the single-mode theory says the opposite (the paper's claim)
    ms = {Ee: float(np.nanmax(response(BeltParameters(Ee=Ee, Ev=25.0), np.linspace(0.1, 0.4, 3001)).amplitude))
          for Ee in (400.0, 1000.0)}
    assert ms[1000.0] > ms[400.0]


def test_the_modal_amplitude_of_the_pde_lies_below_the_single_mode_peak():
    p = BeltParameters(Ee=400.0, Ev=25.0)
    pde = peak(modal_branches(continuation(p, (0.2, 0.3), n_modes=12, harmonics=7, stability="none"))).value
    ms = float(np.nanmax(response(p, np.linspace(0.2, 0.3, 2001)).amplitude))
    assert ms / pde - 1.0 > 0.05, (ms, pde)
