"""Tables and figures from the harness's DataFrame: the paper's Tables 2-5 beside ours, the
optimality-gap and speedup tables, the claims table, and the figures (PNG), all in ``results/``.

Rows are by Table 1 case (column ``case``) or, on the user's instance files, by instance (column
``instance``); the tables group by whichever the rows have, and the paper's Tables 2-5 are left
out for the user's files (the paper has no numbers for them).

Every file is written atomically; the Markdown report names the command and the machine.
"""

from __future__ import annotations

import io
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from mrta_opt.core.io import atomic_write_bytes, atomic_write_text

if TYPE_CHECKING:
    from mrta_opt.core.instance import Instance
    from mrta_opt.experiments.config import RunConfig, UnitKey

__all__ = ["PAPER", "add_footer", "claims_table", "gap_table", "markdown_table", "paper_tables",
           "speedup_table", "speedup_verdict", "write_report"]

#: The paper's printed numbers (Tables 2-5), by case 1-5.
PAPER: dict[str, list[float]] = {
    "clustering_time_s": [0.141, 0.156, 0.156, 0.157, 0.157],
    "assigning_time_s": [0.016, 0.016, 0.016, 0.016, 0.017],
    "algorithm_time_s": [0.864, 2.219, 5.365, 12.344, 8.406],
    "total_cost": [1814.5, 2414, 3951.6, 5607, 5230.9],
    "ga_time_s": [1.812, 20.531, 87.812, 226.250, 132.078],
    "mmp_time_s": [10.122, 15.435, 34.1094, 43.1214, 53.078],
    "clustered_mmp_time_s": [0.3188, 0.4188, 0.6188, 0.8188, 0.9324],
    "mmp_profit": [348.09, 352.22, 358, 362.07, 365.87],
    "clustered_mmp_profit": [348, 352.01, 358.01, 361.07, 365.23],
}

FAILED = ("error", "hung", "crashed")
PROFIT = "average_profit_per_robot"


def _num(s: pd.Series) -> pd.Series:
    return pd.to_numeric(s, errors="coerce")


def _col(df: pd.DataFrame, name: str) -> pd.Series:
    return _num(df[name]) if name in df else pd.Series(np.nan, index=df.index)


def place_column(df: pd.DataFrame) -> str:
    """The column rows are grouped by: ``"instance"`` on the user's files, else ``"case"``."""
    return "instance" if "instance" in df else "case"


def gap_table(df: pd.DataFrame) -> pd.DataFrame:
    """Optimality gap by case (or instance) and method: mean and worst over seeds, in percent.

    ``opt_gap`` is against the best proven lower bound of the instance (certified);
    ``gap_to_best_known`` against the best solution any method found; with a published
    solution beside some file (a VRPLIB ``.sol``), ``mean_gap_to_published_pct`` against its
    cost.
    """
    d = df[(df.get("scenario", "uniform") != "fire") & ~df["status"].isin(FAILED)].copy()
    if d.empty:
        return pd.DataFrame()
    d["opt_gap_pct"] = 100 * _col(d, "opt_gap")
    d["best_known_gap_pct"] = 100 * _col(d, "gap_to_best_known")
    published = "gap_to_published" in d and d["gap_to_published"].notna().any()
    d["published_gap_pct"] = 100 * _col(d, "gap_to_published") if published else float("nan")
    d["runtime"] = _col(d, "runtime_s")
    # 'optimal' of the assignment model (eqs. 3-5) says nothing about the routing optimum
    model = d["model"] if "model" in d else pd.Series("routing", index=d.index)
    d["routing_optimal"] = (d["status"] == "optimal") & (model == "routing")
    t = d.groupby([place_column(d), "method"]).agg(
        seeds=("seed", "nunique"),
        mean_cost=("cost", "mean"),
        mean_gap_pct=("opt_gap_pct", "mean"),
        worst_gap_pct=("opt_gap_pct", "max"),
        mean_gap_to_best_known_pct=("best_known_gap_pct", "mean"),
        mean_runtime_s=("runtime", "mean"),
        proven_optimal=("routing_optimal", "sum"),
        **({"mean_gap_to_published_pct": ("published_gap_pct", "mean")} if published else {}),
    )
    return t.reset_index()


def speedup_table(df: pd.DataFrame) -> pd.DataFrame:
    """The paper's speedup experiment: the non-clustering GA run to the clustered GA's cost.

    ``mean_speedup`` and ``max_speedup`` are over the runs that reached the target only (a
    measured ratio); the capped runs (``capped``: the GA stopped by its time cap above the
    target) are apart, ``capped_speedup_at_least`` being the smallest of their ratios, a lower
    bound on each of them.
    """
    where = place_column(df)
    cg = df[df["method"] == "clustered-ga"].set_index([where, "seed"])
    ga = df[df["method"] == "ga"].set_index([where, "seed"])
    if cg.empty or ga.empty:
        return pd.DataFrame()
    j = pd.merge(cg[["runtime_s", "cost"]], ga[["runtime_s", "cost"]], left_index=True,
                 right_index=True, suffixes=("_clustered", "_ga"), how="inner")
    reached = ga["target_reached"] if "target_reached" in ga else pd.Series(np.nan, ga.index)
    j["reached"] = reached.reindex(j.index)
    ratio = _num(j["runtime_s_ga"]) / _num(j["runtime_s_clustered"])
    hit = j["reached"].astype("boolean").fillna(False).astype(bool)
    j["speedup"] = ratio.where(hit)  # a measured speedup: the GA reached the clustered cost
    j["capped_speedup"] = ratio.where(~hit)  # a lower bound: the GA was stopped above it
    t = j.reset_index().groupby(where).agg(
        seeds=("seed", "nunique"),
        clustered_time_s=("runtime_s_clustered", "mean"),
        ga_time_s=("runtime_s_ga", "mean"),
        clustered_cost=("cost_clustered", "mean"),
        ga_cost=("cost_ga", "mean"),
        reached_share=("reached", lambda s: float(np.mean(np.asarray(s, dtype=float)))),
        reached=("speedup", "count"),
        mean_speedup=("speedup", "mean"),
        max_speedup=("speedup", "max"),
        capped=("capped_speedup", "count"),
        capped_speedup_at_least=("capped_speedup", "min"),
    )
    return t.reset_index()


def paper_tables(df: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """The paper's Tables 2-5 with our measured means beside them (``paper`` / ``ours``);
    none on the user's instance files."""
    out: dict[str, pd.DataFrame] = {}
    if place_column(df) != "case":
        return out
    cases = sorted(int(c) for c in df["case"].unique())
    ok = df[~df["status"].isin(FAILED)]

    def ours(method: str, col: str) -> list[float]:
        m = ok[ok["method"] == method]
        return [float(_col(m[m["case"] == c], col).mean()) for c in cases]

    def paper(key: str) -> list[float]:
        return [PAPER[key][c - 1] for c in cases]

    def table(rows: dict[str, list[float]]) -> pd.DataFrame:
        return pd.DataFrame(rows, index=[f"case {c}" for c in cases]).T

    out["table2_clustered_ga"] = table({
        "clustering time (s), paper": paper("clustering_time_s"),
        "clustering time (s), ours": ours("clustered-ga", "time_clustering_s"),
        "assigning time (s), paper": paper("assigning_time_s"),
        "assigning time (s), ours": ours("clustered-ga", "time_assigning_s"),
        "algorithm time (s), paper": paper("algorithm_time_s"),
        "algorithm time (s), ours": ours("clustered-ga", "time_algorithm_s"),
        "total cost, paper": paper("total_cost"),
        "total cost, ours": ours("clustered-ga", "cost"),
    })
    out["table3_ga"] = table({
        "algorithm time (s), paper": paper("ga_time_s"),
        "algorithm time (s), ours": ours("ga", "runtime_s"),
        "total cost, paper": paper("total_cost"),
        "total cost, ours": ours("ga", "cost"),
    })
    if (ok["method"] == "mmp").any() or (ok["method"] == "clustered-mmp").any():
        out["table4_mmp_time"] = table({
            "non-clustering MMP time (s), paper": paper("mmp_time_s"),
            "non-clustering MMP planning time (s), ours": ours("mmp", "runtime_s"),
            "clustering MMP time (s), paper": paper("clustered_mmp_time_s"),
            "clustering MMP planning time (s), ours": ours("clustered-mmp", "runtime_s"),
            "non-clustering MMP bid evaluations, ours": ours("mmp", "bid_evaluations"),
            "clustering MMP bid evaluations, ours": ours("clustered-mmp", "bid_evaluations"),
            "non-clustering MMP mission time (s, fire model), ours": ours("mmp",
                                                                          "fire_makespan_s"),
            "clustering MMP mission time (s, fire model), ours": ours("clustered-mmp",
                                                                      "fire_makespan_s"),
        })
        out["table5_mmp_profit"] = table({
            "non-clustering MMP average profit, paper": paper("mmp_profit"),
            "non-clustering MMP average profit, ours": ours("mmp", PROFIT),
            "clustering MMP average profit, paper": paper("clustered_mmp_profit"),
            "clustering MMP average profit, ours": ours("clustered-mmp", PROFIT),
        })
    return out


def claims_table(df: pd.DataFrame) -> pd.DataFrame:
    """Each claim of the paper, its figure, ours, and a verdict by a stated rule."""
    rows: list[dict[str, str]] = []
    gaps = gap_table(df)
    if not gaps.empty and (gaps["method"] == "clustered-ga").any():
        cg = gaps[gaps["method"] == "clustered-ga"]
        worst_known = float(cg["mean_gap_to_best_known_pct"].max())
        worst_cert = float(cg["mean_gap_pct"].max())
        best_method = ""
        others = gaps[gaps["method"] != "clustered-ga"]
        if not others.empty:
            g = others.groupby("method")["mean_gap_to_best_known_pct"].mean()
            best_method = f"; best other method on average: {g.idxmin()} ({g.min():.1f}%)"
        rows.append({
            "claim": "Clustering maintains the quality of the solution",
            "paper": "clustered GA and non-clustering GA reach the same total cost "
                     "(Tables 2-3; the GA was stopped at the clustered cost)",
            "ours": f"clustered GA is on average up to {worst_known:.1f}% above the best known "
                    f"solution and up to {worst_cert:.1f}% above the certified bound, by case"
                    f"{best_method}",
            "verdict": ("holds (within 2% of the best known)" if worst_known <= 2.0 else
                        "holds only against the weak non-clustering GA, not against the best "
                        "known solutions"),
        })
    sp = speedup_table(df)
    if not sp.empty:
        # the verdict rests on the runs that reached the target; capped runs are lower bounds
        best = float(sp["max_speedup"].max())
        reach = float(sp["reached_share"].mean())
        n_hit, n_cap = int(sp["reached"].sum()), int(sp["capped"].sum())
        floor = float(sp["capped_speedup_at_least"].min())
        paper_best = max(g / a for g, a in zip(PAPER["ga_time_s"], PAPER["algorithm_time_s"],
                                               strict=True))
        rows.append({
            "claim": "Clustering saves runtime, up to a factor of 50",
            "paper": f"GA time / clustered GA time up to {paper_best:.1f}x (Tables 2-3); "
                     "up to 57x for MMP (Table 4)",
            "ours": (f"up to {best:.1f}x over the {n_hit} runs in which the GA reached the "
                     "clustered cost" if n_hit else "no run of the GA reached the clustered "
                     "cost") + (f"; {n_cap} capped runs apart, each at least {floor:.1f}x (a "
                                "lower bound)" if n_cap else "")
                    + f" (reached in {100 * reach:.0f}% of runs)",
            "verdict": speedup_verdict(best, n_hit),
        })
    ok = df[~df["status"].isin(FAILED)]
    where = place_column(df)
    if {"mmp", "clustered-mmp"} <= set(ok["method"]) and PROFIT in ok:
        m = ok[ok["method"] == "mmp"].groupby(where)[PROFIT].mean()
        c = ok[ok["method"] == "clustered-mmp"].groupby(where)[PROFIT].mean()
        ratio = (c / m).dropna()
        lo = float(ratio.min()) if not ratio.empty else float("nan")
        rows.append({
            "claim": "Clustering MMP keeps the profit of MMP",
            "paper": "average profit ratio clustered / non-clustered 0.997-1.000 (Table 5)",
            "ours": f"ratio {lo:.3f}-{float(ratio.max()):.3f} over {where}s",
            "verdict": "holds (ratio >= 0.98)" if lo >= 0.98 else "does not hold",
        })
        tm = ok[ok["method"] == "mmp"].groupby(where)["runtime_s"].mean()
        tc = ok[ok["method"] == "clustered-mmp"].groupby(where)["runtime_s"].mean()
        t_ratio = float((tm / tc).max())
        b_ratio = float("nan")
        if "bid_evaluations" in ok:
            bm = ok[ok["method"] == "mmp"].groupby(where)["bid_evaluations"].mean()
            bc = ok[ok["method"] == "clustered-mmp"].groupby(where)["bid_evaluations"].mean()
            b_ratio = float((bm / bc).max())
        if t_ratio >= 2:
            verdict = "holds"
        elif b_ratio >= 2:
            verdict = ("does not hold in wall-clock time (k-means and the assignment cost more "
                       "than the greedy dispatch they save); holds in bid evaluations")
        else:
            verdict = "does not hold"
        rows.append({
            "claim": "Clustering MMP is much faster than MMP (Table 4)",
            "paper": "19x-57x less total time",
            "ours": f"planning time MMP / clustered MMP at most {t_ratio:.2f}x; bid evaluations "
                    f"up to {b_ratio:.1f}x fewer",
            "verdict": verdict,
        })
    return pd.DataFrame(rows)


def speedup_verdict(best: float, n_reached: int) -> str:
    """From the runs that reached the target only: a capped run measures the cap, not the GA."""
    if n_reached == 0:
        return ("not measured: the non-clustering GA reached the clustered cost in no run "
                "within the cap")
    if best >= 10:
        return "holds (10x or more, over the runs that reached the target)"
    return "holds, smaller" if best > 1 else "does not hold"


def markdown_table(df: pd.DataFrame, floatfmt: str = ".3f") -> str:
    """``df`` as a Markdown table, floats formatted by ``floatfmt`` and missing ones left blank
    (``_(no rows)_`` for an empty frame)."""
    if df.empty:
        return "_(no rows)_\n"
    d = df.copy()
    for c in d.columns:
        if pd.api.types.is_float_dtype(d[c]):
            d[c] = d[c].map(lambda v: "" if pd.isna(v) else format(v, floatfmt))
    header = "| " + " | ".join(str(c) for c in d.columns) + " |"
    sep = "|" + "|".join("---" for _ in d.columns) + "|"
    body = ["| " + " | ".join(str(v) for v in row) + " |" for row in d.itertuples(index=False)]
    return "\n".join([header, sep, *body]) + "\n"


def add_footer(fig: Any, machine: str) -> Any:
    """Put the "made by" line in a strip of its own under the axes; return the text."""
    # the constrained layout keeps labels and neighbouring panels apart; it is told to leave
    # the bottom 0.22 inch free for the footer
    strip = min(0.22 / fig.get_figheight(), 0.2)
    engine = fig.get_layout_engine()
    if engine is not None:
        engine.set(rect=(0.0, strip, 1.0, 1.0 - strip))
    return fig.text(0.01, strip * 0.25, f"made by python -m mrta_opt.compare on {machine}",
                    fontsize=6, color="0.4")


def _save_fig(fig: Any, path: Path, machine: str) -> None:
    import matplotlib.pyplot as plt

    add_footer(fig, machine)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


def write_figures(df: pd.DataFrame, entries: dict[UnitKey, dict[str, Any]], out: Path,
                  machine: str, instances: Mapping[str, Instance] | None = None) -> list[str]:
    """The paper's Figs. 3-8 analogues and a gap-by-method chart; returns the file names.

    ``instances`` are the user's instances by row key (``None`` for the Table 1 cases)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from mrta_opt.core.generate import paper_case
    from mrta_opt.core.plotting import plot_convergence, plot_solution
    from mrta_opt.core.solution import Solution

    names: list[str] = []
    seed0 = int(df["seed"].min())
    files = instances is not None
    shown: Sequence[int | str] = (1, 2)
    if instances is not None:
        shown = [name for name in instances][:2]
    for k, where in enumerate(shown, 1):
        # the paper's pair where it ran, else the first two methods with routes (a user's own)
        methods = [m for m in ("clustered-ga", "ga") if (where, seed0, m) in entries] or [
            m for (w, s, m) in entries if (w, s) == (where, seed0)][:2]
        pair = [(m, entries[(where, seed0, m)]) for m in methods
                if entries[(where, seed0, m)]["routes"]]
        if not pair:
            continue
        inst = instances[str(where)] if instances is not None else paper_case(int(where), seed0)
        label = str(where) if files else f"case {where}"
        fig, axes = plt.subplots(1, len(pair), figsize=(6 * len(pair), 6), squeeze=False,
                                 layout="constrained")
        for ax, (m, e) in zip(axes[0], pair, strict=True):
            sol = Solution(e["routes"])
            plot_solution(inst, sol, ax=ax, title=f"{label}, {m}: cost {e['row']['cost']:.1f}")
        name = f"fig_solutions_{'instance' if files else 'case'}{k if files else where}.png"
        _save_fig(fig, out / name, machine)
        names.append(name)
    hist_places = sorted({w for (w, s, m), e in entries.items() if e.get("history")},
                         key=str)[:3]
    if hist_places:
        fig, axes = plt.subplots(1, len(hist_places), figsize=(5 * len(hist_places), 4),
                                 squeeze=False, layout="constrained")
        for ax, where in zip(axes[0], hist_places, strict=True):
            hs = {m: entries[(where, seed0, m)]["history"] for m in ("clustered-ga", "ga")
                  if (where, seed0, m) in entries and entries[(where, seed0, m)].get("history")}
            label = str(where) if files else f"case {where}"
            plot_convergence(hs, ax=ax, title=f"{label}: best cost against NFE")
        name = "fig_convergence.png"
        _save_fig(fig, out / name, machine)
        names.append(name)
    ok = df[~df["status"].isin(FAILED)].copy()
    where_col = place_column(df)
    if not ok.empty:
        ok["runtime"] = _col(ok, "runtime_s")
        fig, ax = plt.subplots(layout="constrained", figsize=(7, 4.5))
        for method, g in ok.groupby("method"):
            t = g.groupby(where_col).agg(n=("n_tasks", "first"), a=("n_robots", "first"),
                                      t=("runtime", "mean"))
            ax.plot(range(len(t)), t["t"], "o-", label=str(method))
            ax.set_xticks(range(len(t)),
                          [f"{int(n)}/{int(a)}" for n, a in zip(t["n"], t["a"], strict=True)])
        ax.set_yscale("log")
        ax.set_xlabel("tasks / robots (" + ("instances" if files else "Table 1 cases") + ")")
        ax.set_ylabel("runtime (s, log)")
        ax.set_title("Computation time by method and size (Figs. 7-10)")
        ax.legend(fontsize=8, ncol=2)
        _save_fig(fig, out / "fig_scaling.png", machine)
        names.append("fig_scaling.png")
    gaps = gap_table(df)
    if not gaps.empty and gaps["mean_gap_pct"].notna().any():
        piv = gaps.pivot(index=where_col, columns="method", values="mean_gap_pct")
        fig, ax = plt.subplots(layout="constrained", figsize=(8, 4.5))
        piv.plot.bar(ax=ax, rot=0)
        ax.set_ylabel("gap to best proven bound (%)")
        ax.set_title("Certified optimality gap by method (mean over seeds)")
        ax.legend(fontsize=8, ncol=2)
        _save_fig(fig, out / "fig_gap.png", machine)
        names.append("fig_gap.png")
    return names


def _objectives(config: RunConfig, df: pd.DataFrame) -> list[str]:
    """The objectives the rows are of: the run's ``--objective``, else what the instance files
    state (each row carries its instance's)."""
    if config.objective is not None:
        return [config.objective]
    if "objective" in df and df["objective"].notna().any():
        return sorted(str(o) for o in df["objective"].dropna().unique())
    return ["sum"]


def _of_sum(config: RunConfig, df: pd.DataFrame) -> bool:
    """Whether the run's costs are total lengths, the paper's objective (its tables and claims
    compare nothing else)."""
    return _objectives(config, df) == ["sum"]


def _objective_line(config: RunConfig, df: pd.DataFrame) -> str:
    objectives = _objectives(config, df)
    if objectives == ["sum"]:
        return ("Objective: the total length (`sum`, the paper's); every cost, bound and gap "
                "below is of it, and the makespan is reported beside it in `runs.csv`.")
    what = {"makespan": "the longest route", "sum+makespan": "total length + longest route"}
    shown = ", ".join(f"**{o}** ({what.get(o, 'total length')})" for o in objectives)
    source = ("the run's --objective says" if config.objective is not None
              else "the instance files state")
    return (f"Objective: {shown}, as {source}; every "
            "cost, bound and gap below is of it (the total length is the `length` column of "
            "`runs.csv`). The paper's tables and claims, of the total length, are left out; "
            "methods that do not optimise this objective refuse it and are not run.")


def _seconds(config: RunConfig, method: str) -> str:
    """A method's time limit in this run (``--time-limits`` first), for the header."""
    limit = config.time_limit_for(method)
    return "no time limit" if limit is None else f"{limit:g} s"


def _short_caps(config: RunConfig, df: pd.DataFrame) -> str:
    """What the report says of the GA runs given less than ``ga_time_cap``
    (:mod:`mrta_opt.experiments.ga_cap`), or nothing when there are none."""
    if "time_limit_s" not in df or config.ga_unreached_factor is None:
        return ""
    ga = df[(df["method"] == "ga") & (_col(df, "time_limit_s") < config.ga_time_cap)]
    if ga.empty:
        return ""
    where = place_column(df)
    places = ", ".join(str(p) for p in sorted(ga[where].unique()))
    lo, hi = float(_col(ga, "time_limit_s").min()), float(_col(ga, "time_limit_s").max())
    span = f"{lo:.2f} s" if lo == hi else f"{lo:.2f}-{hi:.2f} s"
    return (f" (on {where}s {places}, where no run of the GA's calibration reached the "
            f"clustered cost within {config.ga_time_cap:g} s, at {config.ga_unreached_factor:g} "
            f"times the clustered GA's time instead, {span}: each of those speedups is a lower "
            f"bound of {config.ga_unreached_factor:g}x)")


def _side_by_side(config: RunConfig, df: pd.DataFrame) -> str:
    """What the report says of the units that shared the cores, or nothing."""
    shared = [m for m in config.side_by_side if m in set(df["method"])]
    n = config.worker_processes()
    if n < 2 or not shared:
        return ""
    return (f" Units of {', '.join(shared)} (a cost or bound at a time limit) ran "
            f"{n} at a time, one a worker process; every other unit ran alone, "
            "its time being a measurement.")


def _allocation(rows: pd.DataFrame, out: Path, config: RunConfig, machine: str) -> list[str]:
    """The section "MRTA allocation methods": its table, ``allocation.csv`` and its figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from mrta_opt.experiments import allocation_section as section
    from mrta_opt.experiments.allocation import plot_gaps

    atomic_write_text(out / "allocation.csv", rows.to_csv(index=False))
    fig, ax = plt.subplots(layout="constrained", figsize=(8, 4.5))
    plot_gaps(rows, ax)
    _save_fig(fig, out / section.FIGURE, machine)
    return section.markdown(rows, config)


def write_report(df: pd.DataFrame, entries: dict[UnitKey, dict[str, Any]], out: Path,
                 config: RunConfig, *, machine: str, command: str,
                 instances: Mapping[str, Instance] | None = None,
                 allocation: pd.DataFrame | None = None,
                 allocation_fire: pd.DataFrame | None = None) -> None:
    """Write ``runs.csv``, the tables (CSV, Markdown, LaTeX), the figures and ``report.md``.

    ``instances`` are the user's instances by row key, when the run was on files;
    ``allocation`` the rows of the section "MRTA allocation methods"
    (:mod:`mrta_opt.experiments.allocation_section`), written to ``allocation.csv``, and
    ``allocation_fire`` its mission scores on the fire scenario (``allocation_fire.csv``)."""
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "runs.csv", df.to_csv(index=False))
    tables: dict[str, pd.DataFrame] = {"gap": gap_table(df), "speedup": speedup_table(df)}
    of_sum = _of_sum(config, df)
    if of_sum:  # the paper's claims and tables are of the total length, and of nothing else
        tables["claims"] = claims_table(df)
        for name, t in paper_tables(df).items():
            tables[name] = t.reset_index(names="row")
    tex: list[str] = []
    for name, t in tables.items():
        atomic_write_text(out / f"{name}.csv", t.to_csv(index=False))
        if not t.empty:
            tex.append(f"% {name}\n" + t.to_latex(index=False, float_format="%.3f",
                                                  escape=True))
    atomic_write_text(out / "tables.tex", "\n".join(tex))
    files = bool(config.instances)
    figures = write_figures(df, entries, out, machine, instances if files else None)
    stamp = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    engines = sorted(str(e) for e in df.loc[df["method"] == "milp", "engine"].dropna().unique()
                     ) if "engine" in df.columns and "method" in df.columns else []
    engine_text = f"{', '.join(engines)} engine" if engines else "HiGHS"
    if files:
        names = ", ".join(sorted(str(i) for i in df[place_column(df)].dropna().unique()))
        where = (f"Instances {names} (the user's files; the seeds {list(config.seeds)} seed the "
                 "methods)")
    else:
        where = f"Cases {list(config.cases)}, seeds {list(config.seeds)}"
    md = [
        "# mrta_opt comparison report",
        "",
        f"Made by `{command}` on {stamp}.",
        f"Machine: {machine}.",
        _objective_line(config, df),
        f"{where}, methods {', '.join(config.methods)}; MILP {_seconds(config, 'milp')} "
        "warm-started from the "
        f"best heuristic, OR-Tools {_seconds(config, 'ortools')}, non-clustering GA capped "
        f"at {config.ga_time_cap:g} s{_short_caps(config, df)}"
        + (f" and restarted after {config.ga_restart_after} generations without improvement "
           "(beyond the paper: without restarts it stalls above the clustered cost)."
           if config.ga_restart_after else " (the paper's GA, no restarts).")
        + _side_by_side(config, df),
        "",
        "Gaps: `opt_gap` = (cost - best proven lower bound) / bound, the bound being the "
        f"routing MILP's ({engine_text}) for the same instance; `gap to best known` is against the "
        "cheapest solution any method found"
        + ("; `gap to published` against the published solution beside the file (its `.sol`, "
           "priced by the check)" if "gap_to_published" in df else "")
        + ". The `assignment` method is the paper's eqs. 3-5 "
        "as written (no visiting order); its cost is the path length of that allocation.",
        "",
        *(["## Claims of the paper", "", markdown_table(tables["claims"])] if of_sum else []),
        f"## Optimality gap by {'instance' if files else 'case'} and method (%)",
        "",
        markdown_table(tables["gap"], ".2f"),
        "## Speedup: non-clustering GA run to the clustered GA's cost",
        "",
        markdown_table(tables["speedup"], ".2f"),
    ]
    if allocation is not None and not allocation.empty:
        md += _allocation(allocation, out, config, machine)
        if allocation_fire is not None and not allocation_fire.empty:
            from mrta_opt.experiments.allocation_section import fire_markdown

            atomic_write_text(out / "allocation_fire.csv", allocation_fire.to_csv(index=False))
            md += fire_markdown(allocation_fire)
    for name in ("table2_clustered_ga", "table3_ga", "table4_mmp_time", "table5_mmp_profit"):
        if name in tables:
            md += [f"## Paper {name.split('_')[0].replace('table', 'Table ')}: paper beside "
                   "ours", "", markdown_table(tables[name]), ""]
    md += ["## Figures", ""]
    md += [f"![{f}]({f})" for f in figures]
    md += ["", "All rows, with status, seed, time limit, library versions and whether each "
               "solution passed the independent check: `runs.csv`.", ""]
    atomic_write_text(out / "report.md", "\n".join(md))
