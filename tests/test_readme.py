"""README.md and docs/ stay true to the plugin: the README stays short, every link and picture in
it and in docs/ reaches a file (and a heading) that exists, every algorithm it names is registered
and takes the parameters its examples pass, and its examples run, in order, as a user would run
them from the checkout."""

import ast
import re
import shlex
import subprocess
from pathlib import Path

import pytest
from process_checks import QGIS_PROCESS, plugin_environment

REPO = Path(__file__).resolve().parent.parent
README = REPO / "README.md"
DOCS = REPO / "docs"
MAX_README_LINES = 300

FENCED_BLOCK = re.compile(r"^```(\w*)\n(.*?)^```$", re.MULTILINE | re.DOTALL)
CODE_SPAN = re.compile(r"`[^`\n]*`")
HEADING = re.compile(r"^(#{1,6})\s+(.+?)\s*#*$", re.MULTILINE)
# Inline links and pictures, [text](target) and ![text](target "title"), on text without code.
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
URL_SCHEME = re.compile(r"[a-z][a-z0-9+.-]*:")
# demsimplifier:simplifydem, and model ids with spaces when quoted: "demsimplifier:Steep triangles".
ALGORITHM_ID = re.compile(r'"(demsimplifier:[^"]+)"|(demsimplifier:\w+)')


def markdown_documents():
    return [README, *sorted(DOCS.rglob("*.md"))]


def prose(text):
    """``text`` without its fenced code blocks and code spans, where links are not links."""
    return CODE_SPAN.sub("", FENCED_BLOCK.sub("", text))


def heading_anchors(document):
    """The anchors GitHub gives the headings of ``document``: lower case, punctuation dropped,
    spaces as hyphens, ``-1``, ``-2``, … after repeats."""
    anchors, seen = set(), {}
    for _, heading in HEADING.findall(FENCED_BLOCK.sub("", document.read_text(encoding="utf-8"))):
        text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading)
        anchor = re.sub(r"[^\w\- ]", "", text.lower()).replace(" ", "-")
        count = seen.get(anchor, 0)
        seen[anchor] = count + 1
        anchors.add(f"{anchor}-{count}" if count else anchor)
    return anchors


def section(text, title):
    """The part of ``text`` from the heading ``## title`` to the next heading of that level."""
    match = re.search(rf"^## {re.escape(title)}\n(.*?)(?=^## |\Z)", text, re.MULTILINE | re.DOTALL)
    assert match, f"README.md has no section ## {title}"
    return match.group(1)


def code_blocks(text, language):
    return [code for tag, code in FENCED_BLOCK.findall(text) if tag == language]


def qgis_process_runs(script):
    """(algorithm id, parameter names) of every ``qgis_process run`` command of a shell script."""
    for line in script.replace("\\\n", " ").splitlines():
        words = shlex.split(line, comments=True)
        if words[:2] == ["qgis_process", "run"]:
            yield words[2], [word.split("=", 1)[0] for word in words[words.index("--") + 1 :]]


def processing_runs(code):
    """(algorithm id, parameter names) of every ``processing.run(id, {...})`` call in Python code."""
    for node in ast.walk(ast.parse(code)):
        if isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "run" and len(node.args) >= 2:
            algorithm, parameters = node.args[:2]
            yield algorithm.value, [key.value for key in parameters.keys]


def readme_runs():
    text = README.read_text(encoding="utf-8")
    for script in code_blocks(text, "sh"):
        yield from qgis_process_runs(script)
    for code in code_blocks(text, "python"):
        yield from processing_runs(code)


def test_the_readme_is_short():
    lines = README.read_text(encoding="utf-8").count("\n")
    assert lines <= MAX_README_LINES, (
        f"README.md has {lines} lines, more than {MAX_README_LINES}: move details to docs/ and link them"
    )


@pytest.mark.parametrize("document", markdown_documents(), ids=lambda path: str(path.relative_to(REPO)))
def test_every_relative_link_and_picture_reaches_what_exists(document):
    broken = []
    for target in LINK.findall(prose(document.read_text(encoding="utf-8"))):
        if URL_SCHEME.match(target):
            continue
        path, _, anchor = target.partition("#")
        linked = (document.parent / path).resolve() if path else document
        if not linked.exists():
            broken.append(f"{target} (no file {linked})")
        elif anchor and linked.suffix == ".md" and anchor not in heading_anchors(linked):
            broken.append(f"{target} (no heading with anchor #{anchor} in {linked.relative_to(REPO)})")
    assert not broken, f"{document.relative_to(REPO)} links to what does not exist: " + "; ".join(broken)


def test_the_heading_anchors_are_githubs():
    """The anchors the link test expects, on headings of the kinds these documents use."""
    document = DOCS / "design.md"
    assert {"the-ε-tin-refinement-coretin", "the-partition-engine-corepartition-corepoints"} <= heading_anchors(
        document
    )


def test_every_algorithm_the_readme_names_is_registered(provider):
    from qgis.core import QgsApplication

    registry = QgsApplication.processingRegistry()
    named = {quoted or bare for quoted, bare in ALGORITHM_ID.findall(README.read_text(encoding="utf-8"))}
    assert named, "README.md names no algorithm"
    unknown = sorted(algorithm for algorithm in named if registry.algorithmById(algorithm) is None)
    assert not unknown, f"README.md names algorithms the provider does not register: {unknown}"


def test_every_algorithm_and_model_has_its_paragraph_and_reference_page(provider):
    from qgis.core import QgsApplication, QgsProcessingModelAlgorithm

    text = README.read_text(encoding="utf-8")
    algorithms = section(text, "Algorithms")
    for algorithm in QgsApplication.processingRegistry().providerById(provider).algorithms():
        assert algorithm.id() in algorithms, f"README.md's Algorithms section does not name {algorithm.id()}"
        if not isinstance(algorithm, QgsProcessingModelAlgorithm):
            assert f"### {algorithm.displayName()} (`{algorithm.id()}`" in algorithms
            assert f"(docs/algorithms/{algorithm.name()}.md)" in algorithms


def test_every_parameter_an_example_passes_is_the_algorithms(provider):
    from qgis.core import QgsApplication

    registry = QgsApplication.processingRegistry()
    runs = list(readme_runs())
    assert any(algorithm.startswith("demsimplifier:") for algorithm, _ in runs)
    for algorithm_id, names in runs:
        algorithm = registry.algorithmById(algorithm_id)
        assert algorithm is not None, f"README.md runs {algorithm_id}, which is not registered"
        known = {definition.name() for definition in algorithm.parameterDefinitions()}
        assert set(names) <= known, f"README.md passes {algorithm_id} parameters it lacks: {sorted(set(names) - known)}"


@pytest.fixture
def checkout_copy(tmp_path, monkeypatch):
    """A folder to run the README's examples in, as in the checkout: its resources/ and a build/."""
    (tmp_path / "resources").symlink_to(REPO / "resources", target_is_directory=True)
    (tmp_path / "build").mkdir()
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_the_readme_shell_examples_run_in_order(checkout_copy, tmp_path_factory):
    """The Algorithms section's commands, as one script: each reads what the ones before wrote."""
    script = "\n".join(code_blocks(section(README.read_text(encoding="utf-8"), "Algorithms"), "sh"))
    root = tmp_path_factory.mktemp("readme_qgis_process")
    (root / "plugins").mkdir()
    (root / "plugins" / "dem_simplifier").symlink_to(REPO, target_is_directory=True)
    env = plugin_environment(root / "plugins", root / "profile", QGIS_PROCESS=QGIS_PROCESS)
    completed = subprocess.run(
        ["bash", "-euo", "pipefail", "-c", 'qgis_process() { "$QGIS_PROCESS" "$@"; }\n' + script],
        cwd=checkout_copy,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )

    assert completed.returncode == 0, completed.stdout[-3000:] + completed.stderr[-3000:]
    written = re.findall(r"=(build/[\w.]+)", script)
    assert len(written) >= 8
    empty = [
        path for path in written if not (checkout_copy / path).is_file() or not (checkout_copy / path).stat().st_size
    ]
    assert not empty, f"the README's examples did not write {empty}"


def test_the_readme_python_examples_run(provider, checkout_copy):
    blocks = code_blocks(README.read_text(encoding="utf-8"), "python")
    assert blocks
    for code in blocks:
        exec(compile(code, "README.md", "exec"), {})
        written = re.findall(r'"(build/[\w.]+)"', code)
        assert all((checkout_copy / path).is_file() for path in written), code
