"""The geometric-partition engine of Agarwal & Suri, *Surface Approximation and Geometric
Partitions*: partitions of plane point sets into trapezoids that each satisfy a constraint.

Modules, one idea each: :mod:`.geometry` (exact lines, trapezoids and the shear), :mod:`.position`
(general position: the exact shear that gives every point its own level, and lattice snapping),
:mod:`.masks` (point subsets as bitmasks), :mod:`.constraints` (the constraints with property (3.1): plane fit,
bichromatic, horizontal triangles), :mod:`.canonical` (canonical lines and trapezoids, Lemma 3.1),
:mod:`.greedy_cover` (Theorem 4.1), :mod:`.separable` (recursively separable partitions,
Lemma 5.1), :mod:`.compliant` (the dynamic program, Theorem 6.2), :mod:`.stitch` (one terrain from
the pieces, Section 1), :mod:`.flat_terrain` (a terrain within ε of horizontal triangles,
Section 7), :mod:`.decision_tree` (Theorem 6.5), :mod:`.bichromatic` (the red/blue partition,
Theorem 6.4) with :mod:`.outlines` (its pieces as at most two float triangles each),
:mod:`.rectangles` and :mod:`.delaunay_merge` (its methods for large sets) and :mod:`.checks` (its
independent check).
"""

from .bichromatic import BichromaticPartition, bichromatic_partition
from .canonical import canonical_lines, canonicalize
from .checks import check_red_blue
from .compliant import compliant_partition
from .constraints import Bichromatic, HorizontalTriangles, PlaneFit
from .decision_tree import DecisionTree
from .delaunay_merge import delaunay_merge
from .flat_terrain import FlatTerrain, flat_error, flat_terrain, polygon_triangles
from .greedy_cover import greedy_cover
from .position import general_position, snap_to_lattice
from .rectangles import rectangle_tree
from .separable import separable_from_partition

__all__ = [
    "Bichromatic",
    "BichromaticPartition",
    "DecisionTree",
    "FlatTerrain",
    "HorizontalTriangles",
    "PlaneFit",
    "bichromatic_partition",
    "canonical_lines",
    "canonicalize",
    "check_red_blue",
    "compliant_partition",
    "delaunay_merge",
    "flat_error",
    "flat_terrain",
    "general_position",
    "greedy_cover",
    "polygon_triangles",
    "rectangle_tree",
    "separable_from_partition",
    "snap_to_lattice",
]
