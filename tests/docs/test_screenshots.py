"""`make screenshots` renders the README's pictures without a display."""

import os
import subprocess
import sys
from pathlib import Path

from qgis.PyQt.QtGui import QImage

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "docs" / "tools" / "make_screenshots.py"
MAP, RESULT, DIALOG = (960, 576), (600, 360), (900, 640)
PICTURES = {
    "map_tin_over_hillshade.png": MAP,
    "map_error.png": MAP,
    "dialog_simplifydem.png": DIALOG,
    **{
        f"result_{name}.png": RESULT
        for name in (
            "simplifydem",
            "simplifydem_mesh",
            "simplifypoints",
            "sampledem",
            "realisticelevations",
            "removeextrema",
            "realisticprofile",
            "tinerror",
            "bichromaticpartition",
            "dem_to_partition_tin",
        )
    },
}
# Results are small enough for a README: a palette of 256 colours.
MAX_RESULT_BYTES = 200_000
# Drawn by CesiumJS in Chromium, not by QGIS: tests/plugin/test_cesium_client.py (make screenshots runs it).
BROWSER_PICTURES = {"terrain_tiles.png"}


def test_screenshots_render_headless(tmp_path):
    environment = {key: value for key, value in os.environ.items() if key != "DISPLAY"}
    environment["QT_QPA_PLATFORM"] = "offscreen"
    completed = subprocess.run(
        [sys.executable, str(SCRIPT), str(tmp_path)], env=environment, capture_output=True, text=True, timeout=300
    )

    assert completed.returncode == 0, completed.stderr
    images = {path.name: QImage(str(path)) for path in tmp_path.glob("*.png")}
    assert {name: (image.width(), image.height()) for name, image in images.items()} == PICTURES
    for name, image in images.items():
        colours = {image.pixel(x, y) for x in range(0, image.width(), 7) for y in range(0, image.height(), 7)}
        assert len(colours) > 8, f"{name} is blank"
        if name.startswith("result_"):
            assert (tmp_path / name).stat().st_size <= MAX_RESULT_BYTES, name
    committed = REPO / "resources" / "doc"
    committed_names = {path.name for path in committed.glob("*.png")}
    assert committed_names == set(images) | BROWSER_PICTURES, "the README's pictures are committed"
