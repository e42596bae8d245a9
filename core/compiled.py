"""Optional compiled loops: numba, when it is installed.

The hot loops of the ε-TIN (the refinement's scans, flips and bookkeeping, the star fit, the
insertion, the independent check) exist twice: vectorized numpy, always available, and plain
loops compiled by numba, which visit each cell once instead of building arrays of every
(triangle, cell) pair.  Both give the same TIN bit for bit; the tests check it.  numba is
imported only when a compiled loop first runs, and its machine code is cached beside the modules
(``cache=True``), so only the first run on a machine pays for the compilation.

Install numba for the speed (Plugins ▸ DEM Simplifier ▸ Optional packages…, or ``pip install
numba``); set ``DEM_SIMPLIFIER_COMPILED=0`` to use numpy only.
"""

import functools
import importlib.util
import os

import numpy as np

NUMBA_AVAILABLE = importlib.util.find_spec("numba") is not None
# Read at every call: tests and benchmarks switch it.
enabled = NUMBA_AVAILABLE and os.environ.get("DEM_SIMPLIFIER_COMPILED", "1") != "0"


def use_compiled():
    """True when the compiled loops are to be used."""
    return enabled


# numpy's loops take the GIL back between calls: a part of numpy work needs this many times the
# work of a compiled part to gain from a thread of its own (on the 600² DEM at 0.2 %, parts as
# small as the compiled ones made two threads 1.17x one thread's time on the numpy path).
NUMPY_PART_FACTOR = 4


def lightest_part(minimum):
    """The least work worth a thread of its own (:func:`.batching.thread_parts`): ``minimum``
    for the compiled loops, :data:`NUMPY_PART_FACTOR` times more for numpy's."""
    return minimum if use_compiled() else minimum * NUMPY_PART_FACTOR


def flags(mask, ndim=1):
    """``mask`` for the compiled loops, which take an empty mask (of ``ndim`` dimensions) for
    None, "every cell"."""
    return np.zeros((0,) * ndim, dtype=bool) if mask is None else mask


def jit(function):
    """``function`` compiled by numba in nopython mode, its machine code cached on disk.

    Call only from modules imported lazily, once :func:`use_compiled` said yes.
    """
    import numba

    return numba.njit(cache=True, nogil=True)(function)


def twin(package, module):
    """A function returning the compiled twin ``module`` of ``package`` (a name such as
    ``"compiled_fit"``) when the compiled loops are to run (:func:`use_compiled`, read at every
    call), else None; the twin is imported, and numba with it, only then (once: a run asks
    thousands of times)."""
    load = functools.cache(lambda: importlib.import_module(f".{module}", package))

    def compiled():
        return load() if use_compiled() else None

    return compiled
