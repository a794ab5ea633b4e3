"""Interpolating a reference onto gridfold's points: triangle location, ray crossings."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .reference import CompareError, Reference


def locate(points: np.ndarray, triangles: np.ndarray, targets: np.ndarray, k: int = 12):
    """The triangle containing each target and the target's barycentric coordinates.

    Targets outside every triangle get the triangle whose barycentric coordinates are least
    negative, with those coordinates clipped to the triangle (the nearest point of it).

    Parameters
    ----------
    points : numpy.ndarray
        (n, 2) vertices.
    triangles : numpy.ndarray
        (m, 3) vertex indices.
    targets : numpy.ndarray
        (p, 2) points to locate.
    k : int
        Candidate triangles per target (those with the nearest centroids; doubled until found).

    Returns
    -------
    index : numpy.ndarray
        (p,) triangle index.
    weights : numpy.ndarray
        (p, 3) barycentric coordinates (non-negative, summing to one).
    inside : numpy.ndarray
        (p,) whether the target lies in (or on) the triangle.
    """
    corners = points[triangles]  # (m, 3, 2)
    tree = cKDTree(corners.mean(axis=1))
    a = corners[:, 0]
    e1, e2 = corners[:, 1] - a, corners[:, 2] - a
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    det = np.where(np.abs(det) > 0, det, np.inf)  # degenerate triangles never contain
    p = len(targets)
    index = np.zeros(p, dtype=np.int64)
    best = np.full(p, -np.inf)
    weights = np.zeros((p, 3))
    todo = np.arange(p)
    n_tri = len(triangles)
    k = min(k, n_tri)
    while todo.size:
        _, cand = tree.query(targets[todo], k=k)
        cand = np.asarray(cand).reshape(len(todo), -1)
        d = targets[todo][:, None, :] - a[cand]
        l1 = (d[..., 0] * e2[cand, 1] - d[..., 1] * e2[cand, 0]) / det[cand]
        l2 = (e1[cand, 0] * d[..., 1] - e1[cand, 1] * d[..., 0]) / det[cand]
        lam = np.stack([1 - l1 - l2, l1, l2], axis=-1)
        worst = lam.min(axis=-1)
        pick = np.argmax(worst, axis=1)
        rows = np.arange(len(todo))
        score = worst[rows, pick]
        better = score > best[todo]
        sel = todo[better]
        index[sel] = cand[rows, pick][better]
        weights[sel] = lam[rows, pick][better]
        best[sel] = score[better]
        found = best[todo] >= -1e-9
        if k >= n_tri:
            break
        todo = todo[~found]
        k = min(2 * k, n_tri)
    inside = best >= -1e-9
    weights = np.clip(weights, 0.0, None)
    weights /= weights.sum(axis=1, keepdims=True)
    return index, weights, inside


class Interpolator:
    """Point and cell data of a reference mesh evaluated at target points."""

    def __init__(self, reference: Reference, base: np.ndarray, targets: np.ndarray):
        self.reference = reference
        self.triangle, self.weights, self.inside = locate(base, reference.triangles, targets)

    def __call__(self, where: str, values: np.ndarray) -> np.ndarray:
        values = np.asarray(values, dtype=float)
        if where == "point":
            corner = values[self.reference.triangles[self.triangle]]  # (p, 3, ...)
            w = self.weights.reshape(self.weights.shape + (1,) * (corner.ndim - 2))
            return np.sum(w * corner, axis=1)
        owner = self.reference.triangle_cell[self.triangle]
        if np.any(owner < 0):
            raise CompareError("cell data without cells")
        return values[owner]


def ray_hits(origins: np.ndarray, directions: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Signed distance s along each ray origin + s direction to its nearest crossing of the
    polyline (NaN where it does not cross)."""
    p, q = polyline[:-1], polyline[1:]
    seg = q - p  # (m, 2)
    d = directions[:, None, :]
    w = p[None, :, :] - origins[:, None, :]  # (n, m, 2)
    denom = d[..., 0] * seg[None, :, 1] - d[..., 1] * seg[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (w[..., 0] * seg[None, :, 1] - w[..., 1] * seg[None, :, 0]) / denom
        t = (w[..., 0] * d[..., 1] - w[..., 1] * d[..., 0]) / denom
    ok = (np.abs(denom) > 1e-300) & (t >= -1e-9) & (t <= 1 + 1e-9)
    s = np.where(ok, s, np.nan)
    out = np.full(len(origins), np.nan)
    has = ok.any(axis=1)
    out[has] = s[has, np.nanargmin(np.abs(s[has]), axis=1)]
    return out
