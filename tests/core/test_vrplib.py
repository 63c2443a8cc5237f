"""The VRPLIB (.vrp) and Solomon (.txt) readers behind read_instance (core/tsplib.py,
core/solomon.py): each against a hand-written file and a published one whose published cost
this toolkit's check reproduces; every section honoured or refused by name, never dropped."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from mrta_opt import InfeasibleInstanceError, InputError, evaluate, solve
from mrta_opt.cli import main
from mrta_opt.core.io import read_instance
from mrta_opt.core.solomon import read_solomon
from mrta_opt.core.tsplib import read_vrplib, read_vrplib_solution

DATA = Path(__file__).resolve().parent.parent / "data"


def _vrp(tmp_path: Path, text: str, name: str = "f.vrp") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


CVRP = """NAME : cap5
TYPE : CVRP
DIMENSION : 4
EDGE_WEIGHT_TYPE : EUC_2D
CAPACITY : 5
{extra}NODE_COORD_SECTION
1 0 0
2 10 0
3 0 10
4 10 10
DEMAND_SECTION
1 0
2 4
3 4
4 4
DEPOT_SECTION
1
-1
EOF
"""


def test_capacity_and_demand_are_honoured_not_dropped(tmp_path: Path) -> None:
    """The issue's new user: CAPACITY 5 and three clients of demand 4 is no longer one robot
    carrying 12: without VEHICLES, one robot per client at the depot, each carrying 4."""
    inst = read_instance(_vrp(tmp_path, CVRP.format(extra="")))
    assert inst.fields_used == ("demand", "capacity")
    assert inst.n_robots == 3 and inst.return_to_start and inst.metric == "euc_2d"
    assert inst.fleet.capacity[:, 0].tolist() == [5.0] * 3
    res = solve(inst, "nearest")
    assert res.solution is not None and sorted(map(len, res.solution.routes)) == [1, 1, 1]
    assert not evaluate(inst, [[0, 1, 2], [], []]).feasible


def test_too_few_vehicles_is_refused_before_any_solver(tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]
                                                       ) -> None:
    """VEHICLES 2 of capacity 5 for 12 units: refused when read, exit 2 on the command line,
    one line naming the field, nothing written."""
    p = _vrp(tmp_path, CVRP.format(extra="VEHICLES : 2\n"))
    with pytest.raises(InfeasibleInstanceError, match=r"robot_fields\.capacity"):
        read_instance(p)
    out = tmp_path / "s.json"
    capsys.readouterr()
    assert main(["solve", str(p), "--method", "nearest", "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "capacity" in err[0] and not out.exists()


def test_a_method_that_does_not_honour_loads_refuses_the_file(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """solve --method ga on a CVRP file: exit 2 naming demand and the methods that honour it
    (nearest, clustered-ls among them)."""
    p = _vrp(tmp_path, CVRP.format(extra=""))
    capsys.readouterr()
    assert main(["solve", str(p), "--method", "ga", "-o",
                 str(tmp_path / "s.json")]) == 2
    err = capsys.readouterr().err
    assert "demand" in err and "'nearest'" in err and "'clustered-ls'" in err


def test_the_hand_written_vrptw_file() -> None:
    """tests/data/tiny-tw.vrp: VEHICLES, CAPACITY, SERVICE_TIME and TIME_WINDOW_SECTION become
    the fleet (the depot's window the robots' shift), the clients the tasks."""
    inst = read_instance(DATA / "tiny-tw.vrp")
    assert (inst.n_robots, inst.n_tasks) == (2, 4) and inst.return_to_start
    f = inst.fleet
    assert f.demand[:, 0].tolist() == [4, 5, 6, 3] and f.capacity[:, 0].tolist() == [10, 10]
    assert f.service.tolist() == [2] * 4
    assert f.early.tolist() == [0, 10, 0, 0] and f.late.tolist() == [10, 30, 20, 40]
    assert f.shift_start.tolist() == [0, 0] and f.shift_end.tolist() == [100, 100]
    ev = evaluate(inst, [[0, 1], [2, 3]])
    # legs 5, 5, 10 and services of 2: 5 + 2 + 5 (at 12, inside [10, 30]) + 2 + 10 = 24 for
    # both routes
    assert ev.feasible and ev.cost == 40.0 and ev.makespan == 24.0
    assert not evaluate(inst, [[1, 0], [2, 3]]).feasible  # task 0 after its late 10
    res = solve(inst, "nearest")
    assert res.solution is not None and evaluate(inst, res.solution).feasible


def test_the_published_cvrp_file_gives_its_published_optimum() -> None:
    """P-n16-k8 (Augerat, CVRPLIB; optimum 450): the published routes read through the
    vrplib package cost 450 under EUC_2D, and are feasible for the file's capacity."""
    inst = read_instance(DATA / "P-n16-k8.vrp")
    assert inst.n_tasks == 15 and inst.n_robots == 15  # CVRPLIB's fleet is unlimited
    sol = read_vrplib_solution(DATA / "P-n16-k8.sol", inst)
    ev = evaluate(inst, sol)
    assert ev.feasible and ev.cost == 450.0
    res = solve(inst, "nearest")
    assert res.cost is not None and res.cost >= 450.0


def test_the_published_homberger_file_gives_its_best_known_cost() -> None:
    """C1_2_1 (Gehring-Homberger, 200 customers; best known 2698.6 in the DIMACS convention of
    distances truncated to one decimal): its published routes are feasible for every window,
    capacity and the depot's horizon, and cost 2698.6 there; with unrounded distances they
    cost a little more, and are still feasible."""
    dimacs = read_solomon(DATA / "C1_2_1.txt", distances="dimacs")
    assert (dimacs.n_robots, dimacs.n_tasks) == (50, 200)
    sol = read_vrplib_solution(DATA / "C1_2_1.sol", dimacs)
    ev = evaluate(dimacs, sol)
    assert ev.feasible, ev.reason
    assert math.isclose(ev.cost, 2698.6, rel_tol=1e-9)
    plain = read_instance(DATA / "C1_2_1.txt")
    ev = evaluate(plain, sol)
    assert ev.feasible and 2698.6 < ev.cost < 2698.6 * 1.01


def test_the_hand_written_solomon_file_keeps_fractional_coordinates() -> None:
    """tests/data/tiny-solomon.txt has x = 3.5: read as 3.5 (the vrplib package's Solomon
    reader reads it as -1, which is why mrta_opt parses Solomon files itself)."""
    inst = read_instance(DATA / "tiny-solomon.txt")
    assert inst.tasks[0].tolist() == [3.5, 4.0]
    assert inst.fleet.capacity[:, 0].tolist() == [10, 10] and inst.n_robots == 2
    assert inst.fleet.late.tolist() == [10, 30, 20] and inst.fleet.shift_end.tolist() == [100] * 2


@pytest.mark.parametrize(("extra", "field"), [
    ("DISTANCE : 100\n", "DISTANCE"),
    ("BACKHAUL_SECTION\n2\n-1\n", "BACKHAUL_SECTION"),
    ("PICKUP_AND_DELIVERY_SECTION\n1 0 0 100 0 0 0\n", "PICKUP_AND_DELIVERY_SECTION"),
])
def test_a_section_the_reader_does_not_honour_is_refused_by_name(tmp_path: Path, extra: str,
                                                                  field: str) -> None:
    """Keywords and sections beyond the honoured ones: an InputError naming them."""
    text = CVRP.format(extra="").replace("DEPOT_SECTION", extra + "DEPOT_SECTION") if (
        "SECTION" in extra) else CVRP.format(extra=extra)
    with pytest.raises(InputError) as e:
        read_instance(_vrp(tmp_path, text))
    assert e.value.field == field and "does not honour" in str(e.value)


@pytest.mark.parametrize(("change", "field", "words"), [
    (("2 4\n3 4", "3 4\n2 4"), "DEMAND_SECTION", None),  # the order of rows is the ids'
    (("2 4\n", "2 x\n"), "DEMAND_SECTION", "non-numeric"),
    (("1 0\n2 4", "1 1\n2 4"), "DEMAND_SECTION", "depot"),
    (("2 4\n", ""), "DEMAND_SECTION", "node 2 is missing"),
    (("TYPE : CVRP", "TYPE : VRPB"), "TYPE", "VRPB"),
    (("CAPACITY : 5", "CAPACITY : -5"), "robot_fields.capacity", "-5"),
])
def test_a_malformed_section_is_named(tmp_path: Path, change: tuple[str, str], field: str,
                                      words: str | None) -> None:
    """Rows are matched by their node ids (a file listing them out of order reads the same);
    a non-numeric entry, a depot with a demand, a missing row, an unhonoured TYPE and a
    negative capacity each name the section or field."""
    text = CVRP.format(extra="").replace(*change)
    if words is None:
        same = read_instance(_vrp(tmp_path, text))
        assert same.fleet.demand[:, 0].tolist() == [4, 4, 4]
        return
    with pytest.raises(InputError) as e:
        read_instance(_vrp(tmp_path, text))
    assert e.value.field == field, str(e.value)
    assert words in str(e.value)


def test_compare_reads_vrp_files(tmp_path: Path) -> None:
    """read_instance is what compare --instances uses, so a .vrp is read with its fleet there
    too (the JSON written for it keeps the fields)."""
    from mrta_opt.core.io import instance_to_dict

    d = instance_to_dict(read_instance(DATA / "tiny-tw.vrp"))
    assert set(d["task_fields"]) == {"demand", "service_time", "time_window"}
    assert json.loads(json.dumps(d))["robot_fields"]["shift"] == [[0.0, 100.0]] * 2
    assert read_vrplib(DATA / "tiny-tw.vrp", distances="euclidean").metric == "euclidean"
