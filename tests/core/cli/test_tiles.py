"""``dem-simplifier tiles``: the terrain pyramid demsimplifier:terraintiles writes, from the
command line, with the core's defaults and refusals."""

import hashlib
import json

import pytest
from pyramid_layout import assert_pyramid_layout, dem_bounds, tiles_on_disk
from sample_dems import FRONT_RANGE

from dem_simplifier.core.cli import FAILED, OK, main
from dem_simplifier.core.terrain_tiles import write_pyramid

TOLERANCE = 10.0


def run_cli(capsys, *argv):
    status = main([str(word) for word in argv])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def digests(folder):
    return {
        path.relative_to(folder): hashlib.sha256(path.read_bytes()).hexdigest()
        for path in sorted(folder.rglob("*"))
        if path.is_file()
    }


def test_tiles_writes_the_pyramid_the_core_writes(capsys, tmp_path):
    folder = tmp_path / "tiles"
    status, out, err = run_cli(
        capsys,
        "tiles",
        FRONT_RANGE,
        "-e",
        TOLERANCE,
        "-o",
        folder,
        "--min-zoom",
        7,
        "--max-zoom",
        9,
        "--normals",
        "--json",
    )

    assert status == OK, err
    results = json.loads(out)
    layer, tiles = assert_pyramid_layout(folder, dem_bounds(FRONT_RANGE), 7, 9)
    assert results == {
        "OUTPUT": str(folder),
        "TILE_COUNT": len(tiles),
        "LEVELS": 3,
        "BYTES": sum(path.stat().st_size for path in folder.rglob("*.terrain")),
    }
    assert layer["extensions"] == ["octvertexnormals", "metadata"]
    assert "terrain tiles: level 9:" in err
    core = write_pyramid(str(FRONT_RANGE), tmp_path / "core", TOLERANCE, min_zoom=7, max_zoom=9, normals=True)
    assert core.n_tiles == len(tiles) and digests(folder) == digests(tmp_path / "core")


def test_the_help_gives_the_cores_choices_and_defaults(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "400")  # one line an option
    status, out, _ = run_cli(capsys, "tiles", "--help")

    assert status == OK
    assert "{outline,holes,fill}" in out and "(default: fill)" in out
    assert "--normals, --no-normals" in out and "--metadata, --no-metadata" in out
    assert "lighting (default: False)" in out and "as JSON) (default: True)" in out
    assert out.count("(default: 0)") == 3  # --min-zoom, --memory-limit and --workers


def test_a_bad_tolerance_or_zoom_range_fails_with_one_line_and_writes_nothing(capsys, tmp_path):
    for options, says in (
        (["-e", "0"], "the tolerance ε must be a positive number"),
        (["-e", TOLERANCE, "--min-zoom", 9, "--max-zoom", 8], "the zoom levels run from 0 to"),
    ):
        status, out, err = run_cli(capsys, "tiles", FRONT_RANGE, "-o", tmp_path / "tiles", *options)
        assert status == FAILED and not out
        assert err.startswith(f"dem-simplifier: error: {says}") and err.count("\n") == 1, err
    assert list(tmp_path.iterdir()) == []


def test_a_folder_of_other_files_is_refused_and_left_alone(capsys, tmp_path):
    folder = tmp_path / "photos"
    folder.mkdir()
    (folder / "holiday.jpg").write_bytes(b"not terrain")

    status, _, err = run_cli(capsys, "tiles", FRONT_RANGE, "-e", TOLERANCE, "-o", folder, "--min-zoom", 9)

    assert status == FAILED and "holds other files than a terrain pyramid" in err, err
    assert [path.name for path in folder.iterdir()] == ["holiday.jpg"] and tiles_on_disk(folder) == set()


def test_an_unreachable_dask_scheduler_fails_with_one_line_and_writes_nothing(capsys, monkeypatch, tmp_path):
    pytest.importorskip("distributed", reason="dask.distributed is not installed")
    from dem_simplifier.core.tiles import workers

    monkeypatch.setattr(workers, "CONNECT_SECONDS", 1)
    monkeypatch.setenv("COLUMNS", "400")
    _, out, _ = run_cli(capsys, "tiles", "--help")
    assert "--dask-scheduler ADDRESS" in out and "written beside --output (a shared folder)" in out

    status, out, err = run_cli(
        capsys, "tiles", FRONT_RANGE, "-e", TOLERANCE, "-o", tmp_path / "tiles", "--dask-scheduler", "tcp://127.0.0.1:9"
    )

    assert status == FAILED and not out
    assert err.startswith("dem-simplifier: error: cannot reach the Dask scheduler at 'tcp://127.0.0.1:9'"), err
    assert err.count("\n") == 1, err
    assert list(tmp_path.iterdir()) == []
