"""``python -m mrta_opt.experiments.layouts``: does clustering keep the quality on real geography?

The paper's Table 1 instances are uniform boxes. Here the tasks are the cities of a country
(the public national TSP sets, ``benchmarks/data/*.tsp``): ``round(N / 21)`` cities drawn at
random by the placement seed become robot starts (so ``N_t / N_a`` is 20), the other cities
are the tasks; routes are open, the cap is the default ``ceil(1.5 N_t / N_a)``, and legs are
straight lines between the coordinates (not TSPLIB's rounded ``EUC_2D``: the question is the
geography, and straight lines keep the uniform controls' costs comparable; every method and
the bound would take ``euc_2d`` too).

Each instance is solved by the paper's ``clustered-ga`` (k-means), ``clustered-ga`` with the
alternative decomposition where the installed version has a ``decomposition`` option,
``clustered-ls``, ``ortools``, and bounded by :func:`mrta_opt.lower_bound` (a proven lower
bound, the ``certified-bound`` row). The runs go through the harness of
:mod:`mrta_opt.experiments.compare` on instance files (its cache and resume, its watch on hung
units, the independent check of every solution), cached in ``--work``; this module writes
``results/layouts/``: ``layouts.csv`` (one row per instance and method), ``layouts.md`` (the
table and a verdict generated from the numbers) and ``fig_layouts.png`` (cost / bound per
method).

The variant methods are registered in this process, and the harness's worker is forked from
it (Linux, macOS): on a platform without ``fork`` their rows would be failure rows.
"""

from __future__ import annotations

import argparse
import io
import subprocess
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from mrta_opt.blocks.exact import lower_bound
from mrta_opt.core import interrupt
from mrta_opt.core.budget import Budget
from mrta_opt.core.errors import InputError
from mrta_opt.core.generate import uniform
from mrta_opt.core.instance import Instance
from mrta_opt.core.io import atomic_write_bytes, atomic_write_text, write_instance
from mrta_opt.core.options import Options
from mrta_opt.core.result import Result
from mrta_opt.core.solution import Solution
from mrta_opt.core.status import Status
from mrta_opt.experiments.arguments import parse_ints, parse_method_seconds
from mrta_opt.experiments.compare import RunInterrupted
from mrta_opt.experiments.compare import run as run_harness
from mrta_opt.experiments.config import RunConfig
from mrta_opt.experiments.provenance import machine
from mrta_opt.experiments.tsp_sets import DATA, TASKS_PER_ROBOT, layout_instance
from mrta_opt.methods.registry import available_methods, get_spec, register
from mrta_opt.methods.spec import MethodSpec

__all__ = ["BOUND", "DEFAULT_LAYOUTS", "Layout", "layout_instance", "layout_table", "main",
           "parse_layouts", "run", "summary", "verdict"]

#: The default run: three 700-1,000-city countries, three placements each, and Japan once.
DEFAULT_LAYOUTS = "uy734,zi929,lu980,ja9847:0"
#: The name of the certified lower bound's rows.
BOUND = "certified-bound"
#: The alternative decompositions run beside the paper's k-means, when installed.
DEFAULT_DECOMPOSITIONS = ("robots",)
#: Seconds for ``ortools`` and the bound: up to 2,000 cities, and above.
LIMITS_SMALL = {"ortools": 30.0, BOUND: 60.0}
LIMITS_LARGE = {"ortools": 60.0, BOUND: 120.0}
SMALL_CITIES = 2000
#: The claim of the paper's verdict: clustered-ga within this of the best known solution (the
#: rule of the harness's claims table, mrta_opt.experiments.report).
CLAIM_REL = 0.02
#: Issue 15's target for the alternative decomposition: within this factor of clustered-ls.
TARGET_RATIO = 1.25


@dataclass(frozen=True)
class Layout:
    """One national TSP set and the placement seeds its robots are drawn with.

    Attributes
    ----------
    name
        The row label (``uy734``), the file's stem.
    path
        The ``.tsp`` file.
    seeds
        Placement seeds: each draws the robots' cities anew, one instance per seed.
    """

    name: str
    path: Path
    seeds: tuple[int, ...]


def parse_layouts(text: str, seeds: Sequence[int] = (0, 1, 2),
                  data: Path = DATA) -> list[Layout]:
    """``NAME[:S/S/...]`` items, comma-separated: a set of ``data`` by its stem, or a path.

    Raises
    ------
    InputError
        Naming ``layouts`` when an item names no file or its seeds are not whole numbers.
    """
    out = []
    for item in (x.strip() for x in text.split(",")):
        if not item:
            continue
        name, _, own = item.partition(":")
        path = Path(name) if name.endswith(".tsp") else data / f"{name}.tsp"
        if not path.is_file():
            have = sorted(p.stem for p in data.glob("*.tsp")) if data.is_dir() else []
            raise InputError("layouts", f"has {name!r}; expected a .tsp file or one of {have} "
                                        f"(in {data})")
        try:
            s = tuple(int(x) for x in own.split("/")) if own else tuple(seeds)
        except ValueError:
            raise InputError("layouts", f"has {item!r}; expected NAME or NAME:S/S (whole-number "
                                        "seeds)") from None
        if not s or any(v < 0 for v in s):
            raise InputError("layouts", f"has {item!r}; expected seeds >= 0")
        out.append(Layout(path.stem, path, s))
    if not out:
        raise InputError("layouts", f"is {text!r}; expected at least one NAME")
    return out


# ---------------------------------------------------------------- the methods of the run

def _bound_run(instance: Instance, budget: Budget, options: Options,
               warm_start: Solution | None) -> Result:
    """The certified bound as a harness row: no routes, a proven lower bound."""
    lb = lower_bound(instance, time_limit=budget.time_limit)
    return Result(BOUND, Status.NO_SOLUTION, None, lower_bound=float(lb))


def _with_options(base: str, preset: Mapping[str, Any]) -> MethodSpec:
    """``base`` with some options fixed, under the name ``base[key=value,...]``."""
    spec = get_spec(base)

    def run_preset(instance: Instance, budget: Budget, options: Options,
                   warm_start: Solution | None) -> Result:
        opts = spec.parse_options({**options.given(), **preset})
        return spec.run(instance, budget, opts, warm_start)

    label = ",".join(f"{k}={v}" for k, v in preset.items())
    return replace(spec, name=f"{base}[{label}]", run=run_preset)


def has_decomposition(method: str = "clustered-ga") -> bool:
    """Whether the installed ``method`` has a ``decomposition`` option."""
    return any(f.name == "decomposition" for f in fields(get_spec(method).options))


def methods(decompositions: Sequence[str] = DEFAULT_DECOMPOSITIONS) -> tuple[str, ...]:
    """The run's methods, registering the variants and the bound in this process; the variants
    only where ``clustered-ga`` has a ``decomposition`` option (each name checked: a bad one is
    refused here, before any unit runs)."""
    register(MethodSpec(BOUND, _bound_run, takes_warm_start=False, default_time_limit=60.0,
                        summary="mrta_opt.lower_bound: a proven lower bound, no routes"))
    names = ["clustered-ga"]
    if has_decomposition():
        for dec in decompositions:
            get_spec("clustered-ga").parse_options({"decomposition": dec})
            names.append(register(_with_options("clustered-ga", {"decomposition": dec})).name)
    names += [m for m in ("clustered-ls", "ortools") if m in available_methods()]
    return (*names, BOUND)


def variant(decomposition: str) -> str:
    """The row name of ``clustered-ga`` with ``decomposition``."""
    return f"clustered-ga[decomposition={decomposition}]"


# ---------------------------------------------------------------- running

def run(layouts: Sequence[Layout], out: str | Path | None = "results/layouts",
        work: str | Path = "results/.cache/layouts", *,
        time_limits: Mapping[str, float] | None = None,
        decompositions: Sequence[str] = DEFAULT_DECOMPOSITIONS, controls: bool = True,
        progress: bool = True,
        command: str = "python -m mrta_opt.experiments.layouts") -> pd.DataFrame:
    """Solve every layout and placement with every method; write the results to ``out``.

    Parameters
    ----------
    layouts
        The sets and their placement seeds (:func:`parse_layouts`).
    out
        Folder of ``layouts.csv``, ``layouts.md`` and ``fig_layouts.png``; ``None`` writes
        nothing there.
    work
        The harness's folder: the instance files and its cache (a rerun resumes).
    time_limits
        Seconds by method, over :data:`LIMITS_SMALL` / :data:`LIMITS_LARGE` (by city count);
        ``clustered-ga`` and ``clustered-ls`` stop by themselves unless given one.
    decompositions
        The alternative decompositions of ``clustered-ga`` run beside k-means.
    controls
        Also solve a uniform instance of each layout instance's size (``uniform(N_t, N_a,
        placement seed)``, default cap, open routes) with the clustered-ga variants and
        ``clustered-ls``: the same comparison without the geography.
    progress
        The harness's progress bar on stderr.
    command
        What the report says made it.

    Raises
    ------
    RunInterrupted
        On a stop request; finished units stay in the cache.
    """
    names = methods(decompositions)
    # the controls: no bound, no ortools; they compare the decompositions with clustered-ls
    # where the geography is gone
    control_names = tuple(m for m in names if m.startswith("clustered-"))
    work = Path(work)
    (work / "instances").mkdir(parents=True, exist_ok=True)
    # one harness run per group: its time limits are per method, not per instance
    groups: dict[tuple[str, bool], list[tuple[Layout, int, Path]]] = {}
    for lay in layouts:
        for seed in lay.seeds:
            inst = layout_instance(lay.path, seed)
            small = inst.n_tasks + inst.n_robots <= SMALL_CITIES
            todo = [("layout", inst)]
            if controls:
                todo.append(("uniform", uniform(inst.n_tasks, inst.n_robots, seed,
                                                name=f"uniform-as-{inst.name}")))
            for scenario, i in todo:
                f = work / "instances" / f"{i.name}.json"
                write_instance(i, f)
                groups.setdefault((scenario, small), []).append((lay, seed, f))
    frames = []
    # the real layouts first, and the small instances before the large
    for (scenario, small), members in sorted(groups.items(),
                                             key=lambda g: (g[0][0], not g[0][1])):
        limits = {**(LIMITS_SMALL if small else LIMITS_LARGE), **(time_limits or {})}
        ms = names if scenario == "layout" else control_names
        cfg = RunConfig(instances=tuple(str(f) for _, _, f in members), seeds=(0,),
                        methods=ms, time_limits={m: v for m, v in limits.items() if m in ms},
                        # one unit at a time, as the committed study ran: its large layouts'
                        # ortools runs are heavy in memory, and its table reports times
                        hang_grace_s=600.0, workers=1)
        df = run_harness(cfg, out=work, progress=progress, report=False)
        df["scenario"] = scenario
        df["layout"] = df["instance"].map({f.name: lay.name for lay, _, f in members})
        df["placement_seed"] = df["instance"].map({f.name: s for _, s, f in members})
        where = f"up to {SMALL_CITIES} cities" if small else f"above {SMALL_CITIES} cities"
        df["limits"] = (", ".join(f"{m} {v:g} s" for m, v in cfg.time_limits.items())
                        + f" ({where})")
        frames.append(df)
    table = layout_table(pd.concat(frames, ignore_index=True))
    if out is not None:
        ran = [d for d in decompositions if variant(d) in names]
        write(table, Path(out), command=command, decompositions=ran,
              asked=tuple(decompositions))
    return table


#: What identifies one instance in the table.
KEYS = ["scenario", "layout", "placement_seed"]


def layout_table(df: pd.DataFrame) -> pd.DataFrame:
    """One row per (scenario, layout, placement, method) with the cost over the certified bound
    (real layouts) and over ``clustered-ls``'s cost; the bound's own row holds the bound."""
    keep = [*KEYS, "n_tasks", "n_robots", "method", "status", "checked", "cost", "lower_bound",
            "runtime_s", "time_limit_s", "limits", "error"]
    d = df[[c for c in keep if c in df]].copy()
    for c in ("cost", "lower_bound", "runtime_s"):
        d[c] = pd.to_numeric(d[c], errors="coerce") if c in d else float("nan")
    bounds = d[d["method"] == BOUND].set_index(KEYS)["lower_bound"]
    ls = d[d["method"] == "clustered-ls"].set_index(KEYS)["cost"]
    idx = pd.MultiIndex.from_frame(d[KEYS])
    d["bound"] = bounds.reindex(idx).to_numpy()
    d["ratio_to_bound"] = d["cost"] / d["bound"]
    d["ratio_to_clustered_ls"] = d["cost"] / ls.reindex(idx).to_numpy()
    best = d.groupby(KEYS)["cost"].transform("min")
    d["gap_to_best_known"] = d["cost"] / best - 1
    return d.drop(columns=["lower_bound"]).reset_index(drop=True)


def summary(table: pd.DataFrame) -> pd.DataFrame:
    """Mean and worst over placements, by layout, scenario and method, of the ratios; mean
    runtime."""
    d = table[table["method"] != BOUND]
    order = list(dict.fromkeys(d["method"]))
    g = d.groupby(["layout", "scenario", "method"], sort=False).agg(
        n_tasks=("n_tasks", "first"), n_robots=("n_robots", "first"),
        placements=("placement_seed", "nunique"), solved=("cost", "count"),
        mean_ratio_to_bound=("ratio_to_bound", "mean"),
        worst_ratio_to_bound=("ratio_to_bound", "max"),
        mean_ratio_to_clustered_ls=("ratio_to_clustered_ls", "mean"),
        worst_ratio_to_clustered_ls=("ratio_to_clustered_ls", "max"),
        mean_runtime_s=("runtime_s", "mean")).reset_index()
    g["method"] = pd.Categorical(g["method"], order, ordered=True)
    # the layouts from the smallest
    by_size = d.groupby("layout")["n_tasks"].max().sort_values(kind="stable")
    g["layout"] = pd.Categorical(g["layout"], list(by_size.index), ordered=True)
    g = g.sort_values(["layout", "scenario", "method"])
    return g.astype({"layout": str, "method": str}).reset_index(drop=True)


def verdict(table: pd.DataFrame, decompositions: Sequence[str],
            asked: Sequence[str] = ()) -> str:
    """The verdict paragraph, from the numbers and stated rules only."""
    d = table[table["method"] != BOUND]

    def of(method: str, col: str, scenario: str = "layout") -> pd.Series:
        sel = (d["method"] == method) & (d["scenario"] == scenario)
        return pd.to_numeric(d.loc[sel, col], errors="coerce").dropna()

    out: list[str] = []
    km_lb, km_ls = of("clustered-ga", "ratio_to_bound"), of("clustered-ga",
                                                             "ratio_to_clustered_ls")
    km_best = of("clustered-ga", "gap_to_best_known")
    if not km_lb.empty:
        holds = float(km_best.mean()) <= CLAIM_REL
        out.append(
            f"On {len(km_lb)} real-layout instances the paper's clustered-ga (k-means) costs "
            f"{km_lb.mean():.3f}x the certified bound on average (worst {km_lb.max():.3f}x) and "
            f"{km_ls.mean():.3f}x what clustered-ls finds (range {km_ls.min():.3f}-"
            f"{km_ls.max():.3f}x); it is {100 * km_best.mean():.1f}% above the best solution any "
            f"method found. By the harness's rule (within {100 * CLAIM_REL:g}% of the best known) "
            "the paper's claim that clustering maintains the quality "
            + ("holds on these layouts." if holds else "does not hold on these layouts."))
    km_u = of("clustered-ga", "ratio_to_clustered_ls", "uniform")
    if not km_u.empty and not km_ls.empty:
        out.append(
            f"On uniform instances of the same sizes (same N_t, N_a and cap) it is "
            f"{km_u.mean():.3f}x clustered-ls (range {km_u.min():.3f}-{km_u.max():.3f}x): the "
            f"real geography {'adds' if km_ls.mean() > km_u.mean() else 'removes'} "
            f"{100 * abs(km_ls.mean() - km_u.mean()):.1f} points of the ratio.")
    for dec in decompositions:
        alt_ls, alt_lb = of(variant(dec), "ratio_to_clustered_ls"), of(variant(dec),
                                                                        "ratio_to_bound")
        if alt_ls.empty:
            continue
        met = int((alt_ls <= TARGET_RATIO).sum())
        text = (f"With decomposition={dec} clustered-ga costs {alt_lb.mean():.3f}x the bound "
                f"and {alt_ls.mean():.3f}x clustered-ls on average (range {alt_ls.min():.3f}-"
                f"{alt_ls.max():.3f}x), against {km_ls.mean():.3f}x with k-means; issue 15's "
                f"target of {TARGET_RATIO:g}x clustered-ls is "
                + ("met on every instance" if met == len(alt_ls) else
                   f"met on {met} of {len(alt_ls)} instances"))
        alt_u = of(variant(dec), "cost", "uniform")
        km_uc = of("clustered-ga", "cost", "uniform")
        if not alt_u.empty and len(alt_u) == len(km_uc):
            r = alt_u.to_numpy() / km_uc.to_numpy()
            text += (f"; on the uniform instances its cost is {r.mean():.3f}x k-means' on "
                     f"average ({r.min():.3f}-{r.max():.3f}x), "
                     + ("no worse than k-means on every one." if r.max() <= 1 + 1e-9 else
                        f"worse than k-means on {int((r > 1 + 1e-9).sum())} of {len(r)}."))
        else:
            text += "."
        out.append(text)
    missing = [dec for dec in asked if dec not in decompositions]
    if missing:
        out.append(f"Not run: decomposition {', '.join(missing)} (the installed clustered-ga "
                   "has no `decomposition` option).")
    for m in ("clustered-ls", "ortools"):
        to_bound = of(m, "ratio_to_bound")
        if not to_bound.empty:
            out.append(f"{m} costs {to_bound.mean():.3f}x the bound on average (worst "
                       f"{to_bound.max():.3f}x).")
    failed = d[d["cost"].isna()]
    if not failed.empty:
        out.append("No solution: " + ", ".join(
            f"{r.method} on {r.scenario} {r.layout} placement {r.placement_seed} ({r.status})"
            for r in failed.itertuples()) + ".")
    below = d[d["ratio_to_bound"] < 1 - 1e-6]
    out.append("No checked cost is below its bound." if below.empty else
               f"WARNING: {len(below)} costs below the bound (a wrong bound).")
    out.append("Part of every ratio to the bound is the bound's own distance from the optimum, "
               "which no method can close; the ratio to clustered-ls compares methods.")
    return " ".join(out)


def revision() -> str:
    """``git describe --always --dirty`` of the source checkout, or ``""`` outside one."""
    try:
        got = subprocess.run(["git", "describe", "--always", "--dirty"], cwd=DATA.parents[1],
                             capture_output=True, text=True, timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return ""
    return got.stdout.strip() if got.returncode == 0 else ""


def write(table: pd.DataFrame, out: Path, *, command: str, decompositions: Sequence[str],
          asked: Sequence[str] = ()) -> None:
    """``layouts.csv``, ``layouts.md`` and ``fig_layouts.png`` in ``out``, each atomically."""
    from mrta_opt.experiments.report import markdown_table

    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "layouts.csv", table.to_csv(index=False))
    where = machine()
    stamp = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    s = summary(table)
    _figure(s, out / "fig_layouts.png", f"{command}; {where}")
    limits = sorted(set(table.loc[table["scenario"] == "layout", "limits"].dropna()))
    md = [
        "# Real layouts: the national TSP sets",
        "",
        f"Made by `{command}`"
        + (f" at commit {rev}" if (rev := revision()) else "")
        + f" on {stamp}, {where} (a shared machine: times are indicative).",
        "",
        "Tasks are a country's cities (benchmarks/data/, sources in benchmarks/README.md); "
        f"round(N / {TASKS_PER_ROBOT + 1}) cities drawn by the placement seed are the robots' "
        "starts, the rest are tasks; open routes, default cap ceil(1.5 N_t / N_a), straight-"
        "line legs. Scenario `uniform`: the same N_t, N_a and cap drawn uniformly in a box "
        "(`mrta_opt.uniform`, the placement seed), solved by the clustered methods only. Every "
        "cost passed the independent check (`mrta_opt.evaluate`); `bound` is "
        f"`mrta_opt.lower_bound` (proven; the `{BOUND}` rows hold it and no routes). Methods "
        "seeded 0; clustered-ga and clustered-ls stop by themselves; time limits: "
        + "; ".join(limits) + ".",
        "",
        "## Verdict",
        "",
        verdict(table, decompositions, asked),
        "",
        "## Mean over placements, by layout, scenario and method",
        "",
        markdown_table(s, ".3f"),
        "![cost over the certified bound and over clustered-ls](fig_layouts.png)",
        "",
        f"Figure: left, cost / certified bound per method on the real layouts; right, cost / "
        f"clustered-ls's cost, real layout beside the uniform instance of the same size (bars: "
        f"mean over placements, lines: to the worst). Made by `{command}` on {where}.",
        "",
        "## Every instance",
        "",
        markdown_table(table.drop(columns=[c for c in ("limits", "error", "time_limit_s")
                                if c in table]), ".3f"),
    ]
    atomic_write_text(out / "layouts.md", "\n".join(md))


def _bars(ax: Any, groups: list[str], series: list[tuple[str, pd.DataFrame, Any, bool]],
          col: str, worst: str) -> None:
    """Bars of ``col`` by layout, one per series ``(label, rows, colour, hatched)``, each with
    a line up to ``worst``."""
    width = 0.8 / max(1, len(series))
    for k, (label, g, colour, hatched) in enumerate(series):
        g = g.set_index("layout").reindex(groups)
        x = np.arange(len(groups)) + (k - (len(series) - 1) / 2) * width
        mean = g[col].to_numpy(dtype=float)
        ax.bar(x, mean, width, label=label, color=colour, alpha=0.45 if hatched else 1.0,
               hatch="//" if hatched else None, edgecolor=colour)
        ax.vlines(x, mean, g[worst].to_numpy(dtype=float), color="0.2", lw=1)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.legend(fontsize=6, ncol=1)


def _figure(s: pd.DataFrame, path: Path, caption: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = list(dict.fromkeys(s["layout"]))
    real = s[s["scenario"] == "layout"]
    sizes = real.groupby("layout", sort=False)[["n_tasks", "n_robots"]].first().reindex(groups)
    labels = [f"{lay}\n{n:.0f} tasks / {a:.0f} robots" for lay, n, a in sizes.itertuples()]
    fig, (left, right) = plt.subplots(1, 2, figsize=(max(9.0, 2.6 * len(groups) + 3), 4.8))
    ms = list(dict.fromkeys(real["method"]))
    colour = {m: plt.get_cmap("tab10")(k % 10) for k, m in enumerate(ms)}
    _bars(left, groups, [(m, real[real["method"] == m], colour[m], False) for m in ms],
          "mean_ratio_to_bound", "worst_ratio_to_bound")
    left.set_ylabel("cost / certified lower bound")
    left.set_title("Real layouts: cost over the certified bound", fontsize=9)
    ga = [m for m in ms if m.startswith("clustered-ga")]
    series = [(f"{m} ({sc})", s[(s["method"] == m) & (s["scenario"] == sc)], colour[m],
               sc == "uniform")
              for m in ga for sc in ("layout", "uniform")
              if ((s["method"] == m) & (s["scenario"] == sc)).any()]
    _bars(right, groups, series, "mean_ratio_to_clustered_ls", "worst_ratio_to_clustered_ls")
    right.set_ylabel("cost / clustered-ls cost")
    right.set_title("clustered-ga over clustered-ls: real layout, and uniform of the same size "
                    "(hatched)", fontsize=9)
    for ax in (left, right):
        ax.set_xticks(np.arange(len(groups)), labels, fontsize=7)
        ax.set_ylim(0.9, max(ax.get_ylim()[1], 1.1))
    fig.text(0.01, 0.005, f"made by {caption}", fontsize=6, color="0.4")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


# ---------------------------------------------------------------- command line

def build_parser() -> argparse.ArgumentParser:
    """The parser of ``python -m mrta_opt.experiments.layouts``."""
    from mrta_opt.core.commandline import Parser

    p = Parser(prog="python -m mrta_opt.experiments.layouts",
               description=(__doc__ or "").splitlines()[0])
    p.add_argument("--layouts", default=DEFAULT_LAYOUTS,
                   help="NAME[:S/S],... sets of benchmarks/data by stem, or .tsp paths, with "
                        f"their placement seeds (default {DEFAULT_LAYOUTS})")
    p.add_argument("--seeds", type=parse_ints, default=(0, 1, 2),
                   help="placement seeds of a layout that names none (default 0,1,2)")
    p.add_argument("--time-limits", type=parse_method_seconds, default=None, metavar="METHOD=S,...",
                   help=f"seconds by method (default: ortools/{BOUND} "
                        f"{LIMITS_SMALL['ortools']:g}/{LIMITS_SMALL[BOUND]:g} s up to "
                        f"{SMALL_CITIES} cities, {LIMITS_LARGE['ortools']:g}/"
                        f"{LIMITS_LARGE[BOUND]:g} s above)")
    p.add_argument("--decompositions", default=",".join(DEFAULT_DECOMPOSITIONS),
                   help="clustered-ga's alternative decompositions run beside k-means, comma-"
                        f"separated ('none' to skip; default {','.join(DEFAULT_DECOMPOSITIONS)})")
    p.add_argument("--no-controls", action="store_true",
                   help="skip the uniform instances of the same sizes")
    p.add_argument("--out", default="results/layouts")
    p.add_argument("--work", default="results/.cache/layouts",
                   help="the harness's cache and instance files (a rerun resumes)")
    p.add_argument("--no-progress", action="store_true")
    return p


def main(argv: Sequence[str] | None = None,
         say: Callable[[str], None] = print) -> int:
    """Run the experiment; the exit status (2 bad input, 130 interrupted)."""
    a = build_parser().parse_args(argv)
    t0 = time.perf_counter()
    try:
        layouts = parse_layouts(a.layouts, a.seeds)
        decs = [] if a.decompositions.strip().lower() == "none" else [
            x.strip() for x in a.decompositions.split(",") if x.strip()]
        command = " ".join(["python -m mrta_opt.experiments.layouts",
                            *(sys.argv[1:] if argv is None else argv)])
        with interrupt.handling():
            table = run(layouts, a.out, a.work, time_limits=a.time_limits, decompositions=decs,
                        controls=not a.no_controls,
                        progress=not a.no_progress, command=command)
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except (RunInterrupted, KeyboardInterrupt) as e:
        if argv is None:
            interrupt.settle()
        print(e if isinstance(e, RunInterrupted) else "interrupted; rerun to resume",
              file=sys.stderr)
        return 130
    n_bad = int(table[table["method"] != BOUND]["cost"].isna().sum())
    say(f"{len(table)} rows in {time.perf_counter() - t0:.0f} s; {n_bad} without a solution; "
        f"{a.out}/layouts.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
