"""Curved reference domains of the paper's brain models: the elliptic cross-section (plane
strain) and the meridian section of the axisymmetric ellipsoid (eqs 4-5, figures 6-11).

Both are tensor maps of a logical (angle, radius) grid in the elliptic coordinates of the
paper, ``r = sqrt(x^2/A^2 + y^2/B^2)`` (ellipse) and ``R = sqrt(z^2/A^2 + rho^2/B^2)``
(ellipsoid):

- :class:`EllipticAnnulusMapping`: ``(theta, r) -> (x, y) = (A r cos theta, B r sin theta)``,
  theta in [0, 2 pi) periodic, r from the inner radius r_in to 1.
- :class:`MeridianMapping`: ``(theta, R) -> (rho, z) = (B R sin theta, A R cos theta)``,
  theta in [0, pi] from the pole on +z to the pole on -z, axisymmetric (X[:, 0] = rho is the
  distance to the axis).

The growth frame of eqs 4-5 is that of the elliptic coordinates: ``e_t`` is the unit tangent
of the curve r = const through the point and ``e_r`` its outward unit normal (parallel to
grad r). The coordinate lines theta = const are straight rays, not normal to the r = const
curves unless A = B, so the grid is not orthogonal; the kernels only need the node positions
and the per-cell frame, so this costs nothing.

Cortex thickness
----------------
The cortex is the outer shell ``1 - h/B <= r <= 1`` between two homothetic ellipses. Its
thickness along the outer normal is exactly h at the ends of the minor axis (B) and
``h A / B`` at the ends of the major axis (A); in between it is given by
:func:`cortex_normal_thickness` (to first order ``h p / B`` with ``p`` the distance from the
centre to the tangent line of the surface). The radial logical extent of the cortex is h/B
(= h for the paper's B = 1).

The centre
----------
The grid ends at the inner ellipse r = r_in (0 < r_in < 1 - h/B), a cavity whose boundary
conditions are in :mod:`gridfold.mechanics.supports` (traction free, like a ventricle). There
is no polar singularity: every cell is a proper quadrilateral. On the meridian the lines
theta = 0 and theta = pi lie on the symmetry axis (rho = 0 exactly at their nodes).
"""

from __future__ import annotations

import numpy as np

from .mapping import TensorMapping, graded_core_nodes
from .material_grid import MaterialGrid


def _sin_cos(theta) -> tuple[np.ndarray, np.ndarray]:
    """sin and cos with exact zeros at multiples of pi/2 (so nodes on the axes of the ellipse
    and on the axis of symmetry lie exactly on them)."""
    theta = np.asarray(theta, dtype=float)
    sin, cos = np.sin(theta), np.cos(theta)
    sin = np.where(np.abs(sin) < 1e-15, 0.0, sin)
    cos = np.where(np.abs(cos) < 1e-15, 0.0, cos)
    return sin, cos


def _elliptic_frame(sin, cos, a, b):
    """Unit tangent and outward unit normal of the ellipse (a cos, b sin), as 2-vectors in
    the (a-axis, b-axis) basis: tangent ∝ (-a sin, b cos), normal ∝ (b cos, a sin)."""
    norm = np.sqrt(a * a * sin * sin + b * b * cos * cos)
    tangent = (-a * sin / norm, b * cos / norm)
    normal = (b * cos / norm, a * sin / norm)
    return normal, tangent


def _set_semi_axes(mapping, a, b, theta_end: float, extent: str) -> None:
    """Store and check the semi-axes, the theta extent and r_in > 0 of a curved mapping."""
    mapping.a, mapping.b = float(a), float(b)
    if not (mapping.a > 0 and mapping.b > 0):
        msg = f"semi-axes must be > 0, got a={a!r}, b={b!r}"
        raise ValueError(msg)
    t = mapping.tangential_nodes
    if abs(t[0]) > 1e-14 or abs(t[-1] - theta_end) > 1e-12:
        raise ValueError(f"theta nodes of {extent}")
    if not mapping.radial_nodes[0] > 0:
        raise ValueError("the inner radius r_in must be > 0")


class EllipticAnnulusMapping(TensorMapping):
    """Elliptic cross-section (plane strain): ``x = A r cos theta, y = B r sin theta``.

    The tangential coordinate is theta in [0, 2 pi) (periodic, counter-clockwise), the radial
    one r from ``radial_nodes[0] = r_in`` to 1. ``e_t`` is the unit tangent of the ellipse
    r = const in the direction of increasing theta and ``e_r`` its outward normal (eq 4).

    Parameters
    ----------
    tangential_nodes : array_like
        theta of the node lines, from 0 to 2 pi (the last one is identified with the first).
    radial_nodes : array_like
        r of the node lines, increasing from r_in > 0 to 1.
    cortex_cells : int
        Number of cell rows in the cortex (the top rows).
    a, b : float
        Semi-axes A (along x) and B (along y) of the outer surface r = 1.
    """

    def __init__(self, tangential_nodes, radial_nodes, cortex_cells: int, *, a=1.2, b=1.0):
        super().__init__(tangential_nodes, radial_nodes, cortex_cells, periodic=True)
        _set_semi_axes(self, a, b, 2 * np.pi, "the ellipse must run from 0 to 2 pi")

    def position(self, t, r):
        sin, cos = _sin_cos(t)
        r = np.asarray(r, dtype=float)
        return np.stack(np.broadcast_arrays(self.a * r * cos, self.b * r * sin), axis=-1)

    def frame(self, t, r):
        sin, cos = _sin_cos(t)
        shape = np.broadcast_shapes(np.shape(t), np.shape(r))
        normal, tangent = _elliptic_frame(sin, cos, self.a, self.b)
        e_r = np.stack(np.broadcast_arrays(*normal), axis=-1).reshape(*shape, 2)
        e_t = np.stack(np.broadcast_arrays(*tangent), axis=-1).reshape(*shape, 2)
        return e_r, e_t

    def angle(self, t):
        """theta itself (eqs 15-16): theta = 0 is the end of the major axis, (A, 0)."""
        return np.asarray(t, dtype=float)

    def band_coordinate(self, t):
        """theta wrapped to (-pi, pi], so the band |theta| < delta of eq 13 straddles (A, 0)."""
        return np.pi - np.mod(np.pi - np.asarray(t, dtype=float), 2 * np.pi)


class MeridianMapping(TensorMapping):
    """Meridian section of the axisymmetric ellipsoid: ``(rho, z) = (B R sin theta,
    A R cos theta)``, with ``R = sqrt(z^2/A^2 + rho^2/B^2)`` as in the paper.

    theta runs over [0, pi] (not periodic) from the pole (0, A R) to the pole (0, -A R);
    R from ``radial_nodes[0] = r_in`` to 1. X[:, 0] = rho is the distance to the axis
    (``axisymmetric=True``): the kernels add the hoop stretch rho/P and G_phi = G_t (eq 5).
    ``e_t`` is the unit tangent of the meridian ellipse R = const (direction of increasing
    theta) and ``e_r`` its outward normal; at the poles e_t is radial (rho) and e_r axial, so
    the growth is transversely isotropic about the axis there (G_t in both the meridional and
    the hoop direction), as a smooth axisymmetric field must be.

    Parameters
    ----------
    tangential_nodes : array_like
        theta of the node lines, from 0 to pi.
    radial_nodes : array_like
        R of the node lines, increasing from r_in > 0 to 1.
    cortex_cells : int
        Number of cell rows in the cortex.
    a, b : float
        Semi-axes A (along the axis z) and B (equatorial radius) of the outer surface R = 1.
    """

    def __init__(self, tangential_nodes, radial_nodes, cortex_cells: int, *, a=1.2, b=1.0):
        super().__init__(tangential_nodes, radial_nodes, cortex_cells, axisymmetric=True)
        _set_semi_axes(self, a, b, np.pi, "the meridian must run from 0 to pi")

    def position(self, t, r):
        sin, cos = _sin_cos(t)
        r = np.asarray(r, dtype=float)
        return np.stack(np.broadcast_arrays(self.b * r * sin, self.a * r * cos), axis=-1)

    def frame(self, t, r):
        sin, cos = _sin_cos(t)
        shape = np.broadcast_shapes(np.shape(t), np.shape(r))
        # in the (z, rho) = (a-axis, b-axis) basis the meridian is (a cos, b sin); swap to
        # (rho, z) components
        (n_z, n_rho), (t_z, t_rho) = _elliptic_frame(sin, cos, self.a, self.b)
        e_r = np.stack(np.broadcast_arrays(n_rho, n_z), axis=-1).reshape(*shape, 2)
        e_t = np.stack(np.broadcast_arrays(t_rho, t_z), axis=-1).reshape(*shape, 2)
        return e_r, e_t

    def angle(self, t):
        """theta (eqs 15-16), 0 at the pole on +z, pi/2 at the equator."""
        return np.asarray(t, dtype=float)

    def band_coordinate(self, t):
        """theta: the band |theta| < delta of eq 13 is the cap around the pole on +z (the end
        of the major axis, as theta = 0 on the ellipse)."""
        return np.asarray(t, dtype=float)


def cortex_normal_thickness(theta, a=1.2, b=1.0, cortex_thickness=0.05) -> np.ndarray:
    """Distance along the inward normal from the surface point at theta to the interface.

    The surface is the ellipse r = 1, the interface r = r_c = 1 - h/B (the cortex definition of
    :func:`ellipse_grid` and :func:`ellipsoid_grid`; for the meridian, theta is measured from
    the major axis in the same way). Exact: solves |(P - s n)/(A r_c, B r_c)| = 1 for s.

    Returns
    -------
    numpy.ndarray
        Normal thickness, h at the minor-axis ends and h A / B at the major-axis ends.
    """
    sin, cos = _sin_cos(theta)
    r_c = 1.0 - cortex_thickness / b
    (n_a, n_b), _ = _elliptic_frame(sin, cos, a, b)
    p_a, p_b = a * cos, b * sin
    # |(p - s n) / (a r_c, b r_c)|^2 = 1: quadratic c2 s^2 - 2 c1 s + c0 = 0, smaller root
    c2 = (n_a / a) ** 2 + (n_b / b) ** 2
    c1 = p_a * n_a / a**2 + p_b * n_b / b**2
    c0 = 1.0 - r_c**2
    return (c1 - np.sqrt(c1 * c1 - c2 * c0)) / c2


def _check_parameters(a, b, cortex_thickness, cells_per_thickness, grading, aspect, r_in):
    for name, value in (
        ("a", a),
        ("b", b),
        ("cortex_thickness", cortex_thickness),
        ("aspect_ratio", aspect),
        ("inner_radius", r_in),
    ):
        if not (np.isfinite(value) and value > 0):
            msg = f"{name} must be > 0, got {value!r}"
            raise ValueError(msg)
    if int(cells_per_thickness) != cells_per_thickness or cells_per_thickness < 1:
        msg = f"cells_per_thickness must be a positive integer, got {cells_per_thickness!r}"
        raise ValueError(msg)
    if grading < 1:
        msg = f"grading must be >= 1, got {grading!r}"
        raise ValueError(msg)
    interface = 1.0 - cortex_thickness / b
    if not r_in < interface:
        msg = (
            f"inner_radius={r_in!r} must be below the cortex interface r = 1 - h/B = "
            f"{interface:.6g} (a core of at least one row is needed)"
        )
        raise ValueError(msg)


def _radial_nodes(b, cortex_thickness, cells_per_thickness, grading, aspect, r_in):
    """r (or R) of the node lines: the cortex [1 - h/B, 1] in uniform rows, the core graded
    geometrically from the cortex cell height at the interface down to r_in (cell height
    capped at max(dr, 8 dr aspect), as on the rectangle)."""
    n_cortex = int(cells_per_thickness)
    dr = cortex_thickness / b / n_cortex
    interface = 1.0 - cortex_thickness / b
    core = r_in + graded_core_nodes(
        interface - r_in, dr, grading, max_cell=max(dr, 8 * dr * aspect)
    )
    cortex = interface + dr * np.arange(1, n_cortex + 1)
    cortex[-1] = 1.0
    return np.concatenate([core, cortex]), n_cortex


def surface_cells(span, a, cortex_thickness, cells_per_thickness, aspect, multiple):
    """Cells over an angle ``span`` such that the cortex cells at the surface are
    ``aspect`` times wider than high where they are widest: at the minor-axis ends the surface
    arc per dtheta is A and the cell height B dr = h / n (rounded to a multiple of
    ``multiple`` so that the axis ends of the ellipse are nodes)."""
    cells = span * a * cells_per_thickness / (aspect * cortex_thickness)
    return max(multiple, multiple * round(cells / multiple))


def ellipse_grid(
    a: float = 1.2,
    b: float = 1.0,
    cortex_thickness: float = 0.05,
    cells_per_thickness: int = 4,
    grading: float = 1.1,
    aspect_ratio: float = 1.0,
    inner_radius: float = 0.2,
    tangential_cells: int | None = None,
) -> MaterialGrid:
    """Elliptic cross-section in plane strain (figures 6a, 7), on an
    :class:`EllipticAnnulusMapping`.

    Parameters
    ----------
    a, b : float
        Semi-axes A (x) and B (y) of the surface (paper: 1.2, 1.0).
    cortex_thickness : float
        h: the cortex is 1 - h/B <= r <= 1 (thickness h at the minor-axis ends, h A/B at the
        major-axis ends, :func:`cortex_normal_thickness`).
    cells_per_thickness : int
        Uniform cell rows across the cortex.
    grading : float
        Ratio of consecutive core cell heights, growing inward (1 = uniform core).
    aspect_ratio : float
        Tangential over radial size of the surface cortex cells at the minor-axis ends (the
        widest ones; at the major-axis ends the ratio is ``aspect_ratio (B/A)^2``).
    inner_radius : float
        r_in, the elliptic radius of the inner (cavity) boundary.
    tangential_cells : int, optional
        Override the number of theta cells (a multiple of 4 keeps the axes' ends as nodes).

    Returns
    -------
    MaterialGrid
        theta periodic (node sets ``bottom`` = r_in, ``top`` = surface; no left/right).
    """
    _check_parameters(
        a, b, cortex_thickness, cells_per_thickness, grading, aspect_ratio, inner_radius
    )
    radial, n_cortex = _radial_nodes(
        b, cortex_thickness, cells_per_thickness, grading, aspect_ratio, inner_radius
    )
    n_t = tangential_cells or surface_cells(
        2 * np.pi, a, cortex_thickness, cells_per_thickness, aspect_ratio, 4
    )
    if n_t < 3:
        raise ValueError(f"an ellipse needs at least 3 theta cells, got {n_t}")
    theta = np.linspace(0.0, 2 * np.pi, n_t + 1)
    return MaterialGrid.from_mapping(EllipticAnnulusMapping(theta, radial, n_cortex, a=a, b=b))


def ellipsoid_grid(
    a: float = 1.2,
    b: float = 1.0,
    cortex_thickness: float = 0.05,
    cells_per_thickness: int = 4,
    grading: float = 1.1,
    aspect_ratio: float = 1.0,
    inner_radius: float = 0.2,
    tangential_cells: int | None = None,
) -> MaterialGrid:
    """Meridian section of the axisymmetric ellipsoid (figures 6b, 8-11), on a
    :class:`MeridianMapping`.

    Parameters are those of :func:`ellipse_grid`, with A the polar semi-axis (along z) and B
    the equatorial radius; the cortex is 1 - h/B <= R <= 1; theta spans [0, pi] (an even
    number of cells keeps the equator a node line).

    Returns
    -------
    MaterialGrid
        Axisymmetric; node sets ``left`` (theta = 0) and ``right`` (theta = pi) are the nodes
        on the axis, ``bottom`` the inner (cavity) boundary R = r_in, ``top`` the surface.
    """
    _check_parameters(
        a, b, cortex_thickness, cells_per_thickness, grading, aspect_ratio, inner_radius
    )
    radial, n_cortex = _radial_nodes(
        b, cortex_thickness, cells_per_thickness, grading, aspect_ratio, inner_radius
    )
    n_t = tangential_cells or surface_cells(
        np.pi, a, cortex_thickness, cells_per_thickness, aspect_ratio, 2
    )
    if n_t < 2:
        raise ValueError(f"a meridian needs at least 2 theta cells, got {n_t}")
    theta = np.linspace(0.0, np.pi, n_t + 1)
    return MaterialGrid.from_mapping(MeridianMapping(theta, radial, n_cortex, a=a, b=b))
