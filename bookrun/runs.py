"""Execute the papermill manifest (``runs.yml``): atomic outputs, a content cache, Dask.

The runner in modules named for what they hold: :mod:`bookrun.templates` (the template text and its
parameters cell), :mod:`bookrun.manifest` (runs.yml, :class:`Run`, the repository paths), :mod:`bookrun.cache`
(the content hash and the decision to execute or reuse), :mod:`bookrun.executor` (one run in a temporary
folder, serially or on Dask), :mod:`bookrun.kernel` (what a kernel learns from the runner's environment, for the
notebooks to pass to the package) and this module (:func:`execute`: the build, its progress lines, moving each
run into place).  Every name of ``__all__`` is importable from here.

Each run names a template under ``notebooks/`` (``.ipynb``, or MyST Markdown ``.md`` that jupytext converts
to ``.ipynb`` at run time), the parameters to inject and an output name.  The
executed notebook goes to ``<output>/<name>.ipynb`` and its working directory (figures, CSV) is
``<output>/<name>/``; the folder also holds ``parameters.json`` (the parameters of the run, sorted JSON)
and ``inputs.json`` (the content hash of its inputs, the cache key).

Never lose a result
    A run executes in a temporary folder; only a run that succeeded is moved into place, by renames
    (:func:`_commit`).  A failed or interrupted run leaves the previous output as it was; its notebook goes
    to ``<output>/_failed/<name>.ipynb`` (with its working folder beside it) and one line names the failing
    cell.  A run fails if papermill raises or if the executed notebook records an exception in
    ``metadata.papermill.exception``; :func:`execute` raises :class:`RunFailed` after trying every run.

Parameters are checked before anything runs
    The template's cell tagged ``parameters`` is parsed with :mod:`ast` (literal assignments only,
    :func:`template_parameters`); a name it does not define is an error with the close matches, and a value
    must have the type of the default (:func:`check_parameters`).  The runner injects the parameters itself
    (papermill's own inspection warns falsely about names whose comment holds an ``=``).

Content cache
    A run is re-executed only if the hash of its inputs changed (:func:`run_inputs`): the template's bytes,
    its parameters, the package source ``beltvib/**/*.py``, ``requirements.txt``, the runs.yml entry, and the
    ``beltvib`` and matplotlib configuration the kernel itself imports; or if a file it wrote is missing or
    changed (``<name>/outputs.json`` holds their sha256).  The reason is printed (which input or output
    changed).  ``force=True`` (``--force``) re-executes.

Timings
    Every executed run reports its wall time and its kernel's CPU; at the end the build prints them, its
    makespan, the sum of CPU and the efficiency (:mod:`bookrun.timings`), a WARNING line over
    :data:`~bookrun.timings.BOOK_BUDGET_S`, and records them in ``<output>/.durations.json``; ``budget`` makes a
    slower build fail (:class:`OverBudget`).

Parallel runs
    Runs to execute are independent: with ``workers > 1`` they run on a ``dask.distributed``
    ``LocalCluster`` (one single-threaded worker process per core, ``OPENBLAS_NUM_THREADS=1``), or on an
    existing cluster at ``scheduler`` (``BELTVIB_SCHEDULER``).  A worker executes a run in a temporary folder
    of its own and sends back the files; the client checks them and moves them into place, so serial and
    Dask runs write the same bytes, and a cluster needs no shared file system (only the same environment:
    a worker whose ``beltvib`` source differs from the client's fails the run).
"""
from __future__ import annotations

import dataclasses
import os
import re
import shutil
import sys
import time
import uuid
from pathlib import Path

from . import cache
from .cache import Decision, plan, run_inputs
from .executor import binder_url, run_on_dask, run_serially
from .manifest import (DEFAULT_OUTPUT, FAILED_FOLDER, MANIFEST, PACKAGE_DIR, REPO_ROOT, REQUIREMENTS, STAGING_FOLDER,
                       Run, RUN_NAME, repo_relative, canonical_json, find_run, load_manifest)
from .templates import TEMPLATE_SUFFIXES, template_text, check_parameters, template_parameters
from .timings import BOOK_BUDGET_S, BuildSummary, RunTiming

__all__ = [  # the runner's API, from the modules it is split into
    "Run", "RunFailed", "OverBudget", "Decision", "load_manifest", "find_run", "execute", "plan", "check_output",
    "template_parameters", "check_parameters", "run_inputs", "canonical_json",
    "DEFAULT_OUTPUT", "REPO_ROOT", "PACKAGE_DIR", "REQUIREMENTS", "MANIFEST", "FAILED_FOLDER", "TEMPLATE_SUFFIXES",
]


_clock = time.perf_counter     # the build's clock (makespan, start and end of each run)


def check_output(path, option: str = "output") -> Path:
    """The output folder ``path``, created if needed; a ValueError naming ``option`` if it is a file or cannot be
    created or written."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{option} = {str(path)!r} is not allowed; allowed: a folder (this is a file)")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"{option} = {str(path)!r} is not allowed; allowed: a folder that can be created "
                         f"({exc.strerror})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise ValueError(f"{option} = {str(path)!r} is not allowed; allowed: a writable folder")
    return path


class RunFailed(RuntimeError):
    """A notebook run raised, or papermill recorded an exception."""


class OverBudget(RunFailed):
    """Every run succeeded, but the build's makespan exceeded the ``budget`` given to :func:`execute`."""


# --------------------------------------------------------------------------------------------------
# moving a run into place


def _write_tree(root: Path, files: dict) -> None:
    for rel, data in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _clean_stale_staging(output: Path) -> None:
    """Remove staging folders left by a killed runner (their process is gone)."""
    staging = output / STAGING_FOLDER
    for p in staging.glob("*") if staging.is_dir() else []:
        m = re.match(r".*-(\d+)-[0-9a-f]{8}(\.old)?$", p.name)
        if m and not _pid_alive(int(m.group(1))):
            shutil.rmtree(p, ignore_errors=True)


def _commit(output: Path, name: str, files: dict) -> Path:
    """Move a run's files into ``output`` as ``<name>.ipynb`` and ``<name>/``, replacing the previous run.

    The files are written to ``<output>/.staging/`` (same file system) and moved by renames: the folder
    first, the notebook last (``os.replace``).  The cache only trusts a notebook and folder whose input
    hashes agree, so a crash between the two renames is seen as an incomplete output and executed again.
    """
    staging = output / STAGING_FOLDER
    staging.mkdir(parents=True, exist_ok=True)
    stage = staging / f"{name}-{os.getpid()}-{uuid.uuid4().hex[:8]}"
    _write_tree(stage, files)
    final_dir, final_nb = output / name, output / f"{name}.ipynb"
    old = stage.with_name(stage.name + ".old")
    if final_dir.exists():
        os.rename(final_dir, old)
    if (stage / name).exists():
        os.rename(stage / name, final_dir)
    os.replace(stage / f"{name}.ipynb", final_nb)
    shutil.rmtree(old, ignore_errors=True)
    shutil.rmtree(stage, ignore_errors=True)
    return final_nb


def _save_failed(output: Path, name: str, files: dict) -> Path:
    failed = output / FAILED_FOLDER
    failed.mkdir(parents=True, exist_ok=True)
    return _commit(failed, name, files)


def _spec(decision: Decision, output: Path) -> dict:
    run = decision.run
    return {"name": run.name, "template_text": template_text(run.template),
            "template_path": repo_relative(run.template),
            "parameters": dict(run.parameters), "timeout": run.timeout, "inputs": decision.inputs,
            "command": run.command or f"python -m bookrun {run.name}", "binder": binder_url(run.template),
            "staging": str(Path(output).resolve() / STAGING_FOLDER)}


def _show(path: Path) -> str:
    """``path`` relative to the current folder if it lies below it, else absolute."""
    path = Path(os.path.abspath(path))
    cwd = Path.cwd()
    return path.relative_to(cwd).as_posix() if path.is_relative_to(cwd) else str(path)


class _Build:
    """Collects results, moves them into place and prints one line per event, each event line with the
    progress of the whole build (how many runs are running, done, failed and waiting)."""

    def __init__(self, output: Path, decisions, log, package_hash: str):
        self.output, self.log, self.package_hash = output, log, package_hash
        self.total = len(decisions)
        self.index = {d.run.name: i for i, d in enumerate(decisions, 1)}
        self.done, self.failed = [], []
        self.to_execute = sum(1 for d in decisions if d.execute)
        self.running, self.finished, self.n_done = set(), set(), 0
        self.timings, self.slots = [], 1          # RunTiming of each executed run; worker threads (run_on_dask sets it)
        self.t0 = _clock()             # reset by execute() when the runs start
        self.first_start, self.last_end, self.starts = None, None, {}
        # seconds each run to execute is expected to take (last duration, else the runs.yml hint): longest first
        self.expected = cache.expected_seconds(output, [d.run for d in decisions if d.execute])

    def summary(self) -> BuildSummary:
        """The build so far: its executed runs' timings, its slots, its makespan (start of execution to the last
        result) and the time to its first run."""
        return BuildSummary(runs=tuple(self.timings), slots=self.slots, makespan=self.last_end or 0.0,
                            startup=self.first_start)

    def say(self, name, text):
        print(f"[{self.index[name]}/{self.total}] {name}: {text}", file=self.log, flush=True)

    def progress(self) -> str:
        waiting = self.to_execute - len(self.running) - self.n_done - len(self.failed)
        return (f"  (build: {len(self.running)} running, {self.n_done} done, {len(self.failed)} failed, "
                f"{waiting} waiting)")

    def started(self, name, where: str = "") -> None:
        now = _clock() - self.t0
        self.starts.setdefault(name, now)
        self.first_start = now if self.first_start is None else min(self.first_start, now)
        if name not in self.finished:      # a worker's "running" event may arrive after the result
            self.running.add(name)
        self.say(name, f"running{where}{self.progress()}")

    def finish(self, result: dict) -> None:
        name, files = result["name"], result["files"]
        if result["status"] == "ok" and result["package"] != self.package_hash:
            why = ("the beltvib source changed while the run executed" if result["package"] == "changed during the run"
                   else "the worker's beltvib source differs from this one (same environment needed)")
            result = {**result, "status": "failed", "error": (None, None, why)}
        self.last_end = _clock() - self.t0
        if result.get("seconds") is not None:
            cpu = result.get("cpu")
            timing = RunTiming(name=name, seconds=float(result["seconds"]), user=cpu[0] if cpu else None,
                               sys=cpu[1] if cpu else None, runner=result.get("runner_cpu"),
                               worker=result.get("worker"),
                               status=result["status"], start=self.starts.get(name), end=self.last_end)
            self.timings.append(timing)
            cache.record_run(self.output, timing)
        self.running.discard(name)
        self.finished.add(name)
        if result["status"] == "ok":    # with the sha256 of every file: a file edited or deleted later re-executes
            files = {**files, f"{name}/{cache.OUTPUTS_FILE}": cache.output_digests(files)}
            path = _commit(self.output, name, files)
            self.done.append(path)
            self.n_done += 1
            self.say(name, f"done in {result['seconds']:.1f} s -> {_show(path)}{self.progress()}")
            return
        path = _save_failed(self.output, name, files) if f"{name}.ipynb" in files else None
        cell, count, line = result["error"] or (None, None, "")
        where = (f"cell {cell}" + (f" (In [{count}])" if count is not None else "")) if cell is not None else "no cell"
        kept = "previous output kept" if (self.output / f"{name}.ipynb").exists() else "no previous output"
        word = "INTERRUPTED" if result["status"] == "interrupted" else "FAILED"
        self.failed.append(f"{name} ({where}: {line})")
        self.say(name, f"{word} at {where}: {line}; failed notebook: {_show(path) if path else '(none)'}; {kept}"
                 f"{self.progress()}")


def execute(runs, output=DEFAULT_OUTPUT, *, force=False, workers=1, scheduler=None, log=sys.stderr,
            source_dir=PACKAGE_DIR, requirements=REQUIREMENTS, budget=None) -> list[Path]:
    """Execute ``runs`` whose inputs changed (all with ``force``); raise :class:`RunFailed` if any failed.

    Every run is attempted.  Runs whose inputs are unchanged (:func:`plan`) are reused.  The others run
    serially (``workers=1``, the default), on a local Dask cluster of ``workers`` single-threaded worker
    processes, or on the cluster at ``scheduler`` (an address such as ``tcp://host:8786``).  Prints one line
    per run and event to ``log``.  Returns the notebooks of all runs that succeeded or were reused.
    A Ctrl-C (``KeyboardInterrupt``) keeps every previous output and propagates.

    When runs executed, prints their timings (:class:`~bookrun.timings.BuildSummary`: per run wall and kernel
    CPU, the makespan, the sum of CPU, the efficiency, the three slowest runs) and records them in
    ``<output>/.durations.json``; a WARNING line when the makespan is over ``budget`` seconds (default:
    :data:`bookrun.timings.BOOK_BUDGET_S`), and with ``budget`` given, :class:`OverBudget` (a :class:`RunFailed`) is
    raised.
    """
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise ValueError(f"workers = {workers!r} is not allowed; allowed: an integer >= 1")
    if budget is not None and (isinstance(budget, bool) or not isinstance(budget, (int, float)) or not budget > 0):
        raise ValueError(f"budget = {budget!r} is not allowed; allowed: seconds > 0")
    output = check_output(output)
    runs = list(runs)
    names = [r.name for r in runs]
    if len(set(names)) != len(names):
        raise ValueError(f"runs = {names!r} is not allowed; allowed: distinct names")
    for n in names:   # "." or ".." executed and then failed when moved into place
        if not isinstance(n, str) or not RUN_NAME.match(n) or n in (FAILED_FOLDER, STAGING_FOLDER):
            raise ValueError(f"run name = {n!r} is not allowed; allowed: letters, digits, '_', '-', '.', not "
                             "starting with '.'")
    runs = [dataclasses.replace(r, parameters=check_parameters(r.template, r.parameters)) for r in runs]
    _clean_stale_staging(output)
    decisions = plan(runs, output, force=force, source_dir=source_dir, requirements=requirements)
    todo = [d for d in decisions if d.execute]
    print(f"bookrun: {len(decisions)} run(s), {len(todo)} to execute, {len(decisions) - len(todo)} reused "
          f"(output {_show(output)})", file=log, flush=True)
    # a worker must run this very package (source_dir may differ: it is what the cache key hashes)
    build = _Build(output, decisions, log, cache.package_hash())
    for d in decisions:
        build.say(d.run.name, f"{'execute' if d.execute else 'reused'} ({d.reason})")
        if not d.execute:
            build.done.append(output / f"{d.run.name}.ipynb")
    (output / STAGING_FOLDER).mkdir(exist_ok=True)
    specs = [_spec(d, output) for d in todo]
    if specs:
        build.t0 = _clock()
        try:
            if scheduler or (workers > 1 and len(specs) > 1):
                run_on_dask(specs, build, min(workers, len(specs)), scheduler)
            else:
                run_serially(specs, build)
        except BaseException:
            if build.timings:   # a Ctrl-C: what ran is recorded, nothing more printed
                cache.record_build(output, build.summary())
            raise
        summary = build.summary()
        cache.record_build(output, summary)
        for line in summary.lines(budget):
            print(line, file=log, flush=True)
    if build.failed:
        raise RunFailed(f"{len(build.failed)} of {len(decisions)} notebook run(s) failed: " + "; ".join(build.failed))
    if specs and budget is not None and build.summary().over(budget):
        raise OverBudget(f"the runs took {build.summary().makespan:.1f} s, over the budget of {budget:g} s")
    return build.done

