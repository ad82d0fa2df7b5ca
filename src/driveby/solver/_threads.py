"""Thread control where driveby computes: BLAS is kept to one thread around set-up.

OpenBLAS's default of one thread per core oversubscribes small machines on driveby's small
dense and banded matrices (a 3-span ``simulate`` was 5x slower with the default threads on
2 cores). driveby's own parallelism (numba ``prange`` in the batch kernel, Dask workers)
is where the cores go; users need not set environment variables.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from functools import cache
from typing import Any

__all__ = ["single_threaded_blas"]


@cache
def _controller() -> Any:
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()  # inspects the loaded libraries once per process


@contextmanager
def single_threaded_blas() -> Iterator[None]:
    """Limit the BLAS thread pools to one thread within the block (threadpoolctl)."""
    with _controller().limit(limits=1, user_api="blas"):
        yield
