"""Grasps under physics: the Barrett Hand BH8-282 closing on the mug or the experiment's cylinder in
MuJoCo (model: :mod:`psvf.physics.mjcf`; check: :mod:`psvf.physics.check`; many poses:
:mod:`psvf.physics.label`). See docs/grasp.md.

>>> from psvf.physics import check_grasp
>>> check_grasp(position, quat, object="cylinder").outcome   # "held", "drop" or "collision"
"""
from .check import OUTCOMES, CheckResult, GraspChecker, check_grasp, model_path
from .config import PhysicsConfig, load_config
from .label import label_poses

__all__ = ["OUTCOMES", "CheckResult", "GraspChecker", "PhysicsConfig", "check_grasp", "label_poses",
           "load_config", "model_path"]
