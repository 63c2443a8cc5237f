"""What one harness run measures (:class:`RunConfig`), validated once; read by the harness
(:mod:`mrta_opt.experiments.compare`) and by its report (:mod:`mrta_opt.experiments.report`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from mrta_opt.core.errors import InputError
from mrta_opt.core.generate import PAPER_CASES
from mrta_opt.core.workers import check_n_jobs
from mrta_opt.methods.registry import available_methods

__all__ = ["DEFAULT_METHODS", "FIRE_METHODS", "MODEL_OF", "RunConfig"]

#: Routing methods in the order they run for each instance (milp last: it is warm-started).
DEFAULT_METHODS = ("nearest", "assignment", "clustered-ga", "clustered-ls", "ortools", "ga",
                   "milp")
#: Imitation-learning methods, run on the fire scenario of the same case sizes.
FIRE_METHODS = ("mmp", "clustered-mmp")
#: Which model a method's status speaks of; every cost is the routing cost of its routes.
MODEL_OF = {"assignment": "assignment (eqs. 3-5)", "mmp": "fire dispatch",
            "clustered-mmp": "fire dispatch"}


@dataclass(frozen=True)
class RunConfig:
    """What one harness run measures; validated once.

    Parameters
    ----------
    cases
        Table 1 case numbers.
    seeds
        Instance seeds (each also seeds the methods).
    methods
        Method names; unknown or not-installed ones are an error.
    milp_time_limit
        Seconds for the warm-started MILP per instance.
    ortools_time_limit
        Seconds of guided local search for ``ortools``.
    ga_time_cap
        Seconds the non-clustering GA may take to reach the clustered GA's cost.
    ga_restart_after
        The non-clustering GA restarts its population after this many generations without
        improvement (``None``: the plain GA of the paper, which stalls a few per cent above the
        clustered cost from case 2 on and so never reaches it).
    n_jobs
        Workers inside methods that parallelise (clustered GA); results do not depend on it.
    hang_factor, hang_grace_s
        A unit that runs longer than ``hang_factor * its time limit + hang_grace_s`` seconds
        is killed and recorded as a failure row.
    """

    cases: tuple[int, ...] = (1, 2, 3, 4, 5)
    seeds: tuple[int, ...] = (0, 1, 2)
    methods: tuple[str, ...] = DEFAULT_METHODS + FIRE_METHODS
    milp_time_limit: float = 60.0
    ortools_time_limit: float = 5.0
    ga_time_cap: float = 10.0
    ga_restart_after: int | None = 300
    n_jobs: int = 1
    hang_factor: float = 3.0
    hang_grace_s: float = 60.0

    def __post_init__(self) -> None:
        for name in ("cases", "seeds", "methods"):
            v = getattr(self, name)
            if isinstance(v, str) or not isinstance(v, tuple | list):
                raise InputError(name, f"is {v!r:.60}; expected a tuple")
        for c in self.cases:
            if isinstance(c, bool) or not isinstance(c, int) or c not in PAPER_CASES:
                raise InputError("cases", f"has {c!r}; expected numbers from {sorted(PAPER_CASES)}")
        if not self.cases:
            raise InputError("cases", "is empty")
        if not self.seeds or any(isinstance(s, bool) or not isinstance(s, int) or s < 0
                                 for s in self.seeds):
            raise InputError("seeds", f"is {list(self.seeds)}; expected whole numbers >= 0")
        have = set(available_methods())
        for m in self.methods:
            if m not in have:
                raise InputError("methods", f"has {m!r}; available: {sorted(have)}")
        # checked here, not per unit: otherwise every unit becomes a failure row
        check_n_jobs(self.n_jobs)
        for name in ("milp_time_limit", "ortools_time_limit", "ga_time_cap"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise InputError(name, f"is {v!r}; expected a positive number of seconds")
        r = self.ga_restart_after
        if r is not None and (isinstance(r, bool) or not isinstance(r, int) or r < 1):
            raise InputError("ga_restart_after", f"is {r!r}; expected a whole number >= 1 or None")
        for name, low in (("hang_factor", 0.0), ("hang_grace_s", 0.0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, int | float) and math.isfinite(v)
                                           and v >= low):
                raise InputError(name, f"is {v!r}; expected a number >= {low:g}")

    @classmethod
    def quick(cls) -> RunConfig:
        """Cases 1-2, one seed, short limits: a minute or less."""
        have = set(available_methods())
        methods = tuple(m for m in DEFAULT_METHODS + FIRE_METHODS if m in have)
        return cls(cases=(1, 2), seeds=(0,), methods=methods, milp_time_limit=5.0,
                   ortools_time_limit=1.0, ga_time_cap=3.0)

    def time_limit_for(self, method: str) -> float | None:
        """The time limit a method gets in this run."""
        return {"milp": self.milp_time_limit, "ortools": self.ortools_time_limit,
                "ga": self.ga_time_cap}.get(method)


# ---------------------------------------------------------------- one unit of work (in a worker)
