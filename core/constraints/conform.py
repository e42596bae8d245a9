"""The conforming stage: a whole run's ε-TIN made to honour the user's constraints.

:func:`conform_tin` takes the TIN of a whole run (:func:`..tin.grid_tin.grid_to_tin` or
:func:`..patches.patch_tin.patches_to_tin`, any method and nodata mode) and a
:class:`.lines.ConstraintGraph`, and changes the TIN only near the constraints (``stats`` counts
how many input triangles changed):

1. the TIN becomes a :class:`.triangulation.ConformingTriangulation` on the lattice of
   ``LATTICE`` points a cell; the graph's segments are cut where they leave it, over voids
   (:func:`.triangulation.cut_at_outline`: a breakline within ``sqrt(2) / 16`` cell of where it
   leaves, inside the TIN; a lake shore or the boundary on the TIN's outline, within
   ``sqrt(2) / 32`` cell where a sliver triangle between the outline and a nearer lattice point
   can be cut off or added, :meth:`_Stage.bulge_outline`), their points inserted and the
   segments recovered by Sloan's flips, split at the TIN vertices they pass through; graph
   points take the graph's z (soft points keep the surface's, or, at a counted cell centre where
   that is farther than ε from the DEM, the DEM's), vertices on hard lines and shores their
   segment's z;
2. boundary: the triangles outside it are removed;
3. flat areas: every vertex of a triangle inside one takes its z, so those triangles are exactly
   flat, and the unconstrained vertices inside are removed;
4. refinement: every counted valid cell farther than ε from the surface makes the worst cell of
   its triangle a vertex, at the DEM's value (on a hard line with Z, at the line's z: farther than
   ε from the DEM there, the line is refused by feature id), until none is; cells are measured
   exactly on the lattice, over the changed triangles only;
5. the independent evaluator (:func:`..tin.evaluate.evaluate_tin`) measures every counted cell:
   above ε, InternalError.

Inside and outside of flat areas and of the boundary are decided by exact even-odd parity
against the graph's closed rings of FLAT and BOUNDARY segments.  Where a ring was cut at the TIN's
outline on a far lattice point, the cells between the ring and the TIN's edges are set aside
(``stats["cells_set_aside_at_cuts"]``): they count neither way.
"""

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..batching import batch_bounds, ranks_in_runs
from ..errors import InputError, InternalError, check_cancelled
from ..patches.cdt import KEY
from ..patches.patch_tin import planning_tolerance
from ..sampling import cell_centres
from ..slope import slope_aspect
from ..tin.evaluate import evaluate_tin
from ..tin.grid_tin import Tin
from ..tin.triangulation import orientation
from .lines import BOUNDARY, FLAT, HARD, LATTICE, dem_z_at
from .triangulation import (
    ConformingTriangulation,
    cut_at_outline,
    lattice_points_on,
    outline_crossings,
    triangles_near,
)

# Cells enumerated per batch when triangles are measured.
MAX_CELLS_PER_BATCH = 1 << 20
# (point, segment) pairs tested per batch for even-odd parity.
PAIRS_PER_BATCH = 1 << 20
# Triangles of a region whose centroids vote on whether it is inside a ring.
VOTING_TRIANGLES = 16
# Rounds of cutting segments at the outline: a cut piece that still leaves the TIN (where a
# moved cut point makes it clip a corner of a void) is cut again.
MAX_CUT_ROUNDS = 8


@dataclass(frozen=True)
class ConstrainedTin(Tin):
    """A :class:`..tin.grid_tin.Tin` that honours constraints (see :func:`conform_tin`).

    ``vertex_row, vertex_col`` of a vertex between cell centres are its nearest cell, and
    ``sample_z`` the DEM there (NaN on nodata); ``n_samples`` counts the valid cells whose error
    counts (outside flat areas, inside the boundary).

    Attributes
    ----------
    vertex_cols_exact, vertex_rows_exact : ndarray of float64, shape (n,)
        Grid coordinates of the vertices: multiples of 1/``LATTICE`` of a cell.
    triangle_constrained : ndarray of uint8, shape (m,)
        Bit ``i`` set when edge ``i`` (``triangles[t, i] -> triangles[t, (i + 1) % 3]``) is
        constrained.
    triangle_flat : ndarray of int64, shape (m,)
        The flat area each triangle lies in, -1 outside.
    breakline_segments : ndarray of int64, shape (k, 2)
        Vertex ids of every constrained edge.
    breakline_kind : ndarray of uint8, shape (k,)
        Their kinds (:mod:`.lines` bit flags).
    cells_set_aside : ndarray of bool, shape (rows, cols)
        The valid cells whose error does not count whatever the graph says: those only triangles
        outside the boundary covered (where its ring was cut at the TIN's outline) and those in or
        on a lake's triangles.
    stats : dict
        What changed: input triangles kept and changed, vertices inserted and removed,
        refinement rounds, segment pieces.
    """

    vertex_cols_exact: np.ndarray
    vertex_rows_exact: np.ndarray
    triangle_constrained: np.ndarray
    triangle_flat: np.ndarray
    breakline_segments: np.ndarray
    breakline_kind: np.ndarray
    cells_set_aside: np.ndarray
    stats: dict


def conform_tin(
    grid, tin, graph, tolerance, coverable, *, geographic=False, is_cancelled=None, first_cell=(0, 0), kept_z=None
):
    """The TIN ``tin`` of ``grid`` made to honour the constraint graph ``graph``, within
    ``tolerance`` of every counted valid cell.

    Parameters
    ----------
    grid : DemGrid
    tin : Tin
        A whole run's TIN of ``grid`` (vertices at cell centres), within ``tolerance``.
    graph : ConstraintGraph
        From :func:`.lines.constraint_graph` on the same grid.
    tolerance : float
        ε.
    coverable : ndarray of bool, shape (rows, cols)
        The cells the run's triangles may cover (:func:`..tin.domain.coverable_cells`).
    geographic : bool
        Slopes in metres.
    is_cancelled : callable() -> bool, optional
    first_cell : (int, int)
        The raster's ``(row, col)`` of the grid's first cell, for the cells messages name (a
        tile's grid is a window of the raster).
    kept_z : ndarray of bool, shape (n,), optional
        The input vertices whose z no breakline changes (a tile's side vertices, whose z the
        seam's profile chose for both tiles): a line's piece cut to end at one ends at its z.

    Returns
    -------
    ConstrainedTin

    Raises
    ------
    InputError
        When a hard line's Z is farther than ε from the DEM at a counted cell centre it passes
        through (named by feature id).
    InternalError
        If the independent evaluator measures a counted cell farther than ε (a bug).
    """
    if not tin.within_tolerance:
        raise InputError(
            "the vertex budget stopped the run before ε, and constraints need a TIN within ε to start from: "
            "raise MAX_VERTICES, or leave it 0"
        )
    stage = _Stage(grid, tin, graph, tolerance, coverable, is_cancelled, first_cell, kept_z)
    stage.insert_graph()
    stage.clip()
    stage.flatten()
    stage.count_cells()
    stage.check_forced_vertices()
    stage.refine()
    return stage.result(geographic)


class _Stage:
    """The conforming stage's state: the triangulation, and what it knows of the graph."""

    def __init__(self, grid, tin, graph, tolerance, coverable, is_cancelled, first_cell=(0, 0), kept_z=None):
        self.grid, self.tin, self.graph, self.tolerance = grid, tin, graph, float(tolerance)
        self.first_cell = first_cell
        self.kept_z = np.zeros(len(tin.vertices), dtype=bool) if kept_z is None else np.asarray(kept_z, dtype=bool)
        self.coverable = coverable
        self.is_cancelled = is_cancelled
        self.threshold = planning_tolerance(grid.z, grid.valid, tolerance)
        self.mesh = ConformingTriangulation.of_triangles(
            tin.vertex_col * LATTICE, tin.vertex_row * LATTICE, tin.vertices[:, 2], tin.triangles
        )
        self.n_input = len(tin.vertices)
        # The input's triangles as sorted codes: the rank of the pair of their two lowest vertex
        # ids, then the third (three ids below KEY overflow int64 together).
        corners = np.sort(self.mesh.vertices, axis=1)
        self.input_pairs = np.unique(corners[:, 0] * KEY + corners[:, 1])
        self.input_codes = np.sort(
            np.searchsorted(self.input_pairs, corners[:, 0] * KEY + corners[:, 1]) * KEY + corners[:, 2]
        )
        # The vertices whose z a constraint forced (grown by set_z); the others keep the surface's.
        self.z_forced = np.zeros(self.n_input, dtype=bool)
        self.stats = {"input_triangles": len(tin.triangles), "input_vertices": self.n_input}

    # ------------------------------------------------------------------ 1. points and segments

    def segment_z(self, segment, px, py):
        """The elevation segments force at lattice points on them, NaN on soft segments."""
        graph = self.graph
        kind = graph.kind[segment]
        a, b = graph.segments[segment, 0], graph.segments[segment, 1]
        ax, ay, bx, by = graph.u[a], graph.v[a], graph.u[b], graph.v[b]
        dx, dy = (bx - ax).astype(np.float64), (by - ay).astype(np.float64)
        t = ((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy)
        z = graph.z[a] + t * (graph.z[b] - graph.z[a])
        from_dem = graph.z_from_dem[segment] & (kind & FLAT == 0)
        if from_dem.any():
            z[from_dem] = dem_z_at(self.grid.z, self.grid.valid, px[from_dem] / LATTICE, py[from_dem] / LATTICE)
        z[(kind & (HARD | FLAT)) == 0] = np.nan
        return z

    def insert_graph(self):
        """Insert the graph's points and segments, cut at the TIN's outline."""
        graph, mesh = self.graph, self.mesh
        start = np.column_stack([graph.u, graph.v])[graph.segments[:, 0]]
        end = np.column_stack([graph.u, graph.v])[graph.segments[:, 1]]
        segment = np.arange(len(graph.segments))
        self.stats["graph_segments"] = len(segment)
        pieces = 0
        for _ in range(MAX_CUT_ROUNDS):
            check_cancelled(self.is_cancelled)
            rings = (graph.kind[segment] & (FLAT | BOUNDARY)) != 0
            self.bulge_outline(start[rings], end[rings])
            corners = [np.column_stack([mesh.cols[v], mesh.rows[v]]) for v in mesh.outline_edges()]
            p0, p1, piece_segment = cut_at_outline(start, end, *corners, mesh.contains_near(start, end), rings)
            piece_segment = segment[piece_segment]
            ends = np.concatenate([p0, p1])
            ends_segment = np.tile(piece_segment, 2)
            z = self.point_z(ends, ends_segment)
            vertex = mesh.insert_points(ends[:, 0], ends[:, 1], z)
            if np.any(vertex < 0):
                raise InternalError("internal error: a segment piece ends outside the TIN")
            forced = ~np.isnan(z) & ~self.keeps_z(vertex)
            self.set_z(vertex[forced], z[forced])
            a, b = vertex[: len(p0)], vertex[len(p0) :]
            chains, leaving = mesh.recover_segments(a, b, piece_segment)
            pieces += len(p0) - len(leaving)
            for chain, s in zip(chains, piece_segment):
                inner = chain[2:]
                if len(inner):
                    z_inner = self.segment_z(np.full(len(inner), s), mesh.cols[inner], mesh.rows[inner])
                    hard = ~np.isnan(z_inner) & ~self.keeps_z(inner)
                    self.set_z(inner[hard], z_inner[hard])
            if len(leaving) == 0:
                break
            # Cut the pieces that still leave the TIN again, against the outline as it is now.
            start, end, segment = p0[leaving], p1[leaving], piece_segment[leaving]
        else:
            raise InternalError("internal error: constraint segments keep leaving the TIN after cutting")
        self.stats["segment_pieces"] = pieces

    def bulge_outline(self, start, end):
        """Put an outline vertex near every crossing of the ring segments (lake shores, the
        boundary) ``start -> end`` with an outline edge whose own lattice points are farther than
        ``sqrt(2) / 2`` lattice units (``sqrt(2) / 32`` cell) from it (edges along rows, columns
        and diagonals of cells never are): the lattice point nearest the crossing, made an outline
        vertex by the sliver between it and the edge (:meth:`bulge`), so that
        :func:`.triangulation.cut_at_outline` cuts the ring there and its regions close near the
        ring.  Breaklines need no closing: they are cut inside the TIN instead.  Where no sliver
        can be made, a ring is cut at the edge's nearest lattice point however far, and the cells
        between are set aside (:meth:`clip`)."""
        mesh = self.mesh
        for _ in range(MAX_CUT_ROUNDS):
            p_id, q_id = mesh.outline_edges()
            p = np.column_stack([mesh.cols[p_id], mesh.rows[p_id]])
            q = np.column_stack([mesh.cols[q_id], mesh.rows[q_id]])
            _, edge, s = outline_crossings(start, end, p, q)
            crossing = p[edge] + s[:, None] * (q[edge] - p[edge])
            far = np.hypot(*(lattice_points_on(p[edge], q[edge], s) - crossing).T) > np.sqrt(0.5)
            bulged = set()  # one sliver per outline edge: the edge is gone after it
            for k in np.flatnonzero(far):
                key = (int(p_id[edge[k]]), int(q_id[edge[k]]))
                if key not in bulged and self.bulge(*key, np.rint(crossing[k]).astype(np.int64)):
                    bulged.add(key)
            self.stats["outline_slivers"] = self.stats.get("outline_slivers", 0) + len(bulged)
            if not bulged:
                return

    def bulge(self, p, q, c):
        """Make lattice point ``c``, within a lattice unit of outline edge ``p -> q`` (vertex
        ids), an outline vertex: cut off the sliver ``(p, q, c)`` when ``c`` is inside, add the
        sliver ``(q, p, c)`` when outside.  Refused (False) when the sliver holds a valid cell
        centre (cut off) or one the nodata mode does not let triangles cover (added), or, added,
        would meet the TIN elsewhere, or ``c`` is next to a vertex."""
        mesh = self.mesh
        slot = mesh.slot_of_edge(p, q)
        if slot is None:
            return False
        t, i = slot
        x, y = mesh.cols, mesh.rows
        side = orientation(x[p], y[p], x[q], y[q], c[0], c[1])
        # Next to a vertex already (a cut before, p or q), a sliver would make a tooth.
        if side == 0 or np.any(np.maximum(np.abs(x - c[0]), np.abs(y - c[1])) <= 1):
            return False
        # The sliver, counter-clockwise, and the cell centres in it but p and q.
        sx = np.array([x[p], x[q], c[0]] if side > 0 else [x[q], x[p], c[0]])
        sy = np.array([y[p], y[q], c[1]] if side > 0 else [y[q], y[p], c[1]])
        cells = _cells_in_corners(sx, sy, self.grid.shape)
        z = mesh.surface_at(np.array([t]), np.array([float(c[0])]), np.array([float(c[1])]))[0]
        corners = mesh.vertices[t]
        if side > 0:
            inside = all(
                orientation(x[corners[k]], y[corners[k]], x[corners[(k + 1) % 3]], y[corners[(k + 1) % 3]], c[0], c[1])
                > 0
                for k in range(3)
            )
            if not inside or self.grid.valid.ravel()[cells].any() or self.graph_points_in(sx, sy, c):
                return False
            mesh.cut_off_corner(t, i, c[0], c[1], z)
            return True
        if (~self.coverable.ravel()[cells]).any() or mesh.locate(np.array([c[0]]), np.array([c[1]]))[0] >= 0:
            return False
        # No vertex in the sliver but p and q, and no outline edge across its two new edges.
        near = np.flatnonzero((x >= sx.min()) & (x <= sx.max()) & (y >= sy.min()) & (y <= sy.max()))
        near = near[(near != p) & (near != q)]
        in_sliver = np.ones(len(near), dtype=bool)
        for k in range(3):
            in_sliver &= orientation(sx[k], sy[k], sx[(k + 1) % 3], sy[(k + 1) % 3], x[near], y[near]) >= 0
        if in_sliver.any():
            return False
        start, end = mesh.outline_edges()
        for a, b in ((q, c), (c, p)):
            if _crosses(x, y, a, b, start, end):
                return False
        mesh.add_outline_triangle(t, i, c[0], c[1], z)
        return True

    def graph_points_in(self, sx, sy, c):
        """Whether a graph point other than ``c`` lies inside or on the triangle ``(sx, sy)``
        (counter-clockwise) but at its first two corners."""
        u, v = self.graph.u, self.graph.v
        near = np.flatnonzero((u >= sx.min()) & (u <= sx.max()) & (v >= sy.min()) & (v <= sy.max()))
        inside = np.ones(len(near), dtype=bool)
        for k in range(3):
            inside &= orientation(sx[k], sy[k], sx[(k + 1) % 3], sy[(k + 1) % 3], u[near], v[near]) >= 0
        for x, y in ((sx[0], sy[0]), (sx[1], sy[1]), (c[0], c[1])):
            inside &= (u[near] != x) | (v[near] != y)
        return bool(inside.any())

    def point_z(self, points, segment):
        """The elevation of piece ends: a graph point's z, else its segment's (NaN: free)."""
        graph = self.graph
        keys = graph.u * (1 << 31) + graph.v
        order = np.argsort(keys)
        wanted = points[:, 0] * (1 << 31) + points[:, 1]
        where = np.minimum(np.searchsorted(keys[order], wanted), len(keys) - 1)
        is_graph = keys[order][where] == wanted
        z = self.segment_z(segment, points[:, 0], points[:, 1])
        z[is_graph] = graph.z[order[where[is_graph]]]
        return z

    def input_triangles_kept(self, triangles):
        """Which of ``triangles`` are triangles of the input TIN (the same three vertices)."""
        corners = np.sort(triangles, axis=1)
        pair = corners[:, 0] * KEY + corners[:, 1]
        rank = np.minimum(np.searchsorted(self.input_pairs, pair), max(len(self.input_pairs) - 1, 0))
        code = rank * KEY + corners[:, 2]
        where = np.minimum(np.searchsorted(self.input_codes, code), max(len(self.input_codes) - 1, 0))
        return (self.input_pairs[rank] == pair) & (self.input_codes[where] == code)

    def keeps_z(self, vertices):
        """Which of ``vertices`` keep their z against breaklines (``kept_z`` of :func:`conform_tin`)."""
        vertices = np.asarray(vertices, dtype=np.int64)
        return (vertices < len(self.kept_z)) & self.kept_z[np.minimum(vertices, max(len(self.kept_z) - 1, 0))]

    def set_z(self, vertices, z):
        """Force ``z`` at ``vertices``."""
        self.mesh.set_z(vertices, z)
        n = len(self.mesh.cols)
        if len(self.z_forced) < n:
            self.z_forced = np.concatenate([self.z_forced, np.zeros(n - len(self.z_forced), dtype=bool)])
        self.z_forced[vertices] = True

    # ------------------------------------------------------------------ 2. flat areas

    def flatten(self):
        """Every vertex of a triangle inside a flat area takes its z, so those triangles are
        exactly flat; then the vertices inside on no constrained edge are removed."""
        mesh, graph = self.mesh, self.graph
        self.stats["lake_vertices_removed"] = 0
        self.lake_cells = np.zeros(self.grid.shape, dtype=bool)
        if len(graph.flat_z) == 0:
            return
        lake = self.lakes()
        inside = lake >= 0
        # Cells in or on a lake's triangles are the lake's, whatever the graph says (they differ
        # only where a shore was cut at the TIN's outline).
        self.lake_cells = _covered_cells(mesh, np.flatnonzero(inside), self.grid.shape)
        corners = mesh.vertices[inside]
        self.set_z(corners.ravel(), np.repeat(graph.flat_z[lake[inside]], 3))
        # A vertex all of whose triangles are inside (remove_vertices keeps those on constrained
        # edges and on the outline).
        outside = np.zeros(len(mesh.cols), dtype=bool)
        outside[mesh.vertices[~inside].ravel()] = True
        candidates = np.unique(corners.ravel())
        removed = mesh.remove_vertices(candidates[~outside[candidates]])
        self.stats["lake_vertices_removed"] = len(removed)

    def lakes(self):
        """The flat area of each triangle, -1 outside: regions of triangles bounded by shore
        edges, inside by even-odd parity against the shores, named by the ``flat_cells`` of the
        cell centres in or on their triangles (-1 for a lake holding none)."""
        graph, mesh = self.graph, self.mesh
        # Every lake lies in the box of all shores: the triangles meeting it are searched.
        shores = graph.segments[(graph.kind & FLAT) != 0].ravel()
        if len(shores) == 0:
            return np.full(len(mesh.vertices), -1, dtype=np.int64)
        points = np.column_stack([graph.u[shores], graph.v[shores]])
        box_low, box_high = points.min(axis=0, keepdims=True), points.max(axis=0, keepdims=True)
        v = mesh.vertices
        component, inside = self.regions(FLAT, triangles_near(mesh.cols[v], mesh.rows[v], box_low, box_high))
        triangles = np.flatnonzero(inside[component])
        votes = np.zeros((len(inside), len(graph.flat_z)), dtype=np.int64)
        for owner, cell in _cells_in_triangles(self.mesh, triangles, graph.flat_cells.shape):
            lake = graph.flat_cells.ravel()[cell]
            np.add.at(votes, (component[triangles[owner[lake >= 0]]], lake[lake >= 0]), 1)
        lake = np.where(inside & votes.any(axis=1), np.argmax(votes, axis=1), -1)
        return lake[component]

    # ------------------------------------------------------------------ 3. refinement

    def count_cells(self):
        """The cells whose error counts: ``graph.counted`` (valid, outside flat areas and their
        outlines, inside the boundary) less the cells :meth:`clip` and :meth:`flatten` set aside
        where a ring was cut at the TIN's outline (so the TIN's rings and the graph's differ)."""
        counted = self.graph.counted & self.grid.valid
        self.cells_set_aside = (self.cut_cells | self.lake_cells) & self.grid.valid
        self.stats["cells_set_aside_at_cuts"] = int(np.count_nonzero(counted & self.cells_set_aside))
        self.counted_cells = counted & ~self.cells_set_aside

    def refine(self):
        """Insert the worst counted cell of every triangle farther than ε, until none is."""
        mesh, grid = self.mesh, self.grid
        counted = self.counted_cells
        changed_z = np.zeros(len(mesh.cols), dtype=bool)
        changed_z[: len(self.z_forced)] = self.z_forced
        kept = self.input_triangles_kept(mesh.vertices)
        open_triangles = np.flatnonzero(~kept | changed_z[mesh.vertices].any(axis=1))
        self.stats["measured_triangles"] = len(open_triangles)
        rounds = inserted = 0
        while len(open_triangles):
            check_cancelled(self.is_cancelled)
            triangle, cell, error = _worst_cells(mesh, open_triangles, grid.z, counted)
            bad = error > self.threshold
            triangle, cell = triangle[bad], cell[bad]
            if len(triangle) == 0:
                break
            rounds += 1
            ncols = grid.z.shape[1]
            px, py = (cell % ncols) * LATTICE, (cell // ncols) * LATTICE
            z = grid.z.ravel()[cell].astype(np.float64)
            slot = mesh.locate_on_edge(triangle, px, py)
            on = np.flatnonzero(slot >= 0)
            corners = mesh.vertices[triangle[on]]
            segment = mesh.edge_segments(
                corners[np.arange(len(on)), slot[on]], corners[np.arange(len(on)), (slot[on] + 1) % 3]
            )
            hard = segment >= 0
            if hard.any():
                forced = self.segment_z(segment[hard], px[on][hard], py[on][hard])
                free = np.isnan(forced)
                off = np.abs(forced - z[on][hard]) > self.threshold
                if np.any(off & ~free):
                    k = np.flatnonzero(off & ~free)[0]
                    self.refuse_forced_z(segment[hard][k], px[on][hard][k], py[on][hard][k], forced[k], z[on][hard][k])
                z[on[hard]] = np.where(free, z[on[hard]], forced)
            done, _, changed = mesh.insert_at(triangle, px, py, z)
            inserted += int(done.sum())
            open_triangles = changed
        self.stats["refinement_rounds"] = rounds
        self.stats["refinement_vertices"] = inserted

    def check_forced_vertices(self):
        """At the vertices on counted cell centres: refuse a z that a hard line forced farther than
        ε from the DEM (:meth:`refuse_forced_z`); a free vertex inserted there (a soft line's
        point, a cut point) whose surface z is farther than ε takes the DEM's z instead.  A free
        point takes the surface as it is when inserted, which forced points inserted before it (a
        lake's shore, a hard line's) may have moved far from the DEM, and the refinement never
        moves a vertex."""
        mesh, grid = self.mesh, self.grid
        vertex = np.flatnonzero((mesh.cols % LATTICE == 0) & (mesh.rows % LATTICE == 0))
        row, col = mesh.rows[vertex] // LATTICE, mesh.cols[vertex] // LATTICE
        counted = self.counted_cells[row, col]
        vertex, row, col = vertex[counted], row[counted], col[counted]
        dem_z = grid.z[row, col]
        off = np.abs(mesh.z[vertex] - dem_z) > self.threshold
        forced = np.zeros(len(vertex), dtype=bool)
        known = vertex < len(self.z_forced)
        forced[known] = self.z_forced[vertex[known]]
        free = off & ~forced & (vertex >= self.n_input)
        mesh.set_z(vertex[free], dem_z[free])
        self.stats["free_vertices_set_to_the_dem"] = int(np.count_nonzero(free))
        refused = np.flatnonzero(off & forced)
        if len(refused) == 0:
            return
        v, k = vertex[refused[0]], refused[0]
        px, py = mesh.cols[v], mesh.rows[v]
        edges, segment = mesh.constrained_edges()
        at = segment[np.any(edges == v, axis=1)]
        at = at[(self.graph.kind[at] & HARD) != 0]
        if len(at) == 0:
            raise InternalError(
                f"internal error: a vertex at cell ({row[k] + self.first_cell[0]}, {col[k] + self.first_cell[1]}) "
                "took a z beyond ε on no hard line"
            )
        # The line that forced it: of the hard lines through the vertex, the one whose own z there
        # is nearest (one without Z crossing one with Z has the DEM's).
        own = self.segment_z(at, np.full(len(at), px), np.full(len(at), py))
        nearest = at[np.argmin(np.where(np.isnan(own), np.inf, np.abs(own - mesh.z[v])))]
        self.refuse_forced_z(nearest, px, py, mesh.z[v], dem_z[k])

    def refuse_forced_z(self, segment, px, py, z, dem_z):
        """Refuse the z ``z`` that the hard line of graph segment ``segment`` forces at lattice
        point ``(px, py)``, a counted cell centre where the DEM is ``dem_z``.  (A flat area's z
        never comes here: the cells in or on its triangles, its shore's too, are not counted.)"""
        raise InputError(
            f"hard breakline {int(self.graph.feature[segment])} has z {z:g} at the centre of cell (row "
            f"{py // LATTICE + self.first_cell[0]}, col {px // LATTICE + self.first_cell[1]}), {abs(z - dem_z):g} "
            f"from the DEM's {dem_z:g}: more than ε = "
            f"{self.tolerance:g}; fix the line's Z values, or make it a soft line, or one without Z (its z then "
            "comes from the DEM)"
        )

    # ------------------------------------------------------------------ 4. boundary

    def regions(self, kind, among=None):
        """The component of each triangle across edges not constrained as ``kind``, and whether
        each component is inside the graph's rings of ``kind``.

        A component is inside by even-odd parity at the centroids of its largest triangles
        (``VOTING_TRIANGLES``), their areas voting: where a ring was cut at the TIN's outline its
        cut point moved along the outline, and a sliver there may have its centroid across the
        ring itself.  ``among`` (bool per triangle), when given, holds every triangle inside a
        ring: the others are one node, outside, and so is every component reaching them."""
        mesh = self.mesh
        v_all = mesh.vertices
        m = len(v_all)
        local = np.arange(m) if among is None else np.flatnonzero(among)
        k = len(local)
        position = np.full(m, k, dtype=np.int64)
        position[local] = np.arange(k)
        v, nb = v_all[local], mesh.neighbours[local]
        slot_segment = np.column_stack([mesh.edge_segments(v[:, i], v[:, (i + 1) % 3]) for i in range(3)])
        blocked = (slot_segment >= 0) & ((self.graph.kind[np.maximum(slot_segment, 0)] & kind) != 0)
        t, i = np.nonzero((nb >= 0) & ~blocked)
        graph = coo_matrix((np.ones(len(t)), (t, position[nb[t, i]])), shape=(k + 1, k + 1))
        n, component = connected_components(graph, directed=False)
        x, y = mesh.cols[v], mesh.rows[v]
        area = orientation(x[:, 0], y[:, 0], x[:, 1], y[:, 1], x[:, 2], y[:, 2]).astype(np.float64)
        order = np.lexsort((-area, component[:k]))
        rank = np.arange(k) - np.searchsorted(component[order], component[order])
        voters = order[rank < VOTING_TRIANGLES]
        odd = self.parity(x[voters].sum(axis=1), y[voters].sum(axis=1), kind)
        score = np.bincount(component[voters], np.where(odd, area[voters], -area[voters]), minlength=n)
        inside = score > 0
        if among is not None:
            inside[component[k]] = False
        return component[position], inside

    def parity(self, x, y, kind):
        """Whether rays from tripled lattice points ``(x, y)`` towards +col cross the graph's
        segments of ``kind`` an odd number of times (exactly: ``(x, y)`` is on none).

        Only the segments spanning a point's row can cross its ray: segments and points are
        put in bands a cell high, and each point meets the segments of its own band."""
        graph = self.graph
        chosen = np.flatnonzero((graph.kind & kind) != 0)
        a, b = graph.segments[chosen, 0], graph.segments[chosen, 1]
        lower = np.where(graph.v[a] <= graph.v[b], a, b)
        upper = np.where(graph.v[a] <= graph.v[b], b, a)
        lx, ly, ux, uy = (3 * c for c in (graph.u[lower], graph.v[lower], graph.u[upper], graph.v[upper]))
        slanted = ly < uy  # a level segment crosses no ray
        lx, ly, ux, uy = lx[slanted], ly[slanted], ux[slanted], uy[slanted]
        band_height = 3 * LATTICE
        first, last = ly // band_height, (uy - 1) // band_height
        count = last - first + 1
        segment_band = np.repeat(first, count) + ranks_in_runs(count)
        order = np.argsort(segment_band, kind="stable")
        segment_band, segment = segment_band[order], np.repeat(np.arange(len(ly)), count)[order]
        point_band = np.asarray(y) // band_height
        start = np.searchsorted(segment_band, point_band)
        n = np.searchsorted(segment_band, point_band, side="right") - start
        crossings = np.zeros(len(x), dtype=np.int64)
        bounds = batch_bounds(n, PAIRS_PER_BATCH)
        for begin, end in zip(bounds[:-1], bounds[1:]):
            point = np.repeat(np.arange(begin, end), n[begin:end])
            s = segment[np.repeat(start[begin:end], n[begin:end]) + ranks_in_runs(n[begin:end])]
            px, py = x[point], y[point]
            crosses = (ly[s] <= py) & (py < uy[s]) & (orientation(lx[s], ly[s], ux[s], uy[s], px, py) > 0)
            crossings += np.bincount(point[crosses], minlength=len(x))
        return crossings % 2 == 1

    def clip(self):
        """Remove the triangles outside the boundary.  Cells left outside every triangle that the
        graph counts lie where a boundary ring was cut at the TIN's outline (its cut point moved
        along the outline): they are set aside, not counted."""
        self.cut_cells = np.zeros(self.grid.shape, dtype=bool)
        if not np.any((self.graph.kind & BOUNDARY) != 0):
            return
        component, inside = self.regions(BOUNDARY)
        drop = ~inside[component]
        self.stats["triangles_outside_boundary"] = int(drop.sum())
        covered = _covered_cells(self.mesh, np.flatnonzero(~drop), self.grid.shape)
        self.cut_cells = _covered_cells(self.mesh, np.flatnonzero(drop), self.grid.shape) & ~covered
        self.mesh.remove_triangles(drop)

    # ------------------------------------------------------------------ 5. the result

    def result(self, geographic):
        mesh, grid, tin, coverable = self.mesh, self.grid, self.tin, self.coverable
        m = len(mesh.vertices)
        self.triangle_flat = self.lakes() if len(self.graph.flat_z) and m else np.full(m, -1, dtype=np.int64)
        triangles = mesh.vertices.copy()
        unchanged = int(np.count_nonzero(self.input_triangles_kept(triangles)))
        slot_segment = mesh.slot_segments()
        # Vertices: those of triangles, and the input's vertices of no triangle at counted cells.
        n = len(mesh.cols)
        used = np.zeros(n, dtype=bool)
        used[triangles.ravel()] = True
        lone = np.zeros(n, dtype=bool)
        lone[: self.n_input] = np.bincount(tin.triangles.ravel(), minlength=self.n_input) == 0
        lone &= self.counted_cells[mesh.rows // LATTICE, mesh.cols // LATTICE] & (mesh.cols % LATTICE == 0)
        lone &= mesh.rows % LATTICE == 0
        keep = used | lone
        index = np.cumsum(keep) - 1
        triangles = index[triangles]
        cols = mesh.cols[keep] / LATTICE
        rows = mesh.rows[keep] / LATTICE
        z = mesh.z[keep]
        # The constrained edges of the triangles kept (the boundary removed some), once each.
        t, i = np.nonzero(slot_segment >= 0)
        a, b = mesh.vertices[t, i], mesh.vertices[t, (i + 1) % 3]
        _, once = np.unique(np.minimum(a, b) * n + np.maximum(a, b), return_index=True)
        edges = index[np.column_stack([a[once], b[once]])].reshape(-1, 2)
        segment = slot_segment[t[once], i[once]]
        evaluation = evaluate_tin(grid.z, self.counted_cells, cols, rows, z, triangles, self.is_cancelled, coverable)
        exact_outline = np.array_equal(coverable, grid.valid)
        n_uncovered = evaluation.n_uncovered if exact_outline else evaluation.n_outside_triangles
        if evaluation.max_error > self.tolerance or n_uncovered or evaluation.n_not_coverable:
            raise InternalError(
                f"internal error: the independent check of the constrained TIN measured {evaluation.max_error:g} > "
                f"ε = {self.tolerance:g} ({n_uncovered} counted samples uncovered, {evaluation.n_not_coverable} "
                "nodata cells inside against the nodata mode); please report this with the DEM and constraints"
            )
        over_void = _covers_nodata(mesh, mesh.vertices, grid.valid)
        vertex_row = np.clip(np.rint(rows), 0, grid.shape[0] - 1).astype(np.int64)
        vertex_col = np.clip(np.rint(cols), 0, grid.shape[1] - 1).astype(np.int64)
        x, y = cell_centres(grid.geotransform, rows, cols)
        vertices = np.column_stack([x, y, z])
        sample_z = np.where(grid.valid[vertex_row, vertex_col], grid.z[vertex_row, vertex_col], np.nan)
        constrained_bits = ((slot_segment >= 0) * np.array([1, 2, 4])).sum(axis=1).astype(np.uint8)
        flat = self.triangle_flat
        if grid.geotransform[1] * grid.geotransform[5] < 0:
            # Reversed corners (c, b, a): edges c->b, b->a, a->c are old edges 1, 0 and 2.
            triangles = triangles[:, ::-1]
            bits = constrained_bits
            constrained_bits = (((bits >> 1) & 1) | ((bits & 1) << 1) | (bits & 4)).astype(np.uint8)
        slope, aspect = slope_aspect(vertices, triangles, geographic=geographic)
        self.stats.update(
            input_triangles_unchanged=unchanged,
            input_triangles_changed=self.stats["input_triangles"] - unchanged,
            new_triangles=len(triangles) - unchanged,
            vertices=len(vertices),
        )
        return ConstrainedTin(
            vertices=vertices,
            vertex_row=vertex_row,
            vertex_col=vertex_col,
            sample_z=sample_z,
            triangles=triangles,
            triangle_max_error=evaluation.triangle_max_error,
            triangle_n_samples=evaluation.triangle_n_samples,
            triangle_over_void=over_void,
            slope_deg=slope,
            aspect_deg=aspect,
            max_error=evaluation.max_error,
            tolerance=self.tolerance,
            within_tolerance=True,
            n_samples=int(np.count_nonzero(self.counted_cells & grid.valid)),
            n_uncovered=n_uncovered,
            method=tin.method,
            nodata_mode=tin.nodata_mode,
            vertex_cols_exact=cols,
            vertex_rows_exact=rows,
            triangle_constrained=constrained_bits,
            triangle_flat=flat,
            breakline_segments=edges,
            breakline_kind=self.graph.kind[segment].astype(np.uint8),
            cells_set_aside=self.cells_set_aside,
            stats=dict(self.stats),
        )


def _cells_in_triangles(mesh, triangles, shape, corners=True):
    """``(triangle, cell)`` pairs of every cell centre inside or on each triangle (at its corners
    too, unless ``corners`` is False), exactly, in batches of at most ``MAX_CELLS_PER_BATCH``
    bounding-box cells: cell ``row * cols + col`` (flat id), row by row within a triangle.

    Each cell row of a triangle is the run of columns that every edge's half-plane leaves, in
    integers (counter-clockwise lattice triangles), so that slivers cost their cells, not their
    bounding boxes."""
    v = mesh.vertices[triangles]
    x, y = mesh.cols[v].astype(np.int64), mesh.rows[v].astype(np.int64)
    col0 = np.maximum(-(-x.min(axis=1) // LATTICE), 0)
    col1 = np.minimum(x.max(axis=1) // LATTICE, shape[1] - 1)
    row0 = np.maximum(-(-y.min(axis=1) // LATTICE), 0)
    row1 = np.minimum(y.max(axis=1) // LATTICE, shape[0] - 1)
    n_rows = np.maximum(row1 - row0 + 1, 0)
    count = np.maximum(col1 - col0 + 1, 0) * n_rows
    ends = np.cumsum(count)
    start = 0
    while start < len(triangles):
        stop = max(
            int(np.searchsorted(ends, ends[start] - count[start] + MAX_CELLS_PER_BATCH, side="right")), start + 1
        )
        part = np.arange(start, stop)
        # One entry per cell row of a triangle.
        pair = np.repeat(part, n_rows[part])
        row = row0[pair] + np.arange(len(pair)) - np.repeat(np.cumsum(n_rows[part]) - n_rows[part], n_rows[part])
        lo, hi = col0[pair].copy(), col1[pair].copy()
        tx, ty = x[pair], y[pair]
        py = row * LATTICE
        for i in range(3):
            j = (i + 1) % 3
            dx, dy = tx[:, j] - tx[:, i], ty[:, j] - ty[:, i]
            # The edge's half-plane at the row: dy (col L - ax) <= dx (py - ay).
            bound = tx[:, i] * dy + dx * (py - ty[:, i])
            rising, falling = dy > 0, dy < 0
            step = dy * LATTICE
            hi[rising] = np.minimum(hi[rising], bound[rising] // step[rising])
            lo[falling] = np.maximum(lo[falling], -(-bound[falling] // step[falling]))
            level = dy == 0
            hi[level & (dx * (py - ty[:, i]) < 0)] = -1
        width = np.maximum(hi - lo + 1, 0)
        owner = np.repeat(pair, width)
        col = np.repeat(lo, width) + ranks_in_runs(width)
        row = np.repeat(row, width)
        if corners:
            yield owner, row * shape[1] + col
        else:
            cx, cy = col * LATTICE, row * LATTICE
            away = np.ones(len(owner), dtype=bool)
            for i in range(3):
                away &= (x[owner, i] != cx) | (y[owner, i] != cy)
            yield owner[away], (row * shape[1] + col)[away]
        start = stop


def _worst_cells(mesh, triangles, z, counted):
    """For each of ``triangles``: the counted cell farthest from its plane and that distance
    (-1 and -1 where it holds none); corners are left out (a vertex's error is its own z's,
    checked where z is forced)."""
    z_flat, counted_flat = z.ravel(), counted.ravel()
    worst = np.full(len(triangles), -1.0)
    worst_cell = np.full(len(triangles), -1, dtype=np.int64)
    for owner, cell in _cells_in_triangles(mesh, triangles, z.shape, corners=False):
        keep = counted_flat[cell]
        owner, cell = owner[keep], cell[keep]
        ncols = z.shape[1]
        surface = mesh.surface_at(triangles[owner], (cell % ncols) * LATTICE, (cell // ncols) * LATTICE)
        error = np.abs(surface - z_flat[cell])
        order = np.lexsort((-error, owner))
        first = np.ones(len(order), dtype=bool)
        first[1:] = owner[order][1:] != owner[order][:-1]
        best = order[first]
        better = error[best] > worst[owner[best]]
        worst[owner[best][better]] = error[best][better]
        worst_cell[owner[best][better]] = cell[best][better]
    return triangles, worst_cell, worst


def _cells_in_corners(x, y, shape):
    """Flat ids of the cell centres inside or on the counter-clockwise lattice triangle
    ``(x, y)`` but at its first two corners."""
    c0, c1 = max(-(-x.min() // LATTICE), 0), min(x.max() // LATTICE, shape[1] - 1)
    r0, r1 = max(-(-y.min() // LATTICE), 0), min(y.max() // LATTICE, shape[0] - 1)
    rows, cols = np.mgrid[r0 : r1 + 1, c0 : c1 + 1]
    cx, cy = cols.ravel() * LATTICE, rows.ravel() * LATTICE
    inside = np.ones(len(cx), dtype=bool)
    for k in range(3):
        inside &= orientation(x[k], y[k], x[(k + 1) % 3], y[(k + 1) % 3], cx, cy) >= 0
    for k in range(2):
        inside &= (cx != x[k]) | (cy != y[k])
    return (rows.ravel() * shape[1] + cols.ravel())[inside]


def _crosses(x, y, a, b, start, end):
    """Whether the segment from vertex ``a`` (or lattice point) to ``b`` properly crosses any of
    the edges ``start -> end`` (vertex ids)."""
    ax, ay = (x[a], y[a]) if np.ndim(a) == 0 else a
    bx, by = (x[b], y[b]) if np.ndim(b) == 0 else b
    px, py, qx, qy = x[start], y[start], x[end], y[end]
    s1 = np.sign(orientation(ax, ay, bx, by, px, py)) * np.sign(orientation(ax, ay, bx, by, qx, qy))
    s2 = np.sign(orientation(px, py, qx, qy, ax, ay)) * np.sign(orientation(px, py, qx, qy, bx, by))
    return bool(np.any((s1 < 0) & (s2 < 0)))


def _covered_cells(mesh, triangles, shape):
    """The cells whose centres lie inside or on ``triangles``."""
    covered = np.zeros(shape, dtype=bool)
    for _, cell in _cells_in_triangles(mesh, triangles, shape):
        covered.ravel()[cell] = True
    return covered


def _covers_nodata(mesh, triangles, valid):
    """Which triangles have a nodata cell centre inside or on them."""
    over = np.zeros(len(triangles), dtype=bool)
    if valid.all():
        return over
    every = np.arange(len(triangles))
    for owner, cell in _cells_in_triangles(mesh, every, valid.shape):
        over[owner[~valid.ravel()[cell]]] = True
    return over
