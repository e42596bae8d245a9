"""CesiumJS in headless Chromium as the client of a terrain pyramid: :func:`load_in_cesium`.

A local server on 127.0.0.1 (a random port) serves the pyramid under ``/tiles/`` as Cesium
terrain servers do (``.terrain`` files stored gzipped, sent with ``Content-Encoding: gzip`` and
the quantized-mesh type), the Cesium build under ``/cesium/`` (npm ``cesium``, installed by
``make deps`` into build/cesium) and the page tests/cesium_page.html.  Chromium, told that every
host but 127.0.0.1 does not exist, opens the page, which posts its report to ``/report``; the
server logs every request with its status.
"""

import base64
import json
import shutil
import subprocess
import tempfile
import threading
from dataclasses import dataclass, field
from functools import partial
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import ClassVar
from urllib.parse import unquote, urlsplit

REPO = Path(__file__).resolve().parent.parent
PAGE = Path(__file__).resolve().parent / "cesium_page.html"
CESIUM_BUILD = REPO / "build" / "cesium" / "node_modules" / "cesium" / "Build" / "Cesium"
CHROMIUM = shutil.which("chromium")
QUANTIZED_MESH = "application/vnd.quantized-mesh"
# Software WebGL (SwiftShader): the machines have no GPU.  Every host name but 127.0.0.1 fails to
# resolve, so a request for anything from the internet shows up as a failed request.
CHROMIUM_FLAGS = (
    "--headless=new",
    "--no-sandbox",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-default-apps",
    "--disable-sync",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
    "--window-size=960,600",
)


@dataclass
class ClientReport:
    """What the page and the server saw.

    ``requests`` are the server's ``(path, status)`` pairs; ``resources`` the URLs the page fetched
    (its resource timing entries); ``heights`` the terrain heights Cesium sampled at the points asked
    for, from its most detailed tiles; ``screenshot`` the canvas as PNG bytes.
    """

    webgl: bool
    requests: list
    console_errors: list = field(default_factory=list)
    tile_errors: list = field(default_factory=list)
    resources: list = field(default_factory=list)
    heights: list = field(default_factory=list)
    has_vertex_normals: bool = False
    has_metadata: bool = False
    screenshot: bytes = b""

    @property
    def failed_requests(self):
        return [(path, status) for path, status in self.requests if status >= 400]

    @property
    def tile_requests(self):
        """``{(level, x, y)}`` of the tiles requested from ``/tiles/``."""
        return {
            tuple(int(part) for part in path[len("/tiles/") : -len(".terrain")].split("/"))
            for path, _ in self.requests
            if path.startswith("/tiles/") and path.endswith(".terrain")
        }


def chromium_problem():
    """Why headless Chromium cannot run here, or None when it can."""
    if CHROMIUM is None:
        return "Debian's chromium is not installed (make deps installs it)"
    if not (CESIUM_BUILD / "Cesium.js").is_file():
        return f"CesiumJS is not installed in {CESIUM_BUILD} (make deps installs npm's cesium there)"
    with tempfile.TemporaryDirectory(prefix="chromium_profile_") as profile:
        try:
            completed = subprocess.run(
                [CHROMIUM, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", "--dump-dom", "about:blank"],
                capture_output=True,
                text=True,
                timeout=120,
            )
        except subprocess.TimeoutExpired:
            return "headless Chromium did not open about:blank within 120 s"
    if completed.returncode != 0 or "<html" not in completed.stdout:
        lines = completed.stderr.strip().splitlines()
        return f"headless Chromium cannot run (exit {completed.returncode}): {lines[-1] if lines else 'no message'}"
    return None


class _Handler(SimpleHTTPRequestHandler):
    extensions_map: ClassVar[dict] = {
        **SimpleHTTPRequestHandler.extensions_map,
        ".terrain": QUANTIZED_MESH,
        ".js": "text/javascript",
        ".json": "application/json",
        ".wasm": "application/wasm",
    }

    def __init__(self, *args, server_state, **kwargs):
        self.state = server_state
        super().__init__(*args, **kwargs)

    def translate_path(self, path):
        path = unquote(urlsplit(path).path)
        for prefix, folder in self.state.mounts.items():
            if path.startswith(prefix):
                return str(Path(folder, path[len(prefix) :]))
        return str(Path(self.state.empty_folder, path.lstrip("/")))

    def do_GET(self):
        path = urlsplit(self.path).path
        if path in self.state.files:
            body, content_type = self.state.files[path]
            self.send_response(200)
            self.send_header("Content-Type", content_type)
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)
            return
        super().do_GET()

    def do_POST(self):
        if urlsplit(self.path).path != "/report":
            self.send_error(404)
            return
        body = self.rfile.read(int(self.headers["Content-Length"]))
        self.send_response(204)
        self.end_headers()
        self.state.report = json.loads(body)
        self.state.reported.set()

    def end_headers(self):
        if urlsplit(self.path).path.endswith(".terrain"):
            self.send_header("Content-Encoding", "gzip")
        self.send_header("Cache-Control", "no-store")
        super().end_headers()

    def send_response(self, code, message=None):
        self.state.requests.append((urlsplit(self.path).path, code))
        super().send_response(code, message)

    def log_message(self, format, *args):
        pass  # the requests are kept in state.requests


@dataclass
class _ServerState:
    mounts: dict
    files: dict
    empty_folder: str
    requests: list = field(default_factory=list)
    report: dict = None
    reported: threading.Event = field(default_factory=threading.Event)


def load_in_cesium(pyramid, config, timeout=300):
    """Open the pyramid folder ``pyramid`` in CesiumJS with ``config`` (the page's /config.json
    without ``tiles``: bounds, heightRange, points, normals, metadata, sunTime, verticalExaggeration);
    returns the :class:`ClientReport`, or raises AssertionError when the page reports nothing
    within ``timeout`` seconds."""
    with tempfile.TemporaryDirectory(prefix="cesium_client_") as scratch:
        state = _ServerState(
            mounts={"/tiles/": Path(pyramid), "/cesium/": CESIUM_BUILD},
            files={
                "/": (PAGE.read_bytes(), "text/html; charset=utf-8"),
                "/config.json": (json.dumps({**config, "tiles": "/tiles/"}).encode(), "application/json"),
            },
            empty_folder=scratch,
        )
        server = ThreadingHTTPServer(("127.0.0.1", 0), partial(_Handler, server_state=state))
        serving = threading.Thread(target=server.serve_forever, daemon=True)
        serving.start()
        url = f"http://127.0.0.1:{server.server_address[1]}/"
        browser = subprocess.Popen(
            [CHROMIUM, *CHROMIUM_FLAGS, f"--user-data-dir={scratch}/profile", url],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        try:
            reported = state.reported.wait(timeout)
        finally:
            browser.terminate()
            _, stderr = browser.communicate(timeout=60)
            server.shutdown()
            server.server_close()
        assert reported, f"the page reported nothing within {timeout} s; Chromium said:\n{stderr[-3000:]}"
    report = state.report
    screenshot = report.get("screenshot", "")
    return ClientReport(
        webgl=report["webgl"],
        requests=state.requests,
        console_errors=report.get("consoleErrors", []),
        tile_errors=report.get("tileErrors", []),
        resources=report.get("resources", []),
        heights=report.get("heights", []),
        has_vertex_normals=report.get("hasVertexNormals", False),
        has_metadata=report.get("hasMetadata", False),
        screenshot=base64.b64decode(screenshot.split(",", 1)[1]) if screenshot else b"",
    )
