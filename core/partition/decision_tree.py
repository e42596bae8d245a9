"""Linear decision trees from recursively separable partitions (Agarwal & Suri, Theorem 6.5).

A leaf trapezoid τ becomes a chain of tests on the lines of its edges, each with τ on its
non-positive side, ending in +1 (inside τ) with -1 on every exit; an empty leaf is -1; an inner
node of the partition becomes a test on its separating line.  The tree assigns +1 to every blue
and -1 to every red point of the partition it comes from, and has O(K_o log K_o) nodes when the
partition is the optimal compliant one of Theorem 6.4.

A test sends a point strictly on the positive side of its directed line (``a x + b y + c > 0``,
exactly) to ``positive`` and every other point to ``non_positive``.  :meth:`DecisionTree.to_json`
writes plain nested JSON; :meth:`DecisionTree.from_json` reads it back to the same classifier.
"""

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .geometry import Line, Trapezoid
from .separable import Split

JSON_FORMAT = "dem-simplifier/linear-decision-tree/1"


@dataclass(frozen=True)
class Test:
    """An inner node: which side of ``line`` a point is on."""

    line: Line
    positive: object
    non_positive: object


@dataclass(frozen=True)
class DecisionTree:
    """A linear decision tree in the plane; leaves are the labels +1 and -1.

    Attributes
    ----------
    root : Test or int
    """

    root: object

    @classmethod
    def from_partition(cls, node):
        """Theorem 6.5's tree of a recursively separable partition (a :class:`~.separable.Split`
        tree, its trapezoids the +1 regions)."""
        return cls(_convert(node))

    def map_lines(self, function):
        """The same tree with every test's line replaced by ``function(line)``."""
        return DecisionTree(_map_lines(self.root, function))

    @property
    def n_nodes(self):
        """Inner nodes plus leaves."""
        return _count(self.root)

    def classify(self, x, y):
        """Labels (+1 or -1, int8) of the points ``(x, y)``; exact."""
        x, y = np.asarray(x), np.asarray(y)
        labels = np.zeros(len(x), dtype=np.int8)
        _classify(self.root, np.arange(len(x)), x, y, labels)
        return labels

    def to_json(self):
        """The tree as plain JSON-ready data: ``{"format": ..., "root": node}`` with a node either
        ``{"label": ±1}`` or ``{"line": {"through": [[x, y], [x, y]], "coefficients": [a, b, c]},
        "positive": node, "non_positive": node}``; a point goes to ``positive`` when
        ``a x + b y + c > 0``, the exact sign of the turn from the first ``through`` point to the
        second to it.  Coordinates that are not floats are written exactly as "p/q" strings."""
        return {"format": JSON_FORMAT, "root": _to_json(self.root)}

    @classmethod
    def from_json(cls, data):
        if data.get("format") != JSON_FORMAT:
            raise InputError(f"not a decision tree written by DEM Simplifier (format {data.get('format')!r})")
        return cls(_from_json(data["root"]))


def _convert(node):
    if node is None:
        return -1
    if isinstance(node, Trapezoid):
        tree = 1
        for line in reversed(node.lines()):
            tree = Test(line, -1, tree)
        return tree
    if isinstance(node, Split):
        return Test(node.line, _convert(node.positive), _convert(node.non_positive))
    raise TypeError(f"not a partition node: {node!r}")


def _map_lines(node, function):
    if isinstance(node, Test):
        return Test(function(node.line), _map_lines(node.positive, function), _map_lines(node.non_positive, function))
    return node


def _count(node):
    if isinstance(node, Test):
        return 1 + _count(node.positive) + _count(node.non_positive)
    return 1


def _classify(node, rows, x, y, labels):
    if not len(rows):
        return
    if not isinstance(node, Test):
        labels[rows] = node
        return
    side = node.line.side(x[rows], y[rows])
    _classify(node.positive, rows[side > 0], x, y, labels)
    _classify(node.non_positive, rows[side <= 0], x, y, labels)


def _to_json(node):
    if isinstance(node, Test):
        return {
            "line": node.line.as_dict(),
            "positive": _to_json(node.positive),
            "non_positive": _to_json(node.non_positive),
        }
    return {"label": int(node)}


def _from_json(data):
    if "label" in data:
        if data["label"] not in (1, -1):
            raise InputError(f"a decision tree leaf is +1 or -1, got {data['label']!r}")
        return int(data["label"])
    return Test(Line.from_dict(data["line"]), _from_json(data["positive"]), _from_json(data["non_positive"]))
