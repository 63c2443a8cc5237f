"""Travel costs beyond straight lines (issue 14): matrices, metrics, asymmetric costs."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from mrta_opt import solve
from mrta_opt.core.errors import InputError
from mrta_opt.core.instance import Instance
from mrta_opt.core.io import instance_from_dict, instance_to_dict, read_instance, read_tsplib
from mrta_opt.core.solution import evaluate
from mrta_opt.core.status import Status
from mrta_opt.core.travel import METRICS, metric_block, metric_leg


def _full_matrix(inst: Instance) -> np.ndarray:
    """The (N_a + N_t) square matrix of an instance's travel costs, starts first."""
    na, nt = inst.n_robots, inst.n_tasks
    m = np.zeros((na + nt, na + nt))
    m[:na, na:] = inst.robot_task
    m[na:, :na] = inst.task_robot
    m[na:, na:] = inst.task_task
    pts = np.vstack([inst.robots, inst.robots])[:na]
    m[:na, :na] = metric_block(inst.metric, pts, pts)
    np.fill_diagonal(m, 0.0)
    return m


def _asym(n_a: int, n_t: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    m = rng.integers(1, 30, size=(n_a + n_t, n_a + n_t)).astype(float)
    np.fill_diagonal(m, 0.0)
    return m


# --- the instance --------------------------------------------------------------------------------

def test_default_is_euclidean_and_bit_identical() -> None:
    rng = np.random.default_rng(1)
    r, t = rng.random((3, 2)) * 100, rng.random((9, 2)) * 100
    inst = Instance(r, t)
    assert inst.metric == "euclidean" and inst.is_euclidean and inst.is_symmetric
    diff = r[:, None, :] - t[None, :, :]
    assert np.array_equal(inst.robot_task, np.hypot(diff[..., 0], diff[..., 1]))
    assert np.array_equal(inst.task_robot, inst.robot_task.T)
    routes = [[0, 1, 2], [3, 4, 5], [6, 7, 8]]
    want = sum(
        sum(math.hypot(*(b - a)) for a, b in itertools.pairwise([r[i], *t[route]]))
        for i, route in enumerate(routes))
    assert evaluate(inst, routes).cost == pytest.approx(want, rel=1e-15)
    assert "travel_costs" not in instance_to_dict(inst)  # today's files stay as they were


def test_matrix_blocks_and_direction() -> None:
    m = [[0, 1, 2], [5, 0, 3], [7, 4, 0]]
    inst = Instance(1, 2, travel_costs={"matrix": m}, return_to_start=True)
    assert inst.metric == "matrix" and not inst.is_symmetric and not inst.has_coordinates
    assert inst.robot_task.tolist() == [[1, 2]]
    assert inst.task_task.tolist() == [[0, 3], [4, 0]]
    assert inst.task_robot.tolist() == [[5], [7]]
    assert evaluate(inst, [[0, 1]]).cost == 1 + 3 + 7
    assert evaluate(inst, [[1, 0]]).cost == 2 + 4 + 5
    assert evaluate(inst.with_(return_to_start=False), [[1, 0]]).cost == 2 + 4
    with pytest.raises(InputError, match="travel_costs"):
        _ = inst.robots


def test_matrix_with_coordinates_keeps_them_for_plots() -> None:
    m = np.array([[0, 9, 9], [1, 0, 9], [1, 1, 0]], dtype=float)
    inst = Instance([[0, 0]], [[1, 0], [2, 0]], travel_costs=m)
    assert inst.has_coordinates and inst.robots.tolist() == [[0, 0]]
    assert evaluate(inst, [[0, 1]]).cost == 18  # from the matrix, not the 2.0 of the line


@pytest.mark.parametrize("metric", METRICS)
def test_metric_block_agrees_with_metric_leg(metric: str) -> None:
    rng = np.random.default_rng(2)
    pts = rng.random((12, 2)) * (90 if metric == "geo" else 1000)
    if metric == "geo":
        pts[:, 1] *= 2  # longitude to 180
    block = metric_block(metric, pts, pts)
    for i, j in itertools.product(range(12), repeat=2):
        assert block[i, j] == metric_leg(metric, pts[i], pts[j])
    assert np.array_equal(block, block.T)
    inst = Instance(pts[:2], pts[2:], travel_costs={"metric": metric}, return_to_start=True)
    routes = [[0, 3, 5, 7, 9], [1, 2, 4, 6, 8]]
    full = _full_matrix(inst)
    want = sum(sum(full[a, b] for a, b in itertools.pairwise([i, *(2 + t for t in r), i]))
               for i, r in enumerate(routes))
    assert evaluate(inst, routes).cost == pytest.approx(want, rel=1e-12)


def test_tsplib_metric_values() -> None:
    # hand-worked: TSPLIB 95 section 2's formulas
    assert metric_leg("euc_2d", (0, 0), (1, 1)) == 1.0  # nint(1.414)
    assert metric_leg("euc_2d", (0, 0), (1.5, 2)) == 3.0  # nint(2.5) rounds up
    assert metric_leg("ceil_2d", (0, 0), (1, 1)) == 2.0
    assert metric_leg("att", (0, 0), (10, 0)) == 4.0  # sqrt(10) = 3.16, nint 3 < r so 4
    assert metric_leg("att", (0, 0), (0, math.sqrt(90))) == 3.0  # r = 3.0 exactly
    assert metric_leg("manhattan", (0, 0), (3, -4)) == 7.0
    assert metric_leg("euclidean", (0, 0), (3, 4)) == 5.0


@pytest.mark.parametrize("metric", METRICS)
def test_json_round_trip(metric: str) -> None:
    inst = Instance([[0, 0]], [[1, 2], [30, 40]], travel_costs=metric)
    back = instance_from_dict(instance_to_dict(inst))
    assert back.metric == metric
    assert np.array_equal(back.robot_task, inst.robot_task)


def test_json_matrix_with_counts_round_trip() -> None:
    m = _asym(2, 3, 0)
    raw = {"robots": 2, "tasks": 3, "travel_costs": {"matrix": m.tolist()}, "size": [1, 2, 3]}
    inst = instance_from_dict(raw)
    assert (inst.n_robots, inst.n_tasks) == (2, 3)
    assert inst.attributes["size"].tolist() == [1, 2, 3]  # a per-task list with a count
    out = instance_to_dict(inst)
    assert out["robots"] == 2 and out["tasks"] == 3
    assert out["travel_costs"] == {"matrix": m.tolist()}
    assert np.array_equal(instance_from_dict(out).travel_costs, m)


def test_metric_on_ten_thousand_tasks_needs_no_matrix_in_json() -> None:
    rng = np.random.default_rng(0)
    inst = Instance(rng.random((5, 2)), rng.random((10_000, 2)), travel_costs="euc_2d")
    out = instance_to_dict(inst)
    assert out["travel_costs"] == {"metric": "euc_2d"}


@pytest.mark.parametrize(("kw", "match"), [
    ({"travel_costs": {"metric": "chebyshev"}}, "metric is 'chebyshev'"),
    ({"travel_costs": "chebyshev"}, "metric is 'chebyshev'"),
    ({"travel_costs": {"metric": "geo", "matrix": []}}, "has keys"),
    ({"travel_costs": {"matrx": []}}, "has keys"),
    ({"travel_costs": 3}, "expected a list of rows"),
    ({"travel_costs": {"matrix": [[0, 1, 2], [1, 0, 2]]}}, "row 0 has 3 entries; expected 2"),
    ({"travel_costs": {"matrix": [[0, 1], [1, 0]]}}, r"is 2 x 2; expected 3 x 3"),
    ({"travel_costs": {"matrix": [[0, 1, 2], [1, 0, 2], [1, 1, 5]]}},
     r"entry \[2\]\[2\] is 5.0; expected 0 on the diagonal"),
    ({"travel_costs": {"matrix": [[0, 1, 2], [1, 0, -2], [1, 1, 0]]}},
     r"entry \[1\]\[2\] is -2.0; expected a finite number >= 0"),
    ({"travel_costs": np.array([[0, 1, 2], [1, 0, np.inf], [1, 1, 0]])},
     r"entry \[1\]\[2\] is inf"),
    ({"travel_costs": np.array([[0, 1, 2], [1, 0, np.nan], [1, 1, 0]])},
     r"entry \[1\]\[2\] is nan"),
    ({"travel_costs": {"matrix": [[0, 1, 2], [1, 0, "2"], [1, 1, 0]]}},
     r"entry \[1\]\[2\] is '2'; expected a number"),
    ({"travel_costs": {"matrix": [[0, 1, 2], [1, 0, True], [1, 1, 0]]}},
     r"entry \[1\]\[2\] is True"),
    ({"travel_costs": {"matrix": [[0, 1, 2], [1, 0, 1e308], [1, 1, 0]]}}, "rescale it"),
])
def test_bad_travel_costs_name_the_field_and_entry(kw: dict, match: str) -> None:
    with pytest.raises(InputError, match=match) as e:
        Instance(1, 2, **kw) if "matrix" in str(kw) or isinstance(
            kw["travel_costs"], np.ndarray) else Instance([[0, 0]], [[1, 1], [2, 2]], **kw)
    assert e.value.field == "travel_costs"


def test_counts_need_a_matrix_and_both() -> None:
    with pytest.raises(InputError, match="a count needs a travel_costs matrix") as e:
        Instance(1, 2)
    assert e.value.field == "robots"
    with pytest.raises(InputError, match="both as counts") as e:
        Instance(1, [[0, 0], [1, 1]], travel_costs=np.zeros((3, 3)))
    with pytest.raises(InputError, match="expected a count >= 0"):
        Instance(-1, 2, travel_costs=np.zeros((1, 1)))


def test_bad_matrix_in_a_file_exits_2_naming_the_entry(tmp_path) -> None:
    import json
    import subprocess
    import sys
    src = tmp_path / "bad.json"
    src.write_text(json.dumps({"robots": 1, "tasks": 2,
                               "travel_costs": {"matrix": [[0, 1, 2], [1, 0, -3], [1, 1, 0]]}}))
    out = tmp_path / "sol.json"
    proc = subprocess.run([sys.executable, "-m", "mrta_opt", "solve", str(src), "--method",
                           "nearest", "-o", str(out)], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "travel_costs" in proc.stderr and "[1][2]" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not out.exists()


# --- TSPLIB --------------------------------------------------------------------------------------

DATA = Path(__file__).parents[1] / "data"


@pytest.mark.parametrize(("name", "metric", "optimum"), [
    ("burma14", "geo", 3323), ("gr17", "matrix", 2085), ("att48", "att", 10628),
    pytest.param("kroA100", "euc_2d", 21282, marks=[pytest.mark.slow, pytest.mark.guard]),
])
def test_published_tsplib_optimum_reproduced_by_milp(name: str, metric: str,
                                                     optimum: int) -> None:
    """One robot, closed route: TSPLIB's published optimal tour length, proven optimal."""
    folder = DATA if name != "kroA100" else Path(__file__).parents[2] / "benchmarks" / "data"
    inst = read_tsplib(folder / f"{name}.tsp", return_to_start=True)
    assert inst.metric == metric and inst.n_robots == 1
    res = solve(inst, "milp", time_limit=120)
    assert res.status is Status.OPTIMAL
    assert res.cost == optimum


def _gr17_full() -> np.ndarray:
    return read_tsplib(DATA / "gr17.tsp").travel_costs


@pytest.mark.parametrize("fmt", ["FULL_MATRIX", "UPPER_ROW", "LOWER_ROW", "UPPER_DIAG_ROW",
                                 "LOWER_DIAG_ROW"])
def test_explicit_formats_give_the_same_matrix(tmp_path: Path, fmt: str) -> None:
    full = _gr17_full()
    n = len(full)
    if fmt == "FULL_MATRIX":
        values = [full[i, j] for i in range(n) for j in range(n)]
    else:
        upper, diag = fmt.startswith("UPPER"), "DIAG" in fmt
        values = [full[i, j] for i in range(n) for j in range(n)
                  if (j > i if upper else j < i) or (diag and i == j)]
    body = "\n".join(" ".join(str(int(v)) for v in values[k:k + 7])
                     for k in range(0, len(values), 7))
    p = tmp_path / "g.tsp"
    p.write_text(f"NAME: g\nTYPE: TSP\nDIMENSION: {n}\nEDGE_WEIGHT_TYPE: EXPLICIT\n"
                 f"EDGE_WEIGHT_FORMAT: {fmt}\nEDGE_WEIGHT_SECTION\n{body}\nEOF\n")
    assert np.array_equal(read_tsplib(p).travel_costs, full)


def test_asymmetric_full_matrix_and_depot(tmp_path: Path) -> None:
    """An .atsp FULL_MATRIX stays asymmetric; a DEPOT_SECTION node is the robots' start."""
    m = _asym(0, 5, 4)
    body = "\n".join(" ".join(str(int(v)) for v in row) for row in m)
    p = tmp_path / "a.atsp"
    p.write_text("NAME: a\nTYPE: ATSP\nDIMENSION: 5\nEDGE_WEIGHT_TYPE: EXPLICIT\n"
                 f"EDGE_WEIGHT_FORMAT: FULL_MATRIX\nEDGE_WEIGHT_SECTION\n{body}\n"
                 "DEPOT_SECTION\n3\n-1\nEOF\n")
    inst = read_instance(p)
    assert not inst.is_symmetric and (inst.n_robots, inst.n_tasks) == (1, 4)
    order = [2, 0, 1, 3, 4]  # the depot (node 3) first, then the others in file order
    assert np.array_equal(inst.travel_costs, m[np.ix_(order, order)])
    two = read_tsplib(p, n_robots=2)
    assert two.robot_task.tolist() == [m[2, [0, 1, 3, 4]].tolist()] * 2


def test_euc_2d_file_with_coordinates_and_a_depot(tmp_path: Path) -> None:
    """A .vrp file's metric is honoured, and so are its CAPACITY and DEMAND_SECTION (they were
    once dropped): without VEHICLES, one robot per client at the depot, routes closed."""
    p = tmp_path / "v.vrp"
    p.write_text("NAME: v\nTYPE: CVRP\nDIMENSION: 3\nEDGE_WEIGHT_TYPE: CEIL_2D\nCAPACITY: 5\n"
                 "NODE_COORD_SECTION\n1 0 0\n2 1 1\n3 5 5\nDEMAND_SECTION\n1 1\n2 0\n3 1\n"
                 "DEPOT_SECTION\n2\n-1\nEOF\n")
    inst = read_instance(p)
    assert inst.metric == "ceil_2d" and inst.robots.tolist() == [[1, 1], [1, 1]]
    assert inst.tasks.tolist() == [[0, 0], [5, 5]]
    assert inst.robot_task.tolist() == [[2.0, 6.0]] * 2  # ceil(1.41), ceil(5.66)
    assert inst.fields_used == ("demand", "capacity") and inst.return_to_start


# --- every method on it --------------------------------------------------------------------------

#: Methods that price legs from the instance's travel costs; the rest refuse a matrix.
HONOURS = {"nearest", "assignment", "milp", "ortools", "ga", "clustered-ga", "clustered-ls",
           "mmp", "clustered-mmp", "ssi", "psi", "cbba", "hungarian"}


def _brute(inst: Instance) -> float:
    """Minimum total cost over all route sets, by enumeration on the full matrix alone."""
    m, na, nt, cap = inst.full_costs(), inst.n_robots, inst.n_tasks, inst.cap
    best_route: dict[tuple[int, tuple[int, ...]], float] = {}

    def route(i: int, ts: tuple[int, ...]) -> float:
        if not ts:
            return 0.0
        if (i, ts) not in best_route:
            best = math.inf
            for perm in itertools.permutations(ts):
                nodes = [i, *(na + t for t in perm)] + ([i] if inst.return_to_start else [])
                best = min(best, sum(m[a, b] for a, b in itertools.pairwise(nodes)))
            best_route[i, ts] = best
        return best_route[i, ts]

    best = math.inf
    for owner in itertools.product(range(na), repeat=nt):
        if max(owner.count(i) for i in range(na)) > cap:
            continue
        best = min(best, sum(route(i, tuple(t for t in range(nt) if owner[t] == i))
                             for i in range(na)))
    return best


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("closed", [False, True])
def test_milp_matches_brute_force_on_asymmetric_matrices(seed: int, closed: bool) -> None:
    m = _asym(2, 5, seed)
    inst = Instance(2, 5, travel_costs=m, return_to_start=closed,
                    max_tasks_per_robot=3 if seed % 2 else None)
    assert not inst.is_symmetric
    res = solve(inst, "milp", time_limit=60)
    assert res.status is Status.OPTIMAL
    assert res.cost == pytest.approx(_brute(inst), rel=1e-9)


@pytest.mark.parametrize("metric", ["euc_2d", "att", "manhattan"])
def test_milp_matches_brute_force_on_metrics(metric: str) -> None:
    rng = np.random.default_rng(5)
    inst = Instance(rng.random((2, 2)) * 50, rng.random((5, 2)) * 50, travel_costs=metric,
                    return_to_start=True)
    res = solve(inst, "milp", time_limit=60)
    assert res.status is Status.OPTIMAL
    assert res.cost == pytest.approx(_brute(inst), rel=1e-9)


def test_lower_bound_holds_on_asymmetric_costs() -> None:
    from mrta_opt.blocks.exact.routing import lower_bound
    for seed in range(4):
        inst = Instance(2, 5, travel_costs=_asym(2, 5, seed), return_to_start=bool(seed % 2))
        assert 0 < lower_bound(inst) <= _brute(inst) + 1e-9


@pytest.mark.parametrize("method", ["nearest", "assignment", "milp", "ortools"])
def test_matrix_and_coordinates_give_the_same_routes_and_costs(method: str) -> None:
    from mrta_opt import uniform
    base = uniform(14, 3, seed=2, return_to_start=True)
    as_matrix = base.with_(travel_costs=base.full_costs())
    no_coords = base.with_(robots=3, tasks=14, travel_costs=base.full_costs())
    a, b, c = (solve(i, method, seed=0, time_limit=2) for i in (base, as_matrix, no_coords))
    assert a.solution == b.solution == c.solution
    assert a.cost == b.cost == c.cost


def test_clustered_ls_from_nearest_honours_an_asymmetric_matrix() -> None:
    m = _asym(2, 12, 3)
    inst = Instance(2, 12, travel_costs=m, return_to_start=True)
    res = solve(inst, "clustered-ls", seed=0, start="nearest")
    assert res.cost == evaluate(inst, res.solution).cost
    assert res.cost <= solve(inst, "nearest").cost
    res = solve(inst, "clustered-ls", seed=0)  # its default start is the clustered GA
    assert res.cost == evaluate(inst, res.solution).cost


@pytest.mark.parametrize("method", ["ga", "clustered-ga"])
@pytest.mark.parametrize("costs", ["euc_2d", "matrix"])
def test_the_gas_price_other_costs(method: str, costs: str) -> None:
    """The GAs price a metric or a matrix beside the coordinates (tests/methods/test_ga_travel.py
    checks them further)."""
    from mrta_opt import uniform
    base = uniform(10, 2, seed=0)
    inst = base.with_(travel_costs=base.full_costs() if costs == "matrix" else costs)
    res = solve(inst, method, seed=0, time_limit=2)
    assert res.cost == evaluate(inst, res.solution).cost


def test_contract_clause_every_method_honours_or_refuses() -> None:
    from mrta_opt import available_methods
    from mrta_opt.testing import PASSED, check_method
    for method in available_methods():
        outcome = check_method(method, clauses=["travel_costs"], time_limit=0.3)["travel_costs"]
        if method in HONOURS:
            assert outcome == PASSED, method
        else:
            assert outcome.startswith("not applicable: refuses"), (method, outcome)


# --- local search on asymmetric costs ------------------------------------------------------------

def _ls_run(inst: Instance, seed: int):
    from mrta_opt.blocks.search import localsearch as ls
    from mrta_opt.blocks.search.constructive import nearest_routes
    from mrta_opt.blocks.search.moves import MOVES
    start = nearest_routes(inst)
    params = ls.LSParams(ils_iterations=30, moves=MOVES)  # every move on, cross too
    routes, info = ls.improve_routes(inst, start, np.random.default_rng(seed), params)
    return start, routes, info


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("closed", [False, True])
def test_local_search_deltas_match_recomputation_on_asymmetric_costs(seed: int,
                                                                      closed: bool) -> None:
    """The search's running cost (start minus every move's delta) is the check's cost."""
    inst = Instance(3, 30, travel_costs=_asym(3, 30, seed), return_to_start=closed,
                    max_tasks_per_robot=14)
    start, routes, info = _ls_run(inst, seed)
    assert info["start_cost"] == pytest.approx(evaluate(inst, start).cost, rel=1e-12)
    assert info["final_cost"] == pytest.approx(evaluate(inst, routes).cost, rel=1e-9)
    assert info["final_cost"] <= info["start_cost"]


def test_reversing_moves_are_off_on_asymmetric_costs_only() -> None:
    """search_flags switches them off on an asymmetric matrix (forced on there, the descent
    was seen to cycle for ever on moves whose end-arc deltas looked improving), and keeps
    them on a symmetric one, where the deltas still match recomputation."""
    from mrta_opt.blocks.search import localsearch as ls
    from mrta_opt.blocks.search.moves import MOVES
    sym = Instance(3, 30, travel_costs=(lambda m: m + m.T)(_asym(3, 30, 0)),
                   max_tasks_per_robot=14)
    asym = Instance(3, 30, travel_costs=_asym(3, 30, 0))
    on = ls.search_flags(sym, ls.LSParams(moves=MOVES))
    off = ls.search_flags(asym, ls.LSParams(moves=MOVES))
    assert on.tolist() == [1] * (len(MOVES) + 1)
    assert off[MOVES.index("two_opt")] == 0 and off[MOVES.index("two_opt_star_rev")] == 0
    assert off[-1] == 0 and off[MOVES.index("relocate")] == 1
    _, routes, info = _ls_run(sym, 0)
    assert info["final_cost"] == pytest.approx(evaluate(sym, routes).cost, rel=1e-9)


def test_plots_say_travel_costs_from_matrix_and_need_coordinates() -> None:
    import matplotlib
    matplotlib.use("Agg")
    from mrta_opt.core.plotting import plot_solution
    from mrta_opt.core.solution import Solution
    m = np.array([[0, 9, 9], [1, 0, 9], [1, 1, 0]], dtype=float)
    inst = Instance([[0, 0]], [[1, 0], [2, 0]], travel_costs=m, name="m")
    ax = plot_solution(inst, Solution([[0, 1]]))
    assert ax.get_title() == "m: total cost 18.0 (travel costs from matrix)"
    with pytest.raises(InputError) as e:
        plot_solution(Instance(1, 2, travel_costs=m), Solution([[0, 1]]))
    assert e.value.field == "travel_costs"


def test_an_atsp_diagonal_filler_is_read_as_zero(tmp_path: Path) -> None:
    """Published ATSP files (br17, ftv*) put 9999 or 1e8 on the diagonal: it means nothing, so
    it is read as 0 and the file loads, with the off-diagonal entries as given."""
    m = _asym(1, 3, 3)
    filled = m.copy()
    np.fill_diagonal(filled, 9999)
    body = "\n".join(" ".join(str(int(v)) for v in row) for row in filled)
    p = tmp_path / "br.atsp"
    p.write_text("NAME: br\nTYPE: ATSP\nDIMENSION: 4\nEDGE_WEIGHT_TYPE: EXPLICIT\n"
                 f"EDGE_WEIGHT_FORMAT: FULL_MATRIX\nEDGE_WEIGHT_SECTION\n{body}\nEOF\n")
    assert np.array_equal(read_instance(p).travel_costs, m)


@pytest.mark.parametrize("kind", ["euclidean", "euc_2d", "ceil_2d", "att", "geo", "manhattan",
                                  "matrix"])
def test_leg_costs_are_the_full_matrix_entries(kind: str) -> None:
    """Instance.leg_costs reads, pair by pair, exactly what full_costs holds (0 on the
    diagonal, geo included), for index arrays that broadcast."""
    from mrta_opt import uniform
    base = uniform(9, 3, seed=4)
    inst = (base.with_(robots=3, tasks=9, travel_costs=_asym(3, 9, 4)) if kind == "matrix"
            else base.with_(robots=base.robots * 0.5, tasks=base.tasks * 0.5,
                            travel_costs=kind))
    full = inst.full_costs()
    n = len(full)
    idx = np.arange(n)
    assert np.array_equal(inst.leg_costs(idx[:, None], idx[None, :]), full)
    rng = np.random.default_rng(0)
    a, b = rng.integers(0, n, 50), rng.integers(0, n, 50)
    assert np.array_equal(inst.leg_costs(a, b), full[a, b])
