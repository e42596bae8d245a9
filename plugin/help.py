"""An algorithm's help, generated from its declarations: each parameter and output is declared
once with a one-sentence help (:meth:`.algorithm.DemAlgorithm.add`, ``add_output``), and from
that come the help panel's text (:func:`short_help`), the tables of its reference page
docs/algorithms/<name>.md (:func:`reference_tables`, written by ``make docs``) and that page's
address (:func:`reference_url`).

A help sentence is written to follow its label and a colon ("Tolerance ε: the largest vertical
error you accept…"), without saying that the parameter is optional, which is added from its flags.
"""

import configparser
import functools
import json
import re
from pathlib import Path

from qgis.core import QgsProcessingModelAlgorithm

from .compat import NUMBER_INTEGER, PARAMETER_ADVANCED, PARAMETER_OPTIONAL, SOURCE_LINE, SOURCE_POINT, SOURCE_POLYGON

METADATA = Path(__file__).resolve().parent.parent / "metadata.txt"
PARAMETERS = "Parameters"
ADVANCED_PARAMETERS = "Advanced parameters"
OUTPUTS = "Outputs"
# The block of a reference page that make docs rewrites; the prose around it is left as it is.
GENERATED_START = "<!-- generated: parameters (make docs rewrites this block from the declarations in plugin/) -->"
GENERATED_END = "<!-- end generated -->"
GENERATED_BLOCK = re.compile(re.escape(GENERATED_START) + ".*?" + re.escape(GENERATED_END), re.DOTALL)

# The dialog's label ends with a note such as "(z units)"; the help sentence says it in words.
_LABEL_NOTE = re.compile(r"\s*\([^()]*\)$")
# The types whose QGIS name (definition.type()) does not read as it is.
_TYPE_NAMES = {
    "raster": "raster layer",
    "source": "vector layer",
    "sink": "vector layer",
    "rasterDestination": "raster (GeoTIFF)",
    "fileDestination": "file",
    "folderDestination": "folder",
    "outputNumber": "number",
    "outputString": "string",
}
# A layer parameter's geometries, by source type (the scoped enums of QGIS >= 3.36 are ints by their value).
_GEOMETRIES = {
    int(getattr(kind, "value", kind)): name
    for kind, name in ((SOURCE_POINT, "points"), (SOURCE_LINE, "lines"), (SOURCE_POLYGON, "polygons"))
}


def short_help(algorithm, description):
    """The help panel's text of ``algorithm``: ``description`` (what it does and its guarantee,
    at most 150 words), then a line "Label: help" for every parameter, the advanced ones apart,
    and for every output."""
    basic, advanced = _parameters(algorithm)
    results = [
        f"{short_label(output.description())} ({output.name()}): {help_text}"
        if _is_result(output)
        else _labelled(output, help_text)
        for output, help_text in outputs(algorithm)
    ]
    sections = [description.strip()]
    for heading, lines in (
        (PARAMETERS, [_labelled(d, help_of(algorithm, d)) + _default_sentence(d) for d in basic]),
        (ADVANCED_PARAMETERS, [_labelled(d, help_of(algorithm, d)) + _default_sentence(d) for d in advanced]),
        (OUTPUTS, results),
    ):
        if lines:
            sections.append("\n".join([heading, *lines]))
    return "\n\n".join(sections)


def short_label(description):
    """A parameter's label without its closing note: "Tolerance ε (z units)" -> "Tolerance ε"."""
    return _LABEL_NOTE.sub("", description)


def outputs(algorithm):
    """``(definition, help)`` of every output: the destination parameters, then the results
    (numbers, strings) declared with :meth:`.algorithm.DemAlgorithm.add_output`."""
    destinations = algorithm.destinationParameterDefinitions()
    names = {definition.name() for definition in destinations}
    return [(definition, help_of(algorithm, definition)) for definition in destinations] + [
        (output, help_of(algorithm, output)) for output in algorithm.outputDefinitions() if output.name() not in names
    ]


def help_of(algorithm, definition):
    """The help of a parameter or output of ``algorithm``: the parameter's own, the result's
    (:meth:`.algorithm.DemAlgorithm.add_output`), or what a model's help says of it (a model names
    a child's output by the child's output name)."""
    if _is_result(definition):
        return algorithm.output_help.get(definition.name(), "")
    if definition.help() or not isinstance(algorithm, QgsProcessingModelAlgorithm):
        return definition.help()
    return algorithm.helpContent().get(definition.name().rpartition(":")[2], "")


def reference_tables(algorithm):
    """The generated block of the algorithm's reference page: its markers around a table of the
    parameters (name, label, type, default, help), the advanced ones apart, and one of the outputs."""
    parts = [GENERATED_START]
    for heading, definitions in zip((PARAMETERS, ADVANCED_PARAMETERS), _parameters(algorithm)):
        rows = [
            [f"`{d.name()}`", d.description(), _type_cell(d), _default_cell(d), _sentence(help_of(algorithm, d))]
            for d in definitions
        ]
        if rows:
            parts += [f"## {heading}", _table(["Name", "Label", "Type", "Default", "Help"], rows)]
    rows = [
        [f"`{output.name()}`", output.description(), _type_cell(output), _sentence(help_text)]
        for output, help_text in outputs(algorithm)
    ]
    parts += [f"## {OUTPUTS}", _table(["Name", "Label", "Type", "Help"], rows), GENERATED_END]
    return "\n\n".join(parts)


def rewrite_reference(page, algorithm):
    """The reference page text ``page`` with its generated block rewritten for ``algorithm``."""
    if not GENERATED_BLOCK.search(page):
        raise ValueError(f"the page has no generated block: add the lines {GENERATED_START} and {GENERATED_END}")
    return GENERATED_BLOCK.sub(lambda match: reference_tables(algorithm), page, count=1)


def page_name(name):
    """The reference page of the algorithm or model ``name``: ``simplifydem.md``, ``steep_triangles.md``."""
    return name.lower().replace(" ", "_") + ".md"


def reference_url(name):
    """The address of the algorithm ``name``'s reference page in the plugin's repository, or ""
    when metadata.txt names no ``repository``."""
    repository = plugin_repository()
    return f"{repository}/blob/main/docs/algorithms/{page_name(name)}" if repository else ""


@functools.cache
def plugin_repository():
    """metadata.txt's ``repository`` (read once), without a trailing / or .git; "" when absent."""
    metadata = configparser.ConfigParser(interpolation=None)
    metadata.read(METADATA, encoding="utf-8")
    repository = metadata.get("general", "repository", fallback="").strip().rstrip("/")
    return repository[: -len(".git")] if repository.endswith(".git") else repository


def _parameters(algorithm):
    """The parameters that are no destination, as (basic, advanced) lists."""
    basic, advanced = [], []
    for definition in algorithm.parameterDefinitions():
        if not definition.isDestination():
            (advanced if definition.flags() & PARAMETER_ADVANCED else basic).append(definition)
    return basic, advanced


def _is_result(output):
    """Whether ``output`` is a result (a number, a string), not a destination parameter."""
    return not hasattr(output, "isDestination")


def _labelled(definition, help_text):
    optional = "optional, " if definition.flags() & PARAMETER_OPTIONAL else ""
    return f"{short_label(definition.description())}: {optional}{help_text}"


def _default_sentence(definition):
    default = _default_text(definition)
    return f" Default: {default}." if default else ""


def _default_text(definition):
    """The default as the help panel says it, or None where it says nothing (no default, an
    empty text, a layer)."""
    value = definition.defaultValue()
    if value is None or value == "" or definition.isDestination():
        return None
    if definition.type() == "enum":
        return definition.options()[int(value)]
    if definition.type() == "boolean":
        return "checked" if value else "unchecked"
    if definition.type() == "number":
        return f"{value:g}"
    return str(value)


def _default_cell(definition):
    value = definition.defaultValue()
    if value is None:
        return ""
    cell = f"`{json.dumps(value, ensure_ascii=False)}`"
    return f"{cell} ({definition.options()[int(value)]})" if definition.type() == "enum" else cell


def _type_cell(definition):
    """The type, with what narrows it: a number's kind and range, a layer's geometry, the choices."""
    kind = definition.type()
    name = _TYPE_NAMES.get(kind, kind)
    if _is_result(definition):
        return name
    if kind == "number":
        low, high = definition.minimum(), definition.maximum()
        name = "integer" if definition.dataType() == NUMBER_INTEGER else "number"
        if low > -1e300:
            name += f" ≥ {low:g}" if high >= 1e300 else f", {low:g} to {high:g}"
    elif kind in ("source", "sink"):
        types = definition.dataTypes() if kind == "source" else [definition.dataType()]
        geometries = [_GEOMETRIES.get(int(getattr(t, "value", t))) for t in types]
        name += f" ({', '.join(geometries)})" if all(geometries) else ""
    elif kind == "fileDestination":
        name += f" (`{definition.fileFilter()}`)"
    elif kind == "enum":
        name += ": " + "; ".join(f"`{i}` {option}" for i, option in enumerate(definition.options()))
    return name + (", optional" if definition.flags() & PARAMETER_OPTIONAL else "")


def _sentence(text):
    """``text`` with a capital first letter, but for a symbol such as ε, which stays as written."""
    return text[:1].upper() + text[1:] if text[:1].isascii() else text


def _table(header, rows):
    lines = [_row(header), _row(["---"] * len(header))]
    return "\n".join(lines + [_row(row) for row in rows])


def _row(cells):
    return "| " + " | ".join(str(cell).replace("|", "\\|").replace("\n", " ") for cell in cells) + " |"
