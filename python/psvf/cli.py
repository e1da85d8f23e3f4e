"""The ``psvf`` command line.

Each subsystem contributes its subcommands through a ``register(subparsers)``
function in its own module, listed in ``_COMMAND_MODULES``.
"""
from __future__ import annotations

import argparse
import importlib
import sys

# module -> what it provides (for the help text when it cannot be imported)
_COMMAND_MODULES = {
    "psvf.demo_cli": "demo",
    "psvf.runtime.cli": "launch, spy, record",
    "psvf.experiment.cli": "experiment run/score/report",
    "psvf.grasp.cli": "grasp-sim",
    "psvf.view.cli": "view",
    "psvf.scene_cli": "scene list/show",
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="psvf", description="Positive-Span Virtual Fixtures: shared-control runtime and experiments")
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module_name in _COMMAND_MODULES:
        module = importlib.import_module(module_name)
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.version:
        from psvf import __version__
        print(__version__)
        return 0
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
