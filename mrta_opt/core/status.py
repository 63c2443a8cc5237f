"""The one status vocabulary of mrta_opt, and the maps into it from each solver's own.

``optimal``
    proven optimal within :data:`OPTIMAL_GAP` (``1e-4`` relative, HiGHS' default
    ``mip_rel_gap``), whatever gap the solver was given: a run with a loosened ``mip_rel_gap``
    that stops further away is ``feasible``, with its gap (:func:`proves_optimal`);
``feasible``
    a valid solution that is not proven optimal;
``infeasible``
    proven: no solution exists;
``no_solution``
    a limit was hit before any solution was found.
"""

from __future__ import annotations

import math
from enum import StrEnum

__all__ = ["OPTIMAL_GAP", "Status", "from_highs", "from_ortools_routing", "proves_optimal"]

#: What ``optimal`` means everywhere: a proven lower bound within this relative gap of the cost.
OPTIMAL_GAP = 1e-4


def proves_optimal(cost: float, bound: float | None, abs_tol: float = 0.0) -> bool:
    """Whether ``bound`` proves ``cost`` optimal within :data:`OPTIMAL_GAP`.

    ``abs_tol`` absorbs rounding when the cost is (near) zero; give it in the instance's units
    (an absolute 1e-6 would be a large gap on a micro-scale box).
    """
    if bound is None or not math.isfinite(bound):
        return False
    return cost - bound <= OPTIMAL_GAP * abs(cost) + abs_tol


class Status(StrEnum):
    """Outcome of a solve; its value is what the solution file's ``status`` field holds."""

    OPTIMAL = "optimal"
    FEASIBLE = "feasible"
    INFEASIBLE = "infeasible"
    NO_SOLUTION = "no_solution"

    @property
    def has_solution(self) -> bool:
        """Whether a result with this status carries a solution."""
        return self in (Status.OPTIMAL, Status.FEASIBLE)


def from_highs(model_status: str, primal_solution_valid: bool) -> Status:
    """Map a HiGHS model status (its ``modelStatusToString`` text) into :class:`Status`.

    HiGHS reports ``Time limit reached`` both with and without an incumbent; cvxpy maps both to
    ``user_limit`` and then hands back an all-zero vector (docs/RELIABILITY.md section 1), so the
    primal solution status decides. Unknown texts map to ``no_solution`` unless a valid primal
    solution exists, which the caller then re-checks independently.
    """
    text = model_status.strip().lower()
    if text == "optimal":
        return Status.OPTIMAL if primal_solution_valid else Status.NO_SOLUTION
    if text == "infeasible":
        return Status.INFEASIBLE
    return Status.FEASIBLE if primal_solution_valid else Status.NO_SOLUTION


def from_ortools_routing(status_name: str, has_solution: bool) -> Status:
    """Map an OR-Tools ``RoutingSearchStatus`` name into :class:`Status`.

    OR-Tools routing proves nothing about optimality for these problems (``ROUTING_OPTIMAL`` is
    only reported for trivial models), so a solution is ``feasible`` at best; ``ROUTING_INFEASIBLE``
    is the one proof of infeasibility it gives.
    """
    if has_solution:
        return Status.FEASIBLE
    if status_name == "ROUTING_INFEASIBLE":
        return Status.INFEASIBLE
    return Status.NO_SOLUTION
