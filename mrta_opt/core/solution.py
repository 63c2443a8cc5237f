"""Route sets and the one independent check of feasibility and cost.

Every method's output goes through :func:`evaluate` before it is reported; it shares no code with
any solver, so a solver bug cannot hide behind it.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mrta_opt.core.errors import InputError
from mrta_opt.core.instance import Instance
from mrta_opt.core.travel import metric_leg

__all__ = ["CLAIM_TOLERANCE", "Evaluation", "Solution", "check_claims", "evaluate",
           "route_length"]

#: How far (relative) a solution file's cost or makespan may be from the recomputed one.
CLAIM_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Solution:
    """One ordered route per robot, as 0-based task indices in visiting order.

    Parameters
    ----------
    routes
        ``routes[i]`` is robot ``i``'s tasks in the order visited; one entry per robot, empty
        routes included.
    """

    routes: tuple[tuple[int, ...], ...]

    def __init__(self, routes: Sequence[Sequence[int]]) -> None:
        if isinstance(routes, str | bytes | Mapping) or not isinstance(routes, Iterable):
            raise InputError("routes", f"is {routes!r:.60}; expected one list of tasks per robot")
        clean: list[tuple[int, ...]] = []
        for i, route in enumerate(routes):
            if isinstance(route, str) or not isinstance(route, Sequence | range):
                try:
                    route = list(route)  # numpy arrays and other iterables
                except TypeError:
                    raise InputError(
                        "routes", f"route {i} is {route!r:.60}; expected a list"
                    ) from None
            out = []
            for t in route:
                # ints are taken as they are (float() of a 400-digit int overflows); a float
                # must be integral; strings, None, lists and bools are not task indices
                whole = isinstance(t, int | np.integer) or (
                    isinstance(t, float | np.floating) and float(t).is_integer())
                if isinstance(t, bool | np.bool_) or not whole:
                    raise InputError("routes", f"route {i} has a non-integer task {t!r:.40}")
                out.append(int(t))
            clean.append(tuple(out))
        object.__setattr__(self, "routes", tuple(clean))

    @property
    def n_assigned(self) -> int:
        """How many task visits the routes hold (``N_t`` when feasible)."""
        return sum(len(r) for r in self.routes)

    def to_lists(self) -> list[list[int]]:
        """The routes as plain lists, for JSON."""
        return [list(r) for r in self.routes]


@dataclass(frozen=True)
class Evaluation:
    """What :func:`evaluate` found.

    Attributes
    ----------
    feasible
        Whether every task is done exactly once, by a listed robot, within the cap.
    reason
        Why not, when infeasible; ``""`` otherwise.
    cost
        The instance's objective (``Instance.objective``): the total route length under
        ``"sum"``, the longest route under ``"makespan"``; ``nan`` when the routes are malformed.
    makespan
        The longest route; ``nan`` when malformed.
    lengths
        Each robot's route length.
    length
        The total route length, whatever the objective; ``nan`` when malformed.
    """

    feasible: bool
    reason: str
    cost: float
    makespan: float
    lengths: tuple[float, ...]
    length: float = math.nan


def route_length(instance: Instance, robot: int, route: Sequence[int]) -> float:
    """Length of one robot's route: start to first task, then task to task, then home if closed.

    Computed from coordinates with :func:`math.hypot` (or the instance's metric, leg by leg
    with :func:`~mrta_opt.core.travel.metric_leg`), independently of the instance's cached
    distance matrices, so the check does not trust them either. With a ``travel_costs`` matrix
    each leg is read from the matrix the user gave, in its direction.
    """
    if len(route) == 0:
        return 0.0
    if not instance.is_euclidean:
        return _route_cost(instance, robot, route)
    x, y = instance.robots[robot]
    total = 0.0
    for t in route:
        tx, ty = instance.tasks[t]
        total += math.hypot(tx - x, ty - y)
        x, y = tx, ty
    if instance.return_to_start:
        sx, sy = instance.robots[robot]
        total += math.hypot(sx - x, sy - y)
    return float(total)


def _route_cost(instance: Instance, robot: int, route: Sequence[int]) -> float:
    """:func:`route_length` under a matrix or a metric other than euclidean."""
    m = instance.travel_costs
    n_a = instance.n_robots
    if isinstance(m, np.ndarray):
        nodes = [robot, *(n_a + int(t) for t in route)]
        if instance.return_to_start:
            nodes.append(robot)
        return float(sum(float(m[a, b]) for a, b in itertools.pairwise(nodes)))
    pts = [instance.robots[robot], *(instance.tasks[t] for t in route)]
    if instance.return_to_start:
        pts.append(instance.robots[robot])
    return float(sum(metric_leg(instance.metric, p, q)
                     for p, q in itertools.pairwise(pts)))


def evaluate(instance: Instance, solution: Solution | Sequence[Sequence[int]]) -> Evaluation:
    """Check a solution against an instance and compute its cost.

    Parameters
    ----------
    instance
        The instance the routes are for.
    solution
        The routes: a :class:`Solution`, or one list of task indices per robot.

    Returns
    -------
    Evaluation
        Feasibility with the reason, the objective's cost, total length, makespan and per-robot
        lengths. Lengths are
        computed even for an infeasible solution when every index is valid.

    Examples
    --------
    >>> inst = Instance(robots=[[0, 0]], tasks=[[3, 4], [3, 0]])
    >>> evaluate(inst, Solution([[1, 0]])).cost
    7.0
    """
    if not isinstance(instance, Instance):
        raise InputError("instance", f"is a {type(instance).__name__}; expected an Instance")
    if not isinstance(solution, Solution):
        solution = Solution(solution)  # plain lists of routes; InputError if malformed
    nan = float("nan")
    routes = solution.routes
    if len(routes) != instance.n_robots:
        return Evaluation(
            False,
            f"has {len(routes)} routes; expected {instance.n_robots}, one per robot",
            nan, nan, (),
        )
    seen: dict[int, int] = {}
    for i, route in enumerate(routes):
        for t in route:
            if not 0 <= t < instance.n_tasks:
                return Evaluation(
                    False,
                    f"route {i} has unknown task {t}; tasks are 0..{instance.n_tasks - 1}",
                    nan, nan, (),
                )
    lengths = tuple(route_length(instance, i, r) for i, r in enumerate(routes))
    length = float(math.fsum(lengths))
    makespan = max(lengths, default=0.0)
    cost = instance.objective_value(length, makespan)

    def bad(reason: str) -> Evaluation:
        return Evaluation(False, reason, cost, makespan, lengths, length)

    for i, route in enumerate(routes):
        for t in route:
            if t in seen:
                where = "twice in route" if seen[t] == i else f"in routes {seen[t]} and"
                return bad(f"task {t} is visited {where} {i}")
            seen[t] = i
        cap = instance.max_tasks_per_robot
        if cap is not None and len(route) > cap:
            return bad(f"route {i} has {len(route)} tasks; the cap max_tasks_per_robot is {cap}")
    if len(seen) != instance.n_tasks:
        missing = sorted(set(range(instance.n_tasks)) - seen.keys())
        more = f" and {len(missing) - 5} more" if len(missing) > 5 else ""
        return bad(f"tasks {missing[:5]}{more} are not assigned to any robot")
    return Evaluation(True, "", cost, makespan, lengths, length)


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def check_claims(instance: Instance, evaluation: Evaluation, claims: Mapping[str, Any]
                 ) -> list[str]:
    """What a solution file claims that its routes do not bear out, one sentence per claim.

    Parameters
    ----------
    instance
        The instance the routes are for (its extent sets the rounding tolerance).
    evaluation
        :func:`evaluate` of the file's routes.
    claims
        The file's content; ``cost``, ``makespan``, ``lower_bound`` and ``status`` are checked
        when present and not ``null``, other keys are ignored.

    Returns
    -------
    list of str
        Empty when every claim holds: a cost or makespan within :data:`CLAIM_TOLERANCE`
        (relative) of the recomputation, a lower bound not above the true cost, and a status
        ``optimal`` only with a bound within :data:`~mrta_opt.core.status.OPTIMAL_GAP` of it.
    """
    from mrta_opt.core.status import OPTIMAL_GAP, Status, proves_optimal

    out: list[str] = []
    tol = 1e-9 * instance.extent
    known = math.isfinite(evaluation.cost)  # false when the routes name unknown tasks
    for key, true in (("cost", evaluation.cost), ("makespan", evaluation.makespan)):
        value = claims.get(key)
        if value is None:
            continue
        if not _number(value):
            out.append(f"{key} is {value!r:.40}; expected a finite number")
        elif known and abs(value - true) > CLAIM_TOLERANCE * abs(true) + tol:
            out.append(f"{key} is {value!r} in the file, but the routes give {true!r}")
    bound = claims.get("lower_bound")
    if bound is not None:
        if not _number(bound):
            out.append(f"lower_bound is {bound!r:.40}; expected a finite number")
            bound = None
        elif known and bound > evaluation.cost + CLAIM_TOLERANCE * abs(evaluation.cost) + tol:
            out.append(f"lower_bound {bound!r} is above the routes' true cost "
                       f"{evaluation.cost!r}; no bound can be")
            bound = None  # a false bound proves nothing below
    status = claims.get("status")
    if status is not None:
        names = [s.value for s in Status]
        if status not in names:
            out.append(f"status is {status!r:.40}; expected one of {names}")
        elif status == Status.OPTIMAL.value and known:
            if bound is None:
                out.append("status is optimal, but the file gives no valid lower_bound to "
                           "prove it")
            elif not proves_optimal(evaluation.cost, bound, tol):
                gap = (evaluation.cost - bound) / abs(evaluation.cost)
                out.append(f"status is optimal, but lower_bound {bound!r} is {gap:.3g} below "
                           f"the true cost {evaluation.cost!r}; optimal means within "
                           f"{OPTIMAL_GAP:g}")
        elif status in (Status.INFEASIBLE.value, Status.NO_SOLUTION.value):
            out.append(f"status is {status}, but the file has routes")
    return out
