"""Python side of the psvf_lcm message types: channel names, decoding by fingerprint, reading
LCM logs into decoded messages."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Union

import lcm
import numpy as np
import psvf_lcm

# Channel -> message type (as the C++ processes use them; see cpp/apps/include/psvf/bus/bus.hpp).
CHANNELS = {
    "PSVF_GAMEPAD": psvf_lcm.gamepad_t,
    "PSVF_TWIST": psvf_lcm.twist_cmd_t,
    "PSVF_TARGET_SET": psvf_lcm.target_set_t,
    "PSVF_FIXTURE": psvf_lcm.fixture_vectors_t,
    "PSVF_TRIAL": psvf_lcm.trial_event_t,
    "PSVF_ESTOP": psvf_lcm.estop_t,
    "PSVF_INTENT": psvf_lcm.intent_t,
    "WAM_STATE": psvf_lcm.joint_state_t,
    "WAM_COMMAND": psvf_lcm.joint_command_t,
    "WAM_PALM": psvf_lcm.pose_t,
    "DENSO_STATE": psvf_lcm.joint_state_t,
    "DENSO_COMMAND": psvf_lcm.pose_t,
    "TARGET_POSE": psvf_lcm.pose_t,
}
#: Any psvf_lcm message (the classes are typed by the stubs the build writes beside them).
Message = Union[
    psvf_lcm.estop_t, psvf_lcm.fixture_vectors_t, psvf_lcm.gamepad_t, psvf_lcm.intent_t, psvf_lcm.joint_command_t,
    psvf_lcm.joint_state_t, psvf_lcm.pose_t, psvf_lcm.status_t, psvf_lcm.target_set_t,
    psvf_lcm.trial_event_t, psvf_lcm.twist_cmd_t,
]
STATUS_PREFIX = "PSVF_STATUS_"
TYPES = [getattr(psvf_lcm, n) for n in dir(psvf_lcm) if n.endswith("_t")]
_BY_FINGERPRINT = {t._get_packed_fingerprint(): t for t in TYPES}

STATE_NAMES = {0: "starting", 1: "healthy", 2: "degraded", 3: "fault", 4: "stopping"}


def target_set(trial_id: int, points=(), quats=(), c_tau=0.2, method: int = 0, goals=None, law: str = "",
               params=None) -> "psvf_lcm.target_set_t":
    """A target_set_t: the paper's target points/orientations (law ""), or a scene's goals
    (list of (positions (k, 3), quats (k, 4)), e.g. ``scene.goals()``) with an assistance law and
    its numeric parameters (``params`` dict; "method" goes in ``method``: 0 greedy, 1 cone)."""
    m = psvf_lcm.target_set_t()
    m.utime = int(time.time() * 1e6)
    m.trial_id = int(trial_id)
    m.num_points, m.points = len(points), [list(map(float, p)) for p in points]
    m.num_orientations, m.orientations = len(quats), [list(map(float, q)) for q in quats]
    m.c_tau = [float(c) for c in np.broadcast_to(np.asarray(c_tau, float), (6,))]
    params = dict(params or {})
    if "method" in params:
        name = params.pop("method")
        if name not in ("greedy", "cone"):
            raise ValueError(f"params[method]: expected 'greedy' or 'cone', got {name!r}")
        method = 0 if name == "greedy" else 1
    m.method = int(method)
    goals = list(goals or [])
    if bool(law) != bool(goals):
        raise ValueError("law and goals: give both (an assistance law over a scene's goals) or neither")
    m.law = str(law)
    m.num_goals, m.goal_sizes = len(goals), [len(g[0]) for g in goals]
    m.goal_positions = [list(map(float, p)) for g in goals for p in g[0]]
    m.goal_orientations = [list(map(float, q / np.linalg.norm(q))) for g in goals for q in np.asarray(g[1], float)]
    m.num_goal_poses = len(m.goal_positions)
    m.num_params = len(params)
    m.param_names = [str(k) for k in params]
    m.param_values = [float(v) for v in params.values()]
    return m


def status_channel(process: str) -> str:
    """Status channel of a process name ("psvf-wam-control" -> "PSVF_STATUS_PSVF_WAM_CONTROL")."""
    return STATUS_PREFIX + "".join("_" if c in "- " else c.upper() for c in process)


def decode(data: bytes) -> Message:
    """Decodes any psvf_lcm message by its fingerprint; ValueError if unknown or malformed."""
    t = _BY_FINGERPRINT.get(bytes(data[:8]))
    if t is None:
        raise ValueError("unknown LCM fingerprint")
    try:
        return t.decode(data)
    except Exception as e:  # struct.error and friends
        raise ValueError(f"malformed {t.__name__}: {e}") from e


@dataclass
class LogEvent:
    channel: str
    timestamp: int  # µs since the epoch, when the logger received it
    msg: Message  # narrow with isinstance(event.msg, psvf_lcm.joint_state_t) etc.


def read_log(path: str | Path) -> Iterator[LogEvent]:
    """Decoded events of an LCM log (lcm-logger format); undecodable events are skipped."""
    log = lcm.EventLog(str(path), "r")
    try:
        for ev in log:
            try:
                yield LogEvent(ev.channel, ev.timestamp, decode(ev.data))
            except ValueError:
                continue
    finally:
        log.close()


def all_finite(values) -> bool:
    return all(math.isfinite(float(x)) for x in values)
