"""The section "MRTA allocation methods" of the compare harness's report (issue 27): the
auctions' rows beside the references and the bound, on a Table 1 case (the harness's rows) and
on a real layout (the allocation experiment's), none below its proven bound."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from mrta_opt.experiments.allocation import AUCTIONS
from mrta_opt.experiments.allocation_section import FIGURE
from mrta_opt.experiments.compare import RunConfig, run

METHODS = (*AUCTIONS, "clustered-ls", "ortools")


def test_the_report_holds_the_section_with_every_method_and_no_cost_below_the_bound(
        tmp_path: Path) -> None:
    """Case 1 and berlin52: a row per method and place, a bound row each, CBBA's rounds and
    messages, the figure; every cost at least the place's proven bound; a rerun reads the
    layout's rows from the cache and writes the same section."""
    cfg = RunConfig(cases=(1,), seeds=(0,), methods=(*METHODS, "milp"),
                    ortools_time_limit=0.5, milp_time_limit=10,
                    allocation_layouts=("berlin52",), allocation_bound_time_limit=2)
    df = run(cfg, out=tmp_path, progress=False)
    assert set(AUCTIONS) <= set(df["method"])
    text = (tmp_path / "report.md").read_text()
    assert "## MRTA allocation methods" in text
    section = text.split("## MRTA allocation methods", 1)[1].split("\n## ", 1)[0]
    for place, size in (("case 1", "20 x 4"), ("berlin52", "50 x 2")):
        for m in (*METHODS, "bound"):
            assert f"| {place} | {size} | {m}" in section, (place, m)
    assert f"![{FIGURE}]({FIGURE})" in section
    assert (tmp_path / FIGURE).stat().st_size > 1000

    rows = pd.read_csv(tmp_path / "allocation.csv")
    assert list(dict.fromkeys(rows["place"])) == ["case 1", "berlin52"]
    for _, part in rows.groupby("place"):
        bound = part[part["method"] == "bound"]
        assert len(bound) == 1 and bound["cost"].iloc[0] > 0
        methods = part[part["method"] != "bound"]
        assert set(methods["method"]) == set(METHODS)
        # every cost passed the independent check: none may beat a proven bound
        assert (methods["cost"] >= bound["cost"].iloc[0] * (1 - 1e-9)).all()
        assert (methods["gap"] >= -1e-9).all()
    case = rows[rows["place"] == "case 1"]
    # the case's rows are the harness's own: the same costs and the same best bound
    for m in METHODS:
        assert case[case["method"] == m]["cost"].iloc[0] == df[df["method"] == m]["cost"].iloc[0]
    assert case["bound"].iloc[0] == df["best_bound"].iloc[0]
    cbba = rows[rows["method"] == "cbba"]
    assert (cbba["cbba_rounds"] >= 1).all() and (cbba["cbba_messages"] > 0).all()
    assert (cbba["cbba_rounds"] <= cbba["cbba_round_bound"]).all()

    notes: list[str] = []
    run(cfg, out=tmp_path, progress=False, log=notes.append)
    assert not any("layouts" in n for n in notes)  # the layout's rows came from the cache
    assert (tmp_path / "report.md").read_text().split("## MRTA allocation methods", 1)[1] \
        .split("\n## ", 1)[0] == section


def test_no_section_without_an_auction_or_on_the_users_files() -> None:
    """The section needs an auction among the methods, and the Table 1 cases."""
    from mrta_opt.experiments.allocation_section import wanted

    assert wanted(RunConfig(cases=(1,), methods=("ssi", "nearest")))
    assert not wanted(RunConfig(cases=(1,), methods=("nearest",)))


def test_the_fire_part_scores_each_auction_beside_mmp_by_the_same_function(
        tmp_path: Path, monkeypatch) -> None:
    """With mmp and clustered-mmp in the run, the section gains the fire scenario's mission
    scores: their harness rows, and each auction's, solved on the same fire instance and scored
    by the MMP methods' own scorer (through experiments.fire.auction_mission)."""
    import mrta_opt.experiments.fire as fire
    from mrta_opt import solve
    from mrta_opt.blocks.imitation.mission import mission_metrics
    from mrta_opt.blocks.imitation.scenario import fire_case

    calls: list[str] = []

    def recording(instance, solution, model=None):
        calls.append(instance.name)
        return mission_metrics(instance, solution, model)

    monkeypatch.setattr(fire, "mission_metrics", recording)
    cfg = RunConfig(cases=(1,), seeds=(0,), methods=("ssi", "mmp", "clustered-mmp"),
                    allocation_layouts=())
    df = run(cfg, out=tmp_path, progress=False)
    text = (tmp_path / "report.md").read_text()
    part = text.split("### The fire scenario: mission scores", 1)[1].split("\n## ", 1)[0]
    for m in ("mmp", "clustered-mmp", *AUCTIONS):
        assert f"| 1 | 20 x 4 | {m} |" in part, m
    rows = pd.read_csv(tmp_path / "allocation_fire.csv")
    inst = fire_case(1, 0)
    assert calls.count(inst.name) == len(AUCTIONS)  # the warm-up's instance is another
    for m in AUCTIONS:
        got = rows[rows["method"] == m]["avg_profit_per_robot"].iloc[0]
        solution = solve(inst, m, seed=0).solution
        assert solution is not None
        assert got == mission_metrics(inst, solution).average_profit_per_robot
    harness = df[df["method"] == "mmp"]["average_profit_per_robot"].iloc[0]
    assert rows[rows["method"] == "mmp"]["avg_profit_per_robot"].iloc[0] == harness


def test_an_unknown_layout_is_one_line_naming_the_field_exit_2_nothing_written(
        tmp_path: Path, capsys) -> None:
    """``--allocation-layouts`` names TSP sets of benchmarks/data; another name is bad input."""
    from mrta_opt.experiments.compare import main

    out = tmp_path / "never"
    assert main(["--allocation-layouts", "atlantis", "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "allocation_layouts:" in err and "atlantis" in err
    assert not out.exists()
