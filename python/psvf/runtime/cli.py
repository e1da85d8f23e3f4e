"""Subcommands of the distributed runtime (see psvf.cli): launch, spy, record, estop."""
from __future__ import annotations


def _launch(args) -> int:
    from .launch import main_launch
    return main_launch(args)


def _spy(args) -> int:
    from .tools import main_spy
    return main_spy(args)


def _record(args) -> int:
    from .tools import main_record
    return main_record(args)


def _estop(args) -> int:
    from .tools import main_estop
    return main_estop(args)


def register(subparsers) -> None:
    """Adds ``launch``, ``spy``, ``record`` and ``estop`` to the ``psvf`` parser."""
    p = subparsers.add_parser("launch", help="start the distributed runtime from a TOML config "
                              "(e.g. configs/runtime/sim.toml) and supervise it")
    p.add_argument("config", help="launch config (TOML)")
    p.add_argument("--lcm-url", default=None, help="override [lcm].url")
    p.add_argument("--duration", type=float, default=0.0, help="stop after this many seconds (0: until Ctrl-C)")
    p.add_argument("--record", default=None, metavar="LOG", help="also record every channel to LOG with lcm-logger")
    p.add_argument("--healthy-timeout", type=float, default=None, help="override [launch].healthy_timeout, s")
    p.set_defaults(func=_launch)

    p = subparsers.add_parser("spy", help="lcm-spy with the psvf message types on the class path")
    p.add_argument("--lcm-url", default=None)
    p.add_argument("--headless", action="store_true", help="run under xvfb-run")
    p.add_argument("--print-command", action="store_true", help="print the java command and exit")
    p.set_defaults(func=_spy)

    p = subparsers.add_parser("record", help="record LCM traffic to a log (lcm-logger)")
    p.add_argument("output", help="log file to write")
    p.add_argument("--lcm-url", default=None)
    p.add_argument("--channels", default=None, help="channel regex (default: all)")
    p.set_defaults(func=_record)

    p = subparsers.add_parser("estop", help="engage the e-stop (all motion stops and latches), or --reset it "
                              "(signed with the operator's key)")
    p.add_argument("--reset", action="store_true", help="release the latch instead (needs the operator's key)")
    p.add_argument("--init-key", action="store_true", help="create the operator's key file (mode 600) and exit")
    p.add_argument("--key-file", default=None, help="the operator's key file (default: [estop].key_file of "
                   "--config, else $PSVF_ESTOP_KEY, else ~/.config/psvf/estop.key)")
    p.add_argument("--config", default=None, help="runtime config whose [estop].key_file to use")
    p.add_argument("--reason", default=None)
    p.add_argument("--lcm-url", default=None)
    p.set_defaults(func=_estop)
