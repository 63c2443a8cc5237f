"""The real-layout experiment (mrta_opt.experiments.layouts) on a small cut of a national set."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from mrta_opt.core.errors import InputError
from mrta_opt.core.instance import default_cap
from mrta_opt.core.io import read_tsplib
from mrta_opt.experiments import layouts as L

QA194 = Path(__file__).resolve().parents[2] / "benchmarks" / "data" / "qa194.tsp"


def _cut(tmp_path: Path, n: int = 63) -> Path:
    """The first ``n`` cities of Qatar as a TSPLIB file."""
    lines = QA194.read_text().splitlines()
    start = lines.index("NODE_COORD_SECTION") + 1
    head = [(f"DIMENSION : {n}" if ln.startswith("DIMENSION") else ln)
            for ln in lines[:start]]
    path = tmp_path / f"qa{n}.tsp"
    path.write_text("\n".join([*head, *lines[start:start + n], "EOF"]) + "\n")
    return path


def test_layout_instance_places_robots_at_cities(tmp_path: Path) -> None:
    path = _cut(tmp_path)
    a, b, c = (L.layout_instance(path, s) for s in (0, 0, 1))
    assert (a.n_robots, a.n_tasks) == (3, 60)
    assert a.max_tasks_per_robot == default_cap(60, 3) and not a.return_to_start
    assert np.array_equal(a.robots, b.robots) and np.array_equal(a.tasks, b.tasks)
    assert not np.array_equal(a.robots, c.robots)
    # every city is a start or a task, once
    cities = np.vstack([a.robots, a.tasks])
    src = read_tsplib(path)
    every = np.vstack([src.robots, src.tasks])
    assert sorted(map(tuple, cities)) == sorted(map(tuple, every))


def test_tiny_run_writes_the_report_and_nothing_beats_the_bound(tmp_path: Path) -> None:
    path = _cut(tmp_path)
    layouts = L.parse_layouts(f"{path}:1")
    out = tmp_path / "out"
    table = L.run(layouts, out, tmp_path / "work", progress=False,
                  time_limits={"ortools": 1.0, L.BOUND: 2.0})
    for name in ("layouts.csv", "layouts.md", "fig_layouts.png"):
        assert (out / name).stat().st_size > 0
    csv = pd.read_csv(out / "layouts.csv")
    names = L.methods()
    real = csv[csv["scenario"] == "layout"]
    control = csv[csv["scenario"] == "uniform"]
    assert len(csv) == len(table) and list(real["method"]) == list(names)
    assert set(control["method"]) == {m for m in names if m.startswith("clustered-")}
    assert set(csv["placement_seed"]) == {1}
    assert (control[["n_tasks", "n_robots"]].to_numpy() == real.iloc[0][["n_tasks", "n_robots"]]
            .to_numpy()).all()
    solved = real[real["method"] != L.BOUND]
    assert solved["cost"].notna().all() and solved["checked"].all()
    assert (real["bound"] > 0).all() and control["bound"].isna().all()
    assert control["cost"].notna().all() and control["checked"].all()
    # every cost is checked by evaluate, the bound is proven: none may be below it
    assert (solved["cost"] >= solved["bound"] * (1 - 1e-9)).all()
    assert {"clustered-ga", "clustered-ls", L.BOUND} <= set(csv["method"])
    md = (out / "layouts.md").read_text()
    assert "## Verdict" in md and "python -m mrta_opt.experiments.layouts" in md
    assert "No checked cost is below its bound." in md
    # a rerun resumes from the cache: the same costs
    again = L.run(layouts, None, tmp_path / "work", progress=False,
                  time_limits={"ortools": 1.0, L.BOUND: 2.0})
    det = again["method"].isin(["clustered-ga", "clustered-ls", L.BOUND])
    assert np.allclose(again.loc[det, "cost"].fillna(-1), table.loc[det, "cost"].fillna(-1))


def test_bad_layout_is_one_line_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                       ) -> None:
    with pytest.raises(InputError, match="layouts"):
        L.parse_layouts("atlantis")
    with pytest.raises(InputError, match="layouts"):
        L.parse_layouts(f"{_cut(tmp_path)}:x")
    out = tmp_path / "out"
    assert L.main(["--layouts", "atlantis", "--out", str(out), "--work",
                   str(tmp_path / "w")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: layouts") and err.count("\n") == 1
    assert not out.exists()
    assert L.main(["--layouts", str(_cut(tmp_path)), "--decompositions", "nowhere",
                   "--out", str(out), "--work", str(tmp_path / "w")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: decomposition") and err.count("\n") == 1
    assert not out.exists()
