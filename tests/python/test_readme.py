"""The README's Python example runs as written and computes what it says."""
import re
from pathlib import Path

import numpy as np

import psvf

ROOT = Path(__file__).resolve().parents[2]


def _python_blocks(text):
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_readme_python_example_runs_and_matches_the_law():
    blocks = _python_blocks((ROOT / "README.md").read_text())
    assert blocks, "README.md has no python example"
    ns = {}
    for block in blocks:
        exec(compile(block, "README.md", "exec"), ns)
    phi, delta_star = ns["phi"], ns["delta_star"]
    # v = φ_Δ + c_τ (φ − φ_Δ), with φ_Δ the greedy projection
    phi_delta = psvf.project(delta_star, phi)
    np.testing.assert_allclose(ns["v"], phi_delta + 0.2 * (phi - phi_delta), atol=1e-12)
    # the example's target is outside the cone's interior along φ: the exact projection lies in the cone
    assert np.linalg.norm(psvf.project(delta_star, phi, method="cone")) <= np.linalg.norm(phi) + 1e-12
