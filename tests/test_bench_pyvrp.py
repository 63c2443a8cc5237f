"""benchmarks/bench_pyvrp.py's PyVRP model is the same problem: PyVRP's own distance for its
routes equals mrta_opt.evaluate's cost of them (up to the integer scaling), open and closed, and
the cap binds; and the script's summary and scale. The tests that run PyVRP are skipped when it
is not installed (it is only the ``bench`` extra); the others need only the script."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from mrta_opt import uniform
from mrta_opt.core.solution import Solution, evaluate

needs_pyvrp = pytest.mark.skipif(importlib.util.find_spec("pyvrp") is None,
                                 reason="PyVRP is only the bench extra")

_PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_pyvrp.py"


def _bench():
    spec = importlib.util.spec_from_file_location("bench_pyvrp", _PATH)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("bench_pyvrp", mod)
    spec.loader.exec_module(mod)
    return mod


@needs_pyvrp
@pytest.mark.parametrize("closed", [False, True])
def test_pyvrp_routes_priced_alike(closed: bool) -> None:
    import pyvrp
    from pyvrp.stop import MaxIterations

    bench = _bench()

    inst = uniform(30, 3, 1, return_to_start=closed, max_tasks_per_robot=11)
    scale = 1000.0
    res = pyvrp.solve(bench.pyvrp_model(inst, scale), stop=MaxIterations(300), seed=0,
                      display=False)
    assert res.best.is_feasible()
    routes = bench.pyvrp_routes(inst, res.best)
    ev = evaluate(inst, Solution(routes))
    assert ev.feasible
    assert max(len(r) for r in routes) <= 11
    # each leg rounded to 1/scale: at most half a unit per leg apart
    legs = inst.n_tasks + (inst.n_robots if closed else 0)
    assert abs(res.best.distance() / scale - ev.cost) <= 0.5 * legs / scale


@needs_pyvrp
def test_open_route_ends_free() -> None:
    """One robot, one task: the open route costs the single leg out (the end depot is free)."""
    import pyvrp
    from pyvrp.stop import MaxIterations

    bench = _bench()

    from mrta_opt.core.instance import Instance

    inst = Instance([[0.0, 0.0]], [[3.0, 4.0]])
    res = pyvrp.solve(bench.pyvrp_model(inst), stop=MaxIterations(10), seed=0, display=False)
    assert bench.pyvrp_routes(inst, res.best) == [[0]]
    assert res.best.distance() == 5000


def test_the_summary_counts_runs_ahead_tied_and_behind(tmp_path: Path) -> None:
    """--summarize reads the table rows of saved outputs (any other line is skipped) and
    counts, per size, layout kind and budget, the ratios below, at and above 1."""
    out = tmp_path / "run.md"
    out.write_text(
        "# header line\n| size | layout | seed | budget_s | a | b | ratio | t | t |\n"
        "| 200 | uniform (200/10) | 0 | 1 | 99.0 | 100.0 | 0.9900 | 1.0 | 1.0 |\n"
        "| 200 | uniform (200/10) | 1 | 1 | 100.0 | 100.0 | 1.0000 | 1.0 | 1.0 |\n"
        "| 200 | qa194 (185/9) | 0 | 1 | 101.0 | 100.0 | 1.0100 | 1.0 | 1.0 |\n")
    lines = _bench().summarize([str(out)]).splitlines()
    assert lines[2] == "| 200 | real | 1 | 1 | 0 | 0 | 1 | 1.0100 | - | 1.0100 | behind |"
    assert lines[3].startswith("| 200 | uniform | 1 | 2 | 1 | 1 | 0 | 0.9950 | ")
    assert lines[3].endswith(" | 1.0000 | level |")  # two runs: a wide interval


def test_summarize_gives_the_interval_and_the_verdict_and_groups_as_asked(
        tmp_path: Path) -> None:
    """The 95% interval of the geometric mean ratio is Student's t on the log ratios; the
    verdict is ahead / behind only when the interval excludes 1; an infeasible PyVRP row is
    left out; --by pools the layouts."""
    from scipy.stats import t as student

    ratios = [0.990, 0.992, 0.991, 0.989]
    rows = "".join(f"| 1000 | uniform (1000/50) | {i} | 60 | 1 | 1 | {r:.4f} | 60 | 60 |\n"
                   for i, r in enumerate(ratios))
    rows += "| 1000 | lu980 (933/47) | 0 | 60 | 1 | 1 | 1.0100 | 60 | 60 |\n"
    rows += "| 1000 | lu980 (933/47) | 1 | 60 | 1 | 1.0 (infeasible) | 0.5000 | 60 | 60 |\n"
    out = tmp_path / "run.md"
    out.write_text(rows)
    logs = np.log(ratios)
    half = student.ppf(0.975, 3) * logs.std(ddof=1) / 2.0
    lo, hi = np.exp(logs.mean() - half), np.exp(logs.mean() + half)
    lines = _bench().summarize([str(out)]).splitlines()
    assert lines[2] == "| 1000 | real | 60 | 1 | 0 | 0 | 1 | 1.0100 | - | 1.0100 | behind |"
    assert lines[3] == (f"| 1000 | uniform | 60 | 4 | 4 | 0 | 0 | {np.exp(logs.mean()):.4f} | "
                        f"{lo:.4f}-{hi:.4f} | 0.9920 | ahead |")
    pooled = _bench().summarize([str(out)], by=("size", "budget")).splitlines()
    assert pooled[0].startswith("| size | budget_s | runs |")
    assert pooled[2].startswith("| 1000 | 60 | 5 | 4 | 0 | 1 | ")
    assert pooled[2].endswith(" | 1.0100 | level |")
    with pytest.raises(ValueError, match="by is"):
        _bench().summarize([str(out)], by=("seed",))


def test_per_instance_counts_the_runs_of_one_instance_once(tmp_path: Path) -> None:
    """With per_instance, repeated runs of one (size, layout, seed, budget) are one sample,
    their geometric mean ratio; other instances stay apart."""
    out = tmp_path / "run.md"
    out.write_text(
        "| 1000 | uniform (1000/50) | 0 | 60 | 1 | 1 | 1.0040 | 60 | 60 |\n"
        "| 1000 | uniform (1000/50) | 0 | 60 | 1 | 1 | 1.0000 | 60 | 60 |\n"
        "| 1000 | uniform (1000/50) | 1 | 60 | 1 | 1 | 0.9980 | 60 | 60 |\n"
        "| 1000 | uniform (1000/50) | 1 | 10 | 1 | 1 | 0.9900 | 10 | 10 |\n")
    by_run = _bench().summarize([str(out)]).splitlines()
    assert by_run[0].startswith("| size | layout | budget_s | runs |")
    assert by_run[3].startswith("| 1000 | uniform | 60 | 3 | 1 | 1 | 1 | ")
    lines = _bench().summarize([str(out)], per_instance=True).splitlines()
    assert lines[0].startswith("| size | layout | budget_s | instances |")
    assert lines[2].startswith("| 1000 | uniform | 10 | 1 | 1 | 0 | 0 | 0.9900 | - |")
    seed0 = float(np.exp(np.log([1.004, 1.0]).mean()))
    assert lines[3].startswith(f"| 1000 | uniform | 60 | 2 | 1 | 0 | 1 | "
                               f"{np.exp((np.log(seed0) + np.log(0.998)) / 2):.4f} | ")
    assert lines[3].endswith(f" | {seed0:.4f} | level |")


def test_the_default_scale_is_1000_unless_the_extent_would_pass_max_units() -> None:
    """Instances of the usual size keep 1000; a wide one (a country's coordinates) gets the
    scale that puts its extent at MAX_UNITS integer units."""
    from mrta_opt import Instance

    bench = _bench()
    assert bench.auto_scale(uniform(50, 3, seed=0)) == 1000.0
    wide = Instance([[0.0, 0.0]], [[100_000.0, 0.0], [0.0, 50_000.0]])
    assert wide.extent * bench.auto_scale(wide) == pytest.approx(bench.MAX_UNITS)
