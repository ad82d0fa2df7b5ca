"""Compiled sliding medians for the blind search's floors (see detection.blind_floors)."""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["window_medians"]


@njit(cache=True)
def _add(tree, i, d):
    n = tree.size - 1
    while i <= n:
        tree[i] += d
        i += i & -i


@njit(cache=True)
def _kth(tree, k, top):
    """The 1-based rank holding the k-th smallest member (k >= 1) of the Fenwick tree."""
    pos = 0
    step = top
    n = tree.size - 1
    while step > 0:
        nxt = pos + step
        if nxt <= n and tree[nxt] < k:
            pos = nxt
            k -= tree[nxt]
        step //= 2
    return pos + 1


@njit(cache=True)
def _move(tree, rank, valid, clo, chi, nlo, nhi):
    """Membership of the interval [clo, chi] -> [nlo, nhi] (both ends non-decreasing);
    returns the change in the number of members (only ``valid`` cells are members)."""
    change = 0
    for j in range(clo, min(chi, nlo - 1) + 1):
        if valid[j]:
            _add(tree, rank[j], -1)
            change -= 1
    for j in range(max(nlo, chi + 1), nhi + 1):
        if valid[j]:
            _add(tree, rank[j], 1)
            change += 1
    return change


@njit(cache=True)
def window_medians(grid, g, rows, centres, half_band, own, valid, out_median, out_count):
    """Median of ``grid[row]`` over the cells j with |g_j - c| <= half_band, outside
    [c - own, c + own] and ``valid``, for each (row, centre c); peaks sorted by row, then
    centre. The window slides: two intervals (below and above the own line) whose ends
    only move up, their members counted by rank in a Fenwick tree, the median found by
    descent: O((cells + peaks) log cells) per row, instead of a sort per peak.

    ``out_count`` gets the members, ``out_median`` the mean of the two middle values (the
    middle one for an odd count; 0 for none).
    """
    n_peaks = rows.size
    n = g.size
    tree = np.zeros(n + 1, dtype=np.int64)
    rank = np.empty(n, dtype=np.int64)
    ordered = np.empty(n)
    top = 1
    while top * 2 <= n:
        top *= 2
    k = 0
    while k < n_peaks:
        row = rows[k]
        end = k
        while end < n_peaks and rows[end] == row:
            end += 1
        values = grid[row]
        order = np.argsort(values)
        for i in range(n):
            rank[order[i]] = i + 1
            ordered[i] = values[order[i]]
        tree[:] = 0
        count = 0
        a, b, h1, h2 = 0, -1, 0, 0  # band [a, b]; own line [h1, h2 - 1]
        lo1, hi1, lo2, hi2 = 0, -1, 0, -1  # the members: [lo1, hi1] and [lo2, hi2]
        for p in range(k, end):
            c = centres[p]
            while a < n and g[a] < c and not abs(g[a] - c) <= half_band:
                a += 1
            while b + 1 < n and (g[b + 1] < c or abs(g[b + 1] - c) <= half_band):
                b += 1
            low, high = c - own, c + own
            while h1 < n and not g[h1] >= low:
                h1 += 1
            while h2 < n and g[h2] <= high:
                h2 += 1
            n_lo1, n_hi1 = a, min(b, h1 - 1)
            n_lo2, n_hi2 = max(a, h2), b
            count += _move(tree, rank, valid, lo1, hi1, n_lo1, n_hi1)
            count += _move(tree, rank, valid, lo2, hi2, n_lo2, n_hi2)
            lo1, hi1, lo2, hi2 = n_lo1, n_hi1, n_lo2, n_hi2
            out_count[p] = count
            if count > 0:
                x = ordered[_kth(tree, (count - 1) // 2 + 1, top) - 1]
                y = ordered[_kth(tree, count // 2 + 1, top) - 1]
                out_median[p] = 0.5 * (x + y)
            else:
                out_median[p] = 0.0
        k = end
