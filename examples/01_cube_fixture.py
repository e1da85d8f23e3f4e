#!/usr/bin/env python3
"""Cube target with its fixture vectors and the filtered output of one command for
c_τ ∈ {1, 0.5, 0} (the idea of paper Figs. 2 and 5). Headless (Agg); prints where it wrote the PNG.

    .venv/bin/python examples/01_cube_fixture.py [--out PATH] [--method greedy|cone]
"""
from __future__ import annotations

import argparse
import sys

from psvf import demo_cli


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    demo_cli.add_arguments(parser)
    return demo_cli._run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
