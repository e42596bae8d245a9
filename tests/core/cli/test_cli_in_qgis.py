"""The command line's outputs open in QGIS with the algorithms' default styles: a GeoPackage layer
with the style stored in its file (the SLD column left empty, which only QGIS can fill), a
GeoTIFF with the ``.qml`` beside it."""

import sqlite3
from contextlib import closing

import pytest
from sample_dems import FRONT_RANGE, FRONT_RANGE_TOLERANCE
from style_checks import renderer_xml, styled_like

from dem_simplifier.core.cli import OK, main


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """The folder of a whole simplify run's TIN and vertices, its samples, its error raster and
    a realistic DEM, as the command line writes them."""
    folder = tmp_path_factory.mktemp("cli_outputs")
    tolerance = str(FRONT_RANGE_TOLERANCE)
    dem = str(FRONT_RANGE)
    for argv in (
        ["simplify", dem, "-e", tolerance, "-o", folder / "tin.gpkg", "--vertices", folder / "vertices.gpkg"],
        ["sample", dem, "--stride", "8", "-o", folder / "samples.gpkg"],
        ["report", dem, folder / "tin.gpkg", "-e", tolerance, "-o", folder / "error.tif"],
        ["remove-extrema", dem, "-u", "2", "-o", folder / "realistic.tif"],
    ):
        assert main([str(word) for word in argv] + ["--quiet", "--json"]) == OK, argv
    return folder


@pytest.mark.parametrize(
    "file, style",
    [("tin.gpkg", "tin_slope.qml"), ("vertices.gpkg", "tin_vertices.qml"), ("samples.gpkg", "sample_points.qml")],
)
def test_a_layer_opens_with_its_stored_style_and_no_sld(qgis_app, written, file, style):
    from qgis.core import QgsVectorLayer

    layer = QgsVectorLayer(str(written / file), "layer", "ogr")

    assert layer.isValid()
    assert renderer_xml(layer) == styled_like(style, layer)
    with closing(sqlite3.connect(written / file)) as db:
        assert db.execute("SELECT styleName, styleSLD, useAsDefault FROM layer_styles").fetchall() == [
            (style.removesuffix(".qml"), "", 1)
        ]


@pytest.mark.parametrize("file", ["error.tif", "realistic.tif"])
def test_a_raster_opens_with_the_style_beside_it(qgis_app, written, file):
    from qgis.core import QgsRasterLayer

    layer = QgsRasterLayer(str(written / file), "raster")

    assert layer.isValid() and layer.renderer().type() == "singlebandpseudocolor"
    shader = layer.renderer().shader().rasterShaderFunction()
    if file == "error.tif":  # the diverging ramp spans ±ε
        assert (shader.minimumValue(), shader.maximumValue()) == (-FRONT_RANGE_TOLERANCE, FRONT_RANGE_TOLERANCE)
    else:  # the elevation ramp spans the chosen elevations
        statistics = layer.dataProvider().bandStatistics(1)
        assert (shader.minimumValue(), shader.maximumValue()) == (statistics.minimumValue, statistics.maximumValue)
