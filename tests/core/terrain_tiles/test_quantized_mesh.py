"""One tile's bytes read back by the tests' own reader, past the 16-bit index limit too; the oct
normals within their quantization; layer.json's ranges hold exactly the tiles given."""

import dataclasses

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from quantized_mesh_checks import MAX_SHORT, oct_decode, read_tile, to_ecef

from dem_simplifier.core.terrain_tiles.quantized_mesh import QuantizedTile, encode_tile, oct_encode
from dem_simplifier.core.terrain_tiles.scheme import available_ranges


def grid_tile(side, seed):
    """A ``side`` x ``side`` grid tile of random heights, its vertices shuffled."""
    rng = np.random.default_rng(seed)
    steps = np.rint(np.linspace(0, MAX_SHORT, side)).astype(np.uint16)
    v, u = np.meshgrid(steps, steps, indexing="ij")
    index = np.arange(side * side).reshape(side, side)
    a, b, c, d = index[:-1, :-1], index[:-1, 1:], index[1:, :-1], index[1:, 1:]
    triangles = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)])
    shuffle = rng.permutation(side * side)
    renumber = np.argsort(shuffle)
    return QuantizedTile(
        12,
        1234,
        3000,
        u.ravel()[shuffle],
        v.ravel()[shuffle],
        rng.integers(0, MAX_SHORT + 1, side * side).astype(np.uint16)[shuffle],
        renumber[triangles],
        -12.5,
        4321.0,
    )


def corner_set(u, v, h, triangles):
    """The triangles as sets of their corners' quantized coordinates, whatever the numbering."""
    xyz = np.column_stack([u, v, h]).astype(np.int64)
    return {tuple(sorted(map(tuple, xyz[t]))) for t in triangles}


def test_tiles_past_65536_vertices_use_32_bit_indices_and_read_back(tmp_path):
    for side, wide in ((40, False), (300, True)):
        tile = grid_tile(side, side)
        path = tmp_path / f"{side}.terrain"
        path.write_bytes(encode_tile(tile, normals=True, metadata={"note": "é"}))
        back = read_tile(path, tile.level, tile.x, tile.y)
        assert (len(back.u) > 65536) == wide
        assert back.min_height == tile.min_height and back.max_height == tile.max_height
        assert corner_set(back.u, back.v, back.height, back.triangles) == corner_set(
            tile.u, tile.v, tile.height, tile.triangles
        )
        assert sorted(back.west.tolist()) == np.flatnonzero(back.u == 0).tolist()
        assert sorted(back.north.tolist()) == np.flatnonzero(back.v == MAX_SHORT).tolist()
        assert back.metadata() == {"note": "é"}
        assert back.normals().shape == (len(back.u), 3)


def test_normals_point_to_the_sky_on_a_tile_touching_a_pole(tmp_path):
    # Level-1 tiles reach a pole: the vertices of that edge share one ECEF point, their faces
    # along it are degenerate; every normal still points up (a cell of 90°/8 tilts it < 12°).
    for y in (0, 1):
        tile = dataclasses.replace(grid_tile(9, y), level=1, x=2, y=y)
        path = tmp_path / f"{y}.terrain"
        path.write_bytes(encode_tile(tile, normals=True))
        back = read_tile(path, 1, 2, y)
        lon, lat, _ = back.positions()
        assert np.abs(lat).max() == 90
        up = to_ecef(lon, lat, np.zeros_like(lon))
        up /= np.linalg.norm(up, axis=1)[:, None]
        assert ((back.normals() * up).sum(axis=1) > np.cos(np.radians(12))).all(), f"tile 1/2/{y}"


def test_oct_encoding_keeps_directions_within_its_quantum():
    rng = np.random.default_rng(7)
    normals = rng.normal(size=(5000, 3))
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    decoded = oct_decode(oct_encode(normals))
    angle = np.degrees(np.arccos(np.clip((decoded * normals).sum(axis=1), -1, 1)))
    assert angle.max() < 1.0


@settings(max_examples=60, deadline=None)
@given(st.sets(st.tuples(st.integers(0, 12), st.integers(0, 9)), max_size=60))
def test_available_ranges_hold_exactly_the_tiles(tiles):
    ranges = available_ranges(tiles)
    listed = [
        (x, y) for r in ranges for x in range(r["startX"], r["endX"] + 1) for y in range(r["startY"], r["endY"] + 1)
    ]
    assert sorted(listed) == sorted(tiles), "every tile once, no other"
