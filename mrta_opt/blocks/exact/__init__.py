"""The exact baseline: the paper's eqs. 3-5 and the routing optimum, both solved by HiGHS.

``assignment`` (:mod:`.assignment`, cvxpy) solves the paper's model as written; ``milp``
(:mod:`.routing`, highspy with DFJ and rounded capacity cuts) gives the routing optimum and the
proven bounds every gap in the toolkit is measured against; :func:`lower_bound` is its cheap
LP bound. Cut separation is in :mod:`.separation`.
"""

from mrta_opt.blocks.exact.assignment import solve_assignment as solve_assignment
from mrta_opt.blocks.exact.routing import lower_bound as lower_bound
from mrta_opt.blocks.exact.routing import solve_milp as solve_milp

__all__ = ["lower_bound", "solve_assignment", "solve_milp"]
