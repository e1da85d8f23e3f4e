#!/usr/bin/env python3
"""Cube target with its fixture vectors and the filtered output of one command for
c_τ ∈ {1, 0.5, 0} (the idea of paper Figs. 2 and 5). Headless (Agg); prints where it wrote the PNG
(default: docs/img/01_cube_fixture.png, the README's figure).

    .venv/bin/python examples/01_cube_fixture.py [--out PATH] [--method greedy|cone]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from psvf import demo_cli

#: The README's figure.
README_FIGURE = Path(__file__).resolve().parents[1] / "docs" / "img" / "01_cube_fixture.png"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    demo_cli.add_arguments(parser)
    parser.set_defaults(out=README_FIGURE)
    return demo_cli._run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
