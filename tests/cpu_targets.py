"""The same bytes for every CPU target: a script's digest with Numba compiling for this CPU and for a generic x86-64
(the tests of the compiled kernels: no fast-math, no fused multiply-add, sums in a fixed order)."""
import os
import subprocess
import sys

TARGETS = ("host", "generic")
_REPORT = "\nimport numba\nprint(numba.config.CPU_NAME)\n"


def digests_by_target(script, cache_root):
    """{target: the hex digest ``script`` prints last} for each of :data:`TARGETS`, each run in a fresh interpreter
    with ``NUMBA_CPU_NAME`` set to it and a cache of its own below ``cache_root`` (a fresh compilation); asserts
    that each run compiled for the target it was given."""
    out = {}
    for target in TARGETS:
        env = dict(os.environ, NUMBA_CPU_NAME=target, NUMBA_CACHE_DIR=str(cache_root / target))
        lines = subprocess.run([sys.executable, "-c", script + _REPORT], env=env, capture_output=True, text=True,
                               check=True).stdout.split()
        digest, seen = lines[-2], lines[-1]
        assert seen == target and len(digest) == 64, (target, lines[-2:])
        out[target] = digest
    return out
