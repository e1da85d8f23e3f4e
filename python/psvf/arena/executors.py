"""Executors: map a function over work items, yielding ``(index, result)`` as items finish.

The executor never knows what a trial is (it maps any picklable function); the trial never
knows where it runs. Results are returned in completion order; callers sort by key.

- ``LocalExecutor`` — a process pool on this machine (``multiprocessing``, fork). Workers ignore
  SIGINT (the parent stops the pool on Ctrl-C) and are terminated when the parent leaves.
- ``RayExecutor`` — Ray tasks, on a local Ray instance or on a cluster (``address``: ``"auto"``,
  ``"ray://head:10001"``, …). Each item is one task with ``max_retries``: a task whose worker dies
  is run again by Ray; a result reaches the caller once, when a task finishes. At most
  ``2 × CPUs`` tasks are in flight, so results stream back while the rest waits.
"""
from __future__ import annotations

import multiprocessing as mp
import os
import signal
from typing import Any, Callable, Iterable, Iterator, Sequence

__all__ = ["LocalExecutor", "RayExecutor", "make_executor", "EXECUTORS"]

EXECUTORS = ("local", "ray")


def _init_worker() -> None:
    from psvf.session import worker_dies_with_parent
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    worker_dies_with_parent()


def _call(args):
    fn, i, item = args
    return i, fn(item)


def _call3(fn, i, item):
    return i, fn(item)


class LocalExecutor:
    """A local process pool of ``workers`` processes (default: the CPUs); 1 runs in this process."""

    name = "local"

    def __init__(self, workers: int | None = None):
        if workers is not None and int(workers) < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self.workers = int(workers or os.cpu_count() or 1)

    def describe(self) -> dict:
        return {"executor": "local", "workers": self.workers}

    def map_unordered(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        items = list(items)
        if self.workers == 1 or len(items) <= 1:
            for i, it in enumerate(items):
                yield i, fn(it)
            return
        pool = mp.get_context("fork").Pool(min(self.workers, len(items)), initializer=_init_worker)
        try:
            yield from pool.imap_unordered(_call, [(fn, i, it) for i, it in enumerate(items)], chunksize=1)
        except BaseException:          # interrupted, or the caller stopped early: stop the workers now
            pool.terminate()
            pool.join()
            raise
        pool.close()                   # all done: let the workers exit on their own
        pool.join()

    def close(self) -> None:
        pass


class RayExecutor:
    """Ray tasks (see the module doc). ``address`` None starts a local instance with ``workers``
    CPUs (default: all); otherwise connects to that cluster. ``max_retries``: per task."""

    name = "ray"

    def __init__(self, address: str | None = None, workers: int | None = None, max_retries: int = 3):
        try:
            import ray
        except ImportError as e:
            raise RuntimeError("the ray executor needs Ray: pip install 'psvf[ray]'") from e
        if workers is not None and int(workers) < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self.ray = ray
        self.address = address
        self.max_retries = int(max_retries)
        self._owns = False
        if not ray.is_initialized():
            kw = {"include_dashboard": False, "log_to_driver": False}
            if address:
                ray.init(address=address, **kw)
            else:
                ray.init(num_cpus=workers, **kw)
            self._owns = True
        self.cpus = int(ray.cluster_resources().get("CPU", 1))

    def describe(self) -> dict:
        return {"executor": "ray", "address": self.address or "local", "cpus": self.cpus}

    def map_unordered(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        ray = self.ray
        remote = ray.remote(max_retries=self.max_retries, num_cpus=1)(_call3)
        fn_ref = ray.put(fn)
        pending: dict = {}
        todo = iter(enumerate(items))
        limit = max(2, 2 * self.cpus)

        def submit() -> None:
            for i, it in todo:
                pending[remote.remote(fn_ref, i, it)] = i
                if len(pending) >= limit:
                    return

        submit()
        try:
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1)
                for ref in done:
                    del pending[ref]
                    yield ray.get(ref)
                submit()
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)

    def close(self) -> None:
        if self._owns:
            self.ray.shutdown()
            self._owns = False


def make_executor(name: str, workers: int | None = None, address: str | None = None):
    """``"local"`` or ``"ray"`` (``address`` only for ray)."""
    if name == "local":
        if address:
            raise ValueError("--address needs --executor ray")
        return LocalExecutor(workers)
    if name == "ray":
        return RayExecutor(address, workers)
    raise ValueError(f"executor must be one of {EXECUTORS}, got {name!r}")
