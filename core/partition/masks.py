"""Subsets of a point set as packed bitmasks: one row of ``ceil(n / 8)`` bytes per subset.

The partition engine memoizes constraints by the subset of points a region covers (Agarwal &
Suri's condition (3.1) makes that subset all that matters); packed rows hash as bytes and combine
with numpy's bitwise operators.
"""

import numpy as np

_POPCOUNT = np.array([bin(i).count("1") for i in range(256)], dtype=np.int64)


def n_bytes(n):
    """Bytes per packed subset of ``n`` points."""
    return max(1, (int(n) + 7) // 8)


def pack(members):
    """Packed rows of a boolean array ``(..., n)``: bit ``i`` of a row is point ``i``."""
    members = np.asarray(members, dtype=bool)
    packed = np.packbits(members, axis=-1, bitorder="little")
    if packed.shape[-1] == 0:
        packed = np.zeros(members.shape[:-1] + (1,), dtype=np.uint8)
    return packed


def unpack(masks, n):
    """The boolean membership ``(..., n)`` of packed rows."""
    return np.unpackbits(np.asarray(masks, dtype=np.uint8), axis=-1, count=n, bitorder="little").astype(bool)


def popcount(masks):
    """Number of points in each packed row."""
    return _POPCOUNT[np.asarray(masks, dtype=np.uint8)].sum(axis=-1)


def is_empty(masks):
    return ~np.asarray(masks, dtype=np.uint8).any(axis=-1)


def bit(index, n):
    """The packed row of the single point ``index``."""
    members = np.zeros(n, dtype=bool)
    members[index] = True
    return pack(members)
