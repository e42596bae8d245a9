"""GeoPackages as QGIS users see them, for the tests that list what a file holds."""

import sqlite3
from contextlib import closing
from pathlib import Path

import numpy as np
from osgeo import ogr

# The table in which QGIS keeps a GeoPackage's layer styles (and the plugin its default styles):
# GDAL lists it as a layer, QGIS hides it.
STYLES_TABLE = "layer_styles"
# The default styles the outputs carry, as the checkout ships them.
SHIPPED_STYLES = Path(__file__).resolve().parents[1] / "resources" / "styles"
# The fields of a TIN layer of simplifydem and of dem-simplifier simplify, in order (the partition
# methods add patch_id).
TIN_FIELDS = ["tri_id", "v1", "v2", "v3", "max_error", "n_samples", "slope_deg", "aspect_deg", "over_void"]


def data_layers(path):
    """The names of the layers of the GeoPackage ``path``, in GDAL's order, its styles table left out."""
    dataset = ogr.Open(str(path))
    return [layer.GetName() for layer in dataset if layer.GetName() != STYLES_TABLE]


def default_styles(path):
    """The default style stored for each layer of the GeoPackage ``path``, as ``{layer: (name, qml)}``."""
    with closing(sqlite3.connect(path)) as db:
        return {
            layer: (name, qml)
            for layer, name, qml in db.execute(
                f"SELECT f_table_name, styleName, styleQML FROM {STYLES_TABLE} WHERE useAsDefault"
            )
        }


def shipped_style(style):
    """``(name, qml)`` of the style ``style`` of resources/styles, as a layer stores it."""
    return Path(style).stem, (SHIPPED_STYLES / style).read_text(encoding="utf-8")


def read_tin(path):
    """Triangles of a written TIN layer, read with OGR: corners (m, 3, xyz) and attribute rows."""
    dataset = ogr.Open(str(path))
    corners, rows = [], []
    for feature in dataset.GetLayer(0):
        ring = feature.GetGeometryRef().GetGeometryRef(0)
        assert ring.GetPointCount() == 4, "a triangle ring has 3 corners and the closing point"
        corners.append(ring.GetPoints()[:3])
        rows.append(feature.items())
    return np.array(corners), rows


def flagged_edges(corners, rows, field):
    """The edges the constraint field marks, as sorted pairs of corner tuples, each once."""
    edges = set()
    for triangle, row in zip(corners.tolist(), rows):
        mask = row[field]
        for k in range(3):
            if mask & (1 << k):
                edges.add(tuple(sorted((tuple(triangle[k]), tuple(triangle[(k + 1) % 3])))))
    return edges
