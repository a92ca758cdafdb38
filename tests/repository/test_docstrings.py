"""Docstrings for users (issue 23 item 6): short module docstrings, no timings or commit hashes in the code's
docstrings and comments, working examples, and pointers to the book that lead to a real section."""
import ast
import doctest
import importlib
import io
import re
import tokenize
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FOLDERS = ("beltvib", "bookrun")
#: a module docstring says what the module holds and how to use it; derivations belong in the book
MAX_MODULE_DOCSTRING_LINES = 50
BOOK_PAGE = ROOT / "book" / "methods.md"
BOOK_TITLE = "How the solvers work"

# a measured duration: a number with a unit of time ("12.5 s of CPU", "80 ms", "3 minutes"; a bare "s" only
# before CPU or wall, since s is also a symbol of the formulas), or a speed-up ("4.5 x faster")
TIMING = re.compile(r"\b\d+(?:\.\d+)?\s?(?:ms|µs|us|sec|seconds?|mins?|minutes?|hours?)\b"
                    r"|\b\d+(?:\.\d+)?\s?s (?:of )?(?:CPU|cpu|wall)\b"
                    r"|\b\d+(?:\.\d+)?\s?(?:x|times) (?:faster|slower)\b", re.I)
# a git commit: 7 to 40 hex digits holding at least one letter and one digit (not a word, not a plain number)
COMMIT_HASH = re.compile(r"\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,40}\b")


def _sources():
    return sorted(p for folder in FOLDERS for p in (ROOT / folder).rglob("*.py"))


def _module_name(path):
    rel = path.relative_to(ROOT).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def texts(source: str):
    """(line, text) of every docstring (module, class, function) and every comment of a Python source."""
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            doc = ast.get_docstring(node, clean=False)
            if doc:
                yield getattr(node, "lineno", 1), doc
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            yield tok.start[0], tok.string


def offending(source: str):
    """The timings and commit hashes quoted in the docstrings and comments of ``source``: (line, match)."""
    return [(line, m.group(0)) for line, text in texts(source) for rx in (TIMING, COMMIT_HASH)
            for m in rx.finditer(text)]


def test_the_check_finds_timings_and_hashes_and_spares_formulas():
    bad = ('"""Doc: the curve takes 80 s of CPU, 12.5 ms per step, 3 minutes in all."""\n'
           "x = 1  # measured at 894f39c, 4.5 x faster\n"
           "def f():\n    '''Two seconds.  2 seconds.'''\n")
    assert sorted(m for _, m in offending(bad)) == sorted(["80 s of CPU", "12.5 ms", "3 minutes", "2 seconds",
                                                           "894f39c", "4.5 x faster"])
    good = ('"""D = 3 E_e m_2k / (4 s), h = 2s + 1, decade 1234567, 1e-5, the cafe, fail in seconds."""\n'
            "y = 2  # rate h omega <= 0.5, 2h - 1 cos\n")
    assert offending(good) == []


@pytest.mark.parametrize("path", _sources(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_no_timings_or_commit_hashes_in_docstrings_and_comments(path):
    found = offending(path.read_text(encoding="utf-8"))
    assert found == [], f"timings or commit hashes (line, text): {found}; performance claims belong in benchmarks/"


@pytest.mark.parametrize("path", _sources(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_module_docstrings_are_short(path):
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8")), clean=False) or ""
    assert len(doc.splitlines()) <= MAX_MODULE_DOCSTRING_LINES, (
        f"the module docstring has {len(doc.splitlines())} lines (at most {MAX_MODULE_DOCSTRING_LINES}): say what "
        f"the module holds and how to use it, and move derivations to the book ({BOOK_PAGE.name})")


def _book_sections():
    text = BOOK_PAGE.read_text(encoding="utf-8")
    return re.findall(r"^#+ (.+)$", text, re.M)


def test_docstrings_name_the_book_page_and_its_sections_as_they_are():
    """A docstring that sends the reader to "How the solvers work", section "X", finds that page and section."""
    sections = _book_sections()
    assert sections[0] == BOOK_TITLE
    pointer = re.compile(re.escape(BOOK_TITLE) + r'",?\s+(?:section\s+)?"([^"]+)"')
    named, missing = 0, []
    for path in _sources():
        text = path.read_text(encoding="utf-8")
        for m in pointer.finditer(text):
            named += 1
            if m.group(1) not in sections:
                missing.append(f"{path.relative_to(ROOT).as_posix()}: {m.group(1)!r}")
    assert named >= 8 and missing == [], missing


@pytest.mark.parametrize("module", ["beltvib.solvers.galerkin", "beltvib.solvers.harmonic_balance",
                                    "beltvib.theory.multimode", "beltvib.theory.coefficients"])
def test_the_module_examples_run(module):
    """The Examples of a module docstring are doctests (the module's own docstring only)."""
    mod = importlib.import_module(module)
    tests = doctest.DocTestFinder(recurse=False).find(mod)
    assert tests and tests[0].examples, f"{module} has no example in its docstring"
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    for t in tests:
        runner.run(t)
    assert runner.summarize(verbose=False).failed == 0
