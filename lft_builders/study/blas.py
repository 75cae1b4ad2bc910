"""Limit the threads of the loaded OpenBLAS libraries while a study runs."""

from __future__ import annotations

__all__ = ["blas_thread_limit", "openblas_handles"]

# ------------------------------------------------------------------------------ BLAS threads

_BLAS_SET = (
    "scipy_openblas_set_num_threads64_",
    "scipy_openblas_set_num_threads",
    "openblas_set_num_threads64_",
    "openblas_set_num_threads",
)
_BLAS_GET = tuple(n.replace("_set_", "_get_") for n in _BLAS_SET)


def openblas_handles():
    """``(get, set)`` function pairs of every OpenBLAS library loaded in this process (Linux)."""
    import ctypes

    try:
        with open("/proc/self/maps") as fh:
            paths = sorted({ln.split()[-1] for ln in fh if "openblas" in ln.lower() and "/" in ln})
    except OSError:  # not Linux: nothing to do
        return []
    out = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        get = next((getattr(lib, n) for n in _BLAS_GET if hasattr(lib, n)), None)
        put = next((getattr(lib, n) for n in _BLAS_SET if hasattr(lib, n)), None)
        if get is not None and put is not None:
            get.restype = ctypes.c_int
            out.append((get, put))
    return out


class blas_thread_limit:
    """Context manager: limit the threads of the loaded OpenBLAS libraries (numpy's and scipy's).

    A no-op for ``n=None``, or where no OpenBLAS library is found (other BLAS, other systems).
    The previous thread counts are restored on exit. Not thread-safe (the setting is global).

    Parameters
    ----------
    n : int or None
        Thread count to set inside the ``with`` block (None: leave the libraries as they are).

    Examples
    --------
    >>> import numpy as np
    >>> with blas_thread_limit(1):
    ...     float(np.linalg.eigvals(np.diag([1.0, 2.0])).real.sum())
    3.0
    """

    def __init__(self, n: int | None = 1):
        self.n = n
        self._saved = []

    def __enter__(self):
        if self.n is not None:
            import numpy.linalg  # noqa: F401 - load the libraries before looking for them
            import scipy.linalg  # noqa: F401

            for get, put in openblas_handles():
                self._saved.append((put, int(get())))
                put(int(self.n))
        return self

    def __exit__(self, *exc):
        for put, n in reversed(self._saved):
            put(n)
        self._saved = []
        return False
