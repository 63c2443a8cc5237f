"""Iterated ruin-and-recreate over a whole route set, around the compiled descent.

:func:`improve_routes` descends with the moves of :mod:`~mrta_opt.blocks.search.moves` (tried
between the neighbours of :mod:`~mrta_opt.blocks.search.neighbours`, on the legs of
:mod:`~mrta_opt.blocks.search.legs`), then perturbs. Each round of the perturbation removes a
random task and its nearest neighbours and reinserts
them by cheapest insertion (in a share of the rounds only into robots that still have tasks, so
that routes can merge; on straight-line and manhattan legs a route whose bounding box is too far
for any place in it to beat the best so far is skipped, which chooses exactly as the full scan
does), then runs the local search again; a worse result is accepted within a
threshold that falls linearly to zero, and the best route set seen is kept. The stop is a round
budget, so the result depends only on the seed; a deadline can cut it short. Without a round
budget (``ils_iterations=None``) and with a deadline the search is anytime: rounds run until the
deadline and the threshold falls with the share of the time used; it starts at a few average
legs (:data:`ACCEPT_LEGS`) rather than a share of the whole cost, which long runs on large
instances need (:class:`LSParams`, ``accept_threshold``).

Memory: nothing of size ``N^2`` above
:data:`~mrta_opt.blocks.search.legs.DENSE_MAX_NODES` nodes (the legs computed from the
coordinates, the neighbour lists from a KD-tree), with the routes of the dense node matrix.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from mrta_opt.blocks.search.legs import (
    RouteState,
    leg,
    node_points,
    route_node,
    search_costs,
    state_cost,
)
from mrta_opt.blocks.search.limits import (
    insert_delta,
    reload_route,
    reload_routes,
    search_limits,
    takes,
)
from mrta_opt.blocks.search.moves import EPS, MOVES, descend, index_routes, store_route
from mrta_opt.blocks.search.neighbours import neighbour_lists, reverse_lists
from mrta_opt.core import interrupt
from mrta_opt.core.errors import InputError
from mrta_opt.core.instance import Instance
from mrta_opt.core.options import Options, option
from mrta_opt.core.validate import Interval, Names, OrNone, Whole

__all__ = ["ACCEPT_LEGS", "ACCEPT_THRESHOLD", "DEFAULT_ROUNDS", "LSParams", "improve_routes",
           "search_flags"]

#: Ruin-and-recreate rounds when ``ils_iterations`` is ``None`` and there is no deadline.
DEFAULT_ROUNDS = 1000
#: The bar's round count before an anytime search has a pace to extrapolate (so: no fall yet)
_UNBOUNDED = 1e300
#: ``accept_threshold`` by default under a round budget (a fraction of the current cost)
ACCEPT_THRESHOLD = 0.01
#: ``accept_threshold`` by default when anytime: this many average legs (``cost / N_t``), at
#: most :data:`ACCEPT_THRESHOLD`; benchmarks/runs/bench_pyvrp/README.md has the measurements
ACCEPT_LEGS = 3.0


@dataclass(frozen=True)
class LSParams(Options):
    """Settings of :func:`improve_routes`.

    Parameters
    ----------
    n_neighbours
        Tasks tried as partners of each task (the granular neighbourhood).
    n_start_neighbours
        Robot starts tried as partners of each task (entries into empty routes).
    max_segment
        Longest segment moved by Or-opt and cross-exchange.
    ils_iterations
        Ruin-and-recreate rounds after the first descent; 0 runs the descent alone. ``None``
        (the default): :data:`DEFAULT_ROUNDS` rounds, or, given a deadline, rounds until it
        (anytime; the acceptance bar then falls with the time used, not with the rounds).
    ruin_min, ruin_max
        Tasks removed per round are drawn from ``[ruin_min, ruin_max]`` (capped at ``N_t - 1``).
    accept_threshold
        A worse route set is accepted while it is within this fraction of the current cost
        times the remaining share of the rounds, or of the time when anytime (record-to-record
        with a falling bar). ``None`` (the default): :data:`ACCEPT_THRESHOLD` under a round
        budget; when anytime, :data:`ACCEPT_LEGS` average legs, ``ACCEPT_LEGS / N_t``, at most
        :data:`ACCEPT_THRESHOLD`. A round re-routes a neighbourhood of at most ``ruin_max``
        tasks, so what it gains or loses is a few legs whatever ``N_t``; a bar that is a fixed
        share of the whole cost lets a long run drift by many such losses on large instances.
    merge_share
        Share of the rounds whose reinsertion avoids robots left without tasks (unless the cap
        forces them): greedy insertion alone never merges routes, even when one robot doing
        all the work is optimal (closed routes, say).
    moves
        Which move families are on; names from :data:`MOVES` (all but ``cross`` by default).
    """

    # measured on Table 1 cases 2-5 (benchmarks/ablate_improve.py): 6 neighbours cost as
    # little as 12 or 20 in 0.6 (0.35) of the time; segments of 3 gain nothing over 2; larger
    # ruins (up to 30 tasks) beat up to 12 by 0.5% and up to 20 by 0.15%
    n_neighbours: int = option(6, Whole(1), "tasks tried as partners of each task")
    n_start_neighbours: int = option(3, Whole(0), "robot starts tried as partners of each task")
    max_segment: int = option(2, Whole(1), "longest segment Or-opt and cross-exchange move")
    ils_iterations: int | None = option(
        None, OrNone(Whole(0)),
        f"ruin-and-recreate rounds after the first descent (none: {DEFAULT_ROUNDS}, or until "
        "the time limit when one is given)")
    ruin_min: int = option(3, Whole(1), "fewest tasks removed per round")
    ruin_max: int = option(30, Whole(1), "most tasks removed per round")
    accept_threshold: float | None = option(
        None, OrNone(Interval(0, 1, open_high=True)),
        f"how much worse (a share of the cost) a route set may be and still be accepted "
        f"(none: {ACCEPT_THRESHOLD} under a round budget, {ACCEPT_LEGS:g} average legs when "
        f"anytime)")
    merge_share: float = option(0.2, Interval(0, 1, open_high=True),
                                "share of rounds that avoid robots left without tasks")
    # cross-exchange (segments of 2+ swapped) measured neutral on cost (+0.04% and -0.04% on
    # two sets of instances) for ~8% of the time, so it is off unless asked for
    moves: tuple[str, ...] = option(tuple(m for m in MOVES if m != "cross"), Names(MOVES),
                                    "the move families that are on")

    def check_together(self) -> None:
        if self.ruin_max < self.ruin_min:
            raise InputError("ruin_max", f"is {self.ruin_max}; expected >= ruin_min "
                                         f"({self.ruin_min})")

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """The parameter names, for checking a method's ``**options``."""
        return tuple(f.name for f in fields(cls))

    def threshold(self, n_tasks: int, anytime: bool) -> float:
        """The acceptance bar's starting fraction of the current cost (``accept_threshold``,
        or its default for ``n_tasks`` tasks and the mode)."""
        if self.accept_threshold is not None:
            return float(self.accept_threshold)
        if anytime:
            return min(ACCEPT_THRESHOLD, ACCEPT_LEGS / max(n_tasks, 1))
        return ACCEPT_THRESHOLD

    def flags(self) -> NDArray[np.int64]:
        """The move switches as the int array the compiled search reads."""
        return np.array([m in self.moves for m in MOVES], dtype=np.int64)




#: Metrics whose legs are at least the straight-line (1) or the manhattan (2) distance, so the
#: recreate may skip a route by its bounding box (the others scan every route)
_PRUNE = {"euclidean": 1, "manhattan": 2}


@numba.njit(cache=True)
def _route_bounds(d, rt, rl, r, n_t, n_a, pts, box, arc):
    # route r's bounding box (its start and tasks) and its longest leg, for _insertion_floor
    s = n_t + r
    box[r, 0] = pts[s, 0]
    box[r, 1] = pts[s, 1]
    box[r, 2] = pts[s, 0]
    box[r, 3] = pts[s, 1]
    longest = 0.0
    prev = s
    for i in range(rl[r] + 1):
        nxt = rt[r, i] if i < rl[r] else n_t + n_a + r
        longest = max(longest, leg(d, prev, nxt))
        if i < rl[r]:
            box[r, 0] = min(box[r, 0], pts[nxt, 0])
            box[r, 1] = min(box[r, 1], pts[nxt, 1])
            box[r, 2] = max(box[r, 2], pts[nxt, 0])
            box[r, 3] = max(box[r, 3], pts[nxt, 1])
        prev = nxt
    arc[r] = longest


@numba.njit(cache=True)
def _insertion_floor(box, arc, r, x, y, prune, scale):
    """A lower bound on every insertion delta of the point (x, y) into route r: each leg to it
    is at least the distance D to the route's box, the leg it replaces at most the route's
    longest (an upper bound kept as the route grows), so a delta is at least 2D - longest, or
    D at an open route's end; less a margin for the rounding of both sides."""
    gx = max(box[r, 0] - x, 0.0, x - box[r, 2])
    gy = max(box[r, 1] - y, 0.0, y - box[r, 3])
    dist = (np.hypot(gx, gy) if prune == 1 else gx + gy) * scale
    return min(dist, 2.0 * dist - arc[r]) - 1e-9 * (2.0 * dist + arc[r])


@numba.njit(cache=True)
def _ruin_recreate(d, near, rt, rl, route_of, pos_of, cap, pre, dem, lim, tw, rc, n_t, n_a, rng,
                   q, lastmod, clock, removed, b1, merge, pts, prune, scale):
    """One ruin (task ``c`` drawn and its ``q - 1`` nearest) and recreate, each task at its
    cheapest place on a route that can take it; ``False`` when one found none (a round on a
    fleet instance whose limits bind; the caller restores the routes). With clocks (``tw``
    of some rows) a place must keep the route on time too."""
    loads = lim.shape[1] > 0
    c = rng.integers(0, n_t)
    removed[0] = c
    for k in range(q - 1):
        removed[k + 1] = near[c, k]
    gone = np.zeros(n_t, dtype=np.bool_)
    for k in range(q):
        gone[removed[k]] = True
    clock[0] += 1
    for r in range(n_a):
        n = 0
        hit = False
        for i in range(rl[r]):
            t = rt[r, i]
            if gone[t]:
                hit = True
            else:
                b1[n] = t
                n += 1
        if hit:
            store_route(r, b1, n, rt, rl, route_of, pos_of)
            reload_route(pre, dem, rt, rl, r)
            lastmod[r] = clock[0]
    # on straight-line (and manhattan) costs a route whose box is too far for any insertion
    # to beat the best so far is skipped: the same choice as the full scan, far fewer legs
    box = np.empty((n_a if prune else 0, 4))
    arc = np.empty(n_a if prune else 0)
    if prune:
        for r in range(n_a):
            _route_bounds(d, rt, rl, r, n_t, n_a, pts, box, arc)
    # reinsert in random order, each at its cheapest feasible place
    perm = removed[:q].copy()
    for k in range(q - 1, 0, -1):
        j = rng.integers(0, k + 1)
        tmp = perm[k]
        perm[k] = perm[j]
        perm[j] = tmp
    for k in range(q):
        t = perm[k]
        best = np.inf
        br = -1
        bi = -1
        # a first bound from the route of the nearest task in place: routes whose floor is
        # above it cannot hold the cheapest place (ties still go to the first, as in the scan)
        bound = np.inf
        if prune:
            for j in range(near.shape[1]):
                nb = near[t, j]
                if not gone[nb]:
                    r0 = route_of[nb]
                    if takes(pre, dem, lim, rl, cap, r0, t):
                        bound, _ = insert_delta(d, rt, rl, r0, t, n_t, n_a, np.inf, tw, rc,
                                                b1)
                    break
        for rr in range(2 * n_a):
            r = rr % n_a
            if rr == n_a and (br >= 0 or not merge):
                break
            # a merging round first tries only robots that still have tasks
            if rl[r] >= cap or (merge and rr < n_a and rl[r] == 0):
                continue
            if loads and not takes(pre, dem, lim, rl, cap, r, t):
                continue
            if prune:
                floor = _insertion_floor(box, arc, r, pts[t, 0], pts[t, 1], prune, scale)
                if floor > bound or floor >= best:
                    continue
            cost, i = insert_delta(d, rt, rl, r, t, n_t, n_a, best, tw, rc, b1)
            if i >= 0:
                best = cost
                br = r
                bi = i
        if br < 0:
            return False
        n = 0
        for i in range(bi):
            b1[n] = rt[br, i]
            n += 1
        b1[n] = t
        n += 1
        for i in range(bi, rl[br]):
            b1[n] = rt[br, i]
            n += 1
        store_route(br, b1, n, rt, rl, route_of, pos_of)
        reload_route(pre, dem, rt, rl, br)
        lastmod[br] = clock[0]
        gone[t] = False
        if prune:
            box[br, 0] = min(box[br, 0], pts[t, 0])
            box[br, 1] = min(box[br, 1], pts[t, 1])
            box[br, 2] = max(box[br, 2], pts[t, 0])
            box[br, 3] = max(box[br, 3], pts[t, 1])
            prev = route_node(rt, rl, br, bi - 1, n_t, n_a)
            nxt = route_node(rt, rl, br, bi + 1, n_t, n_a)
            arc[br] = max(arc[br], leg(d, prev, t), leg(d, t, nxt))
    return True


@numba.njit(cache=True)
def _skip_state(neigh, n_t, n_a):
    """What the descents' skipping carries from one call of :func:`_search` to the next:
    ``lastmod``, ``lasttest``, ``clock``, ``marked``, ``dirty`` and the reverse lists. Every
    route counts as changed at the first descent (``marked`` 0)."""
    rev_ptr, rev_idx = reverse_lists(neigh, n_t + n_a)
    return (np.ones(n_a, dtype=np.int64), np.zeros(n_t, dtype=np.int64),
            np.ones(1, dtype=np.int64), np.zeros(1, dtype=np.int64),
            np.zeros(n_t, dtype=np.bool_), rev_ptr, rev_idx)


@numba.njit(cache=True)
def _search(d, neigh, near, rt, rl, cap, dem, lim, tw, rc, n_t, n_a, flags, max_seg, rng,
            n_iter, ruin_min, ruin_max, threshold, merge_share, state, best_rt, best_rl, pts,
            prune, scale, skip):
    """Run ``n_iter`` rounds of ruin-recreate + descent from ``rt``, continuing ``state``.

    ``state`` = [rounds done, total rounds, best cost, current cost, descended]. ``rt``/``rl``
    hold the current route set on entry and exit; ``best_rt``/``best_rl`` the best seen.
    ``skip`` (:func:`_skip_state`) carries the descents' timestamps across calls: a call
    starts from a local optimum, so without them its first descent would try every pair
    again and find nothing: the same routes, in less time (benchmarks/runs/bench_pyvrp/README.md).
    ``dem``, ``lim``, ``tw``, ``rc``: the loads and clocks
    (:class:`~mrta_opt.blocks.search.limits.Limits`); a round whose recreate finds no place for
    a task is undone, as a rejected one.
    """
    route_of = np.zeros(n_t, dtype=np.int64)
    pos_of = np.zeros(n_t, dtype=np.int64)
    index_routes(rt, rl, route_of, pos_of)
    pre = np.zeros((n_a, rt.shape[1] + 1, dem.shape[1]))
    reload_routes(pre, dem, rt, rl)
    width = rt.shape[1] + 2 * max_seg + 2
    b1 = np.empty(width, dtype=np.int64)
    b2 = np.empty(width, dtype=np.int64)
    removed = np.empty(n_t, dtype=np.int64)
    lastmod, lasttest, clock, marked, dirty, rev_ptr, rev_idx = skip
    order = np.arange(n_t)
    keep_rt = rt.copy()
    keep_rl = rl.copy()
    cur = state[3]
    done = int(state[0])
    total = max(state[1], 1.0)
    if state[4] == 0.0:
        state[4] = 1.0
        descend(d, neigh, rt, rl, route_of, pos_of, cap, pre, dem, lim, tw, rc, n_t, n_a, flags,
                max_seg, order, lastmod, lasttest, clock, b1, b2, rev_ptr, rev_idx, dirty, marked)
        cur = state_cost(d, rt, rl, n_t, n_a)
        if cur < state[2]:
            state[2] = cur
            best_rt[:, :] = rt
            best_rl[:] = rl
    hi = min(ruin_max, n_t - 1, near.shape[1] + 1)
    lo = min(ruin_min, hi)
    for it in range(n_iter):
        if lo < 1:
            break
        keep_rt[:, :] = rt
        keep_rl[:] = rl
        q = rng.integers(lo, hi + 1)
        merge = merge_share > 0.0 and rng.random() < merge_share
        if _ruin_recreate(d, near, rt, rl, route_of, pos_of, cap, pre, dem, lim, tw, rc, n_t,
                          n_a, rng, q, lastmod, clock, removed, b1, merge, pts, prune, scale):
            for k in range(n_t - 1, 0, -1):
                j = rng.integers(0, k + 1)
                tmp = order[k]
                order[k] = order[j]
                order[j] = tmp
            descend(d, neigh, rt, rl, route_of, pos_of, cap, pre, dem, lim, tw, rc, n_t, n_a,
                    flags, max_seg, order, lastmod, lasttest, clock, b1, b2, rev_ptr, rev_idx,
                    dirty, marked)
            new = state_cost(d, rt, rl, n_t, n_a)
        else:
            new = np.inf  # a task found no place: the round is undone below
        # falls linearly to 0 over the total; max(): an anytime run may outlast its estimate
        bar = threshold * cur * max(0.0, 1.0 - (done + it) / total)
        if new < state[2] - EPS:
            state[2] = new
            best_rt[:, :] = rt
            best_rl[:] = rl
        if new < cur + bar:
            cur = new
        else:
            clock[0] += 1
            for r in range(n_a):
                changed = keep_rl[r] != rl[r]
                if not changed:
                    for i in range(rl[r]):
                        if keep_rt[r, i] != rt[r, i]:
                            changed = True
                            break
                if changed:
                    lastmod[r] = clock[0]
            rt[:, :] = keep_rt
            rl[:] = keep_rl
            index_routes(rt, rl, route_of, pos_of)
            reload_routes(pre, dem, rt, rl)
    state[0] = done + n_iter
    state[3] = cur


def search_flags(instance: Instance, params: LSParams) -> NDArray[np.int64]:
    """The compiled search's switches: one per move of :data:`MOVES`, then whether reversed
    segments are allowed; every reversing move off when the costs are asymmetric (the module
    docstring says why)."""
    flags = np.append(params.flags(), np.int64(1))
    if not instance.is_symmetric:
        flags[MOVES.index("two_opt")] = 0
        flags[MOVES.index("two_opt_star_rev")] = 0
        flags[len(MOVES)] = 0
    return flags


def improve_routes(
    instance: Instance,
    routes: list[list[int]] | tuple[tuple[int, ...], ...],
    rng: np.random.Generator,
    params: LSParams | None = None,
    *,
    deadline: float | None = None,
    chunk: int = 50,
    legs: str = "auto",
) -> tuple[list[list[int]], dict[str, Any]]:
    """Improve a feasible route set by local search and ruin-and-recreate.

    Parameters
    ----------
    instance
        The problem.
    routes
        A starting route set, one list per robot, each within ``instance.cap`` and, on a
        fleet instance, keeping every limit of
        :func:`~mrta_opt.blocks.search.limits.search_limits` (each robot's own cap, its loads
        and skills; :func:`~mrta_opt.blocks.search.limits.repair_routes` makes such a start);
        every move and reinsertion keeps them.
    rng
        The random stream for the perturbations and the sweep orders.
    params
        Search settings; the defaults when ``None``.
    deadline
        A ``time.perf_counter()`` value after which no further round starts. With a round
        budget (``params.ils_iterations`` a number) it is a cap, and without it the result
        depends only on ``rng`` and ``params``. With ``ils_iterations=None`` the search is
        anytime: rounds run until the deadline and the acceptance bar falls with the time
        used (:data:`DEFAULT_ROUNDS` rounds when there is no deadline).
    chunk
        Rounds run between two looks at the clock (fewer near an anytime deadline).
    legs
        ``"auto"``, ``"dense"`` or ``"lazy"``: how the compiled search reads a leg
        (:func:`search_costs`); the routes are the same either way.

    Returns
    -------
    routes, info
        The best route set found (never costlier than the start) and counters:
        ``start_cost``, ``descent_cost`` (after the first descent), ``final_cost``,
        ``iterations`` run, ``anytime`` (whether the rounds ran to the deadline), ``legs``
        (``"dense"`` or ``"lazy"``), and ``trace``, ``(rounds, best cost)`` after the descent
        and after every chunk of rounds.
    """
    import time

    p = params if params is not None else LSParams()
    n_t, n_a, cap = instance.n_tasks, instance.n_robots, instance.cap
    st = RouteState.from_routes(routes, cap)
    d, unit = search_costs(instance, legs)
    limits = search_limits(instance, unit)
    broken = limits.broken(d, st.rt, st.rl)
    if broken is not None:
        raise InputError("routes", f"route {broken} breaks its robot's limits (its cap, loads, "
                                   "skills, windows or shift); repair_routes makes a start that "
                                   "keeps them")
    kind = "dense" if isinstance(d, np.ndarray) else "lazy"
    anytime = p.ils_iterations is None and deadline is not None
    rounds = DEFAULT_ROUNDS if p.ils_iterations is None else p.ils_iterations
    start = float(state_cost(d, st.rt, st.rl, n_t, n_a))
    # a stop asked for before the search began (during the start method): the start it is,
    # without the lists and the descent (seconds at scale)
    if n_t < 2 or interrupt.requested():
        c = start * unit
        return st.to_routes(), {"start_cost": c, "descent_cost": c, "final_cost": c,
                                "iterations": 0, "anytime": anytime, "legs": kind,
                                "trace": [(0, c)]}
    neigh = neighbour_lists(instance, p.n_neighbours, p.n_start_neighbours)
    near = neighbour_lists(instance, max(p.ruin_max, 1), 0)
    best_rt = st.rt.copy()
    best_rl = st.rl.copy()
    # state[1], the rounds the bar falls over: the budget, or (anytime) the rounds the pace so
    # far says the deadline allows
    state = np.array([0.0, 0.0 if anytime else float(rounds), start, start, 0.0])
    flags = search_flags(instance, p)
    threshold = p.threshold(n_t, anytime)
    skip = _skip_state(neigh, n_t, n_a)
    # the recreate skips far routes by their boxes where a leg is at least the box distance
    prune = np.int64(_PRUNE.get(instance.metric, 0))
    pts = node_points(instance) if prune else np.zeros((0, 2))
    scale = np.float64(1.0 / unit)
    # the first call does the descent and no rounds, to record its cost
    with interrupt.restore_ctrl_c():
        _search(d, neigh, near, st.rt, st.rl, cap, limits.demand, limits.limit,
                limits.task_clock, limits.robot_clock, n_t, n_a, flags, p.max_segment, rng, 0,
                p.ruin_min, p.ruin_max, threshold, p.merge_share, state, best_rt, best_rl, pts,
                prune, scale, skip)
    descent = float(state[3])
    done = 0
    trace: list[tuple[int, float]] = [(0, float(state[2]))]
    t_rounds = time.perf_counter()
    while anytime or done < rounds:
        now = time.perf_counter()
        if deadline is not None and now >= deadline:
            break
        if interrupt.requested():  # the best route set so far is always complete
            break
        if anytime:
            assert deadline is not None
            used = (now - t_rounds) / max(deadline - t_rounds, 1e-9)
            state[1] = done / used if done > 0 and used > 0 else _UNBOUNDED
            # near the deadline, only as many rounds as the pace says still fit
            pace = (now - t_rounds) / done if done > 0 else 0.0
            step = chunk if pace == 0.0 else max(1, min(chunk, int((deadline - now) / pace)))
        else:
            step = min(chunk, rounds - done)
        with interrupt.restore_ctrl_c():
            _search(d, neigh, near, st.rt, st.rl, cap, limits.demand, limits.limit,
                    limits.task_clock, limits.robot_clock, n_t, n_a, flags, p.max_segment, rng,
                    step, p.ruin_min, p.ruin_max, threshold, p.merge_share, state, best_rt,
                    best_rl, pts, prune, scale, skip)
        done += step
        trace.append((done, float(state[2])))
    best = RouteState(best_rt, best_rl)
    return best.to_routes(), {"start_cost": start * unit, "descent_cost": descent * unit,
                              "final_cost": float(state[2]) * unit, "iterations": done,
                              "anytime": anytime, "legs": kind,
                              "trace": [(k, c * unit) for k, c in trace]}
