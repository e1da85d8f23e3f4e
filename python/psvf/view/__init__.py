"""``psvf view``: a live 3-D view in the browser (viser) of the robots, the targets, δ*, φ and v — from the
LCM bus while the system runs, from a recorded LCM log, or streamed from an in-process run.

>>> from psvf.view import View, LcmSource, LogSource
>>> View(LcmSource("udpm://239.255.76.67:7667?ttl=0")).run()        # live
>>> View(LogSource("run.lcm", speed=2.0)).run()                       # replay

In-process streaming (``psvf experiment run --view``; the arena's ``--view``): see :mod:`psvf.view.stream`
and docs/view.md.
"""
from .app import View, stream_view
from .sources import Frame, LcmSource, LogSource, StreamSource

__all__ = ["Frame", "LcmSource", "LogSource", "StreamSource", "View", "stream_view"]
