"""The command line: CSV output that round-trips, one-line errors with exit status 2, help for every option."""
import subprocess
import sys

import numpy as np
import pytest

from beltvib import BeltParameters, ResponseCurve, response
from beltvib.cli import main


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
])
def test_bad_input_one_line_exit_2(args, needle):
    r = run("response", *args)
    assert r.returncode == 2
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and needle in err[0] and "allowed" in err[0], r.stderr


def test_help_explains_every_option():
    r = run("response", "--help")
    assert r.returncode == 0
    for opt in ("--Ee", "--Ev", "--e1", "--r1", "--gamma", "--k", "--model", "--viscous", "--forcing", "--csv", "--plot"):
        assert opt in r.stdout
    assert run("--help").returncode == 0 and "run" in run("--help").stdout


def test_run_unknown_target_is_a_clear_error():
    r = run("run", "no_such_notebook")
    assert r.returncode == 2 and "no_such_notebook" in r.stderr and "allowed" in r.stderr


def test_plot_option_writes_png(tmp_path):
    png = tmp_path / "r.png"
    assert main(["response", "--Ee", "400", "--Ev", "25", "--gamma", "0.1", "0.4", "61", "--csv", str(tmp_path / "r.csv"),
                 "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_console_script_installed():
    from pathlib import Path

    exe = Path(sys.executable).parent / "beltvib"
    assert exe.exists(), "pyproject's [project.scripts] entry is not installed"
    r = subprocess.run([str(exe), "response", "--Ee", "400", "--gamma", "0.2", "0.3", "3"], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.count("\n") == 5


def test_multimode_csv_matches_the_api(tmp_path):
    from beltvib import multimode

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
])
def test_multimode_bad_input_one_line_exit_2(args, needle):
    r = run("multimode", "--Ee", "400", *args)
    assert r.returncode == 2
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and needle in err[0] and "allowed" in err[0], r.stderr
