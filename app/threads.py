"""Thread limits for the programs HPT4M starts: one BLAS thread.

The pipeline runs its own threads (engine, UI, slice search, read-ahead) on 2 cores, and OpenBLAS's pool fighting
them made one 640x480 ray rotation (N x 3 @ 3 x 3) take 121 ms instead of 5 on a loaded machine. Set here, by the
entry points (the CLI, the tracker's child process, the batch workers, the test suite), never on import.
"""

from __future__ import annotations

import os
import sys

BLAS_THREADS = 1


def limit_blas_threads(n: int = BLAS_THREADS) -> None:
    """Limit BLAS to `n` threads in this process, and in the processes it starts.

    Before numpy loads, the environment does it (OPENBLAS_NUM_THREADS, which child interpreters inherit; a value set
    outside wins); once numpy is loaded, threadpoolctl limits the pools it opened.
    """
    os.environ.setdefault("OPENBLAS_NUM_THREADS", str(n))
    if "numpy" in sys.modules:
        from threadpoolctl import threadpool_limits

        threadpool_limits(int(os.environ["OPENBLAS_NUM_THREADS"]), user_api="blas")
