"""Compiled best-first search on the 0.25 m navigation lattice (A* and Dijkstra).

Why a numba kernel and not ``heapq`` or ``scipy.sparse.csgraph``: the agent
re-plans after every map update, on a lattice of up to ~16k points (a 32 m
map). Measured on that lattice (docs/mapping-navigation.md), the kernel is
4-5x faster than the same A* in pure Python in the median case and ~30x in
the worst (an unreachable goal), and ~5x faster than csgraph's Dijkstra,
which must also rebuild a sparse graph per call because the lattice changes
with every map update. The kernel touches only flat arrays, so it compiles
once (``cache=True``) and has no Python objects in the loop.

Lattice conventions (shared with :mod:`eif_agent.mapping.navigation`): point
``(i, j)`` is flat index ``i * nx + j``; ``i`` grows along +z and ``j`` along
+x. Direction ``d`` is the yaw ``90 * d``: 0 → +z, 1 → +x, 2 → −z, 3 → −x.
Neighbours are always visited in that order, and heap ties go to the smaller
heuristic and then to the earlier push, so a search is fully deterministic.
"""

from __future__ import annotations

import numba as nb
import numpy as np

#: (di, dj) per direction index; direction d is yaw 90 * d
DIRS = np.array([(1, 0), (0, 1), (-1, 0), (0, -1)], dtype=np.int64)


@nb.njit(cache=True, inline="always")
def _less(f, h, s, a, b):  # type: ignore[no-untyped-def]
    """Heap order: lower f, then lower h (closer to the goal), then earlier push."""
    if f[a] != f[b]:
        return f[a] < f[b]
    if h[a] != h[b]:
        return h[a] < h[b]
    return s[a] < s[b]


@nb.njit(cache=True)
def _search(  # type: ignore[no-untyped-def]
    passable, step_cost, edge_ok, heur, start, goal_mask, stop_at_goal
):
    """Best-first search from ``start`` over the 4-connected lattice.

    ``passable`` (nz, nx) bool; ``step_cost`` (nz, nx) cost of *entering* a
    point; ``edge_ok`` (nz, nx, 4) whether the move from a point in direction d
    is allowed; ``heur`` (nz, nx) an admissible heuristic (zeros = Dijkstra);
    ``goal_mask`` (nz, nx) bool. Returns ``(dist, parent, goal)``: the cost
    to every settled point (inf elsewhere), each point's predecessor (flat
    index, -1 for none) and the flat index of the goal reached (-1 if none or
    when ``stop_at_goal`` is False).
    """
    nz, nx = passable.shape
    n = nz * nx
    dist = np.full(n, np.inf)
    parent = np.full(n, -1, np.int64)
    closed = np.zeros(n, np.bool_)
    # binary heap of entries; an entry is (f, h, seq, node), stored in parallel arrays
    cap = 4 * n + 8
    hf = np.empty(cap)
    hh = np.empty(cap)
    hs = np.empty(cap, np.int64)
    hn = np.empty(cap, np.int64)
    heap = np.empty(cap, np.int64)  # heap of entry ids
    size = 0
    seq = 0
    dist[start] = 0.0
    si, sj = start // nx, start % nx
    hf[0] = heur[si, sj]
    hh[0] = heur[si, sj]
    hs[0] = 0
    hn[0] = start
    heap[0] = 0
    size = 1
    seq = 1
    while size > 0:
        top = heap[0]
        size -= 1
        if size > 0:
            # sift the last entry down from the root
            heap[0] = heap[size]
            k = 0
            while True:
                left = 2 * k + 1
                if left >= size:
                    break
                c = left
                right = left + 1
                if right < size and _less(hf, hh, hs, heap[right], heap[left]):
                    c = right
                if _less(hf, hh, hs, heap[c], heap[k]):
                    tmp = heap[c]
                    heap[c] = heap[k]
                    heap[k] = tmp
                    k = c
                else:
                    break
        node = hn[top]
        if closed[node]:
            continue
        closed[node] = True
        i, j = node // nx, node % nx
        if stop_at_goal and goal_mask[i, j]:
            return dist, parent, node
        g = dist[node]
        for d in range(4):
            if not edge_ok[i, j, d]:
                continue
            ni = i + DIRS[d, 0]
            nj = j + DIRS[d, 1]
            if ni < 0 or ni >= nz or nj < 0 or nj >= nx or not passable[ni, nj]:
                continue
            nb_ = ni * nx + nj
            if closed[nb_]:
                continue
            ng = g + step_cost[ni, nj]
            if ng < dist[nb_]:
                dist[nb_] = ng
                parent[nb_] = node
                if (
                    seq >= cap
                ):  # cannot happen (each point is improved at most 4 times), kept as a guard
                    return dist, parent, -1
                e = seq
                hf[e] = ng + heur[ni, nj]
                hh[e] = heur[ni, nj]
                hs[e] = seq
                hn[e] = nb_
                seq += 1
                # sift up
                k = size
                heap[k] = e
                size += 1
                while k > 0:
                    p = (k - 1) // 2
                    if _less(hf, hh, hs, heap[k], heap[p]):
                        tmp = heap[p]
                        heap[p] = heap[k]
                        heap[k] = tmp
                        k = p
                    else:
                        break
    return dist, parent, -1


def search(
    passable: np.ndarray,
    step_cost: np.ndarray,
    edge_ok: np.ndarray,
    heur: np.ndarray,
    start: int,
    goal_mask: np.ndarray,
    stop_at_goal: bool,
) -> tuple[np.ndarray, np.ndarray, int]:
    """Typed front door to the kernel (contiguous arrays of the dtypes it was compiled for)."""
    dist, parent, goal = _search(
        np.ascontiguousarray(passable, dtype=np.bool_),
        np.ascontiguousarray(step_cost, dtype=np.float64),
        np.ascontiguousarray(edge_ok, dtype=np.bool_),
        np.ascontiguousarray(heur, dtype=np.float64),
        int(start),
        np.ascontiguousarray(goal_mask, dtype=np.bool_),
        bool(stop_at_goal),
    )
    return dist, parent, int(goal)


def trace(parent: np.ndarray, goal: int) -> list[int]:
    """Flat indices from the start to ``goal`` by following predecessors."""
    out = [goal]
    while parent[out[-1]] >= 0:
        out.append(int(parent[out[-1]]))
    return out[::-1]
