import os
import sys

import matplotlib

matplotlib.use("Agg")
os.environ.setdefault("CI", os.environ.get("CI", ""))


import numpy as np  # noqa: E402
import pytest  # noqa: E402


@pytest.fixture
def hb_from_multimode():
    """Harmonic balance seeded by a multi-mode state: ``solve(params, gamma, modes, B, N, H)`` projects
    v = sum_j 2 Re(psi_j B_j e^{i j theta}) (k = 1: mode j at harmonic j) on N sine modes, runs
    :func:`beltvib.solvers.harmonic_balance.periodic_state` with H harmonics from it and returns the converged state
    (with ``seed=True`` also the seed coefficients)."""
    from beltvib.solvers.harmonic_balance import periodic_state
    from beltvib.theory.multimode import sine_coefficients

    def solve(params, gamma, modes, B, N, H, n_quadrature=64, seed=False):
        X = sine_coefficients(modes, B, gamma, N, H, n_quadrature=n_quadrature)
        state = periodic_state(params, gamma, n_modes=N, harmonics=H, x0=X)
        assert state.converged
        return (state, X) if seed else state

    return solve


# A test run never writes a reference (issue #20): tests/reference/ is compared before and after the session; a
# change fails the run.  Regenerating them is `make references` (tests/regenerate_references.py), never a test.
_REFERENCE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "reference")


def _reference_snapshot():
    import hashlib

    out = {}
    for name in sorted(os.listdir(_REFERENCE)) if os.path.isdir(_REFERENCE) else []:
        path = os.path.join(_REFERENCE, name)
        with open(path, "rb") as fh:
            out[name] = (os.stat(path).st_mtime_ns, hashlib.sha256(fh.read()).hexdigest())
    return out


def pytest_sessionstart(session):
    session.config._beltvib_reference = _reference_snapshot()


def pytest_sessionfinish(session, exitstatus):
    before = getattr(session.config, "_beltvib_reference", None)
    after = _reference_snapshot()
    if before is not None and after != before:
        changed = sorted(n for n in set(before) | set(after) if before.get(n) != after.get(n))
        print(f"\nERROR: the test run wrote tests/reference/ ({', '.join(changed)}); a test run must never write a "
              "reference (regenerate with `make references`)", file=sys.stderr)
        session.exitstatus = 1


@pytest.fixture
def caption_fits():
    """``check(path, caption)``: the PNG at ``path`` records what it draws (beltvib.io.plotting.save_figure) and the
    caption names no line style, marker or area that the figure does not draw (caption_style_problems)."""
    from beltvib.io.plotting import caption_style_problems, read_drawn_styles

    def check(path, caption):
        drawn = read_drawn_styles(path)
        assert drawn is not None, f"{path}: no record of what it draws (not saved by save_figure)"
        problems = caption_style_problems(caption, drawn)
        assert not problems, f"{os.path.basename(str(path))}: " + "; ".join(problems)
        return drawn

    return check


def glue_figure_captions(template):
    """{glue key: caption text} of the ``{glue:figure}`` blocks of a notebook template (notebooks/NAME.md)."""
    import re

    path = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "notebooks", template)
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    out = {}
    for m in re.finditer(r"```\{glue:figure\} (\S+)\n(.*?)```", text, flags=re.S):
        body = [ln for ln in m.group(2).splitlines() if not ln.startswith(":")]
        out[m.group(1)] = " ".join(ln.strip() for ln in body if ln.strip())
    return out
