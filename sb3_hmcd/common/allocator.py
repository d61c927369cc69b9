"""CPU allocator settings for the learners' large per-step temporaries."""

from __future__ import annotations

import torch as th

__all__ = ["keep_freed_cpu_memory"]

_allocator_warmed = False


def keep_freed_cpu_memory() -> None:
    """
    Let glibc keep freed CPU memory instead of returning it to the OS after every gradient step.

    The per-agent networks' temporaries are large (``n_critics * N * batch * hidden`` floats, 4 MB at
    the paper's sizes). With glibc's default thresholds the heap is trimmed after each backward pass
    and every page is faulted in again on the next step (docs/performance.md has the cost). Freeing
    one 32 MB block raises glibc's dynamic mmap and trim thresholds to their maximum, as any program
    that frees such a block would; elsewhere it does nothing.
    """
    global _allocator_warmed
    if not _allocator_warmed:
        block = th.empty((32 << 20) // 4 - 1024, dtype=th.float32)
        del block
        _allocator_warmed = True
