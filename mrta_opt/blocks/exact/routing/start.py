"""The starting incumbent of method ``milp``: the warm start or a heuristic's, whichever is cheaper.

Option ``heuristic`` (:class:`~mrta_opt.blocks.exact.options.MilpOptions`) says which
heuristic: ``"ils"`` (default) improves the cheaper of the warm start and
:func:`~mrta_opt.blocks.search.constructive.nearest_routes` by
:func:`~mrta_opt.blocks.search.localsearch.improve_routes` for ``ils_rounds`` rounds, within a
tenth of the time limit; ``"nearest+ls"`` runs a short relocate / 2-opt search on the nearest
routes; ``"nearest"`` takes them as they are; ``"none"`` the warm start alone. A good incumbent
fixes more arcs by reduced cost and prunes more nodes (see :func:`starting_routes`). On an
instance with fleet fields the nearest routes are
:func:`~mrta_opt.blocks.search.constructive.fleet_routes` (which keep every limit), and a
candidate the independent check refuses is dropped: the local searches know only the shared
cap.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Sequence

import numpy as np

from mrta_opt.blocks.exact.options import MilpOptions
from mrta_opt.blocks.search.constructive import fleet_routes, nearest_routes
from mrta_opt.blocks.search.localsearch import LSParams, improve_routes
from mrta_opt.core.instance import Instance
from mrta_opt.core.interrupt import requested as stop_requested
from mrta_opt.core.solution import Solution, evaluate

__all__ = ["starting_routes"]


def starting_routes(instance: Instance, route_cost: Callable[[Sequence[Sequence[int]]], float],
                    opts: MilpOptions, *, seed: int, deadline: float,
                    time_left: float | None, warm_start: Solution | None
                    ) -> tuple[list[list[int]] | None, float, str]:
    """The incumbent the branch and cut starts from: ``(routes, cost, source)``.

    Parameters
    ----------
    instance
        The problem (in the model's units).
    route_cost
        The model's cost of a route set (:meth:`.model.ArcModel.route_cost`), by which the
        candidates are compared.
    opts
        ``heuristic`` and ``ils_rounds`` are read.
    seed
        Seeds the iterated local search.
    deadline, time_left
        The run's ``time.perf_counter()`` deadline (``inf``: none) and the seconds it had left
        when it started (``None``: no limit), whose shares the heuristics get (a twentieth, 1 s
        without a limit, for ``nearest+ls``; a tenth for ``ils``).
    warm_start
        A feasible route set (:func:`mrta_opt.solve` checked it), or ``None``.

    Returns
    -------
    tuple
        The cheapest route set found (``None`` when there is no candidate: no warm start and
        ``heuristic="none"``), its cost (``inf`` then), and where it came from (``"warm_start"``,
        ``"nearest"``, ``"nearest+ls"``, with ``"+ils"`` when the local search improved it).
    """
    best_routes: list[list[int]] | None = None
    best_cost = math.inf
    source = ""
    cands: list[tuple[str, list[list[int]]]] = []
    if warm_start is not None:
        cands.append(("warm_start", [list(r) for r in warm_start.routes]))
    heuristic = opts.heuristic
    fleet = bool(instance.fields_used)
    if heuristic != "none":
        nr = fleet_routes(instance) if fleet else nearest_routes(instance)
        if nr is not None and heuristic == "nearest+ls":
            ls_deadline = min(deadline, time.perf_counter() + 0.05 * (time_left or 20.0))
            nr = _local_search(instance, nr, ls_deadline)
        if nr is not None:
            cands.append(("nearest" if heuristic == "ils" else heuristic, nr))
    for name, r in cands:
        if fleet and not evaluate(instance, Solution(r)).feasible:
            continue  # the local searches know only the shared cap: checked here
        c = route_cost(r)
        if c < best_cost - 1e-9:
            best_routes, best_cost, source = r, c, name
    if heuristic == "ils" and best_routes is not None and instance.n_tasks > 1:
        # measured (Table 1 case 5, seed 0): 20,000 rounds from nearest find 4696.6 in 5.6 s,
        # clustered-ls's 1,000 rounds 4743.2; a 1% better incumbent fixes more arcs and
        # prunes more nodes than the same seconds of branching do
        ils_deadline = min(deadline, time.perf_counter() + 0.1 * (time_left or math.inf))
        ils, _ = improve_routes(instance, best_routes, np.random.default_rng(seed),
                                LSParams(ils_iterations=opts.ils_rounds),
                                deadline=ils_deadline if math.isfinite(ils_deadline) else None)
        c = route_cost(ils)
        if fleet and not evaluate(instance, Solution(ils)).feasible:
            c = math.inf
        if c < best_cost - 1e-9:
            best_routes, best_cost, source = ils, c, f"{source}+ils"
    return best_routes, best_cost, source


def _local_search(inst: Instance, routes: list[list[int]], deadline: float) -> list[list[int]]:
    """Relocate and 2-opt moves (first improvement) until none helps or time is up."""
    rt, tt, cap, closed = inst.robot_task, inst.task_task, inst.cap, inst.return_to_start
    back = inst.task_robot

    def length(i: int, r: list[int]) -> float:
        # the whole route priced again, so a reversal is priced right on asymmetric costs
        if not r:
            return 0.0
        s = rt[i, r[0]] + sum(tt[a, b] for a, b in itertools.pairwise(r))
        return float(s + (back[r[-1], i] if closed else 0.0))

    routes = [list(r) for r in routes]
    lens = [length(i, r) for i, r in enumerate(routes)]
    improved = True
    while improved and time.perf_counter() < deadline:
        improved = False
        for i, r in enumerate(routes):  # 2-opt inside each route (segment reversal)
            for a in range(len(r)):
                if time.perf_counter() >= deadline or stop_requested():
                    return routes  # complete after every move: a pass can outlast the deadline
                for b in range(a + 1, len(r)):
                    cand = r[:a] + r[a:b + 1][::-1] + r[b + 1:]
                    c = length(i, cand)
                    if c < lens[i] - 1e-9:
                        routes[i], lens[i], r, improved = cand, c, cand, True
        for i in range(len(routes)):  # relocate one task anywhere
            pos = 0
            while pos < len(routes[i]):
                t = routes[i][pos]
                rest = routes[i][:pos] + routes[i][pos + 1:]
                base = lens[i] - length(i, rest)
                best = (1e-9, -1, -1)
                for k, rk in enumerate(routes):
                    target = rest if k == i else rk
                    if k != i and len(rk) >= cap:
                        continue
                    lk = length(k, target)
                    for q in range(len(target) + 1):
                        gain = base - (length(k, [*target[:q], t, *target[q:]]) - lk)
                        if gain > best[0]:
                            best = (gain, k, q)
                if best[1] >= 0:
                    _, k, q = best
                    routes[i] = rest
                    routes[k] = [*routes[k][:q], t, *routes[k][q:]]
                    lens[i], lens[k] = length(i, routes[i]), length(k, routes[k])
                    improved = True
                else:
                    pos += 1
            if time.perf_counter() >= deadline:
                break
    return routes
