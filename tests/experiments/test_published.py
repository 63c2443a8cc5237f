"""compare --instances on files with a published solution beside them (a VRPLIB .sol): the
published cost is the check's price of those routes, and each row's gap to it is reported."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from mrta_opt.core.io import read_instance
from mrta_opt.experiments.places import published_cost
from mrta_opt.experiments.report import gap_table
from mrta_opt.experiments.table import tidy_table

DATA = Path(__file__).resolve().parents[1] / "data"


def test_the_published_cost_is_the_checks_price_of_the_sol(tmp_path: Path) -> None:
    """P-n16-k8.sol costs 450 (its published optimum); without a .sol, or with one that is not
    feasible for the file (another instance's routes), there is none."""
    vrp = DATA / "P-n16-k8.vrp"
    assert published_cost(str(vrp), read_instance(vrp)) == 450.0
    lone = tmp_path / "P-n16-k8.vrp"
    shutil.copy(vrp, lone)
    assert published_cost(str(lone), read_instance(lone)) is None
    (tmp_path / "P-n16-k8.sol").write_text("Route #1: 1 2 3\nCost 10\n")  # 12 tasks missing
    assert published_cost(str(lone), read_instance(lone)) is None


def test_each_row_gets_its_gap_to_the_published_cost() -> None:
    rows = {("a", 0, "x"): {"row": {"instance": "a", "seed": 0, "method": "x", "status":
                                    "feasible", "cost": 460.0, "published": 450.0}},
            ("a", 0, "y"): {"row": {"instance": "a", "seed": 0, "method": "y", "status":
                                    "feasible", "cost": 450.0, "published": 450.0}}}
    df = tidy_table(rows, {})
    assert df["gap_to_published"].tolist() == pytest.approx([10 / 450, 0.0])
    t = gap_table(df)
    assert t["mean_gap_to_published_pct"].tolist() == pytest.approx([100 * 10 / 450, 0.0])
