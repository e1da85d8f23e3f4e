"""The cube demo: example script and ``psvf demo`` write a PNG headless; its numbers are right."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from psvf import cli, demo_cli

ROOT = Path(__file__).resolve().parents[2]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_example_script_writes_png(tmp_path):
    out = tmp_path / "cube.png"
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "MPLBACKEND")}  # headless
    res = subprocess.run([sys.executable, str(ROOT / "examples" / "01_cube_fixture.py"), "--out", str(out)],
                         capture_output=True, text=True, check=True, env=env)
    assert f"wrote {out}" in res.stdout
    assert out.read_bytes()[:8] == PNG_MAGIC and out.stat().st_size > 20_000


def test_psvf_demo_subcommand(tmp_path, capsys):
    out = tmp_path / "sub" / "demo.png"
    assert cli.main(["demo", "--out", str(out), "--method", "cone"]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    assert out.read_bytes()[:8] == PNG_MAGIC


def test_demo_numbers():
    for method in ("greedy", "cone"):
        inside = demo_cli.compute(demo_cli.P_INSIDE, method)
        for v in inside["outputs"].values():          # inside: the command passes unchanged
            assert np.allclose(v, demo_cli.PHI, atol=1e-12)
        outside = demo_cli.compute(demo_cli.P_OUTSIDE, method)
        assert np.allclose(outside["outputs"][1.0], demo_cli.PHI)
        v0, v5 = outside["outputs"][0.0], outside["outputs"][0.5]
        assert np.allclose(v5, 0.5 * (v0 + demo_cli.PHI))
        assert np.linalg.norm(v0) < np.linalg.norm(demo_cli.PHI)
        # the c_τ = 0 output points into the cone of the vertex vectors
        d = outside["delta_star"]
        from scipy.optimize import nnls
        _, res = nnls(d, v0)
        assert res < 1e-9
