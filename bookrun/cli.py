"""Command line of the notebook runner: ``python -m bookrun NAME [-p NAME VALUE ...]``, ``python -m bookrun --all``,
``--list``, ``--timings`` (formerly the ``run`` command of beltvib's command line).

Bad input gives a one-line ``bookrun: error: ...`` on stderr and exit status 2, checked before anything is
executed; a failed notebook run exits 1; Ctrl-C exits 130 with one line.
"""
from __future__ import annotations

import argparse
import ast
import os
import re
import sys
from pathlib import Path

from beltvib.cli import OneLineParser, run_command

__all__ = ["main", "build_parser", "parse_value", "foreign_package_warning"]

_INT = re.compile(r"^[+-]?\d+$")


def parse_value(text: str):
    """A ``-p NAME VALUE`` value as a user types it, like papermill's own ``-p``.

    ``True``/``False``/``None``, an integer, a float (``1e3`` is the float 1000.0), a Python list, tuple or
    dict literal (``[0, 25]``), else the text itself as a string.
    """
    if text in ("True", "False", "None"):
        return {"True": True, "False": False, "None": None}[text]
    if _INT.match(text.strip()):
        return int(text)
    try:
        return float(text)
    except ValueError:
        pass
    if text.strip()[:1] in "[({":
        try:
            return ast.literal_eval(text.strip())
        except (ValueError, SyntaxError):
            raise ValueError(f"VALUE = {text!r} is not allowed; allowed: a Python literal list/tuple/dict "
                             "such as [0.0, 25.0]") from None
    return text


def _yaml_parameters(text: str) -> dict:
    """``-y`` YAML: a mapping of names to values; floats as YAML 1.2 reads them (``1e3`` is a float)."""
    import yaml

    class Loader(yaml.SafeLoader):
        pass

    Loader.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(r"^[-+]?(?:\d[\d_]*)?(?:\.\d*)?(?:[eE][-+]?\d+)?$|^[-+]?\.(?:inf|Inf|INF)$|^\.(?:nan|NaN|NAN)$"),
        list("-+0123456789."))
    try:
        data = yaml.load(text, Loader=Loader)
    except yaml.YAMLError as exc:
        raise ValueError(f"-y = {text!r} is not allowed; allowed: a YAML mapping "
                         f"({str(exc).splitlines()[0]})") from None
    if not isinstance(data, dict):
        raise ValueError(f"-y = {text!r} is not allowed; allowed: a YAML mapping such as 'Ee: 600'")
    return data


def _check_scheduler(address: str, option: str, timeout: float = 5.0) -> None:
    """A ``tcp://host:port`` (or ``host:port``) scheduler must accept a connection: fail at once, not after
    Dask's own connect timeout, and say so (other protocols are left to Dask)."""
    import socket

    m = re.fullmatch(r"(?:(tcp)://)?\[?([^\[\]/]*?)\]?:(\d+)/?", address.strip())
    if m is None:
        if re.match(r"^[a-z]+://", address.strip()) and not address.strip().startswith("tcp://"):
            return
        raise ValueError(f"{option} = {address!r} is not allowed; allowed: a Dask scheduler address such as "
                         "tcp://host:8786")
    host, port = m.group(2) or "127.0.0.1", int(m.group(3))
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as exc:
        why = "timed out" if isinstance(exc, TimeoutError) else (exc.strerror or str(exc))
        raise ValueError(f"{option} = {address!r} is not allowed; allowed: a reachable Dask scheduler (the scheduler "
                         f"is unreachable: {why})") from None


def build_parser() -> argparse.ArgumentParser:
    run = OneLineParser(prog="bookrun",
                  description="Execute one run of runs.yml by name, or a template under notebooks/ by its "
                         "stem, with parameters overridden by -p NAME VALUE; or every run with --all. A run is "
                         "re-executed only if its inputs (template, parameters, beltvib source, requirements.txt, "
                         "runs.yml entry, the kernel's beltvib and matplotlib configuration) or its output files "
                         "changed; runs execute in parallel on Dask. A failed run keeps the "
                         "previous output; its notebook goes to OUTPUT/_failed/.")
    run.add_argument("target", nargs="?", help="run name (runs.yml) or template stem (notebooks/<stem>.ipynb or .md)")
    run.add_argument("-p", "--parameter", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                     help="override a parameter of the template's parameters cell; VALUE typed as in papermill: "
                     "True/False/None, integer, float (1e3), a list such as [0, 25], else a string; repeatable")
    run.add_argument("-y", "--yaml", action="append", default=[], metavar="YAML",
                     help="override parameters given as a YAML mapping, e.g. 'Ev_values: [0, 25]'; repeatable")
    run.add_argument("--all", action="store_true", help="execute every run of runs.yml")
    run.add_argument("--output", default=None, help="output folder (default book/generated)")
    run.add_argument("--list", action="store_true", help="list the runs of runs.yml and exit")
    run.add_argument("--force", action="store_true", help="re-execute even if the inputs are unchanged")
    run.add_argument("--serial", action="store_true", help="execute one run after the other in this process "
                     "(no Dask)")
    run.add_argument("--workers", type=int, default=None, metavar="N",
                     help="worker processes of the local Dask cluster, one thread each (default: one per core)")
    run.add_argument("--scheduler", default=None, metavar="ADDRESS",
                     help="run on the existing Dask cluster at ADDRESS (default: $BELTVIB_SCHEDULER, else a "
                     "local cluster); its workers need the same environment and beltvib source")
    run.add_argument("--budget", type=float, default=None, metavar="SECONDS",
                     help="fail (exit 1) when the runs' makespan exceeds SECONDS; without it a WARNING line is printed "
                     "over 8 minutes (issue #14)")
    run.add_argument("--timings", action="store_true", help="print the timings of the last build recorded in the "
                     "output folder (per run wall and kernel CPU, makespan, efficiency) and exit")
    run.add_argument("--manifest", default=None, metavar="RUNS.yml", help="the manifest (default runs.yml of the "
                     "repository); template stems are looked up in notebooks/ beside it")
    return run


def _cmd_run(args) -> int:
    from .runs import DEFAULT_OUTPUT, MANIFEST, check_output, execute, find_run, load_manifest

    manifest = Path(args.manifest) if args.manifest else MANIFEST
    if args.manifest and not manifest.is_file():
        raise ValueError(f"--manifest = {args.manifest!r} is not allowed; allowed: an existing runs.yml")
    if args.list:
        for r in load_manifest(manifest):
            print(f"{r.name:32s} {r.template.name:36s} {r.parameters}")
        return 0
    if args.timings:
        from .cache import last_build

        folder = Path(args.output) if args.output else DEFAULT_OUTPUT
        summary = last_build(folder)
        if summary is None:
            raise ValueError(f"--timings: no build recorded in {str(folder)!r}; allowed: the output folder of a "
                             "build that executed runs")
        for line in summary.lines(args.budget):
            print(line)
        return 1 if args.budget is not None and summary.over(args.budget) else 0
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers = {args.workers} is not allowed; allowed: an integer >= 1")
    if args.budget is not None and not args.budget > 0:
        raise ValueError(f"--budget = {args.budget:g} is not allowed; allowed: seconds > 0")
    if args.serial and (args.workers not in (None, 1) or args.scheduler):
        raise ValueError("--serial is not allowed with --workers N > 1 or --scheduler; allowed: one of them")
    overrides = {}
    for text in args.yaml:
        overrides.update(_yaml_parameters(text))
    for name, value in args.parameter:
        overrides[name] = parse_value(value)
    if args.all:
        if args.target or overrides:
            raise ValueError("--all = True is not allowed with a target or -p; allowed: --all alone")
        runs = load_manifest(manifest)
    elif args.target:
        runs = [find_run(args.target, overrides, manifest=manifest)]
    else:
        raise ValueError("target = None is not allowed; allowed: a run name, a template stem, or --all")
    output = check_output(Path(args.output) if args.output else DEFAULT_OUTPUT, "--output")
    scheduler = None if args.serial else (args.scheduler or os.environ.get("BELTVIB_SCHEDULER") or None)
    if scheduler:
        _check_scheduler(scheduler, "--scheduler" if args.scheduler else "BELTVIB_SCHEDULER")
    workers = 1 if args.serial else (args.workers or os.cpu_count() or 1)
    warning = foreign_package_warning()
    if warning:
        print(warning, file=sys.stderr)
    done = execute(runs, output=output, force=args.force, workers=workers, scheduler=scheduler, budget=args.budget)
    print(f"{len(done)} notebook run(s) done", file=sys.stderr)
    return 0


def foreign_package_warning(seen=None):
    """A warning (one line) when the kernel imports a ``beltvib`` that is not this repository's, else None.

    ``seen``: the file of the package the kernel imports (default: asked of the kernel,
    :func:`bookrun.kernel.kernel_imports`).  A run from a second checkout (a git worktree) whose environment holds an
    editable install of another checkout executes that other package unless ``PYTHONPATH`` names this one.
    """
    from .kernel import kernel_imports
    from .manifest import REPO_ROOT

    if seen is None:
        seen = kernel_imports().get("beltvib")
    if not seen:
        return None
    origin = Path(seen).resolve()
    if origin.is_relative_to(REPO_ROOT):
        return None
    return (f"bookrun: WARNING: the kernel imports beltvib from {origin.parent}, not from this repository "
            f"({REPO_ROOT}); set PYTHONPATH={REPO_ROOT} to run this checkout's package")


def _cmd_run_or_fail(args) -> int:
    """:func:`_cmd_run`; a failed run (:class:`bookrun.runs.RunFailed`) is one line and exit status 1."""
    try:
        return _cmd_run(args)
    except Exception as exc:
        from .runs import RunFailed

        if isinstance(exc, RunFailed):
            print(f"bookrun: error: {exc}", file=sys.stderr)
            return 1
        raise


def main(argv=None) -> int:
    return run_command(build_parser(), _cmd_run_or_fail, argv)
