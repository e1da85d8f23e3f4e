"""Grasp-pose manifold simulation (paper section III-C, Table I, Figs. 11–14).

Runs the c_τ sweep on the shipped mug grasp set (10 seeds, greedy and cone),
prints the table beside the paper's Table I, and writes the figures to
docs/img/grasp_*.png.  Run: ``.venv/bin/python examples/04_grasp_manifold.py``.
"""
from pathlib import Path

from psvf.grasp.config import load_config
from psvf.grasp.figures import all_figures
from psvf.grasp.report import markdown_table, summarize
from psvf.grasp.sim import GraspPoses, run_sweep

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    cfg = load_config()
    poses = GraspPoses.load()
    rows = run_sweep(poses, cfg, progress=True)
    summary = summarize(rows)
    print(markdown_table(summary, cfg.sim.steps))
    for f in all_figures(ROOT / "docs" / "img", cfg, poses, summary):
        print("wrote", f.relative_to(ROOT))


if __name__ == "__main__":
    main()
