"""The view: a viser server, its panels, and the loop that draws the latest :class:`Frame` of a source
at a fixed rate. The source (bus, log, in-process stream) and the drawing functions never meet except
here, one frame at a time."""
from __future__ import annotations

import sys
import threading
import time
import warnings

import numpy as np

from . import draw
from .geometry import RobotGeometry
from .sources import Frame, LogSource, StreamSource

#: Where the DENSO base is drawn until TARGET_POSE and DENSO_STATE say otherwise: the simulated
#: DENSO's default base (psvf-hal, hal/src/sim_devices.cpp), 1.2 m in front of the WAM, facing it.
DENSO_DEFAULT_BASE = (np.array([1.2, 0.0, 0.0]), np.array([0.0, 0.0, 1.0, 0.0]))

#: The camera a browser starts with: position and look-at point (world, m), vertical field of view (rad).
CAMERA_POSITION = (0.75, -1.25, 0.75)
CAMERA_LOOK_AT = (0.6, 0.05, 0.2)
CAMERA_FOV = 75.0 * np.pi / 180.0

PUBLIC_HOST_WARNING = ("psvf view: warning: listening on {host}: anyone who can reach this machine on port "
                       "{port} can watch the robots")


class View:
    """A browser view of the robots, the targets, δ*, φ and v.

    \\param source   a StreamSource (in-process or, as LcmSource, the bus) or a LogSource (replay)
    \\param host     address to listen on (default 127.0.0.1: this machine only)
    \\param port     first port tried; viser takes the next free one if it is busy (see :attr:`port`)
    \\param rate_hz  drawing rate, Hz
    \\param timeout  trial timeout shown as "time left", s (None: elapsed time instead)
    """

    def __init__(self, source, host: str = "127.0.0.1", port: int = 8080, rate_hz: float = 40.0,
                 timeout: float | None = None, log=sys.stderr):
        import viser
        if not rate_hz > 0:
            raise ValueError(f"rate_hz must be > 0, got {rate_hz}")
        if not 0 < int(port) < 65536:
            raise ValueError(f"port must be in 1..65535, got {port}")
        if host not in ("127.0.0.1", "localhost", "::1") and log is not None:
            print(PUBLIC_HOST_WARNING.format(host=host, port=port), file=log, flush=True)
        self.source = source
        self.rate_hz = float(rate_hz)
        self.timeout = timeout
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self.server = viser.ViserServer(host=host, port=int(port), label="psvf view", verbose=False)
        self.server.scene.set_up_direction("+z")
        self.server.initial_camera.position = CAMERA_POSITION
        self.server.initial_camera.look_at = CAMERA_LOOK_AT
        self.server.initial_camera.fov = CAMERA_FOV
        self.server.scene.add_grid("/floor", width=3.0, height=2.0, cell_size=0.1, position=(0.6, 0.0, -0.35))
        self.canvas = draw.Canvas(self.server)
        self.wam = RobotGeometry("wam")
        self.denso = RobotGeometry("denso")
        gui = self.server.gui
        self.banner = gui.add_markdown("", visible=False)
        self._player = None
        if isinstance(source, LogSource):     # the controls first: the panels below change height
            self._add_player(source)
        self.trial_panel = gui.add_markdown("")
        self.intent_panel: dict = {}     # made when the first intent_t arrives
        with gui.add_folder("bus"):
            self.rates_panel = gui.add_markdown("")
        self.updates = 0            # frames drawn that changed something
        self._update_times: list[float] = []
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    # -- replay controls ------------------------------------------------------------------------
    def _add_player(self, src: LogSource) -> None:
        gui = self.server.gui
        with gui.add_folder("replay"):
            self._play = gui.add_button("pause")
            self._speed = gui.add_slider("speed", min=0.1, max=4.0, step=0.1, initial_value=float(src.speed))
            self._slider = gui.add_slider("time [s]", min=0.0, max=max(src.duration, 1e-3), step=0.01,
                                          initial_value=0.0)

        @self._play.on_click
        def _(_):
            src.set_playing(not src.playing)

        @self._speed.on_update
        def _(event):
            if event.client is not None:
                src.set_speed(float(self._speed.value))

        @self._slider.on_update
        def _(event):
            if event.client is not None:        # moved in a browser, not by the drawing loop
                src.seek(float(self._slider.value))

        self._player = src

    # -- drawing --------------------------------------------------------------------------------
    @property
    def port(self) -> int:
        return self.server.get_port()

    @property
    def url(self) -> str:
        return f"http://{self.server.get_host()}:{self.port}"

    def publish(self, channel: str, msg) -> None:
        """Shows a decoded message (in-process streaming; the source must be a StreamSource)."""
        self.source.publish(channel, msg)

    def draw(self, frame: Frame) -> None:
        """Draws one frame: every drawing function gets the decoded messages it needs."""
        m = frame.messages
        c = self.canvas
        with self.server.atomic():
            if "WAM_STATE" in m:
                draw.draw_wam(c, self.wam, m["WAM_STATE"])
            if "DENSO_STATE" in m:
                base = draw.positioner_base(self.denso, m["DENSO_STATE"], m.get("TARGET_POSE"), DENSO_DEFAULT_BASE)
                draw.draw_positioner(c, self.denso, m["DENSO_STATE"], base)
            palm = m.get("WAM_PALM")
            if palm is not None:
                draw.draw_palm(c, palm)
            if "PSVF_TARGET_SET" in m:
                draw.draw_targets(c, m["PSVF_TARGET_SET"])
                draw.draw_goals(c, m["PSVF_TARGET_SET"])
            if "PSVF_INTENT" in m:
                draw.draw_intent(c, self.intent_panel, m["PSVF_INTENT"])
            if palm is not None and "PSVF_FIXTURE" in m:
                draw.draw_fixture(c, m["PSVF_FIXTURE"], palm.position)
            if palm is not None and "PSVF_TWIST" in m:
                draw.draw_commands(c, m["PSVF_TWIST"], palm.position)
            now_utime = max((getattr(x, "utime", 0) for x in m.values()), default=None)
            draw.draw_trial(c, self.trial_panel, m.get("PSVF_TRIAL"), m.get("PSVF_TARGET_SET"), m.get("PSVF_TWIST"),
                            now_utime, self.timeout)
            draw.draw_rates(c, self.rates_panel, frame.rates, self.update_rate())
            draw.draw_banner(c, self.banner, frame.silence, frame.stale)
            if self._player is not None:
                self._slider.value = round(frame.time, 2)
                label = "pause" if self._player.playing else "play"
                if self._play.label != label:
                    self._play.label = label

    def update_rate(self) -> float:
        """Frames drawn per second over the last second."""
        now = time.monotonic()
        self._update_times = [t for t in self._update_times if now - t <= 1.0]
        return float(len(self._update_times))

    def step(self) -> Frame:
        frame = self.source.frame()
        self.draw(frame)
        self.updates += 1
        self._update_times.append(time.monotonic())
        return frame

    def run(self, duration: float = 0.0) -> None:
        """Draws at rate_hz until :meth:`stop` (or for ``duration`` s when > 0)."""
        period = 1.0 / self.rate_hz
        t_end = time.monotonic() + duration if duration > 0 else float("inf")
        next_t = time.monotonic()
        while not self._stop.is_set() and time.monotonic() < t_end:
            self.step()
            next_t += period
            delay = next_t - time.monotonic()
            if delay < -period:        # fell behind (a slow frame): do not try to catch up
                next_t = time.monotonic()
            self._stop.wait(max(0.0, delay))

    def start(self) -> "View":
        """Runs the drawing loop in a background thread (in-process streaming)."""
        self._thread = threading.Thread(target=self.run, name="psvf-view", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        close = getattr(self.source, "close", None)
        if close is not None:
            close()
        self.server.stop()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


def stream_view(host: str = "127.0.0.1", port: int = 8080, timeout: float | None = None, log=sys.stderr) -> View:
    """A running view fed in-process: call ``view.publish(channel, msg)`` with psvf_lcm messages."""
    return View(StreamSource(), host=host, port=port, timeout=timeout, log=log).start()
