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

:func:`on_time` is a route's clock (docs/PROBLEM.md, "The clock"), in search units scaled by
each robot's ``unit / speed``: each service by its window's ``late`` and the finish by the
shift end, both with the same ``1e-10`` slack. The moves check it on an improving move's two
routes (``O(route length)``), the recreate and the repair on each candidate place. Without
time fields the clocks are ``None`` and numba compiles the search without clock code.

:func:`repair_routes` turns a start that breaks a limit (clustered-ga's, which knows no fleet
field) into one that keeps them, or says it cannot: it takes from each route what breaks it
(a task the robot can never carry; the tasks that save the most length, until the loads fit;
each task that would start after its ``late``; while the route finishes after its shift end,
the task that saves the most), and puts each back at its cheapest place on a route that can
take it, the largest loads first; a task that no route can take then takes the place of one
that moves to another route (a one-step ejection, the cheapest pair of places).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from mrta_opt.blocks.search.legs import leg, search_costs
from mrta_opt.core.instance import Instance

__all__ = ["LIMIT_SLACK", "Limits", "fits", "insert_delta", "on_time",
           "reload_route", "reload_routes", "repair_routes", "search_limits", "takes"]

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
    task_clock
        ``(N_t, 3)`` per task its window's ``early``, its ``late`` (slack included) and its
        service time; ``None`` without time fields (``service_time``, ``time_window``,
        ``speed``, ``shift``): the compiled search then has a variant without any clock code
        (numba prunes its ``is None`` branches), so the clocks cost nothing where there are
        none.
    robot_clock
        ``(N_a, 3)`` per robot its shift start, its shift end (slack included) and the time a
        unit of search cost takes (the search unit over its speed); ``None`` without time
        fields.
    """

    cap: int
    demand: NDArray[np.float64]
    limit: NDArray[np.float64]
    task_clock: NDArray[np.float64] | None
    robot_clock: NDArray[np.float64] | None

    @property
    def dims(self) -> int:
        """``D``, the load dimensions kept."""
        return int(self.demand.shape[1])

    def broken(self, d: Any, rt: NDArray[np.int64], rl: NDArray[np.int64]) -> int | None:
        """The first route of ``rt``/``rl`` (the search's arrays, its legs ``d``) that breaks
        its cap, a load or its clock, or ``None``."""
        over = rl > self.cap
        n_a = len(rl)
        n_t = self.demand.shape[0]
        for r in range(n_a):
            if self.dims:
                load = self.demand[rt[r, :rl[r]]].sum(axis=0)
                over[r] |= bool((load > self.limit[r]).any())
            if self.task_clock is not None:
                over[r] |= not on_time(d, rt[r], rl[r], r, self.task_clock, self.robot_clock,
                                       n_t, n_a)
        bad = np.flatnonzero(over)
        return int(bad[0]) if bad.size else None


def search_limits(instance: Instance, unit: float = 1.0) -> Limits:
    """The :class:`Limits` of an instance: the caps, the loads and the skills of its fleet
    (the module docstring says how skills become loads), its clocks when it has time fields,
    for a search whose costs are in ``unit`` (:func:`~mrta_opt.blocks.search.legs.search_costs`);
    no dimension and no clock without fleet fields."""
    n_t, n_a = instance.n_tasks, instance.n_robots
    if not instance.fields_used:
        return Limits(instance.cap, np.zeros((n_t, 0)), np.zeros((n_a, 0)), None, None)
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
    clocks: tuple[NDArray[np.float64] | None, NDArray[np.float64] | None] = (None, None)
    if instance.has_time_fields:
        late = np.asarray(fleet.late, dtype=np.float64)
        end = np.asarray(fleet.shift_end, dtype=np.float64)
        clocks = (np.ascontiguousarray(np.column_stack([
                      fleet.early, late + LIMIT_SLACK * np.abs(late), fleet.service])),
                  np.ascontiguousarray(np.column_stack([
                      fleet.shift_start, end + LIMIT_SLACK * np.abs(end),
                      unit / np.asarray(fleet.speed, dtype=np.float64)])))
    return Limits(instance.cap, np.ascontiguousarray(demand, dtype=np.float64),
                  np.ascontiguousarray(limit, dtype=np.float64), *clocks)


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
def on_time(d, buf, n, r, tw, rc, n_t, n_a):
    """Whether robot ``r``'s route ``buf[:n]`` starts every service by its window's ``late``
    and finishes by its shift end, on the clock of :mod:`mrta_opt.core.schedule` (always
    without clocks: ``tw`` of no rows)."""
    if n == 0:
        return True
    f = rc[r, 2]
    t = rc[r, 0]
    prev = n_t + r
    for i in range(n):
        x = buf[i]
        start = max(t + leg(d, prev, x) * f, tw[x, 0])
        if start > tw[x, 1]:
            return False
        t = start + tw[x, 2]
        prev = x
    # the leg into the end node is the way home, or nothing on an open route
    t += leg(d, prev, n_t + n_a + r) * f
    return t <= rc[r, 1]


@numba.njit(cache=True)
def insert_delta(d, rt, rl, r, t, n_t, n_a, best, tw, rc, buf):
    """The cheapest place for task ``t`` in route ``r``: (delta, position), the first of the
    cheapest; (``best``, -1) when none is below ``best``. With clocks (``tw`` of some rows)
    among the places that keep the route on time: each place cheaper than the best so far is
    checked on its whole clock (``buf`` is scratch)."""
    bi = -1
    prev = n_t + r
    n = rl[r]
    for i in range(n + 1):
        nxt = rt[r, i] if i < n else n_t + n_a + r
        delta = leg(d, prev, t) + leg(d, t, nxt) - leg(d, prev, nxt)
        if delta < best:
            if tw is not None:
                for j in range(i):
                    buf[j] = rt[r, j]
                buf[i] = t
                for j in range(i, n):
                    buf[j + 1] = rt[r, j]
                if on_time(d, buf, n + 1, r, tw, rc, n_t, n_a):
                    best = delta
                    bi = i
            else:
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
def _repair(d, rt, rl, cap, pre, dem, lim, tw, rc, size, n_t, n_a):
    """Make every route keep its limits and clock; the number of tasks that found no place
    (0: done)."""
    buf = np.empty(rt.shape[1] + 1, dtype=np.int64)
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
                save = _removal_saving(d, rt, rl, r, i, n_t, n_a)
                if save > best:
                    best = save
                    bi = i
            out[n_out] = rt[r, bi]
            n_out += 1
            _drop(rt, rl, r, bi)
            reload_route(pre, dem, rt, rl, r)
            k = _over(pre, lim, rl, cap, r)
        if tw is not None:
            n_out = _repair_clock(d, rt, rl, r, tw, rc, n_t, n_a, out, n_out)
            reload_route(pre, dem, rt, rl, r)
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
            c, i = insert_delta(d, rt, rl, r, t, n_t, n_a, best, tw, rc, buf)
            if i >= 0:
                best = c
                br = r
                bi = i
        if br < 0 and not _eject(d, rt, rl, cap, pre, dem, lim, tw, rc, buf, t, n_t, n_a):
            failed += 1
            continue
        if br >= 0:
            _put(rt, rl, pre, dem, br, bi, t)
    return failed


@numba.njit(cache=True)
def _removal_saving(d, rt, rl, r, i, n_t, n_a):
    """The length route ``r`` saves when the task at position ``i`` leaves it."""
    t = rt[r, i]
    prev = n_t + r if i == 0 else rt[r, i - 1]
    nxt = rt[r, i + 1] if i + 1 < rl[r] else n_t + n_a + r
    return leg(d, prev, t) + leg(d, t, nxt) - leg(d, prev, nxt)


@numba.njit(cache=True)
def _repair_clock(d, rt, rl, r, tw, rc, n_t, n_a, out, n_out):
    """Take from route ``r`` each task whose service would start after its window's ``late``
    (on the clock of the tasks kept before it), then, while it finishes after its shift end,
    the task that saves the most length; they go to ``out``, whose new length is returned."""
    f = rc[r, 2]
    t = rc[r, 0]
    prev = n_t + r
    i = 0
    while i < rl[r]:
        x = rt[r, i]
        start = max(t + leg(d, prev, x) * f, tw[x, 0])
        if start > tw[x, 1]:
            out[n_out] = x
            n_out += 1
            _drop(rt, rl, r, i)
            continue
        t = start + tw[x, 2]
        prev = x
        i += 1
    while not on_time(d, rt[r], rl[r], r, tw, rc, n_t, n_a):
        bi = -1
        best = -np.inf
        for i in range(rl[r]):
            save = _removal_saving(d, rt, rl, r, i, n_t, n_a)
            if save > best:
                best = save
                bi = i
        out[n_out] = rt[r, bi]
        n_out += 1
        _drop(rt, rl, r, bi)
    return n_out


@numba.njit(cache=True)
def _put(rt, rl, pre, dem, r, i, t):
    for j in range(rl[r], i, -1):
        rt[r, j] = rt[r, j - 1]
    rt[r, i] = t
    rl[r] += 1
    reload_route(pre, dem, rt, rl, r)


@numba.njit(cache=True)
def _eject(d, rt, rl, cap, pre, dem, lim, tw, rc, buf, t, n_t, n_a):
    """Place ``t``, which no route can take as it is, in the place of a task ``x`` that then
    goes to another route that can take it (the cheapest such pair of places, each route on
    time with clocks); ``False`` when there is none."""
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
            if tw is not None:
                for j in range(rl[r]):
                    buf[j] = rt[r, j]
                buf[i] = t
                if not on_time(d, buf, rl[r], r, tw, rc, n_t, n_a):
                    continue
            for s in range(n_a):
                if s == r or not takes(pre, dem, lim, rl, cap, s, x):
                    continue
                c, j = insert_delta(d, rt, rl, s, x, n_t, n_a, best - here, tw, rc, buf)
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
    n_t, n_a = instance.n_tasks, instance.n_robots
    width = max(instance.cap, 1)
    rt = np.full((n_a, width), -1, dtype=np.int64)
    rl = np.zeros(n_a, dtype=np.int64)
    for r, route in enumerate(routes):
        rt[r, :len(route)] = route
        rl[r] = len(route)
    d, unit = search_costs(instance)
    lim = search_limits(instance, unit)
    pre = np.zeros((n_a, width + 1, lim.dims))
    # the largest first: each load as a share of the largest finite limit of its dimension
    scale = np.ones(lim.dims)
    for k in range(lim.dims):
        finite = lim.limit[:, k][np.isfinite(lim.limit[:, k])]
        top = float(finite.max()) if finite.size else 0.0
        scale[k] = top if top > 0 else 1.0
    size = (lim.demand / scale).sum(axis=1) if lim.dims else np.zeros(n_t)
    if _repair(d, rt, rl, lim.cap, pre, lim.demand, lim.limit, lim.task_clock, lim.robot_clock,
               np.ascontiguousarray(size), n_t, n_a):
        return None
    return [[int(t) for t in rt[r, :rl[r]]] for r in range(n_a)]
