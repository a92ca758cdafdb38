"""Where a build's time goes: per run its wall time and its kernel's CPU, and for the build the makespan, the sum
of the runs' CPU and the efficiency (:class:`BuildSummary`).

Recorded in ``<output>/.durations.json`` (bookkeeping, not a result: no hash reads it) by :mod:`bookrun.cache`,
printed at the end of ``bookrun`` (:meth:`BuildSummary.lines`) and again by ``bookrun --timings``.

Efficiency = sum of the runs' CPU / (slots x makespan): 100 % when every slot (a single-threaded Dask worker,
or the one process of a serial build) computed all the time.  Below it: slots idle at the end (imbalance),
the cluster's start, kernels starting, or CPU taken by other processes; the per-run table tells them apart
(a run whose CPU is well below its wall time waited for a core).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["BOOK_BUDGET_S", "RunTiming", "BuildSummary"]

BOOK_BUDGET_S = 480.0    # issue #14: the budget of a clean build's runs on a quiet 2-core machine


def _num(x):
    return None if x is None else float(x)


@dataclass(frozen=True)
class RunTiming:
    """One executed run: ``seconds`` of wall time on its worker (kernel start to files collected), the kernel's
    ``user`` and ``sys`` CPU seconds (None: not measured), the runner's own CPU for it (``runner``: papermill,
    nbclient, files), where it ran (``worker``: a Dask worker's address, None for this process), ``status``,
    and when it started and ended, in seconds from the start of the build (``start``, ``end``; None unknown)."""

    name: str
    seconds: float
    user: float | None = None
    sys: float | None = None
    runner: float | None = None
    worker: str | None = None
    status: str = "ok"
    start: float | None = None
    end: float | None = None

    @property
    def cpu(self) -> float | None:
        return None if self.user is None or self.sys is None else self.user + self.sys

    def to_json(self) -> dict:
        return {"seconds": round(self.seconds, 2), "user": self.user, "sys": self.sys, "runner": self.runner,
                "worker": self.worker, "status": self.status,
                "start": None if self.start is None else round(self.start, 2),
                "end": None if self.end is None else round(self.end, 2)}

    @classmethod
    def from_json(cls, name: str, data: dict) -> "RunTiming":
        return cls(name=name, seconds=float(data["seconds"]), user=_num(data.get("user")), sys=_num(data.get("sys")),
                   runner=_num(data.get("runner")), worker=data.get("worker"), status=data.get("status", "ok"),
                   start=_num(data.get("start")), end=_num(data.get("end")))


def _minutes(seconds: float) -> str:
    m, s = divmod(int(round(seconds)), 60)
    return f"{m} min {s:02d} s" if m else f"{s} s"


@dataclass(frozen=True)
class BuildSummary:
    """The executed runs of one build, the ``slots`` they shared (worker threads), the ``makespan`` (seconds from
    the start of execution, the cluster's start included, to the last result) and ``startup`` (seconds until the
    first run started)."""

    runs: tuple
    slots: int
    makespan: float
    startup: float | None = None

    @property
    def cpu(self) -> float:
        """Sum of the CPU seconds (user + system) of the runs' kernels whose CPU was measured."""
        return sum(r.cpu for r in self.runs if r.cpu is not None)

    @property
    def user(self) -> float:
        return sum(r.user for r in self.runs if r.cpu is not None)

    @property
    def sys(self) -> float:
        return sum(r.sys for r in self.runs if r.cpu is not None)

    @property
    def unmeasured(self) -> int:
        return sum(1 for r in self.runs if r.cpu is None)

    @property
    def efficiency(self) -> float:
        """Sum of the runs' CPU / (slots x makespan); nan without a makespan or a measured run."""
        if not self.makespan > 0 or self.unmeasured == len(self.runs):
            return math.nan
        return self.cpu / (self.slots * self.makespan)

    def slowest(self, n: int = 3) -> list:
        """The ``n`` runs of the longest wall time, longest first (ties by name)."""
        return sorted(self.runs, key=lambda r: (-r.seconds, r.name))[:n]

    def over(self, budget: float = BOOK_BUDGET_S) -> bool:
        return self.makespan > budget

    def table(self) -> list[str]:
        """One line per run, the longest first: wall, CPU (user, sys), CPU / wall, start and end in the build."""
        def f(x, spec="8.1f"):
            return f"{x:{spec}}" if x is not None else f"{'-':>{spec.split('.')[0]}}"

        lines = [f"  {'run':28s} {'wall s':>8s} {'cpu s':>8s} {'user s':>8s} {'sys s':>8s} {'cpu/wall':>8s} "
                 f"{'start':>7s} {'end':>7s}  worker"]
        for r in self.slowest(len(self.runs)):
            ratio = f"{100 * r.cpu / r.seconds:7.0f}%" if r.cpu is not None and r.seconds > 0 else f"{'-':>8s}"
            flag = "" if r.status == "ok" else f"  ({r.status})"
            lines.append(f"  {r.name:28s} {r.seconds:8.1f} {f(r.cpu)} {f(r.user)} {f(r.sys)} {ratio} "
                         f"{f(r.start, '7.0f')} {f(r.end, '7.0f')}  {r.worker or 'this process'}{flag}")
        return lines

    def lines(self, budget: float | None = None) -> list[str]:
        """The summary printed at the end of a build: the per-run table, the makespan, the CPU, the efficiency,
        the three slowest runs, and a WARNING line when the makespan is over ``budget`` (default
        :data:`BOOK_BUDGET_S`)."""
        limit = BOOK_BUDGET_S if budget is None else float(budget)
        eff = self.efficiency
        cpu = (f"run CPU {self.cpu:.1f} s (user {self.user:.1f}, sys {self.sys:.1f})"
               + (f", {self.unmeasured} run(s) not measured" if self.unmeasured else ""))
        start = f", {self.startup:.1f} s to the first run" if self.startup is not None else ""
        out = [f"bookrun: timings of {len(self.runs)} executed run(s) (wall on its worker; cpu: its kernel's "
               f"user + sys)"] + self.table()
        out.append(f"bookrun: makespan {self.makespan:.1f} s ({_minutes(self.makespan)}) on {self.slots} slot(s)"
                   f"{start}; {cpu}; efficiency "
                   + (f"{100 * eff:.0f} %" if not math.isnan(eff) else "n/a")
                   + " (sum CPU / (slots x makespan))")
        out.append("bookrun: slowest: " + ", ".join(f"{r.name} {r.seconds:.1f} s" for r in self.slowest(3)))
        if self.over(limit):
            out.append(f"bookrun: WARNING: the runs took {_minutes(self.makespan)}, over the budget of "
                       f"{_minutes(limit)}" + (" (issue #14: a clean build under 8 minutes)" if budget is None else "")
                       + "; the table above shows which runs grew or waited for a core")
        return out

    def to_json(self) -> dict:
        return {"slots": self.slots, "makespan": round(self.makespan, 2),
                "startup": None if self.startup is None else round(self.startup, 2),
                "cpu": round(self.cpu, 2),
                "efficiency": None if math.isnan(self.efficiency) else round(self.efficiency, 4),
                "runs": sorted(r.name for r in self.runs)}
