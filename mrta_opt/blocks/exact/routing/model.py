"""The routing MILP of docs/PROBLEM.md in HiGHS: its arc columns, its rows and its cuts.

Formulation (two-index, all depots merged for the cuts)
--------------------------------------------------------
Binary arcs ``y[i, j]`` (robot ``i``'s start to task ``j``, cost ``c_ij``), ``x[j, k]`` (task
``j`` then task ``k``, cost ``d_jk``) and an end arc per task: ``z[j]`` (route ends at ``j``,
cost 0) for open routes, or ``w[j, i]`` (back from ``j`` to robot ``i``'s start, cost ``c_ij``)
with ``return_to_start``. Each task is entered once and left once; each start is left at most
once (closed: as often as it is re-entered); at least ``ceil(N_t / L_t)`` routes start.

Subtours and the cap are both handled by one family, cut in rounds: for a task set ``S`` the
routes enter ``S`` at least ``r(S) = max(1, ceil(|S| / L_t))`` times (DFJ for ``r = 1``, the
rounded capacity cut of CVRP otherwise). Integer solutions satisfying all of them are exactly
the feasible route sets, so the cuts are separated exactly at integer points (subtours, and
windows of ``L_t + 1`` consecutive tasks of a too-long route) and heuristically at LP points
(support components, greedy growth, and an exact max-flow for the fractional version; see
:mod:`mrta_opt.blocks.exact.separation`). A second family, separated exactly by max-flow,
strengthens the LP: a route entering ``S`` from a task has used one of its ``L_t`` visits
already, so ``L_t y(starts, S) + (L_t - 1) x(tasks outside, S) >= |S|`` (a multistar-like
depot-weighted capacity cut). Framed capacity cuts are not implemented. Closed routes must also
come back to their own start: a route leaving start ``i`` through tasks ``P`` and ending at
start ``h != i`` is cut off by
``sum_{i' != h} y[i', P_1] + x(P) + w[P_k, h] <= |P|`` (added up front for ``|P| = 1``, lazily
otherwise).

With fleet fields (loads, skills, per-robot caps) the routes' limits are those of
:mod:`.limits`: arcs no robot may use are fixed to 0, ``r(S)`` counts the demands too (with the
largest cap and capacity), and an integer point's route that breaks its own robot's limit gives
an infeasible-prefix cut ``("R", ...)`` or a reach cut ``("K", ...)``, separated heuristically
at LP points as well.

Why highspy directly and not cvxpy
----------------------------------
The cut loop adds rows to a model many times; cvxpy would rebuild and re-canonicalise the whole
problem per round and lose the LP basis, while ``Highs.addRows`` keeps the model and the dual
simplex warm-starts from the previous basis. The assignment model
(:mod:`mrta_opt.blocks.exact.assignment`), solved once, is written in cvxpy.

:class:`ArcModel` holds the model and what both engines ask of it: the cut rows, the checks of
integer points, the LP cut loop at the root (:meth:`ArcModel.root`), a bound from the duals that
holds whatever the solver's tolerances did (:meth:`ArcModel.safe_bound`) and the reduced-cost
fixing. The run that drives it is :mod:`.run`.
"""

from __future__ import annotations

import itertools
import logging
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from mrta_opt.blocks.exact import separation as sep
from mrta_opt.blocks.exact.highs import new_highs, threads_for
from mrta_opt.blocks.exact.routing.limits import limits_of, violated_prefixes
from mrta_opt.blocks.exact.separation import Cut
from mrta_opt.core.errors import InputError
from mrta_opt.core.instance import Instance
from mrta_opt.core.interrupt import requested as stop_requested

__all__ = ["ArcModel", "Layout", "Rows", "write_model"]

_log = logging.getLogger(__name__)

#: An LP value this close to an integer counts as that integer.
_INT_TOL = 1e-5
#: A cut is violated when it is by more than this.
_VIOL_TOL = 1e-4


@dataclass
class Layout:
    """Column indices of the arc variables."""

    n_a: int
    n_t: int
    closed: bool
    flow: bool = False

    @property
    def x0(self) -> int:
        return self.n_a * self.n_t

    @property
    def e0(self) -> int:
        return self.x0 + self.n_t * self.n_t

    @property
    def n_arcs(self) -> int:
        """Arc columns (binary); flow columns, if any, follow them."""
        return self.e0 + self.n_t * (self.n_a if self.closed else 1)

    @property
    def n_cols(self) -> int:
        return self.n_arcs + (self.n_arcs - self.x0 if self.flow else 0)

    def f(self, arc_col: Any) -> Any:
        """The flow column of a task-to-task or end arc column."""
        return self.n_arcs + np.asarray(arc_col) - self.x0

    def y(self, i: Any, j: Any) -> Any:
        return np.asarray(i) * self.n_t + np.asarray(j)

    def x(self, j: Any, k: Any) -> Any:
        return self.x0 + np.asarray(j) * self.n_t + np.asarray(k)

    def e(self, j: Any, i: Any = 0) -> Any:
        if self.closed:
            return self.e0 + np.asarray(j) * self.n_a + np.asarray(i)
        return self.e0 + np.asarray(j)


@dataclass
class Rows:
    """Rows waiting to be added, in CSR pieces."""

    lo: list[float] = field(default_factory=list)
    hi: list[float] = field(default_factory=list)
    idx: list[NDArray[np.int64]] = field(default_factory=list)
    val: list[NDArray[np.float64]] = field(default_factory=list)

    def add(self, idx: Any, val: Any, lo: float, hi: float) -> None:
        self.idx.append(np.asarray(idx, dtype=np.int64).ravel())
        self.val.append(np.broadcast_to(np.asarray(val, dtype=np.float64),
                                        np.shape(np.asarray(idx).ravel())).copy())
        self.lo.append(lo)
        self.hi.append(hi)

    def flush(self, h: Any) -> int:
        n = len(self.lo)
        if n:
            starts = np.cumsum([0] + [len(a) for a in self.idx[:-1]]).astype(np.int32)
            idx = np.concatenate(self.idx).astype(np.int32)
            val = np.concatenate(self.val)
            status = h.addRows(n, np.array(self.lo), np.array(self.hi), len(idx), starts, idx, val)
            if status.name != "kOk":  # a duplicate index would make HiGHS drop every row
                raise RuntimeError(f"HiGHS addRows failed: {status}")
        self.lo.clear()
        self.hi.clear()
        self.idx.clear()
        self.val.clear()
        return n


class ArcModel:
    """The routing MILP in a fresh :class:`highspy.Highs`, and its cut bookkeeping."""

    def __init__(self, instance: Instance, threads: int, seed: int) -> None:
        self.inst = instance
        self.limits = limits = limits_of(instance)
        self.cap = limits.cap
        n_a, n_t = instance.n_robots, instance.n_tasks
        self.lay = lay = Layout(n_a, n_t, instance.return_to_start)
        self.h = h = new_highs()
        h.setOptionValue("threads", threads_for(threads))
        h.setOptionValue("random_seed", int(seed) % 2147483647)
        cost = np.zeros(lay.n_cols)
        cost[: lay.x0] = instance.robot_task.ravel()
        cost[lay.x0: lay.e0] = instance.task_task.ravel()
        if lay.closed:
            cost[lay.e0: lay.n_arcs] = instance.task_robot.ravel()  # its own direction
        upper = np.ones(lay.n_cols)
        upper[lay.x(np.arange(n_t), np.arange(n_t))] = 0.0
        if self.cap == 1:
            upper[lay.x0: lay.e0] = 0.0
        if limits.fleet:  # the arcs no robot's route may use (see .limits)
            upper[: lay.x0] = limits.allowed.ravel()
            upper[lay.x0: lay.e0] *= limits.pair_arcs().ravel()
            if lay.closed:
                upper[lay.e0: lay.n_arcs] = limits.allowed.T.ravel()
        none = np.array([], dtype=np.int32)
        h.addCols(lay.n_cols, cost, np.zeros(lay.n_cols), upper, 0, none, none, np.array([]))
        self.cost = cost
        rows = Rows()
        tasks, robots = np.arange(n_t), np.arange(n_a)
        for j in range(n_t):
            rows.add(np.concatenate([lay.y(robots, j), lay.x(tasks, j)]), 1.0, 1.0, 1.0)
        for j in range(n_t):
            ends = lay.e(j, robots) if lay.closed else [lay.e(j)]
            rows.add(np.concatenate([lay.x(j, tasks), ends]), 1.0, 1.0, 1.0)
        for i in range(n_a):
            rows.add(lay.y(i, tasks), 1.0, 0.0, 1.0)
            if lay.closed:
                rows.add(np.concatenate([lay.y(i, tasks), lay.e(tasks, i)]),
                         np.concatenate([np.ones(n_t), -np.ones(n_t)]), 0.0, 0.0)
        fleet = limits.required(tasks)
        rows.add(np.arange(lay.x0), 1.0, float(fleet), float(n_a))
        if lay.closed and n_a > 1:
            for j in range(n_t):
                for hh in range(n_a):
                    others = robots[robots != hh]
                    rows.add(np.concatenate([lay.y(others, j), [lay.e(j, hh)]]), 1.0, -np.inf,
                             1.0)
        rows.flush(h)
        self.n_base_rows = h.getNumRow()
        self.cut_keys: set[bytes] = set()
        self.n_cuts = 0
        self.pending = Rows()

    def add_flow(self) -> int:
        """Add single-commodity flow columns and rows on the arcs not fixed to 0; return arcs.

        The flow leaving task ``j`` counts the route's tasks up to ``j``: it grows by one per
        task, so no subtour can carry it, and it stays ``<= L_t``. With them the model is
        complete for open routes (no integer point is infeasible). Fixed arcs get no rows.
        """
        h, lay, n_t, cap = self.h, self.lay, self.lay.n_t, self.cap
        lp = h.getLp()
        arc_upper = np.asarray(lp.col_upper_)[: lay.n_arcs]
        arcs = np.arange(lay.x0, lay.n_arcs)
        jj = np.where(arcs < lay.e0, (arcs - lay.x0) // n_t, (arcs - lay.e0) // (lay.n_a if
                      lay.closed else 1))
        kk = (arcs - lay.x0) % n_t
        live = (arc_upper[arcs] > 0.5) & ((arcs >= lay.e0) | (jj != kk))
        lay.flow = True
        n_f = lay.n_arcs - lay.x0
        upper = np.where(live, float(cap), 0.0)
        none = np.array([], dtype=np.int32)
        h.addCols(n_f, np.zeros(n_f), np.zeros(n_f), upper, 0, none, none, np.array([]))
        rows = Rows()
        out_of = [list[int]() for _ in range(n_t)]
        into = [list[int]() for _ in range(n_t)]
        for a, j, k in zip(arcs[live], jj[live], kk[live], strict=True):
            out_of[int(j)].append(int(a))
            if a < lay.e0:
                into[int(k)].append(int(a))
        for j in range(n_t):
            outs, ins = np.array(out_of[j], dtype=np.int64), np.array(into[j], dtype=np.int64)
            rows.add(np.concatenate([lay.f(outs), lay.f(ins)]),
                     np.concatenate([np.ones(len(outs)), -np.ones(len(ins))]), 1.0, 1.0)
        for a in arcs[live]:
            lim = cap - 1.0 if a < lay.e0 else float(cap)  # after j, k still needs a place
            rows.add([lay.f(a), a], [1.0, -lim], -np.inf, 0.0)
        rows.flush(h)
        return int(live.sum())

    # ---- values and cuts -----------------------------------------------------------------
    def split(self, v: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        lay = self.lay
        y = v[: lay.x0].reshape(lay.n_a, lay.n_t)
        x = v[lay.x0: lay.e0].reshape(lay.n_t, lay.n_t)
        e = v[lay.e0: lay.n_arcs].reshape(lay.n_t, -1)
        return y, x, e

    def cut_row(self, cut: Cut) -> tuple[NDArray[np.int64], NDArray[np.float64], float, float]:
        """The row ``lo <= val . v[idx] <= hi`` of a cut, over the full arc columns.

        ``("S", S)``: the routes enter ``S`` at least ``r(S)`` times; ``("W", S)``: the weighted
        capacity cut ``L y(D, S) + (L - 1) x(S', S) >= |S|``; ``("P", [h, *path])``: closed
        routes, no route runs ``path`` and ends at start ``h`` unless it left from ``h``. Of
        two equivalent forms (through the degree equations) the sparser is written.
        """
        kind, members = cut
        lay, n_t, cap = self.lay, self.lay.n_t, self.cap
        if kind in ("R", "K"):  # see .limits: prefix y(R, P_1) + x(A(P)) <= |P| - 1, reach
            # y(U, T) + x(A(T)) + x(T, k) <= |T|
            last, m = int(members[0]), int(members[1])
            robots, p = np.asarray(members[2: m + 2]), np.asarray(members[m + 2:])
            aa, bb = np.meshgrid(p, p, indexing="ij")
            inner = lay.x(aa[aa != bb], bb[aa != bb])
            if kind == "R":
                idx = np.concatenate([lay.y(robots, p[0]), inner])
                return idx, np.ones(len(idx)), -np.inf, float(len(p) - 1)
            ii, jj = np.meshgrid(robots, p, indexing="ij")
            idx = np.concatenate([lay.y(ii, jj).ravel(), inner, lay.x(p, last)])
            return idx, np.ones(len(idx)), -np.inf, float(len(p))
        if kind == "P":
            end, p = int(members[0]), np.asarray(members[1:], dtype=np.int64)
            others = np.array([i for i in range(lay.n_a) if i != end], dtype=np.int64)
            idx = np.concatenate([lay.y(others, p[0]), lay.x(p[:-1], p[1:]), [lay.e(p[-1], end)]])
            return idx, np.ones(len(idx)), -np.inf, float(len(p))
        s = len(members)
        if kind == "S":
            r = self.limits.required(members)
            if s * s <= s * (lay.n_a + n_t - s):
                jj, kk = np.meshgrid(members, members, indexing="ij")
                mask = jj != kk
                idx = lay.x(jj[mask], kk[mask])
                return idx, np.ones(len(idx)), -np.inf, float(s - r)
            outside = np.setdiff1d(np.arange(n_t), members)
            ii, jj = np.meshgrid(np.arange(lay.n_a), members, indexing="ij")
            oo, mm = np.meshgrid(outside, members, indexing="ij")
            idx = np.concatenate([lay.y(ii, jj).ravel(), lay.x(oo, mm).ravel()])
            return idx, np.ones(len(idx)), float(r), np.inf
        ii, jj = np.meshgrid(np.arange(lay.n_a), members, indexing="ij")
        ys = lay.y(ii, jj).ravel()
        if s <= n_t - s:
            # the same cut through the degree equations: y(D, S) - (L - 1) x(A(S)) >= (2 - L)|S|
            aa, bb = np.meshgrid(members, members, indexing="ij")
            mask = aa != bb
            idx = np.concatenate([ys, lay.x(aa[mask], bb[mask])])
            val = np.concatenate([np.ones(len(ys)), np.full(int(mask.sum()), -(cap - 1.0))])
            return idx, val, float((2 - cap) * s), np.inf
        outside = np.setdiff1d(np.arange(n_t), members)
        oo, mm = np.meshgrid(outside, members, indexing="ij")
        xs = lay.x(oo, mm).ravel()
        idx = np.concatenate([ys, xs])
        val = np.concatenate([np.full(len(ys), float(cap)), np.full(len(xs), cap - 1.0)])
        return idx, val, float(s), np.inf

    def queue(self, cut: Cut) -> bool:
        """Queue a cut for the next HiGHS solve; False if it was queued before."""
        kind, members = cut
        arr = members if kind in ("P", "R", "K") else np.sort(members)
        key = kind.encode() + np.asarray(arr, dtype=np.int64).tobytes()
        if key in self.cut_keys:
            return False
        self.cut_keys.add(key)
        idx, val, lo, hi = self.cut_row(cut)
        self.pending.add(idx, val, lo, hi)
        return True

    def queue_set_cut(self, members: NDArray[np.int64]) -> bool:
        """Queue the cut "routes enter ``members`` at least r(S) times"; False if already known."""
        return self.queue(("S", np.asarray(members, dtype=np.int64)))

    def flush(self) -> int:
        n = self.pending.flush(self.h)
        self.n_cuts += n
        return n

    def fractional_cuts(self, v: NDArray[np.float64], limit: int = 300,
                        deadline: float = math.inf, exact_flow: bool = True) -> list[Cut]:
        """Violated set and weighted cuts at an LP point, most violated first.

        ``exact_flow=False`` skips the max-flow separators (one max-flow per task): the search
        tree calls this at every node, where the cheap ones pay and the exact ones do not.
        """
        y, x, _ = self.split(v)
        depot_in = y.sum(axis=0)
        cap, n_t = self.cap, self.lay.n_t
        capped = cap < n_t
        cands: list[NDArray[np.int64]] = list(sep.component_sets(x))
        cands += sep.greedy_sets(x, cap, deadline=deadline)
        limits = self.limits
        if limits.demand is not None and limits.widest is not None:
            cands += sep.load_sets(x, limits.demand, limits.widest)
        if exact_flow and not stop_requested():
            cands += sep.flow_sets(x, depot_in, None, deadline=deadline)
            if capped:
                cands += sep.flow_sets(x, depot_in, cap, deadline=deadline)
                if cap > 1:
                    cands += sep.flow_sets(x, depot_in, cap, task_weight=(cap - 1) / cap,
                                           deadline=deadline)
        scored: list[tuple[float, Cut]] = []
        seen: set[bytes] = set()
        for s in cands:
            key = s.tobytes()
            if key in seen or len(s) == 0:
                continue
            seen.add(key)
            d = limits.required(s) - (len(s) - float(x[np.ix_(s, s)].sum()))
            if d > _VIOL_TOL:
                scored.append((d, ("S", s)))
            if capped and cap > 1:
                dw = sep.weighted_violation(s, x, depot_in, cap)
                if dw > _VIOL_TOL:
                    scored.append((dw, ("W", s)))
        if self.limits.fleet:
            for cut in violated_prefixes(self.limits, y, x):
                idx, val, _, hi = self.cut_row(cut)
                d = float(val @ v[idx]) - hi
                if d > _VIOL_TOL:
                    scored.append((d, cut))
        scored.sort(key=lambda t: -t[0])
        return [c for _, c in scored[:limit]]

    def separate_fractional(self, v: NDArray[np.float64], limit: int = 300,
                            deadline: float = math.inf) -> int:
        """Queue violated set cuts for an LP point; return how many were queued."""
        cuts = self.fractional_cuts(v, limit=limit, deadline=deadline)
        return sum(self.queue(c) for c in cuts)

    def integer_cuts(self, v: NDArray[np.float64]) -> tuple[list[list[int]] | None,
                                                            list[Cut]]:
        """Routes of an integer point if it is feasible; else the cuts it violates.

        Exact at integer points: every subtour, every route longer than ``L_t`` (its task set
        and each window of ``L_t + 1`` consecutive tasks) and, for closed routes, every route
        that ends at another robot's start gives a violated cut. A point that is not integral
        (beyond ``1e-5``) gives ``(None, [])``.
        """
        v = v[: self.lay.n_arcs]
        if np.max(np.abs(v - np.round(v)), initial=0.0) > _INT_TOL:
            return None, []
        y, x, e = (np.round(a).astype(np.int64) for a in self.split(v))
        lay, cap = self.lay, self.cap
        succ = np.full(lay.n_t, -1, dtype=np.int64)
        rows, cols = np.nonzero(x)
        succ[rows] = cols
        routes: list[list[int]] = [[] for _ in range(lay.n_a)]
        seen = np.zeros(lay.n_t, dtype=bool)
        cuts: list[Cut] = []
        for i, j0 in zip(*np.nonzero(y), strict=True):
            j, route = int(j0), routes[int(i)]
            while j >= 0 and not seen[j]:
                seen[j] = True
                route.append(j)
                j = int(succ[j])
            if len(route) > cap:
                arr = np.array(route, dtype=np.int64)
                cuts.append(("S", arr))
                cuts += [("S", arr[a: a + cap + 1]) for a in range(len(arr) - cap)]
            elif self.limits.fleet:
                cuts += self._limit_cuts(int(i), route)
            if lay.closed and route:
                end = int(np.flatnonzero(e[route[-1]])[0]) if e[route[-1]].any() else int(i)
                if end != int(i):
                    cuts.append(("P", np.array([end, *route], dtype=np.int64)))
        left = np.flatnonzero(~seen)
        while left.size:
            cycle, j = [], int(left[0])
            while j >= 0 and not seen[j]:
                seen[j] = True
                cycle.append(j)
                j = int(succ[j])
            cuts.append(("S", np.array(cycle, dtype=np.int64)))
            left = np.flatnonzero(~seen)
        return (None if cuts else routes), cuts

    def _limit_cuts(self, robot: int, route: list[int]) -> list[Cut]:
        """The cuts of a route (within ``L`` tasks) that breaks one of its robot's own limits
        (:mod:`.limits`): the infeasible-prefix cut of its shortest breaking prefix, and the
        rounded capacity cut of its task set when that alone is violated."""
        limits = self.limits
        k = limits.first_break(robot, route)
        if k == 0:
            return []
        arr = np.array(route, dtype=np.int64)
        cuts: list[Cut] = []
        if limits.required(arr) > 1:
            cuts.append(("S", arr))
        # the prefix breaks a limit of this robot, so the cut is violated here
        cuts += limits.cuts_of(route[:k], robot)
        return cuts

    def check_integer(self, v: NDArray[np.float64]) -> tuple[list[list[int]] | None, int]:
        """Routes of an integer point if it is feasible, and how many cuts it gave (queued)."""
        routes, cuts = self.integer_cuts(v)
        return routes, sum(self.queue(c) for c in cuts)

    def columns_of(self, routes: Sequence[Sequence[int]]) -> NDArray[np.float64]:
        """The 0/1 column vector of a route set."""
        lay = self.lay
        v = np.zeros(lay.n_cols)
        for i, r in enumerate(routes):
            if not r:
                continue
            v[lay.y(i, r[0])] = 1.0
            cols = [lay.x(a, b) for a, b in itertools.pairwise(r)]
            cols.append(lay.e(r[-1], i))
            v[cols] = 1.0
            if lay.flow:
                v[lay.f(np.array(cols))] = np.arange(1, len(r) + 1)
        return v

    def route_cost(self, routes: Sequence[Sequence[int]]) -> float:
        return float(self.cost @ self.columns_of(routes)[: self.lay.n_arcs])

    # ---- solves ---------------------------------------------------------------------------
    def set_time(self, deadline: float) -> None:
        # measured (highspy 1.16): time_limit counts the run time of every run() on this
        # object so far, not of the next run alone; without the offset each later root round
        # stopped at "Time limit reached" and the cut loop ended early
        left = max(deadline - time.perf_counter(), 1e-3)
        self.h.setOptionValue("time_limit", float(self.h.getRunTime() + left))

    def root(self, deadline: float, max_rounds: int) -> tuple[float, int]:
        """LP cut loop; returns (proven LP bound, rounds)."""
        h = self.h
        history: list[float] = []
        bound, rounds = -math.inf, 0
        for rounds in range(1, max_rounds + 1):
            if stop_requested():  # HiGHS takes a second or more to set up a large LP
                break
            self.set_time(deadline)
            h.run()
            if h.modelStatusToString(h.getModelStatus()) != "Optimal":
                break
            obj = h.getInfo().objective_function_value
            # the duals' bound, not the LP's objective: the objective is only as good as the
            # solver's absolute tolerances, which a tiny objective does not dwarf
            bound = max(bound, self.safe_bound()[0])
            history.append(obj)
            if time.perf_counter() >= deadline or stop_requested():
                break
            if len(history) > 6 and history[-1] - history[-6] <= 1e-5 * max(1.0, abs(obj)):
                break  # tailing off: branching does better from here
            v = np.array(h.getSolution().col_value)
            found = self.separate_fractional(v, deadline=deadline)
            _log.debug("root round %d: LP %.4f, %d cuts", rounds, obj, found)
            if found == 0:
                break
            self.flush()
        return bound, rounds

    def safe_bound(self) -> tuple[float, NDArray[np.float64] | None]:
        """A bound from the last LP's duals that holds whatever the solver's tolerances did.

        With row duals ``pi`` clipped to the signs their row bounds allow and ``rc = c - A^T pi``
        computed here, every ``x`` within the rows and column bounds has ``c x = pi A x + rc x
        >= D(pi) + sum_j min(rc_j l_j, rc_j u_j)``, ``D(pi)`` taking each row's lower bound
        where ``pi_r > 0`` and its upper bound where ``pi_r < 0``. Nothing here needs the LP to
        be optimal or its tolerances to be small next to the objective. Returns the bound and
        ``rc`` (``-inf, None`` without valid duals).
        """
        import scipy.sparse as sparse

        h = self.h
        sol = h.getSolution()
        if not sol.dual_valid:
            return -math.inf, None
        lp = h.getLp()
        a = lp.a_matrix_
        shape = (lp.num_row_, lp.num_col_)
        parts = (np.asarray(a.value_), np.asarray(a.index_), np.asarray(a.start_))
        mat = (sparse.csr_matrix(parts, shape=shape) if a.format_.name == "kRowwise"
               else sparse.csc_matrix(parts, shape=shape))
        pi = np.asarray(sol.row_dual, dtype=np.float64)
        lo, hi = np.asarray(lp.row_lower_), np.asarray(lp.row_upper_)
        pi = np.where(((pi > 0) & ~np.isfinite(lo)) | ((pi < 0) & ~np.isfinite(hi)), 0.0, pi)
        dual = float(np.where(pi > 0, pi * np.where(pi > 0, lo, 0.0), 0.0).sum()
                     + np.where(pi < 0, pi * np.where(pi < 0, hi, 0.0), 0.0).sum())
        rc = np.asarray(lp.col_cost_, dtype=np.float64) - mat.T @ pi
        cl, cu = np.asarray(lp.col_lower_), np.asarray(lp.col_upper_)
        cols = float(np.minimum(rc * cl, rc * cu).sum())
        return dual + cols, rc

    def fix_by_reduced_cost(self, upper: float) -> int:
        """Fix to 0 every arc that no solution cheaper than ``upper`` can use.

        From :meth:`safe_bound`: a route set using arc ``a`` costs at least
        ``safe + max(rc_a, 0)``, so an arc with ``rc_a > upper - safe`` is in none cheaper than
        ``upper``. The duals need not be optimal (a root loop cut short leaves valid, weaker
        ones).
        """
        h = self.h
        safe, rc = self.safe_bound()
        if rc is None or not math.isfinite(safe):
            return 0
        slack = upper - safe + 1e-9 * max(1.0, abs(upper))
        fix = np.flatnonzero(rc[: self.lay.n_arcs] > slack)
        if fix.size:
            h.changeColsBounds(len(fix), fix.astype(np.int32), np.zeros(len(fix)),
                               np.zeros(len(fix)))
        return int(fix.size)


def write_model(h: Any, path: str) -> None:
    """Export the HiGHS model; a path HiGHS cannot write is an InputError.

    HiGHS returns a warning, not an error, when it makes up row and column names.
    """
    if h.writeModel(path).name == "kError":
        raise InputError("write_model", f"is {path!r}; HiGHS could not write the model there")

