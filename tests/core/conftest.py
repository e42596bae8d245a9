"""Fixtures of the core tests."""

import pytest
from terrain import TERRAINS


@pytest.fixture(params=sorted(TERRAINS), ids=str)
def terrain(request):
    """(name, band array) of each synthetic terrain; nodata is -9999 where present."""
    return request.param, TERRAINS[request.param]()


@pytest.fixture(params=["numpy", "compiled"])
def backend(request, monkeypatch):
    """Run the test with numpy only, then with the compiled loops (skipped without numba)."""
    from dem_simplifier.core import compiled

    if request.param == "compiled" and not compiled.NUMBA_AVAILABLE:
        pytest.skip("numba is not installed")
    monkeypatch.setattr(compiled, "enabled", request.param == "compiled")
    return request.param
