"""The summary metrics' building blocks against independent statements (scipy)."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.mark.parametrize(("samples", "width"), [(1, 1), (7, 3), (100, 100), (20001, 5001),
                                                (999, 7)])  # fmt: skip
def test_window_maxima_equal_scipy_maximum_filter(samples, width):
    from scipy.ndimage import maximum_filter1d

    from robtrack.metrics import window_maxima

    values = np.abs(np.random.default_rng(width).normal(size=samples))
    expected = maximum_filter1d(values, size=width, origin=(width - 1) // 2, mode="nearest")
    np.testing.assert_array_equal(window_maxima(values, width), expected[width - 1 :])
    assert window_maxima(values, samples + 1).size == 0
