"""``python -m mrta_opt.experiments.allocation --out DIR``: the MRTA allocation methods against
certified bounds (issue 27's report section "MRTA allocation methods").

On the paper's Table 1 cases, each seed (and on the real layouts asked for, ``--layouts
uy734,lu980``: a national TSP set's cities with robots drawn among them by the seed, as
:mod:`mrta_opt.experiments.layouts` builds them), the auctions ``ssi``, ``psi``, ``cbba`` (on each
communication graph asked for, complete and ring by default) and ``hungarian`` as published,
beside the references ``clustered-ls`` and ``ortools`` under a time limit, and the best proven
lower bound: the larger of :func:`~mrta_opt.blocks.exact.lower_bound` (the certified bound at
any size) and the bound of ``milp`` warm-started from the best route set found, time-limited
(as the compare harness reads its bounds; on a real layout the certified bound alone, as the
layouts experiment does, since a MILP of 700-1,000 tasks finds no better bound in seconds).
Each row's certified gap is
``(cost - bound) / bound``; every cost is the independent check's (:func:`mrta_opt.solve` runs
it on every result). CBBA's rows also carry its consensus rounds and messages.

Writes ``allocation.csv`` (one row per case, seed and method), ``allocation.md`` (the section:
the mean gap and time per case and method, CBBA's rounds and messages, the bound's source)
and ``allocation_gap.png`` (gap against size per method), all at the end: an interrupted run
writes nothing. Bad input: one line naming the option, exit 2, nothing written.

The default run (cases 1-5, seeds 0 and 1, references 3 s, milp 8 s, bound 5 s) took 198 s on
the shared 2-core machine (benchmarks/runs/allocation/); each real layout adds about 15-20 s a
seed.
"""

from __future__ import annotations

import math
import os
import platform
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from mrta_opt.blocks.auction.graphs import GraphName
from mrta_opt.blocks.exact import lower_bound
from mrta_opt.core import interrupt
from mrta_opt.core.commandline import EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_OK, Parser
from mrta_opt.core.errors import InputError
from mrta_opt.core.generate import PAPER_CASES, paper_case
from mrta_opt.core.instance import OBJECTIVES, Instance
from mrta_opt.core.options import Checked, option
from mrta_opt.core.result import Result
from mrta_opt.core.solution import Solution
from mrta_opt.core.validate import Anything, Choice, Interval, Names
from mrta_opt.experiments.tsp_sets import layout_instance, layout_path
from mrta_opt.methods.registry import available_methods, solve

__all__ = ["AUCTIONS", "AllocationConfig", "main", "markdown", "plot_gaps", "run",
           "section_table"]

#: What the section says of the rows of a real layout.
LAYOUT_NOTE = " (on a layout, over placements of the robots; its bound the certified one)"
#: The allocation rules of issue 27, run as published.
AUCTIONS = ("ssi", "psi", "cbba", "hungarian")


def _whole_tuple(low: int, allowed: Sequence[int] | None = None,
                 nonempty: bool = True) -> Anything:
    def ok(v: Any) -> bool:
        return (isinstance(v, tuple) and (len(v) > 0 or not nonempty)
                and all(isinstance(x, int) and not isinstance(x, bool) and x >= low
                        and (allowed is None or x in allowed) for x in v))

    what = (f"a {'non-empty ' if nonempty else ''}list of "
            f"{'cases from ' + str(list(allowed)) if allowed else 'seeds >= 0'}")
    return Anything(what, ok)


def _graphs(v: Any) -> bool:
    if not isinstance(v, tuple) or not v:
        return False
    try:
        for g in v:
            GraphName().check("graphs", g)
    except InputError:
        return False
    return True


def _layouts(v: Any) -> bool:
    return isinstance(v, tuple) and all(isinstance(x, str) and layout_path(x).is_file()
                                        for x in v)


@dataclass(frozen=True)
class AllocationConfig(Checked):
    """What one run measures; checked when made."""

    cases: tuple[int, ...] = option((1, 2, 3, 4, 5),
                                    _whole_tuple(1, sorted(PAPER_CASES), nonempty=False),
                                    "Table 1 cases (none: the layouts alone)")
    seeds: tuple[int, ...] = option((0, 1), _whole_tuple(0), "instance (and method) seeds")
    objective: str = option("sum", Choice(OBJECTIVES), "the objective every instance states")
    layouts: tuple[str, ...] = option((), Anything(
        "a list of national TSP sets of benchmarks/data (uy734, zi929, lu980, ...)", _layouts),
        "real layouts run beside the cases, each seed a placement of the robots")
    graphs: tuple[str, ...] = option(("complete", "ring"), Anything(
        "a non-empty list of 'complete', 'ring', 'line' or 'random:P'", _graphs),
        "CBBA's communication graphs, one row each")
    references: tuple[str, ...] = option(("clustered-ls", "ortools"),
                                         Names(("clustered-ls", "clustered-ga", "ortools")),
                                         "the toolkit's methods beside the auctions")
    reference_time_limit: float = option(3.0, Interval(0, open_low=True),
                                         "seconds per reference run")
    milp_time_limit: float = option(8.0, Interval(0), "seconds of the warm-started milp "
                                                      "(0: the certified bound alone)")
    bound_time_limit: float = option(5.0, Interval(0, open_low=True),
                                     "seconds of the certified bound")

    def check_together(self) -> None:
        if not self.cases and not self.layouts:
            raise InputError("cases", "is empty and no layouts are given; expected either")
        missing = [m for m in (*AUCTIONS, *self.references) if m not in available_methods()]
        if missing:
            raise InputError("references", f"needs {missing}, which are not installed")


def _label(method: str, graph: str | None) -> str:
    return method if graph is None or graph == "complete" else f"{method}[graph={graph}]"


def _row(inst: Instance, place: str, seed: int, label: str, res: Result) -> dict[str, Any]:
    info = res.info
    return {"place": place, "n_tasks": inst.n_tasks, "n_robots": inst.n_robots, "seed": seed,
            "objective": inst.objective, "method": label, "status": res.status.value,
            "cost": res.cost, "time_s": res.runtime_s,
            "cbba_rounds": info.get("consensus_rounds"), "cbba_messages": info.get("messages"),
            "cbba_round_bound": info.get("round_bound"), "converged": info.get("converged")}


def _runs(cfg: AllocationConfig) -> list[tuple[str, str, dict[str, Any], float | None]]:
    """(label, method, options, time limit) per row of one instance, in running order."""
    out: list[tuple[str, str, dict[str, Any], float | None]] = []
    for m in AUCTIONS:
        if m == "cbba":
            out += [(_label(m, g), m, {"graph": g}, None) for g in cfg.graphs]
        else:
            out.append((m, m, {}, None))
    out += [(m, m, {}, cfg.reference_time_limit) for m in cfg.references]
    return out


def _warm_up(references: Sequence[str]) -> None:
    """Load (or on a fresh checkout, compile) every method's kernels once, so that no row's
    time is a compilation's (clustered-ls compiles for about 40 s on its first run)."""
    from mrta_opt.core.generate import uniform

    small = uniform(12, 3, 0)
    for m in AUCTIONS:
        solve(small, m)
    for m in references:
        solve(small, m, time_limit=0.5)


def _instances(cfg: AllocationConfig) -> Iterator[tuple[str, int, Instance, bool]]:
    """(place, seed, instance, whether a milp bound is sought) in running order."""
    for case in cfg.cases:
        for seed in cfg.seeds:
            yield f"case {case}", seed, paper_case(case, seed, objective=cfg.objective), True
    if cfg.layouts:
        for name in cfg.layouts:
            for seed in cfg.seeds:
                inst = layout_instance(layout_path(name), seed)
                yield name, seed, inst.with_(objective=cfg.objective), False


def run(cfg: AllocationConfig, progress: bool = True) -> pd.DataFrame:
    """Every row of the run (method rows, then one ``bound`` row per instance), as a table."""
    _warm_up(cfg.references)
    rows: list[dict[str, Any]] = []
    for place, seed, inst, with_milp in _instances(cfg):
        here: list[dict[str, Any]] = []
        best: tuple[float, Solution] | None = None
        for label, method, options, limit in _runs(cfg):
            if interrupt.requested():
                raise KeyboardInterrupt
            res = solve(inst, method, seed=seed, time_limit=limit, **options)
            here.append(_row(inst, place, seed, label, res))
            if res.solution is not None and res.cost is not None and (
                    best is None or res.cost < best[0]):
                best = (res.cost, res.solution)
        t = time.perf_counter()
        lb, source = float(lower_bound(inst, time_limit=cfg.bound_time_limit)), "bound"
        if with_milp and cfg.milp_time_limit > 0:
            rm = solve(inst, "milp", seed=seed, time_limit=cfg.milp_time_limit,
                       warm_start=None if best is None else best[1])
            if rm.lower_bound is not None and rm.lower_bound > lb:
                lb, source = float(rm.lower_bound), "milp"
        for r in here:
            r["bound"] = lb
            r["gap"] = (r["cost"] - lb) / lb if lb > 0 and r["cost"] is not None else math.nan
        rows += here
        rows.append({"place": place, "n_tasks": inst.n_tasks, "n_robots": inst.n_robots,
                     "seed": seed, "objective": inst.objective, "method": "bound",
                     "status": source, "cost": lb, "time_s": time.perf_counter() - t,
                     "bound": lb, "gap": 0.0})
        if progress:
            gaps = ", ".join(f"{r['method']} {100 * r['gap']:.1f}%" for r in here)
            print(f"{place} seed {seed}: bound {lb:.1f} ({source}); {gaps}",
                  file=sys.stderr, flush=True)
    df = pd.DataFrame(rows)
    below = df[df["gap"] < -1e-6]
    if not below.empty:  # every cost passed the check: a cost below a bound is a wrong bound
        raise RuntimeError(f"costs below a proven bound:\n{below}")
    return df


def markdown(df: pd.DataFrame, cfg: AllocationConfig, wall_s: float,
             command: str = "python -m mrta_opt.experiments.allocation") -> str:
    """The report section: mean gap and time per case and method over the seeds."""
    where = f" and the real layouts {', '.join(cfg.layouts)}" if cfg.layouts else ""
    cases = f"Table 1 cases {', '.join(map(str, cfg.cases))}" if cfg.cases else "No Table 1 case"
    lines = ["## MRTA allocation methods", "",
             f"{cases}{where}, seeds "
             f"{', '.join(map(str, cfg.seeds))}, objective `{cfg.objective}`, the default cap "
             f"(docs/PROBLEM.md), open routes. Gap: `(cost - bound) / bound` against the best "
             f"proven bound of the instance (the certified bound, {cfg.bound_time_limit:g} s, or "
             f"`milp` warm-started from the best routes, {cfg.milp_time_limit:g} s); the "
             f"references ran {cfg.reference_time_limit:g} s; the auctions stop by "
             "themselves. Time: the method's own seconds. Mean over the seeds"
             f"{LAYOUT_NOTE if where else ''}.", "",
             *section_table(df)]
    src = df[df["method"] == "bound"]["status"].value_counts().to_dict()
    lines += ["", f"Bound rows: the mean bound; its source per instance: {src}. "
              f"Command: `{command}` ({wall_s:.0f} s on "
              f"{_machine()}).", ""]
    return "\n".join(lines)


def section_table(df: pd.DataFrame) -> list[str]:
    """The section's table, one line per place and method (in the rows' order): the mean gap
    in per cent, the mean time, CBBA's mean rounds and messages; a ``bound`` row gives the
    mean bound beside its name. ``df`` has this module's columns (:func:`run`)."""
    order = [*dict.fromkeys(df["method"])]
    lines = ["| instance | N_t x N_a | method | gap % | time s | CBBA rounds | CBBA messages |",
             "|---|---|---|---|---|---|---|"]
    for place, part in df.groupby("place", sort=False):
        size = f"{int(part['n_tasks'].iloc[0])} x {int(part['n_robots'].iloc[0])}"
        for m in order:
            r = part[part["method"] == m]
            if r.empty:
                continue
            rounds = r["cbba_rounds"].dropna() if "cbba_rounds" in r else pd.Series()
            msgs = r["cbba_messages"].dropna() if "cbba_messages" in r else pd.Series()
            mean_gap = r["gap"].mean()
            gap = "" if m == "bound" or pd.isna(mean_gap) else f"{100 * mean_gap:.2f}"
            cost = f"{r['cost'].mean():.1f}" if m == "bound" else ""
            lines.append(f"| {place} | {size} | {m}{' ' + cost if cost else ''} | {gap} | "
                         f"{r['time_s'].mean():.3f} | "
                         f"{f'{rounds.mean():.1f}' if len(rounds) else ''} | "
                         f"{f'{msgs.mean():,.0f}' if len(msgs) else ''} |")
    return lines


def _machine() -> str:
    return (f"{platform.machine()}, {os.cpu_count()} cores, Python "
            f"{platform.python_version()}")


def plot_gaps(df: pd.DataFrame, ax: Any = None) -> Any:
    """Mean gap against instance size, one line per method; returns the axes."""
    import matplotlib.pyplot as plt

    d = df[df["method"] != "bound"]
    places = [*dict.fromkeys(d["place"])]
    mean = d.groupby(["place", "method"], sort=False)["gap"].mean().unstack("method")
    mean = mean.reindex(places)
    first = d.groupby("place", sort=False).first()
    sizes = {p: f"{int(first.loc[p, 'n_tasks'])}x{int(first.loc[p, 'n_robots'])}"
             for p in places}
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4.5))
    for m in [*dict.fromkeys(d["method"])]:
        if m in mean:
            ax.plot(range(len(places)), 100 * mean[m].to_numpy(), marker="o", label=m)
    ax.set_xticks(range(len(places)), [f"{p}\n{sizes[p]}" for p in places])
    ax.set_ylabel("certified gap to the best bound, %")
    ax.set_xlabel("instance (tasks x robots)")
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_ylim(bottom=0.0)  # a gap is never negative
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    ax.set_title("MRTA allocation methods: gap against size")
    return ax


def _save_gaps(df: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    plot_gaps(df, ax)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _ints(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise InputError("list", f"is {text!r}; expected whole numbers separated by commas"
                         ) from None


def _names(text: str) -> tuple[str, ...]:
    return tuple(x.strip() for x in text.split(",") if x.strip())


def build_parser() -> Parser:
    """The parser of ``python -m mrta_opt.experiments.allocation``."""
    p = Parser(prog="python -m mrta_opt.experiments.allocation",
               description=__doc__.splitlines()[0])
    p.add_argument("--out", default="results", help="output folder (default results/)")
    p.add_argument("--cases", default=None, help="e.g. 1,2,3 (default 1-5)")
    p.add_argument("--seeds", default=None, help="e.g. 0,1 (default 0,1)")
    p.add_argument("--objective", default=None, help="sum (default), makespan or sum+makespan")
    p.add_argument("--layouts", default=None,
                   help="real layouts beside the cases, e.g. uy734,lu980 (default none)")
    p.add_argument("--graphs", default=None, help="CBBA's graphs (default complete,ring)")
    p.add_argument("--references", default=None,
                   help="clustered-ls, clustered-ga, ortools (default clustered-ls,ortools)")
    p.add_argument("--reference-time-limit", type=float, default=None)
    p.add_argument("--milp-time-limit", type=float, default=None)
    p.add_argument("--bound-time-limit", type=float, default=None)
    p.add_argument("--no-progress", action="store_true")
    return p


def config_from_args(a: Any) -> AllocationConfig:
    """The checked configuration of parsed arguments."""
    kw: dict[str, Any] = {}
    for name, parse in (("cases", _ints), ("seeds", _ints), ("layouts", _names),
                        ("graphs", _names),
                        ("references", _names)):
        text = getattr(a, name)
        if text is not None:
            try:
                kw[name] = parse(text)
            except InputError:
                raise InputError(name, f"is {text!r}; expected a list separated by commas"
                                 ) from None
    for name in ("objective", "reference_time_limit", "milp_time_limit", "bound_time_limit"):
        if getattr(a, name) is not None:
            kw[name] = getattr(a, name)
    return AllocationConfig(**kw)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the experiment; returns the exit status."""
    a = build_parser().parse_args(argv)
    try:
        cfg = config_from_args(a)
        out = Path(a.out)
        if out.exists() and not out.is_dir():
            raise InputError("out", f"is {a.out!r}, a file; expected a folder")
        t0 = time.perf_counter()
        with interrupt.handling():
            df = run(cfg, progress=not a.no_progress)
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted; nothing written", file=sys.stderr)
        return EXIT_INTERRUPTED
    wall = time.perf_counter() - t0
    out.mkdir(parents=True, exist_ok=True)
    df.to_csv(out / "allocation.csv", index=False)
    args = list(sys.argv[1:] if argv is None else argv)
    command = " ".join(["python -m mrta_opt.experiments.allocation", *args])
    (out / "allocation.md").write_text(markdown(df, cfg, wall, command))
    _save_gaps(df, out / "allocation_gap.png")
    print(f"{len(df)} rows in {wall:.0f} s; allocation.md, allocation.csv, allocation_gap.png "
          f"in {out}/")
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
