"""Every algorithm and shipped model against each bad input and bad parameter: a message that names
the problem and the fix, no output written, not even a hidden temporary, and every input left
byte-identical.

The whole matrix (some 340 cases) runs through ``processing.run``, which checks the parameters
as ``qgis_process`` does (a refusal raises ``QgsProcessingException``) and takes seconds; a
subset, cases of every algorithm and every kind of failure, values read from text included,
runs through ``qgis_process`` too, for its exit code 1 and a message without a traceback: each
start of ``qgis_process`` costs a second or two, too much for the whole matrix.

Parameter values are templates: ``{name}`` is the path of the module's input ``name``,
``{out}`` the test's output folder (``{inputs}``, the inputs' folder).
"""

import hashlib
import json
import os
import re
from pathlib import Path

import numpy as np
import pytest
from gpkg_checks import data_layers
from immutable_files import made_immutable, made_mutable
from osgeo import ogr, osr
from test_raster import truncated_geotiff

from dem_simplifier.core.outputs import write_geotiff

CELL = 10.0
SIZE = 12  # cells a side
GEOTRANSFORM = (500000.0, CELL, 0.0, 4000000.0 + SIZE * CELL, 0.0, -CELL)
EPSG = 32613

ALGORITHMS = {
    "simplifydem": {
        "INPUT": "{dem}",
        "BAND": 1,
        "TOLERANCE": 1.0,
        "OUTPUT": "{out}/tin.gpkg",
        "OUTPUT_VERTICES": "{out}/vertices.gpkg",
        "OUTPUT_MESH": "{out}/tin.2dm",
    },
    "sampledem": {"INPUT": "{dem}", "BAND": 1, "STRIDE": 2, "OUTPUT": "{out}/samples.gpkg"},
    "simplifypoints": {
        "INPUT": "{points}",
        "TOLERANCE": 1.0,
        "OUTPUT": "{out}/tin.gpkg",
        "OUTPUT_VERTICES": "{out}/vertices.gpkg",
    },
    "bichromaticpartition": {
        "INPUT": "{points}",
        "BLUE_EXPRESSION": "\"class\" = 'blue'",
        "METHOD": 3,
        "OUTPUT": "{out}/partition.gpkg",
        "OUTPUT_TREE": "{out}/tree.json",
    },
    "tinerror": {
        "DEM": "{dem}",
        "BAND": 1,
        "TIN": "{tin}",
        "TOLERANCE": 1.0,
        "OUTPUT_ERROR": "{out}/error.tif",
        "OUTPUT_HTML": "{out}/report.html",
    },
    "removeextrema": {"INPUT": "{dem}", "BAND": 1, "UNCERTAINTY": 1.0, "OUTPUT": "{out}/realistic.tif"},
    "realisticprofile": {
        "LINES": "{lines}",
        "INPUT": "{dem}",
        "BAND": 1,
        "UNCERTAINTY": 1.0,
        "OUTPUT": "{out}/profiles.gpkg",
    },
    "realisticelevations": {"INPUT": "{tin}", "UNCERTAINTY": 1.0, "OUTPUT": "{out}/realistic.gpkg"},
    "exporttin": {"INPUT": "{tin}", "OUTPUT": "{out}/tin.glb"},
    "terraintiles": {"INPUT": "{dem}", "BAND": 1, "TOLERANCE": 1.0, "OUTPUT": "{out}/tiles"},
    "Steep triangles": {
        "DEM": "{dem}",
        "TOLERANCE": 1.0,
        "MIN_SLOPE": 20.0,
        "extractsteep:STEEP_TRIANGLES": "{out}/steep.gpkg",
    },
    "DEM to partition TIN": {
        "DEM": "{dem}",
        "METHOD": 0,
        "STRIDE": 2,
        "TOLERANCE": 1.0,
        "simplify:TIN": "{out}/tin.gpkg",
    },
}
# The parameters of each algorithm by what they take.
RASTERS = {
    "simplifydem": ["INPUT"],
    "sampledem": ["INPUT"],
    "tinerror": ["DEM"],
    "removeextrema": ["INPUT"],
    "realisticprofile": ["INPUT"],
    "terraintiles": ["INPUT"],
    "Steep triangles": ["DEM"],
    "DEM to partition TIN": ["DEM"],
}
OPTIONAL_RASTERS = {
    "removeextrema": ["UNCERTAINTY_RASTER"],
    "realisticprofile": ["UNCERTAINTY_RASTER"],
    "realisticelevations": ["DEM"],
}
BANDS = ["simplifydem", "sampledem", "tinerror", "removeextrema", "realisticprofile", "terraintiles"]
VECTORS = {
    "simplifypoints": ["INPUT"],
    "bichromaticpartition": ["INPUT"],
    "tinerror": ["TIN"],
    "realisticprofile": ["LINES"],
    "realisticelevations": ["INPUT"],
    "exporttin": ["INPUT"],
}
# Numbers that must be finite and positive (or at least 1 for a stride).
POSITIVE = {
    "simplifydem": ["TOLERANCE"],
    "sampledem": ["STRIDE"],
    "simplifypoints": ["TOLERANCE"],
    "tinerror": ["TOLERANCE"],
    "exporttin": ["Z_FACTOR", "BASE_DEPTH"],
    "terraintiles": ["TOLERANCE"],
    "Steep triangles": ["TOLERANCE"],
    "DEM to partition TIN": ["TOLERANCE"],
}
# Numbers that must be finite and at least 0.
NON_NEGATIVE = {
    "removeextrema": ["UNCERTAINTY"],
    "realisticprofile": ["UNCERTAINTY", "SPACING"],
    "realisticelevations": ["UNCERTAINTY"],
    "simplifydem": ["MAX_VERTICES", "OUTLINE_TOLERANCE"],
    "terraintiles": ["MIN_ZOOM"],
}
ENUMS = {
    "simplifydem": ["METHOD", "NODATA_MODE", "REALISM"],
    "simplifypoints": ["METHOD"],
    "bichromaticpartition": ["METHOD"],
    "removeextrema": ["MODE", "CONNECTIVITY"],
    "realisticelevations": ["OBJECTIVE"],
    "exporttin": ["COLORS"],
    "terraintiles": ["NODATA_MODE"],
    "DEM to partition TIN": ["METHOD"],
}
LAYER_OUTPUTS = {
    "simplifydem": ["OUTPUT", "OUTPUT_VERTICES"],
    "sampledem": ["OUTPUT"],
    "simplifypoints": ["OUTPUT", "OUTPUT_VERTICES"],
    "bichromaticpartition": ["OUTPUT"],
    "realisticprofile": ["OUTPUT"],
    "realisticelevations": ["OUTPUT"],
    "Steep triangles": ["extractsteep:STEEP_TRIANGLES"],
    "DEM to partition TIN": ["simplify:TIN"],
}
RASTER_OUTPUTS = {"tinerror": ["OUTPUT_ERROR"], "removeextrema": ["OUTPUT"]}
FILE_OUTPUTS = {
    "simplifydem": ["OUTPUT_MESH"],
    "bichromaticpartition": ["OUTPUT_TREE"],
    "tinerror": ["OUTPUT_HTML"],
    "exporttin": ["OUTPUT"],
}
# Folders, which take any name: no extension to refuse.
FOLDER_OUTPUTS = {"terraintiles": ["OUTPUT"]}

INPUTS = {
    "dem": "dem.tif",
    "small_dem": "small.tif",
    "text_tif": "text.tif",
    "text_gpkg": "text.gpkg",
    "truncated": "truncated.tif",
    "points": "points.gpkg",
    "flat_points": "flat_points.gpkg",
    "lines": "lines.gpkg",
    "far_lines": "far_lines.gpkg",
    "tin": "tin.gpkg",
    "flat_tin": "flat_tin.gpkg",
    "squares": "squares.gpkg",
    "empty_points": "empty_points.gpkg",
    "two_points": "two_points.gpkg",
    "empty_lines": "empty_lines.gpkg",
    "empty_tin": "empty_tin.gpkg",
    "tin_without_crs": "tin_without_crs.gpkg",
}
MODELS = {"Steep triangles", "DEM to partition TIN"}
# Models whose layer output a QGIS algorithm writes (it adds .gpkg to an extension it cannot
# write, an input's path included): only their inputs are the plugin's to check.
NATIVE_OUTPUTS = {"Steep triangles"}

NOT_FOUND = r"\({name}\): {{inputs}}/{file} does not exist: check the path, or choose another file"
NOT_A_RASTER = r"Not a raster GDAL can read: {inputs}/text\.tif.*choose a raster file"
NOT_A_VECTOR = r"\({name}\): {file} is not a vector layer GDAL can read: choose a vector file"
DAMAGED = r"the file is damaged at block 0, 1"
NO_BAND = r"[Bb]and 2 does not exist: .* has 1 band\(s\); choose a band between 1 and 1"
NUMBER = r"\({name}\): .* give a (whole )?number ≥|set {name} to"
# A model checks its own parameters as QGIS does (saying no more than which, and "not found" of
# a file that is no raster), its steps as the algorithms do; what reaches the core is said by it.
MODEL_NUMBER = NUMBER + r"|Incorrect parameter value for {name}$|tolerance ε must be .*: set it to"
MODEL_NOT_FOUND = r"Could not load source layer for DEM: {{inputs}}/{file}\.tif not found"
NO_CHOICE = r"\({name}\): there is no choice 99: give one of 0 "
OVERWRITES = r"would overwrite the input .*: choose another file"
BOTH_WRITE = r"both write .*: give each its own file"
NO_FOLDER = r"missing does not exist: create it or choose another output"
NOT_A_FOLDER = r"text\.tif is a file, not a folder"
PROTECTED = r"permission denied .*: choose a folder you may write in"
UNKNOWN_EXTENSION = {
    ".gpkg": r"no vector format has the extension \.xyz .*: give the file the extension \.gpkg",
    ".tif": r"written as a GeoTIFF, not as \.xyz: give it the extension \.tif",
}
OTHER_FORMAT = (
    r"written as .* \(\*\.(2dm|json|html|xml)\), not as \.xyz .*: give it the extension \.(2dm|json|html|glb)"
)


def cases():
    """``(algorithm, case id, parameters changed, message pattern)`` of the whole matrix."""
    for algorithm, base in ALGORITHMS.items():
        for name in RASTERS.get(algorithm, []) + OPTIONAL_RASTERS.get(algorithm, []):
            # With a DEM, realisticelevations also needs the tolerance, which it checks first.
            needs = {"TOLERANCE": 1.0} if algorithm == "realisticelevations" else {}
            missing, no_raster = NOT_FOUND.format(name=name, file="missing.tif"), NOT_A_RASTER
            if algorithm in MODELS:
                missing, no_raster = MODEL_NOT_FOUND.format(file="missing"), MODEL_NOT_FOUND.format(file="text")
            yield algorithm, f"{name}-missing", {name: "{inputs}/missing.tif", **needs}, missing
            yield algorithm, f"{name}-not-a-raster", {name: "{text_tif}", **needs}, no_raster
            yield algorithm, f"{name}-truncated", {name: "{truncated}", **needs}, DAMAGED
        if algorithm in BANDS:
            yield algorithm, "BAND-2", {"BAND": 2}, NO_BAND
            yield algorithm, "BAND-text", {"BAND": "one"}, r"\(BAND\): 'one' is not a band number: give the band's"
        for name in VECTORS.get(algorithm, []):
            missing = NOT_FOUND.format(name=name, file="missing.gpkg")
            yield algorithm, f"{name}-missing", {name: "{inputs}/missing.gpkg"}, missing
            for case, file in (("not-a-vector", "text_gpkg"), ("a-raster", "dem")):
                yield (
                    algorithm,
                    f"{name}-{case}",
                    {name: f"{{{file}}}"},
                    NOT_A_VECTOR.format(name=name, file=f"{{{file}}}"),
                )
        number = MODEL_NUMBER if algorithm in MODELS else NUMBER
        for name in POSITIVE.get(algorithm, []) + NON_NEGATIVE.get(algorithm, []):
            positive = name in POSITIVE.get(algorithm, [])
            for value in (-1, "nan", "inf", "1e999", "ten") + ((0,) if positive else ()):
                yield algorithm, f"{name}-{value}", {name: value}, number.format(name=name)
        for name in ENUMS.get(algorithm, []):
            yield (
                algorithm,
                f"{name}-99",
                {name: 99},
                f"Incorrect parameter value for {name}$" if algorithm in MODELS else NO_CHOICE.format(name=name),
            )
        if algorithm in NATIVE_OUTPUTS:
            continue
        inputs = [base[name].strip("{}") for kinds in (RASTERS, VECTORS) for name in kinds.get(algorithm, [])]
        outputs = [
            name
            for kinds in (LAYER_OUTPUTS, RASTER_OUTPUTS, FILE_OUTPUTS, FOLDER_OUTPUTS)
            for name in kinds.get(algorithm, [])
        ]
        for name in outputs:
            extension = Path(base[name]).suffix
            yield algorithm, f"{name}-missing-folder", {name: f"{{out}}/missing/o{extension}"}, NO_FOLDER
            yield algorithm, f"{name}-file-as-folder", {name: f"{{text_tif}}/o{extension}"}, NOT_A_FOLDER
            yield algorithm, f"{name}-immutable-folder", {name: f"{{immutable}}/o{extension}"}, PROTECTED
            # A model's step sees no input of the model: over the DEM, it refuses the extension.
            overwrites = r"no vector format has the extension \.tif" if algorithm in MODELS else OVERWRITES
            for source in inputs:
                yield algorithm, f"{name}-over-{source}", {name: f"{{{source}}}"}, overwrites
                yield algorithm, f"{name}-over-{source}-symlink", {name: f"{{link_to_{source}}}"}, overwrites
            for other in outputs:
                if other != name:
                    yield algorithm, f"{name}-into-{other}", {name: base[other]}, BOTH_WRITE
        for name in set(outputs) - set(FOLDER_OUTPUTS.get(algorithm, [])):
            refusal = UNKNOWN_EXTENSION.get(Path(base[name]).suffix, OTHER_FORMAT)
            yield algorithm, f"{name}-unknown-extension", {name: "{out}/o.xyz"}, refusal
        for name in LAYER_OUTPUTS.get(algorithm, []):
            yield (
                algorithm,
                f"{name}-layername",
                {name: "{out}/o.gpkg|layername=tin"},
                r"names a layer as inputs do: give an output layer as ogr:dbname='.*o\.gpkg' table=\"tin\"",
            )
            for layer in ("gpkg_tin", "$(touch x)", ";tin", "`tin`"):
                uri = f"ogr:dbname='{{out}}/o.gpkg' table=\"{layer}\" (geom)"
                yield algorithm, f"{name}-layer-{layer}", {name: uri}, "cannot name a GeoPackage layer: .* choose"
    yield from SPECIFIC


BLUE = "BLUE_EXPRESSION"
SPECIFIC = [
    ("simplifypoints", "INPUT-without-Z", {"INPUT": "{flat_points}"}, r"no Z coordinates: choose the field"),
    (
        "simplifypoints",
        "Z_FIELD-missing",
        {"Z_FIELD": "height"},
        r"\(Z_FIELD\): points has no field 'height' \(its fields: fid, z, class\): choose one of its fields",
    ),
    ("simplifypoints", "Z_FIELD-text", {"Z_FIELD": "class"}, r"the field 'class' holds .*, not numbers: choose a"),
    ("simplifypoints", "INPUT-empty", {"INPUT": "{empty_points}"}, r"at least 3 points, got 0: give a layer of 3"),
    ("simplifypoints", "INPUT-two-points", {"INPUT": "{two_points}"}, r"at least 3 points, got 2: give a layer of 3"),
    ("simplifypoints", "INPUT-lines", {"INPUT": "{lines}"}, r"lines holds lines, not points: choose a layer of points"),
    ("bichromaticpartition", "BLUE-invalid", {BLUE: '"class" ='}, r"is invalid: .+; correct"),
    ("bichromaticpartition", "BLUE-number", {BLUE: '"z"'}, r"gives 10\d\.\d+ for feature \d+, not true or"),
    ("bichromaticpartition", "BLUE-text", {BLUE: '"class"'}, r"gives '(red|blue)' for feature \d+, not true"),
    ("bichromaticpartition", "BLUE-null", {BLUE: "NULL"}, r"gives no true or false .*NULL.*: make it true"),
    (
        "bichromaticpartition",
        "BLUE-no-field",
        {BLUE: "\"colour\" = 'blue'"},
        r'uses "colour", which the input points do not have \(their fields: .*z, class\): name one of their fields',
    ),
    ("bichromaticpartition", "BLUE-none", {BLUE: "false"}, r"no blue point to cover: mark at least one"),
    ("bichromaticpartition", "INPUT-polygons", {"INPUT": "{tin}"}, r"tin holds polygons, not points"),
    ("tinerror", "TIN-without-Z", {"TIN": "{flat_tin}"}, r"TIN layer has no Z: .*give a PolygonZ"),
    ("tinerror", "TIN-without-triangles", {"TIN": "{squares}"}, r"holds no triangle: .* give a layer of triangles"),
    ("tinerror", "TIN-empty", {"TIN": "{empty_tin}"}, r"TIN layer has no feature: give a layer of triangles"),
    ("tinerror", "TIN-without-CRS", {"TIN": "{tin_without_crs}"}, r"TIN layer has no CRS .* set the TIN layer's CRS"),
    ("tinerror", "TIN-points", {"TIN": "{points}"}, r"points holds points, not polygons: choose a layer of"),
    ("exporttin", "INPUT-without-Z", {"INPUT": "{flat_tin}"}, r"TIN layer has no Z: .*give a PolygonZ"),
    (
        "exporttin",
        "INPUT-without-triangles",
        {"INPUT": "{squares}"},
        r"holds no triangle: .* give a layer of triangles",
    ),
    ("exporttin", "INPUT-empty", {"INPUT": "{empty_tin}"}, r"TIN layer has no feature: give a layer of triangles"),
    ("exporttin", "INPUT-points", {"INPUT": "{points}"}, r"points holds points, not polygons: choose a layer of"),
    ("exporttin", "BASE-not-stl", {"BASE": True}, r"closed base \(BASE\) is for 3D printing, in \.stl; \.glb has none"),
    ("realisticelevations", "INPUT-without-Z", {"INPUT": "{flat_tin}"}, r"TIN layer has no Z: .*give a PolygonZ"),
    ("realisticelevations", "INPUT-without-triangles", {"INPUT": "{squares}"}, r"no triangle with an area; give a"),
    ("realisticelevations", "INPUT-empty", {"INPUT": "{empty_tin}"}, r"TIN layer has no feature: give a layer of"),
    ("realisticelevations", "VERTICES-without-fields", {"VERTICES": "{points}"}, r"choose its lower and upper bound "),
    ("realisticelevations", "VERTICES-lines", {"VERTICES": "{lines}"}, r"lines holds lines, not points"),
    (
        "realisticelevations",
        "LO_FIELD-missing",
        {"VERTICES": "{points}", "LO_FIELD": "lo", "HI_FIELD": "z"},
        r"\(LO_FIELD\): points has no field 'lo'",
    ),
    ("realisticelevations", "DEM-without-TOLERANCE", {"DEM": "{dem}"}, r"With a DEM, set TOLERANCE to the ε"),
    ("realisticelevations", "TOLERANCE-nan", {"DEM": "{dem}", "TOLERANCE": "nan"}, NUMBER.format(name="TOLERANCE")),
    (
        "realisticprofile",
        "LINES-off-the-DEM",
        {"LINES": "{far_lines}"},
        r"None of the 1 line part\(s\) has two vertices over valid cells of the DEM.*check the lines' CRS",
    ),
    ("realisticprofile", "LINES-empty", {"LINES": "{empty_lines}"}, r"The line layer holds no line, so there is no"),
    ("realisticprofile", "LINES-points", {"LINES": "{points}"}, r"points holds points, not lines"),
    ("realisticprofile", "SPACING-tiny", {"SPACING": 1e-6}, r"use a spacing of at least"),
    (
        "removeextrema",
        "UNCERTAINTY_RASTER-other-grid",
        {"UNCERTAINTY_RASTER": "{small_dem}"},
        r"on another grid .*: resample it onto the DEM's grid",
    ),
    ("sampledem", "STRIDE-1e300", {"STRIDE": 1e300}, r"\(STRIDE\): 1e\+300 is beyond the largest whole number"),
    ("simplifydem", "MAX_VERTICES-1e300", {"MAX_VERTICES": 1e300}, r"\(MAX_VERTICES\): 1e\+300 is beyond the"),
    ("simplifydem", "TILE_SIZE-2", {"TILE_SIZE": 2}, r"set TILE_SIZE to 0 or at least 3"),
    ("simplifydem", "RESERVE-2", {"REALISM": 1, "RESERVE": 2}, NUMBER.format(name="RESERVE")),
    ("simplifydem", "WORKERS--1", {"WORKERS": -1}, NUMBER.format(name="WORKERS")),
    ("simplifydem", "MAX_HOURS--1", {"MAX_HOURS": -1}, NUMBER.format(name="MAX_HOURS")),
]
CASES = [
    pytest.param(algorithm, changed, pattern, id=f"{algorithm}-{case}") for algorithm, case, changed, pattern in cases()
]


def write_vector(path, geometry_type, rows, fields=(), epsg=EPSG):
    """A GeoPackage of one layer named after the file, in CRS ``epsg`` (None: no CRS): ``rows`` of
    (WKT, {field: value}), ``fields`` of (name, OGR type)."""
    srs = None
    if epsg is not None:
        srs = osr.SpatialReference()
        srs.ImportFromEPSG(epsg)
    dataset = ogr.GetDriverByName("GPKG").CreateDataSource(str(path))
    layer = dataset.CreateLayer(path.stem, srs, geometry_type)
    for name, kind in fields:
        layer.CreateField(ogr.FieldDefn(name, kind))
    for wkt, values in rows:
        feature = ogr.Feature(layer.GetLayerDefn())
        feature.SetGeometry(ogr.CreateGeometryFromWkt(wkt))
        for name, value in values.items():
            feature.SetField(name, value)
        layer.CreateFeature(feature)
    dataset = None  # closes and flushes the file


def cell_centres(z):
    """x, y of the centres of the cells of ``z`` on GEOTRANSFORM, each of the shape of ``z``."""
    rows, cols = np.indices(z.shape)
    return GEOTRANSFORM[0] + (cols + 0.5) * CELL, GEOTRANSFORM[3] - (rows + 0.5) * CELL


def triangles_wkt(z, with_z=True, squares=False):
    """WKT polygons over the cell centres of ``z``: two triangles (or one square) per square of
    four neighbouring centres."""
    x, y = cell_centres(z)

    def corner(r, c):
        return f"{x[r, c]} {y[r, c]} {z[r, c]}" if with_z else f"{x[r, c]} {y[r, c]}"

    kind = "POLYGON Z" if with_z else "POLYGON"
    polygons = []
    for r in range(z.shape[0] - 1):
        for c in range(z.shape[1] - 1):
            a, b, d, e = corner(r, c), corner(r, c + 1), corner(r + 1, c + 1), corner(r + 1, c)
            rings = [(a, b, d, e)] if squares else [(a, b, d), (a, d, e)]
            polygons += [f"{kind} (({', '.join(ring + (ring[0],))}))" for ring in rings]
    return polygons


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """The inputs of the matrix, good and bad, in one folder; name -> path, with ``link_to_<name>``
    a symbolic link to each, ``inputs`` the folder and ``immutable`` a folder nothing can be
    written into (None where ``chattr +i`` is not allowed)."""
    folder = tmp_path_factory.mktemp("inputs")
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(EPSG)
    rows, cols = np.indices((SIZE, SIZE))
    z = 100.0 + 3.0 * np.sin(rows / 2.0) * np.cos(cols / 3.0) + 0.5 * rows
    write_geotiff(folder / "dem.tif", z, GEOTRANSFORM, srs.ExportToWkt())
    write_geotiff(folder / "small.tif", z[:6, :6], GEOTRANSFORM, srs.ExportToWkt())
    (folder / "text.tif").write_text("not a raster")
    (folder / "text.gpkg").write_text("not a vector")
    truncated_geotiff(folder, srs.ExportToWkt())  # with a CRS, which terraintiles needs first
    x, y = cell_centres(z)
    samples = list(zip(*(values[::2, ::2].ravel() for values in (x, y, z))))  # 36 points
    write_vector(
        folder / "points.gpkg",
        ogr.wkbPoint25D,
        [(f"POINT Z ({px} {py} {pz})", {"z": pz, "class": "blue" if pz > 101 else "red"}) for px, py, pz in samples],
        [("z", ogr.OFTReal), ("class", ogr.OFTString)],
    )
    write_vector(
        folder / "flat_points.gpkg",
        ogr.wkbPoint,
        [(f"POINT ({px} {py})", {"name": "a point"}) for px, py, _ in samples],
        [("name", ogr.OFTString)],
    )
    write_vector(
        folder / "lines.gpkg", ogr.wkbLineString, [(f"LINESTRING ({x[1, 1]} {y[1, 1]}, {x[-2, -2]} {y[-2, -2]})", {})]
    )
    write_vector(folder / "far_lines.gpkg", ogr.wkbLineString, [("LINESTRING (100000 100000, 100100 100050)", {})])
    for name, kind, polygons in (
        ("tin", ogr.wkbPolygon25D, triangles_wkt(z)),
        ("flat_tin", ogr.wkbPolygon, triangles_wkt(z, with_z=False)),
        ("squares", ogr.wkbPolygon25D, triangles_wkt(z, squares=True)),
    ):
        write_vector(folder / f"{name}.gpkg", kind, [(wkt, {}) for wkt in polygons])
    write_vector(folder / "tin_without_crs.gpkg", ogr.wkbPolygon25D, [(wkt, {}) for wkt in triangles_wkt(z)], epsg=None)
    for name, kind in (
        ("empty_points", ogr.wkbPoint25D),
        ("empty_lines", ogr.wkbLineString),
        ("empty_tin", ogr.wkbPolygon25D),
    ):
        write_vector(folder / f"{name}.gpkg", kind, [])
    write_vector(
        folder / "two_points.gpkg", ogr.wkbPoint25D, [(f"POINT Z ({px} {py} {pz})", {}) for px, py, pz in samples[:2]]
    )
    paths = {name: str(folder / file) for name, file in INPUTS.items()}
    for name, path in list(paths.items()):
        link = folder / f"link_to_{Path(path).name}"
        link.symlink_to(path)
        paths[f"link_to_{name}"] = str(link)
    immutable = folder / "immutable"
    immutable.mkdir()
    protected = made_immutable(immutable)
    paths.update(inputs=str(folder), immutable=str(immutable) if protected else None)
    yield paths
    if protected:
        made_mutable(immutable)


def snapshot(*folders):
    """Every file and folder under ``folders``, hidden ones included: a file's bytes digest, a
    link's target."""
    state = {}
    for folder in folders:
        for path in sorted(Path(folder).rglob("*")):
            if path.is_symlink():
                state[str(path)] = f"link to {os.readlink(path)}"
            elif path.is_file():
                state[str(path)] = hashlib.sha256(path.read_bytes()).hexdigest()
            else:
                state[str(path)] = "folder"
    return state


def filled(template, paths):
    """``template`` (a value or a message pattern) with the ``{name}`` of ``paths`` filled in."""
    return template.format(**paths) if isinstance(template, str) else template


def parameters_of(algorithm, changed, paths):
    """The parameters of ``algorithm``'s good run, ``changed`` changed, filled with ``paths``."""
    if "{immutable}" in str(changed) and paths["immutable"] is None:
        pytest.skip("chattr +i is not allowed here, and root writes into a read-only folder")
    return {name: filled(value, paths) for name, value in {**ALGORITHMS[algorithm], **changed}.items()}


def assert_refused(message, pattern, paths):
    """``message`` matches ``pattern`` (its ``{name}`` the escaped ``paths``) and holds no traceback."""
    escaped = {name: None if path is None else re.escape(path) for name, path in paths.items()}
    assert re.search(filled(pattern, escaped), message), message
    assert "Traceback" not in message


@pytest.fixture
def error_feedback(qgis_app):
    """A processing feedback that keeps the errors reported, where a model says why a step failed."""
    from qgis.core import QgsProcessingFeedback

    class ErrorFeedback(QgsProcessingFeedback):
        def __init__(self):
            super().__init__()
            self.errors = []

        def reportError(self, error, fatal=False):
            self.errors.append(error)
            super().reportError(error, fatal)

    return ErrorFeedback()


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_the_good_parameters_write_every_output(run, inputs, tmp_path, algorithm):
    """Each case of the matrix changes one of these parameters, which run."""
    parameters = parameters_of(algorithm, {}, {**inputs, "out": str(tmp_path)})
    run(f"demsimplifier:{algorithm}", parameters)
    assert sorted(p.name for p in tmp_path.iterdir()) == written_files(parameters, tmp_path)


def written_files(parameters, folder):
    """The files a run writes for its outputs in ``folder``: each output, and beside a raster or a
    mesh the default style QGIS reads with it."""
    outputs = [Path(value) for value in parameters.values() if str(value).startswith(str(folder))]
    return sorted(
        [path.name for path in outputs]
        + [path.with_suffix(".qml").name for path in outputs if path.suffix in (".tif", ".2dm")]
    )


@pytest.mark.parametrize("algorithm, changed, pattern", CASES)
def test_a_bad_input_is_refused_by_name_and_nothing_changes(
    run, inputs, tmp_path, algorithm, changed, pattern, error_feedback
):
    from qgis.core import QgsProcessingException

    paths = {**inputs, "out": str(tmp_path)}
    parameters = parameters_of(algorithm, changed, paths)
    before = snapshot(inputs["inputs"], tmp_path)
    with pytest.raises(QgsProcessingException) as raised:
        run(f"demsimplifier:{algorithm}", parameters, feedback=error_feedback)
    assert_refused("\n".join([str(raised.value), *error_feedback.errors]), pattern, paths)
    assert snapshot(inputs["inputs"], tmp_path) == before


# One case of each kind of failure, a few from each algorithm: QGIS's own check, the algorithms'
# checks, a failure in the run, and values qgis_process reads from text.
COMMAND_LINE = {
    "simplifydem-TOLERANCE-ten",
    "simplifydem-OUTPUT-over-dem-symlink",
    "simplifydem-INPUT-truncated",
    "sampledem-STRIDE-nan",
    "sampledem-INPUT-missing",
    "simplifypoints-Z_FIELD-missing",
    "bichromaticpartition-BLUE-number",
    "tinerror-TIN-points",
    "tinerror-OUTPUT_HTML-into-OUTPUT_ERROR",
    "removeextrema-OUTPUT-unknown-extension",
    "realisticprofile-LINES-off-the-DEM",
    "realisticelevations-VERTICES-without-fields",
    "DEM to partition TIN-TOLERANCE-0",
    "simplifydem-OUTPUT-layer-$(touch x)",
}


@pytest.mark.parametrize("algorithm, changed, pattern", [case for case in CASES if case.id in COMMAND_LINE])
def test_qgis_process_exits_1_with_the_message_and_changes_nothing(
    qgis_process, inputs, tmp_path, algorithm, changed, pattern
):
    paths = {**inputs, "out": str(tmp_path)}
    parameters = parameters_of(algorithm, changed, paths)
    before = snapshot(inputs["inputs"], tmp_path)
    completed = qgis_process(f"demsimplifier:{algorithm}", *(f"{name}={value}" for name, value in parameters.items()))
    assert completed.returncode == 1, completed.stdout + completed.stderr
    assert_refused(completed.stdout + completed.stderr, pattern, paths)
    assert snapshot(inputs["inputs"], tmp_path) == before


@pytest.mark.parametrize(
    "stem", ["gpkg_tin", "-tin", "(copy) tin", "$(touch x)", ";tin", "`tin`", 'a"b', "été", "1tin"]
)
@pytest.mark.parametrize(
    "algorithm", ["simplifypoints", "bichromaticpartition", "realisticprofile", "realisticelevations"]
)
def test_any_file_name_gives_a_readable_layer(run, inputs, tmp_path, algorithm, stem):
    """(simplifydem and sampledem: tests/plugin/test_output_safety.py.)"""
    path = tmp_path / f"{stem}.gpkg"
    changed = {"OUTPUT": str(path), "OUTPUT_VERTICES": None, "OUTPUT_TREE": None}
    parameters = {name: value for name, value in parameters_of(algorithm, changed, inputs).items() if value is not None}
    run(f"demsimplifier:{algorithm}", parameters)
    dataset = ogr.Open(str(path))
    assert len(data_layers(path)) == 1 and dataset.GetLayer(0).GetFeatureCount() > 0
    dataset = None
    assert [p.name for p in tmp_path.iterdir()] == [path.name]


@pytest.mark.parametrize("table", ["a b", "été", "1tin", "tin's", "select"])
def test_a_layer_named_in_an_ogr_uri_keeps_its_name(run, inputs, tmp_path, table):
    path = tmp_path / "o.gpkg"
    results = run(
        "demsimplifier:simplifydem",
        parameters_of(
            "simplifydem",
            {
                "OUTPUT": f"ogr:dbname='{path}' table=\"{table}\" (geom)",
                "OUTPUT_VERTICES": None,
                "OUTPUT_MESH": None,
            },
            {**inputs, "out": str(tmp_path)},
        ),
    )
    dataset = ogr.Open(str(path))
    assert data_layers(path) == [table]
    assert dataset.GetLayer(0).GetFeatureCount() == results["TRIANGLE_COUNT"]
    dataset = None
    assert [p.name for p in tmp_path.iterdir()] == ["o.gpkg"]


def test_qgis_process_takes_an_output_name_literally(qgis_process, inputs, tmp_path):
    """Shell metacharacters, quotes, spaces and accents in the folder and file names are names."""
    folder = tmp_path / "a b été"
    folder.mkdir()
    path = folder / '$(touch pwned);`touch pwned` a"b.gpkg'
    completed = qgis_process(
        "demsimplifier:simplifydem", f"INPUT={inputs['dem']}", "BAND=1", "TOLERANCE=1", f"OUTPUT={path}"
    )
    assert completed.returncode == 0, completed.stdout + completed.stderr
    dataset = ogr.Open(str(path))
    assert dataset.GetLayer(0).GetFeatureCount() == json.loads(completed.stdout)["results"]["TRIANGLE_COUNT"]
    dataset = None
    assert sorted(p.name for p in tmp_path.rglob("*")) == sorted([folder.name, path.name])
    assert not Path("pwned").exists()


@pytest.mark.parametrize(
    "algorithm, name",
    [
        ("simplifydem", "TOLERANCE"),
        ("simplifypoints", "TOLERANCE"),
        ("tinerror", "TOLERANCE"),
        ("removeextrema", "UNCERTAINTY"),
        ("realisticprofile", "UNCERTAINTY"),
        ("realisticprofile", "SPACING"),
        ("realisticelevations", "UNCERTAINTY"),
    ],
)
def test_a_huge_finite_number_runs(run, inputs, tmp_path, algorithm, name):
    """1e300 is a tolerance, an uncertainty or a spacing like another: the run writes its outputs."""
    parameters = parameters_of(algorithm, {name: 1e300}, {**inputs, "out": str(tmp_path)})
    run(f"demsimplifier:{algorithm}", parameters)
    assert sorted(p.name for p in tmp_path.iterdir()) == written_files(parameters, tmp_path)
