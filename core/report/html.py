"""The TIN error report: one self-contained HTML file with its pictures embedded.

Pictures are drawn with matplotlib's object API (a ``Figure`` on an Agg canvas, never pyplot, so
the host application's matplotlib state is left alone) and embedded as base64 PNG.  When
matplotlib is not installed the report holds the table of numbers and says what to install.
"""

import base64
import html
import io
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike

from ..hints import PathArg
from ..outputs import OutputSet, atomic_path, output_error
from ..sampling import DemGrid
from .hillshade import hillshade
from .tin_error import TinError

FIGURE_DPI = 100
MISSING_MATPLOTLIB = (
    "matplotlib is not installed, so this report has no pictures: install it into the Python that "
    "QGIS uses (Debian/Ubuntu: apt install python3-matplotlib; OSGeo4W: the python3-matplotlib "
    "package; elsewhere: python -m pip install matplotlib)."
)


def report_rows(measured, tolerance=None, n_non_triangles=0):
    """The report's table as (label, formatted value) pairs."""
    rows = [
        ("Maximum |TIN − DEM|", f"{measured.max_error:.6g}"),
        ("RMSE", f"{measured.rmse:.6g}"),
        ("Mean error (TIN − DEM)", f"{measured.mean_error:.6g}"),
        ("95th percentile of |error|", f"{measured.p95_error:.6g}"),
        ("Valid DEM cells", f"{measured.n_valid}"),
        ("Valid cells outside every triangle", f"{measured.n_uncovered}"),
        ("Cells where overlapping triangles disagree", f"{measured.n_overlap}"),
        ("Features that are not triangles", f"{n_non_triangles}"),
        ("Vertices", f"{measured.vertex_count}"),
        ("Triangles", f"{measured.triangle_count}"),
        ("Compression (valid cells per vertex)", f"{measured.compression:.4g}"),
    ]
    if tolerance is not None:
        within = "yes" if measured.max_error <= tolerance and measured.n_uncovered == 0 else "no"
        rows[1:1] = [("Tolerance ε", f"{tolerance:.6g}"), ("Within ε at every valid cell", within)]
    return rows


def write_report(
    path: PathArg,
    grid: DemGrid,
    measured: TinError,
    vertices: ArrayLike,
    triangles: ArrayLike,
    tolerance: Optional[float] = None,
    n_non_triangles: int = 0,
    geographic: bool = False,
    title: str = "TIN error report",
    outputs: Optional[OutputSet] = None,
) -> bool:
    """Write the HTML report of a measured TIN to ``path``, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Destination ``.html`` file.
    grid : DemGrid
        The DEM the TIN was measured against.
    measured : TinError
        From :func:`~.tin_error.measure_tin`.
    vertices, triangles : ndarray
        The TIN in world coordinates (as given to ``measure_tin``), for the wireframe.
    tolerance : float, optional
        ε, marked on the histogram and in the table.
    n_non_triangles : int
        Features of the input layer that were left out because they are not triangles.
    geographic : bool
        The DEM's x and y are degrees (hillshades are computed in metres).
    title : str
        The page's heading.
    outputs : OutputSet, optional
        The run's outputs (:class:`..outputs.OutputSet`), to move the file into place with them;
        by default it is moved into place when written.

    Returns
    -------
    bool
        True when the pictures are in the report, False when matplotlib is missing.

    Raises
    ------
    OutputError
        When the file cannot be written (a missing or read-only folder, a full disk); ``path`` is
        then left as it was.
    """
    try:
        pictures = _pictures(grid, measured, vertices, triangles, tolerance, geographic)
    except ImportError:
        pictures = None
    table = "\n".join(
        f"<tr><th>{html.escape(label)}</th><td>{html.escape(value)}</td></tr>"
        for label, value in report_rows(measured, tolerance, n_non_triangles)
    )
    if pictures is None:
        body = f'<p class="missing">{html.escape(MISSING_MATPLOTLIB)}</p>'
    else:
        body = "\n".join(
            f'<figure><img alt="{html.escape(caption)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>"
            for caption, data in pictures
        )
    page = _PAGE.format(title=html.escape(title), table=table, body=body)
    try:
        with atomic_path(path, outputs) as temporary, open(temporary, "w", encoding="utf-8") as stream:
            stream.write(page)
    except OSError as error:
        raise output_error(path, error) from None
    return pictures is not None


_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ font-family: sans-serif; margin: 2em; color: #222; }}
table {{ border-collapse: collapse; margin-bottom: 2em; }}
th, td {{ border: 1px solid #ccc; padding: 0.3em 0.8em; text-align: left; }}
td {{ font-variant-numeric: tabular-nums; }}
figure {{ margin: 0 0 2em 0; }}
img {{ max-width: 100%; }}
.missing {{ color: #a00; }}
</style>
</head>
<body>
<h1>{title}</h1>
<table>
{table}
</table>
{body}
</body>
</html>
"""


def _pictures(grid, measured, vertices, triangles, tolerance, geographic):
    """(caption, base64 PNG) of each picture of the report; ImportError without matplotlib."""
    from matplotlib.collections import LineCollection
    from matplotlib.colors import TwoSlopeNorm

    x0, dx, _, y0, _, dy = grid.geotransform
    rows, cols = grid.shape
    extent = (x0, x0 + cols * dx, y0 + rows * dy, y0)
    dem_shade = hillshade(np.where(grid.valid, grid.z, np.nan), grid.geotransform, geographic)
    tin_shade = hillshade(measured.surface, grid.geotransform, geographic)
    # Degrees of longitude are shorter than degrees of latitude by the cosine of the latitude.
    map_aspect = 1.0 / np.cos(np.radians(y0 + rows * dy / 2)) if geographic else "equal"
    pictures = []

    figure, (left, right) = _figure(ncols=2, aspect=map_aspect)
    for axes, shade, name in ((left, dem_shade, "DEM"), (right, tin_shade, "TIN")):
        axes.imshow(shade, cmap="gray", vmin=0, vmax=1, extent=extent, interpolation="nearest")
        axes.set_title(f"Hillshade of the {name}")
    pictures.append(("Hillshade of the DEM beside the hillshade of the TIN", _png(figure)))

    figure, (axes,) = _figure(aspect=map_aspect)
    limit = max(measured.max_error, tolerance or 0.0) or 1.0
    image = axes.imshow(
        measured.error, cmap="RdBu_r", norm=TwoSlopeNorm(0.0, -limit, limit), extent=extent, interpolation="nearest"
    )
    figure.colorbar(image, ax=axes, label="TIN − DEM (z units)")
    axes.set_title("Error at every valid cell (blue: TIN below the DEM, red: above)")
    pictures.append(("Error map, TIN − DEM, with a diverging ramp centred on 0", _png(figure)))

    figure, (axes,) = _figure()
    values = measured.error[np.isfinite(measured.error)]
    axes.hist(values, bins=101, color="#4477aa")
    if tolerance is not None:
        for bound in (-tolerance, tolerance):
            axes.axvline(bound, color="#cc3311", linestyle="--")
        axes.text(tolerance, axes.get_ylim()[1] * 0.95, " +ε", color="#cc3311", va="top")
        axes.text(-tolerance, axes.get_ylim()[1] * 0.95, "−ε ", color="#cc3311", va="top", ha="right")
    axes.set_xlabel("TIN − DEM (z units)")
    axes.set_ylabel("cells")
    axes.set_title("Error histogram")
    pictures.append(("Error histogram with ±ε marked", _png(figure)))

    figure, (axes,) = _figure(aspect=map_aspect)
    axes.imshow(dem_shade, cmap="gray", vmin=0, vmax=1, extent=extent, interpolation="nearest")
    edges = np.unique(
        np.sort(np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), axis=1), axis=0
    )
    axes.add_collection(LineCollection(vertices[edges][:, :, :2], colors="#ee7733", linewidths=0.3))
    axes.set_xlim(extent[0], extent[1])
    axes.set_ylim(extent[2], extent[3])
    axes.set_title(f"{measured.triangle_count} triangles over the DEM's hillshade")
    pictures.append(("Triangle wireframe over the hillshade", _png(figure)))
    return pictures


def _figure(ncols=1, aspect="auto"):
    """A figure of ``ncols`` axes side by side, each with the given aspect ratio."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(6.4 * ncols, 5.6), dpi=FIGURE_DPI, layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.subplots(1, ncols, squeeze=False)[0]
    for one in axes:
        one.set_aspect(aspect)
        one.locator_params(nbins=5)
    return figure, tuple(axes)


def _png(figure):
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png")
    return base64.b64encode(buffer.getvalue()).decode("ascii")
