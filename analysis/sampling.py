"""The sampling rate of a logged time column (the analysis takes arrays, never files)."""
from __future__ import annotations

import numpy as np


def sampling_rate(time, rtol=1e-6):
    """Sampling rate (Hz) of a uniformly sampled time column (s); ValueError if it is not uniform."""
    t = np.asarray(time, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ValueError("time must be a 1-D array of at least 2 sample times")
    if not np.all(np.isfinite(t)):
        raise ValueError("time contains NaN or infinite values")
    dt = np.diff(t)
    step = (t[-1] - t[0]) / (t.size - 1)
    if not step > 0 or np.max(np.abs(dt - step)) > rtol * step + 1e-12 * max(abs(t[0]), abs(t[-1])):
        raise ValueError(f"time is not uniformly sampled (steps from {dt.min()!r} to {dt.max()!r} s)")
    return 1.0 / step
