"""Process-parallel map with one BLAS thread per worker.

LMCA-R fits and feature extraction are small dense problems: BLAS threading inside them only
adds contention, so we parallelise across processes and pin each worker to one BLAS thread.
"""

from __future__ import annotations

import sys
from typing import Callable, Iterable, Sequence, TypeVar

from joblib import Parallel, delayed
from threadpoolctl import ThreadpoolController

from affordlearn.logs import progress

T = TypeVar("T")
R = TypeVar("R")


_controller: tuple[int, ThreadpoolController] | None = None


def _single_threaded(fn: Callable[[T], R], item: T) -> R:
    # Finding the loaded BLAS / OpenMP libraries costs ~4 ms, as much as a small job (evaluate runs
    # ~3 500): the controller is kept per process, rebuilt only when modules were imported since.
    global _controller
    if _controller is None or _controller[0] != len(sys.modules):
        _controller = (len(sys.modules), ThreadpoolController())
    with _controller[1].limit(limits=1):
        return fn(item)


def parallel_map(
    fn: Callable[[T], R],
    items: Sequence[T] | Iterable[T],
    n_jobs: int = 1,
    desc: str | None = None,
    disable_progress: bool = False,
) -> list[R]:
    """Apply ``fn`` to every item, in order, with a progress bar.

    Parameters
    ----------
    fn : callable
        Must be picklable (a module-level function or ``functools.partial`` of one) when
        ``n_jobs != 1``.
    items : sequence
    n_jobs : int
        Worker processes; 1 runs in this process (easiest to debug), -1 uses every core.
    desc : str, optional
        Progress bar label.
    """
    items = list(items)
    bar = progress(total=len(items), desc=desc, disable=disable_progress)
    try:
        if n_jobs == 1 or len(items) <= 1:
            out = []
            for item in items:
                out.append(_single_threaded(fn, item))
                bar.update(1)
            return out
        results = Parallel(n_jobs=n_jobs, backend="loky", return_as="generator")(
            delayed(_single_threaded)(fn, item) for item in items
        )
        out = []
        for r in results:
            out.append(r)
            bar.update(1)
        return out
    finally:
        bar.close()
