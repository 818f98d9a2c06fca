"""One BLAS thread for the control loop, so a busy machine does not stall a step.

numpy and scipy each load OpenBLAS, which by default starts one thread per core. On the
14 x 14 matrices of a step those threads buy nothing, and when another process holds a core a
BLAS call waits for its second thread to be scheduled: on a 2-core machine with one competing
process, 2.5-12.6% of closed-form solves took over 1 ms instead of tens of microseconds.
`one_blas_thread` limits every loaded BLAS (OpenBLAS, MKL, BLIS) to one thread for the block
it guards and restores the previous limits afterwards.
"""

from __future__ import annotations

from threadpoolctl import threadpool_limits


def one_blas_thread() -> threadpool_limits:
    """A context manager: every loaded BLAS library runs on one thread inside the block."""
    return threadpool_limits(limits=1, user_api="blas")
