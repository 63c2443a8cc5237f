"""Separation on the sparse support of the bound LP, without any ``N_t x N_t`` array.

:func:`sparse_cut_candidates` finds violated rounded capacity / DFJ and weighted capacity sets
of an LP point given as an arc list: connected components (scipy.sparse.csgraph) of the support
at several thresholds, a compiled greedy growth from every task (rounded and weighted
violations of every prefix, :func:`.kernels.greedy_grow`), and minimum cuts on the sparse
support (the most violated fractional cut of each family exactly, plus seeded ones).
:func:`blossom_candidates` is the odd-component heuristic for 2-matching combs.
:func:`separate` is one round of the LP's separation: the candidates not in the LP yet, most
violated first, and the closed-route pair rows, separated exactly. A set of more than
``max(100, 4 L_t)`` tasks is added only when a whole entry is missing (violation >= 0.99, two
per round): such rows made the dual simplex several times slower for a bound 0.03% higher
(3,000 tasks).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray
from scipy.sparse.csgraph import breadth_first_order, connected_components, maximum_flow

from mrta_opt.blocks.exact.bound.arcs import W, Y
from mrta_opt.blocks.exact.bound.kernels import greedy_grow
from mrta_opt.blocks.exact.bound.lp import SET, WEIGHTED, SparseLP

__all__ = ["blossom_candidates", "separate", "sparse_cut_candidates"]

#: Arcs at most this are not in the LP support.
_EPS = 1e-6
#: A cut is violated when it is by more than this.
_VIOL_TOL = 1e-4
#: Sets above this many tasks (or ``4 L_t``) need a whole entry missing to be added.
_BIG_SET = 100
_F64 = np.float64
_I64 = np.int64


def _required(size: NDArray[_I64], cap: int) -> NDArray[_I64]:
    return np.maximum(1, -(-size // cap))


def sparse_cut_candidates(n: int, tails: NDArray[_I64], heads: NDArray[_I64],
                          vals: NDArray[_F64], depot_in: NDArray[_F64], cap: int, *,
                          weighted: bool, tol: float = _VIOL_TOL,
                          thresholds: Sequence[float] = (_EPS, 0.3, 0.5, 0.7, 0.999),
                          max_size: int | None = None, flow_seeds: int = 8,
                          seed_offset: int = 0) -> list[tuple[float, int, NDArray[_I64]]]:
    """Violated rounded capacity / DFJ (kind 0) and weighted capacity (kind 1) cuts of an LP
    point given sparsely: task arcs ``tails -> heads`` with values ``vals``, and the flow from
    the starts into each task ``depot_in``.

    Candidate sets are the connected components of the support graph whose arcs carry at least
    each threshold; the prefixes of a greedy growth from every task (compiled); and minimum
    cuts (:func:`_flow_sets`): one unseeded max-flow per capacity family, which finds the most
    violated *fractional* cut exactly, split into its support components, plus ``flow_seeds``
    seeded ones per family (and for DFJ). Returns ``(violation, kind, sorted members)``, most
    violated first, each set once per kind; violations are measured on arcs above ``1e-6``.
    """
    keep = vals > _EPS
    tails, heads, vals = tails[keep], heads[keep], vals[keep]
    if n < 2 or len(tails) == 0:
        return []
    capped = cap < n
    weighted = weighted and capped and cap > 1
    out: dict[tuple[int, bytes], tuple[float, int, NDArray[_I64]]] = {}

    def consider(viol: float, kind: int, members: NDArray[_I64]) -> None:
        if viol > tol and 1 < len(members) < n:
            key = (kind, members.tobytes())
            if key not in out:
                out[key] = (viol, kind, members)

    for th in thresholds:
        sel = vals >= th
        if not sel.any():
            continue
        g = sp.coo_matrix((np.ones(int(sel.sum())), (tails[sel], heads[sel])), shape=(n, n))
        k, labels = connected_components(g, directed=True, connection="weak")
        if k <= 1:
            continue
        size = np.bincount(labels, minlength=k)
        same = labels[tails] == labels[heads]
        inside = np.bincount(labels[tails[same]], weights=vals[same], minlength=k)
        ysum = np.bincount(labels, weights=depot_in, minlength=k)
        vr = _required(size, cap) - (size - inside)
        vw = ((2.0 - cap) * size - ysum + (cap - 1.0) * inside) / cap if weighted else None
        hit = np.flatnonzero((size > 1) & ((vr > tol) | ((vw > tol) if vw is not None else False)))
        if hit.size == 0:
            continue
        order = np.argsort(labels, kind="stable")
        bounds = np.concatenate([[0], np.cumsum(size)])
        for c in hit:
            members = order[bounds[c]: bounds[c + 1]].astype(_I64)
            consider(float(vr[c]), SET, members)
            if vw is not None:
                consider(float(vw[c]), WEIGHTED, members)

    sym = sp.coo_matrix((np.concatenate([vals, vals]), (np.concatenate([tails, heads]),
                         np.concatenate([heads, tails]))), shape=(n, n)).tocsr()
    sym.sum_duplicates()
    seeds = np.flatnonzero(np.diff(sym.indptr) > 0).astype(_I64)
    if max_size is None:
        max_size = min(3 * cap + 1, 300) if capped else 150
    max_size = max(2, min(n, max_size))
    orders, best_r, viol_r, best_w, viol_w, first_r, viol_f = greedy_grow(
        sym.indptr.astype(_I64), sym.indices.astype(_I64), sym.data.astype(_F64),
        np.ascontiguousarray(depot_in, dtype=_F64), int(cap), seeds, int(max_size), _EPS)
    for si in np.flatnonzero((viol_r > tol) | (viol_w > tol) | (first_r > 0)):
        row = orders[si]
        if viol_r[si] > tol:
            consider(float(viol_r[si]), SET, np.sort(row[: best_r[si]]))
        if first_r[si] > 0 and first_r[si] != best_r[si]:
            consider(float(viol_f[si]), SET, np.sort(row[: first_r[si]]))
        if weighted and viol_w[si] > tol:
            consider(float(viol_w[si]), WEIGHTED, np.sort(row[: best_w[si]]))

    # minimum cuts: the most violated fractional cut of each family, and seeded ones
    found: list[NDArray[_I64]] = []
    step = max(1, len(seeds) // max(flow_seeds, 1))
    pick = seeds[(seed_offset % step)::step][:flow_seeds] if flow_seeds > 0 else seeds[:0]
    families: list[tuple[float | None, float, bool]] = [(None, 1.0, True)]  # DFJ: seeded only
    if capped:
        families.append((float(cap), 1.0, False))
        if weighted:
            families.append((float(cap), (cap - 1.0) / cap, False))
    for fam_cap, tw, seeded_only in families:
        runs: list[int | None] = ([] if seeded_only else [None]) + [int(v) for v in pick]
        for v in runs:
            found += _flow_sets(n, tails, heads, vals, depot_in, fam_cap, tw, v)
    if found:
        mask = np.zeros(n, dtype=bool)
        for members in found:
            mask[:] = False
            mask[members] = True
            inner = mask[tails] & mask[heads]
            ins = float(vals[inner].sum())
            sz = len(members)
            consider(max(1, math.ceil(sz / cap)) - (sz - ins), SET, members)
            if weighted:
                ys = float(depot_in[members].sum())
                consider(((2.0 - cap) * sz - ys + (cap - 1.0) * ins) / cap, WEIGHTED, members)
    return sorted(out.values(), key=lambda t: -t[0])


def _flow_sets(n: int, tails: NDArray[_I64], heads: NDArray[_I64], vals: NDArray[_F64],
               depot_in: NDArray[_F64], cap: float | None, task_weight: float,
               seed: int | None) -> list[NDArray[_I64]]:
    """The sink side of a minimum cut, split into its support components.

    The network of :func:`mrta_opt.blocks.exact.separation.flow_sets` on the sparse support:
    source (the starts merged) to each task with the flow from the starts, the task arcs with
    their values (times ``task_weight``), and each task to the sink with ``1 / cap`` (``0`` for
    DFJ). A cut whose sink side is ``S`` costs ``in(S) + (N_t - |S|) / cap``, so without a seed
    the minimum cut is the most violated fractional capacity cut (or nothing, ``S`` empty); with
    a seed, whose sink arc is made uncuttable, the most violated one containing it.
    """
    s, t = n, n + 1
    # scipy's max-flow wants int32: the uncuttable arc and the total flow stay below 2**31
    scale = min(10_000_000, (2**31 - 1) // (4 * (n + 2)))
    unit = 0 if cap is None else int(scale // cap)
    dj = np.flatnonzero(depot_in > _EPS)
    r = np.concatenate([tails, np.full(len(dj), s), np.arange(n)])
    c = np.concatenate([heads, dj, np.full(n, t)])
    w = np.concatenate([np.floor(vals * task_weight * scale), np.floor(depot_in[dj] * scale),
                        np.full(n, float(unit))]).astype(np.int64)
    if seed is not None:
        w[len(tails) + len(dj) + seed] = scale * (n + 2)
    keep = w > 0
    g = sp.csr_matrix((w[keep].astype(np.int32), (r[keep], c[keep])), shape=(n + 2, n + 2))
    g.sum_duplicates()
    res = maximum_flow(g, s, t, method="dinic")
    residual = (g - res.flow).tocsr()
    residual.data = (residual.data > 0).astype(np.int8)
    residual.eliminate_zeros()
    reach = np.zeros(n + 2, dtype=bool)
    reach[breadth_first_order(residual, s, directed=True, return_predecessors=False)] = True
    members = np.flatnonzero(~reach[:n]).astype(_I64)
    if len(members) < 2 or len(members) >= n:
        return []
    inner = np.zeros(n, dtype=bool)
    inner[members] = True
    sel = inner[tails] & inner[heads]
    g2 = sp.coo_matrix((np.ones(int(sel.sum())), (tails[sel], heads[sel])), shape=(n, n))
    _, labels = connected_components(g2, directed=True, connection="weak")
    lab = labels[members]
    out = [members]
    if len(np.unique(lab)) > 1:
        order = np.argsort(lab, kind="stable")
        cuts = np.flatnonzero(np.diff(lab[order])) + 1
        out += [np.sort(members[p]) for p in np.split(order, cuts) if len(p) > 1]
    return out


def blossom_candidates(n: int, tails: NDArray[_I64], heads: NDArray[_I64], vals: NDArray[_F64],
                       tol: float = _VIOL_TOL) -> list[tuple[float, NDArray[_I64], NDArray[_I64]]]:
    """Violated blossom (2-matching comb) inequalities ``x(A(H)) + x~(F) <= |H| + (|F| - 1)/2``.

    ``x~(e) = x[a, b] + x[b, a]`` for an edge ``e = {a, b}``; ``H`` is a set of tasks and ``F``
    an odd set of at least three task-task edges with one end in ``H``. Valid because every
    task has degree 2 in the graph of a route set with the starts and route ends merged into
    one depot (entered once, left once), so ``x(delta(H)) = 2|H| - 2 x(A(H))`` is even, and
    an edge is used at most once: if every edge of ``F`` is used, ``delta(H)`` has another
    edge; that is ``x(delta(H) - F) - x~(F) >= 1 - |F|``, rewritten through the degrees.

    Handles are the connected components of the graph of fractional edges (Padberg and Hong's
    odd-component heuristic); for each, ``F`` holds the crossing edges above 1/2, the one
    nearest 1/2 toggled when that count is even, which is the most violated choice for the
    handle. Returns ``(violation, H, F as a (k, 2) array)``, most violated first.
    """
    keep = vals > _EPS
    tails, heads, vals = tails[keep], heads[keep], vals[keep]
    if n < 4 or len(tails) == 0:
        return []
    lo_, hi_ = np.minimum(tails, heads), np.maximum(tails, heads)
    key, inv = np.unique(lo_ * n + hi_, return_inverse=True)
    w = np.bincount(inv, weights=vals)
    ea, eb = key // n, key % n
    frac = (w > _EPS) & (w < 1.0 - _EPS)
    if not frac.any():
        return []
    g = sp.coo_matrix((np.ones(int(frac.sum())), (ea[frac], eb[frac])), shape=(n, n))
    k, labels = connected_components(g, directed=False)
    size = np.bincount(labels, minlength=k)
    la, lb = labels[ea], labels[eb]
    inside = np.bincount(labels[tails[labels[tails] == labels[heads]]],
                         weights=vals[labels[tails] == labels[heads]], minlength=k)
    cross = np.flatnonzero(la != lb)
    # each crossing edge, once per end whose component is a candidate handle
    comp = np.concatenate([la[cross], lb[cross]])
    edge = np.concatenate([cross, cross])
    ok = size[comp] >= 2
    comp, edge = comp[ok], edge[ok]
    order = np.lexsort((edge, comp))
    comp, edge = comp[order], edge[order]
    out: list[tuple[float, NDArray[_I64], NDArray[_I64]]] = []
    if len(comp) == 0:
        return out
    starts = np.flatnonzero(np.concatenate([[True], comp[1:] != comp[:-1]]))
    ends = np.concatenate([starts[1:], [len(comp)]])
    member_order = np.argsort(labels, kind="stable")
    mstart = np.concatenate([[0], np.cumsum(size)])
    for q0, q1 in zip(starts, ends, strict=True):
        c = int(comp[q0])
        es = edge[q0:q1]
        we = w[es]
        take = we > 0.5
        if int(take.sum()) % 2 == 0:
            t = int(np.argmin(np.abs(we - 0.5)))
            take[t] = not take[t]
        if int(take.sum()) < 3:
            continue
        viol = float(inside[c]) - float(size[c]) + float((we[take] - 0.5).sum()) + 0.5
        if viol > tol:
            members = np.sort(member_order[mstart[c]: mstart[c + 1]]).astype(_I64)
            teeth = np.stack([ea[es[take]], eb[es[take]]], axis=1).astype(_I64)
            out.append((viol, members, teeth))
    return sorted(out, key=lambda t: -t[0])


#: Up to this many tasks the loads' rounded cuts are separated too (on a dense ``N_t x N_t``
#: copy of the task arcs' values).
_LOAD_SEP_MAX = 2000


def _load_sets(lp: SparseLP, values: NDArray[_F64], limit: int
               ) -> list[tuple[int, NDArray[_I64]]]:
    """Violated rounded capacity cuts with demands (:func:`.separation.load_sets`' greedy
    growth), scored by :meth:`.lp.SparseLP.required`."""
    from mrta_opt.blocks.exact.separation import load_sets

    assert lp.loads is not None
    n = lp.n
    xc = lp.x_cols
    xt = np.zeros((n, n))
    np.add.at(xt, (lp.ct[xc], lp.chd[xc]), values[xc])
    found: list[tuple[float, NDArray[_I64]]] = []
    for mem in load_sets(xt, *lp.loads):
        if (SET, mem.tobytes()) in lp.cut_keys:
            continue
        viol = lp.required(mem) - (len(mem) - float(xt[np.ix_(mem, mem)].sum()))
        if viol > _VIOL_TOL:
            found.append((viol, mem))
    found.sort(key=lambda t: -t[0])
    return [(SET, m) for _, m in found[:limit]]


def separate(lp: SparseLP, values: NDArray[_F64], limit: int) -> tuple[
        list[tuple[int, NDArray[_I64]]], list[tuple[int, int]],
        list[tuple[NDArray[_I64], NDArray[_I64]]]]:
    """One separation round at the LP point ``values``: up to ``limit`` new set and weighted
    cuts (:func:`sparse_cut_candidates`; harder with ``lp.effort``), up to ``limit`` blossoms,
    and the violated closed-route pair rows ``(j, h)``. Counts the round in ``lp.n_sep``."""
    n, cap = lp.n, lp.cap
    if len(values) < len(lp.ck):  # columns added since the solve are at 0
        values = np.concatenate([values, np.zeros(len(lp.ck) - len(values))])
    ycols = lp.y_cols
    depot_in = np.bincount(lp.chd[ycols], weights=values[ycols],
                           minlength=n).astype(_F64)
    sets: list[tuple[int, NDArray[_I64]]] = []
    if cap > 1 and n > 1 and limit > 0:
        xc = lp.x_cols
        cands = sparse_cut_candidates(n, lp.ct[xc], lp.chd[xc], values[xc], depot_in,
                                      cap, weighted=True, seed_offset=lp.n_sep,
                                      flow_seeds=8 * 4 ** lp.effort,
                                      max_size=None if lp.effort == 0 else min(n, 600))
        lp.n_sep += 1
        # a cut row has about k |S| entries, and big sets made the dual simplex slow for
        # little gain (3,000 tasks: sets above 100 tasks lifted the bound by 0.03% and
        # took 5x the LP time), so a big set needs a whole entry missing, two per round
        big = max(_BIG_SET, 4 * cap) if cap < n else _BIG_SET
        n_big = 0
        for viol, kd, mem in cands:
            if (kd, mem.tobytes()) in lp.cut_keys:
                continue
            if len(mem) > big:
                if viol < 0.99 or n_big >= 2:
                    continue
                n_big += 1
            sets.append((kd, mem))
            if len(sets) >= limit:
                break
    if lp.loads is not None and 1 < n <= _LOAD_SEP_MAX and len(sets) < limit:
        sets += _load_sets(lp, values, limit - len(sets))
    blossoms: list[tuple[NDArray[_I64], NDArray[_I64]]] = []
    if cap > 1 and n > 3 and limit > 0:
        xc = lp.x_cols
        for _, hnd, teeth in blossom_candidates(n, lp.ct[xc], lp.chd[xc], values[xc]):
            blossoms.append((hnd, teeth))
            if len(blossoms) >= limit:
                break
    pairs: list[tuple[int, int]] = []
    if lp.closed and lp.na > 1:
        wc = np.flatnonzero((lp.ck == W) & (values[: len(lp.ck)] > _EPS))
        if wc.size:
            j, hh = lp.ct[wc], lp.chd[wc]
            ysel = lp.present(Y, hh, j)
            yval = np.zeros(len(wc))
            if ysel.any():
                ykeys = lp.ct[ycols] * n + lp.chd[ycols]
                order = np.argsort(ykeys)
                pos = np.searchsorted(ykeys[order], hh[ysel] * n + j[ysel])
                yval[ysel] = values[ycols[order[pos]]]
            lhs = depot_in[j] - yval + values[wc]
            hit = np.flatnonzero(lhs > 1.0 + _VIOL_TOL)
            hit = hit[np.argsort(-lhs[hit], kind="stable")][:limit]
            pairs = [(int(j[q]), int(hh[q])) for q in hit]
    return sets, pairs, blossoms
