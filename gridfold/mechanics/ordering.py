"""Orderings of the unknowns from the structured grid: nested dissection, and a band.

A grid line of nodes separates the bilinear cells on its two sides, so the logical node box
is cut recursively across its longer side, each half ordered before the separating line
(George's nested dissection). On a 2D grid the factor then fills O(N log N) and costs
O(N^1.5), where SuperLU's minimum degree on A^T + A fills and costs markedly more on large
grids (``benchmarks/newton.py``). A periodic axis is first cut twice (at 0 and half way
round), which opens the ring into two boxes.

The band ordering numbers the nodes line by line across the grid's shorter axis, so that a
bilinear cell couples unknowns of adjacent lines only: on the thin, long grids of the
paper's scenes (a few dozen nodes through the depth, hundreds along the surface) LAPACK's
banded LU then factorises faster than SuperLU in nested dissection
(:class:`~gridfold.mechanics.linear_solvers.BandedSolver`). A periodic axis is numbered
zigzag (0, n-1, 1, n-2, ...), so that neighbours across the seam are two lines apart too.
"""

from __future__ import annotations

import numpy as np

from ..grids import MaterialGrid

LEAF_NODES = 64
"""Boxes of at most this many nodes are ordered as they are (row by row)."""


def nested_dissection_nodes(n_t: int, n_r: int, periodic: bool = False) -> np.ndarray:
    """Order of the nodes ``i * n_r + j`` of an ``n_t`` x ``n_r`` logical node box.

    Parameters
    ----------
    n_t, n_r : int
        Nodes along the tangential and radial axes.
    periodic : bool
        Node ``n_t - 1`` neighbours node 0 along the tangential axis.
    """
    order: list[np.ndarray] = []

    def line_t(i, j0, j1):  # nodes (i, j0..j1-1)
        return i * n_r + np.arange(j0, j1)

    def line_r(j, i0, i1):  # nodes (i0..i1-1, j)
        return np.arange(i0, i1) * n_r + j

    if periodic and n_t > 4:  # open the ring: two separating lines, two boxes
        half = n_t // 2
        boxes = [(1, half), (half + 1, n_t)]
        separators = [line_t(0, 0, n_r), line_t(half, 0, n_r)]
    else:
        boxes, separators = [(0, n_t)], []

    def dissect(i0, i1, j0, j1):
        ni, nj = i1 - i0, j1 - j0
        if ni <= 0 or nj <= 0:
            return
        if ni * nj <= LEAF_NODES:
            order.extend(line_t(i, j0, j1) for i in range(i0, i1))
            return
        if ni >= nj:
            m = (i0 + i1) // 2
            dissect(i0, m, j0, j1)
            dissect(m + 1, i1, j0, j1)
            order.append(line_t(m, j0, j1))
        else:
            m = (j0 + j1) // 2
            dissect(i0, i1, j0, m)
            dissect(i0, i1, m + 1, j1)
            order.append(line_r(m, i0, i1))

    for i0, i1 in boxes:
        dissect(i0, i1, 0, n_r)
    order.extend(separators)
    nodes = np.concatenate(order)
    if len(nodes) != n_t * n_r or len(np.unique(nodes)) != len(nodes):
        raise AssertionError("nested dissection lost or repeated nodes")  # a bug, not input
    return nodes


def band_nodes(n_t: int, n_r: int, periodic: bool = False) -> np.ndarray:
    """Band order of the nodes ``i * n_r + j`` of an ``n_t`` x ``n_r`` logical node box: line
    by line across the shorter axis (zigzag along a periodic one), so that the half
    bandwidth in nodes is about one line (two on a zigzag axis).

    Parameters
    ----------
    n_t, n_r : int
        Nodes along the tangential and radial axes.
    periodic : bool
        Node ``n_t - 1`` neighbours node 0 along the tangential axis.
    """
    index = np.arange(n_t * n_r).reshape(n_t, n_r)
    lines_t = np.arange(n_t)
    if periodic:  # 0, n-1, 1, n-2, ...: each node's neighbours lie at most 2 lines away
        lines_t = np.column_stack([lines_t, lines_t[::-1]]).ravel()[:n_t]
    across_r = n_r * (2 if periodic else 1)  # half bandwidth in nodes, lines along t
    if across_r <= n_t:  # lines of constant i, numbered along j
        return index[lines_t].ravel()
    return index[lines_t].T.ravel()  # lines of constant j (a periodic ring never wraps)


def band_dof_ordering(grid: MaterialGrid, free_mask: np.ndarray) -> np.ndarray:
    """Band permutation of the free dofs (2 per node, x then y): ``perm[k]`` is the free
    dof placed k-th."""
    n_t, n_r = grid.shape
    n_t_nodes = n_t if grid.periodic else n_t + 1
    return _dof_permutation(band_nodes(n_t_nodes, n_r + 1, grid.periodic), free_mask)


def _dof_permutation(nodes: np.ndarray, free_mask: np.ndarray) -> np.ndarray:
    """The free dofs in the order of ``nodes`` (x before y at each node)."""
    rank = np.empty(len(nodes), dtype=np.int64)
    rank[nodes] = np.arange(len(nodes))
    free = np.flatnonzero(free_mask)
    return np.argsort(rank[free // 2] * 2 + free % 2, kind="stable")


def dof_ordering(grid: MaterialGrid, free_mask: np.ndarray) -> np.ndarray:
    """Nested-dissection permutation of the free dofs (2 per node, x then y): ``perm[k]`` is
    the free dof placed k-th."""
    n_t, n_r = grid.shape
    n_t_nodes = n_t if grid.periodic else n_t + 1
    return _dof_permutation(nested_dissection_nodes(n_t_nodes, n_r + 1, grid.periodic), free_mask)
