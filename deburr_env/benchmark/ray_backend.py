"""Benchmark episodes as Ray tasks, on this machine (a local Ray) or on a cluster.

``deburr-bench --backend ray`` hands each (planner, episode) to a Ray task of one CPU and
yields the rows as the tasks finish, so the local backend's bookkeeping (``rows.jsonl``
streamed, resume, error rows) is the same. Ray reuses its worker processes, and each keeps
its envs between the episodes it runs, as a ``--workers`` process does. The rows are those
of ``--workers 1`` for the same suite: every episode is its seed's, whatever runs it.

On a cluster every node needs the same ``sole-deburr`` (and the plugin modules, importable
there or in the directory the command runs from, at the same path); ``--address`` is what
``ray.init`` takes: ``auto`` (a cluster started on this node with ``ray start --head``),
``HOST:6379``, or ``ray://HOST:10001`` (Ray Client).
"""

from __future__ import annotations

import os
import sys
from typing import Iterable, Iterator

from deburr_env.exceptions import ConfigError

__all__ = ["import_ray", "ray_rows"]


def import_ray():
    """The ``ray`` module, or a ConfigError saying how to install it (it is an optional extra)."""
    try:
        import ray
    except ImportError:
        raise ConfigError("the Ray backend needs Ray: pip install 'sole-deburr[ray]' (or pip install 'ray[tune]')"
                          ) from None
    return ray


def init_ray(address: str | None = None, num_cpus: int | None = None) -> bool:
    """Connect to ``address`` (None: start a local Ray with ``num_cpus``); False when Ray was running already."""
    ray = import_ray()
    if ray.is_initialized():
        return False
    try:
        ray.init(address=address, num_cpus=None if address else num_cpus, include_dashboard=False,
                 log_to_driver=False)
    except (ConnectionError, ValueError, RuntimeError) as exc:
        raise ConfigError(f"cannot connect to Ray at {address!r}: {exc}. Start a cluster with "
                          "'ray start --head' and give --address auto, HOST:6379 or ray://HOST:10001") from None
    return True


def _episode(task: tuple, search_path: str) -> dict:
    """One benchmark task on a Ray worker (the local backend's ``_task``), plugins found from ``search_path``."""
    from deburr_env.benchmark import episode_task

    if search_path and os.path.isdir(search_path) and search_path not in sys.path:
        sys.path.insert(0, search_path)
    if not getattr(_episode, "threads_set", False):
        episode_task._worker_init()
        _episode.threads_set = True
    return episode_task._task(task)


def ray_rows(tasks: Iterable[tuple], address: str | None = None, num_cpus: int | None = None) -> Iterator[dict]:
    """Run benchmark ``tasks`` as Ray tasks (one CPU each); yield each row as its task finishes.

    Args:
        tasks: The local backend's task tuples.
        address: A running Ray cluster (``ray.init``'s ``address``); None starts a local Ray.
        num_cpus: CPUs of the local Ray (None: all of this machine's).
    """
    ray = import_ray()
    started = init_ray(address, num_cpus)
    remote = ray.remote(num_cpus=1, max_retries=1)(_episode)
    submitted = {remote.remote(t, os.getcwd()): t for t in tasks}
    pending = list(submitted)
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            try:
                yield ray.get(done[0])
            except ray.exceptions.RayError as exc:  # the worker died (out of memory, a crash): an error row
                from deburr_env.benchmark.episode_task import error_row

                yield error_row(submitted[done[0]], exc)
    finally:
        for ref in pending:
            ray.cancel(ref)
        if started:
            ray.shutdown()
