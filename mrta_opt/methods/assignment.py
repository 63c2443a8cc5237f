"""Method ``assignment``: the paper's eqs. 3-5 (the star-distance assignment) solved exactly,
routes by nearest neighbour (:mod:`mrta_opt.blocks.exact.assignment`)."""

from __future__ import annotations

from mrta_opt.blocks.exact.assignment import solve_assignment
from mrta_opt.methods.spec import MethodSpec, function_method

__all__ = ["SPEC"]

SPEC: MethodSpec = function_method(
    "assignment", solve_assignment, takes_warm_start=False, model="assignment (eqs. 3-5)",
    summary="the paper's eqs. 3-5 as a MILP (cvxpy + HiGHS), routes by nearest neighbour")
