"""``wear-reducer view`` as a person sees it: the served recording in a real (headless) browser.

A small .rrd is made from the committed format-3 fixture (``rerun_sink.mcap_to_rrd``), served
with :func:`wear_reducer.viewing.view.serve_rrd` on loopback, and opened in Debian's chromium driven by
Playwright (no browser download: ``executable_path``) with software WebGL (SwiftShader) and
``&renderer=webgl``.  The page is screenshot every 2 s until every view of the twin's
blueprint shows data in two screenshots in a row, or the deadline (150 s) passes.

How a view's rectangle is found: the viewer draws everything into one ``<canvas>`` (egui), so
the DOM has no panels.  The rectangles are derived from the blueprint itself
(:func:`blueprint_rects` walks ``rerun_sink.blueprint()``: each Horizontal / Vertical splits its
rectangle by its shares, equal when none are given) inside the viewport area of the page,
which is the window less Rerun's top bar and the collapsed time panel (fixed heights of
rerun-sdk 0.41's web viewer, :data:`TOP_BAR_PX`, :data:`TIME_PANEL_PX`).  Of each rectangle,
the view's title bar (:data:`TITLE_PX`) and a margin are left out.

How "shows data" is decided: in a view's rectangle the background is its most frequent colour;
a pixel differs when one of its channels is more than :data:`DIFF_LEVEL` from it (grid lines,
lighter than that, do not count).  Every view must have at least 2 % of its pixels differing,
except the Poincare map, whose sparse cloud of the short fixture reaches about 1.7 %: it must
have 1 % (a view that is still empty or loading has 0.2 to 0.5 %).
The screenshot and the fractions are written to logs/test_view/ (git-ignored).

Skipped with the reason when chromium or Playwright is absent (scripts/setup.sh installs both
where it can).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FIXTURE = ROOT / "tests" / "fixtures" / "recordings" / "format3"
ARTIFACTS = Path(os.environ.get("WEAR_REDUCER_VIEW_ARTIFACTS", ROOT / "logs" / "test_view"))
PLAYWRIGHT_VERSION = "1.65.2"  # pinned: pyproject.toml extra "browser", installed by scripts/setup.sh
CHROMIUM_FLAGS = ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist"]
WINDOW = (1024, 700)  # [px] browser viewport (a laptop browser window), device scale 1
TOP_BAR_PX = 35  # [px] Rerun 0.41's top bar
TIME_PANEL_PX = 32  # [px] its collapsed time panel at the bottom
TITLE_PX = 28  # [px] a view's title bar
MARGIN_PX = 4  # [px] left out inside each view (borders)
DIFF_LEVEL = 24  # [0..255] a channel further than this from the background: the pixel differs (grid lines: < 16)
MIN_FRACTION = 0.02  # of a view's pixels that must differ
# The fixture's Poincare map is 418 points of 1.5 px radius in a thin column (about 1.7 % of its view at this
# window, 1.0 % at 1600 x 1000); a view still loading differs by 0.2 to 0.5 %.  Its floor is therefore lower.
MIN_FRACTION_OF = {"Poincare map (x_sp um, v_sp mm/s)": 0.01}
DEADLINE_S = 150.0  # from opening the page until every view shows data (the other test worker shares the CPUs)
# a screenshot of the WebGL viewer is software rendering (SwiftShader): under a loaded machine
# (the other test worker) one took over 30 s, Playwright's default
SCREENSHOT_TIMEOUT_MS = 120_000


def _chromium() -> str | None:
    for name in (os.environ.get("CHROMIUM"), "chromium", "chromium-browser"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def _need_browser() -> tuple[str, object]:
    exe = _chromium()
    if exe is None:
        pytest.skip("chromium is not installed (apt-get install chromium; scripts/setup.sh does it as root)")
    try:
        from playwright import sync_api
    except ImportError:
        pytest.skip(f"playwright is not installed (pip install playwright=={PLAYWRIGHT_VERSION}; scripts/setup.sh does it)")
    return exe, sync_api


def blueprint_rects(container: object, box: tuple[float, float, float, float]) -> list[tuple[str, tuple[float, ...]]]:
    """(view name, (x0, y0, x1, y1)) of every view of a blueprint container laid out in ``box``."""
    contents = getattr(container, "contents", None)
    kind = type(container).__name__
    if contents is None or kind not in ("Horizontal", "Vertical"):
        return [(str(getattr(container, "name", kind)), box)]
    shares = list((container.column_shares if kind == "Horizontal" else container.row_shares) or [1.0] * len(contents))
    total = float(sum(shares))
    x0, y0, x1, y1 = box
    out: list[tuple[str, tuple[float, ...]]] = []
    at = 0.0
    for item, share in zip(contents, shares):
        a, b = at / total, (at + share) / total
        at += share
        sub = (x0 + a * (x1 - x0), y0, x0 + b * (x1 - x0), y1) if kind == "Horizontal" else \
              (x0, y0 + a * (y1 - y0), x1, y0 + b * (y1 - y0))
        out += blueprint_rects(item, sub)
    return out


def view_rects() -> list[tuple[str, tuple[int, int, int, int]]]:
    """Pixel rectangles of the plot areas of the twin blueprint's views in the screenshot."""
    from wear_reducer.viewing.logger import blueprint

    w, h = WINDOW
    rects = blueprint_rects(blueprint().root_container, (0.0, TOP_BAR_PX, float(w), float(h - TIME_PANEL_PX)))
    return [(name, (round(x0) + MARGIN_PX, round(y0) + TITLE_PX, round(x1) - MARGIN_PX, round(y1) - MARGIN_PX))
            for name, (x0, y0, x1, y1) in rects]


def differing_fractions(png: bytes, rects: list[tuple[str, tuple[int, int, int, int]]]) -> dict[str, float]:
    """Per view: the share of its pixels that differ from its most frequent colour by more than DIFF_LEVEL."""
    import io

    import numpy as np
    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(np.int16)
    out = {}
    for name, (x0, y0, x1, y1) in rects:
        region = img[y0:y1, x0:x1].reshape(-1, 3)
        colours, counts = np.unique(region, axis=0, return_counts=True)
        background = colours[np.argmax(counts)]
        out[name] = float(np.mean(np.abs(region - background).max(axis=1) > DIFF_LEVEL))
    return out


def _short(fractions: dict[str, float]) -> dict[str, float]:
    """The views whose differing fraction is below their floor."""
    return {k: round(v, 4) for k, v in fractions.items() if v < MIN_FRACTION_OF.get(k, MIN_FRACTION)}


@pytest.fixture(scope="module")
def small_rrd(tmp_path_factory):
    from wear_reducer.viewing.logger import mcap_to_rrd

    out = tmp_path_factory.mktemp("view") / "twin.rrd"
    conv = mcap_to_rrd(FIXTURE / "mcap_0.mcap", out)
    assert conv["complete"], conv["notes"]
    return out


def test_playwright_pin():
    import importlib.metadata
    tomllib = pytest.importorskip("tomllib")

    extra = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]["browser"]
    assert extra == [f"playwright=={PLAYWRIGHT_VERSION}"]
    try:
        installed = importlib.metadata.version("playwright")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("playwright is not installed")
    assert installed == PLAYWRIGHT_VERSION


def test_blueprint_layout_covers_the_viewport():
    rects = view_rects()
    assert len(rects) == 10  # the views of rerun_sink.blueprint()
    area = sum((x1 - x0 + 2 * MARGIN_PX) * (y1 - y0 + TITLE_PX + MARGIN_PX) for _, (x0, y0, x1, y1) in rects)
    assert abs(area - WINDOW[0] * (WINDOW[1] - TOP_BAR_PX - TIME_PANEL_PX)) < 40 * WINDOW[0]


def test_served_recording_shows_data_in_every_view(small_rrd):
    exe, sync_api = _need_browser()
    from wear_reducer.viewing.view import serve_rrd, viewer_url

    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    rects = view_rects()
    t0 = time.monotonic()
    timings: dict[str, float] = {}
    fractions: dict[str, float] = {}
    with serve_rrd(small_rrd, web_port=0, grpc_port=0) as server, sync_api.sync_playwright() as p:  # type: ignore[attr-defined]
        browser = p.chromium.launch(executable_path=exe, args=CHROMIUM_FLAGS)
        try:
            page = browser.new_page(viewport={"width": WINDOW[0], "height": WINDOW[1]})
            # everything the page asks for off loopback (the viewer's analytics, fonts) is refused
            page.route("**/*", lambda route: route.continue_() if route.request.url.startswith(
                ("http://127.0.0.1", "data:", "blob:")) else route.abort())
            url = viewer_url(server.web_port, server.grpc_port, extra="renderer=webgl")
            page.goto(url, wait_until="commit", timeout=30_000)
            timings["page"] = time.monotonic() - t0
            png, passed = b"", 0
            while passed < 2:  # two screenshots in a row: the plots have settled
                time.sleep(2.0)
                png = page.screenshot(timeout=SCREENSHOT_TIMEOUT_MS)
                fractions = differing_fractions(png, rects)
                passed = 0 if _short(fractions) else passed + 1
                if passed == 1:
                    timings["data_in_every_view"] = time.monotonic() - t0
                if time.monotonic() - t0 > DEADLINE_S:
                    break
            timings["done"] = time.monotonic() - t0
        finally:
            browser.close()
    (ARTIFACTS / "viewer.png").write_bytes(png)
    (ARTIFACTS / "fractions.json").write_text(json.dumps({"url": url, "fractions": fractions, "timings_s": timings,
                                                         "rects": dict(rects)}, indent=1))
    print(f"view: {json.dumps({k: round(v, 4) for k, v in fractions.items()})}; timings [s] {timings}")
    empty = _short(fractions)
    assert not empty, (f"views without data after {timings['done']:.0f} s (fraction of pixels "
                       f"differing from the background; screenshot {ARTIFACTS / 'viewer.png'}): {empty}")


def test_view_command_prints_the_url_and_stops_cleanly_on_sigint(ros_env, small_rrd):
    import urllib.request

    proc = subprocess.Popen([sys.executable, "-m", "wear_reducer.viewing.view", str(FIXTURE / "mcap_0.mcap"), "--port", "0",
                             "--grpc-port", "0"], env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        lines = []
        assert proc.stdout is not None
        for line in proc.stdout:
            lines.append(line)
            if line.startswith("open: ") or len(lines) > 20:
                break
        url = lines[-1].split()[-1]
        assert url.startswith("http://127.0.0.1:") and "?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A" in url, lines
        assert "converted from" in lines[0], lines
        with urllib.request.urlopen(url, timeout=10) as r:
            assert b"Rerun" in r.read()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert "stopped" in out and "Traceback" not in err


@pytest.mark.parametrize("what", ["missing", "text", "empty_dir"])
def test_view_rejects_a_bad_run_naming_the_argument(tmp_path, capsys, what):
    from sim_core.cli import main

    run = {"missing": tmp_path / "nope", "text": tmp_path / "notes.txt", "empty_dir": tmp_path}[what]
    if what == "text":
        run.write_text("not a recording")
    assert main(["view", str(run)]) == 2  # through the wear_reducer.commands plugin
    err = capsys.readouterr().err
    assert f"wear-reducer view: error: RUN = {str(run)!r}" in err and "Traceback" not in err
