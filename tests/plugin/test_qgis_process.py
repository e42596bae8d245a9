"""demsimplifier:simplifydem and sampledem run headless by qgis_process, as `make demo` does."""

import json

from osgeo import ogr
from sample_dems import FRONT_RANGE, FRONT_RANGE_TOLERANCE


def test_simplifydem_json(qgis_process, tmp_path):
    output = tmp_path / "tin.gpkg"
    completed = qgis_process(
        "demsimplifier:simplifydem",
        f"INPUT={FRONT_RANGE}",
        "BAND=1",
        f"TOLERANCE={FRONT_RANGE_TOLERANCE}",
        f"OUTPUT={output}",
    )

    assert completed.returncode == 0, completed.stderr
    report = json.loads(completed.stdout)
    results = report["results"]
    assert results["OUTPUT"] == str(output)
    assert results["MAX_ERROR"] <= FRONT_RANGE_TOLERANCE
    assert results["VERTEX_COUNT"] > 3
    assert ogr.Open(str(output)).GetLayer(0).GetFeatureCount() == results["TRIANGLE_COUNT"]
    assert report["provider_details"]["version"] == "0.2.0"


def test_sampledem_json(qgis_process, tmp_path):
    output = tmp_path / "samples.gpkg"
    completed = qgis_process(
        "demsimplifier:sampledem", f"INPUT={FRONT_RANGE}", "BAND=1", "STRIDE=2", f"OUTPUT={output}"
    )

    assert completed.returncode == 0, completed.stderr
    assert ogr.Open(str(output)).GetLayer(0).GetFeatureCount() == 73 * 121


def test_error_message_reaches_the_command_line(qgis_process, tmp_path):
    completed = qgis_process(
        "demsimplifier:simplifydem",
        f"INPUT={FRONT_RANGE}",
        "BAND=1",
        "TOLERANCE=0",
        f"OUTPUT={tmp_path / 'tin.gpkg'}",
    )

    assert completed.returncode != 0
    assert "set TOLERANCE" in completed.stdout + completed.stderr
    assert not (tmp_path / "tin.gpkg").exists()
