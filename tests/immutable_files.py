"""Files and folders made immutable (``chattr +i``) for a test, where the machine allows it.

Root ignores permissions, so an immutable file is the one way a test run as root can meet a
destination that cannot be replaced.  ``chattr`` needs e2fsprogs and a file system that keeps the
flag; where either is missing the tests that need it are skipped.
"""

import shutil
import subprocess
from contextlib import contextmanager

import pytest


def made_immutable(path):
    """Whether ``path`` could be made immutable; undo it with :func:`made_mutable`."""
    chattr = shutil.which("chattr")
    return chattr is not None and subprocess.run([chattr, "+i", str(path)], capture_output=True).returncode == 0


def made_mutable(path):
    subprocess.run([shutil.which("chattr"), "-i", str(path)], check=True)


@contextmanager
def immutable(path):
    """``path`` immutable for the block; the test is skipped where that is not possible."""
    if not made_immutable(path):
        pytest.skip("chattr +i is not available or not allowed here")
    try:
        yield path
    finally:
        made_mutable(path)
