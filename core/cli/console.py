"""What the command line shows: progress and notes on stderr, results on stdout.

Progress is a one-line bar redrawn in place when stderr is a terminal, and nothing otherwise (a
log file gets no carriage returns); notes (why a run is tiled, a warning) are lines on stderr.
``--quiet`` silences both, leaving the error line.  Results are printed once, at the end: one
JSON object with ``--json``, else one ``NAME: value`` line each.
"""

import json
import math
import sys

import numpy as np

# The bar's width in characters, and the smallest step (in percent) worth redrawing it for.
BAR_WIDTH = 30
BAR_STEP = 0.5


class Console:
    """The run's stderr (progress and notes) and stdout (results).

    Parameters
    ----------
    quiet : bool
        Neither progress nor notes.
    stderr, stdout : text streams, optional
        By default ``sys.stderr`` and ``sys.stdout`` when the console is made.
    """

    def __init__(self, quiet=False, stderr=None, stdout=None):
        self.stderr = sys.stderr if stderr is None else stderr
        self.stdout = sys.stdout if stdout is None else stdout
        self.quiet = quiet
        self.draws_bar = not quiet and self.stderr.isatty()
        self.label = ""
        self._shown = None  # the percentage the bar shows, None when no bar is on screen

    def step(self, label):
        """Start a step of the run called ``label`` ("simplifying"): its bar starts at 0 %."""
        self.end_bar()
        self.label = label
        self.progress(0.0)

    def progress(self, percent):
        """Show that the step is ``percent`` done (a callback of the core's ``progress``)."""
        if not self.draws_bar:
            return
        percent = min(max(float(percent), 0.0), 100.0)
        if self._shown is not None and abs(percent - self._shown) < BAR_STEP and percent < 100.0:
            return
        done = round(BAR_WIDTH * percent / 100.0)
        self.stderr.write(f"\r{self.label} [{'#' * done}{'.' * (BAR_WIDTH - done)}] {percent:5.1f} %")
        self.stderr.flush()
        self._shown = percent

    def end_bar(self):
        """End the bar's line, so that what follows starts on a line of its own."""
        if self._shown is not None:
            self.stderr.write("\n")
            self.stderr.flush()
            self._shown = None

    def note(self, line):
        """A line on stderr: what the run did or decided, or a warning."""
        if self.quiet:
            return
        self.end_bar()
        print(line, file=self.stderr, flush=True)

    def results(self, results, as_json):
        """Print ``results`` (result names to values) on stdout: one JSON object with
        ``as_json`` (NaN as null), else one ``NAME: value`` line each."""
        self.end_bar()
        plain = {name: _plain(value) for name, value in results.items()}
        if as_json:
            print(json.dumps(plain, allow_nan=False), file=self.stdout, flush=True)
        else:
            for name, value in plain.items():
                print(f"{name}: {'' if value is None else value}", file=self.stdout, flush=True)


def _plain(value):
    """``value`` as JSON writes it: numpy numbers as Python's, NaN and infinities as None."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
