"""The command line's stderr and stdout: a progress bar redrawn in place on a terminal only,
notes as lines, results as one JSON object or one line each."""

import io
import json

import numpy as np

from dem_simplifier.core.cli.console import BAR_WIDTH, Console


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_on_a_terminal_the_bar_is_one_line_redrawn_in_place():
    stderr = Terminal()
    console = Console(stderr=stderr, stdout=io.StringIO())
    console.step("simplifying")
    for percent in (10, 10.1, 55, 100):
        console.progress(percent)
    console.note("tiled run: 4 tiles")
    console.step("writing")
    console.progress(100)
    console.end_bar()

    lines = stderr.getvalue().split("\n")
    assert lines[0].startswith("\rsimplifying [") and lines[0].endswith(f"[{'#' * BAR_WIDTH}] 100.0 %")
    # 0 %, 10 % and 55 % drawn, 10.1 % too close to 10 % to be worth a redraw, then 100 %.
    assert lines[0].count("\r") == 4 and " 10.1 %" not in lines[0]
    assert lines[1] == "tiled run: 4 tiles"
    assert lines[2].startswith("\rwriting [") and lines[3] == ""


def test_elsewhere_and_when_quiet_there_is_no_bar():
    for console in (Console(stderr=io.StringIO()), Console(quiet=True, stderr=Terminal())):
        console.step("simplifying")
        console.progress(50)
        console.end_bar()
        assert console.stderr.getvalue() == ""
    quiet = Console(quiet=True, stderr=Terminal())
    quiet.note("a note")
    assert quiet.stderr.getvalue() == ""


def test_results_are_one_json_object_or_one_line_each():
    results = {"VERTEX_COUNT": np.int64(3), "MAX_ERROR": np.float64(0.5), "RMSE": float("nan"), "OUTPUT": "t.gpkg"}
    stdout = io.StringIO()
    Console(stderr=Terminal(), stdout=stdout).results(results, as_json=True)
    assert json.loads(stdout.getvalue()) == {"VERTEX_COUNT": 3, "MAX_ERROR": 0.5, "RMSE": None, "OUTPUT": "t.gpkg"}
    assert stdout.getvalue().count("\n") == 1

    stdout = io.StringIO()
    Console(stdout=stdout, stderr=io.StringIO()).results(results, as_json=False)
    assert stdout.getvalue().splitlines() == ["VERTEX_COUNT: 3", "MAX_ERROR: 0.5", "RMSE: ", "OUTPUT: t.gpkg"]
