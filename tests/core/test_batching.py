"""Splitting work into batches and into parts on threads (core/batching.py)."""

import subprocess
import sys
import threading

import numpy as np
import pytest

from dem_simplifier.core import batching
from dem_simplifier.core.batching import batch_bounds, in_parts, joined_parts, ranks_in_runs, thread_parts


@pytest.fixture
def four_threads(monkeypatch):
    monkeypatch.setattr(batching, "THREADS", 4)
    monkeypatch.setattr(batching, "_pool", None)
    yield
    if batching._pool is not None:
        batching._pool.shutdown(wait=True)


def test_batches_bound_their_total_length():
    lengths = np.array([3, 1, 4, 1, 5, 9, 2, 6])
    bounds = batch_bounds(lengths, 8)
    assert bounds[0] == 0 and bounds[-1] == len(lengths)
    for start, stop in zip(bounds[:-1], bounds[1:]):
        assert stop > start
        assert lengths[start:stop].sum() <= 8 or stop == start + 1


def test_ranks_in_runs_count_from_zero_in_each_run():
    assert ranks_in_runs([2, 0, 3, 1]).tolist() == [0, 1, 0, 1, 2, 0]


@pytest.mark.parametrize("seed", range(5))
def test_thread_parts_split_the_items_into_parts_of_about_equal_weight(four_threads, seed):
    weights = np.random.default_rng(seed).exponential(10.0, size=1000)
    bounds = thread_parts(len(weights), 1.0, lambda: weights)
    parts = batching.PARTS_PER_THREAD * 4
    assert bounds[0] == 0 and bounds[-1] == len(weights) and len(bounds) == parts + 1
    assert np.all(np.diff(bounds) > 0)
    part_weights = np.add.reduceat(weights, bounds[:-1])
    # Each part within the heaviest single item of an equal share.
    assert np.all(np.abs(part_weights - weights.sum() / parts) <= weights.max() + 1e-9)


def test_light_work_stays_in_few_parts(four_threads):
    assert thread_parts(10, 4.0).tolist() == [0, 5, 10]
    assert thread_parts(10, 100.0).tolist() == [0, 10]
    assert thread_parts(0, 1.0).tolist() == [0, 0]
    assert thread_parts(3, 0.0).tolist() == [0, 1, 2, 3]


def test_the_work_is_estimated_only_where_it_may_be_split(four_threads, monkeypatch):
    def never():
        raise AssertionError("estimated")

    assert thread_parts(batching.MIN_WEIGHED_ITEMS - 1, 1.0, never).tolist() == [0, batching.MIN_WEIGHED_ITEMS - 1]
    monkeypatch.setattr(batching, "THREADS", 1)
    assert thread_parts(10_000, 1.0, never).tolist() == [0, 10_000]


def test_one_thread_makes_one_part(monkeypatch):
    monkeypatch.setattr(batching, "THREADS", 1)
    assert thread_parts(10_000, 1.0).tolist() == [0, 10_000]


def test_parts_run_on_threads_at_once_and_come_back_in_order(four_threads):
    barrier = threading.Barrier(4, timeout=30)

    def part(start, stop):
        # Every part waits for the others: they only get here together if they run at once.
        barrier.wait()
        return start, stop, threading.current_thread().name

    results = in_parts(part, np.array([0, 3, 5, 9, 12]))
    assert [(start, stop) for start, stop, _ in results] == [(0, 3), (3, 5), (5, 9), (9, 12)]
    assert len({name for _, _, name in results}) == 4


def test_joined_parts_concatenate_each_array_of_the_parts_in_order(four_threads):
    values = np.arange(100)

    def halves(start, stop):
        return values[start:stop], -values[start:stop]

    bounds = np.array([0, 10, 11, 60, 100])
    evens, odds = joined_parts(halves, bounds)
    assert evens.tolist() == values.tolist() and odds.tolist() == (-values).tolist()
    one_part = joined_parts(halves, np.array([0, 100]))
    assert one_part[0].base is values  # the one part's arrays as they are


def test_a_held_back_thread_delays_its_own_part_only(four_threads):
    # The first part taken sleeps: the other threads take every other part meanwhile.
    slow = threading.Event()
    taken = []

    def part(start, stop):
        if not taken:
            taken.append(threading.current_thread().name)
            slow.wait(1.0)
        return threading.current_thread().name

    names = in_parts(part, np.arange(0, 41, 1))
    assert names.count(taken[0]) == 1
    assert len(names) == 40


def test_a_part_inside_a_part_of_the_pool_is_not_split_again(four_threads):
    def part(start, stop):
        return threading.current_thread().name.startswith("dem-simplifier"), thread_parts(100, 1.0).tolist()

    results = in_parts(part, np.arange(0, 13))
    assert any(in_pool for in_pool, _ in results)
    for in_pool, bounds in results:
        if in_pool:
            assert bounds == [0, 100]
        else:
            assert len(bounds) > 2


def test_a_failing_part_fails_the_call_after_every_started_part_ended(four_threads):
    ended = []

    def part(start, stop):
        if start == 0:
            raise ValueError("part 0 failed")
        threading.Event().wait(0.2)
        ended.append(start)
        return start

    with pytest.raises(ValueError, match="part 0 failed"):
        in_parts(part, np.array([0, 1, 2, 3]))
    # Every part that started has ended: none is left running after the call.
    ended_then = list(ended)
    threading.Event().wait(0.3)
    assert ended == ended_then

    def late_failure(start, stop):
        if start == 2:
            raise RuntimeError("part 2 failed")
        return start

    with pytest.raises(RuntimeError, match="part 2 failed"):
        in_parts(late_failure, np.array([0, 1, 2, 3]))


def _threads_in_child(value, code="from dem_simplifier.core import batching; print(batching.threads())"):
    environment = {"DEM_SIMPLIFIER_THREADS": value, "PYTHONPATH": ":".join(sys.path)}
    return subprocess.run([sys.executable, "-c", code], env=environment, capture_output=True, text=True)


def test_the_environment_sets_the_threads():
    assert _threads_in_child("3").stdout.strip() == "3"


@pytest.mark.parametrize("value", ["0", "two", "-1"])
def test_a_bad_thread_count_is_refused_with_the_fix(value):
    child = _threads_in_child(value)
    assert child.returncode != 0
    assert "InputError" in child.stderr
    assert f"DEM_SIMPLIFIER_THREADS={value!r} is not a positive whole number; set it to 1 or more" in child.stderr
    # Only where the threads are asked for: the library (and the plugin) still load.
    assert _threads_in_child(value, "import dem_simplifier.core; print('loaded')").stdout.strip() == "loaded"


def test_numpy_parts_are_larger_than_compiled_ones(monkeypatch):
    # numpy's loops take the GIL back between calls: small parts of them lose on threads.
    from dem_simplifier.core import compiled

    monkeypatch.setattr(compiled, "enabled", True)
    assert compiled.lightest_part(100) == 100
    monkeypatch.setattr(compiled, "enabled", False)
    assert compiled.lightest_part(100) == 100 * compiled.NUMPY_PART_FACTOR
