"""The shape of beltvib's API (issue #23 item 2), read from the source by ``ast``.

* no public function or method of a public class with more than :data:`MAX_PARAMETERS` parameters (``self``/``cls``
  not counted): a solver takes a problem (:class:`beltvib.model.problem.BeltProblem`) and one options object;
* no private name (``_x``, not a dunder) defined in one module of ``beltvib`` and used in another, by
  ``from m import _x`` or ``obj._x``, by the package or by the tests: what two modules share is public, with a
  docstring.

The exceptions that are left are listed below by (file, name): a new one fails, and so does an entry that is no
longer needed (the lists only shrink).  ``python tests/repository/test_api_shape.py`` prints today's findings.
"""
from __future__ import annotations

import ast
import functools
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "beltvib"
TESTS = ROOT / "tests"

#: At most this many parameters in a public signature.
MAX_PARAMETERS = 12

#: Public functions still over the limit: the studies behind the notebooks (their parameters are the notebooks'
#: settings; each should take a settings object as :mod:`beltvib.studies.hb` and :mod:`beltvib.studies.dns` do).
KNOWN_LARGE: set = set()

#: Private names still used across the package's modules (file using it, name): none left; a new one fails.
KNOWN_CROSS: set = set()

#: Private names of the package the tests still use (test file, name): none left; a new one fails.
KNOWN_TESTS: set = set()

#: Private modules (``beltvib/_version.py``) are imported by name: not a private name of a module's API.
PRIVATE_MODULES = {p.stem for p in PACKAGE.rglob("_*.py") if not p.name.startswith("__")}


def _n_parameters(fn) -> int:
    a = fn.args
    n = len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs)
    if a.args and a.args[0].arg in ("self", "cls"):
        n -= 1
    return n


def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def defined_private(tree) -> set:
    """The private names a module defines: functions, classes, assigned names and attributes, arguments."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            out.add(node.name)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            out.add(node.id)
        elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
            out.add(node.attr)
        elif isinstance(node, ast.arg):
            out.add(node.arg)
    return {n for n in out if _private(n)}


def private_uses(tree, local: set, package_private: set) -> set:
    """Private names of the package used in ``tree`` but not defined there (``self._x``/``cls._x`` excepted)."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith(("beltvib", ".")) or (
                isinstance(node, ast.ImportFrom) and node.level):
            out.update(a.name for a in node.names if _private(a.name) and a.name not in PRIVATE_MODULES)
        elif isinstance(node, ast.Attribute) and _private(node.attr):
            if isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"):
                continue
            if node.attr not in local and node.attr in package_private:
                out.add(node.attr)
    return out


@functools.lru_cache(maxsize=1)
def findings():
    """(large, cross, tests): the sets of (file, name) the rules find today."""
    modules = {p: ast.parse(p.read_text(encoding="utf-8")) for p in sorted(PACKAGE.rglob("*.py"))}
    defined = {p: defined_private(t) for p, t in modules.items()}
    package_private = set().union(*defined.values())
    large, cross, tests = set(), set(), set()
    for p, tree in modules.items():
        rel = p.relative_to(ROOT).as_posix()

        def visit(node, public, prefix=""):
            for child in ast.iter_child_nodes(node):
                if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    if public and not child.name.startswith("_") and _n_parameters(child) > MAX_PARAMETERS:
                        large.add((rel, prefix + child.name))
                elif isinstance(child, ast.ClassDef):
                    visit(child, public and not child.name.startswith("_"), prefix + child.name + ".")

        visit(tree, True)
        cross.update((rel, n) for n in private_uses(tree, defined[p], package_private))
    for p in sorted(TESTS.rglob("*.py")):
        tree = ast.parse(p.read_text(encoding="utf-8"))
        rel = p.relative_to(ROOT).as_posix()
        tests.update((rel, n) for n in private_uses(tree, defined_private(tree), package_private))
    return large, cross, tests


def _check(found, known, what):
    new, stale = sorted(found - known), sorted(known - found)
    assert not new, f"{what}: new {new} (make the name public with a docstring, or group the parameters)"
    assert not stale, f"{what}: fixed, remove from the list in tests/test_api_shape.py: {stale}"


def test_no_public_function_with_more_than_twelve_parameters():
    _check(findings()[0], KNOWN_LARGE, f"public functions with more than {MAX_PARAMETERS} parameters")


def test_no_private_name_used_across_modules():
    _check(findings()[1], KNOWN_CROSS, "private names used across beltvib's modules")


def test_the_tests_use_the_public_api():
    _check(findings()[2], KNOWN_TESTS, "private names of beltvib used by the tests")


def test_the_rules_see_what_they_should():
    """The checker on small sources: a large signature, an imported and an attribute private name (not self._x)."""
    tree = ast.parse("from beltvib.x import _a\n"
                     "def f(a, b, c, d, e, f, g, h, i, j, k, l, m): return obj._b, self._c, obj._local\n"
                     "_local = 1\n")
    assert private_uses(tree, defined_private(tree), {"_a", "_b", "_c", "_local"}) == {"_a", "_b"}
    assert _n_parameters(tree.body[1]) == 13


if __name__ == "__main__":
    for title, items in zip(("large", "cross-module private", "tests' private"), findings()):
        print(f"{title}: {len(items)}")
        for item in sorted(items):
            print("   ", *item)
