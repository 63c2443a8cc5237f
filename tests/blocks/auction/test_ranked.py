"""The two cheapest insertions CBBA's bundle phase keeps (blocks/auction/ranked.py): after any
sequence of insertions, the same floats and positions as a rescan, ties included."""

from __future__ import annotations

import numpy as np
import pytest

from mrta_opt import Instance, uniform
from mrta_opt.blocks.auction.insertion import (
    RouteCosts,
    insert_task,
    insertion_delta,
    refresh_row,
)
from mrta_opt.blocks.auction.ranked import refresh_two, update_two


def _instance(kind: str, closed: bool) -> Instance:
    base = uniform(40, 2, 5, return_to_start=closed)
    if kind == "symmetric":
        return base
    m = base.full_costs()
    if kind == "asymmetric":
        m = m * np.random.default_rng(5).uniform(1.0, 3.0, m.shape)
    else:  # few distinct whole costs: many insertions of equal cost, ties to the position
        m = np.floor(m / 25.0)
    np.fill_diagonal(m, 0.0)
    return Instance(2, 40, travel_costs=m, return_to_start=closed)


def _second_by_brute_force(c: RouteCosts, path: np.ndarray, n: int, u: int) -> tuple[float, int]:
    """The second of every position's insertion cost, in the order (cost, position)."""
    return sorted((insertion_delta(1, u, q, path, n, c.legs, c.closed), q)
                  for q in range(n + 1))[1]


@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize("kind", ["symmetric", "asymmetric", "ties"])
def test_the_two_entries_equal_a_rescan_to_the_bit(kind: str, closed: bool) -> None:
    """Insert tasks one by one (at the best place or anywhere); after each, update_two's
    cheapest insertion is refresh_row's (same float, same position) and, where it says the
    second is known, refresh_two's second, itself the second of all positions by brute force."""
    inst = _instance(kind, closed)
    c = RouteCosts.of(inst)
    n_t = inst.n_tasks
    rng = np.random.default_rng(2)
    path = np.full(n_t, -1, dtype=np.int64)
    skip = np.zeros(n_t, dtype=bool)
    value, pos = np.empty(n_t), np.zeros(n_t, dtype=np.int64)
    second, pos2, has2 = np.empty(n_t), np.zeros(n_t, dtype=np.int64), np.zeros(n_t, bool)
    refresh_two(1, path, 0, skip, value, pos, second, pos2, has2, c.legs, c.closed)
    known = 0
    for n, task in enumerate(rng.permutation(n_t)[:30]):
        p = int(pos[task]) if n % 3 else int(rng.integers(0, n + 1))
        insert_task(path, n, p, int(task))
        skip[task] = True
        update_two(1, path, n + 1, p, skip, value, pos, second, pos2, has2, c.legs, c.closed)
        fresh_v, fresh_p = np.empty(n_t), np.zeros(n_t, dtype=np.int64)
        refresh_row(1, path, n + 1, skip, fresh_v, fresh_p, c.legs, c.closed)
        f2v, f2p = np.empty(n_t), np.zeros(n_t, dtype=np.int64)
        f1v, f1p, fh = np.empty(n_t), np.zeros(n_t, dtype=np.int64), np.zeros(n_t, bool)
        refresh_two(1, path, n + 1, skip, f1v, f1p, f2v, f2p, fh, c.legs, c.closed)
        open_ = ~skip
        assert np.array_equal(value[open_], fresh_v[open_])
        assert np.array_equal(pos[open_], fresh_p[open_])
        assert np.array_equal(f1v[open_], fresh_v[open_]) and np.array_equal(f1p[open_],
                                                                            fresh_p[open_])
        sure = open_ & has2
        known += int(sure.sum())
        assert np.array_equal(second[sure], f2v[sure]) and np.array_equal(pos2[sure], f2p[sure])
        for u in np.flatnonzero(sure)[:3]:
            v2, q2 = _second_by_brute_force(c, path, n + 1, int(u))
            assert (second[u], pos2[u]) == (v2, q2)
    assert known > 0  # the seconds were checked, not only the cheapest
