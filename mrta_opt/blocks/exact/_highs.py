"""What every HiGHS call of the exact models shares: option checking and the one-per-process
threads.

HiGHS starts one global task scheduler per process, sized by the ``threads`` option of the first
solve; a later solve asking for another size fails with "Option 'threads' is set to 1 but the
scheduler has already been initialized to use 2 threads" (docs/RELIABILITY.md section 1). So the
thread count is remembered here and the scheduler is reset, once, only when a different count is
asked for.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from typing import Any

from mrta_opt.core.errors import InputError
from mrta_opt.core.instance import Instance
from mrta_opt.core.workers import cores, n_workers

__all__ = ["MipOptions", "new_highs", "no_banner", "parse_options", "threads_for", "unit_scale"]

_SCHEDULER_THREADS: int | None = None


@contextmanager
def no_banner() -> Iterator[None]:
    """Point the process's stdout file descriptor at /dev/null for the block.

    highspy 1.16 prints its banner ("Running HiGHS ...") from C++ inside the ``Highs``
    constructor, before any option can be set (HiGHS issues #1702, #2749); cvxpy constructs one
    inside ``solve``. Wrapping only those calls keeps a CLI's or harness's stdout clean.
    """
    import sys

    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def new_highs() -> Any:
    """A fresh, silent :class:`highspy.Highs`, built without printing the banner."""
    import highspy

    with no_banner():
        h = highspy.Highs()
    h.silent()
    return h


def threads_for(requested: int) -> int:
    """Make the HiGHS scheduler use ``requested`` threads (reset it only if that changes).

    The first call in a process also resets it, in case other code ran HiGHS before with
    another count. Not safe while another thread of this process is inside a HiGHS solve.
    """
    global _SCHEDULER_THREADS
    import highspy

    if requested != _SCHEDULER_THREADS:
        highspy.Highs.resetGlobalScheduler(True)
    _SCHEDULER_THREADS = requested
    return requested


class MipOptions:
    """Validated solver options shared by ``assignment`` and ``milp``.

    Attributes
    ----------
    mip_rel_gap
        HiGHS' relative gap; ``optimal`` means proven within it (default ``1e-4``).
    threads
        HiGHS threads (default: ``n_jobs``, ``-1`` meaning all cores), at most the cores there
        are.
    write_model
        Path of an ``.mps`` or ``.lp`` file to export the model to, or ``None``.
    mip_max_nodes
        Branch-and-bound node limit per MIP solve (deterministic, unlike a time limit).
    extra
        Method-specific options, already type-checked by the caller.
    """

    def __init__(self, mip_rel_gap: float, threads: int, write_model: str | None,
                 mip_max_nodes: int | None, extra: dict[str, Any]) -> None:
        self.mip_rel_gap = mip_rel_gap
        self.threads = threads
        self.write_model = write_model
        self.mip_max_nodes = mip_max_nodes
        self.extra = extra


def _number(name: str, value: Any, low: float, high: float = math.inf) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InputError("option", f"{name} is {value!r}; expected a number")
    if not low <= value <= high:
        raise InputError("option", f"{name} is {value!r}; expected {low} <= {name} <= {high}")
    return float(value)


def _whole(name: str, value: Any, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise InputError("option", f"{name} is {value!r}; expected a whole number >= {low}")
    return int(value)


def parse_options(options: Mapping[str, Any], n_jobs: int,
                  extra_spec: Mapping[str, tuple[type, Any]]) -> MipOptions:
    """Check option names and types; unknown names raise :class:`InputError`.

    ``extra_spec`` maps a method's own option names to ``(type, default)``.
    """
    known = {"mip_rel_gap", "threads", "write_model", "mip_max_nodes", *extra_spec}
    unknown = sorted(set(options) - known)
    if unknown:
        raise InputError("option", f"{unknown[0]!r} is not an option of this method; "
                                   f"expected one of {sorted(known)}")
    gap = _number("mip_rel_gap", options.get("mip_rel_gap", 1e-4), 0.0, 1.0)
    default_threads = n_workers(n_jobs)
    # clamped like n_jobs: HiGHS aborts the process ("terminate called") on 1024 threads
    threads = min(_whole("threads", options.get("threads", default_threads), 1), cores())
    path = options.get("write_model")
    if path is not None:
        if not isinstance(path, str | os.PathLike) or not str(path).endswith((".mps", ".lp")):
            raise InputError("option", f"write_model is {path!r}; expected a path ending in "
                                       ".mps or .lp")
        path = str(path)
        from mrta_opt.core.io import check_output_path

        # now, not after the solve: HiGHS' writer makes no folders and fails quietly
        check_output_path(path, field="write_model", create_folders=False)
    nodes = options.get("mip_max_nodes")
    if nodes is not None:
        nodes = _whole("mip_max_nodes", nodes, 0)
    extra: dict[str, Any] = {}
    for name, (kind, default) in extra_spec.items():
        value = options.get(name, default)
        if kind is bool:
            if not isinstance(value, bool):
                raise InputError("option", f"{name} is {value!r}; expected true or false")
        elif kind is int:
            value = _whole(name, value, 0)
        elif kind is float:
            value = _number(name, value, 0.0)
        elif kind is str and not isinstance(value, str):
            raise InputError("option", f"{name} is {value!r}; expected a string")
        elif kind is dict and value is not None and not isinstance(value, dict):
            raise InputError("option", f"{name} is {value!r}; expected a mapping")
        extra[name] = value
    if isinstance(extra.get("highs_options"), dict):
        # checked on a scratch model now: the solve applies them only after the root, so a
        # misspelt name used to pass unnoticed whenever the root already proved optimality
        scratch = new_highs()
        for key, value in extra["highs_options"].items():
            if not isinstance(key, str) or scratch.setOptionValue(key, value).name != "kOk":
                raise InputError("option", f"highs_options: HiGHS rejects {key}={value!r}")
    return MipOptions(gap, threads, path, nodes, extra)


def unit_scale(instance: Instance) -> float:
    """An exact power of two that brings the longest arc into [512, 1024), or 1 when it is
    already within [1, 1e6].

    The cut separators and the optimality test use absolute tolerances (about 1e-6), and HiGHS
    its own (1e-7 primal feasibility): on a micro-scale box they swamp the objective, and
    ``optimal`` was reported with a bound above a cheaper feasible route set. The routing problem
    is scale-invariant and a power-of-two factor is exact in floating point, so the model is
    solved in these units and its bound is scaled back.
    """
    longest = max(float(instance.robot_task.max(initial=0.0)),
                  float(instance.task_task.max(initial=0.0)))
    if longest == 0.0 or 1.0 <= longest <= 1e6:
        return 1.0
    return float(2.0 ** (9 - math.floor(math.log2(longest))))
