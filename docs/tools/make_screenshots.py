"""Render the README's pictures with QGIS itself, headless: ``make screenshots``.

Usage: ``python docs/tools/make_screenshots.py [OUTPUT_FOLDER]`` (default resources/doc).

Runs every algorithm of the plugin, and the partition model, on the bundled Front Range DEM (ε =
20 m), opens each result from its file as QGIS opens it in a later session (with the default style
stored with it, no post-processor) over the DEM's hillshade, and renders it with QGIS's map
renderer at a fixed size and extent: ``result_<algorithm>.png``, and the two larger maps of the
README's top (the TIN, the error raster).  It also grabs the real *Simplify DEM to TIN* dialog.
Qt runs offscreen and the fonts are fixed (DejaVu Sans, which QGIS's Debian packages depend on),
so the images only change when the rendering does.  The maps are stored with a palette of 256
colours, a fifth of their size in full colour.
"""

import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("GDAL_PAM_ENABLED", "NO")

REPO = Path(__file__).resolve().parents[2]
DEM = REPO / "resources" / "sample_dem" / "landlab_srtm_frontrange_CO.tif"
TOLERANCE = 20.0
MAP_SIZE = (960, 576)  # pixels, the DEM's 240 x 144 cells at 4 pixels a cell
RESULT_SIZE = (600, 360)  # 2.5 pixels a cell
DIALOG_SIZE = (900, 640)
FONT = ("DejaVu Sans", 9)
# Two lines across the DEM (EPSG:4326), for the realistic profiles.
LINES = ("LINESTRING (-105.54 40.2, -105.36 40.1)", "LINESTRING (-105.54 40.1, -105.45 40.2, -105.36 40.1)")
# The blue points of the partition: the highest samples.
BLUE_EXPRESSION = '"z" > 2990'


def main(output):
    output.mkdir(parents=True, exist_ok=True)
    package = Path(tempfile.mkdtemp(prefix="dem_simplifier_docs_"))
    (package / "dem_simplifier").symlink_to(REPO, target_is_directory=True)
    sys.path.insert(0, str(package))
    sys.path.append("/usr/share/qgis/python/plugins")

    from qgis.core import QgsApplication
    from qgis.PyQt.QtGui import QFont

    app = QgsApplication([], True)
    app.initQgis()
    app.setFont(QFont(*FONT))
    try:
        from processing.core.Processing import Processing

        Processing.initialize()
        from dem_simplifier.plugin.provider import DemSimplifierProvider

        provider = DemSimplifierProvider()
        QgsApplication.processingRegistry().addProvider(provider)
        render_maps(output, Path(tempfile.mkdtemp(prefix="dem_simplifier_docs_run_")))
        grab_dialog(output / "dialog_simplifydem.png")
    finally:
        app.exitQgis()


def run_algorithms(work):
    """Run every algorithm and the partition model into ``work``; returns the output files by name."""
    import processing

    files = {
        name: str(work / name)
        for name in (
            "tin.gpkg",
            "vertices.gpkg",
            "tin.2dm",
            "error.tif",
            "samples.gpkg",
            "points.gpkg",
            "points_tin.gpkg",
            "points_vertices.gpkg",
            "realistic_tin.gpkg",
            "realistic_dem.tif",
            "lines.gpkg",
            "profiles.gpkg",
            "partition.gpkg",
            "model_tin.gpkg",
        )
    }
    dem = {"INPUT": str(DEM), "BAND": 1}
    processing.run(
        "demsimplifier:simplifydem",
        {
            **dem,
            "TOLERANCE": TOLERANCE,
            "OUTPUT": files["tin.gpkg"],
            "OUTPUT_VERTICES": files["vertices.gpkg"],
            "OUTPUT_MESH": files["tin.2dm"],
        },
    )
    processing.run(
        "demsimplifier:tinerror",
        {
            "DEM": str(DEM),
            "BAND": 1,
            "TIN": files["tin.gpkg"],
            "TOLERANCE": TOLERANCE,
            "OUTPUT_ERROR": files["error.tif"],
        },
    )
    processing.run("demsimplifier:sampledem", {**dem, "STRIDE": 4, "OUTPUT": files["samples.gpkg"]})
    processing.run("demsimplifier:sampledem", {**dem, "STRIDE": 12, "OUTPUT": files["points.gpkg"]})
    processing.run(
        "demsimplifier:simplifypoints",
        {
            "INPUT": files["samples.gpkg"],
            "Z_FIELD": "z",
            "TOLERANCE": TOLERANCE,
            "OUTPUT": files["points_tin.gpkg"],
            "OUTPUT_VERTICES": files["points_vertices.gpkg"],
        },
    )
    processing.run(
        "demsimplifier:realisticelevations",
        {
            "INPUT": files["tin.gpkg"],
            "DEM": str(DEM),
            "BAND": 1,
            "TOLERANCE": TOLERANCE,
            "OUTPUT": files["realistic_tin.gpkg"],
        },
    )
    processing.run("demsimplifier:removeextrema", {**dem, "UNCERTAINTY": 5.0, "OUTPUT": files["realistic_dem.tif"]})
    _write_lines(files["lines.gpkg"])
    processing.run(
        "demsimplifier:realisticprofile",
        {
            "LINES": files["lines.gpkg"],
            **dem,
            "UNCERTAINTY": 5.0,
            "OUTPUT": files["profiles.gpkg"],
        },
    )
    processing.run(
        "demsimplifier:bichromaticpartition",
        {
            "INPUT": files["points.gpkg"],
            "BLUE_EXPRESSION": BLUE_EXPRESSION,
            "OUTPUT": files["partition.gpkg"],
        },
    )
    processing.run(
        "demsimplifier:DEM to partition TIN",
        {
            "DEM": str(DEM),
            "TOLERANCE": TOLERANCE,
            "simplify:TIN": files["model_tin.gpkg"],
        },
    )
    return files


def _write_lines(path):
    from osgeo import ogr, osr

    srs = osr.SpatialReference()
    srs.ImportFromEPSG(4326)
    srs.SetAxisMappingStrategy(osr.OAMS_TRADITIONAL_GIS_ORDER)
    dataset = ogr.GetDriverByName("GPKG").CreateDataSource(path)
    layer = dataset.CreateLayer("lines", srs, ogr.wkbLineString)
    for wkt in LINES:
        feature = ogr.Feature(layer.GetLayerDefn())
        feature.SetGeometry(ogr.CreateGeometryFromWkt(wkt))
        layer.CreateFeature(feature)
    layer = dataset = None


def render_maps(output, work):
    """Each result over the hillshade, opened from its file with its stored default style."""
    from qgis.core import QgsMeshLayer, QgsRasterLayer, QgsVectorLayer

    files = run_algorithms(work)
    hillshade = _hillshade_layer()

    def vector(name):
        return QgsVectorLayer(files[name], name, "ogr")

    def raster(name):
        return QgsRasterLayer(files[name], name, "gdal")

    mesh = QgsMeshLayer(files["tin.2dm"], "mesh", "mdal")
    mesh.setCrs(hillshade.crs())  # a 2DM file stores none
    tin, error = vector("tin.gpkg"), raster("error.tif")
    pictures = {
        "map_tin_over_hillshade.png": ([tin], MAP_SIZE),
        "map_error.png": ([error], MAP_SIZE),
        "result_simplifydem.png": ([tin], RESULT_SIZE),
        "result_simplifydem_mesh.png": ([mesh], RESULT_SIZE),
        "result_tinerror.png": ([error], RESULT_SIZE),
        "result_sampledem.png": ([vector("samples.gpkg")], RESULT_SIZE),
        "result_simplifypoints.png": ([vector("points_vertices.gpkg"), vector("points_tin.gpkg")], RESULT_SIZE),
        "result_realisticelevations.png": ([vector("realistic_tin.gpkg")], RESULT_SIZE),
        "result_removeextrema.png": ([raster("realistic_dem.tif")], RESULT_SIZE),
        "result_realisticprofile.png": ([vector("profiles.gpkg")], RESULT_SIZE),
        "result_bichromaticpartition.png": ([vector("points.gpkg"), vector("partition.gpkg")], RESULT_SIZE),
        "result_dem_to_partition_tin.png": ([vector("model_tin.gpkg")], RESULT_SIZE),
    }
    for name, (layers, size) in pictures.items():
        assert all(layer.isValid() for layer in layers), f"{name}: a result does not open"
        _render(layers + [hillshade], hillshade, size, output / name)


def _hillshade_layer():
    from qgis.core import QgsBilinearRasterResampler, QgsHillshadeRenderer, QgsRasterLayer

    layer = QgsRasterLayer(str(DEM), "Hillshade", "gdal")
    renderer = QgsHillshadeRenderer(layer.dataProvider(), 1, 315.0, 45.0)
    # Cells are degrees and elevations metres: about 1 / 85 000 m per degree at 40° N.
    renderer.setZFactor(1.0 / 85_000.0)
    layer.setRenderer(renderer)
    # The shading is computed on the resampled block: nearest neighbour would stripe it.
    layer.resampleFilter().setZoomedInResampler(QgsBilinearRasterResampler())
    return layer


def _render(layers, extent_layer, size, path):
    from qgis.core import QgsMapRendererSequentialJob, QgsMapSettings
    from qgis.PyQt.QtCore import QSize, Qt
    from qgis.PyQt.QtGui import QColor, QImage

    settings = QgsMapSettings()
    settings.setLayers(layers)
    settings.setDestinationCrs(extent_layer.crs())
    settings.setOutputSize(QSize(*size))
    settings.setOutputDpi(96)
    settings.setBackgroundColor(QColor("white"))
    settings.setExtent(extent_layer.extent())
    job = QgsMapRendererSequentialJob(settings)
    job.start()
    job.waitForFinished()
    image = job.renderedImage().convertToFormat(
        QImage.Format.Format_Indexed8, Qt.ImageConversionFlag.DiffuseDither | Qt.ImageConversionFlag.PreferDither
    )
    if not image.save(str(path), "PNG"):
        raise RuntimeError(f"cannot write {path}")
    print(path)


def grab_dialog(path):
    """The Simplify DEM to TIN dialog as a user opens it, with the bundled DEM chosen."""
    from processing.gui.AlgorithmDialog import AlgorithmDialog
    from qgis.core import QgsApplication, QgsProject, QgsRasterLayer
    from qgis.PyQt.QtCore import QSize

    layer = QgsRasterLayer(str(DEM), "landlab_srtm_frontrange_CO", "gdal")
    QgsProject.instance().addMapLayer(layer)
    algorithm = QgsApplication.processingRegistry().createAlgorithmById("demsimplifier:simplifydem")
    dialog = AlgorithmDialog(algorithm)
    dialog.setParameters({"INPUT": layer, "TOLERANCE": TOLERANCE})
    dialog.resize(QSize(*DIALOG_SIZE))
    dialog.show()
    QgsApplication.processEvents()
    if not dialog.grab().save(str(path), "PNG"):
        raise RuntimeError(f"cannot write {path}")
    dialog.close()
    QgsProject.instance().removeAllMapLayers()
    print(path)


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else REPO / "resources" / "doc")
