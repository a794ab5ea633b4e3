"""Fold measurements on the deformed cortical surface: wavelength, folds, gyrification."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.signal import find_peaks

from ..grids import MaterialGrid
from .surface import surface_coordinate, surface_deflection, surface_length


@dataclass
class FoldMeasures:
    """What the deformed surface shows.

    Attributes
    ----------
    fold_amplitude : float
        Half the peak-to-valley outward deflection (length units).
    wavelength_spacing : float or None
        Distance between the two sulci (deflection minima) nearest the centre, x = 0 or
        theta = 0 (where the imperfection of eq 13 starts the first fold); None with fewer
        than two sulci.
    wavelength_fft : float or None
        Surface length over the dominant wavenumber of the deflection (its FFT without the
        mean); None for a flat surface.
    n_folds : int
        Number of gyri: deflection maxima standing out by at least ``prominence``.
    gyrification_index : float
        Deformed surface length over the length of its convex hull (1 for a flat surface).
    """

    fold_amplitude: float
    wavelength_spacing: float | None
    wavelength_fft: float | None
    n_folds: int
    gyrification_index: float

    def to_dict(self) -> dict:
        return asdict(self)


def _peaks(values: np.ndarray, prominence: float, periodic: bool) -> np.ndarray:
    """Indices of the maxima standing out by ``prominence`` (wrapping around if periodic)."""
    if not periodic:
        return find_peaks(values, prominence=prominence)[0]
    n = len(values)
    peaks = find_peaks(np.tile(values, 3), prominence=prominence)[0]
    return np.unique(peaks[(peaks >= n) & (peaks < 2 * n)] - n)


def _arc_length(points: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))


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
    gyri = _peaks(deflection, threshold, grid.periodic)
    sulci = _peaks(-deflection, threshold, grid.periodic)
    along = surface_coordinate(grid, positions)
    centre = 0.5 * (along[0] + along[-1])
    spacing = None
    if len(sulci) >= 2:
        order = sulci[np.argsort(np.abs(along[sulci] - centre))]
        left = [s for s in order if along[s] <= centre]
        right = [s for s in order if along[s] > centre]
        if left and right:
            spacing = float(abs(along[right[0]] - along[left[0]]))
        else:  # both on one side: the two nearest
            spacing = float(abs(along[order[1]] - along[order[0]]))
    fft = dominant_wavelength(grid, positions, deflection) if amplitude > 1e-12 * h else None
    gyrification = _arc_length(surface) / _upper_hull_length(surface)
    return FoldMeasures(amplitude, spacing, fft, len(gyri), gyrification)
