"""LandXML 1.2 files checked against the schema's structure and read back, sharing nothing with the writer.

The rules are those of ``LandXML-1.2.xsd`` (landxml.org) for the elements a TIN surface and its
breaklines use, as its element documentation states them: each element's children in order with
their counts, its required attributes, the enumerations of the unit and breakline type attributes
and the lexical types of the values (a point list's doubles, whole points).
Where the schema allows its root's children in any order (a repeated choice), the order every
writer uses and readers expect is checked: Units first, then CoordinateSystem, Application,
Surfaces.  ``Feature`` is the schema's extension element, allowed where the schema allows it.
"""

import re
import xml.etree.ElementTree as ET

import numpy as np

NAMESPACE = "http://www.landxml.org/schema/LandXML-1.2"
UNBOUNDED = None

# Children in order, as (name, fewest, most); a list of names in a tuple is a choice of one.
SEQUENCES = {
    "LandXML": [
        ("Units", 1, 1),
        ("CoordinateSystem", 0, 1),
        ("Project", 0, 1),
        ("Application", 0, UNBOUNDED),
        ("Surfaces", 0, UNBOUNDED),
    ],
    "Units": [(("Metric", "Imperial"), 1, 1)],
    "Metric": [],
    "Imperial": [],
    "CoordinateSystem": [("Start", 0, 1), ("FieldNote", 0, UNBOUNDED), ("Feature", 0, UNBOUNDED)],
    "Application": [("Author", 0, UNBOUNDED)],
    "Surfaces": [("Surface", 1, UNBOUNDED), ("SurfVolumes", 0, UNBOUNDED), ("Feature", 0, UNBOUNDED)],
    "Surface": [("SourceData", 0, 1), ("Definition", 0, 1), ("Watersheds", 0, 1), ("Feature", 0, UNBOUNDED)],
    # A repeated sequence of one choice and Features; the choice's members are each 0 to unbounded.
    "SourceData": [
        (("Chain", "PointFiles", "Boundaries", "Breaklines", "Contours", "DataPoints"), 1, UNBOUNDED),
        ("Feature", 0, UNBOUNDED),
    ],
    "Breaklines": [("Breakline", 0, UNBOUNDED), ("RetWall", 0, UNBOUNDED), ("Feature", 0, UNBOUNDED)],
    "Breakline": [(("PntList2D", "PntList3D"), 1, 1), ("Feature", 0, UNBOUNDED)],
    "PntList3D": [],
    "Definition": [("Pnts", 1, 1), ("Faces", 1, UNBOUNDED), ("Feature", 0, UNBOUNDED)],
    "Pnts": [("P", 3, UNBOUNDED)],
    "P": [],
    "Faces": [("F", 1, UNBOUNDED), ("Feature", 0, UNBOUNDED)],
    "F": [],
}
REQUIRED_ATTRIBUTES = {
    "LandXML": {"date", "time", "version"},
    "Metric": {"areaUnit", "linearUnit", "volumeUnit", "temperatureUnit", "pressureUnit"},
    "Imperial": {"areaUnit", "linearUnit", "volumeUnit", "temperatureUnit", "pressureUnit"},
    "Surface": {"name"},
    "Definition": {"surfType"},
    "P": {"id"},
}
ANGULAR = {"radians", "grads", "decimal degrees", "decimal dd.mm.ss"}
# The enumerations of the attributes (the schema's metLinear, impArea, surfTypeEnum …).
ENUMERATIONS = {
    ("Metric", "linearUnit"): {"millimeter", "centimeter", "meter", "kilometer"},
    ("Metric", "areaUnit"): {"hectare", "squareMeter", "squareMillimeter", "squareCentimeter"},
    ("Metric", "volumeUnit"): {"cubicMeter", "liter", "hectareMeter"},
    ("Metric", "temperatureUnit"): {"celsius", "kelvin"},
    ("Metric", "pressureUnit"): {"HPA", "milliBars", "mmHG", "millimeterHG"},
    ("Metric", "angularUnit"): ANGULAR,
    ("Metric", "directionUnit"): ANGULAR,
    ("Imperial", "linearUnit"): {"foot", "USSurveyFoot", "inch", "mile"},
    ("Imperial", "areaUnit"): {"acre", "squareFoot", "squareInch", "squareMiles"},
    ("Imperial", "volumeUnit"): {"US_gallon", "IMP_gallon", "cubicInch", "cubicFeet", "cubicYard", "acreFeet"},
    ("Imperial", "temperatureUnit"): {"fahrenheit", "kelvin"},
    ("Imperial", "pressureUnit"): {"inchHG", "inHG"},
    ("Imperial", "angularUnit"): ANGULAR,
    ("Imperial", "directionUnit"): ANGULAR,
    ("Definition", "surfType"): {"TIN", "grid"},
    ("Breakline", "brkType"): {"standard", "wall", "proximity", "nondestructive"},
}
# The lexical forms of the XML Schema types of the values (xs:date, xs:time, xs:dateTime, xs:double).
DATE = re.compile(r"-?\d{4,}-\d{2}-\d{2}(Z|[+-]\d{2}:\d{2})?$")
TIME = re.compile(r"\d{2}:\d{2}:\d{2}(\.\d+)?(Z|[+-]\d{2}:\d{2})?$")
DATE_TIME = re.compile(r"-?\d{4,}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}(\.\d+)?(Z|[+-]\d{2}:\d{2})?$")
DOUBLE = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?$|^(INF|-INF|NaN)$")
TYPES = {
    ("LandXML", "date"): DATE,
    ("LandXML", "time"): TIME,
    ("Application", "timeStamp"): DATE_TIME,
    ("Definition", "area2DSurf"): DOUBLE,
    ("Definition", "area3DSurf"): DOUBLE,
    ("Definition", "elevMax"): DOUBLE,
    ("Definition", "elevMin"): DOUBLE,
}


# Elements whose text is a list of doubles (the schema's Pnt3dListType), by how many make a point.
POINT_LISTS = {"PntList3D": 3, "PntList2D": 2}


def local_name(element):
    """The tag of ``element`` without its namespace, after checking it is LandXML 1.2's."""
    namespace, _, name = element.tag[1:].partition("}")
    assert namespace == NAMESPACE, f"{element.tag} is not in the LandXML 1.2 namespace"
    return name


def check_structure(path):
    """Assert that the LandXML file ``path`` follows the schema's rules above for every element
    they name (the others, such as Project or Watersheds, are only counted where they stand)."""
    root = ET.parse(path).getroot()
    assert local_name(root) == "LandXML"
    _check_element(root)


def _check_element(element):
    name = local_name(element)
    missing = REQUIRED_ATTRIBUTES.get(name, set()) - set(element.attrib)
    assert not missing, f"<{name}> lacks the required attributes {sorted(missing)}"
    for attribute, value in element.attrib.items():
        allowed = ENUMERATIONS.get((name, attribute))
        assert allowed is None or value in allowed, f"<{name} {attribute}={value!r}>: not one of {sorted(allowed)}"
        pattern = TYPES.get((name, attribute))
        assert pattern is None or pattern.match(value), f"<{name} {attribute}={value!r}>: not of its XML type"
    if name in POINT_LISTS:
        values = (element.text or "").split()
        assert values and all(DOUBLE.match(value) for value in values), f"<{name}> holds other than doubles"
        assert len(values) % POINT_LISTS[name] == 0, f"<{name}> holds {len(values)} numbers, not whole points"
    if name not in SEQUENCES:
        return
    children = [local_name(child) for child in element]
    _match_sequence(name, children, SEQUENCES[name])
    for child in element:
        _check_element(child)


def _match_sequence(parent, children, particles):
    """Assert that the tags ``children`` are the sequence ``particles`` of (names, fewest, most)."""
    position = 0
    for names, fewest, most in particles:
        names = names if isinstance(names, tuple) else (names,)
        count = 0
        while position < len(children) and children[position] in names and (most is None or count < most):
            position, count = position + 1, count + 1
        assert count >= fewest, f"<{parent}> has {count} of {'/'.join(names)} where the schema wants {fewest} or more"
    assert position == len(children), (
        f"<{parent}> has <{children[position]}> where the schema allows none (children: {children})"
    )


def read_surface(path):
    """The TIN of the LandXML file ``path``, read as a civil design program reads it.

    Returns
    -------
    dict
        ``vertices`` (n, 3) float64 as x (easting), y (northing), z, in the order of the ``P``
        ids; ``triangles`` (m, 3) int64 of 0-based vertex indices; ``units`` (the unit
        element's name and attributes); ``crs`` (the CoordinateSystem's attributes, or None);
        ``surface`` (the Surface's attributes), ``definition`` (the Definition's) and
        ``breaklines``, a list of (the Breakline's attributes, its points as an (k, 3) array of
        x, y, z) in file order.
    """
    root = ET.parse(path).getroot()
    ns = {"l": NAMESPACE}
    units = root.find("l:Units", ns)[0]
    crs = root.find("l:CoordinateSystem", ns)
    surface = root.find("l:Surfaces/l:Surface", ns)
    definition = surface.find("l:Definition", ns)
    points = definition.findall("l:Pnts/l:P", ns)
    ids = np.array([int(point.get("id")) for point in points])
    assert len(set(ids.tolist())) == len(ids), "P ids repeat: the schema's uSrfPntNum makes them unique"
    assert ids.min() >= 1, "P ids are xs:positiveInteger"
    northing_easting_z = np.array([[float(value) for value in point.text.split()] for point in points])
    assert northing_easting_z.shape == (len(points), 3), "each P holds northing easting elevation"
    order = np.argsort(ids)
    vertices = northing_easting_z[order][:, [1, 0, 2]]
    index_of = {int(point_id): index for index, point_id in enumerate(ids[order])}
    faces = [
        [index_of[int(point_id)] for point_id in face.text.split()] for face in definition.iter(f"{{{NAMESPACE}}}F")
    ]
    triangles = np.array(faces, dtype=np.int64)
    assert triangles.shape[1] == 3, "a TIN's faces have 3 points"
    breaklines = [
        (
            dict(breakline.attrib),
            np.array(breakline.find("l:PntList3D", ns).text.split(), dtype=np.float64).reshape(-1, 3)[:, [1, 0, 2]],
        )
        for breakline in surface.iterfind("l:SourceData/l:Breaklines/l:Breakline", ns)
    ]
    return {
        "vertices": vertices,
        "breaklines": breaklines,
        "triangles": triangles,
        "units": (local_name(units), dict(units.attrib)),
        "crs": None if crs is None else dict(crs.attrib),
        "surface": dict(surface.attrib),
        "definition": dict(definition.attrib),
    }


def breakline_edges(surface):
    """The TIN edges along the breaklines of a :func:`read_surface` result, as sorted pairs of
    point tuples: asserts that each breakline is standard, of two points or more, through the
    surface's vertices, and that no edge is in two breaklines or twice in one."""
    vertices = {tuple(vertex) for vertex in surface["vertices"].tolist()}
    written = set()
    for attributes, points in surface["breaklines"]:
        assert attributes == {"brkType": "standard"} and len(points) >= 2
        assert all(tuple(point) in vertices for point in points.tolist())
        for a, b in zip(points[:-1].tolist(), points[1:].tolist()):
            edge = tuple(sorted((tuple(a), tuple(b))))
            assert edge not in written, "each constrained edge is in one breakline, once"
            written.add(edge)
    return written
