"""ortools on fleet instances: the loads, skills and per-robot caps (OR-Tools dimensions and
vehicle domains), the clock (a time dimension) and end points, against brute force on tiny
instances; the Solomon and Gehring-Homberger files solved feasibly; routes the float check
refuses never reported."""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import Any

import pytest
from _fleet_tiny import optimum_by_the_check

from mrta_opt import Instance, evaluate, solve
from mrta_opt.core.fleet import FLEET_FIELDS
from mrta_opt.core.io import read_instance
from mrta_opt.methods.ortools import HONOURS

DATA = Path(__file__).resolve().parents[1] / "data"
TASKS = [[1.0, 0.0], [2.0, 1.0], [8.0, 1.0], [9.0, 0.0], [5.0, 4.0]]


_optimum = optimum_by_the_check


CASES: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {
    "loads": ({"demand": [2, 1, 2, 1, 2]}, {"capacity": [3, 5]}),
    "vector loads": ({"demand": [[1, 0], [0, 1], [1, 1], [1, 0], [0, 2]]},
                     {"capacity": [[2, 2], [2, 3]]}),
    "skills": ({"skills": [["a"], [], ["a"], [], []]}, {"skills": [["a"], []]}),
    "max_tasks": ({}, {"max_tasks": [1, None]}),
    "together": ({"demand": [1, 1, 2, 1, 1], "skills": [[], ["a"], [], [], []]},
                 {"capacity": [4, 3], "skills": [[], ["a"]], "max_tasks": [3, 3]}),
}


@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize("case", list(CASES))
def test_ortools_keeps_loads_skills_and_caps_and_finds_the_optimum(case: str,
                                                                   closed: bool) -> None:
    """5 tasks, 2 robots: a checked feasible result never cheaper than the brute-force
    optimum, and (OR-Tools' guided local search on so small a model) equal to it."""
    raw_t, raw_r = CASES[case]
    inst = Instance([[0, 0], [10, 0]], TASKS, return_to_start=closed,
                    task_fields=raw_t or None, robot_fields=raw_r or None)
    res = solve(inst, "ortools", time_limit=1.0)
    assert res.checked and res.solution is not None and res.cost is not None
    assert evaluate(inst, res.solution).feasible
    best = _optimum(inst)
    assert res.cost >= best - 1e-9
    assert math.isclose(res.cost, best, rel_tol=1e-9), (res.solution.routes, best)


def test_fractional_loads_fit_as_the_check_says() -> None:
    """0.3 three times fits a capacity of 0.9 (within the check's 1e-9 relative), and 0.3 twice
    does not fit 0.5: OR-Tools' integer loads are no looser and no tighter than that."""
    inst = Instance([[0, 0]], [[1, 0], [2, 0], [3, 0]], task_fields={"demand": [0.3] * 3},
                    robot_fields={"capacity": [0.9]})
    res = solve(inst, "ortools", time_limit=1.0, solution_limit=20)
    assert res.solution is not None and res.solution.routes == ((0, 1, 2),)
    inst = Instance([[0, 0], [9, 0]], [[1, 0], [2, 0], [3, 0]],
                    task_fields={"demand": [0.3] * 3}, robot_fields={"capacity": [0.5, 0.5]})
    assert solve(inst, "ortools", time_limit=1.0).solution is None


def test_the_published_cvrp_optimum_is_never_beaten() -> None:
    """P-n16-k8 (optimum 450): ortools' routes keep the capacity and cost at least 450."""
    inst = read_instance(DATA / "P-n16-k8.vrp")
    res = solve(inst, "ortools", time_limit=2.0)
    assert res.cost is not None and res.cost >= 450.0
    assert res.solution is not None and evaluate(inst, res.solution).feasible


def test_ortools_honours_every_fleet_field() -> None:
    assert set(HONOURS) == set(FLEET_FIELDS)


ROBOTS = [[0.0, 0.0], [10.0, 0.0]]


def _clock_optimum(tf: dict[str, Any], rf: dict[str, Any], closed: bool,
                   objective: str) -> float:
    """The optimum by enumeration, with its own clock, loads, skills and caps (sharing no code
    with the solver nor with mrta_opt's check): every owner of every task, every order of each
    robot's tasks."""
    n_t, n_a = len(TASKS), len(ROBOTS)
    service = tf.get("service_time", [0.0] * n_t)
    window = [w or [-math.inf, math.inf] for w in tf.get("time_window", [None] * n_t)]
    speed = rf.get("speed", [1.0] * n_a)
    shift = rf.get("shift", [[0.0, math.inf]] * n_a)
    ends = rf.get("end", [None] * n_a)
    demand = tf.get("demand", [0] * n_t)
    capacity = rf.get("capacity", [math.inf] * n_a)
    needs, has = tf.get("skills", [[]] * n_t), rf.get("skills", [[]] * n_a)
    timed = any(k in tf for k in ("service_time", "time_window")) or any(
        k in rf for k in ("speed", "shift"))

    def dist(p: list[float], q: list[float]) -> float:
        return math.sqrt((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2)

    def route(i: int, order: tuple[int, ...]) -> tuple[float, float] | None:
        """(length, finish) of robot i doing ``order``, or None when a limit breaks."""
        if not order:
            return 0.0, -math.inf
        if len(order) > (rf.get("max_tasks") or [n_t] * n_a)[i]:
            return None
        if sum(demand[t] for t in order) > capacity[i]:
            return None
        if any(not set(needs[t]) <= set(has[i]) for t in order):
            return None
        end = ends[i]
        home = ROBOTS[end] if isinstance(end, int) else end if end else (
            ROBOTS[i] if closed else None)
        at, clock, length = ROBOTS[i], float(shift[i][0]), 0.0
        for t in order:
            leg = dist(at, TASKS[t])
            length += leg
            clock = max(clock + leg / speed[i], window[t][0])
            if clock > window[t][1] * (1 + 1e-9):
                return None
            clock += service[t]
            at = TASKS[t]
        if home is not None:
            length += dist(at, home)
            clock += dist(at, home) / speed[i]
        limit = shift[i][1] if shift[i][1] is not None else math.inf
        return (length, clock) if clock <= limit * (1 + 1e-9) else None

    best = math.inf
    for owner in itertools.product(range(n_a), repeat=n_t):
        groups = [[t for t in range(n_t) if owner[t] == i] for i in range(n_a)]
        for orders in itertools.product(*(itertools.permutations(g) for g in groups)):
            done = [route(i, o) for i, o in enumerate(orders)]
            if any(r is None for r in done):
                continue
            lengths = [r[0] for r in done if r is not None]
            finish = max((r[1] if timed else r[0]) for r, o in zip(done, orders, strict=True)
                         if r is not None and o)
            best = min(best, sum(lengths) if objective == "sum" else finish)
    return best


#: Each clock field alone, then all the fleet fields together; on ROBOTS and TASKS each binds
#: (the windows and shifts under "sum", the service times and speeds under "makespan").
CLOCK_CASES: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {
    "service_time": ({"service_time": [3.0, 1.0, 2.0, 1.0, 2.5]}, {}),
    "time_window": ({"time_window": [[8.0, 20.0], None, [0.0, 3.0], None, [0.0, 7.0]]}, {}),
    "speed": ({}, {"speed": [1.0, 3.0]}),
    "shift": ({}, {"shift": [[0.0, 19.0], [2.0, 4.0]]}),
    "end": ({}, {"end": [1, [5.0, 0.0]]}),
    "together": ({"service_time": [1.0, 0.5, 1.0, 0.5, 1.0],
                  "time_window": [[6.0, 30.0], None, [0.0, 4.0], None, [0.0, 12.0]],
                  "demand": [1, 1, 2, 1, 1], "skills": [[], ["a"], [], [], []]},
                 {"speed": [1.0, 2.0], "shift": [[0.0, 40.0], [1.0, 25.0]], "end": [None, 0],
                  "capacity": [4, 4], "skills": [["a"], []], "max_tasks": [3, 4]}),
}


@pytest.mark.parametrize("objective", ["sum", "makespan"])
@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize("case", list(CLOCK_CASES))
def test_ortools_keeps_the_clock_and_finds_the_brute_force_optimum(case: str, closed: bool,
                                                                   objective: str) -> None:
    """5 tasks, 2 robots: the check says feasible, the cost is never below the optimum of an
    enumeration with its own clock, and (so small a model) equals it."""
    tf, rf = CLOCK_CASES[case]
    inst = Instance(ROBOTS, TASKS, return_to_start=closed, objective=objective,
                    task_fields=tf or None, robot_fields=rf or None)
    res = solve(inst, "ortools", time_limit=1.0)
    assert res.solution is not None and res.cost is not None, res.info
    assert evaluate(inst, res.solution).feasible
    best = _clock_optimum(tf, rf, closed, objective)
    assert res.cost >= best * (1 - 1e-9)
    assert math.isclose(res.cost, best, rel_tol=1e-9), (res.solution.routes, best)


def test_a_window_narrower_than_a_step_keeps_its_task() -> None:
    """A window [1.1, 1.1] is no whole number of steps wide: the model keeps the one step
    below its close, and the float check accepts the route (the robot waits to 1.1)."""
    inst = Instance([[0, 0]], [[1, 0], [2, 0]], task_fields={"time_window": [[1.1, 1.1], None]})
    res = solve(inst, "ortools", time_limit=0.3)
    assert res.solution is not None and res.solution.routes == ((0, 1),)
    assert evaluate(inst, res.solution).schedules[0].visits[0].service_start == 1.1


def test_routes_the_check_refuses_are_never_reported(monkeypatch: pytest.MonkeyPatch) -> None:
    """Should the float check refuse what the integer model accepted, the result carries no
    solution (no_solution) and the check's reason."""
    import mrta_opt.methods.ortools as mod
    from mrta_opt.core.solution import Evaluation

    def refuse(instance: Instance, solution: Any) -> Evaluation:
        return Evaluation(False, "task 0 on route 0 starts late", 0.0, 0.0, (), field="time_window")

    monkeypatch.setattr(mod, "evaluate", refuse)
    inst = Instance(ROBOTS, TASKS, task_fields={"service_time": [1.0] * 5})
    res = solve(inst, "ortools", time_limit=0.3)
    assert res.solution is None and res.status == "no_solution"
    assert res.info["refused_by_check"] == "task 0 on route 0 starts late"


@pytest.mark.parametrize("name", ["tiny-solomon.txt", "C1_2_1.txt"])
def test_the_solomon_files_are_solved_feasibly(name: str) -> None:
    """The hand-written Solomon file and C1_2_1 (Gehring-Homberger, 200 customers; best known
    2698.6 with distances truncated to one decimal, so no lower with unrounded ones): routes
    the check accepts, never below the published cost."""
    inst = read_instance(DATA / name)
    res = solve(inst, "ortools", time_limit=3.0)
    assert res.solution is not None and res.cost is not None, res.info
    assert evaluate(inst, res.solution).feasible
    if name == "C1_2_1.txt":
        assert res.cost >= 2698.6


def test_a_clock_without_travel_or_service_is_solved() -> None:
    """Every point one spot, windows but no service: the horizon bound is 0 (no division by
    it), and the routes are checked feasible."""
    inst = Instance([[1, 1]], [[1, 1], [1, 1]], task_fields={"time_window": [[0, 0], None]})
    res = solve(inst, "ortools", time_limit=0.3)
    assert res.solution is not None and evaluate(inst, res.solution).feasible
