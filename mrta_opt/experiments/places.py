"""Where the harness's units run: a Table 1 case (its instances made from the seed) or one of
the user's instance files, and what the harness reads of a method's spec to know which."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mrta_opt.core.errors import InputError
from mrta_opt.core.generate import PAPER_CASES, paper_case
from mrta_opt.core.instance import Instance
from mrta_opt.core.io import instance_to_dict, read_instance
from mrta_opt.core.solution import evaluate
from mrta_opt.core.tsplib import read_vrplib_solution
from mrta_opt.experiments.config import RunConfig
from mrta_opt.methods.registry import get_spec
from mrta_opt.methods.spec import MethodSpec

__all__ = ["Place", "case_instance", "is_fire", "places_of", "published_cost", "spec_of"]


def case_instance(case: int, seed: int, fire: bool, objective: str | None = None) -> Instance:
    """Table 1 case ``case`` made from ``seed``: the uniform scenario, or with ``fire`` the
    fire scenario of the same sizes; under ``objective`` (``None``: the case's own, ``sum``)."""
    if fire:
        from mrta_opt.blocks.imitation.scenario import fire_case

        inst = fire_case(case, seed)
        return inst if objective is None else inst.with_(objective=objective)
    return paper_case(case, seed, objective=objective or "sum")


def spec_of(method: str) -> MethodSpec | None:
    """The method's spec, or ``None`` when it cannot be imported (its unit then says why)."""
    try:
        return get_spec(method)
    except InputError:
        return None


def is_fire(method: str) -> bool:
    """Whether ``method`` is meant for the fire scenario (its spec says so)."""
    spec = spec_of(method)
    return spec is not None and spec.scenario == "fire"


@dataclass(frozen=True, eq=False)
class Place:
    """Where a unit runs: a Table 1 case (its instance made from the seed, as the uniform or
    the fire scenario the method is meant for), or one of the user's instance files (the seed
    then seeds the method only).

    Attributes
    ----------
    case
        The Table 1 case, or ``None`` for a file.
    name, path, instance
        For a file: the row's ``instance`` key (the file name), the path and the instance read.
    objective
        The run's objective for a case's instances (``None``: the cases' own, ``sum``); a
        file's instance has it already.
    published
        For a file with a published solution beside it: that solution's cost
        (:func:`published_cost`).
    """

    case: int | None = None
    name: str = ""
    path: str = ""
    instance: Instance | None = None
    objective: str | None = None
    published: float | None = None

    @property
    def key(self) -> int | str:
        """The first part of the unit's key: the case, or the instance's name."""
        return self.case if self.case is not None else self.name

    @property
    def label(self) -> str:
        """How the progress bar names it: ``case 1``, or the instance's name."""
        return f"case {self.case}" if self.case is not None else self.name

    def instance_for(self, seed: int, fire: bool) -> Instance:
        """The instance a method meant for ``fire`` (or not) solves with ``seed``."""
        if self.instance is not None:
            return self.instance
        assert self.case is not None
        return case_instance(self.case, seed, fire, self.objective)

    def columns(self) -> dict[str, Any]:
        """The row's columns naming the place."""
        if self.case is not None:
            return {"case": self.case}
        return {"instance": self.name, "file": self.path, "published": self.published}

    def scenario(self, fire: bool) -> str:
        """Where the instance comes from: the ``uniform`` or ``fire`` generator, or a ``file``
        (every method of a file solves that same instance, so all its rows are compared)."""
        if self.case is not None:
            return "fire" if fire else "uniform"
        return "file"

    def size(self) -> tuple[int, int]:
        """``(n_tasks, n_robots)``."""
        if self.instance is not None:
            return self.instance.n_tasks, self.instance.n_robots
        assert self.case is not None
        return PAPER_CASES[self.case]

    def fingerprint(self) -> dict[str, Any]:
        """What the cache key holds of the place: the case, or the file's content."""
        if self.case is not None:
            # the sum's keys stay as they were, so its cached rows still count
            if self.objective not in (None, "sum"):
                return {"case": self.case, "objective": self.objective}
            return {"case": self.case}
        assert self.instance is not None
        blob = json.dumps(instance_to_dict(self.instance), sort_keys=True, default=str)
        return {"instance": self.name, "content": hashlib.sha1(blob.encode()).hexdigest()}


def places_of(cfg: RunConfig) -> list[Place]:
    """The places a run visits: its instance files, read here once, or its Table 1 cases.

    Raises
    ------
    InputError
        When a file cannot be read or is not a valid instance (naming the file and field).
    """
    if not cfg.instances:
        return [Place(case=c, objective=cfg.objective) for c in cfg.cases]
    names = [Path(f).name for f in cfg.instances]
    out = []
    for path, name in zip(cfg.instances, names, strict=True):
        # the file name keys the rows; two files of one name (from two folders) use the path
        key = name if names.count(name) == 1 else path
        inst = read_instance(path)
        if cfg.objective is not None and cfg.objective != inst.objective:
            inst = inst.with_(objective=cfg.objective, makespan_weight=1.0)
        out.append(Place(name=key, path=path, instance=inst,
                         published=published_cost(path, inst)))
    return out


def published_cost(path: str, instance: Instance) -> float | None:
    """The cost of a published solution beside a VRPLIB or Solomon file (``X-n101-k25.sol``
    for ``X-n101-k25.vrp``), as the check prices its routes on ``instance``; ``None`` without
    one, or when it does not read or is infeasible for the instance (the run's objective
    included: a solution published for the total length is priced under the run's)."""
    sol = Path(path).with_suffix(".sol")
    if Path(path).suffix not in (".vrp", ".txt") or not sol.is_file():
        return None
    try:
        ev = evaluate(instance, read_vrplib_solution(sol, instance))
    except InputError:
        return None
    return float(ev.cost) if ev.feasible else None
