"""Help that does not drift: every parameter and output is declared once with its help, and the help
panel, the reference pages in docs/algorithms and helpUrl all come from that declaration."""

import json
import re
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
PAGES = REPO / "docs" / "algorithms"
MAX_DESCRIPTION_WORDS = 150


def _algorithms(provider_id):
    from qgis.core import QgsApplication

    return QgsApplication.processingRegistry().providerById(provider_id).algorithms()


@pytest.fixture
def algorithms(provider):
    """The plugin's own algorithms (not the shipped models)."""
    from dem_simplifier.plugin.algorithm import DemAlgorithm

    found = [algorithm for algorithm in _algorithms(provider) if isinstance(algorithm, DemAlgorithm)]
    assert len(found) == 10
    return found


@pytest.fixture
def algorithms_and_models(provider):
    return _algorithms(provider)


def _page(algorithm):
    from dem_simplifier.plugin.help import page_name

    return PAGES / page_name(algorithm.name())


def _tables(page):
    """The generated block's table rows of a reference page, by name: the cells after the name."""
    block = re.search(r"<!-- generated: parameters.*?-->(.*?)<!-- end generated -->", page, re.DOTALL)
    assert block, "the page has no generated block: run make docs"
    rows = {}
    for line in block.group(1).splitlines():
        cells = [cell.strip().replace("\\|", "|") for cell in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
        if cells and cells[0].startswith("`"):
            rows[cells[0].strip("`")] = cells[1:]
    return rows


def _default(cell):
    """A table's default cell, as written: its first `…` part read as JSON; None when empty."""
    match = re.match(r"`([^`]*)`", cell)
    assert match or cell == "", f"a default cell is empty or starts with a `value`, not {cell!r}"
    return json.loads(match.group(1)) if match else None


def test_every_parameter_and_output_has_help(algorithms):
    from dem_simplifier.plugin.help import outputs

    for algorithm in algorithms:
        for definition in algorithm.parameterDefinitions():
            assert definition.help().endswith("."), f"{algorithm.name()} {definition.name()}: {definition.help()!r}"
        declared = {definition.name() for definition, _ in outputs(algorithm)}
        assert declared >= {output.name() for output in algorithm.outputDefinitions()}
        for definition, help_text in outputs(algorithm):
            assert help_text.endswith("."), f"{algorithm.name()} output {definition.name()}: {help_text!r}"


def test_short_help_is_a_short_description_then_every_parameter_and_output(algorithms):
    from dem_simplifier.plugin.compat import PARAMETER_ADVANCED
    from dem_simplifier.plugin.help import ADVANCED_PARAMETERS, OUTPUTS, PARAMETERS, outputs, short_label

    for algorithm in algorithms:
        description, _, listed = algorithm.shortHelpString().partition(f"\n\n{PARAMETERS}\n")
        assert listed, f"{algorithm.name()}: no parameter list"
        assert 0 < len(description.split()) <= MAX_DESCRIPTION_WORDS, (
            f"{algorithm.name()}: {len(description.split())} words"
        )
        sections = {PARAMETERS: listed.split("\n\n")[0].splitlines()}
        sections.update((part.splitlines()[0], part.splitlines()[1:]) for part in listed.split("\n\n")[1:])
        for definition in algorithm.parameterDefinitions():
            if definition.isDestination():
                continue
            section = ADVANCED_PARAMETERS if definition.flags() & PARAMETER_ADVANCED else PARAMETERS
            line = next(
                line for line in sections[section] if line.startswith(f"{short_label(definition.description())}: ")
            )
            assert definition.help() in line
            if definition.type() == "number" and definition.defaultValue() is not None:
                assert line.endswith(f" Default: {definition.defaultValue():g}."), line
            if definition.type() == "enum":
                assert line.endswith(f" Default: {definition.options()[definition.defaultValue()]}."), line
        for definition, help_text in outputs(algorithm):
            assert any(
                help_text in line and short_label(definition.description()) in line for line in sections[OUTPUTS]
            ), f"{algorithm.name()}: output {definition.name()} not listed"


def test_layer_outputs_name_every_field_they_write(algorithms):
    """A field added to a layer and not to its help fails here (the help had drifted before)."""
    from dem_simplifier.plugin.features import (
        partition_fields,
        realistic_triangle_rows,
        sample_fields,
        triangle_fields_with_void,
        vertex_fields,
    )

    tin_fields = triangle_fields_with_void().names() + ["patch_id"]
    realistic_fields = realistic_triangle_rows(np.eye(3), np.array([[0, 1, 2]]), np.zeros(3)).fields.names()
    written = {
        ("simplifydem", "OUTPUT"): tin_fields,
        ("simplifydem", "OUTPUT_VERTICES"): vertex_fields().names(),
        ("simplifypoints", "OUTPUT"): tin_fields,
        ("simplifypoints", "OUTPUT_VERTICES"): ["vertex_id", "z", "point_fid"],
        ("sampledem", "OUTPUT"): sample_fields().names(),
        ("bichromaticpartition", "OUTPUT"): partition_fields().names(),
        ("realisticelevations", "OUTPUT"): realistic_fields,
    }
    by_name = {algorithm.name(): algorithm for algorithm in algorithms}
    for (name, output), fields in written.items():
        help_text = by_name[name].parameterDefinition(output).help()
        assert [field for field in fields if not re.search(rf"\b{field}\b", help_text)] == [], f"{name} {output}"


def test_every_parameter_is_in_its_page_with_its_default(algorithms_and_models):
    for algorithm in algorithms_and_models:
        rows = _tables(_page(algorithm).read_text(encoding="utf-8"))
        for definition in algorithm.parameterDefinitions():
            assert definition.name() in rows, f"{_page(algorithm).name} lacks {definition.name()}"
            cells = rows[definition.name()]
            assert cells[0] == definition.description()
            if not definition.isDestination():  # a destination's row is in the outputs' table, without a default
                assert _default(cells[2]) == definition.defaultValue(), f"{algorithm.name()} {definition.name()}"
        for output in algorithm.outputDefinitions():
            assert output.name() in rows, f"{_page(algorithm).name} lacks the output {output.name()}"


def test_committed_pages_are_what_make_docs_writes(algorithms_and_models):
    from dem_simplifier.plugin.help import rewrite_reference

    for algorithm in algorithms_and_models:
        page = _page(algorithm).read_text(encoding="utf-8")
        assert rewrite_reference(page, algorithm) == page, f"{_page(algorithm).name} drifted: run make docs"
    assert {path.name for path in PAGES.glob("*.md")} == {_page(a).name for a in algorithms_and_models}


@pytest.fixture
def metadata(monkeypatch, tmp_path):
    """Write a metadata.txt of the given ``repository`` line (None: no such line) and read it afresh."""
    from dem_simplifier.plugin import help as plugin_help

    def write(repository):
        path = tmp_path / "metadata.txt"
        line = "" if repository is None else f"repository={repository}\n"
        path.write_text(f"[general]\nname=DEM Simplifier\nversion=0.2.0\n{line}", encoding="utf-8")
        monkeypatch.setattr(plugin_help, "METADATA", path)
        plugin_help.plugin_repository.cache_clear()
        return path

    yield write
    plugin_help.plugin_repository.cache_clear()  # the real metadata.txt again


def test_help_url_is_the_page_in_the_repository_named_by_metadata(algorithms, metadata):
    path = metadata("https://example.org/dem-simplifier.git/")
    for algorithm in algorithms:
        url = algorithm.helpUrl()
        assert url == f"https://example.org/dem-simplifier/blob/main/docs/algorithms/{algorithm.name()}.md"
        assert (REPO / url.split("/blob/main/", 1)[1]).is_file()
    path.write_text("[general]\nname=DEM Simplifier\n", encoding="utf-8")
    assert algorithms[0].helpUrl().startswith("https://example.org/"), "metadata.txt is read once"


def test_help_url_is_empty_without_a_repository(algorithms, metadata):
    metadata(None)
    assert [algorithm.helpUrl() for algorithm in algorithms] == [""] * len(algorithms)
