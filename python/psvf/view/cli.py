"""``psvf view``: the browser view, live over LCM or replaying a log (see psvf.cli, docs/view.md)."""
from __future__ import annotations

import argparse
import os
import sys


def _positive(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not x > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return x


def _port(text: str) -> int:
    try:
        p = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a port number, got {text!r}") from None
    if not 0 < p < 65536:
        raise argparse.ArgumentTypeError(f"must be in 1..65535, got {p}")
    return p


def register(subparsers) -> None:
    """Adds ``view`` to the ``psvf`` parser."""
    p = subparsers.add_parser("view", help="3-D view in the browser: live over LCM, or replaying an LCM log",
                              description="A 3-D view in the browser of the robots, the targets, delta*, phi and "
                                          "v: live from the LCM bus (default) or replaying a log.")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--lcm-url", default=None, help="bus to watch (default: $LCM_DEFAULT_URL, else the psvf default)")
    src.add_argument("--log", default=None, metavar="FILE.lcm", help="replay this LCM log instead of the bus")
    p.add_argument("--speed", type=_positive, default=1.0, help="replay speed (× real time, default 1)")
    p.add_argument("--loop", action="store_true", help="replay: start again at the end")
    p.add_argument("--port", type=_port, default=8080, help="HTTP port (default 8080; the next free one if busy)")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to listen on (default 127.0.0.1; 0.0.0.0 lets anyone on the network watch)")
    p.add_argument("--open", action="store_true", help="open the view in the default browser")
    p.add_argument("--rate", type=_positive, default=40.0, help="drawing rate, Hz (default 40)")
    p.add_argument("--trial-timeout", type=_positive, default=None, metavar="S",
                   help="show the time left of a trial of this timeout (default: elapsed time)")
    p.add_argument("--duration", type=float, default=0.0, help="stop after this many seconds (0: until Ctrl-C)")
    p.set_defaults(func=_view)


def _view(args) -> int:
    if args.log is None and (args.loop or args.speed != 1.0):
        print("psvf: error: --speed and --loop need --log", file=sys.stderr)
        return 2
    from psvf.runtime.paths import DEFAULT_URL
    from psvf.view import LcmSource, LogSource, View
    try:
        if args.log is not None:
            source = LogSource(args.log, speed=args.speed, loop=args.loop)
        else:
            source = LcmSource(args.lcm_url or os.environ.get("LCM_DEFAULT_URL") or DEFAULT_URL)
    except ValueError as e:
        print(f"psvf: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"psvf: error: --lcm-url: {e}", file=sys.stderr)
        return 2
    view = View(source, host=args.host, port=args.port, rate_hz=args.rate, timeout=args.trial_timeout)
    what = f"replaying {args.log} ({source.duration:.1f} s)" if args.log else f"watching {source.url}"
    print(f"psvf view: {what} at http://{args.host}:{view.port}", flush=True)
    if args.open:
        import webbrowser
        webbrowser.open(f"http://{args.host if args.host != '0.0.0.0' else '127.0.0.1'}:{view.port}")
    try:
        view.run(duration=args.duration)
    except KeyboardInterrupt:
        pass
    finally:
        view.stop()
    return 0
