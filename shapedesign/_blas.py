"""Thread count of the OpenBLAS libraries numpy and scipy bundle.

The design problems are small and dense: OpenBLAS's worker threads cost more in start-up and
spinning than they save, and on a loaded 2-core machine they fight the solver and each other
(a two-mode design measured 1.16 s with the default threads, 0.40-0.47 s with one; see the CLI
report). The environment variables (``OPENBLAS_NUM_THREADS``) only act before numpy is imported,
which the ``shapedesign`` console script cannot arrange, so this sets the count at run time
through each loaded library's own ``*_set_num_threads`` entry point, the way ``threadpoolctl``
does. Linux only (it reads ``/proc/self/maps``); elsewhere it does nothing.
"""

from __future__ import annotations

import ctypes
import os
import re

__all__ = ["limit_blas_threads"]

_SETTERS = (
    "scipy_openblas_set_num_threads64_",
    "scipy_openblas_set_num_threads",
    "openblas_set_num_threads64_",
    "openblas_set_num_threads",
)


def limit_blas_threads(n: int = 1) -> list[str]:
    """Set every loaded OpenBLAS to ``n`` threads, unless the user chose a count.

    Returns the libraries changed (empty when none is loaded, the platform has no
    ``/proc/self/maps``, or ``OPENBLAS_NUM_THREADS`` / ``OMP_NUM_THREADS`` is set).
    """
    if os.environ.get("OPENBLAS_NUM_THREADS") or os.environ.get("OMP_NUM_THREADS"):
        return []
    try:
        with open("/proc/self/maps") as handle:
            maps = handle.read()
    except OSError:
        return []
    changed = []
    for path in sorted(set(re.findall(r"(/\S*openblas\S*\.so\S*)", maps))):
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for name in _SETTERS:
            setter = getattr(lib, name, None)
            if setter is not None:
                setter(ctypes.c_int(int(n)))
                changed.append(path)
                break
    return changed
