"""Run picklable tasks in spawned worker processes, or on Ray, with one progress bar, results in
task order.

Local processes are the default: spawn (not fork), so each worker makes its own MuJoCo model and
GL context from scratch. Ray is used when asked (``use_ray()``, which the ``--ray`` options call)
or when ``RAY_ADDRESS`` is set; ``ray.init()`` then joins that cluster (or starts a local
instance), each task is one Ray task on one CPU, and results come back in task order, so both
backends return the same list. Ray is an optional extra: ``pip install -e '.[scale]'``.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence

from asktoact.errors import AskToActError

_FORCED: str | None = None  # "ray" once use_ray() was called
RAY_HELP = (
    "run on Ray: the cluster at $RAY_ADDRESS, else a local instance (pip install -e '.[scale]')"
)


def use_ray(on: bool = True) -> None:
    """Send the following ``run_tasks`` calls of this process to Ray (``on=False``: back)."""
    global _FORCED
    _FORCED = "ray" if on else None


def backend() -> str:
    """``"ray"`` when asked for or when ``RAY_ADDRESS`` is set, else ``"local"``."""
    return "ray" if _FORCED == "ray" or os.environ.get("RAY_ADDRESS") else "local"


def _ray():
    """The ray module, initialised once (a cluster at ``RAY_ADDRESS``, else a local instance)."""
    try:
        import ray
    except ImportError:
        raise AskToActError(
            "Ray was asked for (--ray or RAY_ADDRESS) but is not installed: "
            "pip install -e '.[scale]'"
        ) from None
    if not ray.is_initialized():
        from asktoact.lifetime import descendants, reap_with_parent

        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # no usage report from our runs
        before = descendants()
        ray.init(
            address=os.environ.get("RAY_ADDRESS") or None,
            include_dashboard=False,
            log_to_driver=False,
        )
        if not os.environ.get("RAY_ADDRESS"):  # a local instance: it ends with this process
            started = descendants()
            reap_with_parent({p: t for p, t in started.items() if p not in before})
    return ray


def _installed_call(fn: Callable, task):
    """A Ray task: the goto-target ranker's places installed (as in a local worker), then ``fn``."""
    from asktoact import situated

    situated.install()
    return fn(task)


def _on_ray(fn: Callable, tasks: Sequence, bar, weight: Callable, on_result: Callable) -> list:
    ray = _ray()
    remote = ray.remote(num_cpus=1, max_retries=0)(_installed_call)
    refs = [remote.remote(fn, t) for t in tasks]
    index = {ref: i for i, ref in enumerate(refs)}
    results: list = [None] * len(refs)
    pending = list(refs)
    while pending:
        done, pending = ray.wait(pending, num_returns=1)
        i = index[done[0]]
        results[i] = ray.get(done[0])
        on_result(i, results[i])
        bar.update(weight(tasks[i]))
    return results


def _one_thread_each() -> None:
    """Worker start-up: one BLAS/OpenMP/torch thread per worker process (set before torch is
    imported there), so ``workers`` processes never oversubscribe the cores."""
    for name in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[name] = "1"
    import signal

    from asktoact.lifetime import watch_parent

    watch_parent()  # a worker busy with a long task ends with the run, not minutes after it
    from asktoact import situated

    situated.install()  # a parts model loaded here ranks goto targets as in the parent
    # Ctrl-C reaches the whole terminal's process group: the run decides (it stops the workers,
    # _stop_pool), so a worker neither prints a KeyboardInterrupt traceback nor dies mid-result
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def run_tasks(
    fn: Callable,
    tasks: Sequence,
    *,
    workers: int,
    desc: str,
    unit: str,
    weight: Callable[[object], int] = lambda task: 1,
    progress: bool = True,
    on_result: Callable[[int, object], None] | None = None,
) -> list:
    """``[fn(t) for t in tasks]``, in ``workers`` processes (in this one when ``workers <= 1``),
    or as Ray tasks when :func:`backend` is ``"ray"`` (Ray then decides how many run at once).

    The bar advances by ``weight(task)`` per finished task (e.g. rows in a chunk);
    ``on_result(index, result)`` runs in this process as each result arrives (to save it at once).
    """
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from multiprocessing import get_context

    from tqdm import tqdm

    bar = tqdm(total=sum(weight(t) for t in tasks), desc=desc, unit=unit, disable=not progress)
    results: list = []
    hook = on_result or (lambda i, result: None)
    try:
        if backend() == "ray":
            results = _on_ray(fn, tasks, bar, weight, hook)
        elif workers <= 1:
            for i, task in enumerate(tasks):
                results.append(fn(task))
                hook(i, results[-1])
                bar.update(weight(task))
        else:
            results = [None] * len(tasks)
            pool = ProcessPoolExecutor(
                workers, mp_context=get_context("spawn"), initializer=_one_thread_each
            )
            try:
                futures = {pool.submit(fn, task): i for i, task in enumerate(tasks)}
                for future in as_completed(futures):  # saved as they finish, kept in task order
                    i = futures[future]
                    results[i] = future.result()
                    hook(i, results[i])
                    bar.update(weight(tasks[i]))
            except BaseException:  # Ctrl-C, SIGTERM or a failed task: stop now, not after
                _stop_pool(pool)  # every running task has finished
                raise
            pool.shutdown()
    finally:
        bar.close()
    return results


def _stop_pool(pool) -> None:
    """Cancel what has not started and end the worker processes at once (SIGTERM, quietly)."""
    processes = list((getattr(pool, "_processes", None) or {}).values())  # no public handle
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        if proc.is_alive():
            proc.terminate()
    for proc in processes:
        proc.join(timeout=5)
