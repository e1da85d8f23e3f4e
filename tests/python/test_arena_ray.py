"""The arena on Ray: the same rows as the local pool, and a killed worker loses nothing.
One local Ray instance (2 CPUs) for the module."""
from __future__ import annotations

import os
import signal

import pytest

import ray  # noqa: E402  (a dev requirement: never skipped)

from _arena_helpers import small_config  # noqa: E402
from psvf.arena.executors import LocalExecutor, RayExecutor  # noqa: E402
from psvf.arena.session import ArenaSession  # noqa: E402
from psvf.arena.sweep import run_sweep  # noqa: E402
from psvf.arena.trial import run_batch  # noqa: E402


@pytest.fixture(scope="module")
def ray_executor():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    ex = RayExecutor()
    yield ex
    ray.shutdown()


@pytest.fixture(scope="module")
def local_rows(tmp_path_factory):
    d = tmp_path_factory.mktemp("local") / "s"
    run_sweep(small_config(users=["gamepad", "bmi"]), d, LocalExecutor(2), progress=False)
    return (d / "trials.csv").read_bytes()


def test_ray_gives_the_local_pools_rows_byte_for_byte(ray_executor, local_rows, tmp_path):
    assert ray_executor.cpus == 2
    run_sweep(small_config(users=["gamepad", "bmi"]), tmp_path / "r", ray_executor, progress=False)
    assert (tmp_path / "r" / "trials.csv").read_bytes() == local_rows
    assert ArenaSession(tmp_path / "r").manifest()["runs"][-1]["executor"]["executor"] == "ray"


class _DiesOnce:
    """Runs a batch, but the first time it kills its own worker process (SIGKILL)."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __call__(self, specs):
        try:
            fd = os.open(self.marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            return run_batch(specs)
        os.write(fd, str(os.getpid()).encode())
        os.close(fd)
        os.kill(os.getpid(), signal.SIGKILL)


def test_a_killed_worker_loses_nothing(ray_executor, local_rows, tmp_path):
    import sys
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])   # the workers cannot import this file
    marker = tmp_path / "killed"
    run_sweep(small_config(users=["gamepad", "bmi"]), tmp_path / "k", ray_executor, progress=False,
              task=_DiesOnce(marker))
    assert marker.exists()                       # a worker was killed mid-sweep ...
    assert (tmp_path / "k" / "trials.csv").read_bytes() == local_rows   # ... and its task was run again
    assert ArenaSession(tmp_path / "k").manifest()["status"] == "complete"
