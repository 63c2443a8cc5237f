"""Random instances: seeded uniform boxes and the paper's Table 1 cases."""

from __future__ import annotations

from typing import Literal

import numpy as np

from mrta_opt.core.errors import InputError
from mrta_opt.core.instance import Instance, default_cap
from mrta_opt.core.memory import check_fits

__all__ = ["PAPER_CASES", "paper_case", "uniform"]

#: The paper's Table 1: case number -> (tasks, robots).
PAPER_CASES: dict[int, tuple[int, int]] = {1: (20, 4), 2: (50, 8), 3: (100, 10), 4: (200, 15),
                                          5: (200, 25)}


def uniform(
    n_tasks: int,
    n_robots: int,
    seed: int = 0,
    *,
    box: float = 500.0,
    max_tasks_per_robot: int | Literal["default"] | None = "default",
    return_to_start: bool = False,
    name: str | None = None,
    objective: str = "sum",
    makespan_weight: float = 1.0,
) -> Instance:
    """Robots, then tasks, drawn uniformly from ``[0, box]^2`` by ``default_rng(seed)``.

    Parameters
    ----------
    n_tasks, n_robots
        ``N_t`` and ``N_a``.
    seed
        Seed of :func:`numpy.random.default_rng`.
    box
        Side of the square the coordinates are drawn from.
    max_tasks_per_robot
        ``L_t``; ``"default"`` means docs/PROBLEM.md's ``ceil(1.5 N_t / N_a)``, ``None`` no cap.
    return_to_start
        Closed routes if true.
    name
        Defaults to ``"uniform-{n_tasks}x{n_robots}-seed{seed}"``.
    objective, makespan_weight
        As in :class:`~mrta_opt.core.instance.Instance`; they change no coordinate.
    """
    for fname, v, low in (("tasks", n_tasks, 0), ("robots", n_robots, 1)):
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < low:
            raise InputError(fname, f"is {v!r}; expected a whole number >= {low}")
    if not (isinstance(box, int | float) and np.isfinite(box) and box > 0):
        raise InputError("box", f"is {box!r}; expected a positive number")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise InputError("seed", f"is {seed!r}; expected a whole number >= 0")
    # two float64 coordinates per point, and numpy's temporary copy of them
    check_fits(32 * (int(n_tasks) + int(n_robots)), "tasks",
               f"{n_tasks} tasks and {n_robots} robots: their coordinates")
    rng = np.random.default_rng(seed)
    robots = rng.uniform(0.0, box, size=(n_robots, 2))
    tasks = rng.uniform(0.0, box, size=(n_tasks, 2))
    cap = max_tasks_per_robot
    if cap == "default":
        cap = default_cap(n_tasks, n_robots)
    return Instance(
        robots,
        tasks,
        max_tasks_per_robot=cap,
        return_to_start=return_to_start,
        name=name if name is not None else f"uniform-{n_tasks}x{n_robots}-seed{seed}",
        objective=objective,
        makespan_weight=makespan_weight,
    )


def paper_case(
    case: int,
    seed: int = 0,
    *,
    box: float = 500.0,
    max_tasks_per_robot: int | Literal["default"] | None = "default",
    return_to_start: bool = False,
    objective: str = "sum",
    makespan_weight: float = 1.0,
) -> Instance:
    """The paper's Table 1 case ``case`` (1-5), named ``"case{case}-seed{seed}"``."""
    # an int first: a list or a dict as case is unhashable, and "in" would raise TypeError
    if isinstance(case, bool) or not isinstance(case, int | np.integer) or case not in PAPER_CASES:
        raise InputError("case", f"is {case!r}; expected one of {sorted(PAPER_CASES)}")
    n_t, n_a = PAPER_CASES[case]
    return uniform(n_t, n_a, seed, box=box, max_tasks_per_robot=max_tasks_per_robot,
                   return_to_start=return_to_start, name=f"case{case}-seed{seed}",
                   objective=objective, makespan_weight=makespan_weight)
