"""Method ``ortools``: OR-Tools routing, the solver a practitioner would reach for instead.

Nodes are the tasks, one start node per robot and, for open routes, one shared dummy end that
every node reaches at zero cost. The cap ``L_t`` is a counting dimension. The search is
PATH_CHEAPEST_ARC (LOCAL_CHEAPEST_INSERTION with time fields) then GUIDED_LOCAL_SEARCH under a
time limit; distances are scaled to
integers for OR-Tools, and the reported cost is recomputed from the coordinates by the
independent check. Because the search stops on wall-clock time, two runs with the same seed can
differ; pass ``solution_limit`` for a reproducible run.

It honours every fleet field (docs/PROBLEM.md, "Fleets"). The loads, the skills and the
per-robot caps (:func:`_add_fleet`): one capacity dimension per dimension of ``demand``, the
allowed vehicles of each task, and the counting dimension with each robot's own cap. The end
points: one end node per robot, its arcs priced as the route's closing leg. The clock
(:func:`_add_clock`): a time dimension whose transit from a node is the leg's cost over the
vehicle's speed plus the node's service time (one transit matrix per speed), the windows as
the tasks' cumul ranges, the shift as the start's fixed cumul and the end's upper bound, and
slack for waiting; under a makespan objective that dimension's global span is the makespan
(the latest finish). OR-Tools counts in integers: times are multiplied by a power of two
(:func:`_clock_factor`: the horizon gets at most :data:`TIME_STEPS` steps, about ``1e-12`` of
it each) and rounded against the routes (transits, window opens and shift starts up, window
closes and shift ends down), so a schedule the rounded model accepts is one the check accepts.
The check (:func:`~mrta_opt.core.solution.evaluate`, in floats) has the last word anyway: routes
it refuses are never reported (``no_solution``, with its reason in ``refused_by_check``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from mrta_opt.core import interrupt
from mrta_opt.core.budget import Budget
from mrta_opt.core.errors import InputError
from mrta_opt.core.fleet import FLEET_FIELDS, TOLERANCE
from mrta_opt.core.instance import Instance
from mrta_opt.core.options import Options, option
from mrta_opt.core.result import Info, Result
from mrta_opt.core.solution import Solution, evaluate
from mrta_opt.core.status import from_ortools_routing
from mrta_opt.core.validate import Flag, OrNone, Whole
from mrta_opt.methods.spec import MethodSpec

__all__ = ["DEFAULT_TIME_LIMIT", "HONOURS", "SPEC", "OrtoolsInfo", "OrtoolsOptions"]

#: Seconds of guided local search when no time limit is given.
DEFAULT_TIME_LIMIT = 10.0
#: Longer time limits are cut to this (a century), well inside OR-Tools' protobuf Duration.
MAX_TIME_LIMIT = 100 * 365.25 * 86400.0
#: Distances are multiplied by this before rounding to int64 (sub-millimetre on a 500 box).
SCALE = 1000.0
#: The longest arc gets at least this many integer steps, whatever the coordinates' scale.
MIN_STEPS = 1e5
#: Upper bound on (nodes + 1) * longest scaled arc: any route sum stays far inside int64.
MAX_TOTAL = 2.0**52


def _scale_for(d_max: float, n: int) -> float:
    # a fixed SCALE rounds every arc of a micro-scale instance to 0 (OR-Tools then searches a
    # flat landscape) and overflows int64 on a huge one; SCALE stays where it is fine-grained
    # and safe, so results on the usual boxes do not change
    if d_max <= 0:
        return SCALE
    return min(max(SCALE, MIN_STEPS / d_max), MAX_TOTAL / ((n + 1) * d_max))


def _float_matrix(instance: Instance) -> tuple[np.ndarray, list[int], list[int]]:
    """Every arc's cost in the routing model's node numbering, with each vehicle's start and
    end node. Nodes: the tasks, one start per robot, then the ends: the starts themselves
    when routes return, one shared dummy end for open routes (every arc into it costs 0), or,
    with ``end`` points, one end node per robot (the arc from a task into it is that robot's
    closing leg, from its own start 0: a robot without tasks does not move)."""
    n_t, n_a = instance.n_tasks, instance.n_robots
    docks = instance.robot_fields.end is not None
    n = n_t + n_a + (n_a if docks else 0 if instance.return_to_start else 1)
    d = np.zeros((n, n))
    d[:n_t, :n_t] = instance.task_task
    d[n_t:n_t + n_a, :n_t] = instance.robot_task
    starts = list(range(n_t, n_t + n_a))
    if docks:
        for i in range(n_a):
            d[:n_t, n_t + n_a + i] = instance.closing_costs(i, np.arange(n_t))
        return d, starts, list(range(n_t + n_a, n))
    if instance.return_to_start:
        d[:n_t, n_t:n_t + n_a] = instance.task_robot  # the way back, in its own direction
    # open routes: every arc into the dummy end (last node) costs 0, so it stays zero
    # a robot start is never entered from another node except as its own route end
    return d, starts, starts if instance.return_to_start else [n - 1] * n_a


def _integers(d: np.ndarray, factor: float) -> list[list[int]]:
    """``d`` times ``factor``, rounded to int64 for OR-Tools."""
    scaled = np.rint(d * factor)
    if scaled.max(initial=0.0) * (len(d) + 1) >= 2.0**62:
        raise InputError("tasks", "coordinates are too large for OR-Tools' integer costs")
    out: list[list[int]] = scaled.astype(np.int64).tolist()
    return out


#: Under ``objective: makespan``, the span's weight over the arc costs: the longest route
#: dominates and the total breaks ties (OR-Tools' own min-max vehicle routing example uses 100).
SPAN_WEIGHT = 100


def _set_objective(instance: Instance, routing: Any, matrix: list[list[int]],
                   transit: int, span_of: str | None = None) -> None:
    """The arc costs (``sum``), or with the global span cost of a dimension: the longest route
    (a route-length dimension: every route's length starts at 0, so the span is the
    makespan), or ``span_of``, the time dimension (the latest finish, the shifts' earliest
    start being its 0), whose steps are the arc costs' own (:func:`_clock_factor`). A robot
    without tasks ends where it starts, at its shift start: with shifts that start apart the
    span then only guides the search (the reported cost is the check's)."""
    if instance.objective == "sum":
        routing.SetArcCostEvaluatorOfAllVehicles(transit)
        return
    if instance.objective == "makespan":
        arcs, span = transit, SPAN_WEIGHT
    else:
        # sum+makespan, weight w: arcs x 100 and span x round(100 w), so w is kept to 1/100
        # (the scale leaves int64 head room: _scale_for keeps a route set's total below 2^52)
        arcs = routing.RegisterTransitMatrix([[100 * v for v in row] for row in matrix])
        span = max(1, round(100 * instance.makespan_weight))
    routing.SetArcCostEvaluatorOfAllVehicles(arcs)
    if span_of is None:
        longest = sum(max(row) for row in matrix)  # no route is longer than this
        routing.AddDimension(transit, 0, longest, True, "length")
        span_of = "length"
    routing.GetDimensionOrDie(span_of).SetGlobalSpanCostCoefficient(span)


#: The fleet fields the model states (the spec's ``honours``).
HONOURS = FLEET_FIELDS
#: Scaled loads stay below this, so a route's load sum stays far inside int64.
MAX_LOAD = 2.0**50


def _load_units(demand: np.ndarray, capacity: np.ndarray) -> tuple[list[int], list[int]]:
    """One dimension's demands and capacities as int64 for OR-Tools: whole numbers as they
    are; else times a power of two (exact), the demands rounded up and the capacities, widened
    by half the check's relative slack (:data:`~mrta_opt.core.fleet.TOLERANCE`, so that 0.3
    three times fits 0.9 as the check says it does), rounded down. A route OR-Tools accepts
    is then within capacity for the check."""
    finite = capacity[np.isfinite(capacity)]
    top = max(float(demand.sum()), float(finite.max(initial=0.0)), 1.0)
    f, room = 1.0, 1.0
    whole = np.all(demand == np.floor(demand)) and np.all(finite == np.floor(finite))
    if not whole or top > MAX_LOAD:
        f = float(2.0 ** np.floor(np.log2(MAX_LOAD / top)))
        room = 1.0 + TOLERANCE / 2
    loads = np.ceil(demand * f)
    caps = np.where(np.isfinite(capacity), np.floor(capacity * f * room), MAX_LOAD * 4)
    return loads.astype(np.int64).tolist(), caps.astype(np.int64).tolist()


def _add_fleet(instance: Instance, manager: Any, routing: Any, n_nodes: int) -> None:
    """The loads (a capacity dimension per dimension of ``demand``), the skills (each task's
    allowed vehicles) and the per-robot caps (a counting dimension) of a fleet instance."""
    fleet = instance.fleet
    n_t, n_a = instance.n_tasks, instance.n_robots
    pad = [0] * (n_nodes - n_t)
    if instance.robot_fields.capacity is not None and instance.task_fields.demand is not None:
        for d in range(fleet.dims):
            loads, caps = _load_units(fleet.demand[:, d], fleet.capacity[:, d])
            load = routing.RegisterUnaryTransitVector(loads + pad)
            routing.AddDimensionWithVehicleCapacity(load, 0, caps, True, f"load{d}")
    if any(fleet.needs):
        for t in range(n_t):
            if fleet.needs[t]:
                unable = [i for i in range(n_a) if not fleet.needs[t] <= fleet.has[i]]
                # SetAllowedVehiclesForIndex refuses every Python list in ortools 9.15
                # (TypeError on its absl::Span argument); the vehicle variable's domain is the
                # same constraint
                routing.VehicleVar(manager.NodeToIndex(t)).RemoveValues(unable)
    count = routing.RegisterUnaryTransitVector([1] * n_t + pad)
    routing.AddDimensionWithVehicleCapacity(count, 0, [int(c) for c in fleet.cap], True,
                                            "tasks")


#: The clock's horizon gets at most this many integer steps (and at least half as many, unless
#: the arc costs' head room binds): a step is about 1e-12 of the horizon, far inside the
#: check's 1e-9 relative tolerance, and a route's time stays far inside int64.
TIME_STEPS = 2.0**40


@dataclass(frozen=True)
class _Clock:
    """The clock in OR-Tools' integers: ``factor`` steps per time unit (a power of two, so
    whole times stay exact), time counted from ``origin`` (the earliest shift start, so every
    cumul is >= 0), and ``horizon`` steps that no schedule of the instance exceeds."""

    factor: float
    origin: float
    horizon: int

    def up(self, t: float) -> int:
        """``t`` in steps, rounded up (a time no earlier than ``t``)."""
        return max(0, math.ceil((t - self.origin) * self.factor))

    def down(self, t: float) -> int:
        """``t`` in steps, rounded down (a limit no later than ``t``); the horizon if later."""
        if not math.isfinite(t) or (t - self.origin) * self.factor >= self.horizon:
            return self.horizon
        return math.floor((t - self.origin) * self.factor)


def _clock_factor(instance: Instance, d: np.ndarray) -> _Clock:
    """The integer clock of an instance with time fields, ``d`` its arcs' costs.

    Every schedule ends by the bound ``max(latest shift start, latest window open) + every
    service time + (N_t + 1) * longest arc / slowest speed`` (each service starts at the
    latest of its arrival and its window's open). The factor is the largest power of two that
    gives that bound at most :data:`TIME_STEPS` steps and keeps the arc costs' totals below
    :data:`MAX_TOTAL` at the same factor (the costs use it too, so that the span and the arcs
    of ``sum+makespan`` are in one unit)."""
    fleet = instance.fleet
    n_t = instance.n_tasks
    origin = float(fleet.shift_start.min(initial=0.0))
    opens = fleet.early[np.isfinite(fleet.early)]
    latest = max(float(fleet.shift_start.max(initial=0.0)), float(opens.max(initial=-math.inf)))
    d_max = float(d.max(initial=0.0))
    bound = (latest - origin + float(fleet.service.sum())
             + (n_t + 1) * d_max / float(fleet.speed.min(initial=1.0)))
    # no travel and no service (every point one spot): any factor is exact, 1 will do
    room = TIME_STEPS / bound if bound > 0 else 1.0
    if d_max > 0:
        room = min(room, MAX_TOTAL / ((len(d) + 1) * d_max))
    factor = float(2.0 ** math.floor(math.log2(room)))
    # the rounding up of each transit adds at most a step per leg to the integer schedule
    return _Clock(factor, origin, math.ceil(bound * factor) + n_t + 2)


def _add_clock(instance: Instance, manager: Any, routing: Any, d: np.ndarray,
               clock: _Clock) -> str:
    """The time dimension (see the module docstring); returns its name.

    Its rounding is against the routes: the integer service start of each task is no earlier
    than the true one (by induction over the route: transits, window opens and the shift
    start rounded up), and it must be at most the window's close and the finish at most the
    shift end, both rounded down. A window narrower than one step keeps its close as its
    open (the float check then decides)."""
    fleet = instance.fleet
    n_t, n_a = instance.n_tasks, instance.n_robots
    service = np.zeros(len(d))
    service[:n_t] = fleet.service
    f = clock.factor
    by_speed: dict[float, int] = {}
    for sp in map(float, fleet.speed):
        if sp not in by_speed:
            steps = np.ceil(d / sp * f + service[:, None] * f)
            np.fill_diagonal(steps, 0.0)
            by_speed[sp] = routing.RegisterTransitMatrix(steps.astype(np.int64).tolist())
    transits = [by_speed[float(sp)] for sp in fleet.speed]
    routing.AddDimensionWithVehicleTransits(transits, clock.horizon, clock.horizon, False, "time")
    time = routing.GetDimensionOrDie("time")
    for t in range(n_t):
        early, late = float(fleet.early[t]), float(fleet.late[t])
        if math.isfinite(early) or math.isfinite(late):
            lo = clock.up(early) if math.isfinite(early) else 0
            hi = clock.down(late)
            time.CumulVar(manager.NodeToIndex(t)).SetRange(min(lo, hi) if hi >= 0 else lo, hi)
    for v in range(n_a):
        leave = clock.up(float(fleet.shift_start[v]))
        time.CumulVar(routing.Start(v)).SetRange(leave, leave)
        time.CumulVar(routing.End(v)).SetMax(max(clock.down(float(fleet.shift_end[v])), leave))
    return "time"


@dataclass(frozen=True)
class OrtoolsOptions(Options):
    """Options of ``ortools``."""

    solution_limit: int | None = option(None, OrNone(Whole(1)),
                                        "stop after this many solutions (a reproducible budget)")
    log_search: bool = option(False, Flag(), "let OR-Tools print its search log")


@dataclass(frozen=True)
class OrtoolsInfo(Info):
    """The ``ortools`` method's own facts (``Result.info``).

    Attributes
    ----------
    ortools_status
        OR-Tools' ``RoutingSearchStatus`` name.
    time_limit_s
        The search's time limit, seconds.
    scaled_objective
        OR-Tools' objective in its integer units, or ``None`` without a solution.
    time_step
        With time fields: the integer clock's step in time units (``None`` without).
    refused_by_check
        The check's reason when it refused the routes OR-Tools' integer model accepted (they
        are then not reported), else ``None``.
    """

    ortools_status: str
    time_limit_s: float
    scaled_objective: int | None
    time_step: float | None = None
    refused_by_check: str | None = None


#: The statuses OR-Tools ends with when its time limit stopped the search (guided local search
#: never ends by itself: a ROUTING_SUCCESS ended at the time limit or the solution limit, which
#: OR-Tools does not tell apart, so it gets no stop reason)
_TIMED_OUT = ("ROUTING_FAIL_TIMEOUT", "ROUTING_PARTIAL_SUCCESS_LOCAL_OPTIMUM_NOT_REACHED")


def _run(instance: Instance, budget: Budget, opts: OrtoolsOptions,
         warm_start: Solution | None) -> Result:
    """``SPEC.run``: OR-Tools routing (GLS), see the module docstring.

    The seed is unused by OR-Tools' routing search, which has no seed (recorded for the
    report); the search runs for ``budget.time_limit`` seconds (:data:`DEFAULT_TIME_LIMIT` when
    ``None``), or until ``opts.solution_limit`` solutions (a reproducible budget); a warm start
    is OR-Tools' first solution; ``opts.log_search`` lets OR-Tools print its search log.
    """
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    t0 = time.perf_counter()
    n_t, n_a = instance.n_tasks, instance.n_robots
    d, starts, ends = _float_matrix(instance)
    clock = _clock_factor(instance, d) if instance.has_time_fields else None
    matrix = _integers(d, clock.factor if clock else _scale_for(float(d.max(initial=0.0)),
                                                                len(d)))
    manager = pywrapcp.RoutingIndexManager(len(matrix), n_a, starts, ends)
    routing = pywrapcp.RoutingModel(manager)
    transit = routing.RegisterTransitMatrix(matrix)
    span_of = _add_clock(instance, manager, routing, d, clock) if clock else None
    _set_objective(instance, routing, matrix, transit, span_of)
    if instance.fields_used:
        _add_fleet(instance, manager, routing, len(matrix))
    elif instance.max_tasks_per_robot is not None:
        ones = [1] * n_t + [0] * (len(matrix) - n_t)
        count = routing.RegisterUnaryTransitVector(ones)
        routing.AddDimensionWithVehicleCapacity(count, 0, [instance.cap] * n_a, True, "tasks")

    params = pywrapcp.DefaultRoutingSearchParameters()
    first = routing_enums_pb2.FirstSolutionStrategy
    # with a clock, PATH_CHEAPEST_ARC found no first solution of Solomon's R101 and RC101 in
    # 5 s (ROUTING_FAIL_TIMEOUT); LOCAL_CHEAPEST_INSERTION found one of each within 1 s
    params.first_solution_strategy = (first.LOCAL_CHEAPEST_INSERTION if clock
                                      else first.PATH_CHEAPEST_ARC)
    params.local_search_metaheuristic = (
        routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    )
    limit = DEFAULT_TIME_LIMIT if budget.time_limit is None else float(budget.time_limit)
    # a protobuf Duration holds at most 10,000 years; a longer limit (1e300 s) raised
    # ValueError, and any limit that long means "until the search ends" anyway
    params.time_limit.FromMilliseconds(max(1, int(min(limit, MAX_TIME_LIMIT) * 1000)))
    if opts.solution_limit is not None:
        params.solution_limit = opts.solution_limit
    params.log_search = opts.log_search

    # OR-Tools checks its search limits often; this one reads the stop flag, so a Ctrl-C
    # (mrta_opt.core.interrupt) ends the search with its best solution, not at the time limit
    routing.AddSearchMonitor(routing.solver().CustomLimit(interrupt.requested))
    if warm_start is not None:
        routing.CloseModelWithParameters(params)
        # routes are given as routing indices, not as node numbers
        initial = routing.ReadAssignmentFromRoutes(
            [[manager.NodeToIndex(t) for t in r] for r in warm_start.routes], True)
        # None when the integer model refuses the routes (a schedule that fits only within
        # the check's tolerance): the search then starts from its own first solution
        assignment = (routing.SolveFromAssignmentWithParameters(initial, params)
                      if initial is not None else routing.SolveWithParameters(params))
    else:
        assignment = routing.SolveWithParameters(params)
    status_name = routing_enums_pb2.RoutingSearchStatus.Value.Name(routing.status())
    solution = None
    if assignment is not None:
        routes: list[list[int]] = []
        for v in range(n_a):
            idx = routing.Start(v)
            route: list[int] = []
            idx = assignment.Value(routing.NextVar(idx))
            while not routing.IsEnd(idx):
                route.append(manager.IndexToNode(idx))
                idx = assignment.Value(routing.NextVar(idx))
            routes.append(route)
        solution = Solution(routes)
    refused = None
    if solution is not None and instance.fields_used:
        # the integer model is rounded against the routes, but the check in floats decides
        ev = evaluate(instance, solution)
        if not ev.feasible:
            refused, solution = ev.reason, None
    status = from_ortools_routing(status_name, solution is not None)
    return Result(
        "ortools",
        status,
        solution,
        runtime_s=time.perf_counter() - t0,
        seed=budget.seed,
        info=OrtoolsInfo(ortools_status=status_name, time_limit_s=limit,
                         scaled_objective=assignment.ObjectiveValue() if assignment else None,
                         time_step=1.0 / clock.factor if clock else None,
                         refused_by_check=refused),
        stop_reason=("interrupted" if interrupt.requested()
                     else "time_limit" if status_name in _TIMED_OUT else None),
    )


SPEC: MethodSpec = MethodSpec(
    "ortools", _run, options=OrtoolsOptions, default_time_limit=DEFAULT_TIME_LIMIT,
    reproducible=False, objectives=("sum", "makespan", "sum+makespan"), honours=HONOURS,
    summary="OR-Tools routing, guided local search (the industrial reference); under a "
            "makespan objective, the global span cost")
