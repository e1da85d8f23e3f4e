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


_LCM_URL_HELP = ("LCM provider URL (default: the config's [lcm] url, else $LCM_DEFAULT_URL, else "
                 "udpm://239.255.76.67:7667?ttl=0); see docs/runtime.md")
_ROUTED_HELP = "allow a udpm URL with ttl above 1 (bus traffic that crosses routers)"


def _add_bus_options(p, config: bool = False) -> None:
    """--lcm-url and --allow-routed-ttl, the same on every command that touches the bus."""
    p.add_argument("--lcm-url", default=None, metavar="URL",
                   help=_LCM_URL_HELP if config else _LCM_URL_HELP.replace("the config's [lcm] url, else ", ""))
    p.add_argument("--allow-routed-ttl", action="store_true", help=_ROUTED_HELP)


def register(subparsers) -> None:
    """Adds ``launch``, ``spy``, ``record`` and ``estop`` to the ``psvf`` parser."""
    from .._resources import config_names

    names = ", ".join(config_names("runtime")) or "none found"
    p = subparsers.add_parser(
        "launch", help="start the distributed runtime from a launch config and supervise it",
        description="Starts the processes of a launch config (HAL, controller, fixture) on this host, "
                    "waits until each reports healthy, publishes the config's [trial] and supervises them "
                    "until Ctrl-C, SIGTERM or --duration. With no CONFIG: the shipped simulated system (sim).",
        epilog=f"shipped configs: {names} (psvf launch --list)")
    p.add_argument("config", nargs="?", default="sim", metavar="CONFIG",
                   help=f"a shipped config name ({names}) or a path to a TOML file (default: %(default)s)")
    p.add_argument("--list", action="store_true", help="list the shipped launch configs and exit")
    _add_bus_options(p, config=True)
    p.add_argument("--duration", type=float, default=0.0, metavar="S",
                   help="stop after S seconds (default: 0, run until Ctrl-C)")
    p.add_argument("--record", default=None, metavar="LOG", help="also record every channel to LOG with lcm-logger")
    p.add_argument("--healthy-timeout", type=float, default=None, metavar="S",
                   help="override [launch] healthy_timeout: seconds to wait for every process to report healthy")
    p.set_defaults(func=_launch)

    p = subparsers.add_parser(
        "spy", help="lcm-spy with the psvf message types on the class path",
        description="Runs LCM's lcm-spy (Java) with the generated psvf message types, to watch every channel "
                    "decoded. Needs a display; --headless runs it under a virtual X server (xvfb-run).")
    _add_bus_options(p)
    p.add_argument("--headless", action="store_true", help="run under xvfb-run (no display needed)")
    p.add_argument("--print-command", action="store_true", help="print the java command line and exit")
    p.set_defaults(func=_spy)

    p = subparsers.add_parser(
        "record", help="record LCM traffic to a log (lcm-logger)",
        description="Records the bus to an LCM log file with the native lcm-logger until Ctrl-C or SIGTERM "
                    "(the log is flushed and closed). Replay with lcm-logplayer, read with psvf.runtime.")
    p.add_argument("output", metavar="LOG", help="log file to write")
    _add_bus_options(p)
    p.add_argument("--channels", default=None, metavar="REGEX", help="record only channels matching REGEX (default: all)")
    p.set_defaults(func=_record)

    p = subparsers.add_parser(
        "estop", help="engage the e-stop (all motion stops and latches), or --reset it (signed with the "
                      "operator's key)",
        description="Publishes an e-stop on PSVF_ESTOP: every controller stops all motion at once and stays "
                    "stopped (latched) until the e-stop is released with --reset, which only the operator's "
                    "key can sign (see docs/runtime.md, E-stop authority).")
    p.add_argument("--reset", action="store_true", help="release the latch instead of engaging it (needs the key)")
    p.add_argument("--init-key", action="store_true", help="create the operator's key file (mode 600) and exit")
    p.add_argument("--key-file", default=None, metavar="FILE",
                   help="the operator's key file (default: [estop] key_file of --config, else $PSVF_ESTOP_KEY, "
                        "else ~/.config/psvf/estop.key)")
    p.add_argument("--config", default=None, metavar="CONFIG", help="runtime config whose [estop] key_file to use")
    p.add_argument("--reason", default=None, help="free text carried in the message and logged (default: none)")
    _add_bus_options(p)
    p.set_defaults(func=_estop)
