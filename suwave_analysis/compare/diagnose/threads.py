"""BLAS on one thread while a diagnosis runs: its linear algebra is many small dense problems.

A diagnosis solves thousands of small least-squares problems (Jacobians of a few thousand rows by a few
dozen columns: the score tests' ``lstsq``, the standard errors' SVD, discovery's Gram matrices). On such
sizes a multi-threaded BLAS gains nothing, and on a loaded machine its threads wait for each other: on a
shared 2-core machine one SVD of a 2700 x 21 Jacobian took 1 s on two OpenBLAS threads against 2 ms on
one. :func:`one_blas_thread` runs a function with every loaded BLAS limited to one thread
(``threadpoolctl``) and restores the previous limits afterwards. The results are those of the
single-threaded library (the same to rounding).
"""

from __future__ import annotations

import functools
from typing import Any, Callable, TypeVar

__all__ = ["one_blas_thread"]

F = TypeVar("F", bound=Callable[..., Any])


def one_blas_thread(fn: F) -> F:
    """Decorator: call ``fn`` with the BLAS libraries (numpy's and scipy's OpenBLAS, MKL ...) on one thread.

    Parameters
    ----------
    fn : callable
        The function to wrap.

    Returns
    -------
    callable
        ``fn`` with the same signature, run under ``threadpool_limits(1, "blas")``.
    """

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        from threadpoolctl import threadpool_limits

        with threadpool_limits(limits=1, user_api="blas"):
            return fn(*args, **kwargs)

    return wrapper  # type: ignore[return-value]
