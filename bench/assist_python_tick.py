"""Per-tick cost of every assistance law with the posterior update, driven from Python
(posterior.update + law.step through the bindings, argument checks included), G = 3 goals × 40
grasp poses of the three_table scene, on a random palm path. Prints a markdown table.
Run: ``.venv/bin/python bench/assist_python_tick.py [--ticks N]``."""
import argparse
import time

import numpy as np
from scipy.spatial.transform import Rotation
from tqdm import tqdm

from psvf import assist, scenes


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=4000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    s = scenes.load("three_table")
    rng = np.random.default_rng(1)
    p0, q0 = s.start_pose
    ps = p0 + np.cumsum(rng.normal(0, 0.004, (args.ticks, 3)) + [0.0006, 0, -0.0002], axis=0)
    qs = [Rotation.from_quat(q0)]
    for _ in range(args.ticks - 1):
        qs.append(Rotation.from_rotvec(rng.normal(0, 0.02, 3)) * qs[-1])
    qs = np.array([r.as_quat() for r in qs])
    phis = rng.normal(0, 0.15, (args.ticks, 6))
    print("| law | Python: update + step, µs/tick (best of %d) |" % args.repeat)
    print("|---|---|")
    for name in tqdm(assist.LAW_NAMES, desc="laws", leave=False):
        law = assist.make_law(name, goals=s.goals())
        post = law.posterior
        best = np.inf
        for _ in range(args.repeat):
            post.reset(p0, q0)
            t0 = time.perf_counter()
            for k in range(args.ticks):
                post.update(ps[k], qs[k])
                law.step(phis[k], ps[k], qs[k])
            best = min(best, (time.perf_counter() - t0) / args.ticks)
        print(f"| {name} | {best * 1e6:.1f} |")


if __name__ == "__main__":
    main()
