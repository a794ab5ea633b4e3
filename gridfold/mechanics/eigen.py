"""A fixed start for ARPACK, so that eigenpairs, and what follows them, repeat run to run."""

from __future__ import annotations

import numpy as np

START_SEED = 0


def arpack_start_vector(n: int) -> np.ndarray:
    """The start vector ``v0`` for :func:`scipy.sparse.linalg.eigsh` on ``n`` unknowns: the
    same pseudo-random vector on every call.

    Without ``v0`` SciPy starts ARPACK from a vector of a freshly seeded generator on every
    call (since SciPy 1.15), so a converged eigenvector differs between two runs in its last
    digits, to the eigensolver's tolerance. The snap step descends along the most negative
    mode (:class:`~gridfold.mechanics.minimize.EnergyMinimizer`), so one run of a preset
    with snaps took a different route from the next (measured on figure 7 row 1: 754, 764,
    783 and 805 Newton iterations in four runs of the same code, ``docs/curved-results.md``).
    The bifurcation and stability analyses start from it too.
    """
    return np.random.default_rng(START_SEED).uniform(-1.0, 1.0, n)
