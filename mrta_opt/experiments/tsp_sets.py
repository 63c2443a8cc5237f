"""The national TSP sets of this repository (``benchmarks/data/*.tsp``) and the real-layout
instances made of them, which the real-layout studies read (:mod:`~mrta_opt.experiments.layouts`,
:mod:`~mrta_opt.experiments.allocation`, the report's section "MRTA allocation methods")."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mrta_opt.core.instance import Instance, default_cap
from mrta_opt.core.io import read_tsplib

__all__ = ["DATA", "TASKS_PER_ROBOT", "layout_instance", "layout_path"]

#: Tasks per robot: ``N_a = round(N / (TASKS_PER_ROBOT + 1))`` of a set's ``N`` cities.
TASKS_PER_ROBOT = 20
#: Where the national TSP sets of this repository are (a source checkout).
DATA = Path(__file__).resolve().parents[2] / "benchmarks" / "data"


def layout_path(name: str) -> Path:
    """The TSP set ``name`` (``uy734``: ``benchmarks/data/uy734.tsp``)."""
    return DATA / f"{name}.tsp"


def layout_instance(path: str | Path, seed: int,
                    tasks_per_robot: int = TASKS_PER_ROBOT) -> Instance:
    """The instance of a TSP set's cities with robots at ``round(N / (tasks_per_robot + 1))``
    cities drawn by ``default_rng(seed)``; the other cities are the tasks (module docstring)."""
    src = read_tsplib(path)  # its first city is a robot there: the cities are both parts
    xy = np.vstack([src.robots, src.tasks])
    n = len(xy)
    n_a = max(1, round(n / (tasks_per_robot + 1)))
    starts = np.random.default_rng(seed).choice(n, size=n_a, replace=False)
    is_start = np.zeros(n, dtype=bool)
    is_start[starts] = True
    # the robots in the order drawn, the tasks in the file's order
    return Instance(xy[starts], xy[~is_start], max_tasks_per_robot=default_cap(n - n_a, n_a),
                    return_to_start=False, name=f"{Path(path).stem}-robots{seed}")
