"""Each task's two cheapest insertions into a robot's path, so that a split best edge seldom
needs a rescan: the rows CBBA's bundle phase keeps (:mod:`.bundle`).

:func:`.insertion.update_row` keeps each task's cheapest insertion ``value[u], pos[u]`` and
rescans the task (``O(n)``, ``n`` the path's length) whenever its best edge is the one just
split. When a robot builds a long bundle that happens often: in CBBA's first bundle phase
without a cap (every robot inserting all 1,000 tasks of ``uniform(1000, 50, 0)``), 2.2 million
rescans of 150 positions on average, two thirds of the phase's time. Here each task also keeps
its second cheapest insertion ``second[u], pos2[u]`` (``has2[u]``: whether it is known), in
the order ``(cost, position)``, the order :func:`.insertion.refresh_row` breaks ties by. After
an insertion at position ``p``:

* the entry of edge ``p`` (split) leaves the list and the positions above ``p`` rise by one;
* the two new edges ``p`` and ``p + 1`` are offered to it: a cost that goes before an entry
  takes its place; one that goes after the only entry left becomes the second when the list is
  *complete* (it holds every edge of the path), else the second stays unknown;
* a task whose list is left empty by the split (both entries gone, or the second unknown) is
  rescanned, both entries at once.

So the list always holds the exact cheapest and (when ``has2``) second cheapest insertions of
the current path, the floats and positions :func:`.insertion.refresh_row` and a second such
scan would give: the bundle phase makes the same choices as with :func:`.insertion.update_row`
(``benchmarks/check_routes.py``, the ``cbba`` rows). In the uncapped first phase above the
rescans fall to about 0.07 million and the phase from 1.6 to 0.55 CPU s (2-core machine,
shared; benchmarks/README.md, bench_auctions).

The same caveat as :mod:`.insertion`: a feasibility check whose answer at one position depends
on the rest of the path (a time window after the insertion point) makes this update unsound,
and such a model must call :func:`refresh_two` after each insertion.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from mrta_opt.blocks.auction.insertion import Legs, arc, insertion_feasible

__all__ = ["refresh_two", "update_two"]


@numba.njit(cache=True, inline="always")
def _before(v1: float, p1: int, v2: float, p2: int) -> bool:
    """Whether insertion ``(v1, p1)`` goes before ``(v2, p2)``: cheaper, or as cheap and at a
    lower position."""
    return v1 < v2 or (v1 == v2 and p1 < p2)


@numba.njit(cache=True)
def _bases(robot: int, path: NDArray[np.int64], n: int, legs: Legs,
           closed: bool) -> NDArray[np.float64]:
    """The cost of each edge ``q = 0..n`` of the path (the leg the insertion replaces)."""
    base = np.empty(n + 1)
    for q in range(n + 1):
        base[q] = arc(robot, path[q - 1] if q > 0 else -1, path[q] if q < n else -1, legs,
                      closed)
    return base


@numba.njit(cache=True)
def _rescan(robot: int, path: NDArray[np.int64], n: int, u: int, base: NDArray[np.float64],
            value: NDArray[np.float64], pos: NDArray[np.int64], second: NDArray[np.float64],
            pos2: NDArray[np.int64], has2: NDArray[np.bool_], legs: Legs,
            closed: bool) -> None:
    """Task ``u``'s two cheapest insertions, scanned along the path (the floats of
    :func:`.insertion.refresh_row`, ``c(a, u) + c(u, b) - c(a, b)``; ``(inf, -1)`` and no second
    when no position is feasible)."""
    rt, tt, into, home = legs
    come = into[u]  # come[a] = c(a, u)
    leave = tt[u]   # leave[b] = c(u, b)
    b0 = np.inf
    q0 = -1
    b1 = np.inf
    q1 = -1
    found = 0
    for q in range(n + 1):
        if not insertion_feasible(robot, u, q, path, n):
            continue
        x = rt[robot, u] if q == 0 else come[path[q - 1]]
        if q < n:
            d = x + leave[path[q]] - base[q]
        else:
            d = x + (home[robot, u] if closed else 0.0) - base[q]
        # positions rise along the scan: an equal cost never goes before an entry
        if found == 0 or d < b0:
            b1, q1 = b0, q0
            b0, q0 = d, q
        elif found == 1 or d < b1:
            b1, q1 = d, q
        found += 1
    value[u] = b0
    pos[u] = q0
    second[u] = b1
    pos2[u] = q1
    has2[u] = found >= 2


@numba.njit(cache=True)
def refresh_two(robot: int, path: NDArray[np.int64], n: int, skip: NDArray[np.bool_],
                value: NDArray[np.float64], pos: NDArray[np.int64],
                second: NDArray[np.float64], pos2: NDArray[np.int64],
                has2: NDArray[np.bool_], legs: Legs, closed: bool) -> None:
    """Every task's two cheapest insertions into the path, rescanned (tasks with ``skip`` set
    are left as they are). ``value``/``pos`` are :func:`.insertion.refresh_row`'s."""
    base = _bases(robot, path, n, legs, closed)
    for u in range(skip.shape[0]):
        if not skip[u]:
            _rescan(robot, path, n, u, base, value, pos, second, pos2, has2, legs, closed)


@numba.njit(cache=True)
def update_two(robot: int, path: NDArray[np.int64], n: int, p: int, skip: NDArray[np.bool_],
               value: NDArray[np.float64], pos: NDArray[np.int64],
               second: NDArray[np.float64], pos2: NDArray[np.int64],
               has2: NDArray[np.bool_], legs: Legs, closed: bool) -> None:
    """The two cheapest insertions after a task was inserted at position ``p`` (``n`` is the
    new length): equal, to the bit and the position, to :func:`refresh_two` on the new path
    (the second where ``has2`` says it is known)."""
    rt, tt, into, home = legs
    a = path[p - 1] if p > 0 else -1
    t = path[p]
    b = path[p + 1] if p + 1 < n else -1
    # the two new edges a -> t (position p) and t -> b (position p + 1), read as rows
    base0 = arc(robot, a, t, legs, closed)
    base1 = arc(robot, t, b, legs, closed)
    out0 = rt[robot] if a < 0 else tt[a]
    inn0 = into[t]
    out1 = tt[t]
    has_in1 = b >= 0 or closed
    inn1 = into[b] if b >= 0 else home[robot]
    base = np.empty(0)  # the path's edge costs, made at the first rescan
    kept = n - 1  # the old path's edges that remain: all but the split one
    for u in range(skip.shape[0]):
        if skip[u]:
            continue
        v0, q0, v1, q1 = value[u], pos[u], second[u], pos2[u]
        m = 2 if has2[u] else 1  # entries known
        if q0 < 0:  # no feasible position before: look again
            m = 0
        elif q0 == p:  # the best edge was split: the second (if known) moves up
            if m == 2:
                v0, q0 = v1, (q1 + 1 if q1 > p else q1)
            m -= 1
        else:
            if q0 > p:
                q0 += 1
            if m == 2:
                if q1 == p:
                    m = 1
                elif q1 > p:
                    q1 += 1
        if m == 0 and kept > 0:
            if base.shape[0] == 0:
                base = _bases(robot, path, n, legs, closed)
            _rescan(robot, path, n, u, base, value, pos, second, pos2, has2, legs, closed)
            continue
        seen = kept  # the edges the entries are the cheapest of
        for k in range(2):
            c = p + k
            if not insertion_feasible(robot, u, c, path, n):
                continue
            if k == 0:
                d = out0[u] + inn0[u] - base0
            else:
                d = out1[u] + (inn1[u] if has_in1 else 0.0) - base1
            complete = m == seen
            if m == 0:  # (complete: the old path had no edge left)
                v0, q0 = d, c
                m = 1
            elif m == 1:
                if _before(d, c, v0, q0):
                    v1, q1 = v0, q0
                    v0, q0 = d, c
                    m = 2
                elif complete:
                    v1, q1 = d, c
                    m = 2
            elif _before(d, c, v0, q0):
                v1, q1 = v0, q0
                v0, q0 = d, c
            elif _before(d, c, v1, q1):
                v1, q1 = d, c
            seen += 1
        value[u] = v0 if m > 0 else np.inf
        pos[u] = q0 if m > 0 else -1
        second[u] = v1
        pos2[u] = q1
        has2[u] = m == 2
