"""The command line: CSV output that round-trips, one-line errors with exit status 2, help for every option."""
import importlib
import subprocess
import sys

import numpy as np
import pytest

from beltvib import BeltParameters, ResponseCurve, response
from beltvib.cli import main


def bookrun(*args):
    return subprocess.run([sys.executable, "-m", "bookrun", *args], capture_output=True, text=True, timeout=120)


def run(*args):
    return subprocess.run([sys.executable, "-m", "beltvib", *args], capture_output=True, text=True, timeout=120)


def test_response_csv_round_trip(tmp_path):
    out = tmp_path / "r.csv"
    assert main(["response", "--Ee", "400", "--Ev", "25", "--gamma", "0.1", "0.4", "31", "--csv", str(out)]) == 0
    g, amp, phase, stable = ResponseCurve.read_csv(out)
    ref = response(BeltParameters(Ee=400, Ev=25), np.linspace(0.1, 0.4, 31))
    np.testing.assert_allclose(g, ref.gamma, rtol=1e-11)
    np.testing.assert_allclose(amp, ref.amplitude, rtol=1e-11)
    np.testing.assert_array_equal(stable, ref.stable)


def test_response_to_stdout_in_subprocess():
    r = run("response", "--Ee", "800", "--gamma", "0.2", "0.3", "5", "--k", "1", "--model", "quasi-static",
            "--forcing", "printed")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].startswith("# beltvib response") and "forcing_convention=printed" in lines[0]
    assert lines[1].startswith("gamma,alpha_1") and len(lines) == 2 + 5


@pytest.mark.parametrize("args,needle", [
    (["--Ee", "-1"], "Ee = -1.0"),
    (["--Ee", "400", "--gamma", "0.1", "1.2", "5"], "gamma"),
    (["--Ee", "400", "--k", "0"], "k = 0"),
    (["--Ee", "400", "--r1", "0"], "r1 = 0.0"),
    (["--Ee", "nan"], "Ee = nan"),
    (["--Ee", "400", "--gamma", "0.1", "0.4", "zero"], "N = 'zero'"),
    (["--Ee", "400", "--gamma", "0.4", "0.1", "5"], "gamma = 0.4 0.1"),         # issue #20: reversed was accepted
    (["--Ee", "400", "--gamma", "0.2", "0.2", "5"], "gamma = 0.2 0.2"),
    (["--Ee", "400", "--gamma", "0.1", "0.4", "100000000"], "N = 100000000"),   # ... and no cap on N
])
def test_bad_input_one_line_exit_2(args, needle):
    r = run("response", *args)
    assert r.returncode == 2
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and needle in err[0] and "allowed" in err[0], r.stderr


def test_help_explains_every_option():
    r = run("response", "--help")
    assert r.returncode == 0
    for opt in ("--Ee", "--Ev", "--e1", "--r1", "--gamma", "--k", "--model", "--viscous", "--forcing", "--csv",
                "--plot"):
        assert opt in r.stdout
    assert run("--help").returncode == 0 and "{response,multimode}" in run("--help").stdout


def test_run_unknown_target_is_a_clear_error():
    r = bookrun("no_such_notebook")
    assert r.returncode == 2 and "no_such_notebook" in r.stderr and "allowed" in r.stderr


def test_plot_option_writes_png(tmp_path):
    png = tmp_path / "r.png"
    assert main(["response", "--Ee", "400", "--Ev", "25", "--gamma", "0.1", "0.4", "61",
                 "--csv", str(tmp_path / "r.csv"), "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_console_script_installed():
    from pathlib import Path

    exe = Path(sys.executable).parent / "beltvib"
    assert exe.exists(), "pyproject's [project.scripts] entry is not installed"
    r = subprocess.run([str(exe), "response", "--Ee", "400", "--gamma", "0.2", "0.3", "3"], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.count("\n") == 5


# --------------------------------------------------------------------------------------------------
# values typed as a user types them (-p), unknown parameters


@pytest.mark.parametrize("text,value", [("1e3", 1000.0), ("400", 400), ("0.5", 0.5), ("True", True), ("None", None),
                                        ("[0, 25]", [0, 25]), ("derived", "derived"), ("-3", -3)])
def test_parse_value_like_papermill(text, value):
    from bookrun.cli import parse_value

    got = parse_value(text)
    assert got == value and type(got) is type(value)


def test_p_1e3_arrives_as_the_float_1000(tmp_path):
    from runner_templates import manifest, template

    (tmp_path / "notebooks").mkdir()
    template(tmp_path / "notebooks" / "t.ipynb", "open('x.txt', 'w').write(repr(x) + ' ' + type(x).__name__)",
             "x = 400.0")
    m = manifest(tmp_path / "runs.yml", [])
    r = bookrun("--manifest", str(m), "t", "-p", "x", "1e3", "--output", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    (folder,) = [p for p in (tmp_path / "out").iterdir() if p.is_dir() and p.name.startswith("t__x-1000.0-")]
    assert (folder / "x.txt").read_text() == "1000.0 float"


@pytest.mark.parametrize("args,needles", [
    (["fig4_viscoelastic_Ee400", "-p", "ee", "600"], ["'ee'", "Ee"]),
    (["viscoelastic_damping", "-p", "Ev_value", "[0, 25]"], ["'Ev_value'", "Ev_values"]),
    (["viscoelastic_damping", "-p", "Ee", "abc"], ["Ee = 'abc'", "a number"]),
    (["viscoelastic_damping", "-p", "n_gamma", "1e3"], ["n_gamma = 1000.0", "an integer"]),
    (["viscoelastic_damping", "-y", "Ee: [1"], ["-y"]),
    (["viscoelastic_damping", "-p", "Ee", "nan"], ["Ee = nan", "finite"]),      # issue #20: failed in the kernel
    (["viscoelastic_damping", "-p", "Ee", "inf"], ["Ee = inf", "finite"]),
    (["viscoelastic_damping", "-p", "Ee", "1e400"], ["Ee = inf", "finite"]),
    (["viscoelastic_damping", "-p", "Ee", "-400"], ["Ee = -400.0", "Ee >= 0"]),
    (["viscoelastic_damping", "-p", "Ev_values", "[0, -25]"], ["Ev_values = -25.0", "Ev_values >= 0"]),
    (["viscoelastic_damping", "-p", "e1", "nan"], ["e1 = nan", "e1 >= 0"]),
    (["viscoelastic_damping", "-p", "r1", "0"], ["r1 = 0", "r1 > 0"]),
    (["viscoelastic_damping", "-p", "gamma_max", "1.5"], ["gamma_max = 1.5", "0 <= gamma < 1"]),
])
def test_run_bad_parameters_one_line_exit_2(args, needles, tmp_path):
    r = bookrun(*args, "--output", str(tmp_path / "out"))
    err = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(err) == 1, r.stderr
    assert all(n in err[0] for n in needles), err[0]
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


_ENTRY = "  - name: {name}\n    template: t.ipynb\n"


@pytest.mark.parametrize("text,needles", [
    ("runs:\n  - name: [a\n", ["YAML syntax error at line"]),
    ("- name: a\n  template: t.ipynb\n", ["a top-level list"]),
    ("runs:\n  a:\n    template: t.ipynb\n", ["'runs' as a dict"]),
    ("runs:\n  - just-a-string\n", ["runs entry 0 = 'just-a-string'"]),
    ("", ["an empty file"]),
    ("runs:\n  - name: a\n    template: [t.ipynb]\n", ["run 'a'", "template"]),
    ("runs:\n" + _ENTRY.format(name="'.'"), ["entry 0", "name = '.'"]),
    ("runs:\n" + _ENTRY.format(name="'..'"), ["entry 0", "name = '..'"]),
])
def test_malformed_manifest_one_line_exit_2_before_any_kernel(text, needles, tmp_path):
    """Issue #20: tracebacks, an empty file that ran nothing with exit 0, names '.'/'..' that executed and then
    failed when moved into place."""
    from runner_templates import template

    template(tmp_path / "t.ipynb", "open('ran.txt', 'w').write('ran')")
    m = tmp_path / "runs.yml"
    m.write_text(text)
    r = bookrun("--manifest", str(m), "--all", "--output", str(tmp_path / "out"))
    err = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(err) == 1 and "Traceback" not in r.stderr, r.stderr
    assert str(m) in err[0] or "runs.yml" in err[0], err[0]
    assert all(n in err[0] for n in needles), err[0]
    assert not list(tmp_path.rglob("ran.txt"))


def test_unreachable_scheduler_fails_fast_and_says_so(tmp_path, monkeypatch):
    """Issue #20: after Dask's 30 s timeout the run failed with "cannot write"."""
    import socket
    import time

    with socket.socket() as s:       # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    monkeypatch.delenv("BELTVIB_SCHEDULER", raising=False)
    t0 = time.monotonic()
    r = bookrun("viscoelastic_damping", "--scheduler", f"tcp://127.0.0.1:{port}", "--output", str(tmp_path / "o"))
    _one_line_2(r, "--scheduler", "unreachable")
    assert time.monotonic() - t0 < 20 and "cannot write" not in r.stderr
    monkeypatch.setenv("BELTVIB_SCHEDULER", f"127.0.0.1:{port}")
    _one_line_2(bookrun("viscoelastic_damping", "--output", str(tmp_path / "o")), "BELTVIB_SCHEDULER", "unreachable")
    _one_line_2(bookrun("viscoelastic_damping", "--scheduler", "nonsense", "--output", str(tmp_path / "o")),
                "--scheduler", "tcp://host:8786")


def test_yaml_overrides_read_floats_as_yaml_1_2(tmp_path):
    from bookrun.cli import _yaml_parameters

    assert _yaml_parameters("Ee: 1e3\nEv_values: [0, 2.5e1]") == {"Ee": 1000.0, "Ev_values": [0, 25.0]}


# --------------------------------------------------------------------------------------------------
# the CLI keeps its promise: one line, exit 2, checked before computing


def _one_line_2(r, *needles):
    err = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(err) == 1 and "Traceback" not in r.stderr, r.stderr
    assert all(n in err[0] for n in needles), err[0]


def test_csv_into_a_directory_or_a_missing_folder(tmp_path):
    _one_line_2(run("response", "--Ee", "400", "--csv", str(tmp_path)), "--csv", "folder")
    _one_line_2(run("response", "--Ee", "400", "--csv", str(tmp_path / "no" / "r.csv")), "--csv", "does not exist")
    (tmp_path / "file").write_text("")
    _one_line_2(run("response", "--Ee", "400", "--csv", str(tmp_path / "file" / "r.csv")), "--csv")


def test_csv_through_a_link_to_stdout_prints_and_keeps_the_link(tmp_path):
    """Issue #20: the atomic writer replaced whatever stood at --csv (a link, /dev/stdout) by a regular file."""
    link = tmp_path / "out.csv"
    link.symlink_to("/dev/stdout")
    r = run("response", "--Ee", "400", "--gamma", "0.2", "0.3", "3", "--csv", str(link))
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[1].startswith("gamma,alpha_1") and len(r.stdout.splitlines()) == 2 + 3
    assert link.is_symlink() and sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]


def test_csv_and_plot_through_links_to_files_keep_the_links(tmp_path):
    (tmp_path / "real").mkdir()
    for name in ("r.csv", "p.png"):
        (tmp_path / "real" / name).write_text("old")
        (tmp_path / name).symlink_to(tmp_path / "real" / name)
    r = run("response", "--Ee", "400", "--gamma", "0.2", "0.3", "3", "--csv", str(tmp_path / "r.csv"),
            "--plot", str(tmp_path / "p.png"))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "r.csv").is_symlink() and (tmp_path / "p.png").is_symlink()
    assert (tmp_path / "real" / "r.csv").read_text().startswith("# beltvib response")
    assert (tmp_path / "real" / "p.png").read_bytes()[:4] == b"\x89PNG"
    assert sorted(p.name for p in (tmp_path / "real").iterdir()) == ["p.png", "r.csv"]


def test_csv_to_dev_stdout_prints_and_leaves_it_a_link():
    """``--csv /dev/stdout``: the CSV on stdout; /dev/stdout stays what it was (as root it became a file)."""
    import os

    before = os.lstat("/dev/stdout")
    r = run("multimode", "--Ee", "400", "--Ev", "25", "--M", "0", "--n-gamma", "11", "--csv", "/dev/stdout")
    assert r.returncode == 0, r.stderr
    assert any(line.startswith("branch,gamma") for line in r.stdout.splitlines())
    after = os.lstat("/dev/stdout")
    assert (after.st_mode, after.st_ino) == (before.st_mode, before.st_ino)


def test_csv_to_dev_stdout_redirected_to_a_file_for_appending_keeps_its_lines(tmp_path):
    """``... --csv /dev/stdout >> log``: appended to the file behind stdout, which is not replaced by a rename."""
    log = tmp_path / "log.txt"
    log.write_text("first line\n")
    with open(log, "a") as fh:
        r = subprocess.run([sys.executable, "-m", "beltvib", "response", "--Ee", "400", "--gamma", "0.2", "0.3", "3",
                            "--csv", "/dev/stdout"], stdout=fh, stderr=subprocess.PIPE, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    lines = log.read_text().splitlines()
    assert lines[0] == "first line" and lines[2].startswith("gamma,alpha_1") and len(lines) == 1 + 2 + 3
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.txt"]


def test_unwritable_output_of_run(tmp_path):
    (tmp_path / "file").write_text("")
    _one_line_2(bookrun("fig3_full_vs_quasistatic", "--output", str(tmp_path / "file")), "--output", "a folder")
    _one_line_2(bookrun("fig3_full_vs_quasistatic", "--output", str(tmp_path / "file" / "sub")), "--output")


def test_plot_format_checked_before_computing(tmp_path, monkeypatch, capsys):
    response_module = importlib.import_module("beltvib.theory.response")

    def boom(*a, **k):
        raise AssertionError("computed before the plot file was checked")

    monkeypatch.setattr(response_module, "response", boom)
    for plot, needle in (("r.jpg", ".png, .svg, .pdf"), (str(tmp_path), "folder"), (str(tmp_path) + "/", "folder"),
                         (str(tmp_path / "no" / "r.png"), "does not exist")):
        assert main(["response", "--Ee", "400", "--csv", str(tmp_path / "r.csv"), "--plot", plot]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--plot" in err[0] and needle in err[0], err
    assert not (tmp_path / "r.csv").exists()


def test_plot_without_extension_says_where_it_went(tmp_path, capsys):
    assert main(["response", "--Ee", "400", "--gamma", "0.1", "0.4", "11", "--csv", str(tmp_path / "r.csv"),
                 "--plot", str(tmp_path / "curve")]) == 0
    err = capsys.readouterr().err
    assert f"plot written to {tmp_path / 'curve.png'}" in err and "extension .png added" in err
    assert (tmp_path / "curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["curve.png", "r.csv"]   # no temporary files left


@pytest.mark.parametrize("args,needle", [
    (["--Ee", "400", "--viscous", "paper"], "--viscous"),
    (["--Ee", "400", "--model", "full", "--viscous", "derived"], "--model full"),
    (["--Ee", "400", "--gamma", "0.1", "0.4", "1e3"], "N = '1e3'"),
    (["--Ee", "400", "--gamma", "0.1", "0.4", "0"], "N = 0"),
    (["--Ee", "400", "--gamma", "0.1", "0.4", "2.0"], "N = '2.0'"),
])
def test_response_inconsistent_options(args, needle):
    _one_line_2(run("response", *args), needle)


def test_viscous_with_quasi_static_is_fine(tmp_path):
    assert main(["response", "--Ee", "400", "--model", "quasi-static", "--viscous", "paper", "--gamma", "0.2", "0.3",
                 "3", "--csv", str(tmp_path / "r.csv")]) == 0


def test_ctrl_c_is_one_line_exit_130(monkeypatch, capsys, tmp_path):
    response_module = importlib.import_module("beltvib.theory.response")

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(response_module, "response", interrupted)
    assert main(["response", "--Ee", "400", "--csv", str(tmp_path / "r.csv")]) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "interrupted" in err[0]
    assert not list(tmp_path.iterdir())


def test_csv_written_whole_or_not_at_all(tmp_path, monkeypatch):
    """A failure while writing leaves the previous CSV as it was (temporary file, then rename)."""
    out = tmp_path / "r.csv"
    out.write_text("previous\n")

    def broken(self, fh):
        fh.write("half")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(ResponseCurve, "to_csv", broken)
    assert main(["response", "--Ee", "400", "--gamma", "0.2", "0.3", "3", "--csv", str(out)]) == 2
    assert out.read_text() == "previous\n" and [p.name for p in tmp_path.iterdir()] == ["r.csv"]


def test_paper_defaults_come_from_belt_parameters():
    import dataclasses
    from pathlib import Path

    import beltvib.cli
    from beltvib.cli import build_parser

    defaults = {f.name: f.default for f in dataclasses.fields(BeltParameters)}
    args = build_parser().parse_args(["response", "--Ee", "400"])
    assert args.e1 == defaults["e1"] and args.r1 == defaults["r1"]
    source = Path(beltvib.cli.__file__).read_text()
    assert repr(defaults["e1"]) not in source and repr(defaults["r1"]) not in source


def test_run_help_documents_the_runner_options():
    r = bookrun("--help")
    for opt in ("--force", "--serial", "--workers", "--scheduler", "BELTVIB_SCHEDULER", "-y", "_failed"):
        assert opt in r.stdout, opt


def test_multimode_csv_matches_the_api(tmp_path):
    from beltvib.theory import multimode

    out = tmp_path / "m.csv"
    assert main(["multimode", "--Ee", "400", "--Ev", "25", "--span", "0.2", "0.3", "--n-gamma", "21", "--M", "1",
                 "--csv", str(out)]) == 0
    ref = multimode.continuation(BeltParameters(Ee=400, Ev=25), (0.2, 0.3), M=1, n_gamma=21)
    text = out.read_text()
    assert text.startswith("# beltvib multimode: k=1 M=1 modes=1 3") and "converged=1" in text.splitlines()[0]
    rows = [line for line in text.splitlines() if not line.startswith("#")]
    assert rows[0].split(",")[:3] == ["branch", "gamma", "midspan_amplitude"] and len(rows) == 1 + ref.gamma.size
    data = np.genfromtxt(rows, delimiter=",", names=True)
    np.testing.assert_allclose(data["midspan_amplitude"], ref.midspan_amplitude, rtol=1e-11)
    np.testing.assert_array_equal(data["is_fold"].sum(), ref.folds.size)


@pytest.mark.parametrize("args,needle", [
    (["--M", "-1"], "M = -1"),
    (["--M", "16"], "M = 16"),
    (["--span", "0.2", "1.0"], "gamma_span"),
    (["--span", "0.2", "x"], "span"),
    (["--k", "0"], "k = 0"),
    (["--Ev", "-3"], "Ev = -3.0"),
    (["--n-gamma", "1"], "n_gamma = 1"),
    (["--kelvin", "maxwell"], "kelvin"),
    (["--csv", "/no/such/folder/m.csv"], "--csv"),
    (["--viscous", "paper"], "--viscous = 'paper'"),        # issue #20: ignored, yet the header said viscous=paper
])
def test_multimode_bad_input_one_line_exit_2(args, needle):
    r = run("multimode", "--Ee", "400", *args)
    assert r.returncode == 2
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and needle in err[0] and "allowed" in err[0], r.stderr
