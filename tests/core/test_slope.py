import numpy as np
import pytest

from dem_simplifier.core import slope


@pytest.mark.parametrize("geographic", [False, True])
def test_slope_and_aspect_in_batches_are_those_of_each_triangle(monkeypatch, geographic):
    rng = np.random.default_rng(5)
    vertices = np.column_stack([rng.uniform(10, 11, 40), rng.uniform(45, 46, 40), rng.normal(size=40)])
    triangles = rng.integers(0, 40, size=(101, 3))
    whole = slope.slope_aspect(vertices, triangles, geographic)
    monkeypatch.setattr(slope, "TRIANGLES_PER_BATCH", 7)
    batched = slope.slope_aspect(vertices, triangles, geographic)
    for one_batch, in_batches in zip(whole, batched):
        np.testing.assert_array_equal(in_batches, one_batch)
    one = [slope.slope_aspect(vertices, triangles[k : k + 1], geographic) for k in (0, 50, 100)]
    np.testing.assert_array_equal(batched[0][[0, 50, 100]], [s[0][0] for s in one])


def test_no_triangles_have_no_slopes():
    slopes, aspects = slope.slope_aspect(np.zeros((3, 3)), np.zeros((0, 3), dtype=np.int64))
    assert slopes.shape == aspects.shape == (0,)
