"""Run independent tasks on a local process pool or an existing Dask cluster, yielding results as
they finish.

The local pool uses the `spawn` start method (Dr.Jit/LLVM is not fork-safe) and workers that ignore
SIGINT and SIGTERM, so Ctrl-C (or a job scheduler's SIGTERM to the process group) reaches only the
parent, which then kills the workers; nothing is written by workers, so no sample is half-written. With Dask every task
is one future; workers should run one thread each (`dask worker --nthreads 1`), since a sample's
renderer already limits Dr.Jit to one thread (see `task.py`).
"""
from __future__ import annotations

import multiprocessing
import signal
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

__all__ = ["run_local", "run_dask"]


def _ignore_interrupts() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)


def _kill(executor: ProcessPoolExecutor) -> None:
    """Stop the workers now (Python >= 3.14 has `kill_workers`; before, through the process table)."""
    if hasattr(executor, "kill_workers"):
        executor.kill_workers()
        return
    for process in list((getattr(executor, "_processes", None) or {}).values()):
        process.kill()
    executor.shutdown(wait=True, cancel_futures=True)


def run_local(fn: Callable[[Any], Any], tasks: Iterable[Any], workers: int) -> Iterator[Any]:
    """`fn(task)` for every task on `workers` spawned processes, results in completion order.
    At most 2 x `workers` tasks are queued at a time. An exception (or Ctrl-C in the parent)
    stops the workers and propagates."""
    if not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers: must be an integer >= 1, got {workers!r}")
    pending_tasks = iter(tasks)
    executor = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_ignore_interrupts)
    running: set = set()
    finished = False
    try:
        while True:
            while len(running) < 2 * workers:
                task = next(pending_tasks, None)
                if task is None:
                    break
                running.add(executor.submit(fn, task))
            if not running:
                break
            done, running = wait(running, return_when=FIRST_COMPLETED)
            for future in done:
                yield future.result()
        finished = True
    finally:
        if finished:
            executor.shutdown(wait=True)
        else:
            _kill(executor)


def run_dask(fn: Callable[[Any], Any], tasks: Iterable[Any], scheduler: Any,
             key: Callable[[Any], str]) -> Iterator[Any]:
    """`fn(task)` for every task on the Dask cluster at `scheduler` (an address, or a
    `distributed.Client`), one future per task named `key(task)`, results in completion order."""
    from distributed import Client, as_completed

    client = scheduler if isinstance(scheduler, Client) else Client(scheduler, set_as_default=False)
    futures = [client.submit(fn, task, key=key(task), pure=False) for task in tasks]
    finished = False
    try:
        for future in as_completed(futures, loop=client.loop):
            yield future.result()
        finished = True
    finally:
        if not finished:
            client.cancel(futures)
        if client is not scheduler:
            client.close()
