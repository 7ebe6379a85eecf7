"""Where a sweep's batches run: ``local`` (a process pool, the default) or ``ray`` (a Ray cluster).

Both call a task function (:func:`~topotrack.campaigns.runs.run_batch` for a sweep; ``reproduce``
passes its experiments) on each item and hand each result back to the caller as it finishes, in
whatever order; the caller writes it. An item that raises is reported, not written, so a rerun
tries it again. Local workers are spawned, not forked: numba's threads and fork do not mix.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from importlib.util import find_spec
from typing import Any

from ..errors import TopotrackError
from .runs import run_batch

# Imported inside the functions that use them: for start-up time, numba and scipy load only when those functions
# run; the optional extra topotrack[ray] (ray) only where used.

__all__ = ["BACKENDS", "check_backend", "execute"]

BACKENDS = ("local", "ray")

Done = Callable[[Any, Any], None]
Failed = Callable[[Any, str], None]
Task = Callable[[Any], Any]


def _one_thread() -> None:
    """A pool worker runs its batches on one thread: the pool is the parallelism."""
    try:
        import numba

        numba.set_num_threads(1)
    except (ImportError, ValueError):
        pass


def _local(todo: Sequence[Any], fn: Task, workers: int, done: Done, failed: Failed) -> None:
    if workers == 1:
        for b in todo:
            try:
                rows = fn(b)
            except Exception as err:  # an item's failure is reported, the sweep goes on
                failed(b, f"{type(err).__name__}: {err}")
            else:
                done(b, rows)
        return
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(workers, len(todo)) or 1, mp_context=ctx, initializer=_one_thread) as pool:
        pending = {pool.submit(fn, b): b for b in todo}
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                b = pending.pop(fut)
                err = fut.exception()
                if err is not None:
                    failed(b, f"{type(err).__name__}: {err}")
                else:
                    done(b, fut.result())


def _ray(todo: Sequence[Any], fn: Task, workers: int | None, address: str | None, done: Done, failed: Failed) -> None:
    try:
        import ray
    except ImportError:
        raise TopotrackError("--backend ray needs the ray extra: pip install 'topotrack[ray]'") from None
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    started = not ray.is_initialized()
    if started:
        kw: dict[str, Any] = (
            {"address": address} if address else {"num_cpus": workers or os.cpu_count(), "include_dashboard": False}
        )
        try:
            ray.init(log_to_driver=False, **kw)
        except (ConnectionError, RuntimeError, ValueError) as err:
            raise TopotrackError(f"--address {address}: cannot join the Ray cluster ({err})") from None
    try:
        task = ray.remote(num_cpus=1)(_on_one_thread)
        pending = {task.remote(fn, b): b for b in todo}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                b = pending.pop(ref)
                try:
                    done(b, ray.get(ref))
                except ray.exceptions.RayError as err:
                    failed(b, str(err).splitlines()[0] if str(err) else type(err).__name__)
    finally:
        if started:
            ray.shutdown()


def _on_one_thread(fn: Task, item: Any) -> Any:
    _one_thread()
    return fn(item)


def check_backend(backend: str, address: str | None) -> None:
    """Refuse a backend that cannot run, before anything is written."""
    if backend not in BACKENDS:
        raise TopotrackError(f"unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}")
    if address and backend != "ray":
        raise TopotrackError("--address joins a Ray cluster: use it with --backend ray")
    if backend == "ray":
        if find_spec("ray") is None:
            raise TopotrackError("--backend ray needs the ray extra: pip install 'topotrack[ray]'")


def execute(
    todo: Sequence[Any],
    backend: str,
    done: Done,
    failed: Failed,
    workers: int | None = None,
    address: str | None = None,
    fn: Task = run_batch,
) -> None:
    """Run ``fn`` on each of ``todo`` on ``backend``; ``done(item, result)`` / ``failed(item, message)`` as
    each finishes. ``fn`` and the items must pickle (a module-level function)."""
    check_backend(backend, address)
    if not todo:
        return
    if backend == "ray":
        _ray(todo, fn, workers, address, done, failed)
    else:
        # one process by default: each batch's simulation already spreads its robots over every core,
        # and on 2 cores that beat two spawned single-thread workers (bench: 318 vs 218 runs/s)
        _local(todo, fn, max(1, workers or 1), done, failed)
