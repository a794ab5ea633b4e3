"""Maps from logical grid coordinates to the physical reference domain.

A mapping is a tensor product: 1D node coordinates along the surface (``tangential_nodes``)
and across it (``radial_nodes``), composed with a shape map ``position(t, r) -> X``. The
kernels only ever see the resulting node positions, so a new domain (elliptic annulus,
axisymmetric meridian section) is a new subclass of :class:`TensorMapping` and nothing else.
"""

from __future__ import annotations

import numpy as np

#: Most core rows :func:`graded_core_nodes` builds: above it (a first cell tiny against the
#: depth) it refuses at once, where its loop would run for minutes.
MAX_CORE_ROWS = 10**6


def graded_core_rows(
    core_depth: float, first_cell: float, grading: float, max_cell: float | None = None
) -> float:
    """The number of core rows of :func:`graded_core_nodes`, in closed form, without
    building them: cells ``first_cell · grading^k`` (capped at ``max_cell``) until they add
    up to ``core_depth``. At least the exact count (one row more where rounding decides);
    a float, as it may be astronomically large.
    """
    if core_depth <= 0 or first_cell <= 0:
        msg = f"core_depth and first_cell must be > 0, got {core_depth}, {first_cell}"
        raise ValueError(msg)
    cap = np.inf if max_cell is None else float(max_cell)
    depth, log_g = float(core_depth), float(np.log(grading)) if grading > 1 else 0.0
    if cap <= first_cell:  # every cell is the cap
        return float(np.ceil(depth / cap)) + 1.0
    # rows growing geometrically before the cap, and the depth they cover
    uncapped = np.inf if log_g == 0.0 else max(0.0, np.ceil(np.log(cap / first_cell) / log_g))
    if log_g == 0.0:
        covered = np.inf if cap > first_cell else 0.0
    else:
        exponent = uncapped * log_g  # inf without a cap
        covered = np.inf if exponent > 700 else first_cell * np.expm1(exponent) / (grading - 1)
    if covered >= depth:
        if log_g == 0.0:
            return float(np.ceil(depth / first_cell)) + 1.0
        return float(np.ceil(np.log1p(depth * (grading - 1) / first_cell) / log_g)) + 1.0
    return float(uncapped + np.ceil((depth - covered) / cap)) + 1.0


def graded_core_nodes(
    core_depth: float, first_cell: float, grading: float, max_cell: float | None = None
) -> np.ndarray:
    """Node coordinates of the core, from the bottom (0) to the cortex interface (core_depth).

    Cell heights start at ``first_cell`` below the interface and grow geometrically by
    ``grading`` with depth (capped at ``max_cell``); all heights are then scaled by one common
    factor (at most 1) so that they add up to ``core_depth`` exactly.

    Parameters
    ----------
    core_depth : float
        Depth H of the core.
    first_cell : float
        Height of the core cell touching the cortex (normally the cortex cell height, so the
        interface is not a jump in resolution).
    grading : float
        Ratio of consecutive cell heights (>= 1; 1 gives a uniform core).
    max_cell : float, optional
        Largest allowed cell height.

    Returns
    -------
    numpy.ndarray
        Increasing node coordinates, ``[0, ..., core_depth]``.
    """
    if core_depth <= 0 or first_cell <= 0:
        msg = f"core_depth and first_cell must be > 0, got {core_depth}, {first_cell}"
        raise ValueError(msg)
    if grading < 1:
        msg = f"grading must be >= 1 (1 = uniform), got {grading}"
        raise ValueError(msg)
    rows = graded_core_rows(core_depth, first_cell, grading, max_cell)
    if rows > MAX_CORE_ROWS:
        msg = (
            f"a core of depth {core_depth:g} in cells from {first_cell:g} (grading {grading:g}) "
            f"needs about {rows:.3g} rows, more than {MAX_CORE_ROWS}: the cells are too small"
        )
        raise ValueError(msg)
    max_cell = np.inf if max_cell is None else max_cell
    sizes = []
    total, size = 0.0, first_cell
    while total < core_depth * (1 - 1e-12):
        sizes.append(min(size, max_cell))
        total += sizes[-1]
        size *= grading
    sizes = np.array(sizes) * (core_depth / total)  # scale <= 1: the top cell never grows
    depth_from_interface = np.concatenate([[0.0], np.cumsum(sizes)])
    nodes = core_depth - depth_from_interface[::-1]
    nodes[0] = 0.0
    return nodes


class TensorMapping:
    """Logical (tangential index, radial index) -> physical reference position.

    Parameters
    ----------
    tangential_nodes : array_like
        1D coordinates of the node lines along the surface. For a periodic axis the last
        entry is the period end, identified with the first.
    radial_nodes : array_like
        1D coordinates of the node lines across the surface, increasing outward; the top
        ``cortex_cells`` intervals are the cortex.
    cortex_cells : int
        Number of cell rows in the cortex.
    periodic : bool
        Whether the tangential axis is periodic.
    axisymmetric : bool
        Whether the section is a meridian of an axisymmetric body (X[:, 0] is the distance to
        the axis).
    """

    def __init__(
        self,
        tangential_nodes,
        radial_nodes,
        cortex_cells: int,
        *,
        periodic=False,
        axisymmetric=False,
    ):
        self.tangential_nodes = np.asarray(tangential_nodes, dtype=float)
        self.radial_nodes = np.asarray(radial_nodes, dtype=float)
        self.cortex_cells = int(cortex_cells)
        self.periodic = bool(periodic)
        self.axisymmetric = bool(axisymmetric)
        if np.any(np.diff(self.tangential_nodes) <= 0) or np.any(np.diff(self.radial_nodes) <= 0):
            raise ValueError("node coordinates must be strictly increasing")
        if not 0 < self.cortex_cells < len(self.radial_nodes) - 1:
            msg = f"cortex_cells={cortex_cells} must leave at least one core row"
            raise ValueError(msg)

    @property
    def shape(self) -> tuple[int, int]:
        """Number of cells along (tangential, radial)."""
        return len(self.tangential_nodes) - 1, len(self.radial_nodes) - 1

    def position(self, t: np.ndarray, r: np.ndarray) -> np.ndarray:
        """Physical reference position of the points with coordinates (t, r), shape (..., 2)."""
        raise NotImplementedError

    def frame(self, t: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Unit vectors (e_r, e_t) at (t, r): e_r normal to the cortical surface, e_t along it."""
        raise NotImplementedError

    is_flat = False
    """Whether the reference surface is a straight line (the rectangle)."""

    def angle(self, t: np.ndarray) -> np.ndarray:
        """The angle theta of eqs 15-16 at tangential coordinate t."""
        return np.asarray(t, dtype=float)

    def band_coordinate(self, t: np.ndarray) -> np.ndarray:
        """The coordinate in which the band of eq 13 is measured (|.| < half width)."""
        return self.angle(t)


class RectangleMapping(TensorMapping):
    """The paper's rectangle: x in [-L/2, L/2], y in [0, H + h], cortex on top.

    e_r is vertical (+y), e_t horizontal (+x), as in the paper's rectangle (below eq 4).
    The angle of eqs 15-16 is theta = 2 pi x / L, so a mode k has k waves across the domain
    (symmetric about x = 0); the band of eq 13 is |x| < half width.
    """

    is_flat = True

    def angle(self, t):
        t0, t1 = self.tangential_nodes[0], self.tangential_nodes[-1]
        return 2 * np.pi * (np.asarray(t, dtype=float) - 0.5 * (t0 + t1)) / (t1 - t0)

    def band_coordinate(self, t):
        return np.asarray(t, dtype=float)

    def position(self, t, r):
        return np.stack(np.broadcast_arrays(t, r), axis=-1).astype(float)

    def frame(self, t, r):
        shape = np.broadcast_shapes(np.shape(t), np.shape(r))
        e_r = np.zeros((*shape, 2))
        e_t = np.zeros((*shape, 2))
        e_r[..., 1] = 1.0
        e_t[..., 0] = 1.0
        return e_r, e_t
