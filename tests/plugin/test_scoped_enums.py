"""Every Qt and QGIS enum the plugin names is spelled with its enum's scope, as QGIS 4 (Qt 6)
requires: ``Qt.AlignmentFlag.AlignLeft``, never ``Qt.AlignLeft``.

PyQt5 accepts both spellings, so only the spelling tells: each dotted name under a Qt or QGIS
class is resolved here, and an enum member reached straight from a class, not from its enum type,
is refused.  This is what metadata's ``supportsQt6=True`` promises.
"""

import ast
import enum
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SOURCES = sorted([*(REPO / "plugin").glob("*.py"), REPO / "__init__.py", *(REPO / "tests").rglob("*.py")])


def qt_names(tree):
    """The names the module imports from ``qgis.*``, mapped to the module they come from."""
    names = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("qgis"):
            for alias in node.names:
                names[alias.asname or alias.name] = (node.module, alias.name)
    return names


def dotted(node):
    """``["Qt", "AlignmentFlag", "AlignLeft"]`` for the attribute chain ``Qt.AlignmentFlag.AlignLeft``."""
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    return [node.id, *reversed(parts)] if isinstance(node, ast.Name) else None


def is_enum_type(value):
    """An enum type of PyQt5 (sip.enumtype) or of PyQt6 and QGIS 3.36+ (enum.Enum)."""
    return isinstance(value, type) and (issubclass(value, enum.Enum) or type(value).__name__ == "enumtype")


def unscoped_enums(path, root=REPO):
    """``file:line name: say …`` for each enum member the module at ``path`` names unscoped."""
    import importlib

    tree = ast.parse(path.read_text(encoding="utf-8"))
    imported = qt_names(tree)
    found = []
    for node in ast.walk(tree):
        chain = dotted(node) if isinstance(node, ast.Attribute) else None
        if not chain or chain[0] not in imported:
            continue
        module, name = imported[chain[0]]
        owner = getattr(importlib.import_module(module), name, None)
        for attribute in chain[1:]:
            value = getattr(owner, attribute, None)
            if value is None:
                break  # a name of a newer QGIS, chosen by plugin/compat.py's version checks
            if is_enum_type(type(value)) and not is_enum_type(owner) and isinstance(owner, type):
                found.append(
                    f"{path.relative_to(root)}:{node.lineno} {'.'.join(chain)}: say {type(value).__name__}.{attribute}"
                )
                break
            owner = value
    return sorted(set(found))


@pytest.mark.parametrize("path", SOURCES, ids=lambda path: str(path.relative_to(REPO)))
def test_enums_are_scoped(qgis_app, path):
    assert unscoped_enums(path) == []


def test_the_check_finds_an_unscoped_enum(qgis_app, tmp_path):
    path = tmp_path / "example.py"
    path.write_text(
        "from qgis.PyQt.QtCore import Qt\nfrom qgis.core import QgsFeatureSink\n"
        "flags = Qt.AlignLeft | Qt.AlignmentFlag.AlignRight\nfast = QgsFeatureSink.FastInsert\n",
        encoding="utf-8",
    )

    assert unscoped_enums(path, tmp_path) == [
        "example.py:3 Qt.AlignLeft: say AlignmentFlag.AlignLeft",
        "example.py:4 QgsFeatureSink.FastInsert: say Flag.FastInsert",
    ]
