"""Splitting long runs of work into batches of bounded size, to bound working memory, and the
threads to run independent parts on."""

import os

import numpy as np

# Threads for independent parts of numpy work that releases the GIL: one per core.
THREADS = os.cpu_count() or 1


def batch_bounds(lengths, max_total):
    """Split consecutive items into batches whose ``lengths`` add up to at most ``max_total``.

    An item longer than ``max_total`` forms a batch of its own.  Returns the index where each
    batch starts, followed by ``len(lengths)``; pairs of neighbours are ``start, stop`` slices.
    """
    ends = np.cumsum(lengths)
    bounds = [0]
    while bounds[-1] < len(lengths):
        start = bounds[-1]
        done = ends[start - 1] if start else 0
        stop = int(np.searchsorted(ends, done + max_total, side="right"))
        bounds.append(max(stop, start + 1))
    return np.array(bounds)


def ranks_in_runs(count):
    """``0, 1, ..., count[i] - 1`` for each ``i``, concatenated (int64): each item's rank in its
    run when runs of ``count`` items are laid end to end."""
    count = np.asarray(count, dtype=np.int64)
    return np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
