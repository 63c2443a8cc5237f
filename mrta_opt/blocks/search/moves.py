"""The compiled moves of the min-sum local search, and its first-improvement descent.

Moves are tried only between a task ``u`` and the ``k`` nodes nearest to it (tasks, and robot
starts so that empty routes can be entered:
:func:`~mrta_opt.blocks.search.neighbours.neighbour_lists`), which keeps a sweep near-linear in
``N_t``; HGS-style timestamps skip a pair whose two routes have not changed since it was last
tried, and a task with no such pair is passed over at one look (its dirty flag). The cap
``L_t`` and, on a fleet instance, each robot's own cap, loads and skills
(:mod:`~mrta_opt.blocks.search.limits`, ``O(dimensions)`` per move) are checked before any move
is scored; with time fields an improving move is applied, its two routes' clocks checked
(``O(route length)``, only for the moves that gain) and the move undone if one is late, the
pair's next improving move tried instead. Legs are read by :func:`~mrta_opt.blocks.search.legs.leg`
(a node matrix, or computed from coordinates).

Moves (each can be switched off, for the ablation in ``benchmarks/ablate_improve.py``):

* ``relocate`` / ``oropt_inter``: a segment of 1 (resp. 2..``max_segment``) tasks moved behind
  ``v`` in another route, possibly reversed;
* ``swap`` / ``cross``: segments of 1 (resp. up to ``max_segment``) tasks exchanged between two
  routes (``cross`` is off by default: it measured neutral);
* ``two_opt_star``: the tails of two routes exchanged (``v`` then ``u`` joined);
* ``two_opt_star_rev``: the heads joined instead, ``u`` then ``v`` and ``v``'s head backwards,
  ``u``'s tail backwards at the start of ``v``'s route (this merges two routes into one);
* ``two_opt``: a stretch of one route reversed;
* ``oropt_intra``: a segment of 1..``max_segment`` tasks moved elsewhere in its own route.

The deltas of moves that reverse a stretch count only the arcs at its ends, which is exact only
when each arc costs the same both ways, so on an asymmetric instance those moves are **switched
off** (:func:`~mrta_opt.blocks.search.localsearch.search_flags`): ``two_opt``,
``two_opt_star_rev`` and the reversed variants of ``relocate``/``oropt_inter``/``swap``/
``cross``/``oropt_intra`` (the forward variants stay).
"""

from __future__ import annotations

import numba
import numpy as np

from mrta_opt.blocks.search.legs import leg, route_node
from mrta_opt.blocks.search.limits import fits, on_time, reload_route

__all__ = ["EPS", "MOVES", "descend", "index_routes", "store_route"]

#: The move families, in the order of the flag array handed to the compiled search.
MOVES: tuple[str, ...] = (
    "relocate", "oropt_inter", "swap", "cross", "two_opt_star", "two_opt", "oropt_intra",
    "two_opt_star_rev",
)
#: What a move (or a new best route set) must gain to count, in search units
#: (:func:`~mrta_opt.blocks.search.legs.search_costs` lifts micro-scale instances so that it
#: stays small against the legs).
EPS = 1e-9


@numba.njit(cache=True)
def store_route(r, buf, n, rt, rl, route_of, pos_of):
    for i in range(n):
        rt[r, i] = buf[i]
        route_of[buf[i]] = r
        pos_of[buf[i]] = i
    for i in range(n, rt.shape[1]):
        rt[r, i] = -1
    rl[r] = n


@numba.njit(cache=True)
def index_routes(rt, rl, route_of, pos_of):
    for r in range(rl.shape[0]):
        for i in range(rl[r]):
            route_of[rt[r, i]] = r
            pos_of[rt[r, i]] = i


@numba.njit(cache=True)
def _apply_exchange(ru, iu, la, ra, rv, iv, lb, rb, rt, rl, route_of, pos_of, b1, b2):
    # ru: ... pA [A] nA ...  ->  ... pA [B'] nA ...;  rv: ... v [B] nB ... -> ... v [A'] nB ...
    n = 0
    for i in range(iu):
        b1[n] = rt[ru, i]
        n += 1
    for k in range(lb):
        b1[n] = rt[rv, iv + lb - k] if rb else rt[rv, iv + 1 + k]
        n += 1
    for i in range(iu + la, rl[ru]):
        b1[n] = rt[ru, i]
        n += 1
    m = 0
    for i in range(iv + 1):
        b2[m] = rt[rv, i]
        m += 1
    for k in range(la):
        b2[m] = rt[ru, iu + la - 1 - k] if ra else rt[ru, iu + k]
        m += 1
    for i in range(iv + 1 + lb, rl[rv]):
        b2[m] = rt[rv, i]
        m += 1
    store_route(ru, b1, n, rt, rl, route_of, pos_of)
    store_route(rv, b2, m, rt, rl, route_of, pos_of)


@numba.njit(cache=True)
def _apply_tails(ru, cu, rv, cv, rt, rl, route_of, pos_of, b1, b2):
    # ru = ru[:cu+1] + rv[cv+1:], rv = rv[:cv+1] + ru[cu+1:]
    n = 0
    for i in range(cu + 1):
        b1[n] = rt[ru, i]
        n += 1
    for i in range(cv + 1, rl[rv]):
        b1[n] = rt[rv, i]
        n += 1
    m = 0
    for i in range(cv + 1):
        b2[m] = rt[rv, i]
        m += 1
    for i in range(cu + 1, rl[ru]):
        b2[m] = rt[ru, i]
        m += 1
    store_route(ru, b1, n, rt, rl, route_of, pos_of)
    store_route(rv, b2, m, rt, rl, route_of, pos_of)


@numba.njit(cache=True)
def _apply_heads(ru, iu, rv, iv, rt, rl, route_of, pos_of, b1, b2):
    # ru = ru[:iu+1] + reversed(rv[:iv+1]), rv = reversed(ru[iu+1:]) + rv[iv+1:]
    n = 0
    for i in range(iu + 1):
        b1[n] = rt[ru, i]
        n += 1
    for i in range(iv, -1, -1):
        b1[n] = rt[rv, i]
        n += 1
    m = 0
    for i in range(rl[ru] - 1, iu, -1):
        b2[m] = rt[ru, i]
        m += 1
    for i in range(iv + 1, rl[rv]):
        b2[m] = rt[rv, i]
        m += 1
    store_route(ru, b1, n, rt, rl, route_of, pos_of)
    store_route(rv, b2, m, rt, rl, route_of, pos_of)


@numba.njit(cache=True)
def _apply_reverse(r, i, j, rt, rl, route_of, pos_of, b1):
    # reverse positions i..j inclusive
    n = rl[r]
    for k in range(n):
        b1[k] = rt[r, k]
    for k in range(j - i + 1):
        b1[i + k] = rt[r, j - k]
    store_route(r, b1, n, rt, rl, route_of, pos_of)


@numba.njit(cache=True)
def _apply_move_within(r, iu, la, ra, iv, rt, rl, route_of, pos_of, b1):
    # move segment [iu, iu+la) of route r to just after position iv (iv outside the segment)
    n = 0
    if iv < iu:
        for k in range(iv + 1):
            b1[n] = rt[r, k]
            n += 1
        for k in range(la):
            b1[n] = rt[r, iu + la - 1 - k] if ra else rt[r, iu + k]
            n += 1
        for k in range(iv + 1, iu):
            b1[n] = rt[r, k]
            n += 1
        for k in range(iu + la, rl[r]):
            b1[n] = rt[r, k]
            n += 1
    else:
        for k in range(iu):
            b1[n] = rt[r, k]
            n += 1
        for k in range(iu + la, iv + 1):
            b1[n] = rt[r, k]
            n += 1
        for k in range(la):
            b1[n] = rt[r, iu + la - 1 - k] if ra else rt[r, iu + k]
            n += 1
        for k in range(iv + 1, rl[r]):
            b1[n] = rt[r, k]
            n += 1
    store_route(r, b1, n, rt, rl, route_of, pos_of)


@numba.njit(cache=True)
def _save(rt, rl, ru, rv, s1, s2):
    # routes ru and rv as they are, length first, to put back after a move that is late
    s1[0] = rl[ru]
    for i in range(rl[ru]):
        s1[i + 1] = rt[ru, i]
    s2[0] = rl[rv]
    for i in range(rl[rv]):
        s2[i + 1] = rt[rv, i]


@numba.njit(cache=True)
def _on_time_or_back(d, rt, rl, route_of, pos_of, ru, rv, s1, s2, tw, rc, n_t, n_a):
    """Whether routes ``ru`` and ``rv`` keep their clocks after a move; if not, they are put
    back as :func:`_save` kept them (``ru``'s from ``s1``, ``rv``'s from ``s2``)."""
    if on_time(d, rt[ru], rl[ru], ru, tw, rc, n_t, n_a) and (
            rv == ru or on_time(d, rt[rv], rl[rv], rv, tw, rc, n_t, n_a)):
        return True
    store_route(ru, s1[1:], s1[0], rt, rl, route_of, pos_of)
    if rv != ru:
        store_route(rv, s2[1:], s2[0], rt, rl, route_of, pos_of)
    return False


# inlined into descend, its one caller: as a call, its array arguments (the limits' too)
# cost a third of the search's time (benchmarks/bench_fleet_speed.py)
@numba.njit(cache=True, inline="always")
def _try_pair(u, v, d, rt, rl, route_of, pos_of, cap, pre, lim, n_t, n_a, flags, max_seg, b1,
              b2, skip):
    """Apply the first improving move between task ``u`` and node ``v``; return its gain.

    ``cap`` is the shared task cap, ``pre`` and ``lim`` the routes' prefix loads and the
    robots' limits (:mod:`~mrta_opt.blocks.search.limits`: own caps, loads, skills; no
    dimension without fleet fields). The first ``skip`` improving moves are passed over (the
    caller undid them: they made a route late; 0 without clocks).
    """
    loads = lim.shape[1] > 0
    ru = route_of[u]
    iu = pos_of[u]
    if v < n_t:
        rv = route_of[v]
        iv = pos_of[v]
    else:
        rv = v - n_t
        iv = -1
    if ru != rv:
        # segment exchanges: A = ru[iu:iu+la] goes behind v, B = rv[iv+1:iv+1+lb] takes its place
        for la in range(1, max_seg + 1):
            if iu + la > rl[ru]:
                break
            if la > 1 and flags[1] == 0 and flags[3] == 0:
                break
            a1 = rt[ru, iu]
            a2 = rt[ru, iu + la - 1]
            pa = route_node(rt, rl, ru, iu - 1, n_t, n_a)
            na = route_node(rt, rl, ru, iu + la, n_t, n_a)
            for lb in range(0, max_seg + 1):
                if iv + 1 + lb > rl[rv]:
                    break
                if lb == 0:
                    on = flags[0] if la == 1 else flags[1]
                elif la == 1 and lb == 1:
                    on = flags[2]
                else:
                    on = flags[3]
                if on == 0:
                    continue
                if rl[rv] - lb + la > cap or rl[ru] - la + lb > cap:
                    continue
                if loads and not fits(pre, lim, rl, ru, iu, iu + la, rv, iv + 1, iv + 1 + lb):
                    continue
                nb = route_node(rt, rl, rv, iv + 1 + lb, n_t, n_a)
                if lb == 0:
                    old = leg(d, pa, a1) + leg(d, a2, na) + leg(d, v, nb)
                    base = leg(d, pa, na)
                    for ra in range(2 if la > 1 and flags[8] else 1):
                        f = a2 if ra else a1
                        la_ = a1 if ra else a2
                        delta = base + leg(d, v, f) + leg(d, la_, nb) - old
                        if delta < -EPS:
                            if skip == 0:
                                _apply_exchange(ru, iu, la, ra, rv, iv, 0, 0, rt, rl, route_of,
                                                pos_of, b1, b2)
                                return -delta
                            skip -= 1
                else:
                    bb1 = rt[rv, iv + 1]
                    bb2 = rt[rv, iv + lb]
                    old = leg(d, pa, a1) + leg(d, a2, na) + leg(d, v, bb1) + leg(d, bb2, nb)
                    for ra in range(2 if la > 1 and flags[8] else 1):
                        f = a2 if ra else a1
                        la_ = a1 if ra else a2
                        ins_a = leg(d, v, f) + leg(d, la_, nb)
                        for rb in range(2 if lb > 1 and flags[8] else 1):
                            g = bb2 if rb else bb1
                            lg = bb1 if rb else bb2
                            delta = leg(d, pa, g) + leg(d, lg, na) + ins_a - old
                            if delta < -EPS:
                                if skip == 0:
                                    _apply_exchange(ru, iu, la, ra, rv, iv, lb, rb, rt, rl,
                                                    route_of, pos_of, b1, b2)
                                    return -delta
                                skip -= 1
        if flags[4]:
            # tails: (cu, cv) = (iu-1, iv) joins v -> u; (iu, iv-1) joins u -> v
            for variant in range(2):
                if variant == 0:
                    cu = iu - 1
                    cv = iv
                else:
                    if iv < 0:
                        break
                    cu = iu
                    cv = iv - 1
                len_tu = rl[ru] - cu - 1
                len_tv = rl[rv] - cv - 1
                if len_tu == 0 and len_tv == 0:
                    continue
                if cu + 1 + len_tv > cap or cv + 1 + len_tu > cap:
                    continue
                if loads and not fits(pre, lim, rl, ru, cu + 1, rl[ru], rv, cv + 1, rl[rv]):
                    continue
                hu = route_node(rt, rl, ru, cu, n_t, n_a)
                hv = route_node(rt, rl, rv, cv, n_t, n_a)
                eu = n_t + n_a + ru
                ev = n_t + n_a + rv
                if len_tu > 0:
                    tuf = rt[ru, cu + 1]
                    tul = rt[ru, rl[ru] - 1]
                    old = leg(d, hu, tuf) + leg(d, tul, eu)
                    new_v = leg(d, hv, tuf) + leg(d, tul, ev)
                else:
                    old = leg(d, hu, eu)
                    new_v = leg(d, hv, ev)
                if len_tv > 0:
                    tvf = rt[rv, cv + 1]
                    tvl = rt[rv, rl[rv] - 1]
                    old += leg(d, hv, tvf) + leg(d, tvl, ev)
                    new_u = leg(d, hu, tvf) + leg(d, tvl, eu)
                else:
                    old += leg(d, hv, ev)
                    new_u = leg(d, hu, eu)
                delta = new_u + new_v - old
                if delta < -EPS:
                    if skip == 0:
                        _apply_tails(ru, cu, rv, cv, rt, rl, route_of, pos_of, b1, b2)
                        return -delta
                    skip -= 1
        if flags[7] and iv >= 0:
            # ru = ru[:iu+1] + reversed(rv[:iv+1]); rv = reversed(ru[iu+1:]) + rv[iv+1:]
            len_tu = rl[ru] - iu - 1
            if (iu + iv + 2 <= cap and len_tu + rl[rv] - iv - 1 <= cap
                    and (not loads or fits(pre, lim, rl, ru, iu + 1, rl[ru], rv, 0, iv + 1))):
                eu = n_t + n_a + ru
                sv0 = n_t + rv
                fv = rt[rv, 0]
                sv = route_node(rt, rl, rv, iv + 1, n_t, n_a)
                old = leg(d, sv0, fv) + leg(d, v, sv)
                new = leg(d, u, v) + leg(d, fv, eu)
                if len_tu > 0:
                    su = rt[ru, iu + 1]
                    lu = rt[ru, rl[ru] - 1]
                    old += leg(d, u, su) + leg(d, lu, eu)
                    new += leg(d, sv0, lu) + leg(d, su, sv)
                else:
                    old += leg(d, u, eu)
                    new += leg(d, sv0, sv)
                delta = new - old
                if delta < -EPS:
                    if skip == 0:
                        _apply_heads(ru, iu, rv, iv, rt, rl, route_of, pos_of, b1, b2)
                        return -delta
                    skip -= 1
        return 0.0
    # same route
    r = ru
    if flags[5]:
        i = min(iu, iv)
        j = max(iu, iv)
        if j > i + 1:
            x = route_node(rt, rl, r, i, n_t, n_a)
            y = rt[r, j]
            xn = rt[r, i + 1]
            yn = route_node(rt, rl, r, j + 1, n_t, n_a)
            # reverse i+1..j: x-y and xn-yn become adjacent
            delta = leg(d, x, y) + leg(d, xn, yn) - leg(d, x, xn) - leg(d, y, yn)
            if delta < -EPS:
                if skip == 0:
                    _apply_reverse(r, i + 1, j, rt, rl, route_of, pos_of, b1)
                    return -delta
                skip -= 1
            if i >= 0:
                # reverse i..j-1: x and y become adjacent the other way round
                xp = route_node(rt, rl, r, i - 1, n_t, n_a)
                yp = rt[r, j - 1]
                delta = leg(d, xp, yp) + leg(d, x, y) - leg(d, xp, x) - leg(d, yp, y)
                if delta < -EPS:
                    if skip == 0:
                        _apply_reverse(r, i, j - 1, rt, rl, route_of, pos_of, b1)
                        return -delta
                    skip -= 1
    if flags[6]:
        for la in range(1, max_seg + 1):
            if iu + la > rl[r]:
                break
            if iv >= iu and iv <= iu + la - 1:
                break
            if iv == iu - 1:
                break
            a1 = rt[r, iu]
            a2 = rt[r, iu + la - 1]
            pa = route_node(rt, rl, r, iu - 1, n_t, n_a)
            na = route_node(rt, rl, r, iu + la, n_t, n_a)
            w = route_node(rt, rl, r, iv + 1, n_t, n_a)
            base = leg(d, pa, na) - leg(d, pa, a1) - leg(d, a2, na) - leg(d, v, w)
            for ra in range(2 if la > 1 and flags[8] else 1):
                f = a2 if ra else a1
                la_ = a1 if ra else a2
                delta = base + leg(d, v, f) + leg(d, la_, w)
                if delta < -EPS:
                    if skip == 0:
                        _apply_move_within(r, iu, la, ra, iv, rt, rl, route_of, pos_of, b1)
                        return -delta
                    skip -= 1
    return 0.0


@numba.njit(cache=True)
def _mark_route(r, rt, rl, n_t, rev_ptr, rev_idx, dirty):
    # every task whose pairs involve route r: its own tasks, and the tasks whose lists hold
    # one of them or r's start
    for i in range(rl[r]):
        t = rt[r, i]
        dirty[t] = True
        for j in range(rev_ptr[t], rev_ptr[t + 1]):
            dirty[rev_idx[j]] = True
    s = n_t + r
    for j in range(rev_ptr[s], rev_ptr[s + 1]):
        dirty[rev_idx[j]] = True


@numba.njit(cache=True)
def descend(d, neigh, rt, rl, route_of, pos_of, cap, pre, dem, lim, tw, rc, n_t, n_a, flags,
            max_seg, order, lastmod, lasttest, clock, b1, b2, rev_ptr, rev_idx, dirty, marked):
    """First-improvement descent to a local optimum; returns the total gain and move count.

    A pair is tried when one of its two routes changed since its task was last visited
    (``lastmod`` against ``lasttest``). ``dirty`` marks the tasks with such a pair, so a sweep
    passes over the others at the cost of one look each: the routes changed since the last
    descent (``lastmod`` after ``marked``) are marked first, then every route a move changes.
    The same pairs are tried in the same order as by looking at every pair. ``pre``, ``dem``
    and ``lim``: the loads of :mod:`~mrta_opt.blocks.search.limits`, the prefix loads kept up
    to date after every move; ``tw``, ``rc``: its clocks (``None`` without time fields: a
    compiled variant of its own, without any clock code), with which a move that makes a route
    late is undone and the pair's next improving move tried.
    """
    loads = lim.shape[1] > 0
    # the two routes before a move, to undo one that makes a route late (clocks only)
    width = 0 if tw is None else rt.shape[1] + 1
    s1 = np.empty(width, dtype=np.int64)
    s2 = np.empty(width, dtype=np.int64)
    for r in range(n_a):
        if lastmod[r] > marked[0]:
            _mark_route(r, rt, rl, n_t, rev_ptr, rev_idx, dirty)
    gain = 0.0
    n_moves = 0
    improved = True
    while improved:
        improved = False
        for idx in range(order.shape[0]):
            u = order[idx]
            since = lasttest[u]
            lasttest[u] = clock[0]
            if not dirty[u]:
                continue
            dirty[u] = False
            for k in range(neigh.shape[1]):
                v = neigh[u, k]
                ru = route_of[u]
                rv = route_of[v] if v < n_t else v - n_t
                if lastmod[ru] < since and lastmod[rv] < since:
                    continue
                if tw is None:
                    g = _try_pair(u, v, d, rt, rl, route_of, pos_of, cap, pre, lim, n_t, n_a,
                                  flags, max_seg, b1, b2, 0)
                else:
                    # the pair's first improving move that keeps both routes on time (numba
                    # prunes one branch by the type of tw before it inlines _try_pair, so each
                    # variant has one copy: without clocks, today's code)
                    skip = 0
                    while True:
                        _save(rt, rl, ru, rv, s1, s2)
                        g = _try_pair(u, v, d, rt, rl, route_of, pos_of, cap, pre, lim, n_t,
                                      n_a, flags, max_seg, b1, b2, skip)
                        if g == 0.0 or _on_time_or_back(d, rt, rl, route_of, pos_of, ru, rv,
                                                        s1, s2, tw, rc, n_t, n_a):
                            break
                        skip += 1
                if g > 0.0:
                    if loads:
                        reload_route(pre, dem, rt, rl, ru)
                        if rv != ru:
                            reload_route(pre, dem, rt, rl, rv)
                    gain += g
                    n_moves += 1
                    clock[0] += 1
                    lastmod[ru] = clock[0]
                    lastmod[rv] = clock[0]
                    # the routes u and v now sit in may differ from those before the move
                    lastmod[route_of[u]] = clock[0]
                    if v < n_t:
                        lastmod[route_of[v]] = clock[0]
                    _mark_route(ru, rt, rl, n_t, rev_ptr, rev_idx, dirty)
                    _mark_route(rv, rt, rl, n_t, rev_ptr, rev_idx, dirty)
                    _mark_route(route_of[u], rt, rl, n_t, rev_ptr, rev_idx, dirty)
                    if v < n_t:
                        _mark_route(route_of[v], rt, rl, n_t, rev_ptr, rev_idx, dirty)
                    improved = True
            # a route changed at this very clock value (before this visit) counts again at
            # the next visit, whose `since` is this clock value
            now = lasttest[u]
            if lastmod[route_of[u]] == now:
                dirty[u] = True
            else:
                for k in range(neigh.shape[1]):
                    v = neigh[u, k]
                    if lastmod[route_of[v] if v < n_t else v - n_t] == now:
                        dirty[u] = True
                        break
    marked[0] = clock[0]
    return gain, n_moves
