"""beltvib.io.tables.write_csv: the bytes of Python's % formatting, header comments, atomic replacement."""
import io
import os

import numpy as np
import pytest

from beltvib.io.tables import format_column, write_csv, write_rows

EDGE = [0.0, -0.0, 1.0, -1.0, 10.0, 0.1, 1e-320, 5e-324, 1.7976931348623157e308, 1e100, 1e-100, 9.9999999999995e5,
        9.99999999999949e5, 2.5e-13, 123456789012.5, 0.5, 1.5, 2.5, 1e22, 1e23, 1e-22, 1e-23]


def _cells(col, fmt=None, **kw):
    return [bytes(r[r != 0]).decode() for r in format_column(np.asarray(col), fmt, **kw)]


@pytest.mark.parametrize("p", [0, 3, 6, 12, 13, 15, 17])
def test_float_cells_are_pythons_percent_format(p):
    rng = np.random.default_rng(p)
    x = np.concatenate([rng.standard_normal(20000) * 10.0 ** rng.integers(-40, 40, 20000), EDGE,
                        np.arange(1, 3000) * 0.5e-12,                              # decimal ties at 13 digits
                        (np.round(rng.random(3000) * 10**p) + 0.5) / 10**p])
    fmt = f"%.{p}e"
    assert _cells(x, fmt) == [fmt % v for v in x.tolist()]


def test_nonfinite_ints_bools_strings():
    x = np.array([np.nan, np.inf, -np.inf, 1.0])
    assert _cells(x) == ["nan", "inf", "-inf", "1.000000000000e+00"]
    assert _cells(x, nonfinite="nan") == ["nan", "nan", "nan", "1.000000000000e+00"]
    assert _cells(np.array([0, 7, -12, 10**15])) == ["0", "7", "-12", str(10**15)]
    assert _cells(np.array([True, False])) == ["1", "0"]
    assert _cells(np.array(["full", "a,b", 'say "x"'], dtype=object)) == ["full", '"a,b"', '"say ""x"""']
    assert _cells(np.array([0.25, 1.0]), "%.3f") == ["0.250", "1.000"]
    mixed = np.array([None, 0.5, 3, "x"], dtype=object)                     # like csv.DictWriter on dict rows
    assert _cells(mixed, float_format="%.6e") == ["", "5.000000e-01", "3", "x"]


def test_table_layout_and_comments():
    buf = io.StringIO()
    n = write_csv(buf, {"gamma": [0.1, 0.2], "stable": np.array([True, False]), "name": ["a", "b"]},
                  comments=["beltvib test: k=1", "second line"], float_format="%.6e")
    assert n == 2
    assert buf.getvalue() == ("# beltvib test: k=1\n# second line\ngamma,stable,name\n"
                              "1.000000e-01,1,a\n2.000000e-01,0,b\n")
    buf = io.StringIO()
    write_csv(buf, {"x": np.empty(0)})
    assert buf.getvalue() == "x\n"


def test_many_rows_span_blocks():
    x = np.linspace(0.0, 1.0, 200003)
    buf = io.StringIO()
    write_csv(buf, {"i": np.arange(x.size), "x": x})
    lines = buf.getvalue().splitlines()
    assert len(lines) == x.size + 1 and lines[-1] == f"{x.size - 1},{'%.12e' % x[-1]}"
    assert lines[100001] == f"100000,{'%.12e' % x[100000]}"


def test_atomic_replacement(tmp_path):
    path = tmp_path / "t.csv"
    write_csv(path, {"x": [1.0]})
    before = path.read_bytes()

    class Bad:
        def __str__(self):
            raise RuntimeError("cannot format")

    col = np.empty(3, dtype=object)
    col[:] = ["a", "b", Bad()]
    with pytest.raises(RuntimeError, match="cannot format"):
        write_csv(path, {"x": [1.0, 2.0, 3.0], "s": col})
    assert path.read_bytes() == before                      # the old table is intact
    assert sorted(os.listdir(tmp_path)) == ["t.csv"]        # and no temporary file is left
    write_csv(str(path), {"x": [2.0]})
    assert path.read_text() == "x\n2.000000000000e+00\n"
    assert oct(path.stat().st_mode & 0o777) == oct(0o666 & ~_umask())


def _umask():
    m = os.umask(0o022)
    os.umask(m)
    return m


@pytest.mark.parametrize("columns,kw,match", [
    ({}, {}, "columns"),
    ({"a": [1.0], "b": [1.0, 2.0]}, {}, "column 'b' has 2 rows"),
    ({"a": np.zeros((2, 2))}, {}, "shape"),
    ({"a": [1.0]}, {"comments": ["two\nlines"]}, "comment"),
    ({"a": [1.0]}, {"formats": {"b": "%d"}}, "formats"),
    ({"a": [1.0]}, {"nonfinite": "zero"}, "nonfinite"),
])
def test_invalid_input(columns, kw, match):
    with pytest.raises(ValueError, match=match):
        write_csv(io.StringIO(), columns, **kw)


def test_write_rows_is_dictwriter():
    import csv

    rows = [dict(k=1, model="full", x=0.25, y=float("nan")), dict(k=2, model="quasi-static", x=1e-20, z="a,b")]
    rows[0]["peak, MS"] = True
    keys = ["k", "model", "x", "y", "z", "peak, MS"]
    ref = io.StringIO()
    w = csv.DictWriter(ref, fieldnames=keys, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({kk: (f"{v:.6e}" if isinstance(v, float) else v) for kk, v in r.items()})
    out = io.StringIO()
    write_rows(out, rows, fieldnames=keys, float_format="%.6e")
    assert out.getvalue() == ref.getvalue()


def test_replace_into_is_atomic_and_cleans_up(tmp_path):
    """The one atomic writer: on failure the target keeps its old bytes and no temporary file is left."""
    from beltvib.io.tables import replace_into

    target = tmp_path / "out.csv"
    target.write_text("old\n")

    def failing(tmp):
        with open(tmp, "w") as fh:
            fh.write("half")
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        replace_into(target, failing)
    assert target.read_text() == "old\n" and sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]
    replace_into(target, lambda tmp: open(tmp, "w").write("new\n"))
    assert target.read_text() == "new\n" and sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]


def test_replace_into_writes_through_a_symlink_and_keeps_it(tmp_path):
    """Issue #20: a link was replaced by a regular file; now its target is replaced and the link stays."""
    from beltvib.io.tables import replace_into

    (tmp_path / "real").mkdir()
    real = tmp_path / "real" / "data.csv"
    real.write_text("old\n")
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    replace_into(link, lambda tmp: open(tmp, "w").write("new\n"))
    assert link.is_symlink() and real.read_text() == "new\n"
    dangling = tmp_path / "dangling.csv"
    dangling.symlink_to(tmp_path / "real" / "new.csv")
    replace_into(dangling, lambda tmp: open(tmp, "w").write("made\n"))
    assert dangling.is_symlink() and (tmp_path / "real" / "new.csv").read_text() == "made\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dangling.csv", "link.csv", "real"]


def test_write_csv_into_a_fifo_writes_in_place(tmp_path):
    """A FIFO (like /dev/stdout on a pipe) is written to, not replaced by a regular file."""
    import os
    import threading

    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(open(fifo).read()), daemon=True)
    reader.start()
    write_csv(fifo, {"x": np.array([1.0, 2.0])}, comments=["c"])
    reader.join(10)
    assert got == ["# c\nx\n1.000000000000e+00\n2.000000000000e+00\n"]
    assert fifo.is_fifo() and sorted(p.name for p in tmp_path.iterdir()) == ["pipe.csv"]
