"""Threads in worker processes: one torch thread each, where the workers already fill the cores."""

from __future__ import annotations

__all__ = ["one_thread_in_workers"]


def one_thread_in_workers() -> None:
    """In a worker process (vector envs, the benchmark's pool), torch uses one thread: the workers
    already fill the cores, and oversubscribed threads slow every one of them.

    OpenCV keeps its default on purpose: with one thread its results vary from run to run (measured:
    the template fit of one image differed at 1e-7 px between processes), which would break "one
    seed, one episode, bit for bit"; with its default they do not.
    """
    import multiprocessing

    if multiprocessing.parent_process() is not None:
        import torch

        torch.set_num_threads(1)
