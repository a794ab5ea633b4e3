"""Prominent peaks, against scipy.signal.find_peaks (which the analysis does not import)."""

import numpy as np
import pytest
from scipy.signal import find_peaks

from gridfold.analysis.peaks import prominent_peaks


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("prominence", [0.0, 0.1, 0.5])
def test_peaks_match_scipy_find_peaks(seed, prominence):
    rng = np.random.default_rng(seed)
    x = np.linspace(0, 6 * np.pi, 400)
    values = np.sin(x) + 0.3 * np.sin(7.3 * x + seed) + 0.05 * rng.standard_normal(x.size)
    expected = find_peaks(values, prominence=prominence)[0]
    np.testing.assert_array_equal(prominent_peaks(values, prominence), expected)


@pytest.mark.parametrize("shift", [0, 1, 17, 50])
def test_periodic_peaks_do_not_depend_on_where_the_profile_starts(shift):
    theta = np.linspace(0, 2 * np.pi, 120, endpoint=False)
    values = np.cos(8 * theta) + 0.2 * np.cos(3 * theta)
    peaks = prominent_peaks(np.roll(values, -shift), 0.1, periodic=True)
    assert len(peaks) == 8  # one per lobe, including one at the seam
    np.testing.assert_array_equal(
        np.sort((peaks + shift) % 120), prominent_peaks(values, 0.1, True)
    )
