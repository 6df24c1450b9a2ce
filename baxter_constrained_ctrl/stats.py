"""
The one statistics helper: the median, 99th percentile and maximum of a sample.

Every timing or error distribution the package reports has these keys, in the unit of
the values (the key that holds the dictionary names the unit: ``step_time_ms``).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt


def distribution(values: npt.ArrayLike, scale: float = 1.0,
                 empty: float | None = None) -> dict[str, float | None]:
    """
    Return ``{'median', 'p99', 'max'}`` of ``values`` times ``scale``.

    An empty sample gives ``empty`` for the three statistics (None: "no data").
    """
    x = np.asarray(values, dtype=float).ravel() * scale
    if x.size == 0:
        return {'median': empty, 'p99': empty, 'max': empty}
    return {'median': float(np.median(x)), 'p99': float(np.percentile(x, 99)),
            'max': float(x.max())}


__all__ = ['distribution']
