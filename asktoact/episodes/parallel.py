"""Run picklable tasks in spawned worker processes with one progress bar, results in task order.

Spawn (not fork) so each worker makes its own MuJoCo model and GL context from scratch.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence


def run_tasks(
    fn: Callable,
    tasks: Sequence,
    *,
    workers: int,
    desc: str,
    unit: str,
    weight: Callable[[object], int] = lambda task: 1,
    progress: bool = True,
) -> list:
    """``[fn(t) for t in tasks]``, in ``workers`` processes (in this one when ``workers <= 1``).

    The bar advances by ``weight(task)`` per finished task (e.g. rows in a chunk).
    """
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing import get_context

    from tqdm import tqdm

    bar = tqdm(total=sum(weight(t) for t in tasks), desc=desc, unit=unit, disable=not progress)
    results = []
    try:
        if workers <= 1:
            for task in tasks:
                results.append(fn(task))
                bar.update(weight(task))
        else:
            with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool:
                for task, result in zip(tasks, pool.map(fn, tasks), strict=True):
                    results.append(result)
                    bar.update(weight(task))
    finally:
        bar.close()
    return results
