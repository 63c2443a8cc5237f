"""Method ``cbba``: the consensus-based bundle algorithm of Choi, Brunet and How (IEEE T-RO
2009), a decentralised team simulated round by round, as published (no local search afterwards).

Each robot builds a bundle of at most ``L_t`` tasks (the instance's cap; all tasks without
one) greedily by marginal score, the cost of inserting the task at the best place of its path
under the objective's rule (``sum``: the added cost; ``makespan``: its new path cost;
``sum+makespan``: the first plus ``w`` times the second; a robot knows only its own path), with
bid warping so that the published bids diminish (:mod:`mrta_opt.blocks.auction.bundle`); then
the robots exchange winners, bids and timestamps with their neighbours on the communication
graph and resolve conflicts by the paper's Table I (:mod:`mrta_opt.blocks.auction.consensus`),
and build again, until every robot holds the same winners list
(:mod:`mrta_opt.blocks.auction.cbba`). ``info`` reports the consensus rounds to that point, the
messages sent, the graph's diameter and the paper's bound on the rounds.

Option ``graph``: ``complete`` (default), ``ring``, ``line`` or ``random:P`` (each pair of
robots linked with probability ``P``, drawn from the seed). A graph that is not connected is
refused, naming ``graph``: no consensus exists across its parts.

Deterministic given the seed (equal marginal costs: the lower random rank of the task; equal
bids in the table: the lower robot index, the paper's rule). Any travel costs are honoured. No
warm start; it stops by itself. A stop request or time limit ends the rounds; an observer then
resolves the conflicts left (each task to its best claimant, the rest by cheapest insertion)
and ``info["converged"]`` is false.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from mrta_opt.blocks.auction.bidding import rule_for, tie_ranks
from mrta_opt.blocks.auction.cbba import cbba
from mrta_opt.blocks.auction.graphs import GraphName, communication_graph
from mrta_opt.blocks.auction.insertion import RouteCosts, check_memory
from mrta_opt.core.budget import Budget
from mrta_opt.core.instance import Instance
from mrta_opt.core.options import Options, option
from mrta_opt.core.result import Info, Result
from mrta_opt.core.solution import Solution
from mrta_opt.core.status import Status
from mrta_opt.methods.spec import ALL_OBJECTIVES, MethodSpec

__all__ = ["SPEC", "CBBAInfo", "CBBAOptions"]


@dataclass(frozen=True)
class CBBAOptions(Options):
    """Options of ``cbba``."""

    graph: str = option("complete", GraphName(),
                        "who hears whom: complete, ring, line or random:P")


@dataclass(frozen=True)
class CBBAInfo(Info):
    """What ``cbba`` reports in ``Result.info``.

    Attributes
    ----------
    graph, diameter
        The communication graph and its diameter ``D`` in hops.
    consensus_rounds
        Rounds of messages until every robot held the same winners and bids.
    messages
        Robot-to-robot messages sent in them (each robot to each neighbour per round; one
        message carries ``N_t`` winners, ``N_t`` bids and ``N_a`` timestamps).
    round_bound
        The paper's bound on the rounds, ``min(N_t, L_t N_a) D`` (Theorem 1).
    converged
        Whether the robots agreed (false only after a stop request or time limit).
    resolved
        Tasks an observer moved or placed to end a run that did not converge.
    """

    graph: str
    diameter: int
    consensus_rounds: int
    messages: int
    round_bound: int
    converged: bool
    resolved: int



def run(instance: Instance, budget: Budget, options: CBBAOptions,
        warm_start: Solution | None) -> Result:
    """CBBA on ``instance``, as a result."""
    t0 = time.perf_counter()
    n_a, n_t, cap = instance.n_robots, instance.n_tasks, instance.cap
    rng = np.random.default_rng(budget.seed)
    task_rank = tie_ranks(rng, n_t)
    robot_rank = tie_ranks(rng, n_a)
    graph = communication_graph(options.graph, n_a, rng)
    check_memory(instance, rows=10)  # bundle phase: 7 rows, and 3 for the second insertions
    out = cbba(RouteCosts.of(instance), cap, rule_for(instance.objective),
               instance.makespan_weight, graph, task_rank, robot_rank, stop=budget.expired)
    info = CBBAInfo(graph.name, graph.diameter, out.rounds, out.messages,
                    min(n_t, cap * n_a) * graph.diameter, out.converged, out.resolved)
    return Result("cbba", Status.FEASIBLE, Solution(out.routes),
                  runtime_s=time.perf_counter() - t0, seed=budget.seed, info=info)


SPEC = MethodSpec("cbba", run, options=CBBAOptions, takes_warm_start=False,
                  objectives=ALL_OBJECTIVES,
                  summary="consensus-based bundle algorithm (Choi, Brunet and How 2009): "
                          "decentralised bundles and consensus over a communication graph")
