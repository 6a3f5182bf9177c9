"""Shared fixtures for the host tests."""
import os
from pathlib import Path

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

REPO_ROOT = Path(__file__).resolve().parents[2]


def ground_motion_dir():
    """<repo>/../shared/data/ground-motions (RTHS_GM_DIR overrides), or None."""
    env = os.environ.get("RTHS_GM_DIR")
    p = Path(env) if env else REPO_ROOT.parent / "shared" / "data" / "ground-motions"
    return p if p.is_dir() else None


@pytest.fixture(scope="session")
def gm_dir():
    p = ground_motion_dir()
    if p is None:
        pytest.skip(f"ground motions not found at {REPO_ROOT.parent / 'shared' / 'data' / 'ground-motions'} "
                    "(CI puts shared/ beside the clone; or set RTHS_GM_DIR)")
    return p


def j1_loop(x_t, x_m, max_lag=49):
    """The reference of J1 (the first implementation, ed3767b): every lag by two passes,
    the first lag with the largest correlation wins (indices.tracking_delay must agree)."""
    n = x_t.size
    best, best_lag = -np.inf, 0
    for lag in range(max_lag + 1):
        a = x_m[lag:] - x_m[lag:].mean()
        b = x_t[:n - lag] - x_t[:n - lag].mean()
        den = np.sqrt(np.dot(a, a) * np.dot(b, b))
        r = np.dot(a, b) / den if den > 0 else -np.inf
        if r > best:
            best, best_lag = r, lag
    return best_lag
