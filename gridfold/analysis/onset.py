"""When a recorded quantity first passes a threshold (the onset of folding)."""

from __future__ import annotations

import numpy as np


def first_passage(taus, values, threshold: float) -> float | None:
    """First tau at which ``values`` reach ``threshold``, linearly interpolated between the
    recorded states; None if they never do (never a guess)."""
    taus, values = np.asarray(taus, dtype=float), np.asarray(values, dtype=float)
    above = np.flatnonzero(values >= threshold)
    if above.size == 0:
        return None
    k = above[0]
    if k == 0:
        return float(taus[0])
    v0, v1 = values[k - 1], values[k]
    return float(taus[k - 1] + (threshold - v0) / (v1 - v0) * (taus[k] - taus[k - 1]))
