"""Regenerate the golden files of tests/reference/ (``make references``): never part of a test run.

After a deliberate change of the numbers (say why in the commit).  The golden tests only compare
(``tests/studies/test_reproduction.py``, ``tests/studies/test_verdicts_golden.py``); this script computes the same
data the same way and writes it:

* reproduction: the cases of ``test_reproduction.CASES`` computed by ``test_reproduction.compute`` (each
  template's study function with its parameters) into a temporary folder, their ``GOLDEN`` files copied to
  ``tests/reference/<run>__<file>``;
* verdicts: every ``test_*`` function of ``test_verdicts_golden`` called (under both forcings where it takes
  ``conv``) with its ``compare`` replaced by a writer of ``tests/reference/verdicts_<name>.csv``.

Usage: ``.venv/bin/python tests/regenerate_references.py [reproduction] [verdicts]`` (default: both).  Prints
one line per file: changed or unchanged bytes.
"""
from __future__ import annotations

import csv
import inspect
import io
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
REFERENCE = HERE / "reference"


def _report(path: Path, data: bytes) -> None:
    old = path.read_bytes() if path.is_file() else None
    path.write_bytes(data)
    print(f"{path.relative_to(HERE.parent)}: {'unchanged' if old == data else 'new' if old is None else 'CHANGED'}")


def reproduction() -> None:
    import test_reproduction as t

    with tempfile.TemporaryDirectory() as tmp:
        for case in t.CASES:
            t.compute(case, Path(tmp) / case.name)
        for run, name, _ in t.GOLDEN:
            _report(REFERENCE / f"{run}__{name}", (Path(tmp) / run / name).read_bytes())


def _write(name, rows) -> None:
    """The writer that stands in for ``test_verdicts_golden.compare``: the format the comparison reads."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(list(rows[0]))
    for r in rows:
        w.writerow([f"{v:.12e}" if isinstance(v, float) else v for v in r.values()])
    _report(REFERENCE / f"verdicts_{name}.csv", buf.getvalue().encode())


def verdicts() -> None:
    import test_verdicts_golden as t

    t.compare = _write
    for name, fn in inspect.getmembers(t, inspect.isfunction):
        if not name.startswith("test_"):
            continue
        params = set(inspect.signature(fn).parameters)
        if params - {"conv"}:          # a test with fixtures (the no-write check) computes no reference
            continue
        if "conv" in params:
            for conv in t.FORCINGS:
                fn(conv)
        else:
            fn()


def main(argv) -> int:
    parts = argv or ["reproduction", "verdicts"]
    unknown = [p for p in parts if p not in ("reproduction", "verdicts")]
    if unknown:
        print(f"regenerate_references: error: {unknown[0]!r} is not allowed; allowed: reproduction, verdicts",
              file=sys.stderr)
        return 2
    sys.path[:0] = [str(HERE / "studies"), str(HERE)]
    REFERENCE.mkdir(exist_ok=True)
    for part in parts:
        {"reproduction": reproduction, "verdicts": verdicts}[part]()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
