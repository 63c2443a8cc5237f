"""CBBA's bundle construction phase (Choi, Brunet and How 2009, Algorithm 3), per robot.

A robot keeps a *bundle* (the tasks it claims, in the order it added them) and a *path* (the same
tasks in visiting order). After each consensus phase it first releases what it was outbid on:
the first task of its bundle that another robot now wins, and every task it added after that
one (those were priced on a path that no longer holds; the ones it still believes its own are
cleared to no winner, as the authors' reference code does). Then, while its bundle is below the
limit ``L_t`` (the instance's cap), it adds the task of best marginal score: the marginal cost
of inserting the task at the best place of its path (:mod:`.insertion`), under the objective's
rule (:mod:`.bidding`), among the tasks its bid would win by its current knowledge ``z_i``,
``y_i``; the task goes into the path at that place and its bid into ``y_i``. Each task's
cheapest insertion is kept up to date with its second cheapest (:mod:`.ranked`), so that a
long bundle seldom rescans a task.

Marginal insertion costs are not *diminishing* (a task next to one just added gets cheaper),
which the convergence theorem of CBBA requires. We use the published remedy, bid warping
(Johnson, Choi, Ponda and How, "Allowing non-submodular score functions in distributed task
allocation", IEEE CDC 2012): a robot ranks tasks by their true marginal cost, but the bid it
publishes is never better than its previous bid in the bundle (``max(cost, last bid)`` in
costs), so the bids seen by the others are those of a diminishing score and the guarantees hold
for them. On the MiniMax rule, with the triangle inequality, the warp never binds (a path's cost
only grows).
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from mrta_opt.blocks.auction.bidding import bid_value
from mrta_opt.blocks.auction.consensus import beats
from mrta_opt.blocks.auction.insertion import Legs, insert_task, insertion_delta, route_length
from mrta_opt.blocks.auction.ranked import refresh_two, update_two

__all__ = ["bundle_phase"]


@numba.njit(cache=True)
def _release(i: int, z: NDArray[np.int64], y: NDArray[np.float64],
             bundle: NDArray[np.int64], nb: NDArray[np.int64], paths: NDArray[np.int64],
             n_path: NDArray[np.int64], in_path: NDArray[np.bool_]) -> bool:
    """Drop the first outbid task of robot ``i``'s bundle and all added after it."""
    first = -1
    for b in range(nb[i]):
        if z[i, bundle[i, b]] != i:
            first = b
            break
    if first < 0:
        return False
    for b in range(first, nb[i]):
        t = bundle[i, b]
        in_path[i, t] = False
        if b > first and z[i, t] == i:
            z[i, t] = -1
            y[i, t] = np.inf
    nb[i] = first
    kept = 0
    for q in range(n_path[i]):
        t = paths[i, q]
        if in_path[i, t]:
            paths[i, kept] = t
            kept += 1
    n_path[i] = kept
    return True


@numba.njit(cache=True)
def bundle_phase(z: NDArray[np.int64], y: NDArray[np.float64], legs: Legs, closed: bool,
                 cap: int,
                 rule: int, weight: float, task_rank: NDArray[np.int64],
                 bundle: NDArray[np.int64], nb: NDArray[np.int64], paths: NDArray[np.int64],
                 n_path: NDArray[np.int64], length: NDArray[np.float64],
                 value: NDArray[np.float64], pos: NDArray[np.int64],
                 in_path: NDArray[np.bool_], second: NDArray[np.float64],
                 pos2: NDArray[np.int64], has2: NDArray[np.bool_]) -> int:
    """Every robot releases what it was outbid on, then fills its bundle; returns how many
    robots changed their bundle. ``value``/``pos`` hold each robot's cheapest insertions into
    its path and ``second``/``pos2``/``has2`` the second cheapest (:mod:`.ranked`), kept
    current here."""
    n_a, n_t = z.shape
    changed = 0
    for i in range(n_a):
        moved = _release(i, z, y, bundle, nb, paths, n_path, in_path)
        if moved:
            length[i] = route_length(i, paths[i], n_path[i], legs, closed)
            refresh_two(i, paths[i], n_path[i], in_path[i], value[i], pos[i], second[i],
                        pos2[i], has2[i], legs, closed)
        while nb[i] < cap:
            last = y[i, bundle[i, nb[i] - 1]] if nb[i] > 0 else -np.inf
            best = np.inf
            pick = -1
            offer = np.inf
            for j in range(n_t):
                if in_path[i, j] or value[i, j] == np.inf:
                    continue
                c = bid_value(rule, value[i, j], length[i], weight)
                w = c if c > last else last  # bid warping: never better than the last bid
                if not beats(w, i, y[i, j], z[i, j]):
                    continue
                if pick < 0 or c < best or (c == best and task_rank[j] < task_rank[pick]):
                    best = c
                    pick = j
                    offer = w
            if pick < 0:
                break
            p = pos[i, pick]
            d = insertion_delta(i, pick, p, paths[i], n_path[i], legs, closed)
            insert_task(paths[i], n_path[i], p, pick)
            n_path[i] += 1
            length[i] += d
            in_path[i, pick] = True
            bundle[i, nb[i]] = pick
            nb[i] += 1
            z[i, pick] = i
            y[i, pick] = offer
            moved = True
            update_two(i, paths[i], n_path[i], p, in_path[i], value[i], pos[i], second[i],
                       pos2[i], has2[i], legs, closed)
        if moved:
            changed += 1
    return changed
