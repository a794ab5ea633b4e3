"""Boundary conditions as data: which node components are prescribed, and to what."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from ..grids import MaterialGrid


@dataclass(frozen=True)
class Dirichlet:
    """Prescribed displacement on a node set.

    Parameters
    ----------
    nodes : str or sequence of int
        A named node set of the grid (``"bottom"``, ``"top"``, ``"left"``, ``"right"``) or
        explicit node indices.
    components : sequence of int
        0 (x, or distance to the axis) and/or 1 (y, or axial).
    value : float or array_like
        Prescribed displacement of these components (0: held in place); an array is
        broadcast to (number of nodes, number of components).
    """

    nodes: str | Sequence[int]
    components: tuple[int, ...] = (0, 1)
    value: float | np.ndarray = 0.0

    def node_indices(self, grid: MaterialGrid) -> np.ndarray:
        if isinstance(self.nodes, str):
            try:
                return grid.node_sets[self.nodes]
            except KeyError:
                msg = f"unknown node set {self.nodes!r}; this grid has {sorted(grid.node_sets)}"
                raise ValueError(msg) from None
        return np.asarray(self.nodes, dtype=np.int64)


@dataclass(frozen=True, eq=False)
class DofMap:
    """Numbering of the free degrees of freedom.

    Attributes
    ----------
    free_index : numpy.ndarray
        For each node component ``2 * node + component``, its index among the free unknowns,
        or -1 where prescribed.
    prescribed_displacement : numpy.ndarray
        Displacement of every node component (zero where free), (n_nodes, 2).
    """

    free_index: np.ndarray
    prescribed_displacement: np.ndarray

    @classmethod
    def from_conditions(cls, grid: MaterialGrid, conditions: Iterable[Dirichlet]) -> DofMap:
        fixed = np.zeros((grid.n_nodes, 2), dtype=bool)
        values = np.zeros((grid.n_nodes, 2))
        for condition in conditions:
            nodes = condition.node_indices(grid)
            value = np.broadcast_to(
                np.asarray(condition.value, dtype=float), (len(nodes), len(condition.components))
            )
            for k, comp in enumerate(condition.components):
                if comp not in (0, 1):
                    msg = f"Dirichlet component must be 0 or 1, got {comp!r}"
                    raise ValueError(msg)
                fixed[nodes, comp] = True
                values[nodes, comp] = value[:, k]
        free = ~fixed.ravel()
        free_index = np.full(2 * grid.n_nodes, -1, dtype=np.int64)
        free_index[free] = np.arange(free.sum())
        return cls(free_index, values)

    @property
    def n_free(self) -> int:
        return int((self.free_index >= 0).sum())

    @property
    def free_mask(self) -> np.ndarray:
        return self.free_index >= 0


def rectangle_conditions() -> list[Dirichlet]:
    """The paper's rectangle: bottom fixed, sides u_x = 0, top free."""
    return [
        Dirichlet("bottom", (0, 1)),
        Dirichlet("left", (0,)),
        Dirichlet("right", (0,)),
    ]
