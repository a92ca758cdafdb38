"""The version of beltvib: the one place it is written (pyproject.toml reads it, ``beltvib --version`` prints it,
CITATION.cff and CHANGELOG.md must agree with it: tests/repository/test_packaging.py)."""
__version__ = "0.2.0"
