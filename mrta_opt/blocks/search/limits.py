"""The fleet's limits as the compiled min-sum search reads them, and the repair of a start
that breaks them.

The min-sum search (:mod:`~mrta_opt.blocks.search.moves`,
:mod:`~mrta_opt.blocks.search.localsearch`) keeps, beside the shared cap ``L_t``, a load per
*dimension* of each route against its robot's limit. The dimensions are those of ``demand``
that some capacity bounds; then, when some robot's own ``max_tasks`` is below ``L_t``, a count
(each task loads 1, each robot's limit its own cap); then one per skill that some task needs
and some robot lacks: a task needing it loads 1, a robot without it has the limit 0 (with it,
none), so "every task's skills on its robot" is a load like the others (docs/PROBLEM.md,
"Fleets"). An instance without fleet fields has no dimension at all (the arrays are
``(N, 0)``), so its search is today's: the same arrays of the same types (one compiled
variant), every load loop skipped, the routes the same bit for bit.

Each route's loads are kept as prefix sums per dimension (``pre[r, i]``: the first ``i`` tasks
of route ``r``), recomputed from the demands whenever the route is stored, so they never
drift. Every move between two routes exchanges one segment of each (possibly empty: a
relocate, a tail exchange, a head exchange), and :func:`fits` checks both routes after it in
``O(dimensions)``: a segment's load is a difference of two prefix sums. A limit is the
capacity plus ``1e-10`` of it, ten times tighter than the check's slack
(:data:`~mrta_opt.core.fleet.TOLERANCE`), so sums in another order never make the check
disagree.

:func:`repair_routes` turns a start that breaks a limit (clustered-ga's, which knows no loads)
into one that keeps them, or says it cannot: it takes from each route what breaks it (a task
the robot can never carry, then the tasks that save the most length, until it fits), and puts
each back at its cheapest place on a route that can take it, the largest loads first; a task
that no route can take then takes the place of one that moves to another route (a one-step
ejection, the cheapest pair of places).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from mrta_opt.blocks.search.legs import leg, search_costs
from mrta_opt.core.instance import Instance

__all__ = ["LIMIT_SLACK", "Limits", "fits", "insert_delta", "reload_route", "reload_routes",
           "repair_routes", "search_limits", "takes"]

#: The relative slack of the search's limits: a tenth of the check's (core.fleet.TOLERANCE).
LIMIT_SLACK = 1e-10


@dataclass(frozen=True)
class Limits:
    """The per-route limits of the compiled search.

    Attributes
    ----------
    cap
        The shared cap ``L_t`` (``instance.cap``); each robot's own is a dimension.
    demand
        ``(N_t, D)`` what each task loads, per dimension (``D`` 0 without loads and skills).
    limit
        ``(N_a, D)`` the most each robot's route may load, slack included (``inf``: none).
    """

    cap: int
    demand: NDArray[np.float64]
    limit: NDArray[np.float64]

    @property
    def dims(self) -> int:
        """``D``, the load dimensions kept."""
        return int(self.demand.shape[1])

    def broken(self, rt: NDArray[np.int64], rl: NDArray[np.int64]) -> int | None:
        """The first route of ``rt``/``rl`` (the search's arrays) that breaks its cap or a
        load, or ``None``."""
        over = rl > self.cap
        if self.dims:
            for r in range(len(rl)):
                load = self.demand[rt[r, :rl[r]]].sum(axis=0)
                over[r] |= bool((load > self.limit[r]).any())
        bad = np.flatnonzero(over)
        return int(bad[0]) if bad.size else None


def search_limits(instance: Instance) -> Limits:
    """The :class:`Limits` of an instance: the caps, the loads and the skills of its fleet
    (the module docstring says how skills become loads); no dimension without fleet fields."""
    n_t, n_a = instance.n_tasks, instance.n_robots
    if not instance.fields_used:
        return Limits(instance.cap, np.zeros((n_t, 0)), np.zeros((n_a, 0)))
    fleet = instance.fleet
    dem_cols: list[NDArray[np.float64]] = []
    lim_cols: list[NDArray[np.float64]] = []
    for k in range(fleet.dims):
        c = np.asarray(fleet.capacity[:, k], dtype=np.float64)
        q = np.asarray(fleet.demand[:, k], dtype=np.float64)
        if np.isfinite(c).any() and (q > 0).any():
            dem_cols.append(q)
            lim_cols.append(c + LIMIT_SLACK * c)
    own = np.asarray(fleet.cap, dtype=np.float64)
    if (own < instance.cap).any():
        dem_cols.append(np.ones(n_t))
        lim_cols.append(own)
    needed = sorted({s for need in fleet.needs for s in need}, key=lambda s: (str(type(s)), s))
    for s in needed:
        lacking = np.array([s not in h for h in fleet.has])
        if lacking.any():
            dem_cols.append(np.array([1.0 if s in n else 0.0 for n in fleet.needs]))
            lim_cols.append(np.where(lacking, 0.0, np.inf))
    demand = (np.column_stack(dem_cols) if dem_cols else np.zeros((n_t, 0)))
    limit = (np.column_stack(lim_cols) if lim_cols else np.zeros((n_a, 0)))
    return Limits(instance.cap, np.ascontiguousarray(demand, dtype=np.float64),
                  np.ascontiguousarray(limit, dtype=np.float64))


@numba.njit(cache=True)
def reload_route(pre, dem, rt, rl, r):
    """Route ``r``'s prefix loads from its tasks (nothing without dimensions)."""
    nd = dem.shape[1]
    if nd == 0:
        return
    for k in range(nd):
        pre[r, 0, k] = 0.0
    for i in range(rl[r]):
        t = rt[r, i]
        for k in range(nd):
            pre[r, i + 1, k] = pre[r, i, k] + dem[t, k]


@numba.njit(cache=True)
def reload_routes(pre, dem, rt, rl):
    """Every route's prefix loads."""
    if dem.shape[1] == 0:
        return
    for r in range(rl.shape[0]):
        reload_route(pre, dem, rt, rl, r)


@numba.njit(cache=True)
def fits(pre, lim, rl, ru, a0, a1, rv, b0, b1):
    """Whether routes ``ru`` and ``rv`` keep their load limits when ``ru``'s tasks
    ``[a0, a1)`` and ``rv``'s ``[b0, b1)`` change places (either may be empty)."""
    for k in range(lim.shape[1]):
        sa = pre[ru, a1, k] - pre[ru, a0, k]
        sb = pre[rv, b1, k] - pre[rv, b0, k]
        if pre[ru, rl[ru], k] - sa + sb > lim[ru, k]:
            return False
        if pre[rv, rl[rv], k] - sb + sa > lim[rv, k]:
            return False
    return True


@numba.njit(cache=True)
def takes(pre, dem, lim, rl, cap, r, t):
    """Whether route ``r`` can take task ``t`` besides its own: the shared cap ``cap`` and
    every load."""
    ok = rl[r] < cap
    k = 0
    while ok and k < dem.shape[1]:
        ok = pre[r, rl[r], k] + dem[t, k] <= lim[r, k]
        k += 1
    return ok


@numba.njit(cache=True)
def insert_delta(d, rt, rl, r, t, n_t, n_a, best):
    """The cheapest place for task ``t`` in route ``r``: (delta, position), the first of the
    cheapest; (``best``, -1) when none is below ``best``."""
    bi = -1
    prev = n_t + r
    for i in range(rl[r] + 1):
        nxt = rt[r, i] if i < rl[r] else n_t + n_a + r
        delta = leg(d, prev, t) + leg(d, t, nxt) - leg(d, prev, nxt)
        if delta < best:
            best = delta
            bi = i
        prev = nxt
    return best, bi


@numba.njit(cache=True)
def _over(pre, lim, rl, cap, r):
    # the first dimension route r breaks (-1: its count, -2: none)
    if rl[r] > cap:
        return -1
    for k in range(lim.shape[1]):
        if pre[r, rl[r], k] > lim[r, k]:
            return k
    return -2


@numba.njit(cache=True)
def _drop(rt, rl, r, i):
    for j in range(i, rl[r] - 1):
        rt[r, j] = rt[r, j + 1]
    rt[r, rl[r] - 1] = -1
    rl[r] -= 1


@numba.njit(cache=True)
def _repair(d, rt, rl, cap, pre, dem, lim, size, n_t, n_a):
    """Make every route keep its limits; the number of tasks that found no place (0: done)."""
    out = np.empty(n_t, dtype=np.int64)
    n_out = 0
    reload_routes(pre, dem, rt, rl)
    for r in range(n_a):
        # first what the robot can never carry (a skill it lacks, a load above its limit)
        i = 0
        while i < rl[r]:
            t = rt[r, i]
            alone = True
            for k in range(dem.shape[1]):
                if dem[t, k] > lim[r, k]:
                    alone = False
                    break
            if alone:
                i += 1
            else:
                out[n_out] = t
                n_out += 1
                _drop(rt, rl, r, i)
        reload_route(pre, dem, rt, rl, r)
        # then, while it breaks a limit, the task that saves the most length among those
        # loading the dimension broken (any task for the count)
        k = _over(pre, lim, rl, cap, r)
        while k != -2:
            bi = -1
            best = -np.inf
            for i in range(rl[r]):
                t = rt[r, i]
                if k >= 0 and dem[t, k] <= 0.0:
                    continue
                prev = n_t + r if i == 0 else rt[r, i - 1]
                nxt = rt[r, i + 1] if i + 1 < rl[r] else n_t + n_a + r
                save = leg(d, prev, t) + leg(d, t, nxt) - leg(d, prev, nxt)
                if save > best:
                    best = save
                    bi = i
            out[n_out] = rt[r, bi]
            n_out += 1
            _drop(rt, rl, r, bi)
            reload_route(pre, dem, rt, rl, r)
            k = _over(pre, lim, rl, cap, r)
    # back at the cheapest place that can take them, the largest first
    order = np.argsort(-size[out[:n_out]], kind="mergesort")
    failed = 0
    for j in range(n_out):
        t = out[order[j]]
        best = np.inf
        br = -1
        bi = -1
        for r in range(n_a):
            if not takes(pre, dem, lim, rl, cap, r, t):
                continue
            c, i = insert_delta(d, rt, rl, r, t, n_t, n_a, best)
            if i >= 0:
                best = c
                br = r
                bi = i
        if br < 0 and not _eject(d, rt, rl, cap, pre, dem, lim, t, n_t, n_a):
            failed += 1
            continue
        if br >= 0:
            _put(rt, rl, pre, dem, br, bi, t)
    return failed


@numba.njit(cache=True)
def _put(rt, rl, pre, dem, r, i, t):
    for j in range(rl[r], i, -1):
        rt[r, j] = rt[r, j - 1]
    rt[r, i] = t
    rl[r] += 1
    reload_route(pre, dem, rt, rl, r)


@numba.njit(cache=True)
def _eject(d, rt, rl, cap, pre, dem, lim, t, n_t, n_a):
    """Place ``t``, which no route can take as it is, in the place of a task ``x`` that then
    goes to another route that can take it (the cheapest such pair of places); ``False``
    when there is none."""
    nd = dem.shape[1]
    best = np.inf
    bx = -1
    br = -1
    bi = -1
    bs = -1
    bj = -1
    for r in range(n_a):
        for i in range(rl[r]):
            x = rt[r, i]
            ok = True
            for k in range(nd):
                if pre[r, rl[r], k] - dem[x, k] + dem[t, k] > lim[r, k]:
                    ok = False
                    break
            if not ok:
                continue
            prev = n_t + r if i == 0 else rt[r, i - 1]
            nxt = rt[r, i + 1] if i + 1 < rl[r] else n_t + n_a + r
            here = leg(d, prev, t) + leg(d, t, nxt) - leg(d, prev, x) - leg(d, x, nxt)
            for s in range(n_a):
                if s == r or not takes(pre, dem, lim, rl, cap, s, x):
                    continue
                c, j = insert_delta(d, rt, rl, s, x, n_t, n_a, best - here)
                if j >= 0:
                    best = here + c
                    bx, br, bi, bs, bj = x, r, i, s, j
    if bx < 0:
        return False
    rt[br, bi] = t
    reload_route(pre, dem, rt, rl, br)
    _put(rt, rl, pre, dem, bs, bj, bx)
    return True


def repair_routes(instance: Instance, routes: list[list[int]] | tuple[tuple[int, ...], ...]
                  ) -> list[list[int]] | None:
    """A route set that keeps every limit of :func:`search_limits`, made from ``routes`` (each
    task once, each route within ``instance.cap``) by the module docstring's repair; the routes
    unchanged when they keep them already, ``None`` when some task finds no place."""
    lim = search_limits(instance)
    n_t, n_a = instance.n_tasks, instance.n_robots
    width = max(instance.cap, 1)
    rt = np.full((n_a, width), -1, dtype=np.int64)
    rl = np.zeros(n_a, dtype=np.int64)
    for r, route in enumerate(routes):
        rt[r, :len(route)] = route
        rl[r] = len(route)
    d, _ = search_costs(instance)
    pre = np.zeros((n_a, width + 1, lim.dims))
    # the largest first: each load as a share of the largest finite limit of its dimension
    scale = np.ones(lim.dims)
    for k in range(lim.dims):
        finite = lim.limit[:, k][np.isfinite(lim.limit[:, k])]
        top = float(finite.max()) if finite.size else 0.0
        scale[k] = top if top > 0 else 1.0
    size = (lim.demand / scale).sum(axis=1) if lim.dims else np.zeros(n_t)
    if _repair(d, rt, rl, lim.cap, pre, lim.demand, lim.limit, np.ascontiguousarray(size),
               n_t, n_a):
        return None
    return [[int(t) for t in rt[r, :rl[r]]] for r in range(n_a)]
