"""psvf view in a real browser: Debian's Chromium, headless, driven by Playwright (no browser download).

A log of a short in-process run is replayed by ``psvf view --log``; the page must receive the robot,
target, δ*, φ and v nodes, show the palm where the camera model puts it, and move it between two replay
times set with the time slider. A live view on a private LCM bus goes grey with a "no data" banner when
the bus goes silent, and comes back when messages return.
"""
from __future__ import annotations

import re
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from PIL import Image

from psvf.runtime.messages import read_log
from psvf.view import LcmSource, View
from psvf.view import browser as B
from psvf.view.stream import record_experiment_log

W, H = 800, 500
NODES = ["/wam/base_link", "/wam/upper_arm_link", "/wam/bhand", "/wam/palm", "/denso/target", "/palm",
         "/targets/points", "/fixture/delta_star", "/commands/phi", "/commands/v"]


@pytest.fixture(scope="module")
def chromium():
    with B.browser(W, H) as b:
        yield b


def _page(chromium):
    page = chromium.new_page(viewport={"width": W, "height": H})
    page.set_default_timeout(90_000)     # only an overloaded machine takes this long (software WebGL)
    return page


@pytest.fixture(scope="module")
def run_log(tmp_path_factory):
    path = tmp_path_factory.mktemp("view") / "run.lcm"
    assert record_experiment_log(path, trials=2, seed=7) > 100
    return path


def _palm_track(log) -> tuple[np.ndarray, np.ndarray]:
    """Times (s from the log's start) and positions of the palm, read from the log independently of the view."""
    events = list(read_log(log))
    t0 = min(e.timestamp for e in events)
    palm = [e for e in events if e.channel == "WAM_PALM"]
    return (np.array([(e.timestamp - t0) * 1e-6 for e in palm]),
            np.array([e.msg.position for e in palm], float))


def _two_times(log) -> tuple[float, float]:
    """Two replay times of the first trial with the palm far apart on the screen."""
    t, p = _palm_track(log)
    first = t < t[np.argmax(np.diff(t) > 0.2)] if np.any(np.diff(t) > 0.2) else np.ones(len(t), bool)
    xy = B.project(p[first], W, H)
    j = int(np.argmax(np.linalg.norm(xy - xy[0], axis=1)))
    return round(float(t[0]) + 0.01, 2), round(float(t[first][j]), 2)


def _palm_at(log, t: float) -> np.ndarray:
    ts, p = _palm_track(log)
    return p[np.searchsorted(ts, t + 1e-9) - 1]


def _seek(page, t: float) -> None:
    """Types t into the time slider's number box, as a user would, until the slider shows it."""
    for _ in range(5):
        _type_time(page, t)
        try:
            B.wait_for(lambda: abs(_thumb_value(page) - t) < 0.02, 15, f"the replay at {t} s")
            return
        except TimeoutError:
            continue
    raise TimeoutError(f"the time slider did not go to {t} s")


def _pause(page) -> None:
    """Clicks "pause" until the button says "play" (a click during a re-render can be lost)."""
    play, pause = page.get_by_role("button", name="play"), page.get_by_role("button", name="pause")
    for _ in range(5):
        if play.count():
            return
        if pause.count():
            pause.dispatch_event("click", timeout=60_000)
        try:
            B.wait_for(lambda: play.count() > 0, 15, "the play button")
        except TimeoutError:
            continue
    if not play.count():
        raise TimeoutError("the replay did not pause")


def _type_time(page, t: float) -> None:
    box = page.locator("xpath=//label[text()='time [s]']/ancestor::div[contains(@class,'mantine-Flex-root')][1]"
                       "//input[contains(@class,'NumberInput-input')]")
    box.fill(f"{t:.2f}", force=True)     # force: the busy software renderer delays the actionability checks
    box.evaluate("e => e.blur()")        # the slider's number box commits on blur


def _thumb_value(page) -> float:
    thumb = page.locator("xpath=//label[text()='time [s]']/ancestor::div[contains(@class,'mantine-Flex-root')][1]"
                         "//*[@role='slider']")
    return float(thumb.get_attribute("aria-valuenow"))


def _region(img: np.ndarray, xy, r: int = 15) -> np.ndarray:
    x, y = int(round(xy[0])), int(round(xy[1]))
    return img[max(0, y - r):y + r, max(0, x - r):x + r].astype(float)


def test_replay_shows_the_scene_and_the_palm_moves(chromium, run_log, tmp_path):
    port = B.free_port()
    proc = subprocess.Popen([sys.executable, "-m", "psvf.cli", "view", "--log", str(run_log), "--port", str(port),
                             "--loop"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        url = None
        for line in proc.stdout:
            m = re.search(r"replaying .* at (http://127\.0\.0\.1:\d+)", line)
            if m:
                url = m.group(1)
                break
        assert url is not None, "psvf view did not say where it serves"
        threading.Thread(target=proc.stdout.read, daemon=True).start()    # keep the pipe drained
        page = _page(chromium)
        watch = B.SceneWatch(page)
        B.open_view(page, url, timeout=90)
        B.wait_for(lambda: watch.has(*NODES), 90, "the robot, target, delta* and phi/v nodes")
        # the replay plays: the slider follows the playhead
        v0 = _thumb_value(page)
        B.wait_for(lambda: _thumb_value(page) != v0, 30, "the time slider to move while playing")
        _pause(page)
        shots = {}
        t_a, t_b = _two_times(run_log)
        for t in (t_a, t_b):
            _seek(page, t)
            page.wait_for_timeout(1200)
            B.dismiss_notifications(page)
            path = tmp_path / f"replay_{t}.png"
            page.screenshot(path=str(path))
            shots[t] = np.asarray(Image.open(path).convert("RGB"))
        page.close()
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    p_a, p_b = _palm_at(run_log, t_a), _palm_at(run_log, t_b)
    assert np.linalg.norm(p_a - p_b) > 0.05, "the logged palm must move between the two times"
    xy_a, xy_b = B.project(np.stack([p_a, p_b]), W, H)
    assert np.linalg.norm(xy_a - xy_b) > 25
    a, b = shots[t_a], shots[t_b]
    # the palm is drawn where it is: the palm regions change between the two times ...
    for xy in (xy_a, xy_b):
        diff = np.abs(_region(a, xy) - _region(b, xy)).sum(axis=2)
        assert (diff > 60).mean() > 0.15, f"palm region at {xy} did not change"
    # ... while a region of floor far from both arms and the panel does not
    floor = np.abs(_region(a, (100, H - 60)) - _region(b, (100, H - 60))).sum(axis=2)
    assert (floor > 60).mean() < 0.01
    # and the scene is not blank: the robot occupies the palm region
    assert (_region(b, xy_b).std(axis=(0, 1)) > 10).any()


def _wam_blue(img: np.ndarray) -> int:
    """Pixels of the WAM's blue-grey (blue well above red); grey has none."""
    r, b = img[..., 0].astype(int), img[..., 2].astype(int)
    return int(((b - r) > 30).sum())


def test_live_view_goes_grey_with_a_banner_when_the_bus_is_silent(chromium, tmp_path):
    import lcm
    import psvf_lcm
    from psvf.runtime import ports
    url = ports.private_url()
    lc = lcm.LCM(url)
    view = View(LcmSource(url), port=B.free_port(), log=None).start()
    publishing = threading.Event()
    publishing.set()
    stop = threading.Event()

    def publish():
        from psvf import robots
        wam = robots.load("wam")
        k = 0
        while not stop.is_set():
            if publishing.is_set():
                q = robots.WAM_READY + 0.2 * np.sin(0.05 * k)
                js = psvf_lcm.joint_state_t()
                js.utime, js.seq, js.num_joints = int(time.time() * 1e6), k, 7
                js.position, js.velocity, js.effort = q.tolist(), [0.0] * 7, [0.0] * 7
                lc.publish("WAM_STATE", js.encode())
                T = wam.fk(q)
                palm = psvf_lcm.pose_t()
                palm.utime, palm.seq = js.utime, k
                palm.position, palm.orientation = T[:3, 3].tolist(), robots.pq_from_pose(T)[1].tolist()
                lc.publish("WAM_PALM", palm.encode())
                k += 1
            time.sleep(0.02)

    th = threading.Thread(target=publish, daemon=True)
    th.start()
    try:
        page = _page(chromium)
        watch = B.SceneWatch(page)
        B.open_view(page, view.url, timeout=90)
        B.wait_for(lambda: watch.has("/wam/palm", "/palm"), 90, "the live WAM")
        banner = page.get_by_text("no data")
        page.get_by_text("WAM_STATE").first.wait_for(timeout=60_000)     # the message rates
        B.dismiss_notifications(page)
        live = None
        for _ in range(3):       # a publisher starved for 0.5 s by an overloaded machine is a real silence
            banner.wait_for(state="hidden", timeout=60_000)
            page.wait_for_timeout(800)
            page.screenshot(path=str(tmp_path / "live.png"))
            live = np.asarray(Image.open(tmp_path / "live.png").convert("RGB"))
            if _wam_blue(live) > 2000 and not banner.is_visible():
                break
        publishing.clear()                                                # the bus goes silent
        banner.wait_for(state="visible", timeout=60_000)
        page.wait_for_timeout(800)
        page.screenshot(path=str(tmp_path / "grey.png"))
        grey = np.asarray(Image.open(tmp_path / "grey.png").convert("RGB"))
        assert _wam_blue(live) > 2000
        assert _wam_blue(grey) < 0.1 * _wam_blue(live)
        publishing.set()                                                  # and comes back
        banner.wait_for(state="hidden", timeout=60_000)
        page.close()
    finally:
        stop.set()
        th.join(timeout=2)
        view.stop()
