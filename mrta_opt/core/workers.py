"""The ``n_jobs`` convention shared by every method and the harness.

``n_jobs`` is a whole number >= 1, or ``-1`` for every core; results never depend on it. More
workers than cores only slow a run down, and HiGHS aborts the whole process ("terminate
called") when asked for hundreds of threads, so :func:`n_workers` never gives more than
:func:`cores`.
"""

from __future__ import annotations

import os
from typing import Any

from mrta_opt.core.errors import InputError

__all__ = ["check_n_jobs", "cores", "n_workers"]


def check_n_jobs(n_jobs: Any) -> int:
    """Return ``n_jobs`` if it follows the convention, else raise InputError naming it."""
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, int) or n_jobs == 0 or n_jobs < -1:
        raise InputError("n_jobs", f"is {n_jobs!r}; expected a whole number >= 1, or -1 for all")
    return n_jobs


def cores() -> int:
    """The cores this process may run on (its CPU affinity where the platform has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # no affinity on macOS and Windows
        return os.cpu_count() or 1


def n_workers(n_jobs: int) -> int:
    """How many workers ``n_jobs`` means on this machine: ``-1`` is every core, and a larger
    number is clamped to the cores there are."""
    return cores() if n_jobs == -1 else min(n_jobs, cores())
