"""assignment (eqs. 3-5) and clustered-ga on fleet instances: per-robot caps, capacities and
skills kept in the assignment, against a brute force that shares no code with them
(tests/_fleet_tiny.py); the clock fields and end points refused by name."""

from __future__ import annotations

import math

import pytest
from _fleet_tiny import FleetCase, fleet_assignment_optimum, fleet_cases, fleet_routing_optimum

from mrta_opt import InputError, Instance, evaluate, solve
from mrta_opt.core.status import Status

CASES = fleet_cases()


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_assignment_is_the_brute_force_optimum_within_the_limits(case: FleetCase) -> None:
    """Each limit alone and together: eqs. 3-5's optimum within the caps, capacities and
    skills is the exhaustive one, and its routes pass the independent check."""
    best = fleet_assignment_optimum(case)
    res = solve(case.instance, "assignment", mip_rel_gap=0.0)
    if not math.isfinite(best):
        assert res.solution is None
        return
    assert res.status is Status.FEASIBLE and res.solution is not None
    assert evaluate(case.instance, res.solution).feasible
    assert res.info.assignment_objective == pytest.approx(best, rel=1e-7)


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_clustered_ga_keeps_the_limits(case: FleetCase) -> None:
    """clustered-ga's routes keep every limit and are never below the routing optimum; with
    no feasible assignment there are none."""
    best = fleet_routing_optimum(case)
    res = solve(case.instance, "clustered-ga", seed=0, max_iterations=50)
    if not math.isfinite(best):
        assert res.solution is None and res.status is Status.NO_SOLUTION
        return
    assert res.solution is not None and evaluate(case.instance, res.solution).feasible
    assert res.cost is not None and res.cost >= best - 1e-6


def test_clustered_ga_moves_only_what_the_limits_ask() -> None:
    """Two robots far apart, each with its own cluster of three; robot 1 may do only two: one
    task of its cluster moves to robot 0, the others stay."""
    tasks = [[0, 1], [1, 1], [1, 0], [20, 1], [21, 1], [21, 0]]
    inst = Instance([[0, 0], [20, 0]], tasks, robot_fields={"max_tasks": [None, 2]})
    res = solve(inst, "clustered-ga", seed=0, max_iterations=50)
    assert res.solution is not None
    assert sorted(res.solution.routes[1]) in ([3, 4], [3, 5], [4, 5])
    assert set(res.solution.routes[0]) >= {0, 1, 2}


@pytest.mark.parametrize("method", ["assignment", "clustered-ga"])
def test_time_fields_are_refused_by_name(method: str) -> None:
    """A window is no part of an assignment: refused, naming it."""
    inst = Instance([[0, 0], [9, 0]], [[1, 0], [2, 0], [8, 0]],
                    task_fields={"time_window": [[0, 5], None, None]})
    with pytest.raises(InputError) as err:
        solve(inst, method)
    assert err.value.field == "time_window"


def test_clustered_ga_refuses_fleet_fields_when_it_balances() -> None:
    """Balancing moves tasks by route lengths alone: with loads it is refused, naming them."""
    inst = Instance([[0, 0], [9, 0]], [[1, 0], [2, 0], [8, 0]], objective="makespan",
                    task_fields={"demand": [1, 1, 1]}, robot_fields={"capacity": [2, 2]})
    with pytest.raises(InputError) as err:
        solve(inst, "clustered-ga")
    assert err.value.field == "demand"
