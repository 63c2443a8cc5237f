"""``python -m mrta_opt calibrate-ga``: fit the GA's stopping polynomial (the paper's fitted
termination rule) and write it to ``mrta_opt/models/ga_termination.json``, the file the GA reads.

The rule itself, and how the GA reads it, is :mod:`mrta_opt.blocks.ga.termination`.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from mrta_opt.blocks.ga.clustered import GAParams, solve_route
from mrta_opt.blocks.ga.termination import DEFAULT_MODEL, MaxIterations
from mrta_opt.core.errors import InputError

__all__ = ["calibrate", "main"]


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
    from mrta_opt.core.commandline import Parser

    p = Parser(prog="python -m mrta_opt calibrate-ga",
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
    from mrta_opt.core.io import check_output_path, write_json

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
