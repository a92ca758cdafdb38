"""The errata data: every verdict's numerical check agrees with its verdict."""
import numpy as np
import pytest

from beltvib.studies import errata

# Nothing is computed at import (collection) time: the verdicts are data, their checks run inside the
# tests, so one failing check is one failed test, not a collection error that hides every other result.
CHECKED = [v for v in errata.VERDICTS if v.check is not None]


@pytest.fixture(scope="module")
def rows():
    """The evaluated table, computed once for the tests that need it (inside a test, not at import)."""
    return errata.table()


def test_fields_and_kinds():
    rows = errata.table(evaluate=False)
    labels = [r["equation"] for r in rows]
    for needed in ("(5)", "(15)", "(35)", "(45)", "(56)", "(57)", "(58)", "(59)", "(62)", "(63)"):
        assert needed in labels
    assert all(r["verdict"] in errata.KINDS for r in rows)
    assert all(r["discrepancy"] is None for r in rows)
    with pytest.raises(ValueError, match="verdict"):
        errata.Verdict("(1)", "", "", "maybe", "")


def test_table_evaluates_every_check():
    rows = errata.table()
    assert [r["discrepancy"] is not None for r in rows] == [v.check is not None for v in errata.VERDICTS]


@pytest.mark.parametrize("verdict", CHECKED, ids=lambda v: v.equation)
def test_check_matches_verdict(verdict):
    row = {"equation": verdict.equation, "verdict": verdict.verdict}
    d = verdict.check()
    assert np.isfinite(d)
    if row["verdict"] == "correct":
        assert d < 1e-10, f"{row['equation']} marked correct but differs by {d}"
    else:
        assert d > 1e-3, f"{row['equation']} marked {row['verdict']} but agrees to {d}"


def test_forcing_printed_is_twice_derived():
    assert errata.verdict_for("(5)").check() == pytest.approx(1.0, abs=1e-12)


def test_quasi_static_c3_agrees_with_papers_own_viscous_treatment():
    from beltvib.model import printed
    from beltvib.theory.coefficients import coefficients

    g = np.linspace(0.05, 0.9, 30)
    co = coefficients(1, g, "quasi-static", method="quadrature", viscous="paper")
    m, w = co.m2k.real, co.omega
    c3 = ((3 * 400 * m) ** 2 + (2 * w * 25 * m) ** 2) / 64
    np.testing.assert_allclose(printed.c3_quasi_static(1, g, 400, 25), c3, rtol=1e-12)


def test_verdict_checks_and_their_validation():
    """Moved from test_correction (the (66)-(72) checks now live in beltvib.studies.errata)."""
    from beltvib.studies.errata import VERDICT_CHECKS, verdict_check

    assert verdict_check("(71) n = 3k") == 1.0
    assert verdict_check("normalization") < 1e-10
    assert verdict_check("(71) printed") > 1.0
    assert len(VERDICT_CHECKS) == 9
    with pytest.raises(ValueError, match="label = '(73)'".replace("(", r"\(").replace(")", r"\)")):
        verdict_check("(73)")


def test_every_verdict_names_existing_callable_solver_code(rows):
    assert all(r["implemented_by"].startswith("beltvib.") for r in rows)
    for v in errata.VERDICTS:
        assert v.implemented_by, v.equation
        assert callable(errata.target(v.implemented_by)), v.implemented_by
    with pytest.raises(ValueError, match="implemented_by"):
        errata.target("theory.response.no_such_function")
    with pytest.raises(ValueError, match="implemented_by"):
        errata.target("no_such_module.f")


def test_verdict_counts_cover_every_row(rows):
    counts = errata.verdict_counts(rows)
    assert sum(counts.values()) == len(rows) and counts["correct"] > counts["error"] > 0


def test_derived_coefficients_are_the_solvers():
    """errata._derived evaluates response.py, so a change of the solver's D moves the (53) check."""
    import importlib
    from unittest import mock

    resp = importlib.import_module("beltvib.theory.response")

    assert errata.verdict_for("(53)").check() < 1e-10
    orig = resp.SlowFlowCoefficients.D
    with mock.patch.object(resp.SlowFlowCoefficients, "D", property(lambda self: 1.01 * orig.fget(self))):
        assert errata.verdict_for("(53)").check() > 5e-3


def test_first_order_28_is_affected_by_the_3_to_1_resonance():
    """The sentence under (28): the 3k part of N(v_0) is secular at O(eps) (<f_1, psi_3k> != 0 at every speed), and
    the consistent first order (beltvib.theory.multimode, M = 1) moves the single-mode (M = 0) peak by per cents."""
    from beltvib import BeltParameters
    from beltvib.theory import multimode
    from beltvib.studies.errata import verdict_check

    (v,) = [v for v in errata.VERDICTS if v.equation == "sec. 3, (28)"]
    assert (v.verdict == "error" and "unaffected" not in v.evidence
            and v.implemented_by == "theory.multimode.continuation")
    assert verdict_check("internal resonance") > 0.05
    p = BeltParameters(Ee=400.0, Ev=25.0)
    peaks = [np.max(multimode.continuation(p, (0.2, 0.3), M=M, n_gamma=101).midspan_amplitude) for M in (0, 1)]
    assert abs(peaks[1] / peaks[0] - 1) > 0.01


def _outside_math_and_code(text):
    """The parts of a cell a reader sees as plain text: outside $...$ and outside `code`."""
    import re

    return re.sub(r"`[^`]*`", " ", " ".join(text.split("$")[::2]))


@pytest.mark.parametrize("verdict", errata.VERDICTS, ids=lambda v: f"{v.equation}-{v.printed[:12]}")
def test_formulas_are_tex_between_dollars(verdict):
    """Every formula is TeX in $...$: balanced dollars, no bare '|', no ASCII power/subscript in the plain text."""
    import re

    for field in ("printed", "derived", "evidence", "measure"):
        text = getattr(verdict, field)
        assert text.count("$") % 2 == 0, (field, text)
        assert "|" not in text, (field, text)            # \lvert, \rvert: a '|' splits a Markdown table cell
        plain = _outside_math_and_code(text)
        assert not re.search(r"[A-Za-z0-9)}]\^|\b[A-Za-z]+_[A-Za-z0-9{]|\b(gamma|omega|psi|Omega|xi|tau|conj)\b",
                             plain), (field, plain)


def test_markdown_table_renders_every_row_as_math(rows):
    md = errata.markdown_table(rows)
    body = md.strip().splitlines()
    assert body[0] == "```{container} errata" and body[-1] == "```"
    table = body[1:-1]
    assert len(table) == len(rows) + 2
    n_cols = len(errata.MARKDOWN_COLUMNS)
    for line in table:   # every row has exactly the columns: no '|' escaped into a cell split
        assert line.startswith("| ") and line.endswith(" |") and line.count(" | ") == n_cols - 1, line
    assert "(56) with $E_v^2$<br>**correct**" in md and "*Code:* `beltvib.theory.response.cubic_coefficients`" in md
    checked = [r for r in rows if r["discrepancy"] is not None]
    assert md.count("*Discrepancy:*") == len(checked) and f"{checked[0]['discrepancy']:.2e}" in md
    assert r"$m_{2k} = -\tfrac14\pi^4k^4(3 + 2\gamma^2 + 3\gamma^4)$" in md
    # a stray '|' (e.g. from a verdict written by hand) is made safe, not passed through
    safe = errata.markdown_cell(r"a|b $|x|$")
    assert "|" not in safe.replace(r"\vert", "") and safe.count(r"\vert") == 2
