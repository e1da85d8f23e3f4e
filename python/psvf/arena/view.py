"""``psvf arena run --view``: the trial being run, streamed to ``psvf view`` (docs/view.md).

:class:`ArenaStream` is the observer :func:`psvf.arena.trial.run_trial_samples` calls: a
:class:`psvf.view.stream.TrialStream` fed by the arena's specs, scenes and laws. Per trial it
publishes the scene's goals (all objects' grasp poses) and the law's name, then after every input
period the palm pose (and the WAM's joints with the WAM plant), φ and v, δ* when the law has
fixture vectors, and the goal posterior with the law's α or c_τ (``PSVF_INTENT``). It only reads
the pipeline and the law: a trial's row is the same with and without it.

δ* (psvf, psvf_goal) is the law's fixture matrix at the palm pose shown: the unit twists toward the
grasp poses of every goal (psvf) or of the goals whose probability is at least ρ × the confidence
(psvf_goal), as the law builds it (``psvf.fixtures.toward_poses`` with the law's rot_scale).
"""
from __future__ import annotations

import numpy as np

from psvf.view.stream import TrialStream

__all__ = ["ArenaStream"]


class ArenaStream(TrialStream):
    """Streams arena trials to ``sink`` (callable(channel, msg): ``view.publish``, a LogSink, ...).

    \\param speed  pace to ``speed`` × real time (0: as fast as it runs)
    """

    def __init__(self, sink, speed: float = 1.0, t0_utime: int | None = None):
        super().__init__(sink, speed, t0_utime)
        self.trials = 0
        self._goals = []

    def begin(self, spec, scene, law, pipeline) -> None:
        self.trials += 1
        goals = scene.goals()
        pts = np.concatenate([np.asarray(g[0], float).reshape(-1, 3) for g in goals])
        qs = np.concatenate([np.asarray(g[1], float).reshape(-1, 4) for g in goals])
        self._goals = goals
        self.begin_trial(self.trials, pts, qs, max(float(law.c_tau), 0.0), float(spec.config["timing"]["timeout"]),
                         law.params.get("method", "greedy"), goals=goals, law=spec.law)
        self.tick(pipeline, law)

    def law_delta_star(self, law, p, q) -> np.ndarray | None:
        """The fixture matrix (6, m) of a psvf / psvf_goal law at the palm pose (p, q); None for other laws."""
        from psvf.fixtures import toward_poses
        if law.name not in ("psvf", "psvf_goal"):
            return None
        goals = self._goals
        if law.name == "psvf_goal":
            probs = np.asarray(law.posterior.probs, float)
            goals = [g for g, pr in zip(goals, probs) if pr >= law.params["rho"] * probs.max()]
        pts = np.concatenate([np.asarray(g[0], float).reshape(-1, 3) for g in goals])
        qs = np.concatenate([np.asarray(g[1], float).reshape(-1, 4) for g in goals])
        return toward_poses(pts, qs, p, q, float(law.params["rot_scale"]))

    def tick(self, pipeline, law=None, delta_star=None) -> None:
        """TrialStream.tick with the law's δ* (psvf laws), then the law's intent (posterior, α / c_τ)."""
        if delta_star is None and law is not None:
            delta_star = self.law_delta_star(law, pipeline.position, pipeline.quat)
        if delta_star is None:
            delta_star = np.zeros((6, 0))
        super().tick(pipeline, delta_star)
        if law is not None:
            self.intent(law)

    def end(self, spec, row, pipeline) -> None:
        self.end_trial(bool(row["success"]), float(pipeline.time))
        self._sim += 0.5     # a short gap between trials on the stream's clock
