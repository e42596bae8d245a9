import base64
import builtins
import re
from html.parser import HTMLParser

import pytest
from terrain import GEOTRANSFORM, fractal_terrain

from dem_simplifier.core.report import measure_tin, write_report
from dem_simplifier.core.report.html import MISSING_MATPLOTLIB
from dem_simplifier.core.sampling import grid_from_array
from dem_simplifier.core.tin.grid_tin import simplify_grid

TOLERANCE = 4.0


@pytest.fixture(scope="module")
def measured_tin():
    grid = grid_from_array(fractal_terrain(33, seed=8, relief=100.0), GEOTRANSFORM)
    tin = simplify_grid(grid, TOLERANCE)
    return grid, tin, measure_tin(grid, tin.vertices, tin.triangles)


class _Page(HTMLParser):
    """The images and table cells of a page, which must be well nested."""

    VOID = frozenset({"meta", "img", "br", "hr", "link"})

    def __init__(self):
        super().__init__()
        self.images, self.cells, self.open_tags = [], [], []

    def handle_starttag(self, tag, attributes):
        if tag not in self.VOID:
            self.open_tags.append(tag)
        if tag == "img":
            self.images.append(dict(attributes)["src"])

    def handle_endtag(self, tag):
        assert self.open_tags and self.open_tags.pop() == tag, f"</{tag}> closes nothing"

    def handle_data(self, data):
        if self.open_tags and self.open_tags[-1] in ("th", "td"):
            self.cells.append(data)


def _parse(path):
    page = _Page()
    page.feed(path.read_text(encoding="utf-8"))
    return page


def test_report_embeds_its_pictures_and_numbers(tmp_path, measured_tin):
    grid, tin, measured = measured_tin
    path = tmp_path / "report.html"

    assert write_report(path, grid, measured, tin.vertices, tin.triangles, tolerance=TOLERANCE, n_non_triangles=2)

    page = _parse(path)
    assert len(page.images) == 4
    for source in page.images:
        assert source.startswith("data:image/png;base64,")
        assert base64.b64decode(source.partition(",")[2])[:8] == b"\x89PNG\r\n\x1a\n"
    cells = dict(zip(page.cells[::2], page.cells[1::2]))
    assert float(cells["Maximum |TIN − DEM|"]) == pytest.approx(measured.max_error, rel=1e-5)
    assert int(cells["Vertices"]) == len(tin.vertices)
    assert int(cells["Triangles"]) == len(tin.triangles)
    assert int(cells["Features that are not triangles"]) == 2
    assert cells["Within ε at every valid cell"] == "yes"
    assert not re.search(r"https?://", path.read_text(encoding="utf-8")), "the page is self-contained"


def test_report_without_matplotlib_still_has_the_numbers(tmp_path, measured_tin, monkeypatch):
    grid, tin, measured = measured_tin
    real_import = builtins.__import__

    def no_matplotlib(name, *arguments, **keywords):
        if name.startswith("matplotlib"):
            raise ImportError(f"No module named {name!r}")
        return real_import(name, *arguments, **keywords)

    monkeypatch.setattr(builtins, "__import__", no_matplotlib)
    path = tmp_path / "report.html"

    assert not write_report(path, grid, measured, tin.vertices, tin.triangles)

    page = _parse(path)
    assert page.images == []
    assert "Vertices" in page.cells
    assert "matplotlib is not installed" in path.read_text(encoding="utf-8")
    assert "pip install matplotlib" in MISSING_MATPLOTLIB
