"""``--grasp-check physics``: at the end of every trial the Barrett Hand closes in MuJoCo on the
cylinder at the pose where the palm stopped (:func:`psvf.physics.check_grasp`), and the trial
records whether the hand held it (``held`` in its samples). The report then gives success by
reaching the target region and by holding, per assistance level.
"""
from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
from scipy.spatial.transform import Rotation

#: ``[grasp_check] method`` values.
METHODS = ("none", "physics")


def method(cfg: Mapping) -> str:
    """The configured grasp check ("none" when the config has no ``[grasp_check]``)."""
    m = cfg.get("grasp_check", {}).get("method", "none")
    if m not in METHODS:
        raise ValueError(f"[grasp_check] method: expected one of {', '.join(METHODS)}, got {m!r}")
    return m


def palm_in_cylinder(position, quat, cylinder_position, cylinder_quat, palm_to_hand_rotvec_deg) -> np.ndarray:
    """(4, 4) pose of the hand frame of :mod:`psvf.physics` (z palm normal, x thumb) in the cylinder's
    frame, from the WAM palm pose and the cylinder pose (both in the WAM base frame)."""
    r_palm = Rotation.from_quat(np.asarray(quat, float)) * Rotation.from_rotvec(np.deg2rad(palm_to_hand_rotvec_deg))
    r_cyl = Rotation.from_quat(np.asarray(cylinder_quat, float))
    T = np.eye(4)
    T[:3, :3] = (r_cyl.inv() * r_palm).as_matrix()
    T[:3, 3] = r_cyl.inv().apply(np.asarray(position, float) - np.asarray(cylinder_position, float))
    return T


def check_trial_end(samples: Mapping[str, np.ndarray], combination) -> dict[str, np.ndarray]:
    """Closes the hand at the trial's last palm pose; returns the entries added to its samples:
    ``held`` (1 or 0) and ``grasp_outcome`` ("held", "drop" or "collision")."""
    from psvf.physics import check_grasp, load_config
    cfg = load_config()
    T = palm_in_cylinder(samples["position"][-1], samples["quat"][-1], combination.cylinder_position,
                         combination.cylinder_quat, cfg.experiment.palm_to_hand_rotvec_deg)
    r = check_grasp(T, object="cylinder", cfg=cfg)
    return {"held": np.asarray(int(r.outcome == "held")), "grasp_outcome": np.asarray(r.outcome)}


def held_rows(session, rows: Sequence[Mapping]) -> list[dict] | None:
    """The rows with ``held`` read from each trial's samples; None when no trial was checked."""
    out = []
    for r in rows:
        smp = session.load_samples(int(r["subject"]), int(r["trial"]))
        if "held" not in smp:
            return None
        out.append(dict(r, held=int(smp["held"])))
    return out


def reach_and_hold_table(rows: Sequence[Mapping], st: Mapping) -> str:
    """Markdown: per assistance level, trials, success by reaching, by holding, and holding among reached."""
    from psvf.stats import _ordered_levels, assistance_level
    lines = ["| level | trials | reached | held | held among reached |", "|---|---|---|---|---|"]
    for lv in _ordered_levels(st):
        rs = [r for r in rows if assistance_level(float(r["c_tau"]), st) == lv]
        if not rs:
            continue
        reached = np.array([r["success"] for r in rs], bool)
        held = np.array([r["held"] for r in rs], bool)
        among = f"{held[reached].mean():.0%}" if reached.any() else "–"
        lines.append(f"| {lv} | {len(rs)} | {reached.mean():.0%} | {held.mean():.0%} | {among} |")
    return "\n".join(lines) + "\n"
