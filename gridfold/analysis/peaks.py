"""Maxima of a sampled profile that stand out by a prominence (as scipy.signal.find_peaks,
without importing scipy.signal, which costs a noticeable part of a short run's start-up)."""

from __future__ import annotations

import numpy as np


def _open_peaks(values: np.ndarray, prominence: float) -> np.ndarray:
    v = values
    candidates = np.flatnonzero((v[1:-1] > v[:-2]) & (v[1:-1] >= v[2:])) + 1
    keep = []
    for p in candidates:
        # the bases: the lowest points between the peak and the first higher sample on each
        # side (or the end of the profile), as scipy.signal.peak_prominences defines them
        left = p - 1
        while left >= 0 and v[left] <= v[p]:
            left -= 1
        right = p + 1
        while right < len(v) and v[right] <= v[p]:
            right += 1
        base = max(v[left + 1 : p + 1].min(), v[p:right].min())
        if v[p] - base >= prominence:
            keep.append(p)
    return np.array(keep, dtype=np.int64)


def prominent_peaks(values, prominence: float, periodic: bool = False) -> np.ndarray:
    """Indices of the local maxima of ``values`` whose prominence is at least ``prominence``.

    Parameters
    ----------
    values : array_like
        The profile, in order along the surface.
    prominence : float
        Least height of a peak above the higher of its two bases.
    periodic : bool
        The profile closes on itself (a closed surface): peaks are found on three copies and
        the middle copy's are kept, so a peak at either end is neither missed nor doubled.
    """
    values = np.asarray(values, dtype=float)
    if not periodic:
        return _open_peaks(values, prominence)
    n = len(values)
    peaks = _open_peaks(np.tile(values, 3), prominence)
    return np.unique(peaks[(peaks >= n) & (peaks < 2 * n)] - n)
