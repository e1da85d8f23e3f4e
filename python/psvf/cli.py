"""The ``psvf`` command line.

Each subsystem contributes its subcommands through a ``register(subparsers)``
function in its own module, listed in ``_COMMAND_MODULES``.
"""
from __future__ import annotations

import argparse
import importlib
import sys
import warnings

# module -> what it provides (for the help text when it cannot be imported)
_COMMAND_MODULES = {
    "psvf.demo_cli": "demo",
    "psvf.runtime.cli": "launch, spy, record",
    "psvf.experiment.cli": "experiment run/score/report",
    "psvf.grasp.cli": "grasp-sim",
    "psvf.physics.cli": "grasp check/compare",
    "psvf.scene_cli": "scene list/show",
}


def _set_parser_defaults(parser: argparse.ArgumentParser) -> None:
    """Gives every (sub)parser a default ``_parser`` = itself, so that after parsing the namespace
    names the deepest subcommand chosen (its usage is the one an unknown option should show)."""
    parser.set_defaults(_parser=parser)
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                _set_parser_defaults(sub)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="psvf", description="Positive-Span Virtual Fixtures: shared-control runtime and experiments")
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    parser.add_argument("--debug", action="store_true",
                        help="show the Python traceback of an error (allowed anywhere on the command line)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module_name in _COMMAND_MODULES:
        module = importlib.import_module(module_name)
        module.register(sub)
    _set_parser_defaults(parser)
    return parser


#: Exceptions that are the user's to fix (a bad argument, config, file or URL): one line, exit 2.
_USER_ERRORS = (ValueError, OSError)


def _error(message: str) -> int:
    print(f"psvf: error: {message}", file=sys.stderr)
    return 2


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"psvf: warning: {message}", file=sys.stderr if file is None else file)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    cut = argv.index("--") if "--" in argv else len(argv)
    debug = "--debug" in argv[:cut]
    if debug:  # accepted after the subcommand too
        argv = [a for a in argv[:cut] if a != "--debug"] + argv[cut:]
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # an unknown option: the usage of the subcommand it was given to
        args._parser.error(f"unrecognized arguments: {' '.join(extra)}")
    if args.version:
        from psvf import __version__
        print(__version__)
        return 0
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    if not debug:
        warnings.showwarning = _show_warning
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except SystemExit as e:  # raise SystemExit("message") in a command: a user error
        if debug or not isinstance(e.code, str):
            raise
        return _error(e.code)
    except _USER_ERRORS as e:
        if debug:
            raise
        return _error(str(e) or type(e).__name__)
    except Exception as e:  # a fault of psvf, not of the user: still one line, the traceback on request
        if debug:
            raise
        _error(f"internal error: {type(e).__name__}: {e} (run with --debug for the traceback)")
        return 1


if __name__ == "__main__":
    sys.exit(main())
