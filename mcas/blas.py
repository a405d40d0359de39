"""One BLAS thread in every mcatune process.

The MCAs, the plant and the criteria work on tiny matrices (2×2 to 40×40): there OpenBLAS's
threads only cost, and on a busy machine a lot (measured on a loaded 2-core box: the OpS family's
ride 30 ms with the default threads against 1.5 ms on one).  :func:`limit_blas_threads` runs when
the package is first imported: it sets the BLAS libraries' thread variables before numpy loads
them (a variable the user set is kept, so ``OPENBLAS_NUM_THREADS=4`` still means 4), and limits
the libraries already loaded through threadpoolctl when numpy came first.  Child processes
(the tuner's workers) inherit the variables.
"""

from __future__ import annotations

import os
import sys

BLAS_THREADS = 1
"""BLAS threads per process (an evaluation is sequential; parallelism is across processes)."""
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS", "VECLIB_MAXIMUM_THREADS")
"""The variables OpenBLAS, MKL, BLIS and Accelerate read when they load (OMP_NUM_THREADS is left to
the user: numba's OpenMP layer reads it too)."""


def limit_blas_threads(threads: int = BLAS_THREADS) -> None:
    """Default every BLAS library of this process (and its children) to ``threads`` threads, unless
    the user chose a count in the environment."""
    chosen = any(name in os.environ for name in THREAD_VARIABLES)
    for name in THREAD_VARIABLES:
        os.environ.setdefault(name, str(threads))
    if "numpy" in sys.modules and not chosen:  # loaded before us: its BLAS read no variable
        try:
            from threadpoolctl import threadpool_limits
        except ImportError:  # an environment without mcatune's dependencies (only the Optuna sampler)
            return
        threadpool_limits(limits=threads, user_api="blas")
