"""Files at the edge: JSON instances and solutions (docs/PROBLEM.md), TSPLIB ``.tsp`` tasks.

Readers turn bytes into a raw dict, then into validated types; every failure is one
:class:`~mrta_opt.core.errors.InputError` that names the file, the field and the value. Writers are
atomic: a temporary file in the same folder, then :func:`os.replace`, so an interrupted write
leaves the previous file whole.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mrta_opt.core.errors import InputError
from mrta_opt.core.instance import Instance
from mrta_opt.core.result import Result
from mrta_opt.core.solution import Solution

__all__ = [
    "atomic_write_bytes",
    "atomic_write_text",
    "check_output_path",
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

_INSTANCE_KEYS = ("name", "robots", "tasks", "max_tasks_per_robot", "return_to_start",
                  "objective", "makespan_weight", "travel_costs")


def _umask() -> int:
    """The process's umask, read without changing it where the platform allows."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    # elsewhere the only way to read it is to set it; put it straight back
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _write_target(path: str | os.PathLike[str]) -> Path:
    """The file a write to ``path`` lands in: a symlink's target, not the link itself."""
    p = Path(path)
    return Path(os.path.realpath(p)) if p.is_symlink() else p


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and ``os.replace``.

    The file gets the permissions ``open()`` would give it: an existing file keeps its mode, and
    a new one gets ``0o666`` less the umask. A bare :func:`tempfile.mkstemp` file is ``0o600``,
    and that mode survived the rename. An output that is a symlink is written through to its
    target, and the link stays.

    Raises
    ------
    InputError
        When ``path`` cannot be written (a folder, no permission, no such parent): an output
        path is an argument like any other, so it gets the one-line error, not a traceback.
    """
    _check_path(path, "output")
    shown = str(path)
    path = _write_target(path)
    try:
        mode = path.stat().st_mode & 0o7777 if path.is_file() else 0o666 & ~_umask()
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as e:
        raise InputError("output", f"{shown!r} cannot be written ({e.strerror})") from None
    try:
        with os.fdopen(fd, "wb") as f:
            os.fchmod(f.fileno(), mode)
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as e:
        Path(tmp).unlink(missing_ok=True)
        raise InputError("output", f"{shown!r} cannot be written ({e.strerror})") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def check_output_path(path: str | os.PathLike[str],
                      inputs: Sequence[str | os.PathLike[str] | None] = (),
                      field: str = "output", *, create_folders: bool = True) -> None:
    """Check, before a long run, that a result can be written to ``path``.

    Parameters
    ----------
    path
        The output file. A symlink is judged by its target, which is what gets written.
    inputs
        Files the run reads (``None`` entries are skipped); the output may not be one of them.
    field
        The name the error gives the path (``"output"``, ``"write_model"``).
    create_folders
        Whether the writer creates missing folders (:func:`atomic_write_bytes` does; HiGHS'
        model writer does not, so a missing folder is an error then).

    Raises
    ------
    InputError
        When ``path`` is a folder, is one of ``inputs``, is a read-only file, or lies in a
        folder this process cannot write to (or below a plain file).
    """
    _check_path(path, field)
    shown = str(path)
    target = _write_target(path)
    if target.is_dir():
        raise InputError(field, f"{shown!r} is a folder; expected a file name")
    for src in inputs:
        if src is not None and _same_file(target, Path(src)):
            raise InputError(field, f"{shown!r} is the input file {str(src)!r}; writing it would "
                                    "replace the input")
    if target.exists() and not os.access(target, os.W_OK):
        raise InputError(field, f"{shown!r} cannot be written (it is read-only)")
    folder = target.parent
    if not create_folders and not folder.is_dir():
        raise InputError(field, f"{shown!r} cannot be written (no folder {str(folder)!r})")
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent  # the writer creates missing folders below this one
    if not folder.is_dir():
        raise InputError(field, f"{shown!r} cannot be written ({str(folder)!r} is a file, not a "
                                "folder)")
    try:
        # the one sure test of a folder's permissions (ACLs, read-only mounts, root or not)
        fd, probe = tempfile.mkstemp(prefix=".mrta-opt-probe.", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        raise InputError(field, f"{shown!r} cannot be written ({e.strerror})") from None


def _same_file(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:  # one of them does not exist (yet)
        return os.path.realpath(a) == os.path.realpath(b)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write UTF-8 ``text`` atomically (see :func:`atomic_write_bytes`)."""
    atomic_write_bytes(path, text.encode("utf-8"))


def _reject_constant(name: str) -> float:
    # json.loads accepts NaN and Infinity by default; they are not JSON and not coordinates
    raise ValueError(f"non-standard number {name}")


def _check_path(path: Any, field: str = "file") -> None:
    if not isinstance(path, str | os.PathLike):
        raise InputError(field, f"is {path!r:.60}; expected a file path")


def _read_text(path: str | os.PathLike[str]) -> tuple[str, str]:
    """A file's UTF-8 text and its name; a missing, unreadable, empty or non-UTF-8 file is an
    InputError naming it (a folder named x.tsp and no permission included)."""
    _check_path(path)
    src = str(path)
    try:
        data = Path(path).read_bytes()
    except OSError as e:
        raise InputError("file", f"cannot be read ({e.strerror})", src) from None
    if not data.strip():
        raise InputError("file", "is empty", src)
    try:
        return data.decode("utf-8"), src
    except UnicodeDecodeError as e:
        raise InputError("file", f"is not UTF-8 (byte {data[e.start]:#04x} at {e.start})",
                         src) from None


def read_json(path: str | os.PathLike[str]) -> Any:
    """Read a strict JSON file (UTF-8, no NaN/Infinity); errors name the file."""
    text, src = _read_text(path)
    try:
        return json.loads(text, parse_constant=_reject_constant)
    except ValueError as e:
        raise InputError("file", f"is not valid JSON ({e})", src) from None
    except RecursionError:
        raise InputError("file", _TOO_DEEP, src) from None


#: Instances and solutions nest three deep; JSON far deeper than that is no file of ours, and
#: Python's reader (and every recursive walk after it) would end in a RecursionError.
_TOO_DEEP = "nests arrays or objects too deeply to be read (an instance or solution nests 3 deep)"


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
        if isinstance(raw["tasks"], int) and not isinstance(raw["tasks"], bool):
            n_t = raw["tasks"]  # a count, beside a travel_costs matrix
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
            objective=raw.get("objective", "sum"),
            makespan_weight=raw.get("makespan_weight", 1.0),
            travel_costs=raw.get("travel_costs"),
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
        "robots": instance.robots.tolist() if instance.has_coordinates else instance.n_robots,
        "tasks": instance.tasks.tolist() if instance.has_coordinates else instance.n_tasks,
        "max_tasks_per_robot": instance.max_tasks_per_robot,
        "return_to_start": instance.return_to_start,
    }
    # the default objective is not written, so the files of sum instances stay as they were
    if instance.objective != "sum":
        out["objective"] = instance.objective
    if instance.objective == "sum+makespan":
        out["makespan_weight"] = instance.makespan_weight
    # euclidean is not written either, so today's files round-trip byte for byte
    if isinstance(instance.travel_costs, np.ndarray):
        out["travel_costs"] = {"matrix": instance.travel_costs.tolist()}
    elif not instance.is_euclidean:
        out["travel_costs"] = {"metric": instance.metric}
    for key, val in instance.attributes.items():
        out[key] = val.tolist()
    out.update(instance.extra)
    return out


def read_instance(path: str | os.PathLike[str]) -> Instance:
    """Read an instance file: JSON per docs/PROBLEM.md, or TSPLIB for a ``.tsp``, ``.atsp`` or
    ``.vrp`` suffix."""
    if str(path).lower().endswith((".tsp", ".atsp", ".vrp")):
        return read_tsplib(path)
    raw = read_json(path)
    try:
        return instance_from_dict(raw, str(path))
    except RecursionError:  # parsed, but too deep for a repr in a message or a later walk
        raise InputError("file", _TOO_DEEP, str(path)) from None


def write_instance(instance: Instance, path: str | os.PathLike[str]) -> None:
    """Write an instance as JSON, atomically."""
    if not isinstance(instance, Instance):
        raise InputError("instance", f"is a {type(instance).__name__}; expected an Instance")
    write_json(path, instance_to_dict(instance))


def solution_from_dict(raw: Any, instance: Instance | None = None,
                       source: str | None = None) -> Solution:
    """Validate a raw solution dict into a :class:`Solution`.

    With ``instance``, also checks the route count and that every index is a known task used
    once (the cap and completeness are left to :func:`~mrta_opt.core.solution.evaluate`, which
    reports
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
    raw = read_json(path)
    try:
        return solution_from_dict(raw, instance, str(path))
    except RecursionError:
        raise InputError("file", _TOO_DEEP, str(path)) from None


def write_solution(result: Result, instance: Instance, path: str | os.PathLike[str]) -> None:
    """Write a result's solution as a solution file, atomically.

    Raises
    ------
    InputError
        When the result carries no solution (``no_solution``, ``infeasible``): nothing is
        written and an existing file is kept.
    """
    if not isinstance(result, Result):
        raise InputError("result", f"is a {type(result).__name__}; expected a Result")
    if not isinstance(instance, Instance):
        raise InputError("instance", f"is a {type(instance).__name__}; expected an Instance")
    if result.solution is None:
        # a file of "routes": null is no solution file: read_solution and evaluate reject it
        raise InputError("result", f"has status {result.status.value} and no routes; there is "
                                   "no solution to write")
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


#: EDGE_WEIGHT_TYPEs read as the metric of that name on the coordinates (core/travel.py)
_TSPLIB_METRICS = {"EUC_2D": "euc_2d", "CEIL_2D": "ceil_2d", "ATT": "att", "GEO": "geo"}
#: EDGE_WEIGHT_FORMATs of an EXPLICIT matrix, and which entries [i][j] each lists, row by row
_TSPLIB_FORMATS = ("FULL_MATRIX", "UPPER_ROW", "LOWER_ROW", "UPPER_DIAG_ROW", "LOWER_DIAG_ROW")


def _tsplib_parts(text: str, src: str) -> tuple[dict[str, str], dict[str, list[list[str]]]]:
    """Split a TSPLIB file into its ``KEY : value`` lines and its sections' rows of words.

    A line that starts with a letter is a keyword, a ``..._SECTION`` or ``EOF``; any other
    line is data of the section it follows.
    """
    header: dict[str, str] = {}
    sections: dict[str, list[list[str]]] = {}
    current: list[list[str]] | None = None
    for number, line in enumerate(text.splitlines(), start=1):
        words = line.split()
        if not words:
            continue
        if not (words[0][0].isalpha() or words[0][0] == "_"):
            if current is None:
                raise InputError("file", f"line {number} has data outside any section: "
                                         f"{line.strip()!r:.40}", src)
            current.append(words)
            continue
        key, _, value = line.partition(":")
        key = key.strip().upper()
        if key == "EOF":
            break
        if key.endswith("_SECTION"):
            if key in sections:
                raise InputError(key, f"appears twice (line {number})", src)
            current = sections[key] = []
            if value.strip():  # a section whose first row shares its line
                current.append(value.split())
            continue
        current = None
        header[key] = value.strip()
    return header, sections


def _check_node_ids(rows: list[list[str]], section: str, src: str) -> None:
    """Refuse a section whose node ids repeat."""
    seen: dict[str, int] = {}
    for k, words in enumerate(rows):
        if words[0] in seen:
            raise InputError(section, f"node id {words[0]} is repeated (rows {seen[words[0]] + 1}"
                                      f" and {k + 1})", src)
        seen[words[0]] = k


def _tsplib_points(rows: list[list[str]], section: str, src: str) -> np.ndarray:
    _check_node_ids(rows, section, src)
    for k, words in enumerate(rows):
        if len(words) != 3:
            raise InputError(section, f"row {k + 1} is {' '.join(words)!r:.40}; expected 'id x y' "
                                      "(2-D coordinates)", src)
    try:
        return np.array([[float(w[1]), float(w[2])] for w in rows], dtype=np.float64).reshape(
            len(rows), 2)
    except ValueError:
        raise InputError(section, "has non-numeric coordinates", src) from None


def _tsplib_matrix(words: list[str], fmt: str, n: int, src: str) -> np.ndarray:
    """The ``n x n`` matrix of an EDGE_WEIGHT_SECTION in format ``fmt``."""
    try:
        values = np.array([float(w) for w in words], dtype=np.float64)
    except ValueError:
        raise InputError("EDGE_WEIGHT_SECTION", "has a non-numeric entry", src) from None
    if fmt == "FULL_MATRIX":
        rows, cols = np.indices((n, n)).reshape(2, -1)
    else:
        upper, diag = fmt.startswith("UPPER"), "DIAG" in fmt
        pairs = [(i, j) for i in range(n) for j in range(n)
                 if (j > i if upper else j < i) or (diag and i == j)]
        rows = np.array([p[0] for p in pairs], dtype=np.intp)
        cols = np.array([p[1] for p in pairs], dtype=np.intp)
    if len(values) != len(rows):
        raise InputError("EDGE_WEIGHT_SECTION", f"has {len(values)} numbers; {fmt} for DIMENSION "
                                                f"{n} has {len(rows)}", src)
    m = np.zeros((n, n))
    m[rows, cols] = values
    if fmt != "FULL_MATRIX":
        m[cols, rows] = values
    # the diagonal means nothing in TSPLIB, and the published ATSP files fill it with a large
    # number (br17: 9999; ftv*: 100000000); a node to itself costs nothing here
    np.fill_diagonal(m, 0.0)
    return m


def read_tsplib(
    path: str | os.PathLike[str],
    robots: Any = None,
    *,
    n_robots: int = 1,
    max_tasks_per_robot: int | None = None,
    return_to_start: bool = False,
) -> Instance:
    """Read a TSPLIB file (``.tsp``, ``.atsp``, ``.vrp``) as an instance, its travel costs
    honoured (docs/PROBLEM.md, "TSPLIB files").

    ``EDGE_WEIGHT_TYPE`` ``EUC_2D``, ``CEIL_2D``, ``ATT`` and ``GEO`` become that metric on the
    NODE_COORD_SECTION (TSPLIB's rounded distances, so its published optima are this toolkit's
    costs); ``EXPLICIT`` becomes a ``travel_costs`` matrix from the EDGE_WEIGHT_SECTION in one
    of :data:`_TSPLIB_FORMATS`, coordinates (NODE_COORD or DISPLAY_DATA) kept for plots when
    given. Any other type or format, and repeated node ids, are refused naming the field.

    Parameters
    ----------
    path
        The file.
    robots
        Robot start positions (not with EXPLICIT); by default ``n_robots`` robots all start at
        the depot (a ``.vrp`` file's first DEPOT_SECTION node) or else the first node, which is
        then not a task.
    n_robots
        How many robots start at that node when ``robots`` is not given.
    max_tasks_per_robot, return_to_start
        As in :class:`Instance`.
    """
    text, src = _read_text(path)
    header, sections = _tsplib_parts(text, src)
    dim: int | None = None
    if "DIMENSION" in header:
        try:
            dim = int(header["DIMENSION"])
        except ValueError:
            raise InputError("DIMENSION", f"is {header['DIMENSION']!r}; expected a whole number",
                             src) from None
    kind = header.get("EDGE_WEIGHT_TYPE")
    if kind is None:
        raise InputError("EDGE_WEIGHT_TYPE", "is missing; expected one of "
                                             f"{[*_TSPLIB_METRICS, 'EXPLICIT']}", src)
    kind = kind.upper()
    pts: np.ndarray | None = None
    matrix: np.ndarray | None = None
    if kind in _TSPLIB_METRICS:
        if "NODE_COORD_SECTION" not in sections:
            raise InputError("NODE_COORD_SECTION", "is missing", src)
        pts = _tsplib_points(sections["NODE_COORD_SECTION"], "NODE_COORD_SECTION", src)
        n = len(pts)
    elif kind == "EXPLICIT":
        fmt = header.get("EDGE_WEIGHT_FORMAT", "").upper()
        if fmt not in _TSPLIB_FORMATS:
            raise InputError("EDGE_WEIGHT_FORMAT", f"is {fmt or None!r}; expected one of "
                                                   f"{list(_TSPLIB_FORMATS)} with EXPLICIT", src)
        if dim is None:
            raise InputError("DIMENSION", "is missing; EXPLICIT weights need it", src)
        if "EDGE_WEIGHT_SECTION" not in sections:
            raise InputError("EDGE_WEIGHT_SECTION", "is missing", src)
        matrix = _tsplib_matrix([w for row in sections["EDGE_WEIGHT_SECTION"] for w in row],
                                fmt, dim, src)
        n = dim
        for section in ("NODE_COORD_SECTION", "DISPLAY_DATA_SECTION"):
            if section in sections:  # coordinates for plots only
                pts = _tsplib_points(sections[section], section, src)
                break
        if robots is not None:
            raise InputError("robots", "cannot be placed in an EXPLICIT matrix; the robots start "
                                       "at the depot or the first node", src)
    else:
        # MAN_2D, EUC_3D, XRAY1, SPECIAL...: each prices a leg its own way, not implemented
        raise InputError("EDGE_WEIGHT_TYPE", f"is {kind!r}; expected one of "
                                             f"{[*_TSPLIB_METRICS, 'EXPLICIT']}", src)
    if dim is not None and dim != n:
        raise InputError("DIMENSION", f"is {dim} but NODE_COORD_SECTION has {n} nodes", src)
    if pts is not None and len(pts) != n:
        raise InputError("DISPLAY_DATA_SECTION", f"has {len(pts)} nodes; expected {n}", src)
    depot = 0
    if sections.get("DEPOT_SECTION"):
        try:
            depot = int(sections["DEPOT_SECTION"][0][0]) - 1
        except ValueError:
            raise InputError("DEPOT_SECTION", "is not a node number", src) from None
        if not 0 <= depot < n:
            raise InputError("DEPOT_SECTION", f"is node {depot + 1}; expected 1..{n}", src)
    name = header.get("NAME", "").strip() or Path(src).stem
    robots_arr: Any
    tasks_arr: Any
    try:
        if robots is None:
            if n == 0:
                raise InputError("NODE_COORD_SECTION", "is empty")
            others = [k for k in range(n) if k != depot]
            order = [depot] * n_robots + others
            costs: Any = _TSPLIB_METRICS.get(kind)
            if matrix is not None:
                costs = matrix[np.ix_(order, order)]
            if pts is None:
                return Instance(n_robots, n - 1, max_tasks_per_robot=max_tasks_per_robot,
                                return_to_start=return_to_start, name=name, travel_costs=costs)
            robots_arr, tasks_arr = pts[[depot] * n_robots], pts[others]
        else:
            robots_arr, tasks_arr, costs = robots, pts, _TSPLIB_METRICS[kind]
        return Instance(robots_arr, tasks_arr, max_tasks_per_robot=max_tasks_per_robot,
                        return_to_start=return_to_start, name=name, travel_costs=costs)
    except InputError as e:
        raise e.with_source(src) from None
