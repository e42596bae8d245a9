"""The options of a DEM's simplification, declared once: the choices of METHOD, NODATA_MODE and
REALISM as ``(key, label)`` pairs (:mod:`.choices`), and :class:`SimplifyOptions`, every option
of one run, validated when it is made.

The Processing algorithm builds its enums from these pairs and one :class:`SimplifyOptions`
from its parameters; the whole, partition and tiled pipelines take that object as it is
(:func:`.dem_tin.simplify_dem` chooses among them).  The module imports no other part of the
library, so that every pipeline can import it.
"""

import math
from dataclasses import dataclass
from typing import NamedTuple, Optional

from .choices import check_choice, choice_keys
from .errors import InputError

# The default share r of ε kept back from the refinement for realism.
RESERVE = 0.25
# Tiled runs expected to last longer than this many hours are refused unless the limit is raised.
DEFAULT_MAX_HOURS = 8.0

# The methods in the order of the Processing algorithm's METHOD enum (saved models and scripts
# name them by index, so new ones go last).
METHOD = (
    ("optimized", "Optimized (faster)"),
    ("greedy", "Greedy"),
    ("partition", "Partition (planar patches)"),
    ("auto", "Automatic (patches where they pay)"),
    ("smallest", "Smallest (Optimized, then decimation; fewest vertices)"),
)
# The default method of every interface (the dialog, the command line, the library's functions):
# the fewest vertices of the refinements, in about 1.3 times Optimized's time.
DEFAULT_METHOD = "smallest"
# What the triangles may do over nodata (see :mod:`.tin.domain`), in the NODATA_MODE enum's order.
NODATA_MODE = (
    ("outline", "Outline (follow within the outline tolerance)"),
    ("holes", "Holes (exact)"),
    ("fill", "Fill (bridge voids)"),
)
# The objective chosen inside the reserve's slack, by its ``realism.Objective`` value (None keeps
# the fitted elevations), in the REALISM enum's order.
REALISM = (
    (None, "None"),
    ("extrema", "Fewest local extrema"),
    ("patches", "Fewest coplanar patches"),
    ("area", "Smallest surface area"),
    ("steepness", "Least maximum steepness"),
)
# Where a breakline's elevations come from, in the BREAKLINE_TYPE enum's order: hard lines force
# them (the line's Z, or the DEM's along it), soft lines only the TIN's edges
# (``constraints.lines.Breakline.hard``).
BREAKLINE_TYPE = (
    ("hard", "Hard (elevations from the line's Z, or the DEM along it)"),
    ("soft", "Soft (edges only)"),
)


class Techniques(NamedTuple):
    """The refinement's techniques (the options of :func:`.tin.refine.greedy_refinement`)."""

    fit_elevations: bool
    flip_edges: bool
    decimate: bool
    fit_large_triangles: bool


# The methods that refine the whole grid, by their techniques: "greedy" is Garland & Heckbert's
# greedy insertion, as in hmm/pydelatin; "fit" adds the Chebyshev star fit of :mod:`.tin.fit`,
# "flip" the data-dependent flips, "decimate" the removal of vertices after the refinement;
# "optimized" is fit and flips, "smallest" all of them, large triangles fitted too (together fewer
# vertices than "optimized", in more time: the benchmarks give both).  "fit", "flip" and
# "decimate" measure one technique alone; "partition" and "auto" refine outside planar patches
# (:mod:`.patches`) as "optimized" does.
TECHNIQUES = {
    "greedy": Techniques(False, False, False, False),
    "fit": Techniques(True, False, False, False),
    "flip": Techniques(False, True, False, False),
    "decimate": Techniques(False, False, True, False),
    "optimized": Techniques(True, True, False, False),
    "smallest": Techniques(True, True, True, True),
}
# Every method an option may name: the enum's, then those that measure one technique alone.
_METHOD_CHOICES = METHOD + tuple((method, method) for method in TECHNIQUES if method not in choice_keys(METHOD))
METHODS = choice_keys(_METHOD_CHOICES)
# What a tiled run can make: every method that refines the grid (tiles are refined, and
# decimated, with their seams fixed); the patch methods need the whole raster.
TILED_METHODS = tuple(TECHNIQUES)

# Tiles have at least this many cells a side, so that a tile has inner rows and columns.
MIN_TILE_SIZE = 3


@dataclass(frozen=True)
class SimplifyOptions:
    """Every option of one simplification of a DEM, validated when made.

    Attributes
    ----------
    tolerance : float
        ε, in the DEM's z units, > 0.
    max_vertices : int
        Vertex budget, 0 for none.
    method : str
        A key of :data:`METHOD`, or "fit", "flip" or "decimate" (one technique alone, to measure it).
    nodata_mode : str
        A key of :data:`NODATA_MODE`.
    outline_tolerance : int
        Cells, >= 0, for ``nodata_mode="outline"``.
    realism : str or None
        A key of :data:`REALISM`: the objective (a ``realism.Objective``) chosen inside the slack.
    reserve : float
        The fraction of ε kept for ``realism``; checked by the realism step, where it is used.
    memory_limit : float
        MiB a run may use, 0 for three quarters of the memory available; a raster that does not
        fit is tiled.
    tile_size : int
        Cells a tile side, 0 (from the memory limit) or at least ``MIN_TILE_SIZE``; another value
        than 0 tiles the raster.
    workers : int
        Processes of a tiled run, 0 for every core.
    max_hours : float
        The longest expected tiled run accepted, in hours; 0 for none.
    scheduler : str
        A Dask scheduler's address to run the tiles on, empty for local processes.

    Raises
    ------
    InputError
        Naming the option that is out of range or of an unknown choice, and what it may be.
    """

    tolerance: float
    max_vertices: int = 0
    method: str = DEFAULT_METHOD
    nodata_mode: str = "outline"
    outline_tolerance: int = 1
    realism: Optional[str] = None
    reserve: float = RESERVE
    memory_limit: float = 0.0
    tile_size: int = 0
    workers: int = 0
    max_hours: float = DEFAULT_MAX_HOURS
    scheduler: str = ""

    def __post_init__(self):
        checked = {
            "tolerance": check_tolerance(self.tolerance),
            "max_vertices": _count(self.max_vertices, "the vertex budget is 0 (none) or a positive number of vertices"),
            "method": check_choice(self.method, _METHOD_CHOICES, "method"),
            "nodata_mode": check_choice(self.nodata_mode, NODATA_MODE, "nodata mode"),
            "outline_tolerance": check_outline_tolerance(self.outline_tolerance),
            "realism": check_choice(self.realism, REALISM, "realism"),
            "reserve": float(self.reserve),
            "memory_limit": check_memory_limit(self.memory_limit),
            "tile_size": check_tile_size(self.tile_size),
            "workers": check_workers(self.workers),
            "max_hours": float(self.max_hours),
            "scheduler": (self.scheduler or "").strip(),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    @property
    def techniques(self):
        """The refinement's :class:`Techniques` (outside the patches for "partition" and "auto")."""
        return TECHNIQUES.get(self.method, TECHNIQUES["optimized"])


def check_tolerance(tolerance):
    """ε as a float, or InputError unless it is a finite number > 0."""
    tolerance = float(tolerance)
    if not math.isfinite(tolerance) or tolerance <= 0:
        raise InputError(
            f"the tolerance ε must be a positive number of z units, got {tolerance!r}: set it to the largest "
            "vertical error you accept"
        )
    return tolerance


def check_outline_tolerance(outline_tolerance):
    """The outline tolerance as an int, or InputError when it is negative."""
    return _count(outline_tolerance, "the outline tolerance is a number of cells >= 0")


def check_tile_size(tile_size):
    """``tile_size`` as an int, or InputError when it is neither 0 (automatic) nor at least
    ``MIN_TILE_SIZE``."""
    tile_size = int(tile_size)
    if tile_size != 0 and tile_size < MIN_TILE_SIZE:
        raise InputError(
            f"a tile is at least {MIN_TILE_SIZE} cells a side (it needs inner cells besides its seams), "
            f"got a tile size of {tile_size}; use 0 to size tiles from the memory limit"
        )
    return tile_size


def check_tiled(options, reason):
    """InputError unless a tiled run can make what ``options`` ask: a tiled method, no vertex
    budget and no realism, which need the whole raster; ``reason`` says why the run is tiled."""
    if options.method not in TILED_METHODS:
        raise InputError(
            f"the raster is tiled ({reason}) and the {options.method} method needs it whole: choose Smallest, "
            "Optimized or Greedy, or give a memory limit it fits in"
        )
    if options.max_vertices:
        raise InputError(
            f"the raster is tiled ({reason}), and a vertex budget needs it whole: set Maximum vertices to 0"
        )
    if options.realism is not None:
        raise InputError(f"the raster is tiled ({reason}), and Realism needs the whole TIN: set Realism to None")


def check_memory_limit(memory_limit):
    """The memory limit in MiB as a float, or InputError unless it is a finite number >= 0."""
    memory_limit = float(memory_limit)
    if not math.isfinite(memory_limit) or memory_limit < 0:
        raise InputError(f"the memory limit is 0 (from the available memory) or a number of MiB, got {memory_limit:g}")
    return memory_limit


def check_workers(workers):
    """The number of workers as an int, or InputError when it is negative."""
    return _count(workers, "the number of workers is 0 (every core) or more")


def _count(value, rule):
    count = int(value)
    if count < 0:
        raise InputError(f"{rule}, got {count}")
    return count
