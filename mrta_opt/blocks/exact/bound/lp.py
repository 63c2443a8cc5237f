"""The sparse bound LP in HiGHS: its arc columns and its rows, added and deleted in rounds.

The LP relaxation of the routing formulation of :mod:`mrta_opt.blocks.exact.routing.model`
(two-index arcs, all starts merged for the cuts), on a *sparse* arc set (the first one is
:mod:`.start`'s; :mod:`.pricing` adds the missing arcs of negative reduced cost). Columns are
``(kind, tail, head)`` of :mod:`.arcs`, all in ``[0, 1]``.

Rows: enter each task once (dual ``u_j``), leave it once (``v_j``), leave each start at most
once (``s_i``), closed routes come back as often as they leave each start (``b_i``), the fleet
row ``ceil(N_t / L_t) <= y(all) <= N_a`` (``f``), and cuts:

* rounded capacity / DFJ (:data:`SET`), for a task set ``S`` with
  ``r(S) = max(1, ceil(|S| / L_t))`` (with loads, :meth:`SparseLP.required`, also
  ``ceil(d_k(S) / Q_k)`` per dimension): "routes enter ``S`` at least ``r(S)`` times", written in
  whichever of three equivalent forms (equivalent through the degree equations, on the full
  arc set too) has the fewest entries: *inside* (:data:`INSIDE`) ``x(A(S)) <= |S| - r(S)``
  (holds ``x[a, b]`` iff ``a, b in S``), *entering* (:data:`ENTER`)
  ``y(starts, S) + x(S', S) >= r(S)``, or *leaving* (:data:`LEAVE`)
  ``x(S, S') + ends(S) >= r(S)``;
* weighted capacity (:data:`WEIGHTED`, the depot-weighted family of the routing model): inside
  ``y(starts, S) - (L_t - 1) x(A(S)) >= (2 - L_t)|S|`` or entering
  ``L_t y(starts, S) + (L_t - 1) x(S', S) >= |S|``;
* blossoms (:data:`BLOSSOM`, 2-matching combs, :func:`.cuts.blossom_candidates`), inside form:
  ``x(A(H)) + x~(F) <= |H| + (|F| - 1) / 2``, every tooth arc kept as a column both ways;
* closed routes only: ``sum_{i != h} y[i, j] + w[j, h] <= 1`` (a one-task route returns to its
  own start; "pair rows").

Every column added gets its entries in every cut row present, and every cut row its entries on
every column present, so the LP is always the restriction of one full-arc LP to its columns
(what :mod:`.pricing`'s certificate needs). Cut rows that stay slack with a zero dual are
deleted (:meth:`SparseLP.purge`; the LP stays a relaxation).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from mrta_opt.blocks.exact.bound.arcs import ArcCosts, W, X, Y, Z
from mrta_opt.blocks.exact.bound.kernels import arc_cut_codes, inside_counts, row_entries
from mrta_opt.blocks.exact.highs import new_highs, threads_for
from mrta_opt.core.instance import Instance

__all__ = ["BLOSSOM", "ENTER", "INSIDE", "LEAVE", "SET", "WEIGHTED", "SparseLP"]

#: The cut families: rounded capacity / DFJ, weighted capacity, blossom.
SET, WEIGHTED, BLOSSOM = 0, 1, 2
#: The form a cut row is written in (its set's arcs inside, entering, or leaving it).
INSIDE, ENTER, LEAVE = 0, 1, 2
_F64 = np.float64
_I64 = np.int64


def _expand(ptr: NDArray[_I64], data: NDArray[_I64],
            q: NDArray[_I64]) -> tuple[NDArray[_I64], NDArray[_I64]]:
    """``(p, data[k])`` for every ``k`` in the CSR row ``q[p]``."""
    cnt = ptr[q + 1] - ptr[q]
    total = int(cnt.sum())
    if total == 0:
        return np.zeros(0, dtype=_I64), np.zeros(0, dtype=_I64)
    rep = np.repeat(np.arange(len(q), dtype=_I64), cnt)
    offs = np.arange(total, dtype=_I64) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    return rep, data[ptr[q][rep] + offs]


def _csr(keys: NDArray[_I64], n: int, data: NDArray[_I64]) -> tuple[NDArray[_I64], NDArray[_I64]]:
    order = np.argsort(keys, kind="stable")
    ptr = np.zeros(n + 1, dtype=_I64)
    np.cumsum(np.bincount(keys, minlength=n), out=ptr[1:])
    return ptr, data[order]


class SparseLP:
    """The sparse routing LP in HiGHS, its columns and its cut rows.

    Pricing (:func:`.pricing.price`) and separation (:func:`.cuts.separate`) read its
    attributes: the columns ``ck``, ``ct``, ``chd`` (kind, tail, head), the cut rows
    ``cut_kind``, ``cut_form``, ``cut_mem`` with the per-task lists ``tc_ptr``, ``tc_ids``, the
    closed-route pair rows ``pr_j``, ``pr_h``, and the row bounds ``row_lo``, ``row_hi``.
    """

    def __init__(self, instance: Instance, scale: float, threads: int,
                 loads: tuple[NDArray[_F64], NDArray[_F64]] | None = None) -> None:
        self.n = n = instance.n_tasks
        self.na = na = instance.n_robots
        self.cap = instance.cap
        # (demand (N_t, D), largest capacity (D,)): the rounded cuts count the loads too
        self.loads = loads
        self.closed = instance.return_to_start
        self.costs = costs = ArcCosts(instance, scale)
        if scale == 1.0:
            self.rt = np.asarray(instance.robot_task, dtype=_F64)
        elif instance.is_euclidean:
            r = np.ascontiguousarray(instance.robots * scale, dtype=_F64)
            assert costs.pts is not None
            diff = r[:, None, :] - costs.pts[None, :, :]
            self.rt = np.hypot(diff[..., 0], diff[..., 1])
        else:
            self.rt = np.asarray(instance.robot_task, dtype=_F64) * scale  # exact: a power of 2
        # the way back from each task to each start (w arcs): rt.T unless a matrix says otherwise
        self.tr = (self.rt.T if instance.is_symmetric
                   else np.asarray(instance.task_robot, dtype=_F64) * scale)
        # nearest tasks for the first arc set: a k-d tree on the coordinates when there are
        # any (for geo a heuristic choice: which arcs start in the LP does not matter for the
        # bound), else the matrix's rows
        self.tree = cKDTree(instance.tasks) if instance.has_coordinates else None
        self.longest = max(float(self.rt.max(initial=0.0)),
                           ArcCosts.longest_task_arc(instance) * scale)
        self.row_in, self.row_out, self.row_start = 0, n, 2 * n
        self.row_bal = 2 * n + na
        self.row_fleet = 2 * n + na + (na if self.closed else 0)
        self.n_base = self.row_fleet + 1
        fleet = self.required(np.arange(n, dtype=_I64))
        lo = np.concatenate([np.ones(2 * n), np.zeros(na), np.zeros(na if self.closed else 0),
                             [float(fleet)]])
        hi = np.concatenate([np.ones(2 * n), np.ones(na), np.zeros(na if self.closed else 0),
                             [float(na)]])
        self.row_lo, self.row_hi = lo, hi
        self.h = h = new_highs()
        h.setOptionValue("threads", threads_for(threads))
        h.setOptionValue("random_seed", 0)
        none_i = np.zeros(0, dtype=np.int32)
        h.addRows(len(lo), lo, hi, 0, none_i, none_i, np.zeros(0))
        # columns (kind, tail, head); x keys a*n+b, y keys i*n+j, w keys j*na+i, sorted
        self.ck = np.zeros(0, dtype=np.int8)
        self.ct = np.zeros(0, dtype=_I64)
        self.chd = np.zeros(0, dtype=_I64)
        self.keys = {Y: np.zeros(0, dtype=_I64), X: np.zeros(0, dtype=_I64),
                     W: np.zeros(0, dtype=_I64)}
        # cuts: kind, members, row
        self.cut_kind: list[int] = []
        self.cut_mem: list[NDArray[_I64]] = []
        self.cut_teeth: list[NDArray[_I64] | None] = []
        self.cut_form: list[int] = []
        self.cut_key: list[tuple[int, bytes]] = []
        self.cut_born: list[int] = []
        self.pr_born = np.zeros(0, dtype=_I64)
        self.tooth_col = np.zeros(0, dtype=_I64)
        self.tooth_cut = np.zeros(0, dtype=_I64)
        self.cut_keys: set[tuple[int, bytes]] = set()
        self.tc_ptr = np.zeros(n + 1, dtype=_I64)
        self.tc_ids = np.zeros(0, dtype=_I64)
        self.cut_rows = np.zeros(0, dtype=_I64)
        # closed-route pair rows (j, h)
        self.pr_j = np.zeros(0, dtype=_I64)
        self.pr_h = np.zeros(0, dtype=_I64)
        self.pr_rows = np.zeros(0, dtype=_I64)
        self.pr_keys: set[int] = set()
        self.n_priced = 0
        self.n_sep = 0
        self.effort = 0  # separation effort level: raised when nothing more is found
        self.row_value: NDArray[_F64] | None = None

    def required(self, members: NDArray[_I64]) -> int:
        """``r(S) = max(1, ceil(|S| / L_t))``, and with :attr:`loads` at least
        ``ceil(d_k(S) / Q_k)`` in each dimension: how many routes must enter ``S``."""
        r = max(1, math.ceil(len(members) / self.cap))
        if self.loads is not None and len(members):
            demand, widest = self.loads
            with np.errstate(divide="ignore", invalid="ignore"):
                need = np.where(widest > 0, demand[members].sum(axis=0) / widest, 0.0)
            r = max(r, int(np.ceil(need.max(initial=0.0))))
        return r

    # -- columns --------------------------------------------------------------------------------
    def _key(self, kind: int, tail: NDArray[_I64], head: NDArray[_I64]) -> NDArray[_I64]:
        if kind == W:
            return tail * self.na + head
        return tail * self.n + head

    def present(self, kind: int, tail: NDArray[_I64], head: NDArray[_I64]) -> NDArray[np.bool_]:
        keys, q = self.keys[kind], self._key(kind, tail, head)
        pos = np.searchsorted(keys, q)
        pos = np.minimum(pos, max(len(keys) - 1, 0))
        return (keys[pos] == q) if len(keys) else np.zeros(len(q), dtype=bool)

    def col_cost(self, kind: NDArray[np.int8], tail: NDArray[_I64],
                 head: NDArray[_I64]) -> NDArray[_F64]:
        cost = np.zeros(len(kind))
        m = kind == Y
        cost[m] = self.rt[tail[m], head[m]]
        m = kind == X
        cost[m] = self.costs.pairs(tail[m], head[m])
        m = kind == W
        cost[m] = self.tr[tail[m], head[m]]
        return cost

    def add_columns(self, kind: NDArray[np.int8], tail: NDArray[_I64], head: NDArray[_I64],
                    initial: bool = False) -> int:
        """Add arc columns (deduplicated, skipping present ones) with all their row entries."""
        if len(kind) == 0:
            return 0
        parts_k, parts_t, parts_h = [], [], []
        for kd in (Y, X, Z, W):
            m = kind == kd
            if not m.any():
                continue
            t, hd = tail[m], head[m]
            if kd == Z:
                key = np.unique(t)
                done = np.isin(key, self.ct[self.ck == Z])
                t = key[~done]
                hd = np.full(len(t), -1, dtype=_I64)
            else:
                key, first = np.unique(self._key(kd, t, hd), return_index=True)
                t, hd = t[first], hd[first]
                keep = ~self.present(kd, t, hd)
                t, hd, key = t[keep], hd[keep], key[keep]
                self.keys[kd] = np.union1d(self.keys[kd], key)
            parts_k.append(np.full(len(t), kd, dtype=np.int8))
            parts_t.append(t)
            parts_h.append(hd)
        k = np.concatenate(parts_k)
        t = np.concatenate(parts_t)
        hd = np.concatenate(parts_h)
        m = len(k)
        if m == 0:
            return 0
        c0 = len(self.ck)
        rows, cols, vals = self._column_entries(k, t, hd)
        order = np.lexsort((rows, cols))
        rows, cols, vals = rows[order], cols[order], vals[order]
        starts = np.searchsorted(cols, c0 + np.arange(m)).astype(np.int32)
        cost = self.col_cost(k, t, hd)
        status = self.h.addCols(m, cost, np.zeros(m), np.ones(m), len(rows), starts,
                                rows.astype(np.int32), vals)
        if status.name != "kOk":
            raise RuntimeError(f"HiGHS addCols failed: {status}")
        self.ck = np.concatenate([self.ck, k])
        self.ct = np.concatenate([self.ct, t])
        self.chd = np.concatenate([self.chd, hd])
        self._index_columns()
        if not initial:
            self.n_priced += m
        assert len(self.ck) == c0 + m
        return m

    def _index_columns(self) -> None:
        n = self.n
        xm = np.flatnonzero(self.ck == X)
        self.x_cols = xm
        self.x_ptr, self.x_by_tail = _csr(self.ct[xm], n, xm)
        self.x_head_by_tail = self.chd[self.x_by_tail]
        self.in_ptr, self.x_by_head = _csr(self.chd[xm], n, xm)
        self.x_tail_by_head = self.ct[self.x_by_head]
        ym = np.flatnonzero(self.ck == Y)
        self.y_cols = ym
        self.y_ptr, self.y_by_head = _csr(self.chd[ym], n, ym)
        em = np.flatnonzero((self.ck == Z) | (self.ck == W))
        self.end_ptr, self.end_by_tail = _csr(self.ct[em], n, em)

    def _column_entries(self, k: NDArray[np.int8], t: NDArray[_I64],
                        hd: NDArray[_I64]) -> tuple[NDArray[_I64], NDArray[_I64], NDArray[_F64]]:
        c0 = len(self.ck)
        rr: list[NDArray[_I64]] = []
        cc: list[NDArray[_I64]] = []
        vv: list[NDArray[_F64]] = []

        def put(cols: NDArray[_I64], rows: NDArray[_I64], val: float | NDArray[_F64]) -> None:
            rr.append(np.asarray(rows, dtype=_I64))
            cc.append(c0 + np.asarray(cols, dtype=_I64))
            vv.append(np.broadcast_to(np.asarray(val, dtype=_F64), (len(rows),)).copy())

        cut_kind = np.array(self.cut_kind, dtype=_I64)
        cut_form = np.array(self.cut_form, dtype=_I64)
        cap = self.cap
        # y[i, j]: i = t, j = hd
        p = np.flatnonzero(k == Y)
        if p.size:
            put(p, self.row_in + hd[p], 1.0)
            put(p, self.row_start + t[p], 1.0)
            if self.closed:
                put(p, self.row_bal + t[p], 1.0)
            put(p, np.full(p.size, self.row_fleet), 1.0)
            if len(cut_kind):
                q, cid = _expand(self.tc_ptr, self.tc_ids, hd[p])
                val = self.y_coef(cut_kind[cid], cut_form[cid])
                nz = val != 0
                put(p[q[nz]], self.cut_rows[cid[nz]], val[nz])
            if len(self.pr_j):
                pr_ptr, pr_ids = _csr(self.pr_j, self.n, np.arange(len(self.pr_j), dtype=_I64))
                q, pid = _expand(pr_ptr, pr_ids, hd[p])
                ok = self.pr_h[pid] != t[p[q]]
                put(p[q[ok]], self.pr_rows[pid[ok]], 1.0)
        p = np.flatnonzero(k == X)
        if p.size:
            put(p, self.row_in + hd[p], 1.0)
            put(p, self.row_out + t[p], 1.0)
            if len(cut_kind):
                q, cid, code = arc_cut_codes(t[p], hd[p], self.tc_ptr, self.tc_ids)
                kd, fm = cut_kind[cid], cut_form[cid]
                val = np.zeros(len(q))
                both = (code == 0) & (fm == INSIDE)
                val[both] = np.where(kd[both] == WEIGHTED, -(cap - 1.0), 1.0)
                enter = (code == 1) & (fm == ENTER)
                val[enter] = np.where(kd[enter] == WEIGHTED, cap - 1.0, 1.0)
                val[(code == 2) & (fm == LEAVE)] = 1.0
                nz = val != 0
                put(p[q[nz]], self.cut_rows[cid[nz]], val[nz])
        leave_rows = self._leave_rows(cut_form)
        p = np.flatnonzero(k == Z)
        if p.size:
            put(p, self.row_out + t[p], 1.0)
            if leave_rows is not None:
                q, cid = _expand(self.tc_ptr, self.tc_ids, t[p])
                ok = cut_form[cid] == LEAVE
                put(p[q[ok]], self.cut_rows[cid[ok]], 1.0)
        p = np.flatnonzero(k == W)  # w[j, i]: j = t, i = hd
        if p.size:
            put(p, self.row_out + t[p], 1.0)
            put(p, self.row_bal + hd[p], -1.0)
            if leave_rows is not None:
                q, cid = _expand(self.tc_ptr, self.tc_ids, t[p])
                ok = cut_form[cid] == LEAVE
                put(p[q[ok]], self.cut_rows[cid[ok]], 1.0)
            if len(self.pr_j):
                pk = self.pr_j * self.na + self.pr_h
                order = np.argsort(pk)
                q = t[p] * self.na + hd[p]
                pos = np.minimum(np.searchsorted(pk[order], q), len(pk) - 1)
                hit = pk[order][pos] == q
                put(p[hit], self.pr_rows[order[pos[hit]]], 1.0)
        return np.concatenate(rr), np.concatenate(cc), np.concatenate(vv)

    def y_coef(self, kind: NDArray[_I64], form: NDArray[_I64]) -> NDArray[_F64]:
        """Coefficient of a start arc into a cut's set: 1 (set, entering form), ``L_t``
        (weighted, entering form), 1 (weighted, inside form), else 0."""
        val = np.zeros(len(kind))
        val[(kind == SET) & (form == ENTER)] = 1.0
        val[(kind == WEIGHTED) & (form == ENTER)] = float(self.cap)
        val[(kind == WEIGHTED) & (form == INSIDE)] = 1.0
        return val

    @staticmethod
    def _leave_rows(cut_form: NDArray[_I64]) -> NDArray[_I64] | None:
        hit = np.flatnonzero(cut_form == LEAVE)
        return hit if hit.size else None

    # -- cut rows -------------------------------------------------------------------------------
    def add_cuts(self, sets: Sequence[tuple[int, NDArray[_I64]]],
                 pairs: Sequence[tuple[int, int]] = (),
                 blossoms: Sequence[tuple[NDArray[_I64], NDArray[_I64]]] = ()) -> int:
        """Add set cuts ``(kind, sorted members)``, closed-route pair rows ``(j, h)`` and
        blossoms ``(handle, teeth)``; both directions of every tooth become columns first, so
        that no missing arc ever has a tooth coefficient."""
        new: list[tuple[int, NDArray[_I64], NDArray[_I64] | None, tuple[int, bytes]]] = []
        for kd0, mem0 in sets:
            key = (kd0, mem0.tobytes())
            if key not in self.cut_keys:
                new.append((kd0, mem0, None, key))
        for hnd, th in blossoms:
            key = (BLOSSOM, hnd.tobytes() + b"|" + th.tobytes())
            if key not in self.cut_keys:
                new.append((BLOSSOM, hnd, th, key))
        new_pairs = [(j, hh) for j, hh in pairs if j * self.na + hh not in self.pr_keys]
        if not new and not new_pairs:
            return 0
        teeth_all = [t for _, _, t, _ in new if t is not None]
        if teeth_all:
            tt = np.concatenate(teeth_all)
            both_t = np.concatenate([tt[:, 0], tt[:, 1]])
            both_h = np.concatenate([tt[:, 1], tt[:, 0]])
            self.add_columns(np.full(len(both_t), X, dtype=np.int8), both_t, both_h)
        r0 = self.h.getNumRow()
        rr: list[NDArray[_I64]] = []
        cc: list[NDArray[_I64]] = []
        vv: list[NDArray[_F64]] = []
        lo: list[float] = []
        hi: list[float] = []
        if new:
            kinds = np.array([kd for kd, _, _, _ in new], dtype=_I64)
            sizes = np.array([len(s) for _, s, _, _ in new], dtype=_I64)
            ptr = np.concatenate([[0], np.cumsum(sizes)]).astype(_I64)
            mem = np.concatenate([s for _, s, _, _ in new]).astype(_I64)
            # the sparsest of the equivalent forms (through the degree equations)
            n = self.n
            inside = inside_counts(ptr, mem, n, self.x_ptr, self.x_head_by_tail)
            owner = np.repeat(np.arange(len(new), dtype=_I64), sizes)
            indeg = np.bincount(owner, weights=np.diff(self.in_ptr)[mem], minlength=len(new))
            outdeg = np.bincount(owner, weights=np.diff(self.x_ptr)[mem], minlength=len(new))
            ydeg = np.bincount(owner, weights=np.diff(self.y_ptr)[mem], minlength=len(new))
            enddeg = np.bincount(owner, weights=np.diff(self.end_ptr)[mem], minlength=len(new))
            nnz = np.stack([inside.astype(_F64), indeg - inside + ydeg, outdeg - inside + enddeg])
            nnz[0, kinds == WEIGHTED] += ydeg[kinds == WEIGHTED]
            nnz[2, kinds != SET] = np.inf
            nnz[1, kinds == BLOSSOM] = np.inf
            forms = np.argmin(nnz, axis=0).astype(_I64)
            ci, col = row_entries(ptr, mem, forms, n, self.x_ptr, self.x_head_by_tail,
                                   self.x_by_tail, self.in_ptr, self.x_tail_by_head,
                                   self.x_by_head)
            kc, fc = kinds[ci], forms[ci]
            xval = np.ones(len(ci))
            xval[(kc == WEIGHTED) & (fc == INSIDE)] = -(self.cap - 1.0)
            xval[(kc == WEIGHTED) & (fc == ENTER)] = self.cap - 1.0
            rr.append(r0 + ci)
            cc.append(col)
            vv.append(xval)
            yc = self.y_coef(kinds[owner], forms[owner])
            sel = yc != 0
            if sel.any():
                q, ycol = _expand(self.y_ptr, self.y_by_head, mem[sel])
                rr.append(r0 + owner[sel][q])
                cc.append(ycol)
                vv.append(yc[sel][q])
            sel = forms[owner] == LEAVE
            if sel.any():
                q, ecol = _expand(self.end_ptr, self.end_by_tail, mem[sel])
                rr.append(r0 + owner[sel][q])
                cc.append(ecol)
                vv.append(np.ones(len(q)))
            cap = self.cap
            c_first = len(self.cut_kind)
            if teeth_all:
                xc = self.x_cols
                xkey = self.ct[xc] * self.n + self.chd[xc]
                xord = np.argsort(xkey)
            for qi, (kd, mem_q, th_q, key_q) in enumerate(new):
                r = self.required(mem_q)
                fq = int(forms[qi])
                if kd == SET and fq == INSIDE:
                    lo.append(-math.inf)
                    hi.append(float(len(mem_q) - r))
                elif kd == SET:  # routes enter (leave) the set at least r times
                    lo.append(float(r))
                    hi.append(math.inf)
                elif kd == WEIGHTED and fq == INSIDE:
                    lo.append(float((2 - cap) * len(mem_q)))
                    hi.append(math.inf)
                elif kd == WEIGHTED:  # L y(D, S) + (L - 1) x(S', S) >= |S|
                    lo.append(float(len(mem_q)))
                    hi.append(math.inf)
                else:
                    assert th_q is not None
                    lo.append(-math.inf)
                    hi.append(len(mem_q) + (len(th_q) - 1) / 2.0)
                    want = np.concatenate([th_q[:, 0] * self.n + th_q[:, 1],
                                           th_q[:, 1] * self.n + th_q[:, 0]])
                    tcol = xc[xord[np.searchsorted(xkey[xord], want)]]
                    assert np.array_equal(self.ct[tcol] * self.n + self.chd[tcol], want)
                    rr.append(np.full(len(tcol), r0 + qi, dtype=_I64))
                    cc.append(tcol)
                    vv.append(np.ones(len(tcol)))
                    self.tooth_col = np.concatenate([self.tooth_col, tcol])
                    self.tooth_cut = np.concatenate([self.tooth_cut,
                                                     np.full(len(tcol), c_first + qi, dtype=_I64)])
                self.cut_keys.add(key_q)
                self.cut_key.append(key_q)
                self.cut_born.append(self.n_sep)
                self.cut_kind.append(kd)
                self.cut_form.append(fq)
                self.cut_mem.append(mem_q)
                self.cut_teeth.append(th_q)
            self.cut_rows = np.concatenate([self.cut_rows,
                                            r0 + np.arange(len(new), dtype=_I64)])
        if new_pairs:
            p0 = r0 + len(new)
            pj = np.array([j for j, _ in new_pairs], dtype=_I64)
            ph = np.array([hh for _, hh in new_pairs], dtype=_I64)
            q, ycol = _expand(self.y_ptr, self.y_by_head, pj)
            ok = self.ct[ycol] != ph[q]
            rr.append(p0 + q[ok])
            cc.append(ycol[ok])
            vv.append(np.ones(int(ok.sum())))
            wk = self.ct[self.ck == W] * self.na + self.chd[self.ck == W]
            wcols = np.flatnonzero(self.ck == W)
            order = np.argsort(wk)
            pos = np.searchsorted(wk[order], pj * self.na + ph)
            rr.append(p0 + np.arange(len(new_pairs), dtype=_I64))
            cc.append(wcols[order[pos]])
            vv.append(np.ones(len(new_pairs)))
            lo += [-math.inf] * len(new_pairs)
            hi += [1.0] * len(new_pairs)
            self.pr_j = np.concatenate([self.pr_j, pj])
            self.pr_h = np.concatenate([self.pr_h, ph])
            self.pr_rows = np.concatenate([self.pr_rows,
                                           p0 + np.arange(len(new_pairs), dtype=_I64)])
            self.pr_keys.update(int(v) for v in pj * self.na + ph)
            self.pr_born = np.concatenate([self.pr_born, np.full(len(pj), self.n_sep)])
        rows = np.concatenate(rr)
        cols = np.concatenate(cc)
        vals = np.concatenate(vv)
        order = np.lexsort((cols, rows))
        rows, cols, vals = rows[order] - r0, cols[order], vals[order]
        n_new = len(lo)
        starts = np.searchsorted(rows, np.arange(n_new)).astype(np.int32)
        status = self.h.addRows(n_new, np.array(lo), np.array(hi), len(cols), starts,
                                cols.astype(np.int32), vals)
        if status.name != "kOk":
            raise RuntimeError(f"HiGHS addRows failed: {status}")
        self.row_lo = np.concatenate([self.row_lo, lo])
        self.row_hi = np.concatenate([self.row_hi, hi])
        if new:
            members = np.concatenate(self.cut_mem)
            owner = np.repeat(np.arange(len(self.cut_mem), dtype=_I64),
                              [len(s) for s in self.cut_mem])
            self.tc_ptr, self.tc_ids = _csr(members, self.n, owner)
        return n_new

    def purge(self, row_value: NDArray[_F64], row_dual: NDArray[_F64], min_age: int = 2,
              slack_tol: float = 1e-3) -> int:
        """Delete cut rows that are slack (by more than ``slack_tol``) with a zero dual and
        older than ``min_age`` separation rounds; they may come back when violated again.

        A relaxation with fewer rows is still a relaxation, so the bound stays valid; the
        basis stays valid too, since only rows with a basic slack go.
        """
        lo, hi = self.row_lo, self.row_hi
        act = row_value

        def droppable(rows: NDArray[_I64], born: NDArray[_I64]) -> NDArray[np.bool_]:
            if len(rows) == 0:
                return np.zeros(0, dtype=bool)
            slack = np.minimum(np.where(np.isinf(hi[rows]), np.inf, hi[rows] - act[rows]),
                               np.where(np.isinf(lo[rows]), np.inf, act[rows] - lo[rows]))
            return ((slack > slack_tol) & (np.abs(row_dual[rows]) < 1e-12)
                    & (self.n_sep - born >= min_age))

        drop_c = droppable(self.cut_rows, np.array(self.cut_born, dtype=_I64))
        drop_p = droppable(self.pr_rows, self.pr_born)
        n_drop = int(drop_c.sum() + drop_p.sum())
        if n_drop < max(50, self.h.getNumRow() // 20):
            return 0  # not worth a change of the model
        rows = np.sort(np.concatenate([self.cut_rows[drop_c], self.pr_rows[drop_p]]))
        status = self.h.deleteRows(len(rows), rows.astype(np.int32))
        if status.name != "kOk":
            raise RuntimeError(f"HiGHS deleteRows failed: {status}")
        keep_row = np.ones(len(lo), dtype=bool)
        keep_row[rows] = False
        new_index = np.cumsum(keep_row) - 1
        self.row_lo, self.row_hi = lo[keep_row], hi[keep_row]
        keep_c = ~drop_c
        for q in np.flatnonzero(drop_c):
            self.cut_keys.discard(self.cut_key[q])
        self.cut_rows = new_index[self.cut_rows[keep_c]]
        pick = [int(q) for q in np.flatnonzero(keep_c)]
        self.cut_kind = [self.cut_kind[q] for q in pick]
        self.cut_form = [self.cut_form[q] for q in pick]
        self.cut_mem = [self.cut_mem[q] for q in pick]
        self.cut_teeth = [self.cut_teeth[q] for q in pick]
        self.cut_key = [self.cut_key[q] for q in pick]
        self.cut_born = [self.cut_born[q] for q in pick]
        new_cid = np.cumsum(keep_c) - 1
        tk = keep_c[self.tooth_cut] if len(self.tooth_cut) else np.zeros(0, dtype=bool)
        self.tooth_col = self.tooth_col[tk]
        self.tooth_cut = new_cid[self.tooth_cut[tk]]
        if self.cut_mem:
            members = np.concatenate(self.cut_mem)
            owner = np.repeat(np.arange(len(self.cut_mem), dtype=_I64),
                              [len(m) for m in self.cut_mem])
            self.tc_ptr, self.tc_ids = _csr(members, self.n, owner)
        else:
            self.tc_ptr, self.tc_ids = np.zeros(self.n + 1, dtype=_I64), np.zeros(0, dtype=_I64)
        keep_p = ~drop_p
        for j, hh in zip(self.pr_j[drop_p], self.pr_h[drop_p], strict=True):
            self.pr_keys.discard(int(j) * self.na + int(hh))
        self.pr_rows = new_index[self.pr_rows[keep_p]]
        self.pr_j, self.pr_h = self.pr_j[keep_p], self.pr_h[keep_p]
        self.pr_born = self.pr_born[keep_p]
        return n_drop

    # -- solving ------------------------------------------------------------------------------
    def solve(self, seconds: float) -> tuple[str, float, NDArray[_F64] | None,
                                             NDArray[_F64] | None]:
        h = self.h
        # measured: HiGHS' LP time limit counts this object's run time over all runs so far
        h.setOptionValue("time_limit", float(h.getRunTime() + max(seconds, 1e-3)))
        h.run()
        status = h.modelStatusToString(h.getModelStatus())
        sol = h.getSolution()
        obj = float(h.getInfo().objective_function_value)
        duals = np.array(sol.row_dual, dtype=_F64) if sol.dual_valid else None
        values = np.array(sol.col_value, dtype=_F64) if sol.value_valid else None
        self.row_value = np.array(sol.row_value, dtype=_F64) if sol.value_valid else None
        return status, obj, values, duals
