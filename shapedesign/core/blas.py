"""Thread count of the BLAS libraries numpy and scipy bundle, through ``threadpoolctl``.

The design problems are small and dense: BLAS worker threads cost more in start-up and spinning
than they save, and on a loaded 2-core machine they fight the solver and each other (a two-mode
design measured 1.16 s with the default threads, 0.40-0.47 s with one). Environment variables
such as ``OPENBLAS_NUM_THREADS`` only act before numpy is imported, which the ``shapedesign``
console script cannot arrange, so the count is set at run time.
"""

from __future__ import annotations

import os

__all__ = ["limit_blas_threads", "blas_threads"]


def limit_blas_threads(n: int = 1) -> list[str]:
    """Set every loaded BLAS library to ``n`` threads, unless the user chose a count.

    Parameters
    ----------
    n : int
        Threads per BLAS library.

    Returns
    -------
    list of str
        The paths of the libraries changed (empty when ``OPENBLAS_NUM_THREADS`` or
        ``OMP_NUM_THREADS`` is set: the user's choice wins).
    """
    if os.environ.get("OPENBLAS_NUM_THREADS") or os.environ.get("OMP_NUM_THREADS"):
        return []
    # scipy's linear algebra ships its own BLAS: load it first so that it is limited too.
    import scipy.linalg  # noqa: F401
    from threadpoolctl import threadpool_info, threadpool_limits

    threadpool_limits(limits=int(n), user_api="blas")
    return [info["filepath"] for info in threadpool_info() if info["user_api"] == "blas"]


def blas_threads(n: int = 1):
    """Context manager: the block runs with ``n`` BLAS threads, the previous counts restored.

    For library entry points (``sd.tune``, identification) that cannot assume the console
    script set the count; a no-op when the user set ``OPENBLAS_NUM_THREADS`` or
    ``OMP_NUM_THREADS``.

    Parameters
    ----------
    n : int
        Threads per BLAS library inside the block.
    """
    import contextlib

    if os.environ.get("OPENBLAS_NUM_THREADS") or os.environ.get("OMP_NUM_THREADS"):
        return contextlib.nullcontext()
    import scipy.linalg  # noqa: F401
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=int(n), user_api="blas")
