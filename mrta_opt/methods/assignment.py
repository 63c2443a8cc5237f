"""Method ``assignment``: the paper's eqs. 3-5 (the star-distance assignment) solved exactly,
routes by nearest neighbour (:mod:`mrta_opt.blocks.exact.assignment`); with the fleet's
per-robot caps, capacities and skills in the assignment when the instance states them."""

from __future__ import annotations

from mrta_opt.blocks.exact.assignment import run_assignment
from mrta_opt.blocks.exact.options import AssignmentOptions
from mrta_opt.core.budget import Budget
from mrta_opt.core.instance import Instance
from mrta_opt.core.result import Result
from mrta_opt.core.solution import Solution
from mrta_opt.methods.spec import MethodSpec

__all__ = ["HONOURS", "SPEC", "AssignmentOptions"]

#: The fleet fields eqs. 3-5 take on (linear in the assignment); the clock fields and end
#: points are no part of an assignment and are refused.
HONOURS = ("demand", "capacity", "skills", "max_tasks")


def run(instance: Instance, budget: Budget, options: AssignmentOptions,
        warm_start: Solution | None) -> Result:
    """Eqs. 3-5 within the budget; no warm start (the spec says so, and solve() refuses one)."""
    return run_assignment(instance, options, seed=budget.seed, deadline=budget.deadline,
                          n_jobs=budget.n_jobs)


SPEC: MethodSpec = MethodSpec(
    "assignment", run, options=AssignmentOptions, takes_warm_start=False,
    model="assignment (eqs. 3-5)", honours=HONOURS,
    summary="the paper's eqs. 3-5 as a MILP (cvxpy + HiGHS), routes by nearest neighbour")
