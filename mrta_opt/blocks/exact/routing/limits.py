"""What a route of the routing MILP may hold: the task caps, the loads and the skills.

Without fleet fields (docs/PROBLEM.md, "Fleets") a route of any robot holds at most ``L_t``
tasks and nothing else binds: :func:`limits_of` gives exactly that, so the model is today's.
With them, robot ``i`` does at most ``cap_i`` tasks (the smaller of ``L_t`` and its own
``max_tasks``), loads at most its ``capacity`` per dimension, and does only the tasks whose
skills it has. The two-index model has one arc variable per pair of tasks for all robots, so
these enter it three ways:

* **arcs removed**: robot ``i``'s arc to task ``j`` (and, closed, back from it) exists only
  when ``i`` may do ``j`` alone (its skills, ``d_j`` within its capacity, ``cap_i >= 1``); the
  arc ``j -> k`` only when some robot may do both;
* **rounded capacity cuts** with ``r(S) = max(1, ceil(|S| / L), max_d ceil(d_d(S) / Q_d))``
  entries into a task set ``S``, where ``L`` is the largest ``cap_i`` and ``Q_d`` the largest
  capacity in dimension ``d``. When the robots' limits differ this is a valid bound, not the
  tightest one: no route holds more than ``L`` tasks or loads more than ``Q_d``. ``Q_d`` is
  widened by a few times the check's relative slack (:data:`~mrta_opt.core.fleet.TOLERANCE`),
  so no cut removes a route the check accepts;
* **cuts at integer points**, exact: a route of robot ``i`` whose first ``k`` tasks ``P``
  already break one of ``i``'s limits (the first ``k`` with more tasks than ``cap_i``, a task
  without its skills, or a load the check refuses) is cut off. When the ``k``-th task lacks a
  skill of ``i``, by the *reach cut* ``y(U, T) + x(A(T)) + x(T, k) <= |T|`` (``T`` the tasks
  before it, ``U`` every robot lacking the skill, ``A(T)`` the arcs inside ``T``): each
  stretch of a route inside ``T`` of ``m`` tasks has ``m - 1`` arcs in ``A(T)`` and may add
  one for a start of ``U`` before it or one for the arc on to ``k``, not both (a robot of
  ``U`` would reach ``k``), and only one stretch goes on to ``k``. Otherwise by the
  *infeasible-prefix cut* ``y(R, P_1) + x(A(P)) <= |P| - 1`` (``R`` every robot for which
  the task set of ``P`` breaks a limit): reaching ``|P|`` takes one stretch through all of
  ``P`` from a start of ``R`` (only the stretch that holds ``P_1`` can count a start), and the
  limits only grow along a route. A route within every limit gives no cut, so an integer
  point passes exactly when its routes pass the check's caps, loads and skills. Both are
  separated heuristically at LP points too (:func:`violated_prefixes`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from mrta_opt.core.fleet import TOLERANCE, within
from mrta_opt.core.instance import Instance

__all__ = ["RouteLimits", "limits_of"]

#: The rounded cuts' capacities are widened by this relative amount (a few times the check's).
_WIDEN = 4 * TOLERANCE


@dataclass(frozen=True, eq=False)
class RouteLimits:
    """The limits on the routes of one instance, as the routing model states them.

    Attributes
    ----------
    cap
        ``L``: the most tasks any route holds (``L_t`` without fleet fields).
    robot_cap : (N_a,)
        Each robot's own cap.
    demand : (N_t, D') or None
        The demands in the ``D'`` dimensions where some capacity is finite (``None``: no load
        binds).
    capacity : (N_a, D') or None
        Those capacities (``inf`` for a robot without a limit in a dimension).
    widest : (D',) or None
        ``Q_d``, the largest capacity per dimension, widened (see the module docstring).
    allowed : (N_a, N_t) bool
        Whether robot ``i`` may do task ``j`` alone.
    needs_ok : (N_a, N_t) bool
        Whether robot ``i`` has task ``j``'s skills.
    fleet
        Whether any per-robot limit is stated (else every robot is alike and only ``L`` binds).
    """

    cap: int
    robot_cap: NDArray[np.int64]
    demand: NDArray[np.float64] | None
    capacity: NDArray[np.float64] | None
    widest: NDArray[np.float64] | None
    allowed: NDArray[np.bool_]
    needs_ok: NDArray[np.bool_]
    fleet: bool

    def required(self, members: NDArray[np.int64]) -> int:
        """``r(S)``: how many routes must enter the task set ``members``."""
        s = len(members)
        r = max(1, math.ceil(s / self.cap))
        if self.demand is not None and self.widest is not None and s:
            load = self.demand[members].sum(axis=0)
            with np.errstate(divide="ignore", invalid="ignore"):
                need = np.where(self.widest > 0, load / self.widest, 0.0)
            r = max(r, int(np.ceil(need.max(initial=0.0))))
        return r

    def first_break(self, robot: int, route: list[int]) -> int:
        """The length of the shortest prefix of ``route`` that breaks one of ``robot``'s
        limits (its cap, a skill, its capacity as the check judges it); 0 if none does."""
        if not self.fleet:
            return len(route) if len(route) > self.cap else 0
        load = None if self.demand is None else np.zeros(self.demand.shape[1])
        for k, t in enumerate(route, start=1):
            if k > self.robot_cap[robot] or not self.needs_ok[robot, t]:
                return k
            if load is not None and self.demand is not None and self.capacity is not None:
                load += self.demand[t]
                if not all(within(float(a), float(b))
                           for a, b in zip(load, self.capacity[robot], strict=True)):
                    return k
        return 0

    def cuts_of(self, path: list[int], robot: int | None = None
                ) -> list[tuple[str, NDArray[np.int64]]]:
        """The cuts that keep robots for which ``path`` (a task sequence, as a route may
        start) breaks a limit off it (see the module docstring; their rows are
        :meth:`.model.ArcModel.cut_row`'s).

        The reach cut ``("K", [k, len(U), *U, *T])`` when some robots ``U`` lack the last
        task's skills (``T`` the tasks before it), and the prefix cut ``("R", [-1, len(R), *R,
        *P])`` when ``P`` breaks a limit of the robots ``R``. With ``robot`` given (a route of
        that robot starts with ``path`` and breaks its limit there), only the one that robot's
        route breaks: the reach cut when it lacks the skill, else the prefix cut.
        """
        k = path[-1]
        out: list[tuple[str, NDArray[np.int64]]] = []
        lacking = np.flatnonzero(~self.needs_ok[:, k]).astype(np.int64)
        if len(path) >= 2 and lacking.size and (robot is None or robot in lacking):
            before = np.asarray(path[:-1], dtype=np.int64)
            out.append(("K", np.concatenate([[k, len(lacking)], lacking, before]).astype(np.int64)))
            if robot is not None:
                return out
        bad = self.unable(path)
        if bad.size:
            out.append(("R", np.concatenate([[-1, len(bad)], bad, path]).astype(np.int64)))
        return out

    def unable(self, path: list[int]) -> NDArray[np.int64]:
        """The robots for which the task sequence ``path`` breaks a limit."""
        p = np.asarray(path, dtype=np.int64)
        bad = (self.robot_cap < len(p)) | ~self.needs_ok[:, p].all(axis=1)
        if self.demand is not None and self.capacity is not None:
            load = self.demand[p].sum(axis=0)
            slack = TOLERANCE * np.maximum(np.abs(load)[None, :], np.abs(self.capacity))
            bad |= (load[None, :] > self.capacity + slack).any(axis=1)
        return np.flatnonzero(bad).astype(np.int64)

    def pair_arcs(self) -> NDArray[np.bool_]:
        """``(N_t, N_t)``: whether some robot may do tasks ``j`` and ``k`` both (the arc
        ``j -> k`` can be in a feasible route)."""
        n_a, n_t = self.allowed.shape
        ok = np.zeros((n_t, n_t), dtype=bool)
        for i in range(n_a):
            if self.robot_cap[i] < 2:
                continue
            both = self.allowed[i][:, None] & self.allowed[i][None, :]
            if self.demand is not None and self.capacity is not None:
                for d in range(self.demand.shape[1]):
                    q = self.capacity[i, d]
                    pair = self.demand[:, d][:, None] + self.demand[:, d][None, :]
                    both &= pair <= q + TOLERANCE * np.maximum(pair, q)
            ok |= both
        return ok


def limits_of(instance: Instance) -> RouteLimits:
    """The :class:`RouteLimits` of ``instance``: today's cap alone without fleet fields."""
    n_a, n_t = instance.n_robots, instance.n_tasks
    used = instance.fields_used
    if not used:
        return RouteLimits(cap=instance.cap, robot_cap=np.full(n_a, instance.cap, dtype=np.int64),
                           demand=None, capacity=None, widest=None,
                           allowed=np.ones((n_a, n_t), dtype=bool),
                           needs_ok=np.ones((n_a, n_t), dtype=bool), fleet=False)
    fleet = instance.fleet
    robot_cap = np.asarray(fleet.cap, dtype=np.int64)
    cap = max(1, int(robot_cap.max(initial=1)))
    needs_ok = np.array([[fleet.needs[j] <= fleet.has[i] for j in range(n_t)]
                         for i in range(n_a)], dtype=bool).reshape(n_a, n_t)
    dims = np.flatnonzero(np.isfinite(fleet.capacity).any(axis=0)) if n_a else np.array([], int)
    demand = capacity = widest = None
    allowed = needs_ok & (robot_cap >= 1)[:, None]
    if dims.size:
        demand = np.ascontiguousarray(fleet.demand[:, dims])
        capacity = np.ascontiguousarray(fleet.capacity[:, dims])
        widest = capacity.max(axis=0) * (1.0 + _WIDEN)
        for i in range(n_a):
            q = capacity[i]
            fits = demand <= q[None, :] + TOLERANCE * np.maximum(demand, q[None, :])
            allowed[i] &= fits.all(axis=1)
    return RouteLimits(cap=cap, robot_cap=robot_cap, demand=demand, capacity=capacity,
                       widest=widest, allowed=allowed, needs_ok=needs_ok, fleet=True)


def violated_prefixes(limits: RouteLimits, y: NDArray[np.float64], x: NDArray[np.float64],
                      max_len: int = 6, max_paths: int = 2000
                      ) -> list[tuple[str, NDArray[np.int64]]]:
    """Infeasible-prefix and reach cuts (:meth:`RouteLimits.cuts_of`) of the paths whose prefix
    cut is violated at an LP point (``y`` ``(N_a, N_t)``, ``x`` ``(N_t, N_t)``); the caller
    scores them on their rows, which are at least as violated.

    A depth-first search along the support of ``x`` from every task a start enters: a path
    ``P`` can only give a violated cut while its deficit ``|P| - 1 - x(P)`` stays below
    ``y(R, P_1) <= 1``, so the search stops there (and at ``max_len`` tasks, and after
    ``max_paths`` paths in all). Heuristic: exact separation is only needed at integer points,
    where :meth:`.model.ArcModel.integer_cuts` does it.
    """
    if not limits.fleet:
        return []
    n_t = x.shape[0]
    succ = [np.flatnonzero(x[j] > 1e-6) for j in range(n_t)]
    entered = y.sum(axis=0)
    out: list[tuple[str, NDArray[np.int64]]] = []
    budget = [max_paths]

    def grow(path: list[int], deficit: float) -> None:
        budget[0] -= 1
        if budget[0] <= 0:
            return
        if len(path) >= 2:
            bad = limits.unable(path)
            if bad.size and float(y[bad, path[0]].sum()) - deficit > 1e-4:
                out.extend(limits.cuts_of(path))
                return
        if len(path) >= max_len:
            return
        for k in succ[path[-1]].tolist():
            d = deficit + 1.0 - float(x[path[-1], k])
            if k not in path and d < entered[path[0]] - 1e-4:
                grow([*path, int(k)], d)

    for j in np.flatnonzero(entered > 1e-4):
        grow([int(j)], 0.0)
    return out
