"""The numpy (or Python) path and the compiled one of the same computation, side by side."""

from dem_simplifier.core import compiled


def both(monkeypatch, compute):
    """``compute()`` without the compiled loops, then with them."""
    results = []
    for flag in (False, True):
        monkeypatch.setattr(compiled, "enabled", flag)
        results.append(compute())
    return results
