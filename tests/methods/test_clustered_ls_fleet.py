"""clustered-ls on fleet instances: the loads, skills, per-robot caps and clocks (windows,
service times, speeds, shifts) it honours, against brute force on tiny instances and published
CVRPLIB optima; the end points and objectives it refuses, naming them; an honest
``no_solution`` when no route set keeps the limits."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from _fleet_tiny import optimum_by_the_check

from mrta_opt import InputError, Instance, evaluate, solve
from mrta_opt.core.io import read_instance
from mrta_opt.core.status import Status
from mrta_opt.methods.clustered_ls import HONOURS
from mrta_opt.methods.registry import get_spec

DATA = Path(__file__).resolve().parents[1] / "data"
TASKS = [[1.0, 0.0], [2.0, 1.0], [8.0, 1.0], [9.0, 0.0], [5.0, 4.0], [4.0, -3.0]]
ROBOTS = [[0.0, 0.0], [10.0, 0.0], [5.0, 8.0]]


_optimum = optimum_by_the_check


CASES: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {
    "loads": ({"demand": [2, 1, 2, 1, 2, 3]}, {"capacity": [4, 5, 3]}),
    "fractional loads": ({"demand": [0.3, 0.3, 0.3, 0.4, 0.2, 0.5]},
                         {"capacity": [0.9, 0.6, 0.7]}),
    "vector loads": ({"demand": [[1, 0], [0, 1], [1, 1], [1, 0], [0, 2], [1, 1]]},
                     {"capacity": [[2, 2], [2, 3], [1, 1]]}),
    "skills": ({"skills": [["a"], [], ["a"], ["b"], [], ["a", "b"]]},
               {"skills": [["a"], ["b"], ["a", "b"]]}),
    "max_tasks": ({}, {"max_tasks": [1, None, 2]}),
    "together": ({"demand": [1, 1, 2, 1, 1, 2], "skills": [[], ["a"], [], [], ["a"], []]},
                 {"capacity": [4, 3, 3], "skills": [[], ["a"], ["a"]], "max_tasks": [3, 2, 2]}),
    # windows that bind (the optimum 15.90 open, 30.75 closed; 13.30 and 24.54 without),
    # with service times; an early window to wait for
    "windows": ({"service_time": [1, 1, 2, 1, 1, 1],
                 "time_window": [[0, 2], [0, 11], [0, 12], [0, 4], [3, None], [0, 7]]}, {}),
    "speed+shift": ({"service_time": [0.5] * 6},
                    {"speed": [1, 2, 0.5], "shift": [[0, 9], [2, 12], [0, 20]]}),
    "all": ({"demand": [1, 1, 2, 1, 1, 2], "skills": [[], ["a"], [], [], ["a"], []],
             "service_time": [1] * 6, "time_window": [None, [0, 9], None, [0, 8], None, None]},
            {"capacity": [4, 3, 4], "skills": [[], ["a"], ["a"]], "max_tasks": [3, 2, 3],
             "speed": [1, 1.5, 1], "shift": [[0, 30], [0, 25], [1, 30]]}),
}


@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize("case", list(CASES))
def test_clustered_ls_keeps_the_limits_and_never_beats_brute_force(case: str,
                                                                   closed: bool) -> None:
    """6 tasks, 3 robots, each constraint alone and together (the clock's too): a checked
    feasible result, never cheaper than the brute-force optimum, and (on so small an instance,
    1000 rounds) equal to it."""
    raw_t, raw_r = CASES[case]
    inst = Instance(ROBOTS, TASKS, return_to_start=closed, max_tasks_per_robot=3,
                    task_fields=raw_t or None, robot_fields=raw_r or None)
    res = solve(inst, "clustered-ls", seed=0)
    assert res.checked and res.solution is not None and res.cost is not None
    ev = evaluate(inst, res.solution)
    assert ev.feasible, ev.reason
    best = _optimum(inst)
    assert res.cost >= best - 1e-9
    assert math.isclose(res.cost, best, rel_tol=1e-9), (res.solution.routes, best)
    assert res.info["start_repair"] in ("kept", "repaired", "nearest")


@pytest.mark.parametrize("seed", range(4))
def test_random_tiny_fleets_never_beat_brute_force(seed: int) -> None:
    """Random loads, skills, own caps, windows, service times, speeds and shifts on 6 tasks and
    2 robots (open and closed by seed):
    the result is feasible and at least the optimum; or ``no_solution`` only where brute force
    finds none either."""
    rng = np.random.default_rng(seed)
    tasks = rng.uniform(0, 10, size=(6, 2))
    robots = rng.uniform(0, 10, size=(2, 2))
    demand = rng.integers(1, 4, size=6).tolist()
    early = rng.uniform(0, 20, size=6)
    window = [[float(e), float(e) + 15.0] if rng.random() < 0.5 else None for e in early]
    inst = Instance(robots, tasks, return_to_start=bool(seed % 2),
                    task_fields={"demand": demand,
                                 "skills": [["s"] if rng.random() < 0.3 else [] for _ in range(6)],
                                 "service_time": rng.uniform(0, 2, size=6).tolist(),
                                 "time_window": window},
                    robot_fields={"capacity": [int(sum(demand)) // 2 + 1, sum(demand)],
                                  "skills": [["s"], []], "max_tasks": [4, None],
                                  "speed": [1.0, 1.5], "shift": [[0, 80], [0, 70]]})
    best = _optimum(inst)
    res = solve(inst, "clustered-ls", seed=seed)
    if res.solution is None:
        assert res.status is Status.NO_SOLUTION and best == math.inf
        return
    assert evaluate(inst, res.solution).feasible
    assert res.cost is not None and res.cost >= best - 1e-9


def test_the_published_optimum_of_p_n16_k8_is_never_beaten() -> None:
    """P-n16-k8 (CVRPLIB, Augerat's set P; optimum 450): routes that keep the capacity and
    cost at least 450."""
    inst = read_instance(DATA / "P-n16-k8.vrp")
    res = solve(inst, "clustered-ls", seed=0)
    assert res.solution is not None and evaluate(inst, res.solution).feasible
    assert res.cost is not None and res.cost >= 450.0 - 1e-9


def test_a_n32_k5_is_solved_near_its_published_optimum() -> None:
    """A-n32-k5 (CVRPLIB, Augerat's set A: real demands, capacity 100, 82% used by 5 robots;
    proven optimum 784): feasible and at least 784 in a few seconds; the gap is printed,
    not asserted tight (0% with seeds 0-2 when this was written, 0.4 s each)."""
    inst = read_instance(DATA / "A-n32-k5.vrp")
    res = solve(inst, "clustered-ls", seed=0)
    assert res.solution is not None and evaluate(inst, res.solution).feasible
    assert res.cost is not None and res.cost >= 784.0 - 1e-9
    print(f"A-n32-k5: {res.cost:g}, gap {res.cost / 784.0 - 1:.2%}, {res.runtime_s:.2f} s")
    assert res.cost <= 1.10 * 784.0  # a loose guard against a broken search, not a target


def test_a_gehring_homberger_vrptw_is_solved_near_its_best_known_cost() -> None:
    """C1_2_1 (200 customers, capacity 200, windows, service times 90, 50 vehicles; best known
    2698.6 on distances truncated to one decimal): feasible on the exact distances, at most
    10% above (0.22% with 20 routes in 1.1-3.8 s when this was written); the gap is printed."""
    inst = read_instance(DATA / "C1_2_1.txt")
    res = solve(inst, "clustered-ls", seed=0)
    assert res.solution is not None and evaluate(inst, res.solution).feasible
    assert res.cost is not None
    print(f"C1_2_1: {res.cost:.1f}, {res.cost / 2698.6 - 1:+.2%} against 2698.6, "
          f"{res.runtime_s:.1f} s")
    assert res.cost <= 1.10 * 2698.6  # a loose guard against a broken search, not a target


def test_no_route_set_that_keeps_the_loads_is_no_solution() -> None:
    """Demands 2, 2, 2 and two capacities of 3 pass every necessary check but pack into no
    route set: ``no_solution``, never an overloaded route."""
    inst = Instance([[0, 0], [5, 0]], [[1, 0], [2, 0], [3, 0]],
                    task_fields={"demand": [2, 2, 2]}, robot_fields={"capacity": [3, 3]})
    res = solve(inst, "clustered-ls", seed=0)
    assert res.status is Status.NO_SOLUTION and res.solution is None
    assert "stranded" in res.info["note"]


def test_the_spec_honours_every_field_but_end_points() -> None:
    assert set(get_spec("clustered-ls").honours) == set(HONOURS) == {
        "demand", "capacity", "service_time", "time_window", "skills", "max_tasks", "speed",
        "shift"}


def test_end_points_are_refused() -> None:
    """The field the search does not keep: an InputError naming ``end``, before any
    search."""
    inst = Instance(ROBOTS, TASKS, robot_fields={"end": [1, None, None]})
    with pytest.raises(InputError) as e:
        solve(inst, "clustered-ls")
    assert e.value.field == "end"


@pytest.mark.parametrize("objective", ["makespan", "sum+makespan"])
def test_fleet_fields_under_a_makespan_objective_are_refused(objective: str) -> None:
    """The min-max search keeps no fleet field: an InputError naming the first field given."""
    inst = Instance(ROBOTS, TASKS, objective=objective, task_fields={"demand": [1] * 6},
                    robot_fields={"capacity": [3, 3, 3]})
    with pytest.raises(InputError) as e:
        solve(inst, "clustered-ls", ils_iterations=5)
    assert e.value.field == "demand"
