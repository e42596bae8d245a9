"""Hypothesis profiles of the ε-TIN's property tests (test_properties.py).

``ci``, the default, is what ``make test`` runs: a few dozen derandomized examples per test, the
same on every run, so a failure in CI is reproduced by running the test again.  ``nightly``
draws a thousand new examples per method and nodata mode; select it with
``DEM_SIMPLIFIER_HYPOTHESIS=nightly``.  Neither keeps an example database; hypothesis' caches go
to build/hypothesis.
"""

import os
from pathlib import Path

import pytest

try:
    import hypothesis
except ImportError:  # the property tests skip themselves; the other tests here need no profile
    hypothesis = None

PROFILE_VARIABLE = "DEM_SIMPLIFIER_HYPOTHESIS"

if hypothesis is not None:
    from hypothesis.configuration import set_hypothesis_home_dir

    # Hypothesis keeps caches even without an example database: in build/, which git ignores.
    set_hypothesis_home_dir(Path(__file__).resolve().parents[3] / "build" / "hypothesis")
    PROFILES = {
        "ci": hypothesis.settings(max_examples=40, deadline=None, derandomize=True, database=None, print_blob=True),
        "nightly": hypothesis.settings(max_examples=1000, deadline=None, database=None, print_blob=True),
    }
    for name, profile in PROFILES.items():
        hypothesis.settings.register_profile(name, profile)
    chosen = os.environ.get(PROFILE_VARIABLE, "ci")
    if chosen not in PROFILES:
        raise pytest.UsageError(f"{PROFILE_VARIABLE} is one of {', '.join(PROFILES)}, got {chosen!r}")
    hypothesis.settings.load_profile(chosen)
