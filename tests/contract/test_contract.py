"""Every method keeps the contract (mrta_opt.testing), and a user's method is held to the same.

One test per clause, parametrised over the installed methods, so a failure names both.
"""

from __future__ import annotations

import json
from dataclasses import fields
from typing import Any

import pytest

from mrta_opt import InputError, Instance, Result, Solution, Status, available_methods
from mrta_opt.core.generate import uniform
from mrta_opt.core.options import NoOptions
from mrta_opt.core.result import STOP_REASONS, Info
from mrta_opt.methods.registry import get_spec, register, solve, unregister
from mrta_opt.methods.spec import MethodSpec, function_method
from mrta_opt.testing import CLAUSES, PASSED, check_method

#: Breaches the contract found in our own methods, until they are fixed (strict: a fix makes
#: the test fail until the entry goes).
KNOWN_BREACHES: dict[tuple[str, str], str] = {}


def _methods(clause: str) -> list[Any]:
    return [pytest.param(m, marks=pytest.mark.xfail(reason=KNOWN_BREACHES[(m, clause)],
                                                    raises=AssertionError, strict=True))
            if (m, clause) in KNOWN_BREACHES else m
            for m in available_methods()]


def _holds(method: str, clause: str) -> None:
    outcome = check_method(method, clauses=[clause], time_limit=0.3)
    if outcome[clause] != PASSED:
        pytest.skip(outcome[clause])


@pytest.mark.parametrize("method", _methods("feasible"))
def test_the_result_is_checked_feasible_and_within_the_cap(method: str) -> None:
    _holds(method, "feasible")


@pytest.mark.parametrize("method", available_methods())
def test_a_registered_methods_info_is_a_typed_info_of_json_values(method: str) -> None:
    """Each of our methods declares its facts as an Info subclass (nearest an empty Info),
    whose to_dict() plain json.dumps takes; a user's method may still return a dict."""
    spec = get_spec(method)
    if spec.scenario == "fire":
        from mrta_opt.blocks.imitation.scenario import fire_instance

        inst = fire_instance(12, 3, 1, max_tasks_per_robot=4)
    else:
        inst = uniform(12, 3, 1, max_tasks_per_robot=4)
    res = solve(inst, method, seed=0,
                time_limit=0.3 if spec.default_time_limit is not None else None)
    assert isinstance(res.info, Info), type(res.info)
    doc = json.loads(json.dumps(res.info.to_dict()))
    assert doc == dict(res.info) and set(doc) == {f.name for f in fields(res.info)}
    assert res.stop_reason is None or res.stop_reason in STOP_REASONS


@pytest.mark.parametrize("method", _methods("reproducible"))
def test_the_same_seed_gives_the_same_routes(method: str) -> None:
    _holds(method, "reproducible")


@pytest.mark.parametrize("method", _methods("unknown_option"))
def test_an_unknown_option_is_an_input_error(method: str) -> None:
    _holds(method, "unknown_option")


@pytest.mark.parametrize("method", _methods("warm_start"))
def test_never_worse_than_a_warm_start_or_refuses_one(method: str) -> None:
    _holds(method, "warm_start")


@pytest.mark.parametrize("method", _methods("edge_cases"))
def test_zero_tasks_one_robot_closed_routes_and_duplicate_points(method: str) -> None:
    _holds(method, "edge_cases")


@pytest.mark.parametrize("method", _methods("optimum"))
def test_no_cost_below_a_proven_optimum(method: str) -> None:
    _holds(method, "optimum")


@pytest.mark.parametrize("method", _methods("objective"))
def test_each_objective_is_optimised_with_its_cost_or_refused_naming_objective(method: str
                                                                               ) -> None:
    """Under makespan and sum+makespan: a checked result whose cost is the objective's value,
    or an InputError naming objective (issue 16)."""
    outcome = check_method(method, clauses=["objective"], time_limit=0.3)
    spec = get_spec(method)
    if outcome["objective"] != PASSED:
        # only a method whose spec does not list the objectives may refuse them
        assert spec.objectives == ("sum",), outcome
        pytest.skip(outcome["objective"])


@pytest.mark.parametrize("method", _methods("fleet"))
def test_each_fleet_field_is_honoured_or_refused_naming_it(method: str) -> None:
    """On instances with loads, windows, skills, per-robot caps, speeds and shifts, end points:
    a checked feasible result when the spec honours every field used, else an InputError
    naming one it does not (issue 25). nearest honours them all, ortools and clustered-ls the
    loads, skills and per-robot caps."""
    outcome = check_method(method, clauses=["fleet"], time_limit=0.3)
    if method in ("nearest", "ortools", "clustered-ls"):
        assert outcome["fleet"] == PASSED
    if outcome["fleet"] != PASSED:
        assert get_spec(method).honours == (), outcome
        pytest.skip(outcome["fleet"])


def test_the_fleet_instances_bind() -> None:
    """The clause's instances constrain: today's nearest routes break the loads, skills and
    caps of the contract's base (and, on others, windows and shifts), so a method that ran on
    them ignoring a field would be caught."""
    from mrta_opt import evaluate, solve, uniform
    from mrta_opt.testing import fleet_instances

    base = uniform(10, 3, 9, max_tasks_per_robot=None)
    plain = solve(base, "nearest").solution
    assert plain is not None
    broken = {evaluate(inst, plain).field for inst in fleet_instances(base)}
    assert {"capacity", "skills", "max_tasks"} <= broken
    base = uniform(10, 3, 1, max_tasks_per_robot=None)
    plain = solve(base, "nearest").solution
    assert plain is not None
    broken = {evaluate(inst, plain).field for inst in fleet_instances(base)}
    assert {"time_window"} <= broken


# --- a user's method -------------------------------------------------------------------------


def greedy(instance: Instance, *, seed: int, time_limit: float | None, n_jobs: int,
           warm_start: Solution | None) -> Result:
    """A user's heuristic: each task, in index order, to the nearest robot start with room;
    a warm start is returned as it is (so never worse)."""
    if warm_start is not None:
        return Result("greedy", Status.FEASIBLE, warm_start)
    routes: list[list[int]] = [[] for _ in range(instance.n_robots)]
    for t in range(instance.n_tasks):
        room = [i for i in range(instance.n_robots) if len(routes[i]) < instance.cap]
        routes[min(room, key=lambda i: instance.robot_task[i, t])].append(t)
    return Result("greedy", Status.FEASIBLE, Solution(routes))


def test_a_registered_user_method_passes_the_contract() -> None:
    """register(name, fn) then check_method(name): every clause holds."""
    register("greedy-contract-test", greedy, options=NoOptions)
    try:
        outcome = check_method("greedy-contract-test")
    finally:
        unregister("greedy-contract-test")
    # a user's method optimises the total length, and honours no fleet field, unless its
    # spec says more
    assert outcome["objective"].startswith("not applicable: refuses objective")
    assert outcome["fleet"].startswith("not applicable: refuses every fleet field")
    assert outcome == {**dict.fromkeys(CLAUSES, PASSED), "objective": outcome["objective"],
                       "fleet": outcome["fleet"]}


def test_a_method_spec_is_checked_and_left_unregistered() -> None:
    """check_method(spec) registers the spec for the check only."""
    spec = function_method("greedy-spec-test", greedy, options=NoOptions,
                           summary="a user's greedy")
    outcome = check_method(spec)
    assert {v for k, v in outcome.items() if k not in ("objective", "fleet")} == {PASSED}
    assert "greedy-spec-test" not in available_methods()


def test_a_module_attribute_name_is_checked() -> None:
    """A "module:attribute" name works as it does in solve()."""
    assert check_method("mrta_opt.methods.nearest:SPEC", clauses=["feasible"]) == {
        "feasible": PASSED}


def test_a_method_ignoring_the_cap_fails_with_the_method_and_the_clause() -> None:
    """All tasks on robot 0: the first clause fails, naming method, clause and instance."""

    def one_robot(instance: Instance, **_: Any) -> Result:
        return Result("x", Status.FEASIBLE, Solution(
            [list(range(instance.n_tasks))] + [[]] * (instance.n_robots - 1)))

    spec = MethodSpec("ignores-cap-test", lambda inst, b, o, w: one_robot(inst))
    with pytest.raises(AssertionError, match=r"ignores-cap-test: contract clause 'feasible' on "
                                             r"instance uniform-12x3-seed1: .*cap"):
        check_method(spec)
    assert "ignores-cap-test" not in available_methods()


def test_a_method_worse_than_its_warm_start_fails() -> None:
    """A method that takes a warm start but hands each robot the next robot's route is
    costlier than the start: the warm start clause says so."""

    def shifted(instance: Instance, *, warm_start: Solution | None, **kw: Any) -> Result:
        if warm_start is None:
            return greedy(instance, warm_start=None, **kw)
        r = warm_start.routes
        return Result("x", Status.FEASIBLE, Solution(r[1:] + r[:1]))

    spec = function_method("worse-warm-test", shifted, options=NoOptions)
    with pytest.raises(AssertionError, match=r"worse-warm-test: contract clause 'warm_start' "
                                             r".*worse than the warm start"):
        check_method(spec)


def test_a_method_accepting_any_option_fails() -> None:
    """A function that swallows every keyword breaks the unknown-option clause."""

    def lax(instance: Instance, **kw: Any) -> Result:
        return greedy(instance, seed=0, time_limit=None, n_jobs=1, warm_start=kw["warm_start"])

    with pytest.raises(AssertionError, match=r"'unknown_option'.*was accepted"):
        check_method(function_method("lax-test", lax), clauses=["unknown_option"])


def test_an_unknown_clause_or_a_taken_name_is_an_input_error() -> None:
    with pytest.raises(InputError, match="clauses"):
        check_method("nearest", clauses=["fast"])
    with pytest.raises(InputError, match="another registered method"):
        check_method(function_method("nearest", greedy))



def test_a_method_claiming_a_field_it_ignores_fails_the_fleet_clause() -> None:
    """A spec that says it honours every fleet field but routes as if there were none breaks
    the fleet clause (its routes fail the check), naming method and clause."""
    from mrta_opt.blocks.search.constructive import nearest_routes
    from mrta_opt.core.fleet import FLEET_FIELDS

    spec = MethodSpec("claims-fleet-test",
                      lambda inst, b, o, w: Result("x", Status.FEASIBLE,
                                                   Solution(nearest_routes(inst))),
                      honours=FLEET_FIELDS, takes_warm_start=False)
    with pytest.raises(AssertionError, match=r"claims-fleet-test: contract clause 'fleet'"):
        check_method(spec, clauses=["fleet"])


def test_a_user_method_without_honours_refuses_every_fleet_field() -> None:
    """A user's method honours no fleet field unless its spec says so: solve refuses the
    instance naming the first field, with the methods that honour it."""
    spec = function_method("plain-fleet-test", greedy, options=NoOptions)
    outcome = check_method(spec, clauses=["fleet"])
    assert outcome["fleet"].startswith("not applicable: refuses every fleet field")
    inst = Instance([[0, 0]], [[1, 1]], task_fields={"service_time": [1.0]})
    register(spec)
    try:
        with pytest.raises(InputError) as e:
            from mrta_opt import solve

            solve(inst, "plain-fleet-test")
    finally:
        unregister("plain-fleet-test")
    assert e.value.field == "service_time" and "'nearest'" in str(e.value)


def test_honours_must_name_fleet_fields() -> None:
    """MethodSpec(honours=...) takes names from FLEET_FIELDS only."""
    with pytest.raises(InputError, match="honours"):
        MethodSpec("bad-honours-test", lambda *a: None, honours=("demnd",))
