"""Every output opens with its default style wherever it is opened.

A GeoPackage layer carries its style in the file's ``layer_styles`` table, another file a ``.qml``
beside it, so a fresh ``QgsVectorLayer`` (or mesh or raster layer) of the file, without the
post-processor, gets it; the layers a run loads on completion are styled, named, ordered and, for
the mesh, hidden by the post-processor, and the error raster's legend shows the stretched ramp.
"""

import sqlite3
from contextlib import closing
from xml.etree import ElementTree

import pytest
from osgeo import ogr, osr
from sample_dems import FRONT_RANGE, FRONT_RANGE_TOLERANCE
from style_checks import renderer_xml, styled_like

# Front Range elevations (sample_dems): a mesh's elevation ramp spans them.
FRONT_RANGE_Z = (1943.0, 3286.0)


@pytest.fixture(scope="module")
def inputs(tmp_path_factory, provider):
    """The DEM, points sampled from it, two lines across it and its TIN."""
    import processing

    folder = tmp_path_factory.mktemp("inputs")
    points, tin = folder / "points.gpkg", folder / "tin.gpkg"
    processing.run(
        "demsimplifier:sampledem", {"INPUT": str(FRONT_RANGE), "BAND": 1, "STRIDE": 12, "OUTPUT": str(points)}
    )
    processing.run(
        "demsimplifier:simplifydem",
        {
            "INPUT": str(FRONT_RANGE),
            "BAND": 1,
            "TOLERANCE": FRONT_RANGE_TOLERANCE,
            "OUTPUT": str(tin),
        },
    )
    lines = folder / "lines.gpkg"
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(4326)
    srs.SetAxisMappingStrategy(osr.OAMS_TRADITIONAL_GIS_ORDER)
    dataset = ogr.GetDriverByName("GPKG").CreateDataSource(str(lines))
    layer = dataset.CreateLayer("lines", srs, ogr.wkbLineString)
    for wkt in ("LINESTRING (-105.54 40.2, -105.36 40.1)", "LINESTRING (-105.54 40.1, -105.45 40.2, -105.36 40.1)"):
        feature = ogr.Feature(layer.GetLayerDefn())
        feature.SetGeometry(ogr.CreateGeometryFromWkt(wkt))
        layer.CreateFeature(feature)
    layer = dataset = None
    return {"dem": str(FRONT_RANGE), "points": str(points), "lines": str(lines), "tin": str(tin)}


def _parameters(name, inputs):
    """The inputs of ``name`` (an algorithm or a shipped model) taken from ``inputs``."""
    return {
        "demsimplifier:simplifydem": {"INPUT": inputs["dem"], "BAND": 1, "TOLERANCE": FRONT_RANGE_TOLERANCE},
        "demsimplifier:simplifypoints": {"INPUT": inputs["points"], "Z_FIELD": "z", "TOLERANCE": FRONT_RANGE_TOLERANCE},
        "demsimplifier:realisticelevations": {"INPUT": inputs["tin"], "UNCERTAINTY": 1.0},
        "demsimplifier:sampledem": {"INPUT": inputs["dem"], "BAND": 1, "STRIDE": 8},
        "demsimplifier:realisticprofile": {"LINES": inputs["lines"], "INPUT": inputs["dem"], "BAND": 1},
        "demsimplifier:bichromaticpartition": {"INPUT": inputs["points"], "BLUE_EXPRESSION": '"z" > 2990'},
        "demsimplifier:tinerror": {
            "DEM": inputs["dem"],
            "BAND": 1,
            "TIN": inputs["tin"],
            "TOLERANCE": FRONT_RANGE_TOLERANCE,
        },
        "demsimplifier:Steep triangles": {"DEM": inputs["dem"], "TOLERANCE": FRONT_RANGE_TOLERANCE, "MIN_SLOPE": 20},
        "demsimplifier:DEM to partition TIN": {"DEM": inputs["dem"], "TOLERANCE": FRONT_RANGE_TOLERANCE},
    }[name]


def _styles():
    from dem_simplifier.plugin import styles as p

    return p


# Every vector layer output, and the style it opens with.
VECTOR_OUTPUTS = [
    ("demsimplifier:simplifydem", "OUTPUT", "TIN_STYLE"),
    ("demsimplifier:simplifydem", "OUTPUT_VERTICES", "VERTEX_STYLE"),
    ("demsimplifier:simplifypoints", "OUTPUT", "TIN_STYLE"),
    ("demsimplifier:simplifypoints", "OUTPUT_VERTICES", "VERTEX_STYLE"),
    ("demsimplifier:realisticelevations", "OUTPUT", "TIN_STYLE"),
    ("demsimplifier:sampledem", "OUTPUT", "SAMPLE_STYLE"),
    ("demsimplifier:realisticprofile", "OUTPUT", "PROFILE_STYLE"),
    ("demsimplifier:bichromaticpartition", "OUTPUT", "PARTITION_STYLE"),
    ("demsimplifier:Steep triangles", "extractsteep:STEEP_TRIANGLES", "TIN_STYLE"),
    ("demsimplifier:DEM to partition TIN", "simplify:TIN", "TIN_STYLE"),
]


def check_looks(style, layer):
    """What each style promises: a half-transparent TIN graduated by slope, small vertices."""
    from qgis.core import QgsRenderContext

    p = _styles()
    symbols = layer.renderer().symbols(QgsRenderContext())
    if style == p.TIN_STYLE:
        assert layer.renderer().type() == "graduatedSymbol" and layer.renderer().classAttribute() == "slope_deg"
        assert all(0.3 <= symbol.opacity() <= 0.7 for symbol in symbols), "the DEM shows through the TIN"
    elif style in (p.VERTEX_STYLE, p.SAMPLE_STYLE):
        assert [symbol.size() for symbol in symbols] and all(symbol.size() <= 1.5 for symbol in symbols)
    elif style == p.PARTITION_STYLE:
        assert all(symbol.opacity() < 1 for symbol in symbols)


@pytest.mark.parametrize("algorithm_id, output, style_name", VECTOR_OUTPUTS)
def test_a_geopackage_layer_opens_with_its_stored_style(run, inputs, tmp_path, algorithm_id, output, style_name):
    from qgis.core import QgsVectorLayer

    style = getattr(_styles(), style_name)
    # Every sink to a GeoPackage of its own.
    outputs = {"OUTPUT": str(tmp_path / "main.gpkg")} if output.startswith("OUTPUT_") else {}
    results = run(algorithm_id, {**_parameters(algorithm_id, inputs), **outputs, output: str(tmp_path / "out.gpkg")})
    layer = QgsVectorLayer(results[output], "fresh", "ogr")  # as drag and drop, or a later session, opens it
    assert layer.isValid()
    assert renderer_xml(layer) == styled_like(style, layer)
    check_looks(style, layer)


def test_another_vector_format_gets_its_style_beside_it(run, inputs, tmp_path):
    from qgis.core import QgsVectorLayer

    run(
        "demsimplifier:sampledem", {**_parameters("demsimplifier:sampledem", inputs), "OUTPUT": str(tmp_path / "s.shp")}
    )
    assert (tmp_path / "s.qml").read_text(encoding="utf-8") == _styles().style_qml(_styles().SAMPLE_STYLE)
    layer = QgsVectorLayer(str(tmp_path / "s.shp"), "fresh", "ogr")
    assert renderer_xml(layer) == styled_like(_styles().SAMPLE_STYLE, layer)


def style_rows(path):
    with closing(sqlite3.connect(path)) as db:
        return {
            row[0]: row
            for row in db.execute(
                "SELECT f_table_name, id, styleName, styleQML, useAsDefault, update_time FROM layer_styles"
            )
        }


def test_replacing_a_layer_replaces_its_style_and_leaves_the_others(run, inputs, tmp_path):
    from qgis.core import QgsVectorLayer

    path = tmp_path / "both.gpkg"
    run("demsimplifier:simplifydem", {**_parameters("demsimplifier:simplifydem", inputs), "OUTPUT": str(path)})
    layer_of = {"tin": "demsimplifier:simplifydem", "samples": "demsimplifier:sampledem"}
    for table in ("samples", "tin"):  # a sink's layer, then the direct writer's, added to the file
        run(
            layer_of[table],
            {**_parameters(layer_of[table], inputs), "OUTPUT": f"ogr:dbname='{path}' table=\"{table}\" (geom)"},
        )
    before = style_rows(path)
    run(
        "demsimplifier:simplifydem",
        {**_parameters("demsimplifier:simplifydem", inputs), "OUTPUT": f"ogr:dbname='{path}' table=\"tin\" (geom)"},
    )
    after = style_rows(path)
    assert set(after) == {"both", "samples", "tin"}
    assert after["samples"] == before["samples"] and after["both"] == before["both"]
    assert after["tin"][1] != before["tin"][1] and after["tin"][2:5] == before["tin"][2:5]
    with closing(sqlite3.connect(path)) as db:
        assert db.execute("SELECT count(*) FROM layer_styles WHERE f_table_name = 'tin'").fetchone() == (1,)
    for table, style in (("tin", _styles().TIN_STYLE), ("samples", _styles().SAMPLE_STYLE)):
        layer = QgsVectorLayer(f"{path}|layername={table}", table, "ogr")
        assert renderer_xml(layer) == styled_like(style, layer)


@pytest.mark.parametrize("tile_size", [0, 64], ids=["whole", "tiled"])
def test_the_mesh_opens_with_an_elevation_ramp_and_a_thin_wireframe(run, inputs, tmp_path, tile_size):
    from qgis.core import QgsMeshLayer, QgsVectorLayer

    run(
        "demsimplifier:simplifydem",
        {
            **_parameters("demsimplifier:simplifydem", inputs),
            "TILE_SIZE": tile_size,
            "OUTPUT": str(tmp_path / "tin.gpkg"),
            "OUTPUT_MESH": str(tmp_path / "mesh.2dm"),
        },
    )
    assert sorted(path.name for path in tmp_path.iterdir()) == ["mesh.2dm", "mesh.qml", "tin.gpkg"]
    check_mesh_style(QgsMeshLayer(str(tmp_path / "mesh.2dm"), "fresh", "mdal"))
    tin = QgsVectorLayer(str(tmp_path / "tin.gpkg"), "fresh", "ogr")
    assert renderer_xml(tin) == styled_like(_styles().TIN_STYLE, tin)


def check_mesh_style(layer):

    settings = layer.rendererSettings()
    wireframe = settings.nativeMeshSettings()
    assert wireframe.isEnabled() and 0 < wireframe.lineWidth() <= 0.2
    scalar = settings.scalarSettings(settings.activeScalarDatasetGroup())
    items = scalar.colorRampShader().colorRampItemList()
    low, high = scalar.classificationMinimum(), scalar.classificationMaximum()
    # The style stretches the ramp over the DEM's range; QGIS 3.40 and later open the mesh with it
    # over the mesh's own elevations instead, which are within ε of the DEM's.
    bottom, top = FRONT_RANGE_Z[0] - FRONT_RANGE_TOLERANCE, FRONT_RANGE_Z[1] + FRONT_RANGE_TOLERANCE
    assert bottom <= low < FRONT_RANGE_Z[0] + 50 and FRONT_RANGE_Z[1] - 50 < high <= top
    assert (items[0].value, items[-1].value) == pytest.approx((low, high))
    written = ElementTree.fromstring(_styles().style_qml(_styles().MESH_STYLE).partition("\n")[2]).iter("item")
    assert [item.color.name() for item in items] == [item.get("color") for item in written]


def run_and_load(algorithm_id, parameters, project):
    """Run ``algorithm_id`` as the algorithm dialog does (every output a temporary file loaded
    into ``project``) and load its results with Processing's ``handleAlgorithmResults``."""
    from processing.gui.Postprocessing import handleAlgorithmResults
    from processing.tools import dataobjects
    from qgis.core import QgsApplication, QgsProcessing, QgsProcessingFeedback, QgsProcessingOutputLayerDefinition

    feedback = QgsProcessingFeedback()
    context = dataobjects.createContext(feedback)
    context.setProject(project)
    algorithm = QgsApplication.processingRegistry().createAlgorithmById(algorithm_id)
    for definition in algorithm.destinationParameterDefinitions():
        parameters[definition.name()] = QgsProcessingOutputLayerDefinition(QgsProcessing.TEMPORARY_OUTPUT, project)
    try:
        results, ok = algorithm.run(parameters, context, feedback)
        assert ok
        assert handleAlgorithmResults(algorithm, context, feedback, parameters=parameters)
    finally:
        context.temporaryLayerStore().removeAllMapLayers()  # now, not when QGIS has gone (see tests/conftest.py)
    return results


def tree(project):
    """``(name, checked, layer)`` of the project's layers, top to bottom."""
    return [(node.name(), node.itemVisibilityChecked(), node.layer()) for node in project.layerTreeRoot().findLayers()]


def test_a_run_s_layers_are_named_styled_ordered_and_the_mesh_hidden(
    provider, inputs, qgis_new_project, layer_tree_view
):
    from qgis.core import QgsRasterLayer

    project = qgis_new_project
    dem = QgsRasterLayer(inputs["dem"], "DEM", "gdal")
    project.addMapLayer(dem)
    run_and_load("demsimplifier:simplifydem", _parameters("demsimplifier:simplifydem", inputs), project)
    layers = tree(project)
    assert [(name, checked) for name, checked, _ in layers] == [
        ("TIN vertices", True),
        ("TIN (ε = 20 m)", True),
        ("TIN mesh (ε = 20 m)", False),
        ("DEM", True),
    ]
    vertices, tin, mesh = (layer for _, _, layer in layers[:3])
    assert renderer_xml(tin) == styled_like(_styles().TIN_STYLE, tin)
    assert renderer_xml(vertices) == styled_like(_styles().VERTEX_STYLE, vertices)
    assert mesh.crs() == dem.crs()
    check_mesh_style(mesh)


@pytest.mark.parametrize(
    "algorithm_id, name, style_name",
    [
        ("demsimplifier:simplifypoints", "TIN (ε = 20)", "TIN_STYLE"),
        ("demsimplifier:realisticelevations", "Realistic TIN: {}", "TIN_STYLE"),
        ("demsimplifier:sampledem", "Sample points", "SAMPLE_STYLE"),
        ("demsimplifier:realisticprofile", "Realistic profiles", "PROFILE_STYLE"),
        ("demsimplifier:bichromaticpartition", "Partition", "PARTITION_STYLE"),
        ("demsimplifier:Steep triangles", "Steep triangles", "TIN_STYLE"),
        ("demsimplifier:DEM to partition TIN", "TIN", "TIN_STYLE"),
    ],
)
def test_every_loaded_layer_is_named_and_styled(
    provider, inputs, qgis_new_project, layer_tree_view, algorithm_id, name, style_name
):
    from dem_simplifier.core.realism.elevation_choice import Objective

    run_and_load(algorithm_id, _parameters(algorithm_id, inputs), qgis_new_project)
    layers = tree(qgis_new_project)
    if algorithm_id == "demsimplifier:simplifypoints":  # its vertices above the TIN, under a name of their own
        assert [(other_name, checked) for other_name, checked, _ in layers[:1]] == [("TIN vertices", True)]
        layers = layers[1:]
    [(loaded_name, checked, layer)] = layers
    assert loaded_name == name.format(Objective.EXTREMA.label) and checked  # the default objective
    style = getattr(_styles(), style_name)
    assert renderer_xml(layer) == styled_like(style, layer)
    check_looks(style, layer)


@pytest.mark.parametrize("tolerance", [FRONT_RANGE_TOLERANCE, None])
def test_the_error_legend_shows_the_stretched_ramp(provider, inputs, qgis_new_project, layer_tree_view, tolerance):
    from qgis.core import QgsLayerTreeModel, QgsRasterLayer

    # The layer tree's model, as QGIS's layers panel shows it: it builds each legend when the
    # layer is added, and again only when told the renderer changed.
    legend = QgsLayerTreeModel(qgis_new_project.layerTreeRoot())
    parameters = _parameters("demsimplifier:tinerror", inputs)
    if tolerance is None:
        del parameters["TOLERANCE"]
    results = run_and_load("demsimplifier:tinerror", parameters, qgis_new_project)
    limit = tolerance or results["MAX_ERROR"]
    [(name, checked, layer)] = tree(qgis_new_project)
    assert name == "Error (TIN − DEM)" and checked
    ramp = [(item.value, item.label) for item in layer.renderer().shader().rasterShaderFunction().colorRampItemList()]
    assert [value for value, _ in ramp] == pytest.approx([-limit, -limit / 2, 0, limit / 2, limit])
    nodes = legend.layerLegendNodes(qgis_new_project.layerTreeRoot().findLayer(layer.id()))
    assert [node.data(0) for node in nodes][1:] == [label for _, label in ramp]  # after the band's title
    fresh = QgsRasterLayer(results["OUTPUT_ERROR"], "fresh", "gdal")  # the style beside the file
    assert [
        (item.value, item.label) for item in fresh.renderer().shader().rasterShaderFunction().colorRampItemList()
    ] == ramp


def test_the_realistic_dem_opens_coloured_by_elevation_over_what_lies_below(
    provider, inputs, qgis_new_project, layer_tree_view
):
    from qgis.core import QgsRasterLayer
    from qgis.PyQt.QtGui import QPainter

    results = run_and_load("demsimplifier:removeextrema", {"INPUT": inputs["dem"], "BAND": 1}, qgis_new_project)
    [(name, checked, loaded)] = tree(qgis_new_project)
    assert name == "Realistic DEM" and checked
    fresh = QgsRasterLayer(results["OUTPUT"], "fresh", "gdal")  # the style beside the file
    for layer in (loaded, fresh):
        items = layer.renderer().shader().rasterShaderFunction().colorRampItemList()
        assert FRONT_RANGE_Z[0] - 2 <= items[0].value < FRONT_RANGE_Z[0] + 50  # within the uncertainty of 1 m
        assert FRONT_RANGE_Z[1] - 50 < items[-1].value <= FRONT_RANGE_Z[1] + 2
        assert layer.blendMode() == QPainter.CompositionMode.CompositionMode_Multiply  # a hillshade shows through
