"""What fits in this machine's memory: a size check before a large allocation.

numpy asked for 14.6 TiB for ``generate --tasks 1000000000000``, and the run ended in a
MemoryError traceback. Sizes that cannot fit are refused up front with an
:class:`~mrta_opt.core.errors.InputError` that gives both numbers.
"""

from __future__ import annotations

import os
from pathlib import Path

from mrta_opt.core.errors import InputError

__all__ = ["check_fits", "machine_memory"]


def machine_memory() -> int:
    """Bytes of memory this process can have: physical memory, or a cgroup limit below it."""
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, OSError, ValueError):  # no sysconf: do not refuse anything
        return 2**63
    for limit_file in ("/sys/fs/cgroup/memory.max",
                       "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        try:
            text = Path(limit_file).read_text().strip()
        except OSError:
            continue
        if text.isdigit():
            total = min(total, int(text))
    return int(total)


def _size(n: float) -> str:
    for unit in ("bytes", "KB", "MB", "GB", "TB", "PB"):
        if n < 1024 or unit == "PB":
            return f"{n:.0f} {unit}" if unit == "bytes" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n:.1f} PB"


def check_fits(n_bytes: int, field: str, what: str) -> None:
    """Raise :class:`InputError` on ``field`` if ``n_bytes`` exceed this machine's memory.

    ``what`` names the allocation in the message, e.g. ``"is 10**12: its coordinates"``.
    """
    have = machine_memory()
    if n_bytes > have:
        raise InputError(field, f"{what} need {_size(n_bytes)}, more than the "
                                f"{_size(have)} of memory this machine has")
