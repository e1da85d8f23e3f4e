"""examples/05_assist_laws.py runs headless and writes its three figures."""
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_assist_example_writes_its_figures(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "MPLBACKEND")}
    res = subprocess.run([sys.executable, str(ROOT / "examples/05_assist_laws.py"), "--out", str(tmp_path)],
                         capture_output=True, text=True, check=True, env=env, timeout=120)
    for name in ("assist_c_tau.png", "assist_posterior.png", "assist_paths.png"):
        f = tmp_path / name
        assert f"wrote {f}" in res.stdout
        assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and f.stat().st_size > 20_000
