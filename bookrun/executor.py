"""Executing notebook runs: one run in a temporary folder with papermill (:func:`_execute_payload`, the same
in this process and on a Dask worker), and where the runs execute: one after the other (:func:`run_serially`)
or on Dask (:func:`run_on_dask`: a ``LocalCluster`` of single-threaded worker processes, or an existing
cluster at a scheduler address).

A run travels as a self-contained spec (the template as text, the parameters, the input hash); the worker
sends back the files (relative path -> bytes) and a status, so a cluster needs no shared file system.

The kernel's environment (:func:`bookrun.kernel.kernel_environment`, the same for a serial run and on any Dask worker)
    ``BELTVIB_IN_BUILD=1``
        set in every kernel the runner starts: "this notebook runs inside a build (``bookrun``), whose
        runs already occupy every core".  A notebook that would start its own parallelism reads it through
        :mod:`bookrun.kernel` and passes the decision to the package: the validity maps then compute their grid
        serially in the kernel, with no nested ``LocalCluster``.  Unset (or not ``"1"``) outside a build: a
        notebook opened in Jupyter, or run with plain papermill, behaves as before.
    ``BELTVIB_DASK_WORKER``
        in a kernel started on a Dask worker, that worker's address: the kernel occupies one of its threads, so
        work it sends to the same cluster must not wait for that thread (the validity maps, given it as
        ``own_worker``, compute serially when the cluster has no other thread, and say so; issue #20).
    ``OPENBLAS_NUM_THREADS``, ``OMP_NUM_THREADS``, ``MKL_NUM_THREADS``, ``NUMEXPR_NUM_THREADS``
        ``1`` unless the runner's own environment sets them: one thread per run, as many runs as cores.
    ``MALLOC_MMAP_THRESHOLD_``, ``MALLOC_TRIM_THRESHOLD_``
        glibc's malloc in the kernel: large numpy temporaries come from the heap instead of being mapped and
        unmapped again (see :data:`bookrun.kernel._KERNEL_MALLOC`; the worker keeps Dask's setting).

Each run reports its wall time and its kernel's CPU (user and system seconds of the kernel process and of
the children it waited for, read with :mod:`psutil` just before the kernel is shut down): the executed
notebook is not changed by the measurement.
"""
from __future__ import annotations

import contextlib
import json
import logging
import os
import shutil
import tempfile
import time
import uuid
from pathlib import Path

from . import cache
from .kernel import BUILD_ENV, DASK_WORKER_ENV, kernel_environment, kernel_imports
from .manifest import REPO_ROOT

__all__ = ["run_serially", "run_on_dask", "kernel_environment", "kernel_imports", "BUILD_ENV", "DASK_WORKER_ENV"]

# tags by which a template cell already decides how its input is shown (no hide-input added then)
_INPUT_VISIBILITY_TAGS = {"hide-input", "remove-input", "hide-cell", "remove-cell", "show-input"}


def binder_url(template: Path) -> str | None:
    """mybinder.org link that opens ``template`` (from the repository given in _config.yml), or None."""
    import yaml

    try:
        config = yaml.safe_load((REPO_ROOT / "_config.yml").read_text()) or {}
    except OSError:
        return None
    url = (config.get("repository") or {}).get("url", "")
    branch = (config.get("repository") or {}).get("branch", "main")
    if not url.startswith("https://github.com/"):
        return None
    slug = url.removeprefix("https://github.com/").strip("/")
    if not template.resolve().is_relative_to(REPO_ROOT):
        return None
    rel = template.resolve().relative_to(REPO_ROOT).as_posix()
    return f"https://mybinder.org/v2/gh/{slug}/{branch}?labpath={rel}"


def _provenance_cell(spec: dict):
    """The first cell of an executed notebook: how this page was made and how to re-run it."""
    import nbformat

    if spec["parameters"]:
        params = ", ".join(f"`{k} = {v!r}`" for k, v in sorted(spec["parameters"].items()))
        where = "the injected-parameters cell below shows them as papermill passed them"
    else:
        params, where = "the template's default parameters", "the cell tagged `parameters` below holds them"
    lines = [f"*This page was computed by `{spec['command']}` from the template `{spec['template_path']}` with "
             f"{params}; {where}.*"]
    if spec.get("binder"):  # a plain link: a badge image would need the network to show
        lines.append(f"[Open the template on Binder]({spec['binder']}) (runs it in the browser).")
    cell = nbformat.v4.new_markdown_cell("\n".join(lines))
    cell.metadata["tags"] = ["beltvib-provenance"]
    cell["id"] = "beltvib-provenance"  # fixed ids (nbformat draws random ones): equal runs, equal bytes
    return cell


def _finish_notebook(nb, spec: dict, status: str):
    """Reader-facing and reproducible form of an executed notebook (in place).

    Provenance cell after the title; ``hide-input`` on every code cell whose template does not already say
    how its input is shown; the run's parameters and input hash in ``metadata.beltvib``; papermill's paths
    relative and its timings (which differ from run to run) removed, so equal runs give equal bytes.
    """
    if status == "ok":
        first = nb.cells[0] if nb.cells else None
        at = 1 if first is not None and first.cell_type == "markdown" and first.source.lstrip().startswith("# ") else 0
        nb.cells.insert(at, _provenance_cell(spec))
    for cell in nb.cells:
        if cell.cell_type == "code":
            tags = list(cell.metadata.get("tags", []))
            if not _INPUT_VISIBILITY_TAGS & set(tags):
                cell.metadata["tags"] = tags + ["hide-input"]
        cell.metadata.pop("execution", None)
        for key in ("start_time", "end_time", "duration"):
            cell.metadata.get("papermill", {}).pop(key, None)
    pm_meta = nb.metadata.setdefault("papermill", {})
    for key in ("start_time", "end_time", "duration"):
        pm_meta.pop(key, None)
    pm_meta["input_path"] = spec["template_path"]
    pm_meta["output_path"] = f"{spec['name']}.ipynb"
    pm_meta["parameters"] = spec["parameters"]
    nb.metadata["beltvib"] = {"run": spec["name"], "template": spec["template_path"], "command": spec["command"],
                              "parameters": spec["parameters"], "inputs_hash": spec["inputs"]["hash"],
                              "status": status}
    return nb


def _error_cell(nb):
    """(index, execution count, 'Ename: evalue') of the first cell with an error output, else None."""
    for i, cell in enumerate(nb.cells):
        for out in cell.get("outputs", []) if cell.cell_type == "code" else []:
            if out.get("output_type") == "error":
                return i, cell.get("execution_count"), f"{out.get('ename')}: {str(out.get('evalue', '')).strip()}"
    return None


def _collect(tmp: Path, name: str) -> dict:
    files = {}
    nb_path = tmp / f"{name}.ipynb"
    if nb_path.is_file():
        files[f"{name}.ipynb"] = nb_path.read_bytes()
    workdir = tmp / name
    for p in sorted(workdir.rglob("*")) if workdir.is_dir() else []:
        if p.is_file():
            files[p.relative_to(tmp).as_posix()] = p.read_bytes()
    return files


@contextlib.contextmanager
def _run_folder(staging, name):
    """A fresh folder to execute in: under ``staging`` (the output's .staging/, so a killed run's leftovers are
    found and removed by the next run) if this machine sees it, else in the system's temporary folder."""
    root = Path(staging) if staging and os.path.isdir(staging) and os.access(staging, os.W_OK | os.X_OK) \
        else Path(tempfile.gettempdir())
    path = root / f"run-{name}-{os.getpid()}-{uuid.uuid4().hex[:8]}"
    path.mkdir()
    try:
        yield path
    finally:
        shutil.rmtree(path, ignore_errors=True)


def _cpu_times(pid: int):
    """(user, system) seconds of process ``pid`` and of the children it waited for, or None (psutil missing, gone)."""
    try:
        import psutil

        t = psutil.Process(pid).cpu_times()
    except Exception:
        return None
    return (t.user + getattr(t, "children_user", 0.0), t.system + getattr(t, "children_system", 0.0))


def _kernel_manager_class(stderr, kernels=None, cpu=None, env=None):
    """A kernel manager whose kernel writes its own stderr (warnings, shutdown noise) to ``stderr``.

    Cell output is unaffected (it reaches the notebook through the kernel's messages).  The kernel starts with
    :func:`kernel_environment`.  The process id of each kernel it starts is appended to the list ``kernels``
    (for :func:`_interrupt_forwarded`); the kernel's CPU times, read when it is about to be shut down, are
    appended to the list ``cpu`` as (user, system) seconds.
    """
    from jupyter_client import AsyncKernelManager

    class KernelManager(AsyncKernelManager):
        async def _async_launch_kernel(self, kernel_cmd, **kw):
            kw.setdefault("stderr", stderr)
            kw["env"] = kernel_environment(kw.get("env"), env)
            out = await super()._async_launch_kernel(kernel_cmd, **kw)
            if kernels is not None and getattr(self.provisioner, "pid", None):
                kernels.append(self.provisioner.pid)
            return out

        async def _async_shutdown_kernel(self, now: bool = False, restart: bool = False):
            pid = getattr(self.provisioner, "pid", None) if self.provisioner is not None else None
            if cpu is not None and pid:
                times = _cpu_times(pid)
                if times is not None:
                    cpu.append(times)
            return await super()._async_shutdown_kernel(now=now, restart=restart)

        shutdown_kernel = _async_shutdown_kernel   # the public name is bound to the base class's function

    return KernelManager


_INTERRUPT_GRACE_S = 10.0    # after a Ctrl-C, how long the interrupted cell may take to stop before the runner stops


@contextlib.contextmanager
def _interrupt_forwarded(kernels):
    """Ctrl-C during a run, handled like Jupyter's interrupt: the first SIGINT is sent on to the kernel (whose
    cell then raises KeyboardInterrupt, so papermill ends normally and shuts its kernel down); yields a list that
    is non-empty once that happened.  Without a kernel yet, a second Ctrl-C, or a cell still running
    ``_INTERRUPT_GRACE_S`` later, KeyboardInterrupt is raised here at once (as without this handler).

    The kernel runs in a session of its own, so a terminal's Ctrl-C reaches only this process.  Raising
    KeyboardInterrupt inside papermill's event loop instead left its cell task pending: whether that task saw
    the kernel die before the process exited was a race, and when it did, asyncio printed "Task exception
    was never retrieved" with a traceback after the runner's last line (the flaky SIGINT test of issue #14).
    Only in the main thread (a Dask worker thread cannot take signals: it keeps the default behaviour).
    """
    import signal
    import threading

    requested = []
    if threading.current_thread() is not threading.main_thread() or \
            signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        yield requested
        return
    timer = []

    def handler(signum, frame):
        if requested or not kernels:
            raise KeyboardInterrupt
        requested.append(time.monotonic())
        for pid in kernels:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGINT)
        import _thread

        timer.append(threading.Timer(_INTERRUPT_GRACE_S, _thread.interrupt_main))
        timer[-1].daemon = True
        timer[-1].start()

    signal.signal(signal.SIGINT, handler)
    try:
        yield requested
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
        for t in timer:
            t.cancel()


# jupyter_client's "Kernel died before replying to kernel_info" and "Kernel didn't respond in N seconds": the kernel
# ended, or never answered its first request, so no cell ran; seen in the tests with two kernels starting at once on
# two Dask workers. The run then starts a new kernel, at most this many times in all.
_KERNEL_START_FAILURES = ("Kernel died before replying to kernel_info", "Kernel didn't respond in")
_KERNEL_START_ATTEMPTS = 3


def _execute_payload(spec: dict) -> dict:
    """Execute one run in a temporary folder; return its files (relative path -> bytes) and its status.

    Self-contained (the template travels as text), so it runs the same in this process or on a Dask worker.
    Status ``ok``, ``failed`` (``error``: cell index, execution count, exception line) or ``interrupted``.
    """
    import nbformat
    import papermill as pm
    from papermill.iorw import load_notebook_node
    from papermill.parameterize import parameterize_notebook

    name = spec["name"]
    t0, thread0 = time.perf_counter(), time.thread_time()
    result = {"name": name, "status": "ok", "error": None, "package": cache.package_hash()}
    cpu = []
    with _run_folder(spec.get("staging"), name) as tmp:
        src = tmp / "template.ipynb"
        src.write_text(spec["template_text"], encoding="utf-8")
        nb = load_notebook_node(str(src))
        if spec["parameters"]:  # injected here: papermill's own inspection warns falsely (comments with '=')
            nb = parameterize_notebook(nb, dict(spec["parameters"]), kernel_name="python3", language="python")
            for cell in nb.cells:
                if "injected-parameters" in cell.metadata.get("tags", []):
                    cell["id"] = "injected-parameters"
        nbformat.write(nb, str(src))
        out_nb = tmp / f"{name}.ipynb"
        (tmp / name).mkdir()
        kernel_log = open(tmp / "kernel-stderr.txt", "wb")
        kernels = []
        try:
            with _interrupt_forwarded(kernels) as interrupted:
                try:
                    for attempt in range(_KERNEL_START_ATTEMPTS):
                        try:
                            pm.execute_notebook(str(src), str(out_nb), parameters=None, kernel_name="python3",
                                                cwd=str(tmp / name), execution_timeout=spec["timeout"],
                                                progress_bar=False, log_output=False, report_mode=False,
                                                kernel_manager_class=_kernel_manager_class(kernel_log, kernels, cpu,
                                                                                           spec.get("kernel_env")))
                            break
                        except RuntimeError as exc:   # a kernel that died before it ran anything: start another
                            if not any(m in str(exc) for m in _KERNEL_START_FAILURES) \
                                    or attempt + 1 == _KERNEL_START_ATTEMPTS:
                                raise
                except Exception as exc:  # PapermillExecutionError for a failing cell; a dead kernel, a timeout, ...
                    cell = getattr(exc, "cell_index", None)
                    line = f"{getattr(exc, 'ename', type(exc).__name__)}: {str(getattr(exc, 'evalue', exc)).strip()}"
                    result.update(status="failed", error=(cell, getattr(exc, "exec_count", None),
                                                          line.splitlines()[0] if line else ""))
                if interrupted:   # the cell stopped by the Ctrl-C sent on to the kernel (or ran to its end)
                    result.update(status="interrupted", error=(None, None, "KeyboardInterrupt: interrupted"))
        except KeyboardInterrupt:
            result.update(status="interrupted", error=(None, None, "KeyboardInterrupt: interrupted"))
        finally:
            kernel_log.close()
        nb = nbformat.read(str(out_nb), as_version=4) if out_nb.is_file() else nbformat.read(str(src), as_version=4)
        if result["status"] == "ok" and nb.metadata.get("papermill", {}).get("exception"):
            result.update(status="failed", error=(None, None, "metadata.papermill.exception is set"))
        if result["status"] != "ok":
            nb.cells = [c for c in nb.cells if "papermill-error-cell-tag" not in c.metadata.get("tags", [])]
            found = _error_cell(nb)
            if found:
                result["error"] = found if result["status"] == "failed" else (found[0], found[1], result["error"][2])
        nbformat.write(_finish_notebook(nb, spec, result["status"]), str(out_nb))
        params_json = json.dumps(spec["parameters"], sort_keys=True, indent=1, default=repr) + "\n"
        (tmp / name / "parameters.json").write_text(params_json, encoding="utf-8")
        (tmp / name / "inputs.json").write_text(json.dumps(spec["inputs"], sort_keys=True, indent=1) + "\n",
                                                encoding="utf-8")
        if result["status"] != "ok" and (tmp / "kernel-stderr.txt").stat().st_size:
            shutil.copy(tmp / "kernel-stderr.txt", tmp / name / "kernel-stderr.txt")  # beside the failed notebook
        result["files"] = _collect(tmp, name)
    if cache.package_hash() != result["package"]:  # edited while the run ran
        result["package"] = "changed during the run"
    result["seconds"] = time.perf_counter() - t0
    # the kernel's CPU (None: not measured); the runner's own CPU in this thread (papermill, nbclient, files)
    result["cpu"] = (round(cpu[-1][0], 2), round(cpu[-1][1], 2)) if cpu else None
    result["runner_cpu"] = round(time.thread_time() - thread0, 2)
    return result


def _execute_on_worker(spec: dict) -> dict:
    """:func:`_execute_payload` on a Dask worker, telling the client when it starts."""
    address = None
    try:
        from distributed import get_worker

        worker = get_worker()
        address = worker.address
        # the kernel learns whose thread it occupies: a map it sends to this cluster then sees whether another
        # thread is free, else computes serially (beltvib.studies.maps; a one-worker cluster deadlocked, issue #20)
        spec = {**spec, "kernel_env": {**spec.get("kernel_env", {}), DASK_WORKER_ENV: address}}
        worker.log_event("beltvib-runs", {"run": spec["name"], "event": "running", "worker": address})
    except Exception:  # not on a worker, or events unsupported: progress then shows only the end of the run
        pass
    return {**_execute_payload(spec), "worker": address}


def run_serially(specs, build) -> None:
    for spec in specs:
        build.started(spec["name"])
        result = _execute_payload(spec)
        build.finish(result)
        if result["status"] == "interrupted":
            raise KeyboardInterrupt


# The local cluster's housekeeping, slowed down: with Dask's defaults its processes (scheduler and nannies in the
# runner, the workers) take several times the CPU of these settings while the tasks sleep (the tasks' CPU is the
# same).  By default a worker's statistical profiler samples the running task many times a second (for the
# dashboard's profile page, unused here), and the event loop's health check, the system monitor (reading /proc) and
# the memory monitor tick several times a second.  A run lasts far longer: none is needed faster.
_QUIET_DASK = {"distributed.worker.profile.enabled": False, "distributed.admin.tick.interval": "1s",
               "distributed.admin.system-monitor.interval": "5s", "distributed.worker.memory.monitor-interval": "1s"}


def run_on_dask(specs, build, workers: int, scheduler: str | None) -> None:
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler:
        try:
            client = Client(scheduler, timeout="30s")
        except OSError as exc:   # not "cannot write": the CLI's reading of an OSError
            why = str(exc).strip().splitlines()[0] if str(exc).strip() else repr(exc)
            raise ValueError(f"scheduler = {scheduler!r} is not allowed; allowed: a reachable Dask scheduler (the "
                             f"scheduler is unreachable: {why})") from None
        where = f"scheduler {scheduler}"
    else:
        import dask

        # worker-saturation 1: a worker holds no run it cannot start (with the list scheduling below, belt and braces);
        # _QUIET_DASK: the cluster's own bookkeeping off the two busy cores (see its comment)
        with dask.config.set({"distributed.scheduler.worker-saturation": 1.0, **_QUIET_DASK}):
            # the scheduler's HTTP server on a free loopback port (None still bound 8787: a second build warned)
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address="127.0.0.1:0",
                                   silence_logs=logging.CRITICAL,  # failures are reported per run
                                   env={"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"})
        client = Client(cluster)
        where = f"local Dask cluster of {workers} single-threaded worker process(es)"
    print(f"bookrun: {len(specs)} run(s) on {where}", file=build.log, flush=True)
    try:
        def on_event(event):
            _, msg = event
            if isinstance(msg, dict) and msg.get("event") == "running" and msg.get("run") in build.index:
                build.started(msg["run"], f" on {msg.get('worker')}")

        try:
            client.subscribe_topic("beltvib-runs", on_event)
        except Exception:
            pass
        # list scheduling, the longest first (the duration of the last execution, else the runs.yml cost hint): one run
        # per worker thread at a time, the next submitted when one ends.  Dask alone assigns runs that are not one
        # task group to workers when submitted, so a worker's queue was fixed from the start; on w workers the build
        # takes at least max(longest run, total / w), and a long run started last adds itself to it.
        order = sorted(specs, key=lambda spec: -build.expected.get(spec["name"], 0.0))
        slots = workers if cluster is not None else max(1, sum(client.nthreads().values()))
        build.slots = slots
        futures = {}

        def submit(spec):
            future = client.submit(_execute_on_worker, spec, key=f"beltvib-run-{spec['name']}-{uuid.uuid4().hex[:6]}",
                                   pure=False, priority=int(round(build.expected.get(spec["name"], 0.0))))
            futures[future] = spec["name"]
            return future

        pending = as_completed([submit(spec) for spec in order[:slots]])
        waiting = order[slots:]
        for future in pending:
            try:
                result = future.result()
            except Exception as exc:  # the worker died, the task could not be unpickled, ...
                name = futures[future]
                first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
                result = {"name": name, "status": "failed", "files": {}, "package": build.package_hash,
                          "error": (None, None, f"{type(exc).__name__}: {first}")}
            build.finish(result)
            if waiting:       # after finish: the next run's "running" line follows this one's result
                pending.add(submit(waiting.pop(0)))
    finally:
        try:
            client.close()
        finally:
            if cluster is not None:
                cluster.close()

