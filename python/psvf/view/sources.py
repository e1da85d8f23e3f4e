"""Where the view's messages come from: the LCM bus (live), an LCM log (replay), or a process that
publishes its own decoded messages (in-process streaming). Each source hands the drawing a
:class:`Frame`: the latest decoded message per channel at the moment shown, message rates and how long
the bus has been silent. Nothing here draws."""
from __future__ import annotations

import bisect
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

from psvf.runtime import messages

#: Seconds without any message after which the view shows "no data".
SILENCE_S = 0.5
#: Window over which message rates are measured, s.
RATE_WINDOW_S = 1.0


@dataclass
class Frame:
    """What the view shows at one moment."""

    messages: dict[str, object] = field(default_factory=dict)  # channel -> latest decoded message
    rates: dict[str, float] = field(default_factory=dict)       # channel -> messages per second
    silence: float = float("inf")                               # s since the last message on any channel
    time: float = 0.0                                           # s: replay position, or since the view started

    @property
    def stale(self) -> bool:
        return self.silence >= SILENCE_S


class StreamSource:
    """Latest message per channel, fed by :meth:`publish` (decoded messages) or :meth:`publish_raw`
    (encoded LCM payloads, decoded only when a frame is drawn). Thread-safe."""

    def __init__(self, clock=time.monotonic):
        self._clock = clock
        self._lock = threading.Lock()
        self._raw: dict[str, bytes] = {}
        self._decoded: dict[str, object] = {}
        self._arrivals: dict[str, deque] = {}
        self._last = None
        self._t0 = clock()

    def publish(self, channel: str, msg) -> None:
        """A decoded psvf_lcm message on ``channel`` (in-process streaming)."""
        with self._lock:
            self._decoded[channel] = msg
            self._raw.pop(channel, None)
            self._arrive(channel)

    def publish_raw(self, channel: str, data: bytes) -> None:
        """An encoded message as it came off the bus."""
        with self._lock:
            self._raw[channel] = data
            self._arrive(channel)

    def _arrive(self, channel: str) -> None:
        now = self._clock()
        q = self._arrivals.setdefault(channel, deque())
        q.append(now)
        while q and now - q[0] > RATE_WINDOW_S:
            q.popleft()
        self._last = now

    def frame(self) -> Frame:
        now = self._clock()
        with self._lock:
            raw, self._raw = self._raw, {}
            for ch, data in raw.items():
                try:
                    self._decoded[ch] = messages.decode(data)
                except ValueError:
                    pass  # not a psvf message: counted in the rates, not drawn
            rates = {}
            for ch, q in self._arrivals.items():
                while q and now - q[0] > RATE_WINDOW_S:
                    q.popleft()
                rates[ch] = len(q) / RATE_WINDOW_S
            last = self._last
            msgs = dict(self._decoded)
        return Frame(msgs, rates, float("inf") if last is None else now - last, now - self._t0)


class LcmSource(StreamSource):
    """Subscribes to every channel of an LCM URL in a background thread (the bus is only read)."""

    def __init__(self, url: str):
        import lcm
        super().__init__()
        self.url = url
        self._lc = lcm.LCM(url)
        self._sub = self._lc.subscribe(".*", self.publish_raw)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="psvf-view-lcm", daemon=True)
        self._thread.start()

    def _loop(self) -> None:
        while not self._stop.is_set():
            self._lc.handle_timeout(50)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=1.0)
        self._lc.unsubscribe(self._sub)


class LogSource:
    """An LCM log (lcm-logger format) read into memory, played back on a playhead.

    The playhead moves at ``speed`` times real time while playing; :meth:`seek` jumps anywhere. The frame
    at playhead t holds, per channel, the last message logged at or before t; rates count the messages
    of the second before t; silence is the time since the last message before t, as it was on the bus.
    """

    def __init__(self, path: str | Path, speed: float = 1.0, loop: bool = False, clock=time.monotonic):
        import lcm
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"log: no such file {str(path)!r}")
        if not speed > 0:
            raise ValueError(f"speed must be > 0, got {speed}")
        per: dict[str, tuple[list[int], list[bytes]]] = {}
        try:
            log = lcm.EventLog(str(path), "r")
        except Exception as e:
            raise ValueError(f"log {str(path)!r}: not an LCM log ({e})") from e
        try:
            for ev in log:
                ts, data = per.setdefault(ev.channel, ([], []))
                ts.append(ev.timestamp)
                data.append(ev.data)
        finally:
            log.close()
        if not per:
            raise ValueError(f"log {str(path)!r}: no events")
        self.path = path
        self._t0 = min(ts[0] for ts, _ in per.values())
        # channel -> (times in s from the start, payloads)
        self._events = {ch: ([(t - self._t0) * 1e-6 for t in ts], data) for ch, (ts, data) in per.items()}
        self._all_times = sorted(t for ts, _ in self._events.values() for t in ts)
        self.duration = self._all_times[-1]
        self.speed = float(speed)
        self.loop = loop
        self.playing = True
        self._clock = clock
        self._pos = 0.0
        self._wall = clock()
        self._lock = threading.Lock()
        self._cache: dict[str, tuple[int, object]] = {}

    @property
    def channels(self) -> list[str]:
        return sorted(self._events)

    def position(self) -> float:
        """The playhead, s from the first event."""
        with self._lock:
            self._advance()
            return self._pos

    def _advance(self) -> None:
        now = self._clock()
        if self.playing:
            self._pos += (now - self._wall) * self.speed
            if self._pos > self.duration:
                self._pos = self._pos % self.duration if (self.loop and self.duration > 0) else self.duration
                if not self.loop:
                    self.playing = False
        self._wall = now

    def seek(self, t: float) -> None:
        with self._lock:
            self._advance()
            self._pos = min(max(0.0, float(t)), self.duration)

    def set_playing(self, playing: bool) -> None:
        with self._lock:
            self._advance()
            if playing and self._pos >= self.duration and not self.loop:
                self._pos = 0.0
            self.playing = bool(playing)

    def set_speed(self, speed: float) -> None:
        if not speed > 0:
            raise ValueError(f"speed must be > 0, got {speed}")
        with self._lock:
            self._advance()
            self.speed = float(speed)

    def frame(self) -> Frame:
        t = self.position()
        msgs, rates = {}, {}
        for ch, (ts, data) in self._events.items():
            i = bisect.bisect_right(ts, t) - 1
            rates[ch] = (i + 1 - bisect.bisect_right(ts, t - RATE_WINDOW_S)) / RATE_WINDOW_S
            if i < 0:
                continue
            cached = self._cache.get(ch)
            if cached is None or cached[0] != i:
                try:
                    cached = (i, messages.decode(data[i]))
                except ValueError:
                    cached = (i, None)
                self._cache[ch] = cached
            if cached[1] is not None:
                msgs[ch] = cached[1]
        k = bisect.bisect_right(self._all_times, t) - 1
        silence = t - self._all_times[k] if k >= 0 else float("inf")
        return Frame(msgs, rates, silence, t)
