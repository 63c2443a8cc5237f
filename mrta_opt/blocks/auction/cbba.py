"""The consensus-based bundle algorithm (CBBA) of Choi, Brunet and How (IEEE T-RO 2009), run as
a synchronous, deterministic simulation of a decentralised team.

Round 0 is a bundle construction phase (:mod:`.bundle`) with no messages; each round ``r >= 1``
is a consensus phase along the communication graph (:mod:`.consensus`, every robot sending its
winners, bids and timestamps to each neighbour) followed by a bundle phase. An observer outside
the team stops the simulation at the first round after which every robot holds the same winners
and bids (and each robot's bundle is exactly the tasks its winners list gives it): nothing can
change after that, since every row of the table leaves agreeing entries alone and a robot's
bundle phase then finds what it found before. The robots themselves would need ``D`` more
silent rounds (``D`` the graph's diameter) to know it; those are not counted. ``rounds`` is the
number of consensus rounds to that point, ``messages`` the messages they sent.

The paper's Theorem 1 bounds the rounds, on a connected graph and a diminishing score (which
bid warping gives the published bids, :mod:`.bundle`), by ``N_min D`` with
``N_min = min(N_t, L_t N_a)``. As a safety net the simulation stops after
``4 max(N_t, L_t N_a) max(D, 1) + 10`` rounds; it then says it did not converge and the
conflicts are resolved by an observer (each task to its best claimant, the unclaimed ones by
cheapest insertion). The same resolution ends a run stopped by a time limit or Ctrl-C.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from mrta_opt.blocks.auction.bundle import bundle_phase
from mrta_opt.blocks.auction.consensus import consensus_round
from mrta_opt.blocks.auction.graphs import CommunicationGraph
from mrta_opt.blocks.auction.insertion import RouteCosts, complete_cheapest, refresh_row
from mrta_opt.blocks.auction.ranked import refresh_two

__all__ = ["CBBAOutcome", "cbba", "round_limit"]


@dataclass(frozen=True, eq=False)
class CBBAOutcome:
    """What a CBBA run ends with.

    Attributes
    ----------
    routes
        One list of tasks per robot, in visiting order (its path).
    winners, bids
        ``(N_a, N_t)``: each robot's final winners list ``z`` (``-1``: none) and winning bids.
    rounds
        Consensus rounds until every robot agreed (or until the run stopped).
    messages
        Robot-to-robot messages sent in those rounds.
    converged
        Whether the robots agreed; if not, the routes are an observer's resolution.
    resolved
        Tasks the observer's resolution moved or placed (0 when converged).
    """

    routes: list[list[int]]
    winners: NDArray[np.int64]
    bids: NDArray[np.float64]
    rounds: int
    messages: int
    converged: bool
    resolved: int


def round_limit(n_tasks: int, n_robots: int, cap: int, diameter: int) -> int:
    """The rounds after which the simulation gives up (four times the issue's bound
    ``max(N_t, L_t N_a) D``, plus 10)."""
    return 4 * max(n_tasks, cap * n_robots) * max(diameter, 1) + 10


@numba.njit(cache=True)
def _agreed(z: NDArray[np.int64], y: NDArray[np.float64]) -> bool:
    n_a, n_t = z.shape
    for i in range(1, n_a):
        for j in range(n_t):
            if z[i, j] != z[0, j] or y[i, j] != y[0, j]:
                return False
    return True


def cbba(costs: RouteCosts, cap: int, rule: int, weight: float, graph: CommunicationGraph,
         task_rank: NDArray[np.int64], robot_rank: NDArray[np.int64], *,
         max_rounds: int | None = None, stop: Callable[[], bool] | None = None) -> CBBAOutcome:
    """Run CBBA to agreement (bundle limit ``cap``, bids by ``rule``; ties among tasks of equal
    cost to the lower ``task_rank``, among robots to the lower index, as the table says)."""
    n_a, n_t = costs.n_robots, costs.n_tasks
    legs, closed = costs.legs, costs.closed
    width = max(1, min(cap, n_t))
    z = np.full((n_a, n_t), -1, dtype=np.int64)
    y = np.full((n_a, n_t), np.inf)
    s = np.zeros((n_a, n_a), dtype=np.int64)
    bundle = np.full((n_a, width), -1, dtype=np.int64)
    nb = np.zeros(n_a, dtype=np.int64)
    paths = np.full((n_a, width), -1, dtype=np.int64)
    n_path = np.zeros(n_a, dtype=np.int64)
    length = np.zeros(n_a)
    value = np.empty((n_a, n_t))
    pos = np.zeros((n_a, n_t), dtype=np.int64)
    in_path = np.zeros((n_a, n_t), dtype=bool)
    second = np.empty((n_a, n_t))
    pos2 = np.zeros((n_a, n_t), dtype=np.int64)
    has2 = np.zeros((n_a, n_t), dtype=bool)
    for i in range(n_a):
        refresh_two(i, paths[i], 0, in_path[i], value[i], pos[i], second[i], pos2[i], has2[i],
                    legs, closed)
    start, index = graph.neighbours()
    limit = round_limit(n_t, n_a, cap, graph.diameter) if max_rounds is None else max_rounds

    def build() -> None:
        bundle_phase(z, y, legs, closed, cap, rule, weight, task_rank, bundle, nb, paths,
                     n_path, length, value, pos, in_path, second, pos2, has2)

    build()
    rounds = 0
    converged = bool(_agreed(z, y))
    while not converged and rounds < limit and not (stop is not None and stop()):
        rounds += 1
        consensus_round(z, y, s, start, index, rounds)
        build()
        converged = bool(_agreed(z, y))
    messages = rounds * graph.messages_per_round
    resolved = 0
    if not converged:
        resolved = _resolve(costs, cap, y, paths, n_path, in_path, robot_rank)
    routes = [[int(t) for t in paths[i, :n_path[i]]] for i in range(n_a)]
    return CBBAOutcome(routes, z, y, rounds, messages, converged, resolved)


def _resolve(costs: RouteCosts, cap: int, y: NDArray[np.float64], paths: NDArray[np.int64],
             n_path: NDArray[np.int64], in_path: NDArray[np.bool_],
             robot_rank: NDArray[np.int64]) -> int:
    """An observer's conflict-free route set from robots that disagree: each task stays with the
    claimant of the best bid (ties to the lower index) and leaves the others' paths; unclaimed
    tasks go in at their cheapest insertion. Returns the tasks moved or placed."""
    n_a, n_t = in_path.shape
    claim = np.where(in_path, y, np.inf)
    keeper = np.argmin(claim, axis=0)  # the first (lowest index) among equal bids
    claimed = np.asarray(in_path.any(axis=0), dtype=bool)
    moved = 0
    for i in range(n_a):
        route = [int(t) for t in paths[i, :n_path[i]]]
        kept = [t for t in route if keeper[t] == i]
        moved += len(route) - len(kept)
        paths[i, :len(kept)] = kept
        n_path[i] = len(kept)
    assigned = claimed.copy()
    length = np.zeros(n_a)
    value = np.empty((n_a, n_t))
    pos = np.zeros((n_a, n_t), dtype=np.int64)
    legs, closed = costs.legs, costs.closed
    for i in range(n_a):
        refresh_row(i, paths[i], n_path[i], assigned, value[i], pos[i], legs, closed)
    order = np.flatnonzero(~claimed).astype(np.int64)
    placed = int(complete_cheapest(order, assigned, paths, n_path, length, value, pos, cap,
                                   robot_rank, legs, closed))
    return moved + placed
