"""BLAS on one thread while dampfit fits.

A fit's linear algebra is on tall, narrow matrices: the Jacobian of N force samples by P
parameters (N in the thousands to a hundred thousand, P under twenty) in scipy's
trust-region solver (its SVD), and the per-test offset profiles (least squares of N by one or
two).  OpenBLAS splits such a product over every core and its threads then spin between
calls: on the 2-core machine of docs/development.md a diagnosis of the law-shape campaign took
13.3 s of wall and 23.6 s of CPU with OpenBLAS's two threads, 11.1 s and 17.8 s with one
(2026-12-21; the fit's own threads simulate the tests, not BLAS).  :func:`one_blas_thread`
holds BLAS (all the BLAS libraries loaded: numpy's and scipy's) on one thread for as long as
a fit runs and then gives back what was set before, through threadpoolctl.

Only in the main thread.  Whether a BLAS library's thread count belongs to the calling thread
or to the process depends on how it was built (threadpoolctl: "thread-local whenever
possible"; with OpenBLAS 0.3.31 here a limit set from the main thread held in every
thread, one set from another thread did not take effect), so a limit set and given back in
several threads at once could leave another thread's setting behind.  Fits run in other
threads (a Dask worker's) leave BLAS as it is: Dask's nanny starts its workers with
OPENBLAS_NUM_THREADS=1 already.
"""
from __future__ import annotations

import functools
import threading
from collections.abc import Iterator
from contextlib import contextmanager

_depth = 0        # blocks open in the main thread
_limiter = None   # threadpoolctl's limiter of the outermost one
_controller = None


def _get_controller():
    """threadpoolctl's view of the loaded BLAS libraries (made once: numpy and scipy are
    loaded by the time a fit runs); False when threadpoolctl cannot inspect this process
    (then BLAS is left as it is: a fit is slower, not wrong)."""
    global _controller
    if _controller is None:
        try:
            from threadpoolctl import ThreadpoolController

            _controller = ThreadpoolController()
        except Exception:  # an odd BLAS build or platform: never a reason for a fit to fail
            _controller = False
    return _controller


@contextmanager
def one_blas_thread() -> Iterator[None]:
    """BLAS on one thread inside the block when it runs in the main thread (nested blocks
    share the outermost one's limit); elsewhere nothing is changed."""
    global _depth, _limiter
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    if _depth == 0:
        ctl = _get_controller()
        try:
            _limiter = ctl.limit(limits=1, user_api="blas") if ctl else None
        except Exception:  # as above: left as it is
            _limiter = None
    _depth += 1
    try:
        yield
    finally:
        _depth -= 1
        if _depth == 0 and _limiter is not None:
            _limiter.restore_original_limits()
            _limiter = None


def on_one_blas_thread(fn):
    """``fn`` run inside :func:`one_blas_thread` (a decorator).

    Parameters
    ----------
    fn : callable
        The function to wrap.

    Returns
    -------
    callable
        ``fn`` with BLAS on one thread while it runs (in the main thread).
    """

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with one_blas_thread():
            return fn(*args, **kwargs)

    return wrapper
