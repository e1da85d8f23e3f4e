"""Subcommands of this subsystem (see psvf.cli)."""


def register(subparsers) -> None:
    """Adds this subsystem's subcommands to the ``psvf`` parser."""
