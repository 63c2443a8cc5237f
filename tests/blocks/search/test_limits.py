"""The fleet's limits in the compiled min-sum search (mrta_opt.blocks.search.limits): caps,
loads and skills as the search reads them, the repair of a start that breaks them, and every
move and reinsertion keeping them."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from mrta_opt import Instance, uniform
from mrta_opt.blocks.search.constructive import nearest_routes
from mrta_opt.blocks.search.limits import repair_routes, search_limits
from mrta_opt.blocks.search.localsearch import LSParams, improve_routes
from mrta_opt.blocks.search.regions import improve_in_regions
from mrta_opt.core.errors import InputError
from mrta_opt.core.solution import evaluate


def _fleet(n_t: int, n_a: int, seed: int, *, closed: bool = False, dims: int = 1,
           skills: bool = True, caps: bool = True) -> Instance:
    """A uniform instance whose loads bind (total demand 80% of the total capacity), half
    the tasks needing a skill only some robots have, and per-robot caps; every field
    optional."""
    base = uniform(n_t, n_a, seed, max_tasks_per_robot=None, return_to_start=closed)
    rng = np.random.default_rng(seed + 7)
    demand = rng.integers(1, 10, size=(n_t, dims)).astype(float)
    capacity = np.tile(np.ceil(demand.sum(axis=0) / (0.8 * n_a)), (n_a, 1))
    tf: dict[str, Any] = {"demand": demand.tolist() if dims > 1 else demand[:, 0].tolist()}
    rf: dict[str, Any] = {"capacity": capacity.tolist() if dims > 1 else capacity[:, 0].tolist()}
    if skills:
        tf["skills"] = [["arm"] if t % 2 else [] for t in range(n_t)]
        rf["skills"] = [["arm"] if r % 2 == 0 else [] for r in range(n_a)]
    if caps:
        rf["max_tasks"] = [n_t // 2 if r % 3 == 0 else None for r in range(n_a)]
    return base.with_(task_fields=tf, robot_fields=rf)


def test_no_fleet_field_means_no_dimension_and_the_shared_cap() -> None:
    """Today's instance: no load dimension, every robot's cap L_t (today's search)."""
    inst = uniform(30, 4, 0)
    lim = search_limits(inst)
    assert lim.dims == 0 and lim.demand.shape == (30, 0) and lim.limit.shape == (4, 0)
    assert lim.cap == inst.cap


def test_own_caps_and_skills_become_loads() -> None:
    """An own cap below L_t: a count dimension (each task 1, each robot its own cap, L_t where
    none); a skill some robot lacks: a dimension where tasks needing it load 1 and the robots
    without it may load nothing; a skill every robot has, and a capacity that bounds nothing
    (no demand), add none."""
    inst = Instance([[0, 0], [1, 0], [2, 0]], [[0, 1], [1, 1]], max_tasks_per_robot=2,
                    task_fields={"skills": [["a", "b"], ["b"]]},
                    robot_fields={"skills": [["a", "b"], ["b"], ["a", "b"]],
                                  "capacity": [5, 5, 5], "max_tasks": [1, None, 3]})
    lim = search_limits(inst)
    assert lim.dims == 2 and lim.cap == 2
    assert lim.demand.tolist() == [[1.0, 1.0], [1.0, 0.0]]
    assert lim.limit[:, 0].tolist() == [1.0, 2.0, 2.0]
    assert lim.limit[:, 1].tolist() == [np.inf, 0.0, np.inf]


@pytest.mark.parametrize("seed", range(6))
def test_repair_makes_a_broken_start_keep_every_limit(seed: int) -> None:
    """Today's greedy ignores loads, skills and own caps; the repair of its routes passes the
    check (each task once, every limit kept)."""
    inst = _fleet(40, 5, seed, dims=1 + seed % 2)
    start = nearest_routes(inst.with_(task_fields=None, robot_fields=None))
    assert not evaluate(inst, start).feasible
    fixed = repair_routes(inst, start)
    assert fixed is not None
    ev = evaluate(inst, fixed)
    assert ev.feasible, ev.reason


@pytest.mark.parametrize("seed", range(4))
def test_repair_makes_a_broken_start_keep_every_window_and_shift(seed: int) -> None:
    """Windows (half the tasks), service times, speeds and shifts that today's routes break:
    the repair's routes pass the check."""
    inst = _fleet(40, 5, seed, closed=bool(seed % 2))
    rng = np.random.default_rng(seed)
    early = rng.uniform(0, 1500, size=40)
    tf = inst.task_fields.to_dict()
    tf.update(service_time=[5.0] * 40,
              time_window=[[float(e), float(e) + 1000] if t % 2 else None
                           for t, e in enumerate(early)])
    rf = inst.robot_fields.to_dict()
    rf.update(speed=[1.0, 1.5, 1.0, 2.0, 1.0], shift=[[0, 4000]] * 5)
    inst = inst.with_(task_fields=tf, robot_fields=rf)
    start = nearest_routes(inst.with_(task_fields=None, robot_fields=None))
    assert not evaluate(inst, start).feasible
    fixed = repair_routes(inst, start)
    assert fixed is not None
    ev = evaluate(inst, fixed)
    assert ev.feasible, ev.reason
    routes, _ = improve_routes(inst, fixed, np.random.default_rng(0), LSParams(ils_iterations=100))
    ev2 = evaluate(inst, routes)
    assert ev2.feasible, ev2.reason
    assert ev2.cost <= ev.cost + 1e-9


def test_repair_keeps_routes_that_keep_the_limits() -> None:
    inst = _fleet(12, 3, 1, skills=False, caps=False).with_(
        robot_fields={"capacity": [1000.0] * 3})
    start = nearest_routes(inst)
    assert repair_routes(inst, start) == [list(r) for r in start]


def test_repair_says_when_a_task_finds_no_place() -> None:
    """Demands 2, 2, 2 on two robots of capacity 3: every necessary condition holds (total 6
    <= 6, each fits), yet no packing exists; the repair says so (None)."""
    inst = Instance([[0, 0], [5, 0]], [[1, 0], [2, 0], [3, 0]],
                    task_fields={"demand": [2, 2, 2]}, robot_fields={"capacity": [3, 3]})
    assert repair_routes(inst, [[0, 1, 2], []]) is None


@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize("dims", [1, 2])
def test_every_move_keeps_the_limits(closed: bool, dims: int) -> None:
    """The descent and the ruin-and-recreate rounds, every move family on (cross too), keep
    each route within its cap, loads and skills (the check agrees) and never worsen the
    repaired start."""
    inst = _fleet(80, 6, 3, closed=closed, dims=dims)
    start = repair_routes(inst, nearest_routes(inst.with_(task_fields=None, robot_fields=None)))
    assert start is not None
    p = LSParams(ils_iterations=150, moves=("relocate", "oropt_inter", "swap", "cross",
                                            "two_opt_star", "two_opt", "oropt_intra",
                                            "two_opt_star_rev"))
    routes, info = improve_routes(inst, start, np.random.default_rng(0), p)
    ev = evaluate(inst, routes)
    assert ev.feasible, ev.reason
    assert ev.cost <= evaluate(inst, start).cost + 1e-9
    assert info["final_cost"] == pytest.approx(ev.cost, rel=1e-9)


def test_a_start_that_breaks_a_limit_is_refused() -> None:
    inst = _fleet(20, 3, 0)
    with pytest.raises(InputError) as e:
        improve_routes(inst, nearest_routes(inst.with_(task_fields=None, robot_fields=None)),
                       np.random.default_rng(0), LSParams(ils_iterations=1))
    assert e.value.field == "routes"


def test_regions_keep_the_fleet_fields() -> None:
    """Region by region, each region's sub-instance carries its robots' and tasks' fields, so
    the merged routes keep every limit."""
    inst = _fleet(90, 6, 2)
    start = repair_routes(inst, nearest_routes(inst.with_(task_fields=None, robot_fields=None)))
    assert start is not None
    routes, _ = improve_in_regions(inst, start, 0, LSParams(ils_iterations=30), 2)
    ev = evaluate(inst, routes)
    assert ev.feasible, ev.reason
