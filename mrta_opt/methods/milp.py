"""Method ``milp``: the routing optimum (min total length) with a proven lower bound, by
branch-and-cut (:mod:`mrta_opt.blocks.exact.routing`, SCIP or HiGHS)."""

from __future__ import annotations

from mrta_opt.blocks.exact.routing import solve_milp
from mrta_opt.methods.spec import MethodSpec, function_method

__all__ = ["SPEC"]

SPEC: MethodSpec = function_method(
    "milp", solve_milp, reproducible=False,
    summary="the routing optimum by branch-and-cut, with a proven bound (SCIP or HiGHS)")
