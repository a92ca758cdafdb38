"""Lines of the Python sources at most 120 characters (issue 23 item 6): characters of the decoded text, not bytes."""
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
MAX_LENGTH = 120
FOLDERS = ("beltvib", "bookrun", "tests", "benchmarks")

#: Files that still have longer lines, each being edited on another branch when this test was written: the lead
#: removes an entry once that branch is merged and the file's lines are short (test_allow_list_is_not_stale says
#: when). Do not add entries: shorten the line instead.
ALLOWED_LONG_LINES = {
    "tests/book/test_browser.py",                        # 8 long lines; on another branch (issue 23)
    "tests/studies/test_maps.py",                           # 2 long lines; on another branch (maps)
    "benchmarks/harmonic_balance.py",               # 1 long line; on another branch (harmonic balance)
    "benchmarks/harmonic_balance_convergence.py",   # 3 long lines; on another branch (harmonic balance)
}


def _sources():
    return sorted(p for folder in FOLDERS for p in (ROOT / folder).rglob("*.py"))


def long_lines(path, max_length=MAX_LENGTH):
    """(line number, length) of each line of ``path`` (UTF-8) longer than ``max_length`` characters."""
    text = Path(path).read_text(encoding="utf-8")
    return [(i, len(line)) for i, line in enumerate(text.splitlines(), start=1) if len(line) > max_length]


def test_the_sources_are_found():
    names = {p.relative_to(ROOT).as_posix() for p in _sources()}
    assert {"beltvib/theory/multimode.py", "bookrun/__main__.py", "tests/repository/test_line_length.py",
            "benchmarks/simulate.py"} <= names


def test_lines_at_most_120_characters():
    found = {}
    for p in _sources():
        name = p.relative_to(ROOT).as_posix()
        if name not in ALLOWED_LONG_LINES and long_lines(p):
            found[name] = long_lines(p)
    assert not found, f"lines longer than {MAX_LENGTH} characters (line, length): {found}"


@pytest.mark.parametrize("name", sorted(ALLOWED_LONG_LINES))
def test_allow_list_is_not_stale(name):
    """An allowed file that exists and has no long line any more must leave the allow-list."""
    path = ROOT / name
    assert path.is_file() and long_lines(path), (f"{name} has no line over {MAX_LENGTH} characters: remove it "
                                                 "from ALLOWED_LONG_LINES")


def test_the_check_counts_characters_not_bytes(tmp_path):
    """A line of 120 non-ASCII characters (240 bytes) passes, 121 ASCII characters fail."""
    f = tmp_path / "x.py"
    f.write_text("é" * 120 + "\n" + "x" * 121 + "\n", encoding="utf-8")
    assert long_lines(f) == [(2, 121)]
