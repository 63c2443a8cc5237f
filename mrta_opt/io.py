"""Files at the edge: JSON instances and solutions (docs/PROBLEM.md), TSPLIB ``.tsp`` tasks.

Readers turn bytes into a raw dict, then into validated types; every failure is one
:class:`~mrta_opt.errors.InputError` that names the file, the field and the value. Writers are
atomic: a temporary file in the same folder, then :func:`os.replace`, so an interrupted write
leaves the previous file whole.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError
from .instance import Instance
from .result import Result
from .solution import Solution

__all__ = [
    "atomic_write_bytes",
    "atomic_write_text",
    "instance_from_dict",
    "instance_to_dict",
    "read_instance",
    "read_json",
    "read_solution",
    "read_tsplib",
    "solution_from_dict",
    "write_instance",
    "write_json",
    "write_solution",
]

_INSTANCE_KEYS = ("name", "robots", "tasks", "max_tasks_per_robot", "return_to_start")


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and ``os.replace``.

    Raises
    ------
    InputError
        When ``path`` cannot be written (a folder, no permission, no such parent): an output
        path is an argument like any other, so it gets the one-line error, not a traceback.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as e:
        raise InputError("output", f"{str(path)!r} cannot be written ({e.strerror})") from None
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as e:
        Path(tmp).unlink(missing_ok=True)
        raise InputError("output", f"{str(path)!r} cannot be written ({e.strerror})") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write UTF-8 ``text`` atomically (see :func:`atomic_write_bytes`)."""
    atomic_write_bytes(path, text.encode("utf-8"))


def _reject_constant(name: str) -> float:
    # json.loads accepts NaN and Infinity by default; they are not JSON and not coordinates
    raise ValueError(f"non-standard number {name}")


def read_json(path: str | os.PathLike[str]) -> Any:
    """Read a strict JSON file (UTF-8, no NaN/Infinity); errors name the file."""
    src = str(path)
    try:
        data = Path(path).read_bytes()
    except OSError as e:
        raise InputError("file", f"cannot be read ({e.strerror})", src) from None
    if not data.strip():
        raise InputError("file", "is empty", src)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise InputError("file", f"is not UTF-8 (byte {data[e.start]:#04x} at {e.start})",
                         src) from None
    try:
        return json.loads(text, parse_constant=_reject_constant)
    except ValueError as e:
        raise InputError("file", f"is not valid JSON ({e})", src) from None


def write_json(path: str | os.PathLike[str], obj: Any) -> None:
    """Write ``obj`` as indented strict JSON, atomically."""
    text = json.dumps(obj, indent=2, allow_nan=False, default=_json_default) + "\n"
    atomic_write_text(path, text)


def _json_default(o: Any) -> Any:
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"{type(o).__name__} is not JSON serialisable")


def instance_from_dict(raw: Any, source: str | None = None) -> Instance:
    """Validate a raw instance dict (docs/PROBLEM.md's schema) into an :class:`Instance`.

    Extra keys are kept: a list of ``N_t`` numbers becomes a per-task attribute (the fire
    scenario's ``size`` and ``health``), anything else goes to ``Instance.extra``.
    """
    try:
        if not isinstance(raw, Mapping):
            raise InputError("file", f"holds a {type(raw).__name__}; expected a JSON object")
        for key in ("robots", "tasks"):
            if key not in raw:
                raise InputError(key, "is missing")
        name = raw.get("name", "")
        if name is None:
            name = ""
        n_t = len(raw["tasks"]) if isinstance(raw["tasks"], list) else -1
        attributes: dict[str, Any] = {}
        extra: dict[str, Any] = {}
        for key, val in raw.items():
            if key in _INSTANCE_KEYS:
                continue
            if _is_number_list(val) and len(val) == n_t and n_t > 0:
                attributes[key] = val
            else:
                extra[key] = val
        return Instance(
            robots=raw["robots"],
            tasks=raw["tasks"],
            max_tasks_per_robot=raw.get("max_tasks_per_robot"),
            return_to_start=raw.get("return_to_start", False),
            name=name,
            attributes=attributes,
            extra=extra,
        )
    except InputError as e:
        raise e.with_source(source) if source else e from None


def _is_number_list(val: Any) -> bool:
    return isinstance(val, list) and all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in val
    )


def instance_to_dict(instance: Instance) -> dict[str, Any]:
    """The JSON form of an instance; attributes and extra keys come after the standard ones."""
    out: dict[str, Any] = {
        "name": instance.name,
        "robots": instance.robots.tolist(),
        "tasks": instance.tasks.tolist(),
        "max_tasks_per_robot": instance.max_tasks_per_robot,
        "return_to_start": instance.return_to_start,
    }
    for key, val in instance.attributes.items():
        out[key] = val.tolist()
    out.update(instance.extra)
    return out


def read_instance(path: str | os.PathLike[str]) -> Instance:
    """Read an instance file: JSON per docs/PROBLEM.md, or TSPLIB for a ``.tsp`` suffix."""
    if str(path).lower().endswith(".tsp"):
        return read_tsplib(path)
    return instance_from_dict(read_json(path), str(path))


def write_instance(instance: Instance, path: str | os.PathLike[str]) -> None:
    """Write an instance as JSON, atomically."""
    write_json(path, instance_to_dict(instance))


def solution_from_dict(raw: Any, instance: Instance | None = None,
                       source: str | None = None) -> Solution:
    """Validate a raw solution dict into a :class:`Solution`.

    With ``instance``, also checks the route count and that every index is a known task used
    once (the cap and completeness are left to :func:`~mrta_opt.solution.evaluate`, which reports
    them as infeasibility, not as a malformed file).
    """
    try:
        if not isinstance(raw, Mapping):
            raise InputError("file", f"holds a {type(raw).__name__}; expected a JSON object")
        if "routes" not in raw:
            raise InputError("routes", "is missing")
        routes = raw["routes"]
        if not isinstance(routes, list) or not all(isinstance(r, list) for r in routes):
            raise InputError("routes", f"is {routes!r:.60}; expected a list of lists")
        for i, r in enumerate(routes):
            for t in r:
                if isinstance(t, bool) or not isinstance(t, int):
                    raise InputError("routes", f"route {i} has a non-integer task {t!r:.30}")
        sol = Solution(routes)
        if instance is not None:
            if len(sol.routes) != instance.n_robots:
                raise InputError("routes", f"has {len(sol.routes)} routes; the instance has "
                                           f"{instance.n_robots} robots")
            seen: set[int] = set()
            for i, r in enumerate(sol.routes):
                for t in r:
                    if not 0 <= t < instance.n_tasks:
                        raise InputError("routes", f"route {i} has unknown task index {t}; "
                                                   f"tasks are 0..{instance.n_tasks - 1}")
                    if t in seen:
                        raise InputError("routes", f"task index {t} is repeated (route {i})")
                    seen.add(t)
        return sol
    except InputError as e:
        raise e.with_source(source) if source else e from None


def read_solution(path: str | os.PathLike[str], instance: Instance | None = None) -> Solution:
    """Read a solution file (docs/PROBLEM.md); unknown keys are ignored."""
    return solution_from_dict(read_json(path), instance, str(path))


def write_solution(result: Result, instance: Instance, path: str | os.PathLike[str]) -> None:
    """Write a result as a solution file, atomically."""
    write_json(path, _finite(result.to_solution_dict(instance.name)))


def _finite(obj: Any) -> Any:
    """Replace non-finite floats by ``None``: strict JSON has no NaN."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    return obj


def read_tsplib(
    path: str | os.PathLike[str],
    robots: Any = None,
    *,
    n_robots: int = 1,
    max_tasks_per_robot: int | None = None,
    return_to_start: bool = False,
) -> Instance:
    """Read a TSPLIB ``.tsp`` file's NODE_COORD_SECTION as tasks (with the ``vrplib`` package).

    Parameters
    ----------
    path
        The ``.tsp`` file.
    robots
        Robot start positions; by default ``n_robots`` robots all start at the first node, which
        is then not a task.
    n_robots
        How many robots start at the first node when ``robots`` is not given.
    max_tasks_per_robot, return_to_start
        As in :class:`Instance`.
    """
    import vrplib

    src = str(path)
    data = Path(path).read_bytes() if Path(path).exists() else None
    if data is None:
        raise InputError("file", "cannot be read (no such file)", src)
    if not data.strip():
        raise InputError("file", "is empty", src)
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise InputError("file", f"is not UTF-8 (byte at {e.start})", src) from None
    try:
        raw = vrplib.read_instance(src, compute_edge_weights=False)
    except Exception as e:  # vrplib raises bare ValueError/TypeError/IndexError on bad files
        raise InputError("file", f"is not a readable TSPLIB file ({type(e).__name__}: {e})",
                         src) from None
    coords = raw.get("node_coord")
    if coords is None:
        raise InputError("NODE_COORD_SECTION", "is missing", src)
    try:
        pts = np.asarray(coords, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("NODE_COORD_SECTION", "has non-numeric coordinates", src) from None
    dim = raw.get("dimension")
    if dim is not None and int(dim) != len(pts):
        raise InputError("DIMENSION", f"is {dim} but NODE_COORD_SECTION has {len(pts)} nodes",
                         src)
    try:
        if robots is None:
            if len(pts) == 0:
                raise InputError("NODE_COORD_SECTION", "is empty")
            robots_arr = np.repeat(pts[:1], n_robots, axis=0)
            pts = pts[1:]
        else:
            robots_arr = np.asarray(robots, dtype=np.float64)
        return Instance(robots_arr, pts, max_tasks_per_robot=max_tasks_per_robot,
                        return_to_start=return_to_start, name=str(raw.get("name", Path(src).stem)))
    except InputError as e:
        raise e.with_source(src) from None
