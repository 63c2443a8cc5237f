"""The fire scenario of the paper's section 7 (after Duvallet & Stentz 2010): burning buildings.

Robots and buildings are i.i.d. uniform in a square arena (100 x 100 m by default); each building
(task) has a ``size`` in m^2 and a ``health`` in percent, stored as per-task attributes of the
:class:`~mrta_opt.core.instance.Instance`, so the instance JSON carries them as the extra per-task
keys
of docs/PROBLEM.md. The time model used to score a mission (speed, service time, health
decay) travels with the instance under the extra key ``"fire"``, so ``solve`` on a JSON file
needs nothing else.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from mrta_opt.core.errors import InputError
from mrta_opt.core.generate import PAPER_CASES
from mrta_opt.core.instance import Instance
from mrta_opt.core.memory import check_fits

__all__ = ["FireModel", "fire_attributes", "fire_case", "fire_instance"]


def _positive(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.number):
        raise InputError(name, f"is {value!r}; expected a positive number")
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise InputError(name, f"is {value!r}; expected a positive number")
    return v


@dataclass(frozen=True)
class FireModel:
    """The fire scenario's time and value model (docs/MMP.md section 1).

    Parameters
    ----------
    speed
        Robot speed in m/s; a leg of ``d`` metres takes ``d / speed`` seconds.
    service_time
        Seconds a robot spends at each building.
    decay
        Health lost per second while a building waits, in percentage points:
        ``h_k(t) = max(0, h_k - decay * t)``.
    arena
        Side of the square arena in metres (features scale distances by its diagonal).
    """

    speed: float = 1.0
    service_time: float = 5.0
    decay: float = 0.2
    arena: float = 100.0

    def __post_init__(self) -> None:
        for name in ("speed", "arena"):
            _positive(name, getattr(self, name))
        for name in ("service_time", "decay"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not (
                math.isfinite(v) and v >= 0
            ):
                raise InputError(name, f"is {v!r}; expected a number >= 0")

    def to_dict(self) -> dict[str, float]:
        """The JSON form stored under the instance's ``"fire"`` key."""
        return {k: float(v) for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, raw: Any) -> FireModel:
        """Validate the ``"fire"`` entry of an instance file."""
        if not isinstance(raw, Mapping):
            raise InputError("fire", f"is {raw!r:.60}; expected an object")
        unknown = sorted(set(raw) - {"speed", "service_time", "decay", "arena"})
        if unknown:
            raise InputError("fire", f"has unknown keys {unknown}")
        return cls(**dict(raw))

    @classmethod
    def of(cls, instance: Instance) -> FireModel:
        """The model an instance carries under ``extra["fire"]``, or the defaults."""
        raw = instance.extra.get("fire")
        return cls() if raw is None else cls.from_dict(raw)


def fire_attributes(instance: Instance) -> tuple[np.ndarray, np.ndarray]:
    """The ``size`` (m^2) and ``health`` (%) of every task.

    Raises
    ------
    InputError
        When the instance has no ``size`` or ``health`` per task: it is not a fire instance.
    """
    out = []
    for key in ("size", "health"):
        if key not in instance.attributes:
            raise InputError(key, "is missing: the MMP methods need a fire-scenario instance "
                                  "with per-task 'size' and 'health' (see "
                                  "mrta_opt.blocks.imitation.scenario)")
        out.append(np.asarray(instance.attributes[key], dtype=np.float64))
    return out[0], out[1]


def _count(name: str, v: Any, low: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < low:
        raise InputError(name, f"is {v!r}; expected a whole number >= {low}")
    return int(v)


def fire_instance(
    n_tasks: int,
    n_robots: int,
    seed: int | np.random.Generator = 0,
    *,
    model: FireModel | None = None,
    size_range: tuple[float, float] = (50.0, 500.0),
    health_range: tuple[float, float] = (10.0, 100.0),
    max_tasks_per_robot: int | None = None,
    name: str | None = None,
) -> Instance:
    """A seeded fire-scenario instance: robots, then buildings, then sizes, then healths.

    Positions are drawn exactly as :func:`mrta_opt.core.generate.uniform` draws them (robots first,
    then tasks, uniform on ``[0, arena]^2`` from ``default_rng(seed)``), then
    ``size ~ U(size_range)`` and ``health ~ U(health_range)`` from the same generator, so a fire
    instance has the same geometry as ``uniform(n_tasks, n_robots, seed, box=arena)``.

    Parameters
    ----------
    n_tasks, n_robots
        Buildings and robots.
    seed
        Seed of :func:`numpy.random.default_rng`, or a Generator to draw from.
    model
        The time model (and arena side) stored in the instance; defaults to :class:`FireModel`.
    size_range, health_range
        Bounds of the uniform building size (m^2) and health (%).
    max_tasks_per_robot
        ``L_t``; ``None`` (the default) means no cap, as in the paper's fire experiments.
    name
        Defaults to ``"fire-{n_tasks}x{n_robots}-seed{seed}"``.

    Returns
    -------
    Instance
        With ``attributes["size"]``, ``attributes["health"]`` and ``extra`` holding
        ``{"scenario": "fire", "fire": model.to_dict()}``.

    Examples
    --------
    >>> inst = fire_instance(20, 4, seed=0)
    >>> sorted(inst.attributes), inst.max_tasks_per_robot
    (['health', 'size'], None)
    """
    n_t = _count("tasks", n_tasks, 0)
    n_a = _count("robots", n_robots, 1)
    model = model if model is not None else FireModel()
    for fname, (lo, hi) in (("size_range", size_range), ("health_range", health_range)):
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo <= hi):
            raise InputError(fname, f"is {(lo, hi)!r}; expected 0 <= low <= high, finite")
    if isinstance(seed, np.random.Generator):
        rng, label = seed, "rng"
    else:
        _count("seed", seed, 0)
        rng, label = np.random.default_rng(seed), str(seed)
    # coordinates, size and health in float64, and numpy's temporary copies
    check_fits(32 * (n_t + n_a) + 32 * n_t, "tasks",
               f"{n_t} buildings and {n_a} robots: their coordinates and attributes")
    robots = rng.uniform(0.0, model.arena, size=(n_a, 2))
    tasks = rng.uniform(0.0, model.arena, size=(n_t, 2))
    size = rng.uniform(*size_range, size=n_t)
    health = rng.uniform(*health_range, size=n_t)
    return Instance(
        robots,
        tasks,
        max_tasks_per_robot=max_tasks_per_robot,
        name=name if name is not None else f"fire-{n_t}x{n_a}-seed{label}",
        attributes={"size": size, "health": health},
        extra={"scenario": "fire", "fire": model.to_dict()},
    )


def fire_case(case: int, seed: int = 0, **kwargs: Any) -> Instance:
    """The paper's Table 1 case ``case`` (1-5) as a fire instance.

    Named ``fire-case{case}-seed{seed}``; keyword arguments go to :func:`fire_instance`.
    """
    # an int first: a list as case is unhashable, and "in" would raise TypeError
    if isinstance(case, bool) or not isinstance(case, int) or case not in PAPER_CASES:
        raise InputError("case", f"is {case!r}; expected one of {sorted(PAPER_CASES)}")
    n_t, n_a = PAPER_CASES[case]
    kwargs.setdefault("name", f"fire-case{case}-seed{seed}")
    return fire_instance(n_t, n_a, seed, **kwargs)
