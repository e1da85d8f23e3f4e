"""Drives the view in a real browser: Debian's Chromium (``/usr/bin/chromium``, apt) headless through
Playwright, with no browser download. Used by the browser tests, the benchmark and the screenshot command:

    .venv/bin/python -m psvf.view.browser docs/img/view.png      # the README / docs/view.md picture

:class:`SceneWatch` decodes the viser messages the page receives over its websocket, so a caller can tell
which scene nodes the browser has been sent and how often it gets updates.
"""
from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import sys
import threading
import time
from pathlib import Path

CHROMIUM_CANDIDATES = ("/usr/lib/chromium/chromium", "/usr/bin/chromium", "/usr/bin/chromium-browser")
CHROMIUM_ARGS = ["--no-sandbox", "--use-gl=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist"]


def chromium_path() -> str:
    """The system Chromium ($PSVF_CHROMIUM, else Debian's); FileNotFoundError naming the apt package."""
    env = os.environ.get("PSVF_CHROMIUM")
    for c in ([env] if env else []) + list(CHROMIUM_CANDIDATES):
        if c and Path(c).is_file() and os.access(c, os.X_OK):
            return c
    found = shutil.which("chromium")
    if found:
        return found
    raise FileNotFoundError("no Chromium: install Debian's chromium (apt-get install chromium) or set PSVF_CHROMIUM")


@contextlib.contextmanager
def browser(width: int = 1280, height: int = 800):
    """A headless Chromium page context: yields a Playwright ``Browser`` (pages from ``new_page``)."""
    from playwright.sync_api import sync_playwright
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=chromium_path(), headless=True, args=CHROMIUM_ARGS)
        try:
            yield b
        finally:
            for ctx in b.contexts:          # a page still rendering makes closing the browser slow
                for page in ctx.pages:
                    with contextlib.suppress(Exception):
                        page.close()
            b.close()


def project(points, width: int, height: int):
    """Pixel coordinates (N, 2) of world points (N, 3) in the view's initial camera (a pinhole with the
    scene's +z up, as three.js's PerspectiveCamera renders it)."""
    import numpy as np

    from psvf.view.app import CAMERA_FOV, CAMERA_LOOK_AT, CAMERA_POSITION
    c, look = np.asarray(CAMERA_POSITION, float), np.asarray(CAMERA_LOOK_AT, float)
    f = (look - c) / np.linalg.norm(look - c)
    r = np.cross(f, [0.0, 0.0, 1.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    d = np.atleast_2d(np.asarray(points, float)) - c
    t = np.tan(CAMERA_FOV / 2)
    x = (d @ r) / ((d @ f) * t * width / height)
    y = (d @ u) / ((d @ f) * t)
    return np.stack([(x + 1) / 2 * width, (1 - y) / 2 * height], axis=1)


def decode_frame(payload: bytes) -> list[dict]:
    """The viser messages of one websocket frame (8-byte sizes, zstd-compressed msgpack, raw buffers)."""
    import msgspec
    import zstandard
    if not isinstance(payload, (bytes, bytearray)) or len(payload) < 16:
        return []
    n_inner = int.from_bytes(payload[:8], "little")
    n_comp = int.from_bytes(payload[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(bytes(payload[16:16 + n_comp]), max_output_size=n_inner)
    return list(msgspec.msgpack.decode(inner).get("messages", ()))


class SceneWatch:
    """Records what a page receives from the view: scene node names and the times of update frames."""

    def __init__(self, page):
        self.nodes: set[str] = set()
        self.frame_times: list[float] = []
        self._lock = threading.Lock()
        page.on("websocket", self._on_ws)

    def _on_ws(self, ws) -> None:
        ws.on("framereceived", self._on_frame)

    def _on_frame(self, payload) -> None:
        try:
            msgs = decode_frame(payload)
        except Exception:
            return
        now = time.monotonic()
        with self._lock:
            touched = False
            for m in msgs:
                name = m.get("name")
                if isinstance(name, str) and name.startswith("/"):
                    self.nodes.add(name)
                    touched = True
            if touched:
                self.frame_times.append(now)

    def has(self, *names: str) -> bool:
        with self._lock:
            return all(n in self.nodes for n in names)

    def update_rate(self, window: float) -> float:
        """Frames with scene updates per second over the last ``window`` s."""
        now = time.monotonic()
        with self._lock:
            return sum(1 for t in self.frame_times if now - t <= window) / window


def open_view(page, url: str, timeout: float = 20.0) -> None:
    """Loads the view and waits until the three.js canvas is on the page and the banner of software
    rendering (if any) is dismissed."""
    page.goto(url, wait_until="domcontentloaded", timeout=timeout * 1000)
    page.wait_for_selector("canvas", timeout=timeout * 1000)
    dismiss_notifications(page)


def dismiss_notifications(page) -> None:
    """Closes the client's notices (e.g. "software WebGL rendering") so screenshots show the scene."""
    for close in page.locator("button.mantine-Notification-closeButton").all():
        with contextlib.suppress(Exception):
            close.dispatch_event("click", timeout=2000)


def wait_for(cond, timeout: float, what: str, poll: float = 0.05) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return
        time.sleep(poll)
    raise TimeoutError(f"timed out after {timeout:.0f} s waiting for {what}")


def screenshot_of_log(log: str, out: str, at: float | None = None, width: int = 1280, height: int = 800) -> Path:
    """Serves ``log`` in a view, paused at ``at`` s (default: two thirds in), and saves a screenshot."""
    from psvf.view import LogSource, View
    src = LogSource(log)
    src.set_playing(False)
    src.seek(at if at is not None else 2.0 * src.duration / 3.0)
    with View(src, port=free_port(), log=None) as view:
        view.start()
        with browser(width, height) as b:
            page = b.new_page(viewport={"width": width, "height": height})
            watch = SceneWatch(page)
            open_view(page, f"http://127.0.0.1:{view.port}")
            wait_for(lambda: watch.has("/wam/palm", "/commands/v"), 20, "the scene")
            dismiss_notifications(page)
            page.wait_for_timeout(1500)          # the renderer settles, the notice fades out
            page.screenshot(path=out, timeout=90_000)
    return Path(out)


def free_port(low: int = 20000, high: int = 32767) -> int:
    """A port below the ephemeral range that is free now (the view retries upward if it is taken)."""
    import random
    import socket
    for _ in range(100):
        p = random.randint(low, high)
        with socket.socket() as s:
            try:
                s.bind(("127.0.0.1", p))
                return p
            except OSError:
                continue
    raise RuntimeError(f"no free port in {low}..{high}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Writes the view's screenshot of a short in-process run.")
    ap.add_argument("out", help="PNG to write (docs/img/view.png)")
    ap.add_argument("--log", default=None, help="LCM log to show (default: a 2-trial in-process run)")
    ap.add_argument("--at", type=float, default=None, help="replay time, s")
    args = ap.parse_args(argv)
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        log = args.log
        if log is None:
            from psvf.view.stream import record_experiment_log
            log = os.path.join(tmp, "run.lcm")
            record_experiment_log(log, trials=2)
        print(screenshot_of_log(log, args.out, args.at))
    return 0


if __name__ == "__main__":
    sys.exit(main())
