"""Splitting long runs of work into batches of bounded size, to bound working memory, and into
parts to run on threads at once.

Parts run on threads only where their work releases the GIL: numba's loops (compiled ``nogil``)
and numpy's.  Every part computes its own items' results, so the results do not depend on the
number of threads.  ``DEM_SIMPLIFIER_THREADS`` sets the number (default: the cores this process
may run on); the local tile workers, and the tasks a Dask worker runs at once, share the cores among
them (:func:`set_threads`).
"""

import itertools
import os
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from .errors import InputError


def _cores():
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0)) or 1
    return os.cpu_count() or 1


def _threads_from_environment():
    value = os.environ.get("DEM_SIMPLIFIER_THREADS", "").strip()
    if not value:
        return _cores()
    if not value.isdigit() or int(value) < 1:
        raise InputError(f"DEM_SIMPLIFIER_THREADS={value!r} is not a positive whole number; set it to 1 or more")
    return int(value)


# Threads for independent parts of work that releases the GIL: one per core unless
# DEM_SIMPLIFIER_THREADS says otherwise, read at the first use (where a bad value fails the run
# with its message, not the plugin's loading).
THREADS = None
# Fewer items than this stay in one part without their work being estimated: the estimate and
# the hand-over cost more than they could save.
MIN_WEIGHED_ITEMS = 64
# Parts per thread, at most: a thread the system holds back then delays a small part only.
PARTS_PER_THREAD = 4
_pool = None
_pool_lock = threading.Lock()
_in_pool = threading.local()


def threads():
    """The number of threads that parts of one piece of work run on."""
    global THREADS
    if THREADS is None:
        THREADS = _threads_from_environment()
    return THREADS


def set_threads(count):
    """Run parts on ``count`` threads from now on (a tile worker process gets its share of the
    cores)."""
    global THREADS, _pool
    with _pool_lock:
        THREADS = max(int(count), 1)
        if _pool is not None:
            _pool.shutdown(wait=False)
            _pool = None


def _mark_pool_thread():
    _in_pool.busy = True


def _shared_pool():
    global _pool
    with _pool_lock:
        if _pool is None:
            _pool = ThreadPoolExecutor(
                max_workers=max(threads() - 1, 1), thread_name_prefix="dem-simplifier", initializer=_mark_pool_thread
            )
        return _pool


def thread_parts(count, min_weight, weights=None):
    """Split ``count`` consecutive items into at most :data:`PARTS_PER_THREAD` parts per thread
    of about equal total work, none lighter than about ``min_weight``.

    ``weights`` is a function returning each item's estimated work (an array of ``count``); it is
    called only when the items might be split (more than one thread, and at least
    :data:`MIN_WEIGHED_ITEMS` items).  Without it each item weighs 1.  Returns the index where
    each part starts, followed by ``count``: one part when the work is too light to share, with
    one thread, and always within a thread of the pool (whose parts would wait on each other).
    """
    one_part = np.array([0, count])
    if threads() < 2 or getattr(_in_pool, "busy", False):
        return one_part
    if weights is None:
        if count < 2 * min_weight:
            return one_part
        work = np.ones(count)
    elif count < MIN_WEIGHED_ITEMS:
        return one_part
    else:
        work = weights()
    total = float(np.sum(work))
    most = PARTS_PER_THREAD * threads()
    parts = min(most, count, int(total // min_weight)) if min_weight > 0 else min(most, count)
    if parts < 2:
        return one_part
    cuts = np.searchsorted(np.cumsum(work), total * np.arange(1, parts) / parts, side="right")
    return np.unique(np.concatenate([[0], np.minimum(cuts, count), [count]]))


def in_parts(function, bounds):
    """``[function(start, stop) for each part]`` of ``bounds`` (:func:`thread_parts`), on this
    thread and the shared pool's at once.  Each thread takes the next part left until none is, so
    that a thread the system holds back does not hold back the others.  After a failure no part
    is started; every part started runs to its end before the first exception is raised again."""
    spans = [(int(start), int(stop)) for start, stop in zip(bounds[:-1], bounds[1:])]
    if len(spans) == 1:
        return [function(*spans[0])]
    results = [None] * len(spans)
    claims = itertools.count()  # next() on it is atomic: each part goes to one thread
    failures = []

    def work():
        while not failures:
            k = next(claims)
            if k >= len(spans):
                return
            try:
                results[k] = function(*spans[k])
            except BaseException as error:
                failures.append(error)

    helpers = [_shared_pool().submit(work) for _ in range(min(threads(), len(spans)) - 1)]
    work()
    for helper in helpers:
        helper.result()
    if failures:
        raise failures[0]
    return results


def joined_parts(function, bounds):
    """:func:`in_parts` of a ``function`` returning a tuple of arrays: each array of the parts'
    tuples concatenated in order (one part's tuple as it is)."""
    parts = in_parts(function, bounds)
    if len(parts) == 1:
        return tuple(parts[0])
    return tuple(np.concatenate(values) for values in zip(*parts))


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
