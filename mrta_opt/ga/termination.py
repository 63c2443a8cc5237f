"""When a GA stops: small stopping criteria, and the paper's fitted polynomial rule.

A criterion is a frozen (hence picklable, reusable) callable ``criterion(state) -> bool`` over a
:class:`StopState`, true when the run should stop, in the manner of PyVRP's ``pyvrp.stop``.

The paper (section 3.3) ran its GA for several task counts, noted the iteration after which the
cost no longer changed, fitted a polynomial to those points and stopped later runs by it.
``python -m mrta_opt calibrate-ga`` (:func:`main`) repeats that calibration and writes the
coefficients, with the data they were fitted on, to ``models/ga_termination.json``;
:func:`default_rule` loads that file.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError

__all__ = [
    "DEFAULT_MODEL",
    "MaxIterations",
    "MaxRuntime",
    "MultipleCriteria",
    "NoImprovement",
    "Pace",
    "PolynomialIterations",
    "StopState",
    "TargetCost",
    "calibrate",
    "default_rule",
    "fired",
    "load_rule",
    "main",
    "safe_steps",
]

#: Where ``calibrate-ga`` writes, and the pipeline reads, the fitted rule.
DEFAULT_MODEL = Path(__file__).resolve().parents[2] / "models" / "ga_termination.json"

#: Used only when no calibration file exists: conservative (more iterations than the fitted rule).
_FALLBACK_COEFFICIENTS = (0.05, 8.0, 100.0)


@dataclass(frozen=True)
class StopState:
    """What a criterion may look at after each generation.

    Attributes
    ----------
    iteration
        Generations completed.
    nfe
        Fitness evaluations so far.
    best_cost
        Best cost found so far.
    elapsed_s
        Seconds since the run started.
    since_improvement
        Generations since the best cost last decreased.
    n_tasks
        Tasks in the chromosome (the polynomial's argument).
    """

    iteration: int
    nfe: int
    best_cost: float
    elapsed_s: float
    since_improvement: int
    n_tasks: int


Criterion = Callable[[StopState], bool]

#: Generations between checks for criteria that cannot say when they will fire (wall clock).
CHECK_EVERY = 8


def fired(criterion: Criterion, state: StopState) -> str:
    """The class name of the (first member) criterion that says stop, or ``""``."""
    if isinstance(criterion, MultipleCriteria):
        for c in criterion.criteria:
            name = fired(c, state)
            if name:
                return name
        return ""
    return type(criterion).__name__ if criterion(state) else ""


def safe_steps(criterion: Criterion, state: StopState) -> int:
    """How many more generations certainly run before ``criterion`` can fire (at least 1).

    A criterion may define ``steps(state)``; the GA then runs that many generations in one
    compiled call and checks again, which stops at exactly the same generation as checking after
    every one. Criteria without it are checked after every generation.
    """
    fn = getattr(criterion, "steps", None)
    return max(1, int(fn(state))) if fn is not None else 1


class Pace:
    """How many generations the next compiled call may run, so that it lasts about ``budget_s``.

    A GA reads the stop flag (:mod:`mrta_opt.interrupt`) and the clock between compiled calls
    only; capping each call keeps a Ctrl-C answered within a fraction of a second, whatever the
    population or the cluster size. Splitting the generations differently changes nothing in
    the run: the random stream and the population flow from one call into the next.
    """

    def __init__(self, budget_s: float = 0.05) -> None:
        self.budget_s = budget_s
        self._per_step = 0.0

    def limit(self, steps: int) -> int:
        """At most ``steps``, and no more than the budget allows at the last measured speed."""
        if self._per_step <= 0.0:
            return max(1, min(steps, CHECK_EVERY))
        return max(1, min(steps, int(self.budget_s / self._per_step)))

    def took(self, steps: int, seconds: float) -> None:
        """Record that ``steps`` generations took ``seconds``."""
        self._per_step = seconds / max(1, steps)


def _positive(value: Any, name: str, *, integer: bool) -> None:
    ok_type = (int, np.integer) if integer else (int, float, np.integer, np.floating)
    if isinstance(value, bool) or not isinstance(value, ok_type) or not value > 0:
        kind = "whole number" if integer else "number"
        raise InputError(name, f"is {value!r}; expected a positive {kind}")
    if not integer and not math.isfinite(value):
        raise InputError(name, f"is {value!r}; expected a finite number")


@dataclass(frozen=True)
class MaxIterations:
    """Stop after ``max_iterations`` generations."""

    max_iterations: int

    def __post_init__(self) -> None:
        _positive(self.max_iterations, "max_iterations", integer=True)

    def __call__(self, state: StopState) -> bool:
        return state.iteration >= self.max_iterations

    def steps(self, state: StopState) -> int:
        """Generations left."""
        return self.max_iterations - state.iteration


@dataclass(frozen=True)
class MaxRuntime:
    """Stop once ``max_runtime`` seconds have passed (results then depend on machine speed)."""

    max_runtime: float

    def __post_init__(self) -> None:
        _positive(self.max_runtime, "max_runtime", integer=False)

    def __call__(self, state: StopState) -> bool:
        return state.elapsed_s >= self.max_runtime

    def steps(self, state: StopState) -> int:
        """A few generations: the clock is read between compiled calls only."""
        return CHECK_EVERY


@dataclass(frozen=True)
class NoImprovement:
    """Stop after ``max_iterations`` generations in a row without a better best cost."""

    max_iterations: int

    def __post_init__(self) -> None:
        _positive(self.max_iterations, "max_iterations", integer=True)

    def __call__(self, state: StopState) -> bool:
        return state.since_improvement >= self.max_iterations

    def steps(self, state: StopState) -> int:
        """It cannot fire before ``max_iterations - since_improvement`` more generations."""
        return self.max_iterations - state.since_improvement


@dataclass(frozen=True)
class TargetCost:
    """Stop once the best cost is at most ``target`` (plus a relative ``1e-9`` for rounding)."""

    target: float

    def __post_init__(self) -> None:
        if not (isinstance(self.target, int | float) and math.isfinite(self.target)):
            raise InputError("target", f"is {self.target!r}; expected a finite number")

    def __call__(self, state: StopState) -> bool:
        return state.best_cost <= self.target + 1e-9 * abs(self.target)


@dataclass(frozen=True)
class PolynomialIterations:
    """The paper's rule: stop after ``ceil(p(n_tasks))`` generations, ``p`` a fitted polynomial.

    Parameters
    ----------
    coefficients
        Highest power first (as :func:`numpy.polyval`).
    min_iterations
        Floor, so a polynomial dipping low for tiny clusters still runs a little.
    max_iterations
        Ceiling, so extrapolation far beyond the calibrated task counts stays bounded.
    """

    coefficients: tuple[float, ...]
    min_iterations: int = 20
    max_iterations: int = 20_000

    def __post_init__(self) -> None:
        if not self.coefficients or not all(
            isinstance(c, int | float) and math.isfinite(c) for c in self.coefficients
        ):
            raise InputError("coefficients", f"is {self.coefficients!r}; expected finite numbers")
        _positive(self.min_iterations, "min_iterations", integer=True)
        _positive(self.max_iterations, "max_iterations", integer=True)
        if self.max_iterations < self.min_iterations:
            raise InputError("max_iterations", f"is {self.max_iterations} < min_iterations "
                             f"{self.min_iterations}")

    def iterations(self, n_tasks: int) -> int:
        """The number of generations the rule allows for ``n_tasks`` tasks."""
        v = float(np.polyval(np.asarray(self.coefficients), float(n_tasks)))
        return int(min(self.max_iterations, max(self.min_iterations, math.ceil(v))))

    def __call__(self, state: StopState) -> bool:
        return state.iteration >= self.iterations(state.n_tasks)

    def steps(self, state: StopState) -> int:
        """Generations left under the rule."""
        return self.iterations(state.n_tasks) - state.iteration


@dataclass(frozen=True)
class MultipleCriteria:
    """Stop as soon as any of ``criteria`` says so."""

    criteria: tuple[Criterion, ...]

    def __post_init__(self) -> None:
        if not self.criteria or not all(callable(c) for c in self.criteria):
            raise InputError("criteria", f"is {self.criteria!r}; expected callables")

    def __call__(self, state: StopState) -> bool:
        return any(c(state) for c in self.criteria)

    def steps(self, state: StopState) -> int:
        """The fewest steps any member allows."""
        return min(safe_steps(c, state) for c in self.criteria)


def load_rule(path: str | Path) -> PolynomialIterations:
    """Read a rule written by :func:`main`."""
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
        coef = tuple(float(c) for c in data["coefficients"])
        return PolynomialIterations(coef, int(data.get("min_iterations", 20)),
                                    int(data.get("max_iterations", 20_000)))
    except (OSError, ValueError, KeyError, TypeError, RecursionError) as exc:
        # RecursionError: JSON nested too deep for Python's reader
        raise InputError("ga_termination", f"cannot read {p}: {type(exc).__name__}: {exc}",
                         source=str(p)) from None


def default_rule() -> tuple[PolynomialIterations, str]:
    """The calibrated rule from ``models/ga_termination.json``, or a conservative fallback.

    Returns
    -------
    rule, source
        ``source`` is the file read, or ``"fallback"`` when it does not exist.
    """
    if DEFAULT_MODEL.exists():
        return load_rule(DEFAULT_MODEL), str(DEFAULT_MODEL.relative_to(DEFAULT_MODEL.parents[1]))
    return PolynomialIterations(_FALLBACK_COEFFICIENTS), "fallback"


def calibrate(
    task_counts: Sequence[int],
    seeds: Sequence[int],
    *,
    max_iterations: int = 5000,
    degree: int = 2,
    quantile: float = 0.9,
    margin: float = 1.5,
    box: float = 500.0,
    params: Any = None,
    progress: bool = False,
) -> dict[str, Any]:
    """Run the route GA per task count and seed, and fit the stopping polynomial.

    For each task count ``n`` and seed, a random single-robot instance (robot then tasks uniform
    in ``[0, box]^2``, as in docs/PROBLEM.md) is solved for ``max_iterations`` generations and the
    last generation that improved the best cost is recorded. The point fitted for ``n`` is the
    ``quantile`` of those generations over the seeds, times ``margin``: the paper fits "the
    iteration when there is no more change"; a high quantile and a margin make the rule safe for
    unseen instances (the distribution has a long tail: most runs settle early, a few improve
    late). The polynomial is fitted by non-negative least squares, so it increases with ``n`` and
    stays positive when extrapolated beyond the calibrated task counts. The default task counts
    span the cluster sizes the pipeline meets (a few to a few dozen tasks per robot).

    Returns
    -------
    dict
        The JSON content: coefficients (highest power first), degree, quantile, margin, the data
        and the GA parameters used.
    """
    from .clustered import GAParams, solve_route

    prm = params if params is not None else GAParams()
    last: dict[int, list[int]] = {}
    for n in task_counts:
        last[n] = []
        for s in seeds:
            rng = np.random.default_rng(np.random.SeedSequence([int(s), int(n)]))
            start = rng.uniform(0.0, box, size=2)
            pts = rng.uniform(0.0, box, size=(n, 2))
            res = solve_route(start, pts, rng, params=prm, stop=MaxIterations(max_iterations))
            last[n].append(int(res.last_improvement))
        if progress:
            print(f"  n={n:4d}: last improvement at {last[n]}", file=sys.stderr)
    xs = np.array(list(task_counts), dtype=np.float64)
    ys = np.array([margin * float(np.quantile(last[n], quantile)) for n in task_counts])
    deg = min(degree, len(xs) - 1)
    from scipy.optimize import nnls

    coef, _ = nnls(np.vander(xs, deg + 1), ys)
    return {
        "rule": "iterations = ceil(polyval(coefficients, n_tasks)), clipped to "
                "[min_iterations, max_iterations]",
        "coefficients": [float(c) for c in coef],
        "degree": int(deg),
        "quantile": float(quantile),
        "margin": float(margin),
        "fit": "non-negative least squares (monotone in n_tasks)",
        "min_iterations": 20,
        "max_iterations": 20_000,
        "fitted_points": {"task_counts": [int(x) for x in xs], "iterations": ys.tolist()},
        "last_improvement": {str(n): v for n, v in last.items()},
        "seeds": [int(s) for s in seeds],
        "calibration_max_iterations": int(max_iterations),
        "box": float(box),
        "params": asdict(prm),
    }


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m mrta_opt calibrate-ga``: fit the GA's stopping polynomial and write it."""
    from ..__main__ import _Parser  # the CLI's one-line error form (exit 2, no usage dump)

    p = _Parser(prog="python -m mrta_opt calibrate-ga",
                description=calibrate.__doc__.splitlines()[0] if calibrate.__doc__ else None)
    p.add_argument("--task-counts", default="4,6,8,10,12,15,20,25,30",
                   help="comma-separated task counts")
    p.add_argument("--seeds", type=int, default=20, help="seeds 0..N-1 per task count")
    p.add_argument("--max-iterations", type=int, default=5000)
    p.add_argument("--degree", type=int, default=2)
    p.add_argument("--quantile", type=float, default=0.9)
    p.add_argument("--margin", type=float, default=1.5)
    p.add_argument("-o", "--output", default=str(DEFAULT_MODEL))
    try:
        args = p.parse_args(list(argv) if argv is not None else None)
    except SystemExit as e:  # argparse's own exit (2 on errors, 0 on --help), as train-mmp does
        return int(e.code) if isinstance(e.code, int) else 2
    try:
        counts = [int(x) for x in args.task_counts.split(",") if x.strip()]
    except ValueError:
        print(f"calibrate-ga: error: --task-counts {args.task_counts!r} is not a list of whole "
              "numbers", file=sys.stderr)
        return 2
    if not counts or min(counts) < 2 or args.seeds < 1 or args.max_iterations < 1 or \
            args.degree < 0 or not args.margin > 0 or not 0 <= args.quantile <= 1:
        print("calibrate-ga: error: task counts must be >= 2; seeds, max-iterations >= 1; "
              "degree >= 0; margin > 0; quantile in [0, 1]", file=sys.stderr)
        return 2
    from ..io import check_output_path, write_json

    try:
        check_output_path(args.output)  # before the calibration, which takes minutes
    except InputError as e:
        print(f"calibrate-ga: error: {e}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    data = calibrate(counts, range(args.seeds), max_iterations=args.max_iterations,
                     degree=args.degree, quantile=args.quantile, margin=args.margin,
                     progress=True)
    data["runtime_s"] = round(time.perf_counter() - t0, 3)
    out = Path(args.output)
    write_json(out, data)  # atomic; an unwritable path is an InputError (exit 2)
    coef = ", ".join(f"{c:.6g}" for c in data["coefficients"])
    print(f"wrote {out}: coefficients [{coef}] (highest power first), "
          f"{data['runtime_s']:.1f}s")
    return 0
