"""Where a build's time goes: per-run wall and kernel CPU, the build's summary (makespan, sum of CPU,
efficiency, slowest runs), the 8-minute warning and the budget; the kernel's environment (BELTVIB_IN_BUILD,
glibc malloc thresholds of its own, not the Dask nanny's)."""
import io
import json
import math
import subprocess
import sys

import nbformat
import pytest
from runner_templates import WRITER, WRITER_PARAMS, manifest, template

from bookrun import executor, kernel
from bookrun import runs as runs_module
from bookrun.cache import last_build
from bookrun.runs import OverBudget, Run, RunFailed, execute
from bookrun.timings import BOOK_BUDGET_S, BuildSummary, RunTiming


class _Clock:
    """A fake ``time.perf_counter`` for the runner: a fake run moves it on by its wall time."""

    def __init__(self):
        self.now = 1000.0

    def __call__(self):
        return self.now


@pytest.fixture
def fake_build(monkeypatch, tmp_path):
    """A build whose runs take the wall and kernel CPU the test says, without kernels, on a fake clock."""
    clock = _Clock()
    monkeypatch.setattr(runs_module, "_clock", clock)
    plans = {}

    def fake_payload(spec):
        seconds, cpu = plans[spec["name"]]
        clock.now += seconds
        nb = nbformat.v4.new_notebook()
        nb.metadata["beltvib"] = {"inputs_hash": spec["inputs"]["hash"]}
        files = {f"{spec['name']}.ipynb": nbformat.writes(nb).encode(),
                 f"{spec['name']}/inputs.json": json.dumps(spec["inputs"]).encode()}
        return {"name": spec["name"], "status": "ok", "error": None, "package": runs_module.cache.package_hash(),
                "files": files, "seconds": seconds, "cpu": cpu, "runner_cpu": 0.5}

    monkeypatch.setattr(executor, "_execute_payload", fake_payload)
    t = template(tmp_path / "t.ipynb", WRITER, WRITER_PARAMS)

    def build(runs: dict, **kw):
        plans.clear()
        plans.update(runs)
        log = io.StringIO()
        err = None
        try:
            execute([Run(n, t, {"x": float(i)}, 60) for i, n in enumerate(runs)], output=tmp_path / "out", log=log,
                    force=True, **kw)
        except RunFailed as exc:
            err = exc
        return log.getvalue(), err

    return build


def test_summary_of_a_fake_two_run_build(fake_build, tmp_path):
    log, err = fake_build({"a": (100.0, (90.0, 5.0)), "b": (50.0, (40.0, 2.0))})
    assert err is None, log
    s = last_build(tmp_path / "out")
    # serial: one slot, the runs one after the other; makespan = 100 + 50 s, CPU = 95 + 42 s
    assert s.slots == 1 and s.makespan == pytest.approx(150.0) and s.cpu == pytest.approx(137.0)
    assert s.user == pytest.approx(130.0) and s.sys == pytest.approx(7.0)
    assert s.efficiency == pytest.approx(137.0 / 150.0)
    assert [r.name for r in s.slowest()] == ["a", "b"]
    assert [(r.start, r.end) for r in sorted(s.runs, key=lambda r: r.name)] == [(0.0, 100.0), (100.0, 150.0)]
    lines = log.splitlines()
    made = next(ln for ln in lines if ln.startswith("bookrun: makespan"))
    assert "makespan 150.0 s (2 min 30 s) on 1 slot(s)" in made and "run CPU 137.0 s (user 130.0, sys 7.0)" in made
    assert "efficiency 91 %" in made
    assert "bookrun: slowest: a 100.0 s, b 50.0 s" in lines
    table = [ln.split() for ln in lines if ln.startswith("  a ") or ln.startswith("  b ")]
    assert table == [["a", "100.0", "95.0", "90.0", "5.0", "95%", "0", "100", "this", "process"],
                     ["b", "50.0", "42.0", "40.0", "2.0", "84%", "100", "150", "this", "process"]]
    assert not any("WARNING" in ln for ln in lines)
    # kept in the durations file: the runs (the scheduler's next estimates) and the build
    data = json.loads((tmp_path / "out" / ".durations.json").read_text())
    assert data["version"] == 2 and data["runs"]["a"]["seconds"] == 100.0 and data["runs"]["b"]["user"] == 40.0
    assert data["last_build"]["makespan"] == 150.0 and data["last_build"]["runs"] == ["a", "b"]
    assert runs_module.cache.expected_seconds(tmp_path / "out", [Run("a", tmp_path), Run("b", tmp_path)]) == \
        {"a": 100.0, "b": 50.0}


def test_a_run_whose_cpu_is_unknown_is_named_not_counted():
    s = BuildSummary(runs=(RunTiming("a", 10.0, 6.0, 2.0), RunTiming("b", 4.0)), slots=2, makespan=10.0)
    assert s.cpu == 8.0 and s.unmeasured == 1 and s.efficiency == pytest.approx(8.0 / 20.0)
    assert "1 run(s) not measured" in "\n".join(s.lines())
    assert math.isnan(BuildSummary(runs=(RunTiming("b", 4.0),), slots=1, makespan=4.0).efficiency)


def test_eight_minute_warning_line(fake_build):
    log, err = fake_build({"a": (BOOK_BUDGET_S + 1.0, (1.0, 0.0))})
    assert err is None        # a warning, not a failure
    warn = [ln for ln in log.splitlines() if "WARNING" in ln]
    assert warn == ["bookrun: WARNING: the runs took 8 min 01 s, over the budget of 8 min 00 s (issue #14: a "
                    "clean build under 8 minutes); the table above shows which runs grew or waited for a core"]
    log, err = fake_build({"a": (BOOK_BUDGET_S - 1.0, (1.0, 0.0))})
    assert err is None and "WARNING" not in log


def test_budget_fails_the_build(fake_build):
    log, err = fake_build({"a": (30.0, (1.0, 0.0)), "b": (31.0, (1.0, 0.0))}, budget=60.0)
    assert isinstance(err, OverBudget) and "61.0 s, over the budget of 60 s" in str(err)
    assert "WARNING: the runs took 1 min 01 s, over the budget of 1 min 00 s;" in log
    log, err = fake_build({"a": (30.0, (1.0, 0.0))}, budget=60.0)
    assert err is None and "WARNING" not in log
    for bad in (0, -1.0, "60", True):
        with pytest.raises(ValueError, match="budget = "):
            execute([], budget=bad)


def test_durations_file_of_version_1_still_read(tmp_path):
    (tmp_path / ".durations.json").write_text(json.dumps({"a": 12.5, "b": 3}))
    assert runs_module.cache.expected_seconds(tmp_path, [Run("a", tmp_path), Run("b", tmp_path), Run("c", tmp_path,
                                                                                                    cost=7.0)]) \
        == {"a": 12.5, "b": 3.0, "c": 7.0}
    assert last_build(tmp_path) is None


def test_kernel_environment():
    env = executor.kernel_environment({"MALLOC_TRIM_THRESHOLD_": "65536", "OPENBLAS_NUM_THREADS": "4", "X": "y"})
    simd = {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR", "OPENBLAS_CORETYPE": "Haswell"} \
        if kernel.cpu_has_avx2() else {}
    assert env == {"X": "y", "OPENBLAS_NUM_THREADS": "4", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
                   "NUMEXPR_NUM_THREADS": "1", "BELTVIB_IN_BUILD": "1", "MALLOC_MMAP_THRESHOLD_": "33554432",
                   "MALLOC_TRIM_THRESHOLD_": "536870912", **simd}
    # the pin of the CPU-dispatched code paths gives way to the caller's own (the CI's run with AVX2 off keeps it)
    own = executor.kernel_environment({"NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4", "OPENBLAS_CORETYPE": "Prescott"})
    assert own["NPY_DISABLE_CPU_FEATURES"] == "X86_V3 X86_V4" and own["OPENBLAS_CORETYPE"] == "Prescott"


def test_the_cpu_pin_follows_the_cpus_flags(tmp_path, monkeypatch):
    """AVX2 and FMA both among the flags of /proc/cpuinfo: pinned; either missing, or no file: not pinned."""
    for flags, has in (("fpu sse4_2 avx fma avx2 bmi2", True), ("fpu sse4_2 avx avx2", False),
                       ("fpu sse4_2 fma", False)):
        f = tmp_path / "cpuinfo"
        f.write_text(f"processor\t: 0\nmodel name\t: x\nflags\t\t: {flags}\n\nprocessor\t: 1\n")
        assert kernel.cpu_has_avx2(str(f)) is has
    assert kernel.cpu_has_avx2(str(tmp_path / "missing")) is False
    for has in (True, False):
        monkeypatch.setattr(kernel, "cpu_has_avx2", lambda has=has: has)
        env = executor.kernel_environment({})
        assert ("OPENBLAS_CORETYPE" in env and "NPY_DISABLE_CPU_FEATURES" in env) is has
    assert executor.BUILD_ENV == "BELTVIB_IN_BUILD" and "BELTVIB_IN_BUILD" in executor.__doc__


ENV_PROBE = """
import os, time
with open("env.json", "w") as fh:
    json_text = repr({k: os.environ.get(k) for k in ("BELTVIB_IN_BUILD", "MALLOC_TRIM_THRESHOLD_", "OMP_NUM_THREADS",
                                                     "MALLOC_MMAP_THRESHOLD_")})
    fh.write(json_text)
t = time.process_time()
while time.process_time() - t < x:
    sum(range(1000))
"""


@pytest.mark.parametrize("workers", [1, 2])
def test_the_kernel_is_told_it_runs_in_a_build_and_its_cpu_is_measured(tmp_path, monkeypatch, workers):
    """Serial and on Dask (whose nanny sets MALLOC_TRIM_THRESHOLD_=65536 in its workers): the kernel sees
    BELTVIB_IN_BUILD=1 and the runner's malloc thresholds, not the nanny's; its CPU (a busy loop of 1 s) is
    measured."""
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "65536")
    monkeypatch.delenv("BELTVIB_IN_BUILD", raising=False)
    t = template(tmp_path / "t.ipynb", ENV_PROBE, "x = 0.0")
    runs = [Run("busy", t, {"x": 1.0}, 120), Run("idle", t, {"x": 0.0}, 120)]
    log = io.StringIO()
    execute(runs, output=tmp_path / "out", log=log, workers=workers)
    for name in ("busy", "idle"):
        seen = (tmp_path / "out" / name / "env.json").read_text()
        assert seen == ("{'BELTVIB_IN_BUILD': '1', 'MALLOC_TRIM_THRESHOLD_': '536870912', 'OMP_NUM_THREADS': '1', "
                        "'MALLOC_MMAP_THRESHOLD_': '33554432'}")
    s = last_build(tmp_path / "out")
    by = {r.name: r for r in s.runs}
    assert s.slots == workers and s.unmeasured == 0
    assert by["busy"].cpu >= 1.0 and by["busy"].cpu >= by["idle"].cpu + 0.7, log   # the loop's second counted
    assert by["busy"].cpu < by["busy"].seconds + 1.0
    assert (by["busy"].worker or "").startswith("tcp://") == (workers == 2)
    assert "bookrun: makespan" in log.getvalue() and "bookrun: slowest: " in log.getvalue()


def test_cli_budget_and_timings(tmp_path):
    t = template(tmp_path / "t.ipynb", WRITER, WRITER_PARAMS)
    m = manifest(tmp_path / "runs.yml", [{"name": "w", "template": t.name}])
    out = str(tmp_path / "out")

    def cli(*args):
        return subprocess.run([sys.executable, "-m", "bookrun", "--manifest", str(m), "--output", out, *args],
                              capture_output=True, text=True, timeout=120)

    r = cli("--timings")
    assert r.returncode == 2 and "no build recorded" in r.stderr
    r = cli("--all", "--budget", "0.001")
    assert r.returncode == 1 and "over the budget of 0.001 s" in r.stderr, r.stderr
    assert "bookrun: WARNING: the runs took" in r.stderr
    r = cli("--timings")
    assert r.returncode == 0 and "bookrun: makespan" in r.stdout and "\n  w " in r.stdout, r.stdout
    assert cli("--timings", "--budget", "0.001").returncode == 1
    assert cli("--all", "--budget", "-5").returncode == 2
