"""A long time series drawn span by span: which steps stand for each span of steps."""

from __future__ import annotations

import numpy as np

LINE_SPANS = 2000
"""A time series of more steps than this is drawn span by span: the steps split into this many
spans of equal length, each drawn by its lowest and its highest step (in step order) and by the
first step of it that a violation or clipping mark falls on. At a chart's width that is the same
picture as every step (a span is under a pixel), in a fraction of the data the browser and the
server handle: a 100,000-step run's line is 4,000 points, not 100,000."""


def _span_size(steps: int) -> int:
    """Steps per span: 1 (every step drawn) up to LINE_SPANS steps."""
    return 1 if steps <= LINE_SPANS else -(-steps // LINE_SPANS)


def _envelope(y: np.ndarray, k: int) -> np.ndarray:
    """Indices of each span's lowest and highest value (spans of k steps) and of the last step, in order."""
    if k == 1:
        return np.arange(len(y))
    n = len(y)
    rows = -(-n // k)
    low, high = np.full(rows * k, np.inf), np.full(rows * k, -np.inf)  # the padding is never picked
    low[:n] = np.where(np.isnan(y), np.inf, y)
    high[:n] = np.where(np.isnan(y), -np.inf, y)
    start = np.arange(rows) * k
    picks = np.concatenate([start + low.reshape(rows, k).argmin(axis=1), start + high.reshape(rows, k).argmax(axis=1),
                            [0, n - 1]])
    return np.unique(picks[picks < n])


def _first_marked(mask: np.ndarray, k: int) -> np.ndarray:
    """Indices of the first True step of each span of k steps that has one."""
    if k == 1:
        return np.flatnonzero(mask)
    n = len(mask)
    rows = -(-n // k)
    padded = np.zeros(rows * k, dtype=bool)
    padded[:n] = mask
    grid = padded.reshape(rows, k)
    has = grid.any(axis=1)
    return (np.arange(rows) * k + grid.argmax(axis=1))[has]
