"""Fold measurements on the deformed cortical surface: wavelength, folds, gyrification."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.spatial import ConvexHull

from ..grids import MaterialGrid
from .peaks import prominent_peaks
from .surface import GLOBAL_MODES, surface_coordinate, surface_deflection, surface_length


@dataclass
class FoldMeasures:
    """What the deformed surface shows.

    Attributes
    ----------
    fold_amplitude : float
        Half the peak-to-valley outward deflection (length units).
    wavelength_spacing : float or None
        Distance along the surface between the two sulci (deflection minima) nearest the
        middle of the surface (x = 0 on the rectangle, where the imperfection of eq 13 starts
        the first fold); None with fewer than two sulci. Each sulcus is located between the
        nodes, at the vertex of the parabola through its node and the two neighbours, so the
        spacing is not rounded to the node spacing.
    wavelength_mean : float or None
        Mean spacing of consecutive sulci over the whole surface (a closed surface: its
        length over the number of sulci); None with fewer than two sulci on an open one.
    wavelength_fft : float or None
        Surface length over the dominant wavenumber of the deflection (its FFT without the
        mean); None for a flat surface.
    n_folds : int
        Number of gyri: deflection maxima standing out by at least ``prominence``; on the
        meridian of an axisymmetric body, around its whole section (the meridian and its
        mirror image, so a gyrus at a pole counts once and the others twice: cos 8 theta
        gives 8).
    gyrification_index : float
        Deformed surface length over the length of its convex hull (1 for a flat surface);
        on the meridian of an axisymmetric body, of the section mirrored about the axis.
    dominant_mode : int or None
        Curved bodies: the angular mode k (cos k theta, lobes around the whole section) with
        the largest Fourier amplitude in the deflection, modes n <= 2 excluded (they are
        removed as the global shape); None on the rectangle.
    """

    fold_amplitude: float
    wavelength_spacing: float | None
    wavelength_fft: float | None
    wavelength_mean: float | None
    n_folds: int
    gyrification_index: float
    dominant_mode: int | None = None

    def to_dict(self) -> dict:
        return asdict(self)


def _arc_length(points: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))


def _vertex(along: np.ndarray, values: np.ndarray, i: int, length: float | None) -> float:
    """Position of the extremum near node ``i``: the vertex of the parabola through it and
    its two neighbours (wrapping around a closed surface of ``length``; an end node of an
    open surface stays where it is)."""
    n = len(values)
    if length is None and (i == 0 or i == n - 1):
        return float(along[i])
    j = np.array([i - 1, i, i + 1])
    s = along[j % n] + length * (j // n) if length is not None else along[j]
    s = s - s[1]
    curvature, slope, _ = np.polyfit(s, values[j % n], 2)
    shift = -slope / (2 * curvature) if curvature != 0 else 0.0
    return float(along[i] + np.clip(shift, s[0], s[2]))


def _closed_hull_gyrification(grid: MaterialGrid, surface: np.ndarray) -> float:
    """Surface length over hull length of a curved section (closed, or a mirrored meridian)."""
    if grid.periodic:
        closed = np.vstack([surface, surface[:1]])
        return _arc_length(closed) / ConvexHull(surface).area  # .area: perimeter in 2D
    mirrored = np.vstack([surface, surface * [-1.0, 1.0]])
    return 2 * _arc_length(surface) / ConvexHull(mirrored).area


def _upper_hull_length(points: np.ndarray) -> float:
    """Length of the upper convex hull of an x-ordered open curve (monotone chain)."""
    hull: list[np.ndarray] = []
    for p in points[np.argsort(points[:, 0], kind="stable")]:
        while len(hull) >= 2:
            a, b = hull[-2], hull[-1]
            if (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= 0:
                hull.pop()  # b is below the chord a-p: not on the upper hull
            else:
                break
        hull.append(p)
    return _arc_length(np.array(hull))


def dominant_wavelength(grid: MaterialGrid, positions, deflection) -> float | None:
    """Surface length over the dominant wavenumber of ``deflection`` along the surface
    (its FFT without the mean, on the surface nodes, which are evenly spaced in X)."""
    deflection = np.asarray(deflection, dtype=float)
    if not np.any(deflection - deflection.mean()):
        return None
    spectrum = np.abs(np.fft.rfft(deflection - deflection.mean()))
    k = int(np.argmax(spectrum[1:]) + 1)
    return surface_length(grid, positions) / k


def measure_folds(
    grid: MaterialGrid, positions: np.ndarray, cortex_thickness: float, prominence: float = 0.05
) -> FoldMeasures:
    """Fold measures of the surface of ``grid`` at ``positions``.

    Parameters
    ----------
    grid : MaterialGrid
        The grid (its surface nodes, in order).
    positions : numpy.ndarray
        Deformed node positions (n_nodes, 2).
    cortex_thickness : float
        h; ``prominence`` is in units of h.
    prominence : float
        How far a gyrus or sulcus must stand out of its surroundings to count.
    """
    deflection = surface_deflection(grid, positions)
    surface = positions[grid.surface_nodes]
    amplitude = 0.5 * float(np.ptp(deflection))
    h = cortex_thickness
    threshold = prominence * h
    section = deflection
    if not (grid.mapping.is_flat or grid.periodic):  # a meridian: theta and 2 pi - theta
        section = np.concatenate([deflection, deflection[-2:0:-1]])
    gyri = prominent_peaks(section, threshold, not grid.mapping.is_flat)
    mode = None
    if not grid.mapping.is_flat and amplitude > 0:
        spectrum = np.abs(np.fft.rfft(section))
        spectrum[: GLOBAL_MODES + 1] = 0.0
        mode = int(np.argmax(spectrum))
    sulci = prominent_peaks(-deflection, threshold, grid.periodic)
    along = surface_coordinate(grid, positions)
    length = surface_length(grid, positions) if grid.periodic else None
    where = np.sort([_vertex(along, deflection, i, length) for i in sulci])
    centre = 0.5 * (along[0] + along[-1])
    spacing = mean = None
    if len(where) >= 2:
        order = where[np.argsort(np.abs(where - centre))]
        left, right = order[order <= centre], order[order > centre]
        if left.size and right.size:
            spacing = float(right[0] - left[0])
        else:  # both on one side: the two nearest
            spacing = float(abs(order[1] - order[0]))
        mean = float((where[-1] - where[0]) / (len(where) - 1))
    if length is not None and len(where) >= 1:
        mean = length / len(where)
    fft = dominant_wavelength(grid, positions, deflection) if amplitude > 1e-12 * h else None
    if grid.mapping.is_flat:
        gyrification = _arc_length(surface) / _upper_hull_length(surface)
    else:
        gyrification = _closed_hull_gyrification(grid, surface)
    return FoldMeasures(amplitude, spacing, fft, mean, len(gyri), gyrification, mode)
