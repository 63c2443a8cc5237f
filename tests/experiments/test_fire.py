"""The Table 4/5 evaluation helpers."""

from __future__ import annotations

import numpy as np
import pytest

from mrta_opt import Solution
from mrta_opt.blocks.imitation.expert import THETA_STAR, make_demonstrations
from mrta_opt.blocks.imitation.scenario import fire_instance
from mrta_opt.experiments.fire import (
    NEAREST_WEIGHTS,
    cosine,
    evaluate_cases,
    owner_agreement,
    table4,
    table5,
    teacher_forced,
)


def test_teacher_forced_oracle_and_baseline() -> None:
    """theta* has agreement 1 and regret 0 on noise-free demos; nearest-task is worse."""
    demos = make_demonstrations(5, 20, 4, seed=(0, 1))
    oracle = teacher_forced(THETA_STAR, demos)
    near = teacher_forced(NEAREST_WEIGHTS, demos)
    assert oracle["agreement"] == 1.0 and oracle["regret"] == 0.0
    assert near["agreement"] < 1.0 and near["regret"] > 0.0
    assert teacher_forced(2 * np.asarray(THETA_STAR), demos)["agreement"] == 1.0


def test_cosine_and_owner_agreement() -> None:
    """cosine ignores scale; owner agreement is 1 for identical routes, 0 when all swapped."""
    assert cosine([12.0, 2.0, 2.0]) == pytest.approx(1.0)
    inst = fire_instance(4, 2, seed=0)
    a, b = Solution([[0, 1], [2, 3]]), Solution([[2, 3], [0, 1]])
    assert owner_agreement(inst, a, a) == 1.0
    assert owner_agreement(inst, a, b) == 0.0


def test_evaluate_cases_rows_and_tables() -> None:
    """One row per (case, seed, method); bids are hardware-independent and the tables build."""
    df = evaluate_cases(THETA_STAR, cases=[1], seeds=[0], repeats=1, auctions=())
    assert sorted(df.method) == ["clustered-mmp", "expert", "mmp", "nearest"]
    mmp = df[df.method == "mmp"].iloc[0]
    assert mmp.bids == 20 * 21 // 2
    assert mmp.owner_agreement == 1.0  # w = theta* reproduces the expert's rollout
    assert df[df.method == "clustered-mmp"].bids.iloc[0] < mmp.bids
    assert table4(df).shape[1] == 1 and table5(df).shape[1] == 1


def test_the_auctions_rows_are_scored_by_the_mmp_methods_own_scorer(monkeypatch) -> None:
    """Each auction has a row per case and seed, its routes those ``solve`` gives on the fire
    instance, scored by the one mission scorer the MMP methods use (every row, MMP's and the
    auctions', goes through it once)."""
    import mrta_opt.experiments.fire as fire
    import mrta_opt.methods.mmp as mmp_method
    from mrta_opt import solve
    from mrta_opt.blocks.imitation.mission import mission_metrics
    from mrta_opt.blocks.imitation.scenario import fire_case
    from mrta_opt.experiments.allocation import AUCTIONS

    assert fire.mission_metrics is mission_metrics is mmp_method.mission_metrics
    scored: list[tuple[str, list[list[int]]]] = []

    def recording(instance, solution, model=None):
        scored.append((instance.name, solution.to_lists()))
        return mission_metrics(instance, solution, model)

    monkeypatch.setattr(fire, "mission_metrics", recording)
    df = evaluate_cases(THETA_STAR, cases=[1, 2], seeds=[0], repeats=1)
    assert len(scored) == len(df)
    for case in (1, 2):
        inst = fire_case(case, 0)
        for m in AUCTIONS:
            row = df[(df.case == case) & (df.method == m)]
            assert len(row) == 1
            routes = solve(inst, m, seed=0).solution
            assert (inst.name, routes.to_lists()) in scored
            want = mission_metrics(inst, routes)
            assert row.avg_profit_per_robot.iloc[0] == want.average_profit_per_robot
            assert row.value_remaining.iloc[0] == want.value_remaining
            assert row.fire_makespan_s.iloc[0] == want.makespan
    t5 = table5(df)
    for m in AUCTIONS:
        assert f"avg profit/robot {m}" in t5.index and f"value remaining % {m}" in t5.index
