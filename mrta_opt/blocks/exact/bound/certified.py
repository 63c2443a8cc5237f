"""The certified bound's rounds: solve the sparse LP, certify a bound, add arcs and cuts.

:func:`certified_bound` builds the first LP (:mod:`.start`), then re-solves it in rounds: each
round's row duals certify a bound for the full arc set (:func:`.pricing.price`, which says why
it is valid), the most negative missing arcs join as columns and the most violated cuts as rows
(:func:`.cuts.separate`), until neither is left, the bound tails off, or time is up. The best
round's bound is returned, in the instance's units (the LP is solved in the power-of-two unit
of :func:`.arcs.longest_arc`).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from mrta_opt.blocks.exact.bound.arcs import longest_arc
from mrta_opt.blocks.exact.bound.cuts import separate
from mrta_opt.blocks.exact.bound.lp import BLOSSOM, SET, WEIGHTED, SparseLP
from mrta_opt.blocks.exact.bound.pricing import price
from mrta_opt.blocks.exact.bound.start import check_routes, heuristic_routes, initial_arcs
from mrta_opt.core import interrupt
from mrta_opt.core.instance import Instance
from mrta_opt.core.units import power_of_two_unit

__all__ = ["BoundResult", "certified_bound"]

_log = logging.getLogger(__name__)


@dataclass
class BoundResult:
    """What :func:`certified_bound` found.

    Attributes
    ----------
    bound
        The certified lower bound on the routing optimum, in the instance's units.
    lp_objective
        The last sparse LP's objective (instance units), or ``None`` if no LP was solved.
    rounds
        LP solves.
    n_columns
        Arc columns in the final sparse LP (``n_initial_columns`` at the start).
    n_priced
        Columns added by pricing.
    n_cuts
        Cut rows added (all families).
    converged
        The last round found no missing arc with a negative reduced cost and no violated cut.
    runtime_s
        Wall time.
    scale
        The power-of-two unit factor the LP was solved in.
    history
        ``(seconds, lp objective, certified bound)`` per round, in instance units.
    cuts
        The cut rows, as ``("set" | "weighted", members)`` or ``("return", (j, h))``.
    """

    bound: float
    lp_objective: float | None
    rounds: int
    n_initial_columns: int
    n_columns: int
    n_priced: int
    n_cuts: int
    converged: bool
    runtime_s: float
    scale: float
    history: list[tuple[float, float, float]] = field(default_factory=list)
    cuts: list[tuple[str, Any]] = field(default_factory=list)
    stage_times: dict[str, float] = field(default_factory=dict)


def certified_bound(instance: Instance, *, deadline: float | None, threads: int = 1,
                    k_tasks: int = 10, k_starts: int = 5,
                    routes: Sequence[Sequence[int]] | None = None, cuts: bool = True,
                    pricing: bool = True, purge: bool = True, max_rounds: int = 100_000,
                    max_effort: int = 3,
                    max_cuts: int | None = None,
                    loads: tuple[Any, Any] | None = None) -> BoundResult:
    """A proven lower bound on the routing optimum, for any number of tasks.

    The LP relaxation of the routing formulation with its cut families, on the sparse arc set
    of :mod:`.lp` and :mod:`.start`, re-solved in rounds: each round prices every arc of the
    full model (the reduced costs of the ``N_t^2`` task arcs by bounded ball queries),
    certifies a bound from the duals, adds the most negative missing arcs and the most violated
    cuts, until neither is left, the bound tails off, or time is up.

    Parameters
    ----------
    instance
        The problem (open or closed routes, any cap).
    deadline
        The ``time.perf_counter()`` reading to stop at (``None``: until converged or tailing
        off). The bound of the last completed round is returned, so it may run a little over on
        huge models.
    threads
        HiGHS threads.
    k_tasks, k_starts
        Nearest neighbours in the initial arc set.
    routes
        A feasible route set whose arcs join the initial set; default: a heuristic's.
    cuts, pricing
        Switch off the cut rounds or the column generation (the bound stays valid without
        pricing: the missing arcs are still priced, only none is added).
    purge
        Delete cut rows that have been slack with a zero dual for two rounds (when at least
        5% of the rows would go).
    max_rounds
        LP solves at most.
    max_effort
        When a round finds nothing, the separation looks harder, up to this many times (four
        times the seeded minimum cuts each time, greedy growth to 600 tasks).
    max_cuts
        Cuts added per round (default ``max(50, N_t // 5)``).
    loads
        ``(demand (N_t, D), Q (D,))``: the rounded capacity cuts also count the loads against
        ``Q``, a capacity no route may exceed (:class:`.lp.SparseLP`); ``None``: no loads.

    Notes
    -----
    Any travel costs: straight lines, another metric (missing arcs found by ball queries
    through a lower envelope of the metric, see :class:`.arcs.ArcCosts`), ``geo`` or a matrix
    (missing arcs priced over every pair, in blocks).
    """
    t0 = time.perf_counter()
    deadline = math.inf if deadline is None else deadline
    n = instance.n_tasks
    if n == 0:
        return BoundResult(0.0, 0.0, 0, 0, 0, 0, 0, True, 0.0, 1.0)
    if routes is None:
        routes = heuristic_routes(instance)
    else:
        check_routes(instance, routes)
    stage: dict[str, float] = {}
    scale = power_of_two_unit(longest_arc(instance))
    lp = SparseLP(instance, scale, threads, loads=loads)
    kind, tail, head = initial_arcs(lp, routes, k_tasks, k_starts)
    lp.add_columns(kind, tail, head, initial=True)
    n_initial = len(lp.ck)
    stage["build"] = time.perf_counter() - t0
    limit_cuts = max_cuts if max_cuts is not None else max(50, n // 5)
    best = -math.inf
    history: list[tuple[float, float, float]] = []
    obj: float | None = None
    rounds, converged, retried = 0, False, False
    price_time = 0.0
    t_lp = t_price = t_sep = 0.0
    while rounds < max_rounds:
        left = deadline - time.perf_counter() - 1.5 * price_time
        if rounds > 0 and (left <= 0 or interrupt.requested()):
            break
        rounds += 1
        t1 = time.perf_counter()
        status, obj_r, values, duals = lp.solve(left if rounds > 1 else max(left, 1e-3))
        if status not in ("Optimal", "Time limit reached") and not retried:
            # a numerical failure on the warm basis: solve once more from scratch
            _log.debug("round %d: HiGHS says %r; solving again without the basis", rounds,
                       status)
            lp.h.clearSolver()
            retried = True
            status, obj_r, values, duals = lp.solve(deadline - time.perf_counter())
        t_lp += time.perf_counter() - t1
        if duals is None:
            _log.debug("round %d: %s, no duals", rounds, status)
            break
        obj = obj_r
        t1 = time.perf_counter()
        bound, (nk, nt, nh) = price(lp, duals, want=max(200, 2 * n))
        price_time = time.perf_counter() - t1
        t_price += price_time
        best = max(best, bound)
        history.append((time.perf_counter() - t0, obj / scale, best / scale))
        if status != "Optimal" or values is None:
            _log.debug("round %d: %s, stop", rounds, status)
            break
        if time.perf_counter() >= deadline:
            break
        if purge and lp.row_value is not None:
            lp.purge(lp.row_value, duals)
        added = lp.add_columns(nk, nt, nh) if pricing else 0
        t1 = time.perf_counter()
        n_cut = 0
        # with columns just added the point is still a valid point to cut off; the closed-route
        # rows for one-task routes belong to the formulation, so they are separated regardless
        sets, pairs, blossoms = separate(lp, values, limit_cuts if cuts else 0)
        n_cut = lp.add_cuts(sets, pairs, blossoms)
        t_sep += time.perf_counter() - t1
        _log.debug("round %d: %s LP %.4f bound %.4f, +%d columns, +%d cuts, rows %d, cols %d, "
                   "t=%.1f (lp %.1f price %.1f sep %.1f)", rounds, status, obj / scale,
                   best / scale, added, n_cut, lp.h.getNumRow(), lp.h.getNumCol(),
                   time.perf_counter() - t0, t_lp, t_price, t_sep)
        if not n_cut and (not added or not pricing):
            converged = len(nk) == 0
            if cuts and lp.effort < max_effort and time.perf_counter() < deadline:
                lp.effort += 1  # nothing found: look harder (more min cuts, bigger growth)
                continue
            break
        if len(history) > 12 and not added:
            old = history[-12][2]
            if best / scale - old <= 1e-6 * max(1.0, abs(best / scale)):
                break  # tailing off
    stage.update(lp=t_lp, price=t_price, separate=t_sep)
    lb = best / scale if math.isfinite(best) else 0.0
    names = {SET: "set", WEIGHTED: "weighted", BLOSSOM: "blossom"}
    cut_list: list[tuple[str, Any]] = [
        (names[kd], mem if teeth is None else (mem, teeth))
        for kd, mem, teeth in zip(lp.cut_kind, lp.cut_mem, lp.cut_teeth, strict=True)]
    cut_list += [("return", (int(j), int(hh))) for j, hh in zip(lp.pr_j, lp.pr_h, strict=True)]
    return BoundResult(bound=max(lb, 0.0), lp_objective=None if obj is None else obj / scale,
                       rounds=rounds, n_initial_columns=n_initial, n_columns=len(lp.ck),
                       n_priced=lp.n_priced, n_cuts=len(lp.cut_kind) + len(lp.pr_j),
                       converged=converged, runtime_s=time.perf_counter() - t0, scale=scale,
                       history=history, cuts=cut_list, stage_times=stage)
