"""The model shipped in resources/models, run through processing.run and through qgis_process."""

import json

from osgeo import ogr

from sample_dems import FRONT_RANGE, FRONT_RANGE_TOLERANCE

MODEL = "demsimplifier:Steep triangles"
MIN_SLOPE = 25.0


def slopes(path):
    dataset = ogr.Open(str(path))
    return [feature.GetField("slope_deg") for feature in dataset.GetLayer(0)]


def all_triangle_slopes(run, tmp_path):
    results = run(
        "demsimplifier:simplifydem",
        {
            "INPUT": str(FRONT_RANGE), "BAND": 1, "TOLERANCE": FRONT_RANGE_TOLERANCE,
            "OUTPUT": str(tmp_path / "all.gpkg"),
        },
    )
    return slopes(results["OUTPUT"])


def test_model_parameters(provider):
    from qgis.core import QgsApplication

    model = QgsApplication.processingRegistry().createAlgorithmById(MODEL)
    assert {p.name(): p.type() for p in model.parameterDefinitions()} == {
        "DEM": "raster", "TOLERANCE": "number", "MIN_SLOPE": "number", "extractsteep:STEEP_TRIANGLES": "sink",
    }
    assert model.group() == "Terrain"


def test_model_through_processing_run(run, tmp_path):
    output = tmp_path / "steep.gpkg"
    results = run(
        MODEL,
        {
            "DEM": str(FRONT_RANGE), "TOLERANCE": FRONT_RANGE_TOLERANCE, "MIN_SLOPE": MIN_SLOPE,
            "extractsteep:STEEP_TRIANGLES": str(output),
        },
    )

    assert results["extractsteep:STEEP_TRIANGLES"] == str(output)
    steep = slopes(output)
    assert steep and min(steep) > MIN_SLOPE
    assert len(steep) == sum(slope > MIN_SLOPE for slope in all_triangle_slopes(run, tmp_path))


def test_model_through_qgis_process(qgis_process, run, tmp_path):
    output = tmp_path / "steep.gpkg"
    completed = qgis_process(
        MODEL,
        f"DEM={FRONT_RANGE}", f"TOLERANCE={FRONT_RANGE_TOLERANCE}", f"MIN_SLOPE={MIN_SLOPE}",
        f"extractsteep:STEEP_TRIANGLES={output}",
    )

    assert completed.returncode == 0, completed.stderr
    assert json.loads(completed.stdout)["results"]["extractsteep:STEEP_TRIANGLES"] == str(output)
    steep = slopes(output)
    assert len(steep) == sum(slope > MIN_SLOPE for slope in all_triangle_slopes(run, tmp_path))
