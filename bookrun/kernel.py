"""What a kernel the runner started learns from its environment (:func:`bookrun.executor.kernel_environment`), for
the notebooks to pass to the package as explicit arguments: the package itself reads no environment variable.

``BELTVIB_IN_BUILD``
    set ("1") in every kernel the runner starts: the build's runs already occupy every core.
``BELTVIB_DASK_WORKER``
    in a kernel started on a Dask worker, that worker's address (the kernel occupies one of its threads).
``BELTVIB_SCHEDULER``
    the address of the Dask cluster the user named for the build (also read by ``bookrun --scheduler``).

Used by ``notebooks/validity_maps.md``: ``validity_map(..., scheduler=resolve_scheduler(...),
own_worker=kernel_worker())``.
"""
from __future__ import annotations

import json
import os
import tempfile

__all__ = ["BUILD_ENV", "DASK_WORKER_ENV", "SCHEDULER_ENV", "in_build", "kernel_worker", "resolve_scheduler",
           "kernel_environment", "kernel_imports", "cpu_has_avx2"]

BUILD_ENV = "BELTVIB_IN_BUILD"     # "1" in every kernel the runner starts
DASK_WORKER_ENV = "BELTVIB_DASK_WORKER"   # in a kernel started on a Dask worker: that worker's address
SCHEDULER_ENV = "BELTVIB_SCHEDULER"


def in_build() -> bool:
    """Whether this process is a kernel of a build (``BELTVIB_IN_BUILD`` set and not "0"/"false"/"no")."""
    return os.environ.get(BUILD_ENV, "").strip().lower() not in ("", "0", "false", "no")


def kernel_worker() -> str | None:
    """The address of the Dask worker this kernel was started on (``BELTVIB_DASK_WORKER``), else None."""
    return os.environ.get(DASK_WORKER_ENV, "").strip() or None


def resolve_scheduler(scheduler: str | None = None) -> str:
    """Where a notebook's own Dask work (the validity maps) runs: ``"serial"``, ``"local"`` or a scheduler address.

    An explicit ``scheduler`` ("serial", "local" or an address such as "tcp://host:8786") is returned as given.
    ``None``: the address in ``BELTVIB_SCHEDULER`` if set; else ``"serial"`` inside a build of the book
    (:func:`in_build`: no cluster nested in a kernel of the build); else ``"local"``.
    """
    if scheduler is not None and (not isinstance(scheduler, str) or not scheduler.strip()):
        raise ValueError(f"scheduler = {scheduler!r} is not allowed; allowed: None, 'serial', 'local' or an address "
                         "such as 'tcp://host:8786'")
    if scheduler is not None:
        return scheduler
    address = os.environ.get(SCHEDULER_ENV, "").strip()
    if address:
        return address
    return "serial" if in_build() else "local"


# ------------------------------------------------------------------ the environment a kernel starts with
_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS")
#: glibc malloc in the kernel: blocks up to 32 MiB (its largest mmap threshold) from the heap, up to 512 MiB of freed
#: memory kept.  A Dask nanny sets MALLOC_TRIM_THRESHOLD_=65536 in its worker, and a kernel started by that worker
#: inherited it: that switches off glibc's dynamic mmap threshold, so every numpy temporary above 128 KiB was mmap'ed,
#: faulted in page by page and unmapped again; the dynamic threshold alone still maps the large temporaries of a loop
#: until it has grown past them.  Both set: the same CSV bytes at a fraction of the system time
#: (benchmarks/kernel_environment.py measures it).
_KERNEL_MALLOC = {"MALLOC_MMAP_THRESHOLD_": "33554432", "MALLOC_TRIM_THRESHOLD_": "536870912"}


#: The code paths numpy and OpenBLAS choose by the CPU, pinned to those of an AVX2 machine (x86-64-v3) wherever the
#: CPU has AVX2 and FMA: numpy's AVX-512 loops off (a no-op where the CPU has none), OpenBLAS's Haswell kernels (what
#: it picks on an AVX2 machine).  Without the pin an AVX-512 machine runs other loops whose last bits differ, and a
#: CSV written at 13 significant digits differs in its bytes: with numpy's AVX2 loops off (NPY_DISABLE_CPU_FEATURES,
#: the baseline only) 164 of the book's 333 CSV and Markdown files differed, each at the rounding level (a residual
#: of 1.7e-15 against 1.8e-15, the last digits of a continuation's states).  Numba's kernels need no pin: compiled
#: without fastmath they keep IEEE order, whatever the vector width.  A value the caller sets is kept.
_KERNEL_SIMD = {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR", "OPENBLAS_CORETYPE": "Haswell"}


def cpu_has_avx2(cpuinfo="/proc/cpuinfo") -> bool:
    """Whether the CPU has AVX2 and FMA (the flags of ``/proc/cpuinfo``; False where it cannot be read)."""
    try:
        text = open(cpuinfo, encoding="utf-8", errors="replace").read()
    except OSError:
        return False
    flags = next((line.split(":", 1)[1].split() for line in text.splitlines() if line.startswith("flags")), [])
    return {"avx2", "fma"} <= set(flags)


def kernel_environment(base=None, extra=None) -> dict:
    """The environment of a kernel started by the runner: ``base`` (default ``os.environ``) with
    ``BELTVIB_IN_BUILD=1``, the thread counts of the numerical libraries 1 unless ``base`` sets them, glibc's
    malloc thresholds :data:`_KERNEL_MALLOC` (see the comment beside it), on a CPU with AVX2 the numerical libraries'
    code paths pinned to an AVX2 machine's unless ``base`` sets them (:data:`_KERNEL_SIMD`: the same CSV bytes with
    or without AVX-512), and ``extra`` (on a Dask worker: ``BELTVIB_DASK_WORKER``, the worker's address) set."""
    env = dict(os.environ if base is None else base)
    env.update(extra or {})
    env.update(_KERNEL_MALLOC)
    for key in _THREAD_VARS:
        env.setdefault(key, "1")
    if cpu_has_avx2():
        for key, value in _KERNEL_SIMD.items():
            env.setdefault(key, value)
    env[BUILD_ENV] = "1"
    return env


_PROBE = """
import importlib.util, json, platform
spec = importlib.util.find_spec("beltvib")
try:
    import matplotlib
    rc = matplotlib.matplotlib_fname()
except Exception:
    rc = None
print(json.dumps({"beltvib": None if spec is None else spec.origin, "matplotlibrc": rc,
                  "python": platform.python_version()}))
"""
_PROBED = {}


def kernel_imports() -> dict:
    """What a kernel started by the runner imports, asked of the kernel's own Python in the kernel's environment
    (:func:`kernel_environment`) and in a fresh folder, as the kernel runs: ``beltvib`` (the file of the package
    it imports, which ``PYTHONPATH`` may move away from this one), ``matplotlibrc`` (``matplotlib_fname()``, which
    ``MATPLOTLIBRC``/``MPLCONFIGDIR`` move), ``python`` (the kernel's Python version) and ``mpl_env`` (those
    variables).  Paths, not contents (the cache hashes
    the contents each time); memoized per environment.  ``error`` when the kernel's Python cannot be asked."""
    import subprocess
    import sys

    env = kernel_environment()
    mpl_env = {k: v for k, v in sorted(env.items()) if k == "MATPLOTLIBRC" or k.startswith("MPL")}
    key = tuple(sorted(env.items()))
    if key not in _PROBED:
        try:
            from jupyter_client.kernelspec import KernelSpecManager

            python = KernelSpecManager().get_kernel_spec("python3").argv[0]
            if os.path.basename(python) in ("python", "python3", f"python3.{sys.version_info[1]}"):
                python = sys.executable      # what jupyter_client itself starts for these names
            with tempfile.TemporaryDirectory() as cwd:
                out = subprocess.run([python, "-c", _PROBE], env=env, cwd=cwd, capture_output=True, text=True,
                                     timeout=120, check=True).stdout
            _PROBED[key] = json.loads(out.strip().splitlines()[-1])
        except Exception as exc:   # no kernel spec, a broken Python: the cache then says so and executes
            _PROBED[key] = {"beltvib": None, "matplotlibrc": None, "error": f"{type(exc).__name__}: {exc}"[:200]}
    return {**_PROBED[key], "mpl_env": mpl_env}
