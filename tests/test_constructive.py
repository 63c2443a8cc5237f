"""The nearest-neighbour constructive method."""

from __future__ import annotations

import pytest

from mrta_opt import Instance, evaluate, solve, uniform
from mrta_opt.blocks.constructive import nearest_routes
from mrta_opt.core.errors import InputError


def test_takes_the_globally_nearest_leg_first() -> None:
    """On a line, the robot nearest to open work extends its route, task by nearest task."""
    inst = Instance([[0, 0], [10, 0]], [[1, 0], [9, 0], [2, 0], [8.5, 0]])
    assert nearest_routes(inst) == [[0, 2], [1, 3]]


@pytest.mark.parametrize("cap", [1, 2, 5, None])
def test_respects_the_cap(cap: int | None) -> None:
    """No robot gets more than L_t tasks, and every task is assigned."""
    inst = uniform(10, 10 if cap == 1 else 5, seed=2, max_tasks_per_robot=cap)
    routes = nearest_routes(inst)
    assert all(len(r) <= inst.cap for r in routes)
    assert evaluate(inst, solve(inst, "nearest").solution).feasible  # type: ignore[arg-type]


def test_rejects_unknown_options() -> None:
    """An option nearest does not have is an InputError naming it, not silently ignored."""
    inst = uniform(5, 2, seed=0)
    with pytest.raises(InputError, match="bogus") as e:
        solve(inst, "nearest", bogus=1)
    assert e.value.field == "option"
