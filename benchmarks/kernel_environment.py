"""The kernel's environment in a build (issue #14 item 2): the CPU of the same computation in a kernel that
inherited a Dask worker's environment (``MALLOC_TRIM_THRESHOLD_=65536``, set by the nanny), in the previous
kernel environment (that variable dropped: glibc's dynamic mmap threshold) and in the runner's kernel environment
now (:func:`bookrun.kernel.kernel_environment`: fixed mmap and trim thresholds), in one run.

The workloads: what the multi-mode chapter computes most, a multi-mode continuation (M = 3) and a converged
harmonic-balance curve (N = 16, H = 9) of the Fig. 4 case (``--workload multimode``); and the discretize-first
curve of Fig. 2 (E_e = 400, exact detuning, 151 speeds: ``--workload fig2``, the run with the most system time);
``both`` (default).  Each variant runs in a fresh subprocess (one thread,
``OPENBLAS_NUM_THREADS=1``), the variants interleaved, the best of ``--repeat`` kept; printed: user and system
CPU seconds, minor page faults, and the ratio of the CPU (the machine may be shared: CPU time is the fairer
number, wall time is printed too).

Usage:  .venv/bin/python benchmarks/kernel_environment.py [--repeat 2]
"""
import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

_CHILD = r"""
import hashlib, io, json, resource, sys, time, warnings
t0 = time.perf_counter()
r0 = resource.getrusage(resource.RUSAGE_SELF)
import numpy as np
from beltvib import BeltParameters
from beltvib.theory import multimode
from beltvib.theory.discretized import discretized_response
from beltvib.solvers.harmonic_balance import continuation
out = io.StringIO()
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    if sys.argv[1] in ("multimode", "both"):
        p = BeltParameters(Ee=400.0, Ev=25.0)
        multimode.continuation(p, gamma_span=(0.1, 0.4), M=3, n_gamma=301).to_csv(out)
        continuation(p, gamma_span=(0.15, 0.4), n_modes=16, harmonics=9).to_csv(out)
    if sys.argv[1] in ("fig2", "both"):
        discretized_response(BeltParameters(Ee=400.0, Ev=0.0), np.linspace(0.1, 0.4, 151), k=1, model="quasi-static",
                             detuning="exact", n_theta=16, n_xi=64).to_csv(out)
r = resource.getrusage(resource.RUSAGE_SELF)
print(json.dumps({"user": r.ru_utime - r0.ru_utime, "sys": r.ru_stime - r0.ru_stime,
                  "minflt": r.ru_minflt - r0.ru_minflt, "wall": time.perf_counter() - t0,
                  "md5": hashlib.md5(out.getvalue().encode()).hexdigest()}))
"""


def _variant(env, workload):
    out = subprocess.run([sys.executable, "-c", _CHILD, workload], env=env, cwd=ROOT, capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--workload", choices=("multimode", "fig2", "both"), default="both")
    args = ap.parse_args(argv)
    sys.path.insert(0, ROOT)
    from bookrun.kernel import kernel_environment

    base = {k: v for k, v in os.environ.items() if k != "MALLOC_TRIM_THRESHOLD_"}
    base.update(OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", PYTHONPATH=ROOT)
    variants = {"kernel under a Dask worker, before issue #14 (MALLOC_TRIM_THRESHOLD_=65536)":
                {**base, "MALLOC_TRIM_THRESHOLD_": "65536"},
                "MALLOC_TRIM_THRESHOLD_ dropped (dynamic mmap threshold), before": dict(base),
                "kernel_environment(), now": kernel_environment({**base, "MALLOC_TRIM_THRESHOLD_": "65536"})}
    best = {}
    for _ in range(max(1, args.repeat)):
        for name, env in variants.items():
            r = _variant(env, args.workload)
            if name not in best or r["user"] + r["sys"] < best[name]["user"] + best[name]["sys"]:
                best[name] = r
    print(f"{'variant':78s} {'user s':>7s} {'sys s':>7s} {'cpu s':>7s} {'minflt':>10s} {'wall s':>7s}")
    for name, r in best.items():
        print(f"{name:78s} {r['user']:7.2f} {r['sys']:7.2f} {r['user'] + r['sys']:7.2f} {r['minflt']:10d} "
              f"{r['wall']:7.2f}")
    names = list(variants)
    a = best[names[-1]]
    for n in names[:-1]:
        b = best[n]
        print(f"CPU ratio {n.split(',')[0]} / now: {(b['user'] + b['sys']) / (a['user'] + a['sys']):.2f}; page faults "
              f"{b['minflt'] / max(1, a['minflt']):.0f} x (best of {args.repeat}, CPU seconds of one core)")
    same = len({r["md5"] for r in best.values()}) == 1
    print(f"CSV bytes of the workload: {'identical in every variant' if same else 'DIFFER'}")


if __name__ == "__main__":
    main()
